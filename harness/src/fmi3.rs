//! The FMI 3.0 side of the harness (issue 21): the same FMUs as [`crate::fmus`], from
//! their FMI 3.0 archives `target/fmu3/<Name>.fmu` (written by the same
//! `scripts/build-fmus --dev`, so [`fmus`] builds stale ones first, as the FMI 2 side
//! does), loaded through their `fmi3*` C functions only:
//! - [`Api`]: every function of `fmi3Functions.h`, resolved from
//!   `binaries/x86_64-linux/<id>.so` (`x86_64-windows/<id>.dll` under wine) with the
//!   `fmi-sys` "fmi3" types;
//! - [`Variable`]: one FMI 3 variable of the archive's `modelDescription.xml` (an array
//!   has its element count from `<Dimension start>`);
//! - [`Fmu`], [`fmus`]: the catalogue of [`crate::catalogue`], what the suites treat
//!   differently per [`Kind`] said there once;
//! - [`Instance`]: one instance with a recording log callback (FMI 3's callback is not
//!   variadic: no format string, no instance name);
//! - [`ClosedLoop`]: a controller and a plant coupled by variable names, array by array.

use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::sync::OnceLock;

pub use adaptive_jacobian_fmu::fmi2::variables::{BaseType, Causality};
pub use adaptive_jacobian_fmu::fmi3::abi::sys;
use libloading::Library;
use sys::{fmi3FMUState, fmi3Instance, fmi3InstanceEnvironment, fmi3Status, fmi3String};

use crate::{catalogue, repo_root, Kind, LogSink, Message};

/// `fmi3Status` values.
pub const OK: u32 = sys::fmi3Status_fmi3OK;
pub const WARNING: u32 = sys::fmi3Status_fmi3Warning;
pub const DISCARD: u32 = sys::fmi3Status_fmi3Discard;
pub const ERROR: u32 = sys::fmi3Status_fmi3Error;
pub const FATAL: u32 = sys::fmi3Status_fmi3Fatal;

/// Name of an `fmi3Status`, for messages.
pub fn status_name(s: u32) -> &'static str {
    match s {
        OK => "fmi3OK",
        WARNING => "fmi3Warning",
        DISCARD => "fmi3Discard",
        ERROR => "fmi3Error",
        FATAL => "fmi3Fatal",
        _ => "<not an fmi3Status>",
    }
}

