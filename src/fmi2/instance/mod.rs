//! One FMU instance: the state machine of FMI 2.0.5 §4.2.4, argument checks, get/set
//! through the variable table, FMU state. Safe Rust: the C ABI in [`super::abi`] only
//! converts pointers and forwards here, so everything below is testable without C
//! (the unit tests in `tests`).
//!
//! - `state_machine`: the states, where each function is allowed, and the calls that move
//!   between states (setup, initialization, step, terminate, reset, status);
//! - `variables`: get and set through the variable table;
//! - `fmu_state`: `fmi2GetFMUstate` / `fmi2SetFMUstate` and the serialized form;
//! - `logging`: the master's logger, per category.

use std::path::Path;

use super::guid;
use super::model::{Category, Model, Store, LOG_CATEGORIES};

mod fmu_state;
mod logging;
mod state_machine;
#[cfg(test)]
mod tests;
mod variables;

pub use fmu_state::{Snapshot, STATE_FORMAT, STATE_FORMAT_VERSION};
use logging::Logger;
pub use logging::Sink;
pub use state_machine::{allowed, State, States, StatusKind};
use variables::Layout;

/// `fmi2Status`, with the numeric values of the C enum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// One FMU instance of model `M`.
pub struct Instance<M: Model> {
    name: String,
    logger: Logger,
    layout: Layout,
    start: Store,
    store: Store,
    /// The model as instantiated, for fmi2Reset.
    initial_model: M,
    model: M,
    /// The GUID of this interface, computed once.
    guid: String,
    state: State,
    time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    terminate_requested: bool,
}

impl<M: Model> Instance<M> {
    /// `fmi2Instantiate` for Co-Simulation: builds the model for the FMU's `resources`
    /// folder and checks the GUID; `Err` is logged by the caller.
    pub fn new(
        name: &str,
        fmu_guid: &str,
        resources: Option<&Path>,
        logging_on: bool,
        sink: Sink,
    ) -> Result<Self, String> {
        let mut logger = Logger {
            sink,
            enabled: [logging_on; LOG_CATEGORIES.len()],
        };
        // loggingOn enables every category but the per-call trace, which a master asks
        // for by name (fmi2SetDebugLogging with "logCalls").
        logger.enabled[Category::Calls as usize] = false;
        // Errors are reported even when the master asked for no debug logging: a master
        // that receives fmi2Error needs to learn why.
        logger.enabled[Category::Error as usize] = true;
        logger.enabled[Category::Fatal as usize] = true;
        if name.is_empty() {
            return Err("fmi2Instantiate: instanceName must not be empty".into());
        }
        let model = match M::instantiate(resources) {
            Ok(model) => model,
            Err(why) => {
                let message = format!("fmi2Instantiate: {why}");
                (logger.sink)(Status::Error, Category::Error.name(), &message);
                return Err(message);
            }
        };
        let info = model.info();
        let expected = guid(&info);
        if fmu_guid != expected {
            let message = format!(
                "fmi2Instantiate: fmuGUID {fmu_guid:?} does not match this binary's GUID {expected:?} \
                 (modelDescription.xml and binary of {} come from different builds)",
                info.identifier
            );
            (logger.sink)(Status::Error, Category::Error.name(), &message);
            return Err(message);
        }
        let start = Store::from_start_values(&info.variables);
        let start_time = info.default_experiment.start_time;
        let layout = Layout::new(info, &start);
        let mut instance = Instance {
            name: name.to_string(),
            logger,
            layout,
            store: start.clone(),
            start,
            initial_model: model.clone(),
            model,
            guid: expected,
            state: State::Instantiated,
            time: start_time,
            stop_time: None,
            last_successful_time: start_time,
            terminate_requested: false,
        };
        let id = instance.layout.info.identifier.clone();
        instance.event(|| format!("instantiated {id} as {name:?}"));
        Ok(instance)
    }

    /// The instance name given to `fmi2Instantiate`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The current state of the state machine.
    pub fn state(&self) -> State {
        self.state
    }

    /// The time of the last communication point reached.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The interface this instance was built with (its variable table).
    pub fn info(&self) -> &std::sync::Arc<super::model::ModelInfo> {
        &self.layout.info
    }

    /// The end of the last step that succeeded (FMI 3's `lastSuccessfulTime`).
    pub fn last_successful_time(&self) -> f64 {
        self.last_successful_time
    }

    /// Did the last discarded step say the model cannot go on (FMI 2's
    /// `fmi2Terminated` status, FMI 3's `terminateSimulation`)?
    pub fn terminate_requested(&self) -> bool {
        self.terminate_requested
    }
}
