//! `NullController`: the benchmark floor. The controller's inputs and outputs, no math:
//! what stepping it costs is what the FMI boundary and the shared layer cost.

use serde::{Deserialize, Serialize};

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, LazyLock};

use crate::fmi2::model::{DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::VarSpec;

/// The no-math model.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NullController {}

impl NullController {
    pub const MODEL_IDENTIFIER: &'static str = "NullController";
    pub const DESCRIPTION: &'static str =
        "Benchmark floor: the controller's 8 inputs and 2 outputs, and no computation";
    pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-4,
    };
    pub const VARIABLES: &'static [VarSpec] = &[
        VarSpec::input("theta", 2, 0, "rad", &[0.0], "Joint angles (ignored)"),
        VarSpec::input("theta_dot", 2, 2, "rad/s", &[0.0], "Joint rates (ignored)"),
        VarSpec::input("x", 2, 4, "m", &[0.0], "End-effector position (ignored)"),
        VarSpec::input(
            "x_dot",
            2,
            6,
            "m/s",
            &[0.0],
            "End-effector velocity (ignored)",
        ),
        VarSpec::output("u", 2, 8, "A", "Always 0"),
    ];

    /// The model before initialization.
    pub fn new() -> Self {
        NullController {}
    }

    /// The interface, from the constants above.
    pub const INFO: ModelInfo = ModelInfo {
        identifier: Cow::Borrowed(Self::MODEL_IDENTIFIER),
        description: Cow::Borrowed(Self::DESCRIPTION),
        variables: Cow::Borrowed(Self::VARIABLES),
        enumerations: Cow::Borrowed(&[]),
        default_experiment: Self::DEFAULT_EXPERIMENT,
    };
}

impl Model for NullController {
    fn instantiate(_resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self::new())
    }

    fn info(&self) -> Arc<ModelInfo> {
        static INFO: LazyLock<Arc<ModelInfo>> = LazyLock::new(|| Arc::new(NullController::INFO));
        INFO.clone()
    }

    fn initial_outputs(&mut self, _: &mut Store, _: f64) {}

    fn exit_initialization(
        &mut self,
        _: &mut Store,
        _: f64,
        _: &mut dyn Log,
    ) -> Result<(), String> {
        Ok(())
    }

    fn do_step(&mut self, _: &mut Store, _: f64, _: f64, _: &mut dyn Log) -> StepOutcome {
        StepOutcome::Ok
    }
}