api! {
    sys, "FMI 3.0";
    fmi3GetVersion: fmi3GetVersionTYPE,
    fmi3SetDebugLogging: fmi3SetDebugLoggingTYPE,
    fmi3InstantiateModelExchange: fmi3InstantiateModelExchangeTYPE,
    fmi3InstantiateCoSimulation: fmi3InstantiateCoSimulationTYPE,
    fmi3InstantiateScheduledExecution: fmi3InstantiateScheduledExecutionTYPE,
    fmi3FreeInstance: fmi3FreeInstanceTYPE,
    fmi3EnterInitializationMode: fmi3EnterInitializationModeTYPE,
    fmi3ExitInitializationMode: fmi3ExitInitializationModeTYPE,
    fmi3EnterEventMode: fmi3EnterEventModeTYPE,
    fmi3Terminate: fmi3TerminateTYPE,
    fmi3Reset: fmi3ResetTYPE,
    fmi3GetFloat32: fmi3GetFloat32TYPE,
    fmi3GetFloat64: fmi3GetFloat64TYPE,
    fmi3GetInt8: fmi3GetInt8TYPE,
    fmi3GetUInt8: fmi3GetUInt8TYPE,
    fmi3GetInt16: fmi3GetInt16TYPE,
    fmi3GetUInt16: fmi3GetUInt16TYPE,
    fmi3GetInt32: fmi3GetInt32TYPE,
    fmi3GetUInt32: fmi3GetUInt32TYPE,
    fmi3GetInt64: fmi3GetInt64TYPE,
    fmi3GetUInt64: fmi3GetUInt64TYPE,
    fmi3GetBoolean: fmi3GetBooleanTYPE,
    fmi3GetString: fmi3GetStringTYPE,
    fmi3GetBinary: fmi3GetBinaryTYPE,
    fmi3GetClock: fmi3GetClockTYPE,
    fmi3SetFloat32: fmi3SetFloat32TYPE,
    fmi3SetFloat64: fmi3SetFloat64TYPE,
    fmi3SetInt8: fmi3SetInt8TYPE,
    fmi3SetUInt8: fmi3SetUInt8TYPE,
    fmi3SetInt16: fmi3SetInt16TYPE,
    fmi3SetUInt16: fmi3SetUInt16TYPE,
    fmi3SetInt32: fmi3SetInt32TYPE,
    fmi3SetUInt32: fmi3SetUInt32TYPE,
    fmi3SetInt64: fmi3SetInt64TYPE,
    fmi3SetUInt64: fmi3SetUInt64TYPE,
    fmi3SetBoolean: fmi3SetBooleanTYPE,
    fmi3SetString: fmi3SetStringTYPE,
    fmi3SetBinary: fmi3SetBinaryTYPE,
    fmi3SetClock: fmi3SetClockTYPE,
    fmi3GetNumberOfVariableDependencies: fmi3GetNumberOfVariableDependenciesTYPE,
    fmi3GetVariableDependencies: fmi3GetVariableDependenciesTYPE,
    fmi3GetFMUState: fmi3GetFMUStateTYPE,
    fmi3SetFMUState: fmi3SetFMUStateTYPE,
    fmi3FreeFMUState: fmi3FreeFMUStateTYPE,
    fmi3SerializedFMUStateSize: fmi3SerializedFMUStateSizeTYPE,
    fmi3SerializeFMUState: fmi3SerializeFMUStateTYPE,
    fmi3DeserializeFMUState: fmi3DeserializeFMUStateTYPE,
    fmi3GetDirectionalDerivative: fmi3GetDirectionalDerivativeTYPE,
    fmi3GetAdjointDerivative: fmi3GetAdjointDerivativeTYPE,
    fmi3EnterConfigurationMode: fmi3EnterConfigurationModeTYPE,
    fmi3ExitConfigurationMode: fmi3ExitConfigurationModeTYPE,
    fmi3GetIntervalDecimal: fmi3GetIntervalDecimalTYPE,
    fmi3GetIntervalFraction: fmi3GetIntervalFractionTYPE,
    fmi3GetShiftDecimal: fmi3GetShiftDecimalTYPE,
    fmi3GetShiftFraction: fmi3GetShiftFractionTYPE,
    fmi3SetIntervalDecimal: fmi3SetIntervalDecimalTYPE,
    fmi3SetIntervalFraction: fmi3SetIntervalFractionTYPE,
    fmi3SetShiftDecimal: fmi3SetShiftDecimalTYPE,
    fmi3SetShiftFraction: fmi3SetShiftFractionTYPE,
    fmi3EvaluateDiscreteStates: fmi3EvaluateDiscreteStatesTYPE,
    fmi3UpdateDiscreteStates: fmi3UpdateDiscreteStatesTYPE,
    fmi3EnterContinuousTimeMode: fmi3EnterContinuousTimeModeTYPE,
    fmi3CompletedIntegratorStep: fmi3CompletedIntegratorStepTYPE,
    fmi3SetTime: fmi3SetTimeTYPE,
    fmi3SetContinuousStates: fmi3SetContinuousStatesTYPE,
    fmi3GetContinuousStateDerivatives: fmi3GetContinuousStateDerivativesTYPE,
    fmi3GetEventIndicators: fmi3GetEventIndicatorsTYPE,
    fmi3GetContinuousStates: fmi3GetContinuousStatesTYPE,
    fmi3GetNominalsOfContinuousStates: fmi3GetNominalsOfContinuousStatesTYPE,
    fmi3GetNumberOfEventIndicators: fmi3GetNumberOfEventIndicatorsTYPE,
    fmi3GetNumberOfContinuousStates: fmi3GetNumberOfContinuousStatesTYPE,
    fmi3EnterStepMode: fmi3EnterStepModeTYPE,
    fmi3GetOutputDerivatives: fmi3GetOutputDerivativesTYPE,
    fmi3DoStep: fmi3DoStepTYPE,
    fmi3ActivateModelPartition: fmi3ActivateModelPartitionTYPE,
}

