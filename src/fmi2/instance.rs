//! One FMU instance: the state machine of FMI 2.0.5 §4.2.4, argument checks, get/set
//! through the variable table, FMU state. Safe Rust: the C ABI in [`super::abi`] only
//! converts pointers and forwards here, so everything below is testable without C.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::guid;
use super::model::{Category, Log, Model, ModelInfo, StepOutcome, Store, LOG_CATEGORIES};
use super::variables::{BaseType, Causality, EnumerationType, Kind, VarSpec, Variability};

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

/// Where messages go: the master's logger, reached through the C ABI.
pub type Sink = Box<dyn FnMut(Status, &str, &str) + Send>;

struct Logger {
    sink: Sink,
    enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    fn emit(&mut self, category: Category, status: Status, message: &str) {
        if self.enabled[category as usize] {
            (self.sink)(status, category.name(), message);
        }
    }
}

impl Log for Logger {
    fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }
    fn log(&mut self, category: Category, message: &str) {
        let status = match category {
            Category::Error => Status::Error,
            Category::Fatal => Status::Fatal,
            Category::Discard => Status::Discard,
            Category::Warning | Category::StepSize => Status::Warning,
            Category::Events | Category::Calls => Status::Ok,
        };
        self.emit(category, status, message);
    }
}

/// For each value reference of one base type, the variable it belongs to.
#[derive(Clone, Copy)]
struct Slot {
    /// Index of the variable in the table.
    index: usize,
    element: usize,
}

/// The variable table indexed by value reference, per base type.
struct Layout {
    /// The interface the slots index into.
    info: Arc<ModelInfo>,
    real: Vec<Option<Slot>>,
    integer: Vec<Option<Slot>>,
    boolean: Vec<Option<Slot>>,
    /// Value references of the Real inputs, checked for finiteness at every step.
    real_inputs: Vec<u32>,
}

impl Layout {
    fn new(info: Arc<ModelInfo>, store: &Store) -> Layout {
        let mut layout = Layout {
            info: info.clone(),
            real: vec![None; store.reals.len()],
            integer: vec![None; store.integers.len()],
            boolean: vec![None; store.booleans.len()],
            real_inputs: Vec::new(),
        };
        for (index, spec) in info.variables.iter().enumerate() {
            let slots = match spec.kind.base_type() {
                BaseType::Real => &mut layout.real,
                BaseType::Integer => &mut layout.integer,
                BaseType::Boolean => &mut layout.boolean,
            };
            for element in 0..spec.len {
                slots[spec.vr as usize + element] = Some(Slot { index, element });
            }
            if spec.causality == Causality::Input && spec.kind.base_type() == BaseType::Real {
                layout
                    .real_inputs
                    .extend((0..spec.len as u32).map(|i| spec.vr + i));
            }
        }
        layout
    }

    fn spec(&self, slot: Slot) -> &VarSpec {
        &self.info.variables[slot.index]
    }
}

/// Everything `fmi2GetFMUstate` saves and `fmi2SetFMUstate` restores.
#[derive(Clone, Serialize, Deserialize)]
pub struct Snapshot<M> {
    state: State,
    store: Store,
    model: M,
    time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    terminate_requested: bool,
}

/// The envelope of a serialized FMU state.
#[derive(Serialize, Deserialize)]
struct Serialized<M> {
    format: String,
    version: u32,
    model_identifier: String,
    guid: String,
    snapshot: Snapshot<M>,
}

