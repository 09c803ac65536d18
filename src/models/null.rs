//! `NullController`: the benchmark floor. The controller's inputs and outputs, no math:
//! what stepping it costs is what the FMI boundary and the shared layer cost.

use serde::{Deserialize, Serialize};

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, LazyLock};

use crate::fmi2::model::{DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::TableBuilder;

/// The no-math model.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NullController {}

/// The one declaration of the floor's interface: the controller's 8 measured inputs and
/// its output u.
fn declare() -> ModelInfo {
    let mut t = TableBuilder::new();
    const ZERO: &[f64] = &[0.0];
    let zero = || Cow::Borrowed(ZERO);
    t.input("theta", 2, "rad", zero(), "Joint angles (ignored)");
    t.input("theta_dot", 2, "rad/s", zero(), "Joint rates (ignored)");
    t.input("x", 2, "m", zero(), "End-effector position (ignored)");
    t.input("x_dot", 2, "m/s", zero(), "End-effector velocity (ignored)");
    t.state_output("u", 2, "A", "Always 0");
    ModelInfo {
        identifier: Cow::Borrowed(NullController::MODEL_IDENTIFIER),
        description: Cow::Borrowed(
            "Benchmark floor: the controller's 8 inputs and 2 outputs, and no computation",
        ),
        variables: t.finish().into(),
        enumerations: Cow::Borrowed(&[]),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 20.0,
            step_size: 1e-4,
        },
    }
}

static INFO: LazyLock<Arc<ModelInfo>> = LazyLock::new(|| Arc::new(declare()));

impl NullController {
    pub const MODEL_IDENTIFIER: &'static str = "NullController";

    /// The interface (what modelDescription.xml is generated from).
    pub fn interface() -> &'static ModelInfo {
        &INFO
    }

    /// The model before initialization.
    pub fn new() -> Self {
        NullController {}
    }
}

impl Model for NullController {
    fn instantiate(_resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self::new())
    }

    fn info(&self) -> Arc<ModelInfo> {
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
