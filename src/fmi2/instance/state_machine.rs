//! The states of FMI 2.0.5 §4.2.4, where each function may be called, and the calls that
//! move an instance between them.

use serde::{Deserialize, Serialize};

use super::{Instance, Status};
use crate::fmi2::model::{Category, Model, StepOutcome};

/// The states of the Co-Simulation state machine that an instance can be in.
/// (`stepInProgress` and `stepCanceled` are never entered: `fmi2DoStep` is synchronous.)
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

impl State {
    const fn bit(self) -> u8 {
        1 << (self as u8)
    }

    /// Every state.
    pub const ALL: [State; 7] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepFailed,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
}

/// A set of states, as in the columns of the standard's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u8);

impl States {
    const fn of(states: &[State]) -> States {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        States(bits)
    }
    /// Is `state` in the set?
    pub const fn contains(self, state: State) -> bool {
        self.0 & state.bit() != 0
    }

    /// The states for which `rule` holds.
    pub fn where_(rule: impl Fn(State) -> bool) -> States {
        States(
            State::ALL
                .into_iter()
                .filter(|&s| rule(s))
                .fold(0, |bits, s| bits | s.bit()),
        )
    }
}

use State::{
    Error as ERR, InitializationMode as INIT, Instantiated as INST, StepComplete as DONE,
    StepFailed as FAILED, Terminated as TERM,
};

/// Where each function may be called: FMI 2.0.5 §4.2.4, the table of the state machine.
/// Numbered conditions ("2", "7", "8") count as allowed: gets never change anything.
pub mod allowed {
    use super::*;
    pub const SET_DEBUG_LOGGING: States = States::of(&[INST, INIT, DONE, FAILED, TERM, ERR]);
    pub const FREE_INSTANCE: States = States::of(&[INST, INIT, DONE, FAILED, TERM, ERR]);
    pub const SETUP_EXPERIMENT: States = States::of(&[INST]);
    pub const ENTER_INITIALIZATION_MODE: States = States::of(&[INST]);
    pub const EXIT_INITIALIZATION_MODE: States = States::of(&[INIT]);
    pub const TERMINATE: States = States::of(&[DONE, FAILED]);
    pub const RESET: States = States::of(&[INST, INIT, DONE, FAILED, TERM, ERR]);
    pub const GET: States = States::of(&[INIT, DONE, FAILED, TERM, ERR]);
    pub const SET: States = States::of(&[INST, INIT, DONE]);
    pub const GET_FMU_STATE: States = States::of(&[INST, INIT, DONE, FAILED, TERM, ERR]);
    pub const SET_FMU_STATE: States = States::of(&[INST, INIT, DONE, FAILED, TERM, ERR]);
    pub const GET_DIRECTIONAL_DERIVATIVE: States = States::of(&[INIT, DONE, FAILED, TERM, ERR]);
    pub const SET_REAL_INPUT_DERIVATIVES: States = States::of(&[INST, INIT, DONE]);
    pub const GET_REAL_OUTPUT_DERIVATIVES: States = States::of(&[DONE, FAILED, TERM, ERR]);
    pub const DO_STEP: States = States::of(&[DONE]);
    pub const CANCEL_STEP: States = States::of(&[]);
    pub const GET_STATUS: States = States::of(&[DONE, FAILED, TERM]);
}

/// Status kinds of `fmi2Get*Status` (values of the C enum `fmi2StatusKind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    DoStepStatus = 0,
    PendingStatus = 1,
    LastSuccessfulTime = 2,
    Terminated = 3,
}

impl StatusKind {
    /// From the C enum's value.
    pub fn from_raw(raw: u32) -> Option<StatusKind> {
        match raw {
            0 => Some(StatusKind::DoStepStatus),
            1 => Some(StatusKind::PendingStatus),
            2 => Some(StatusKind::LastSuccessfulTime),
            3 => Some(StatusKind::Terminated),
            _ => None,
        }
    }
}