/// One variable of an FMI 3 `modelDescription.xml` (`<Float64>`, `<Int32>`, `<Boolean>`;
/// the independent variable `time` is [`Fmu::time_vr`], not one of these).
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub base: BaseType,
    pub causality: Causality,
    /// The `variability` attribute ("continuous" if absent, as the standard says).
    pub variability: String,
    /// The number of elements: `<Dimension start="n"/>`, 1 for a scalar.
    pub len: usize,
    /// The `start` values, one per element (empty if none).
    pub start: Vec<f64>,
    /// The number n of items of a choice (an Int32 of min 1 and max n), None otherwise.
    pub items: Option<i32>,
}

/// The variables of an FMI 3 model description and the value reference of its
/// independent variable (panics with a message if it is not what the project writes).
pub fn parse_variables(model_description: &str) -> (u32, Vec<Variable>) {
    let doc = roxmltree::Document::parse(model_description).expect("well-formed XML");
    let list = doc
        .descendants()
        .find(|n| n.has_tag_name("ModelVariables"))
        .expect("<ModelVariables>");
    let mut time_vr = None;
    let mut out = Vec::new();
    for v in list.children().filter(|n| n.is_element()) {
        let name = v.attribute("name").expect("name").to_string();
        let vr: u32 = v
            .attribute("valueReference")
            .and_then(|s| s.parse().ok())
            .expect("valueReference");
        let causality = match v.attribute("causality").unwrap_or("local") {
            "independent" => {
                time_vr = Some(vr);
                continue;
            }
            "input" => Causality::Input,
            "output" => Causality::Output,
            "parameter" => Causality::Parameter,
            "local" => Causality::Local,
            other => panic!("{name}: causality {other} is not used by the project's FMUs"),
        };
        let base = match v.tag_name().name() {
            "Float64" => BaseType::Real,
            "Int32" => BaseType::Integer,
            "Boolean" => BaseType::Boolean,
            other => panic!("{name}: type {other} is not used by the project's FMUs"),
        };
        let len = match v.children().find(|n| n.has_tag_name("Dimension")) {
            None => 1,
            Some(d) => d
                .attribute("start")
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("{name}: a <Dimension> without a start")),
        };
        let start = v.attribute("start").map_or_else(Vec::new, |s| {
            s.split_whitespace()
                .map(|e| match e {
                    "true" => 1.0,
                    "false" => 0.0,
                    _ => e.parse().unwrap_or_else(|_| panic!("{name}: start {e:?}")),
                })
                .collect()
        });
        let items = (base == BaseType::Integer && v.attribute("min") == Some("1"))
            .then(|| v.attribute("max").and_then(|m| m.parse().ok()))
            .flatten();
        out.push(Variable {
            name,
            vr,
            base,
            causality,
            variability: v
                .attribute("variability")
                .unwrap_or("continuous")
                .to_string(),
            len,
            start,
            items,
        });
    }
    (time_vr.expect("an independent variable"), out)
}

/// One FMI 3 archive of the catalogue, unpacked and loaded (once per process).
pub struct Fmu {
    pub kind: Kind,
    /// The robot of robots/robots.txt it was generated from; None for the paper's FMUs.
    pub robot: Option<String>,
    pub identifier: String,
    /// The `instantiationToken` of the packaged `modelDescription.xml`.
    pub token: CString,
    pub model_description: String,
    pub api: Api,
    /// The value reference of the independent variable (`time`).
    pub time_vr: u32,
    /// Every variable but `time`, in document order.
    pub variables: Vec<Variable>,
    /// The resourcePath the harness passes to fmi3InstantiateCoSimulation: NULL for the
    /// paper's FMUs (no `resources/`), the native path of the unpacked `resources/`
    /// (with a trailing separator, FMI 3.0 §2.3.1) for a generated FMU.
    pub resource_path: Option<CString>,
    _lib: Library,
    _dir: tempfile::TempDir,
}

