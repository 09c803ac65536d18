//! The FMI 3.0 Co-Simulation C ABI. Each function converts its pointers and forwards to
//! the shared [`Instance`] through the FMI 2 layer's guard
//! ([`with_instance`]: registry lookup, `catch_unwind`), so the state machine, the
//! argument checks, the FMU state and the logging are the FMI 2 layer's own. What is FMI
//! 3 only is here: instantiation with a log callback and a resource path, the
//! experiment's times given to `fmi3EnterInitializationMode`, array value references
//! ([`super::variables`]), `fmi3DoStep`'s output arguments, and the functions of
//! capabilities this FMU does not declare.

use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub use fmi_sys::fmi3 as sys;
use sys::{
    fmi3Boolean, fmi3Float64, fmi3Instance, fmi3InstanceEnvironment, fmi3Int32,
    fmi3LogMessageCallback, fmi3Status, fmi3String, fmi3ValueReference,
};

use super::names::to_fmi3;
use super::variables::{check_request, entry, expand, variable, TIME_VR};
use crate::fmi2::abi::{
    null_argument, register, slice, slice_mut, status, string, with_instance, Component,
};
use crate::fmi2::instance::{allowed, Instance, Sink, States, Status};
use crate::fmi2::model::Model;
use crate::fmi2::variables::BaseType;

/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The master's `logMessage` callback and its environment.
struct LogTarget {
    callback: unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String),
    environment: fmi3InstanceEnvironment,
}

// The callback and environment are used from whatever thread calls this instance; the
// importer owns that contract (FMI 3.0 §2.2.3).
unsafe impl Send for LogTarget {}

impl LogTarget {
    fn call(&self, status: Status, category: &str, message: &str) {
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(to_fmi3(message).replace('\0', " ")).unwrap_or_default();
        // FMI 3 has no fmi3Pending; the shared layer never logs with it.
        let status = status.min(Status::Fatal) as fmi3Status;
        // SAFETY: the importer gave the callback for this instance; both strings are
        // NUL-terminated and live for the call.
        unsafe {
            (self.callback)(
                self.environment,
                status,
                category.as_ptr(),
                message.as_ptr(),
            )
        }
    }

    fn sink(self) -> Sink {
        Box::new(move |status: Status, category: &str, message: &str| {
            self.call(status, category, message)
        })
    }
}

