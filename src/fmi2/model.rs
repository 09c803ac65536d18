//! What a model author writes: a [`Model`] (variable table, `exit_initialization`,
//! `do_step`) over a [`Store`] of variable values. No C types, no FMI call sequence.

use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::variables::{BaseType, EnumerationType, VarSpec};

/// A model's interface: what `modelDescription.xml` says about it and what the shared
/// layer checks every call against. A `const` for the paper's models; built at
/// instantiation for the models generated from a robot description.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    /// `modelName` and `modelIdentifier` (the shared library's file name).
    pub identifier: Cow<'static, str>,
    /// The model description's `description` attribute.
    pub description: Cow<'static, str>,
    /// The variable table.
    pub variables: Cow<'static, [VarSpec]>,
    /// Enumeration types used by the table.
    pub enumerations: Cow<'static, [EnumerationType]>,
    /// The `<DefaultExperiment>`.
    pub default_experiment: DefaultExperiment,
}

/// The `<DefaultExperiment>` of a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// The values of all variables, indexed by value reference within each base type.
/// Reals are serialized as their bit patterns so that a serialized FMU state restores
/// them bit for bit, NaN included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Store {
    #[serde(with = "f64_bits")]
    pub reals: Vec<f64>,
    pub integers: Vec<i32>,
    pub booleans: Vec<bool>,
}

impl Store {
    /// The store holding every variable's start value (0 where there is none).
    pub fn from_start_values(variables: &[VarSpec]) -> Store {
        let count = |t: BaseType| {
            variables
                .iter()
                .filter(|v| v.kind.base_type() == t)
                .map(|v| v.vr as usize + v.len)
                .max()
                .unwrap_or(0)
        };
        let mut store = Store {
            reals: vec![0.0; count(BaseType::Real)],
            integers: vec![0; count(BaseType::Integer)],
            booleans: vec![false; count(BaseType::Boolean)],
        };
        for v in variables {
            for i in 0..v.len {
                let at = v.vr as usize + i;
                match v.kind.base_type() {
                    BaseType::Real => store.reals[at] = v.real_start(i).unwrap_or(0.0),
                    BaseType::Integer => store.integers[at] = v.integer_start(i).unwrap_or(0),
                    BaseType::Boolean => store.booleans[at] = v.boolean_start(i).unwrap_or(false),
                }
            }
        }
        store
    }

    /// The Real at value reference `vr`.
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }

    /// `N` consecutive Reals starting at `vr`, as a fixed-size vector.
    #[inline]
    pub fn vector<const N: usize>(&self, vr: u32) -> SVector<f64, N> {
        SVector::<f64, N>::from_column_slice(&self.reals[vr as usize..vr as usize + N])
    }

    /// Writes `N` consecutive Reals starting at `vr`.
    #[inline]
    pub fn set_vector<const N: usize>(&mut self, vr: u32, value: &SVector<f64, N>) {
        self.reals[vr as usize..vr as usize + N].copy_from_slice(value.as_slice());
    }

    /// The Integer (or Enumeration) at value reference `vr`.
    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.integers[vr as usize]
    }
}

/// Serde helper: a `Vec<f64>` as the `u64` bit pattern of each element.
mod f64_bits {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(values: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
        bits.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let bits = Vec::<u64>::deserialize(d)?;
        Ok(bits.into_iter().map(f64::from_bits).collect())
    }
}

/// Log categories every FMU of this project declares (`<LogCategories>`).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusError", "Refused calls and errors (fmi2Error)"),
    ("logStatusFatal", "Internal failures (fmi2Fatal)"),
    ("logStatusDiscard", "Discarded steps (fmi2Discard)"),
    (
        "logStatusWarning",
        "Warnings (fmi2Warning), e.g. a nearly singular estimated Jacobian",
    ),
    (
        "logEvents",
        "Life-cycle events: initialization, reset, termination, FMU state",
    ),
    ("logCalls", "Every call of an FMI function (verbose)"),
    (
        "logStepSize",
        "Warnings (fmi2Warning) of the step-size check: the communication step exceeds the \
         estimated stability bound of the sampled loop",
    ),
];

/// Index of a category in [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Error = 0,
    Fatal = 1,
    Discard = 2,
    Warning = 3,
    Events = 4,
    Calls = 5,
    StepSize = 6,
}

impl Category {
    /// The category's name in the model description.
    pub fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }
}

/// Where a model sends messages; the shared layer forwards them to the master's logger
/// when the category is enabled.
pub trait Log {
    /// Is the category enabled? Lets callers skip formatting a message nobody will see.
    fn enabled(&self, category: Category) -> bool;
    /// Sends one already formatted message.
    fn log(&mut self, category: Category, message: &str);

    /// A warning (status fmi2Warning, category logStatusWarning).
    fn warning(&mut self, message: &str) {
        self.log(Category::Warning, message);
    }
}

/// How a step ended, as the model sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepOutcome {
    /// The step is done.
    Ok,
    /// The step is done, and something worth a warning happened (already logged).
    Warning,
    /// The step could not be done; nothing was changed. `message` says why (the layer
    /// logs it); `terminate`: the model cannot go on (answered through
    /// `fmi2GetBooleanStatus(fmi2Terminated)`).
    Discard { message: String, terminate: bool },
}

/// An FMU's model: its variables and its equations, and nothing of the FMI call sequence.
///
/// The shared layer owns the [`Store`] and guarantees: `exit_initialization` runs once
/// per initialization, `do_step` only after it succeeded, every input is finite when
/// `do_step` runs, and the model's state is saved and restored with the store for
/// `fmi2GetFMUstate`/`fmi2SetFMUstate`.
pub trait Model: Clone + Send + Serialize + for<'de> Deserialize<'de> + 'static {
    /// `fmi2Instantiate`: the model in its state before initialization, for the FMU whose
    /// unzipped `resources` folder is `resources` (`None` when the master gave no
    /// fmuResourceLocation or one that is not a local `file:` URI). The paper's models
    /// ignore it; a model generated from a robot description reads the robot there. An
    /// `Err` is logged and fmi2Instantiate returns NULL.
    fn instantiate(resources: Option<&Path>) -> Result<Self, String>;

    /// The interface. The layer takes it once per instance, at instantiation: it checks
    /// the GUID against it and every get and set.
    fn info(&self) -> Arc<ModelInfo>;

    /// After `fmi2DeSerializeFMUstate` replaced the model by a deserialized copy: take
    /// back from the running model what is not serialized (e.g. a robot description
    /// behind an `Arc`, skipped by serde). The GUID check has already established that
    /// both describe the same FMU.
    fn restore_unserialized(&mut self, _running: &Self) {}

    /// Computes the outputs (the `<InitialUnknowns>`) at the start time from the current
    /// parameters and inputs, without judging the parameters: in initialization mode
    /// `fmi2GetXXX` of an output must return it (FMI 2.0.5 §4.2.4).
    fn initial_outputs(&mut self, store: &mut Store, time: f64);

    /// Checks the parameters and computes the outputs at the start time (through
    /// [`Model::initial_outputs`]). An `Err` names the parameter and the rule it breaks;
    /// it is logged and returned as fmi2Error.
    fn exit_initialization(
        &mut self,
        store: &mut Store,
        time: f64,
        log: &mut dyn Log,
    ) -> Result<(), String>;

    /// Advances the model from `time` over `step` (> 0). On `Discard` the model and the
    /// store must be left exactly as they were.
    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        log: &mut dyn Log,
    ) -> StepOutcome;
}
