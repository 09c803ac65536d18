//! The calls of the state machine: logging, setup, initialization, step, termination,
//! reset, and the functions this FMU does not support.

use super::component::with_instance;
use super::sys::{fmi2Boolean, fmi2Component, fmi2Real, fmi2Status, fmi2String};
use super::{null_argument, slice, string};
use crate::fmi2::instance::{self, States, Status};
use crate::fmi2::model::Model;

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// Pointer arguments as in FMI 2.0.5 §2.1.5.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetDebugLogging", |comp| {
        // SAFETY: the master passes n category strings.
        let Some(raw) = (unsafe { slice(categories, n) }) else {
            return null_argument(&mut comp.instance, "fmi2SetDebugLogging", "categories");
        };
        let mut names = Vec::with_capacity(n);
        for &p in raw {
            // SAFETY: each entry is NULL or a C string.
            match unsafe { string(p) } {
                Some(s) => names.push(s),
                None => {
                    return null_argument(&mut comp.instance, "fmi2SetDebugLogging", "a category")
                }
            }
        }
        comp.instance.set_debug_logging(logging_on != 0, &names)
    })
}

/// `fmi2SetupExperiment`.
pub fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetupExperiment", |comp| {
        comp.instance.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )
    })
}

/// `fmi2EnterInitializationMode`.
pub fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2EnterInitializationMode", |comp| {
        comp.instance.enter_initialization_mode()
    })
}

/// `fmi2ExitInitializationMode`.
pub fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2ExitInitializationMode", |comp| {
        comp.instance.exit_initialization_mode()
    })
}

/// `fmi2Terminate`.
pub fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Terminate", |comp| comp.instance.terminate())
}

/// `fmi2Reset`.
pub fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Reset", |comp| comp.instance.reset())
}

/// `fmi2DoStep`.
pub fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DoStep", |comp| {
        comp.instance
            .do_step(current_communication_point, communication_step_size)
    })
}

/// `fmi2CancelStep`: never allowed, no step is ever in progress.
pub fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2CancelStep", |comp| {
        match comp
            .instance
            .check_state("fmi2CancelStep", instance::allowed::CANCEL_STEP)
        {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    })
}

/// A function of the API this FMU does not support (its capability flag is false).
pub fn unsupported<M: Model>(
    c: fmi2Component,
    function: &'static str,
    states: States,
    why: &'static str,
) -> fmi2Status {
    with_instance::<M>(c, function, |comp| {
        if let Err(s) = comp.instance.check_state(function, states) {
            return s;
        }
        comp.instance
            .error(&format!("{function} is not supported: {why}"))
    })
}