/// Name and version of the serialized FMU state format.
pub const STATE_FORMAT: &str = "adaptive-jacobian-fmu/fmu-state";
/// Bumped whenever the serialized layout changes; older buffers are refused.
pub const STATE_FORMAT_VERSION: u32 = 1;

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

    /// Logs an error (always enabled unless the master disabled the category).
    pub fn error(&mut self, message: &str) -> Status {
        self.logger.emit(Category::Error, Status::Error, message);
        Status::Error
    }

    /// Logs a fatal error and moves to the `fatal` state.
    pub fn fatal(&mut self, message: &str) -> Status {
        self.state = State::Fatal;
        self.logger.emit(Category::Fatal, Status::Fatal, message);
        Status::Fatal
    }

    fn event(&mut self, message: impl FnOnce() -> String) {
        if self.logger.enabled(Category::Events) {
            let text = message();
            self.logger.emit(Category::Events, Status::Ok, &text);
        }
    }

    /// Logs the call in category `logCalls` (only formatted when enabled).
    pub fn trace(&mut self, message: impl FnOnce() -> String) {
        if self.logger.enabled(Category::Calls) {
            let text = message();
            self.logger.emit(Category::Calls, Status::Ok, &text);
        }
    }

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

    /// `fmi2SetDebugLogging`: with no categories, switches all of them.
    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Status {
        if let Err(s) = self.check_state("fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING) {
            return s;
        }
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == name) {
                Some(i) => indices.push(i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(c, _)| *c).collect();
                    return self.error(&format!(
                        "fmi2SetDebugLogging: unknown log category {name:?}; known: {}",
                        known.join(", ")
                    ));
                }
            }
        }
        if indices.is_empty() {
            self.logger.enabled = [logging_on; LOG_CATEGORIES.len()];
        } else {
            for i in indices {
                self.logger.enabled[i] = logging_on;
            }
        }
        Status::Ok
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
    fn update_initial_outputs(&mut self) {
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

    fn slots(&self, base: BaseType) -> &[Option<Slot>] {
        match base {
            BaseType::Real => &self.layout.real,
            BaseType::Integer => &self.layout.integer,
            BaseType::Boolean => &self.layout.boolean,
        }
    }

    fn check_get(&mut self, function: &str, base: BaseType, vrs: &[u32]) -> Result<(), Status> {
        self.check_state(function, allowed::GET)?;
        let slots = self.slots(base);
        if let Some(&bad) = vrs
            .iter()
            .find(|&&vr| slots.get(vr as usize).copied().flatten().is_none())
        {
            return Err(self.error(&format!(
                "{function}: unknown value reference {bad} (no {base:?} variable has it)"
            )));
        }
        Ok(())
    }

    /// Why variable `slot` may not be set now, if it may not.
    fn refuse_set(&self, slot: Slot) -> Option<&'static str> {
        let spec = self.layout.spec(slot);
        let settable = match self.state {
            // (1): variability != constant and initial = exact/approx: parameters. Inputs
            // too: §4.2.4 lists them for initialization mode only, but fmpy's
            // simulate_fmu (and other masters) set their start values here, and a value
            // set early changes nothing the standard's order would not.
            State::Instantiated => {
                matches!(spec.causality, Causality::Parameter | Causality::Input)
            }
            // (3): initial = exact, or an input.
            State::InitializationMode => {
                matches!(spec.causality, Causality::Parameter | Causality::Input)
            }
            // (6): inputs and tunable parameters.
            State::StepComplete => {
                spec.causality == Causality::Input
                    || (spec.causality == Causality::Parameter
                        && spec.variability == Variability::Tunable)
            }
            _ => false,
        };
        if settable {
            return None;
        }
        Some(match (spec.causality, self.state) {
            (Causality::Output, _) | (Causality::Local, _) => {
                "it is calculated by the FMU (causality output/local)"
            }
            (Causality::Parameter, _) => {
                "it is a fixed parameter and the FMU is initialized (fmi2Reset to change it)"
            }
            _ => "not settable in this state",
        })
    }

    fn check_set(&mut self, function: &str, base: BaseType, vrs: &[u32]) -> Result<(), Status> {
        self.check_state(function, allowed::SET)?;
        for &vr in vrs {
            let Some(slot) = self.slots(base).get(vr as usize).copied().flatten() else {
                return Err(self.error(&format!(
                    "{function}: unknown value reference {vr} (no {base:?} variable has it)"
                )));
            };
            if let Some(why) = self.refuse_set(slot) {
                let name = self.layout.spec(slot).element_name(slot.element);
                let state = self.state;
                return Err(self.error(&format!(
                    "{function}: cannot set {name} (vr {vr}) in state {state:?}: {why}"
                )));
            }
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        if let Err(s) = self.check_get("fmi2GetReal", BaseType::Real, vrs) {
            return s;
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            *value = self.store.reals[vr as usize];
        }
        Status::Ok
    }

    /// `fmi2SetReal`: all or nothing.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if let Err(s) = self.check_set("fmi2SetReal", BaseType::Real, vrs) {
            return s;
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            self.store.reals[vr as usize] = value;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// `fmi2GetInteger` (Enumerations included).
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.check_get("fmi2GetInteger", BaseType::Integer, vrs) {
            return s;
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            *value = self.store.integers[vr as usize];
        }
        Status::Ok
    }

    /// `fmi2SetInteger`: all or nothing; an Enumeration only takes one of its items.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        if let Err(s) = self.check_set("fmi2SetInteger", BaseType::Integer, vrs) {
            return s;
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            let slot = self.layout.integer[vr as usize].expect("checked");
            let spec = self.layout.spec(slot);
            if let Kind::Enumeration { type_name } = spec.kind {
                let enumeration = EnumerationType::find(&self.layout.info.enumerations, type_name);
                let count = enumeration.map_or(0, |e| e.items.len());
                if value < 1 || value as usize > count {
                    let message = format!(
                        "fmi2SetInteger: {} = {value} is not an item of {type_name} ({})",
                        spec.name,
                        enumeration
                            .map(EnumerationType::item_list)
                            .unwrap_or_default()
                    );
                    return self.error(&message);
                }
            }
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            self.store.integers[vr as usize] = value;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.check_get("fmi2GetBoolean", BaseType::Boolean, vrs) {
            return s;
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            *value = self.store.booleans[vr as usize] as i32;
        }
        Status::Ok
    }

    /// `fmi2SetBoolean`: all or nothing.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        if let Err(s) = self.check_set("fmi2SetBoolean", BaseType::Boolean, vrs) {
            return s;
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            self.store.booleans[vr as usize] = value != 0;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// `fmi2GetString` / `fmi2SetString`: the models have no String variables, so any
    /// value reference is unknown.
    pub fn string_access(&mut self, function: &str, vrs: &[u32]) -> Status {
        let states = if function == "fmi2GetString" {
            allowed::GET
        } else {
            allowed::SET
        };
        if let Err(s) = self.check_state(function, states) {
            return s;
        }
        match vrs.first() {
            None => Status::Ok,
            Some(vr) => self.error(&format!(
                "{function}: unknown value reference {vr} (this FMU has no String variables)"
            )),
        }
    }

    /// The first input that is not finite, as a message naming it.
    fn non_finite_input(&self) -> Option<String> {
        let &vr = self
            .layout
            .real_inputs
            .iter()
            .find(|&&vr| !self.store.reals[vr as usize].is_finite())?;
        let slot = self.layout.real[vr as usize]?;
        Some(format!(
            "input {} (vr {vr}) = {} is not finite",
            self.layout.spec(slot).element_name(slot.element),
            self.store.reals[vr as usize]
        ))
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

    fn discard(&mut self, message: &str, terminate: bool) -> Status {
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

    /// `fmi2GetFMUstate`, into `reuse` when the master passes a state to overwrite.
    pub fn get_fmu_state(
        &mut self,
        reuse: Option<&mut Snapshot<M>>,
    ) -> Result<Option<Snapshot<M>>, Status> {
        self.check_state("fmi2GetFMUstate", allowed::GET_FMU_STATE)?;
        let snapshot = Snapshot {
            state: self.state,
            store: self.store.clone(),
            model: self.model.clone(),
            time: self.time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            terminate_requested: self.terminate_requested,
        };
        Ok(match reuse {
            Some(old) => {
                *old = snapshot;
                None
            }
            None => Some(snapshot),
        })
    }

    /// `fmi2SetFMUstate`: everything, the state machine's state included, as saved.
    pub fn set_fmu_state(&mut self, snapshot: &Snapshot<M>) -> Status {
        if let Err(s) = self.check_state("fmi2SetFMUstate", allowed::SET_FMU_STATE) {
            return s;
        }
        self.state = snapshot.state;
        self.store.clone_from(&snapshot.store);
        self.model.clone_from(&snapshot.model);
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time;
        self.last_successful_time = snapshot.last_successful_time;
        self.terminate_requested = snapshot.terminate_requested;
        Status::Ok
    }

    /// Checks the state for the functions that only handle an FMU state.
    pub fn check_fmu_state_call(&mut self, function: &str) -> Result<(), Status> {
        self.check_state(function, allowed::SET_FMU_STATE)
    }

    /// `fmi2SerializeFMUstate`'s bytes.
    pub fn serialize(&self, snapshot: &Snapshot<M>) -> Result<Vec<u8>, String> {
        let envelope = Serialized {
            format: STATE_FORMAT.into(),
            version: STATE_FORMAT_VERSION,
            model_identifier: self.layout.info.identifier.to_string(),
            guid: self.guid.clone(),
            snapshot: snapshot.clone(),
        };
        serde_json::to_vec(&envelope).map_err(|e| format!("cannot serialize the FMU state: {e}"))
    }

    /// `fmi2DeSerializeFMUstate`: refuses anything that is not a state of this model
    /// written by this build.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, String> {
        let mut envelope: Serialized<M> = serde_json::from_slice(bytes)
            .map_err(|e| format!("not a serialized FMU state of this FMU: {e}"))?;
        if envelope.format != STATE_FORMAT || envelope.version != STATE_FORMAT_VERSION {
            return Err(format!(
                "serialized FMU state has format {:?} version {}, expected {STATE_FORMAT:?} \
                 version {STATE_FORMAT_VERSION}",
                envelope.format, envelope.version
            ));
        }
        if envelope.model_identifier != self.layout.info.identifier || envelope.guid != self.guid {
            return Err(format!(
                "serialized FMU state belongs to {} {}, not to {} {}",
                envelope.model_identifier, envelope.guid, self.layout.info.identifier, self.guid
            ));
        }
        let s = &envelope.snapshot;
        if s.store.reals.len() != self.start.reals.len()
            || s.store.integers.len() != self.start.integers.len()
            || s.store.booleans.len() != self.start.booleans.len()
        {
            return Err("serialized FMU state has the wrong number of variables".into());
        }
        if s.state == State::Fatal {
            return Err("serialized FMU state is in state Fatal".into());
        }
        envelope.snapshot.model.restore_unserialized(&self.model);
        Ok(envelope.snapshot)
    }
}