/// Relative tolerance for comparing communication points.
const TIME_TOLERANCE: f64 = 1e-9;

impl<M: Model> Instance<M> {
    /// Refuses a call made in the wrong state: logs why and changes nothing.
    pub fn check_state(&mut self, function: &str, allowed: States) -> Result<(), Status> {
        if allowed.contains(self.state) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{function} is not allowed in state {:?} (FMI 2.0.5 §4.2.4)",
                self.state
            )))
        }
    }

    /// `fmi2SetupExperiment`. The tolerance is accepted and unused (no internal solver
    /// tolerance: the plant's sub-step is a parameter).
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Status {
        if let Err(s) = self.check_state("fmi2SetupExperiment", allowed::SETUP_EXPERIMENT) {
            return s;
        }
        if !start_time.is_finite() {
            return self.error(&format!(
                "fmi2SetupExperiment: startTime {start_time} is not finite"
            ));
        }
        if let Some(stop) = stop_time {
            if stop.is_nan() || stop < start_time {
                return self.error(&format!(
                    "fmi2SetupExperiment: stopTime {stop} is before startTime {start_time}"
                ));
            }
        }
        if let Some(tol) = tolerance {
            if tol.is_nan() || tol <= 0.0 {
                return self.error(&format!("fmi2SetupExperiment: tolerance {tol} must be > 0"));
            }
        }
        self.time = start_time;
        self.last_successful_time = start_time;
        self.stop_time = stop_time;
        Status::Ok
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.check_state(
            "fmi2EnterInitializationMode",
            allowed::ENTER_INITIALIZATION_MODE,
        ) {
            return s;
        }
        self.state = State::InitializationMode;
        self.update_initial_outputs();
        Status::Ok
    }

    /// In initialization mode the outputs follow every set at once, so that a get reads
    /// them (FMI 2.0.5 §4.2.4) and never changes anything itself.
    pub(super) fn update_initial_outputs(&mut self) {
        if self.state == State::InitializationMode {
            self.model.initial_outputs(&mut self.store, self.time);
        }
    }

    /// `fmi2ExitInitializationMode`: the model checks its parameters and computes its
    /// outputs at the start time. A parameter that breaks a rule moves to `error`.
    pub fn exit_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.check_state(
            "fmi2ExitInitializationMode",
            allowed::EXIT_INITIALIZATION_MODE,
        ) {
            return s;
        }
        if let Some(message) = self.non_finite_input() {
            self.state = State::Error;
            return self.error(&format!("fmi2ExitInitializationMode: {message}"));
        }
        let mut model = self.model.clone();
        let mut store = self.store.clone();
        match model.exit_initialization(&mut store, self.time, &mut self.logger) {
            Ok(()) => {
                self.model = model;
                self.store = store;
                self.state = State::StepComplete;
                self.last_successful_time = self.time;
                let t = self.time;
                self.event(|| format!("initialized at t = {t}"));
                Status::Ok
            }
            Err(message) => {
                self.state = State::Error;
                self.error(&format!(
                    "fmi2ExitInitializationMode: {message}; the instance is in state Error \
                     (fmi2Reset, or fmi2SetFMUstate to an earlier state, to go on)"
                ))
            }
        }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.check_state("fmi2Terminate", allowed::TERMINATE) {
            return s;
        }
        self.state = State::Terminated;
        let t = self.time;
        self.event(|| format!("terminated at t = {t}"));
        Status::Ok
    }

    /// `fmi2Reset`: every variable back to its start value, state `instantiated`.
    /// The logging settings are kept.
    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.check_state("fmi2Reset", allowed::RESET) {
            return s;
        }
        self.store = self.start.clone();
        self.model.clone_from(&self.initial_model);
        self.state = State::Instantiated;
        self.time = self.layout.info.default_experiment.start_time;
        self.stop_time = None;
        self.last_successful_time = self.time;
        self.terminate_requested = false;
        self.event(|| "reset to start values".into());
        Status::Ok
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, current: f64, step: f64) -> Status {
        if let Err(s) = self.check_state("fmi2DoStep", allowed::DO_STEP) {
            return s;
        }
        if !(step > 0.0 && step.is_finite()) {
            return self.error(&format!(
                "fmi2DoStep: communicationStepSize = {step} must be finite and > 0"
            ));
        }
        let scale = self.time.abs().max(1.0);
        if !current.is_finite() || (current - self.time).abs() > TIME_TOLERANCE * scale {
            let t = self.time;
            return self.error(&format!(
                "fmi2DoStep: currentCommunicationPoint = {current} does not continue the last \
                 step, which ended at {t}"
            ));
        }
        if let Some(stop) = self.stop_time {
            if current + step > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.error(&format!(
                    "fmi2DoStep: the step [{current}, {}] goes past the stop time {stop} \
                     given to fmi2SetupExperiment",
                    current + step
                ));
            }
        }
        if let Some(message) = self.non_finite_input() {
            return self.discard(&format!("fmi2DoStep at t = {current}: {message}"), false);
        }
        match self
            .model
            .do_step(&mut self.store, self.time, step, &mut self.logger)
        {
            outcome @ (StepOutcome::Ok | StepOutcome::Warning) => {
                self.time = current + step;
                self.last_successful_time = self.time;
                if outcome == StepOutcome::Ok {
                    Status::Ok
                } else {
                    Status::Warning
                }
            }
            StepOutcome::Discard { message, terminate } => self.discard(
                &format!("fmi2DoStep at t = {current}: {message}"),
                terminate,
            ),
        }
    }

    /// After a discarded step that did not ask to terminate, back to `StepComplete`:
    /// FMI 3.0's Step Mode. Only the FMI 3 layer calls this (src/fmi3/abi.rs `do_step`,
    /// which cites FMI 3.0.2 §2.2.4 and §4.2.1); the FMI 2 layer keeps FMI 2.0.5's
    /// stepFailed (§4.2.3). The instance is then the one before the call: a discarded
    /// step changes neither time nor `last_successful_time`, and the model leaves its
    /// state and the store as they were ([`Model::do_step`]'s contract).
    pub fn continue_after_discard(&mut self) {
        if self.state == State::StepFailed && !self.terminate_requested {
            self.state = State::StepComplete;
        }
    }

    pub(super) fn discard(&mut self, message: &str, terminate: bool) -> Status {
        self.state = State::StepFailed;
        self.terminate_requested = terminate;
        self.logger
            .emit(Category::Discard, Status::Discard, message);
        Status::Discard
    }

    /// `fmi2GetStatus`: only meaningful after fmi2Pending, which this FMU never returns.
    pub fn get_status(&mut self, function: &str, kind: u32) -> Status {
        if let Err(s) = self.check_state(function, allowed::GET_STATUS) {
            return s;
        }
        let kind_name = StatusKind::from_raw(kind)
            .map_or_else(|| format!("unknown kind {kind}"), |k| format!("{k:?}"));
        self.logger.emit(
            Category::Discard,
            Status::Discard,
            &format!(
                "{function}({kind_name}): not available (fmi2DoStep is synchronous and never \
                 returns fmi2Pending)"
            ),
        );
        Status::Discard
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    pub fn get_real_status(&mut self, kind: u32) -> Result<f64, Status> {
        self.check_state("fmi2GetRealStatus", allowed::GET_STATUS)?;
        match StatusKind::from_raw(kind) {
            Some(StatusKind::LastSuccessfulTime) => Ok(self.last_successful_time),
            _ => Err(self.get_status("fmi2GetRealStatus", kind)),
        }
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated`.
    pub fn get_boolean_status(&mut self, kind: u32) -> Result<bool, Status> {
        self.check_state("fmi2GetBooleanStatus", allowed::GET_STATUS)?;
        match StatusKind::from_raw(kind) {
            Some(StatusKind::Terminated) => Ok(self.terminate_requested),
            _ => Err(self.get_status("fmi2GetBooleanStatus", kind)),
        }
    }
}