// SAFETY: as for the FMI 2 [`crate::Fmu`]: plain C function pointers, no global state.
unsafe impl Sync for Fmu {}
unsafe impl Send for Fmu {}

/// `target/fmu3/<identifier>.fmu`, where scripts/build-fmus writes the FMI 3 archives.
pub fn fmu_path(identifier: &str) -> std::path::PathBuf {
    repo_root()
        .join("target/fmu3")
        .join(format!("{identifier}.fmu"))
}

/// Unpacks and loads the FMI 3 archive at `path` as an FMU of `kind`.
pub fn load_archive(path: &Path, kind: Kind, robot: Option<String>) -> Fmu {
    let (dir, model_description, identifier) = crate::unzip(path);
    assert_eq!(
        crate::root_attribute(&model_description, "fmiVersion"),
        "3.0",
        "{}",
        path.display()
    );
    let token = crate::root_attribute(&model_description, "instantiationToken").to_string();
    let lib = crate::open_binary(dir.path(), &identifier, true);
    // SAFETY: it is an FMI 3.0 FMU.
    let api = unsafe { Api::load(&lib) };
    let resources = dir.path().join("resources");
    // The harness relies on this: the paper's FMUs have no resources, generated ones do.
    assert_eq!(
        resources.is_dir(),
        robot.is_some(),
        "{identifier}: resources/ folder"
    );
    let resource_path = resources.is_dir().then(|| {
        let mut p = resources
            .into_os_string()
            .into_string()
            .expect("UTF-8 path");
        p.push(std::path::MAIN_SEPARATOR);
        CString::new(p).unwrap()
    });
    let (time_vr, variables) = parse_variables(&model_description);
    Fmu {
        kind,
        robot,
        identifier,
        token: CString::new(token).unwrap(),
        model_description,
        api,
        time_vr,
        variables,
        resource_path,
        _lib: lib,
        _dir: dir,
    }
}

/// Every FMU of [`crate::catalogue`] as FMI 3.0, built if stale
/// ([`crate::fresh::ensure_fmus_built`]) and loaded once per process.
pub fn fmus() -> &'static [Fmu] {
    static FMUS: OnceLock<Vec<Fmu>> = OnceLock::new();
    FMUS.get_or_init(|| {
        crate::fresh::ensure_fmus_built();
        catalogue()
            .into_iter()
            .map(|(id, kind, robot)| {
                let fmu = load_archive(&fmu_path(&id), kind, robot);
                assert_eq!(fmu.identifier, id);
                fmu
            })
            .collect()
    })
}

/// The FMI 3 FMU whose modelIdentifier is `identifier`.
pub fn fmu_named(identifier: &str) -> &'static Fmu {
    fmus()
        .iter()
        .find(|f| f.identifier == identifier)
        .unwrap_or_else(|| panic!("{identifier} is not an FMU scripts/build-fmus builds"))
}

/// The controller and plant pairs that close a loop: the paper's, then each robot's.
pub fn pairs() -> Vec<(&'static Fmu, &'static Fmu)> {
    crate::pairs()
        .into_iter()
        .map(|(c, p)| (fmu_named(&c.identifier), fmu_named(&p.identifier)))
        .collect()
}

