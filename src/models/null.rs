//! `NullController`: the benchmark floor. The controller's inputs and outputs, no math:
//! what stepping it costs is what the FMI boundary and the shared layer cost.

use serde::{Deserialize, Serialize};

use crate::fmi2::model::{DefaultExperiment, Log, Model, StepOutcome, Store};
use crate::fmi2::variables::VarSpec;

/// The no-math model.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NullController {}

impl Model for NullController {
    const MODEL_IDENTIFIER: &'static str = "NullController";
    const DESCRIPTION: &'static str =
        "Benchmark floor: the controller's 8 inputs and 2 outputs, and no computation";
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-4,
    };
    const VARIABLES: &'static [VarSpec] = &[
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

    fn new() -> Self {
        NullController {}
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