/// `fmi3InstantiateCoSimulation`. `eventModeUsed` and `earlyReturnAllowed` are accepted
/// and unused: the FMU declares `hasEventMode="false"` and never returns early;
/// `intermediateUpdate` is never called (`providesIntermediateUpdate="false"`).
///
/// # Safety
/// Pointer arguments as in FMI 3.0 §2.3.1.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut sink: Sink = match log_message {
            Some(callback) => LogTarget {
                callback,
                environment: instance_environment,
            }
            .sink(),
            None => Box::new(|_, _, _| {}),
        };
        // SAFETY: NULL or NUL-terminated, per the standard.
        let (name, token) = unsafe { (string(instance_name), string(instantiation_token)) };
        let refuse = |sink: &mut Sink, message: &str| {
            sink(Status::Error, "logStatusError", message);
            std::ptr::null_mut()
        };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse(
                &mut sink,
                "fmi3InstantiateCoSimulation: instanceName is NULL or empty",
            );
        };
        let Some(token) = token else {
            return refuse(
                &mut sink,
                "fmi3InstantiateCoSimulation: instantiationToken is NULL",
            );
        };
        // FMI 3 passes a native path to the resources folder (not a URI as FMI 2 does).
        // SAFETY: NULL or NUL-terminated, per the standard.
        let resources = unsafe { string(resource_path) }
            .filter(|p| !p.is_empty())
            .map(PathBuf::from)
            .filter(|p| p.is_dir());
        match Instance::<M>::new(name, token, resources.as_deref(), logging_on, sink) {
            Ok(instance) => register(instance),
            Err(_) => std::ptr::null_mut(),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange` / `fmi3InstantiateScheduledExecution`: this FMU is
/// Co-Simulation only; the refusal is logged and NULL returned.
pub fn instantiate_other(
    function: &str,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(callback) = log_message {
            let mut sink = LogTarget {
                callback,
                environment: instance_environment,
            }
            .sink();
            sink(
                Status::Error,
                "logStatusError",
                &format!("{function}: this FMU supports Co-Simulation only"),
            );
        }
    }));
    std::ptr::null_mut()
}

/// `fmi3EnterInitializationMode`: FMI 2's `fmi2SetupExperiment` and
/// `fmi2EnterInitializationMode` in one call.
pub fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    with_instance::<M>(c, "fmi3EnterInitializationMode", |comp| {
        let i = &mut comp.instance;
        if let Err(s) = i.check_state(
            "fmi3EnterInitializationMode",
            allowed::ENTER_INITIALIZATION_MODE,
        ) {
            return s;
        }
        match i.setup_experiment(
            tolerance_defined.then_some(tolerance),
            start_time,
            stop_time_defined.then_some(stop_time),
        ) {
            Status::Ok => i.enter_initialization_mode(),
            refused => refused,
        }
    })
}

/// `fmi3DoStep`. The outputs are written whatever the status: no event handling, no
/// early return, `terminateSimulation` when a discarded step says the model cannot go on,
/// and the end of the last successful step.
///
/// # Safety
/// The four output pointers are NULL or writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    with_instance::<M>(c, "fmi3DoStep", |comp| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return null_argument(
                &mut comp.instance,
                "fmi3DoStep",
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime",
            );
        }
        let s = comp
            .instance
            .do_step(current_communication_point, communication_step_size);
        if s == Status::Discard {
            // FMI 3.0.2 §2.2.4, fmi3Discard: "The call was not successful and the FMU is
            // in the same state as before the call. The output argument values are
            // undefined, but the computation may continue. [...] Advanced importers may
            // try alternative approaches to continue the simulation by calling the
            // function with different arguments or calling another function"; §4.2.1,
            // fmi3DoStep: it "can return with fmi3Discard, if the FMU is in the same state
            // as before the call". So the instance stays in Step Mode (FMI 2.0.5 §4.2.3
            // moves to stepFailed instead, which the FMI 2 layer keeps). Unless the model
            // said it cannot go on: then terminateSimulation = true ("the FMU requests to
            // stop the simulation", §4.2.1) and the instance accepts only what ends or
            // rewinds the run (gets, fmi3Terminate, fmi3Reset, the FMU-state functions,
            // fmi3FreeInstance); a further fmi3DoStep or set is refused with that reason.
            comp.instance.continue_after_discard();
        }
        // SAFETY: checked non-NULL; the importer provides the storage.
        unsafe {
            *event_handling_needed = false;
            *early_return = false;
            *terminate_simulation = comp.instance.terminate_requested();
            *last_successful_time = comp.instance.last_successful_time();
        }
        s
    })
}

/// `fmi3GetFloat64`: `nValues` elements for the variables of `vr` (arrays in full).
///
/// # Safety
/// `vr` points to `n_vr` and `values` to `n_values` elements (NULL allowed for 0).
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetFloat64";
    with_instance::<M>(c, F, |comp| {
        // SAFETY: per the contract above.
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, n_vr) }, unsafe {
            slice_mut(values, n_values)
        }) else {
            return null_argument(&mut comp.instance, F, "valueReferences or values");
        };
        if let Err(s) = comp.instance.check_state(F, allowed::GET) {
            return s;
        }
        // The request of every step (Float64 variables, no `time`, nValues right):
        // checked in one pass over the table's entries, then one copy per variable
        // (docs/fmi3.md, the FMI 3 step against the FMI 2 one).
        if comp.instance.real_elements(entries(vrs)) == Some(n_values) {
            comp.instance.get_real_entries(entries(vrs), values);
            return Status::Ok;
        }
        // Otherwise `time` is asked for, or the request is refused with its reason.
        if !vrs.contains(&TIME_VR) {
            if let Err(refused) = check_reals(comp, F, vrs, n_values) {
                return refused;
            }
            comp.instance.get_real_entries(entries(vrs), values);
            return Status::Ok;
        }
        let info = comp.instance.info().clone();
        if let Err(message) = check_request(&info, F, BaseType::Real, vrs, n_values, true) {
            return comp.instance.error(&message);
        }
        let mut at = 0;
        for &one in vrs {
            if one == TIME_VR {
                values[at] = comp.instance.time();
                at += 1;
                continue;
            }
            comp.scratch.clear();
            expand(&info, &[one], &mut comp.scratch);
            let n = comp.scratch.len();
            match comp
                .instance
                .get_real(&comp.scratch, &mut values[at..at + n])
            {
                Status::Ok => at += n,
                refused => return refused,
            }
        }
        Status::Ok
    })
}

/// The Float64 request `vrs` (no `time`) checked, or the logged refusal.
fn check_reals<M: Model>(
    comp: &mut Component<M>,
    function: &str,
    vrs: &[u32],
    n_values: usize,
) -> Result<(), Status> {
    let checked = check_request(
        comp.instance.info(),
        function,
        BaseType::Real,
        vrs,
        n_values,
        false,
    );
    checked.map_err(|message| comp.instance.error(&message))
}

/// The table entries of value references (`time`'s is none: `usize::MAX`).
fn entries(vrs: &[u32]) -> impl Iterator<Item = usize> + Clone + '_ {
    vrs.iter().map(|&vr| entry(vr))
}

/// `fmi3SetFloat64`: all or nothing, as `fmi2SetReal`.
///
/// # Safety
/// `vr` points to `n_vr` and `values` to `n_values` elements (NULL allowed for 0).
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetFloat64";
    with_instance::<M>(c, F, |comp| {
        // SAFETY: per the contract above.
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, n_vr) }, unsafe {
            slice(values, n_values)
        }) else {
            return null_argument(&mut comp.instance, F, "valueReferences or values");
        };
        if let Err(s) = comp.instance.check_state(F, allowed::SET) {
            return s;
        }
        // The request of every step checked in one pass (as in fmi3GetFloat64), then the
        // settability and the copy once per variable.
        if comp.instance.real_elements(entries(vrs)) == Some(n_values) {
            return comp.instance.set_real_entries(F, entries(vrs), values);
        }
        // A refusal, explained.
        match check_reals(comp, F, vrs, n_values) {
            Ok(()) => comp.instance.set_real_entries(F, entries(vrs), values),
            Err(refused) => refused,
        }
    })
}

/// `fmi3GetInt32` (the Enumerations of the table, declared as Int32 with min and max).
///
/// # Safety
/// `vr` points to `n_vr` and `values` to `n_values` elements (NULL allowed for 0).
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetInt32";
    with_instance::<M>(c, F, |comp| {
        // SAFETY: per the contract above.
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, n_vr) }, unsafe {
            slice_mut(values, n_values)
        }) else {
            return null_argument(&mut comp.instance, F, "valueReferences or values");
        };
        if let Err(s) = comp.instance.check_state(F, allowed::GET) {
            return s;
        }
        let info = comp.instance.info().clone();
        if let Err(message) = check_request(&info, F, BaseType::Integer, vrs, n_values, false) {
            return comp.instance.error(&message);
        }
        comp.scratch.clear();
        expand(&info, vrs, &mut comp.scratch);
        comp.instance.get_integer(&comp.scratch, values)
    })
}

/// `fmi3SetInt32`: all or nothing; an Enumeration only takes one of its items.
///
/// # Safety
/// `vr` points to `n_vr` and `values` to `n_values` elements (NULL allowed for 0).
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetInt32";
    with_instance::<M>(c, F, |comp| {
        // SAFETY: per the contract above.
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, n_vr) }, unsafe {
            slice(values, n_values)
        }) else {
            return null_argument(&mut comp.instance, F, "valueReferences or values");
        };
        if let Err(s) = comp.instance.check_state(F, allowed::SET) {
            return s;
        }
        let info = comp.instance.info().clone();
        if let Err(message) = check_request(&info, F, BaseType::Integer, vrs, n_values, false) {
            return comp.instance.error(&message);
        }
        comp.scratch.clear();
        expand(&info, vrs, &mut comp.scratch);
        comp.instance.set_integer(&comp.scratch, values)
    })
}

/// `fmi3GetBoolean` / `fmi3SetBoolean`, element by element (no model of the project has
/// a Boolean variable; the calls still check state, value references and sizes).
///
/// # Safety
/// `vr` points to `n_vr` and `values` to `n_values` elements (NULL allowed for 0);
/// for a set, each byte of `values` is read as 0 = false, anything else = true.
pub unsafe fn boolean_access<M: Model>(
    c: fmi3Instance,
    set: bool,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *mut u8,
    n_values: usize,
) -> fmi3Status {
    let f = if set {
        "fmi3SetBoolean"
    } else {
        "fmi3GetBoolean"
    };
    with_instance::<M>(c, f, |comp| {
        // SAFETY: per the contract above.
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, n_vr) }, unsafe {
            slice_mut(values, n_values)
        }) else {
            return null_argument(&mut comp.instance, f, "valueReferences or values");
        };
        let states = if set { allowed::SET } else { allowed::GET };
        if let Err(s) = comp.instance.check_state(f, states) {
            return s;
        }
        let info = comp.instance.info().clone();
        if let Err(message) = check_request(&info, f, BaseType::Boolean, vrs, n_values, false) {
            return comp.instance.error(&message);
        }
        comp.scratch.clear();
        expand(&info, vrs, &mut comp.scratch);
        let mut wide = [0i32; 1];
        for (k, value) in values.iter_mut().enumerate() {
            let one = [comp.scratch[k]];
            let s = if set {
                comp.instance.set_boolean(&one, &[(*value != 0) as i32])
            } else {
                let s = comp.instance.get_boolean(&one, &mut wide);
                *value = (wide[0] != 0) as u8;
                s
            };
            if s != Status::Ok {
                return s;
            }
        }
        Status::Ok
    })
}

/// A typed get or set of a type no variable of this FMU has (Float32, the other integer
/// types, String, Binary, Clock): allowed with no value reference, an error with any.
///
/// # Safety
/// `vr` points to `n_vr` elements (NULL allowed for 0).
pub unsafe fn no_such_type<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    set: bool,
    vr: *const fmi3ValueReference,
    n_vr: usize,
) -> fmi3Status {
    with_instance::<M>(c, function, |comp| {
        let states = if set { allowed::SET } else { allowed::GET };
        if let Err(s) = comp.instance.check_state(function, states) {
            return s;
        }
        // SAFETY: per the contract above.
        let Some(vrs) = (unsafe { slice(vr, n_vr) }) else {
            return null_argument(&mut comp.instance, function, "valueReferences");
        };
        match vrs.first() {
            None => Status::Ok,
            Some(&one) => {
                let what = match variable(comp.instance.info(), one) {
                    Some(spec) => format!("{} is not of this type", spec.name),
                    None if one == TIME_VR => "time is a Float64".to_string(),
                    None => "no variable has it".to_string(),
                };
                comp.instance.error(&format!(
                    "{function}: value reference {one}: {what} (this FMU has Float64 and \
                     Int32 variables only)"
                ))
            }
        }
    })
}

/// A function of a capability this FMU does not declare: refused in the states where
/// it could be called at all, and always an error.
pub fn unsupported<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    states: States,
    why: &'static str,
) -> fmi3Status {
    with_instance::<M>(c, function, |comp| {
        if let Err(s) = comp.instance.check_state(function, states) {
            return s;
        }
        comp.instance
            .error(&format!("{function} is not supported: {why}"))
    })
}

/// Status of a guarded call, for the export macro.
pub fn ok() -> fmi3Status {
    status(Status::Ok)
}

#[cfg(test)]
mod tests {
    use std::ffi::{c_void, CStr, CString};

    use super::*;
    use crate::fmi2::abi as abi2;
    use crate::fmi3::variables::value_reference;
    use crate::models::controller::Controller;

    /// The log callback: each message appended to the `Vec<String>` the environment
    /// points to (one per test, so parallel tests do not mix their messages).
    unsafe extern "C" fn log(
        env: fmi3InstanceEnvironment,
        status: fmi3Status,
        _category: fmi3String,
        message: fmi3String,
    ) {
        // SAFETY: the environment is the test's Vec, the message a C string.
        let messages = unsafe { &mut *(env as *mut Vec<String>) };
        let text = unsafe { CStr::from_ptr(message) }.to_string_lossy();
        messages.push(format!("{status}: {text}"));
    }

    fn vr_of(name: &str) -> (u32, usize) {
        let info = Controller::interface();
        let k = info.variables.iter().position(|v| v.name == name).unwrap();
        (value_reference(k), info.variables[k].len)
    }

    #[test]
    fn arrays_counts_and_step_outputs_through_the_c_functions() {
        let mut messages: Vec<String> = Vec::new();
        let env = &mut messages as *mut Vec<String> as *mut c_void;
        let name = CString::new("c").unwrap();
        let token = CString::new(crate::fmi2::guid(Controller::interface())).unwrap();
        // SAFETY: valid C strings, a callback of the right type, the environment alive.
        let c = unsafe {
            instantiate_co_simulation::<Controller>(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                env,
                Some(log),
            )
        };
        assert!(!c.is_null());
        assert_eq!(
            enter_initialization_mode::<Controller>(c, false, 0.0, 0.0, false, 0.0),
            0
        );

        let (phi, n) = vr_of("phi_d_hat0");
        assert_eq!(n, 4);
        let expected = Controller::interface().variables[phi as usize - 1].clone();
        let mut values = [0.0; 5];
        // SAFETY: the pointers cover the counts given.
        let ok = unsafe { get_float64::<Controller>(c, &phi, 1, values.as_mut_ptr(), 4) };
        assert_eq!(ok, 0);
        for (i, v) in values[..4].iter().enumerate() {
            assert_eq!(Some(*v), expected.real_start(i));
        }
        for wrong in [3, 5] {
            // SAFETY: as above.
            let s = unsafe { get_float64::<Controller>(c, &phi, 1, values.as_mut_ptr(), wrong) };
            assert_eq!(s, 3);
            assert!(messages.last().unwrap().contains(&format!(
                "fmi3GetFloat64: nValues = {wrong}, but the 1 value references denote 4"
            )));
        }
        let (law, _) = vr_of("law");
        // SAFETY: as above.
        let s = unsafe { set_float64::<Controller>(c, &law, 1, values.as_ptr(), 1) };
        assert_eq!(s, 3);
        assert!(messages
            .last()
            .unwrap()
            .contains("Int32 variable, not a Float64 one"));

        assert_eq!(abi2::exit_initialization_mode::<Controller>(c), 0);
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, -1.0);
        // SAFETY: the four outputs are writable locals.
        let s = unsafe {
            do_step::<Controller>(
                c,
                0.0,
                1e-4,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        assert_eq!(
            (s, event, terminate, early, last),
            (0, false, false, false, 1e-4)
        );
        // SAFETY: NULL outputs are refused before anything is written.
        let s = unsafe {
            do_step::<Controller>(
                c,
                1e-4,
                1e-4,
                std::ptr::null_mut(),
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        assert_eq!(s, 3);
        assert!(messages
            .last()
            .unwrap()
            .contains("fmi3DoStep: eventHandlingNeeded"));
        assert!(messages.iter().all(|m| !m.contains("fmi2")), "{messages:?}");
        // SAFETY: a live instance, freed once.
        unsafe { abi2::free_instance::<Controller>(c) };
    }

    #[test]
    fn a_wrong_token_is_refused_with_the_fmi3_names() {
        let mut messages: Vec<String> = Vec::new();
        let env = &mut messages as *mut Vec<String> as *mut c_void;
        let name = CString::new("c").unwrap();
        let token = CString::new("{not-this-one}").unwrap();
        // SAFETY: as above.
        let c = unsafe {
            instantiate_co_simulation::<Controller>(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                env,
                Some(log),
            )
        };
        assert!(c.is_null());
        assert_eq!(messages.len(), 1);
        assert!(
            messages[0].starts_with("3: fmi3InstantiateCoSimulation: instantiationToken"),
            "{messages:?}"
        );
    }
}