impl Fmu {
    pub fn variable(&self, name: &str) -> &Variable {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.identifier))
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.variable(name).vr
    }

    /// The variable of value reference `vr`.
    pub fn by_vr(&self, vr: u32) -> &Variable {
        self.variables
            .iter()
            .find(|v| v.vr == vr)
            .unwrap_or_else(|| panic!("{} has no variable of vr {vr}", self.identifier))
    }

    /// The number of values of the variables `vrs` (`time` counts one).
    pub fn n_values(&self, vrs: &[u32]) -> usize {
        vrs.iter()
            .map(|&vr| {
                if vr == self.time_vr {
                    1
                } else {
                    self.by_vr(vr).len
                }
            })
            .sum()
    }

    /// Value references of the variables of `causality` and `base`, in document order.
    pub fn vrs_of(&self, causality: Causality, base: BaseType) -> Vec<u32> {
        self.variables
            .iter()
            .filter(|v| v.causality == causality && v.base == base)
            .map(|v| v.vr)
            .collect()
    }

    /// The value references of the vector `name`: its one array variable, or (where its
    /// elements differ in unit, e.g. a SCARA's theta in rad, rad and m, so that one
    /// array cannot carry them) its scalars `name[1]`, `name[2]`, ... in order.
    pub fn vector(&self, name: &str) -> Vec<u32> {
        if let Some(v) = self.variables.iter().find(|v| v.name == name) {
            return vec![v.vr];
        }
        let prefix = format!("{name}[");
        let vrs: Vec<u32> = self
            .variables
            .iter()
            .filter(|v| v.name.starts_with(&prefix))
            .map(|v| v.vr)
            .collect();
        assert!(!vrs.is_empty(), "{} has no vector {name}", self.identifier);
        vrs
    }

    /// The start values of the variables `vrs`, element by element.
    pub fn starts(&self, vrs: &[u32]) -> Vec<f64> {
        vrs.iter()
            .flat_map(|&vr| self.by_vr(vr).start.iter().copied())
            .collect()
    }

    /// The probed input vector ([`Kind::probe_input_name`]) and its start values.
    pub fn probe_input(&self) -> (Vec<u32>, Vec<f64>) {
        let vrs = self.vector(self.kind.probe_input_name());
        let start = self.starts(&vrs);
        (vrs, start)
    }

    /// The probed output vector ([`Kind::probe_output_name`]).
    pub fn probe_output(&self) -> Vec<u32> {
        self.vector(self.kind.probe_output_name())
    }

    /// A fixed scalar Float64 parameter, its start, and a value breaking its rule
    /// ([`Kind::invalid_parameter_rule`]).
    pub fn invalid_parameter(&self) -> Option<(u32, f64, f64)> {
        let (name, bad) = self.kind.invalid_parameter_rule()?;
        let v = self.variable(name);
        assert_eq!((v.len, v.start.len()), (1, 1), "{name} is a scalar");
        Some((v.vr, v.start[0], bad))
    }

    /// Another FMU of the project ([`Kind::other_identifier`]).
    pub fn other(&self) -> &'static Fmu {
        fmu_named(&self.kind.other_identifier(self.robot.as_deref()))
    }

    pub fn resource_path_ptr(&self) -> *const c_char {
        self.resource_path
            .as_ref()
            .map_or(std::ptr::null(), |c| c.as_ptr())
    }

    /// The `<LogCategories>` of the packaged model description.
    pub fn declared_categories(&self) -> Vec<String> {
        crate::categories_of(&self.model_description)
    }
}

/// The FMI 3 log callback: records the message in the [`LogSink`] the environment points
/// to. FMI 3 passes no instance name and no format: [`Message::instance`] and
/// [`Message::fmt`] are empty.
unsafe extern "C" fn record(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    if environment.is_null() {
        return;
    }
    // SAFETY: the environment is the LogSink the instance was created with, alive for
    // the instance's lifetime; the strings are NUL-terminated (FMI 3.0 §2.3.1).
    unsafe {
        let sink = &*(environment as *const LogSink);
        let m = Message {
            instance: String::new(),
            status,
            category: crate::text(category),
            fmt: String::new(),
            text: crate::text(message),
        };
        sink.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(m);
    }
}

/// The recording log callback, for fmi3InstantiateCoSimulation.
pub fn logger() -> sys::fmi3LogMessageCallback {
    Some(record)
}

/// What fmi3DoStep writes to its output arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutputs {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// One FMI 3 Co-Simulation instance, freed on drop.
pub struct Instance {
    pub fmu: &'static Fmu,
    pub c: fmi3Instance,
    pub log: Box<LogSink>,
    pub name: String,
}

// SAFETY: as for the FMI 2 [`crate::Instance`].
unsafe impl Send for Instance {}

impl Instance {
    /// Instantiates `fmu` for Co-Simulation; panics if that fails.
    pub fn new(fmu: &'static Fmu, name: &str, logging_on: bool) -> Instance {
        let log = Box::<LogSink>::default();
        let c = instantiate(fmu, name, fmu.token.as_ptr(), logging_on, &log);
        assert!(
            !c.is_null(),
            "fmi3InstantiateCoSimulation of {} returned NULL: {:?}",
            fmu.identifier,
            log.messages()
        );
        Instance {
            fmu,
            c,
            log,
            name: name.into(),
        }
    }

    pub fn api(&self) -> &'static Api {
        &self.fmu.api
    }

    /// Frees the instance now.
    pub fn free(mut self) {
        self.free_now();
    }

    fn free_now(&mut self) {
        if !self.c.is_null() {
            // SAFETY: our instance, not freed yet.
            unsafe { (self.fmu.api.fmi3FreeInstance)(self.c) };
            self.c = std::ptr::null_mut();
        }
    }

    pub fn messages(&self) -> Vec<Message> {
        self.log.messages()
    }
    pub fn clear_log(&self) {
        self.log.clear()
    }
    pub fn texts(&self) -> Vec<String> {
        self.messages().into_iter().map(|m| m.text).collect()
    }
    /// Panics unless every message has a declared category and names no FMI 2 function,
    /// state or argument (the FMI 3 words of src/fmi3/names.rs).
    pub fn assert_log_well_formed(&self) {
        let declared = self.fmu.declared_categories();
        for m in self.messages() {
            assert!(declared.contains(&m.category), "undeclared category: {m:?}");
            for fmi2 in ["fmi2", "StepComplete", "StepFailed", "fmuGUID", "(vr "] {
                assert!(!m.text.contains(fmi2), "an FMI 2 word {fmi2:?}: {m:?}");
            }
        }
    }

    /// fmi3EnterInitializationMode(no tolerance, start, stop).
    pub fn enter(&self, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: our instance.
        unsafe {
            (self.api().fmi3EnterInitializationMode)(
                self.c,
                false,
                0.0,
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn exit(&self) -> u32 {
        // SAFETY: our instance.
        unsafe { (self.api().fmi3ExitInitializationMode)(self.c) }
    }
    pub fn terminate(&self) -> u32 {
        // SAFETY: our instance.
        unsafe { (self.api().fmi3Terminate)(self.c) }
    }
    pub fn reset(&self) -> u32 {
        // SAFETY: our instance.
        unsafe { (self.api().fmi3Reset)(self.c) }
    }
    /// fmi3DoStep and its output arguments.
    pub fn step_outputs(&self, t: f64, h: f64) -> (u32, StepOutputs) {
        let mut o = StepOutputs {
            event_handling_needed: true,
            terminate_simulation: true,
            early_return: true,
            last_successful_time: f64::NAN,
        };
        // SAFETY: our instance, four writable outputs.
        let s = unsafe {
            (self.api().fmi3DoStep)(
                self.c,
                t,
                h,
                true,
                &mut o.event_handling_needed,
                &mut o.terminate_simulation,
                &mut o.early_return,
                &mut o.last_successful_time,
            )
        };
        (s, o)
    }
    pub fn step(&self, t: f64, h: f64) -> u32 {
        self.step_outputs(t, h).0
    }
    /// enter(t0) + exit, each asserted OK.
    pub fn initialize(&self, t0: f64) {
        assert_eq!(self.enter(t0, None), OK, "{:?}", self.texts());
        assert_eq!(self.exit(), OK, "{:?}", self.texts());
    }

    /// fmi3GetFloat64 of `vrs` with `n` values (NaN where nothing was written).
    pub fn get_f64_n(&self, vrs: &[u32], n: usize) -> (u32, Vec<f64>) {
        let mut v = vec![f64::NAN; n];
        // SAFETY: arrays of the lengths passed.
        let s = unsafe {
            (self.api().fmi3GetFloat64)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n)
        };
        (s, v)
    }
    /// fmi3GetFloat64 of every element of `vrs`, asserted OK.
    pub fn get_f64(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_f64_n(vrs, self.fmu.n_values(vrs));
        assert_eq!(s, OK, "fmi3GetFloat64 {vrs:?}: {:?}", self.texts());
        v
    }
    pub fn set_f64(&self, vrs: &[u32], values: &[f64]) -> u32 {
        // SAFETY: arrays of the lengths passed.
        unsafe {
            (self.api().fmi3SetFloat64)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    pub fn get_i32_n(&self, vrs: &[u32], n: usize) -> (u32, Vec<i32>) {
        let mut v = vec![i32::MIN; n];
        // SAFETY: arrays of the lengths passed.
        let s = unsafe {
            (self.api().fmi3GetInt32)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), n)
        };
        (s, v)
    }
    pub fn set_i32(&self, vrs: &[u32], values: &[i32]) -> u32 {
        // SAFETY: arrays of the lengths passed.
        unsafe {
            (self.api().fmi3SetInt32)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> u32 {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: nCategories strings.
        unsafe { (self.api().fmi3SetDebugLogging)(self.c, on, ptrs.len(), ptrs.as_ptr()) }
    }

    /// fmi3GetFMUState into a new state, asserted OK.
    pub fn get_state(&self) -> fmi3FMUState {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: our instance, a NULL state to allocate.
        let st = unsafe { (self.api().fmi3GetFMUState)(self.c, &mut s) };
        assert_eq!(st, OK, "fmi3GetFMUState: {:?}", self.texts());
        assert!(!s.is_null());
        s
    }
    pub fn set_state(&self, s: fmi3FMUState) -> u32 {
        // SAFETY: any state pointer is checked against the instance's list.
        unsafe { (self.api().fmi3SetFMUState)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi3FMUState) -> u32 {
        // SAFETY: as above.
        unsafe { (self.api().fmi3FreeFMUState)(self.c, s) }
    }
    /// fmi3SerializedFMUStateSize + fmi3SerializeFMUState, asserted OK.
    pub fn serialize(&self, s: fmi3FMUState) -> Vec<u8> {
        crate::serialized(
            // SAFETY: our instance; any state pointer is checked by the FMU.
            |size| unsafe { (self.api().fmi3SerializedFMUStateSize)(self.c, s, size) },
            // SAFETY: a buffer of the length passed.
            |bytes| unsafe {
                (self.api().fmi3SerializeFMUState)(self.c, s, bytes.as_mut_ptr(), bytes.len())
            },
            OK,
            || self.texts(),
        )
    }
    /// fmi3DeserializeFMUState into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi3FMUState, u32> {
        let mut s: fmi3FMUState = std::ptr::null_mut();
        // SAFETY: `bytes.len()` readable bytes.
        let st = unsafe {
            (self.api().fmi3DeserializeFMUState)(self.c, bytes.as_ptr(), bytes.len(), &mut s)
        };
        crate::deserialized(st, s, OK)
    }
    /// Everything the instance holds, as the serialized bytes of a fresh FMU state (see
    /// the FMI 2 [`crate::Instance::snapshot`]).
    pub fn snapshot(&self) -> Vec<u8> {
        let mut s = self.get_state();
        let bytes = self.serialize(s);
        assert_eq!(self.free_state(&mut s), OK);
        assert!(s.is_null(), "fmi3FreeFMUState sets the state to NULL");
        bytes
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        self.free_now();
    }
}

/// fmi3InstantiateCoSimulation of `fmu` with `token`, logging into `log` (no event mode,
/// no early return, no intermediate update); the instance or NULL.
pub fn instantiate(
    fmu: &Fmu,
    name: &str,
    token: *const c_char,
    logging_on: bool,
    log: &LogSink,
) -> fmi3Instance {
    let cname = CString::new(name).unwrap();
    // SAFETY: valid strings for the call; the environment outlives the instance.
    unsafe {
        (fmu.api.fmi3InstantiateCoSimulation)(
            cname.as_ptr(),
            token,
            fmu.resource_path_ptr(),
            false,
            logging_on,
            false,
            false,
            std::ptr::null(),
            0,
            log as *const LogSink as fmi3InstanceEnvironment,
            logger(),
            None,
        )
    }
}

/// The FMU's `fmi3GetVersion`.
pub fn version(fmu: &Fmu) -> String {
    // SAFETY: a static NUL-terminated string.
    unsafe { CStr::from_ptr((fmu.api.fmi3GetVersion)()) }
        .to_string_lossy()
        .into_owned()
}

/// A closed loop of a controller and a plant through FMI 3, coupled by variable names
/// array by array as [`crate::ClosedLoop`] couples scalars: the controller samples the
/// plant's theta, theta_dot, x, x_dot; the plant holds the controller's u over the step;
/// the plant's `max_substep` is h.
pub struct ClosedLoop {
    pub ctrl: Instance,
    pub plant: Instance,
    pub h: f64,
    pub k: u64,
    /// Float64 parameters set before initialization: (vr, values).
    pub ctrl_parameters: Vec<(u32, Vec<f64>)>,
    pub plant_parameters: Vec<(u32, Vec<f64>)>,
    /// Plant outputs and the controller inputs they feed, in the same order.
    measured: (Vec<u32>, Vec<u32>),
    /// Controller u and the plant's u.
    actuated: (Vec<u32>, Vec<u32>),
    ctrl_outputs: Vec<u32>,
    plant_outputs: Vec<u32>,
}

impl ClosedLoop {
    pub const H: f64 = 1e-4;

    /// Fresh instances of a pair (instantiated, not initialized), at their defaults.
    pub fn of(ctrl: &'static Fmu, plant: &'static Fmu, name: &str) -> ClosedLoop {
        let c = Instance::new(ctrl, &format!("{name}.controller"), false);
        let p = Instance::new(plant, &format!("{name}.plant"), false);
        let names = |names: &[&str], f: &Fmu| names.iter().flat_map(|n| f.vector(n)).collect();
        let measurements = ["theta", "theta_dot", "x", "x_dot"];
        ClosedLoop {
            h: Self::H,
            k: 0,
            ctrl_parameters: Vec::new(),
            plant_parameters: vec![(plant.vr("max_substep"), vec![Self::H])],
            measured: (names(&measurements, plant), names(&measurements, ctrl)),
            actuated: (names(&["u"], ctrl), names(&["u"], plant)),
            ctrl_outputs: ctrl.vrs_of(Causality::Output, BaseType::Real),
            plant_outputs: plant.vrs_of(Causality::Output, BaseType::Real),
            ctrl: c,
            plant: p,
        }
    }

    /// Initialization of both (plant first, its initial outputs to the controller).
    pub fn initialize(&mut self) {
        self.k = 0;
        for (inst, params) in [
            (&self.plant, &self.plant_parameters),
            (&self.ctrl, &self.ctrl_parameters),
        ] {
            for (vr, v) in params.iter() {
                assert_eq!(inst.set_f64(&[*vr], v), OK, "{:?}", inst.texts());
            }
            assert_eq!(inst.enter(0.0, None), OK);
        }
        assert_eq!(self.plant.exit(), OK, "{:?}", self.plant.texts());
        self.measure();
        assert_eq!(self.ctrl.exit(), OK, "{:?}", self.ctrl.texts());
    }

    fn measure(&self) {
        let y = self.plant.get_f64(&self.measured.0);
        assert_eq!(self.ctrl.set_f64(&self.measured.1, &y), OK);
    }

    /// One communication step of both; returns every output of both (bit patterns).
    pub fn step(&mut self) -> Vec<u64> {
        let t = self.k as f64 * self.h;
        self.measure();
        for (inst, what) in [(&self.ctrl, "controller"), (&self.plant, "plant")] {
            if what == "plant" {
                let u = self.ctrl.get_f64(&self.actuated.0);
                assert_eq!(self.plant.set_f64(&self.actuated.1, &u), OK);
            }
            let s = inst.step(t, self.h);
            assert!(
                s == OK || s == WARNING,
                "{} step at {t}: {} {:?}",
                inst.fmu.identifier,
                status_name(s),
                inst.texts()
            );
        }
        self.k += 1;
        let c = self.ctrl.get_f64(&self.ctrl_outputs);
        let p = self.plant.get_f64(&self.plant_outputs);
        c.iter().chain(p.iter()).map(|v| v.to_bits()).collect()
    }

    /// `n` steps; the outputs after each.
    pub fn run(&mut self, n: usize) -> Vec<Vec<u64>> {
        (0..n).map(|_| self.step()).collect()
    }
}
