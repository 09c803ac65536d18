//! What an `fmi2Component` points to, its creation and destruction, and the guard every
//! other call runs in: the pointer is looked up in the [`registry`](super::registry)
//! before it is dereferenced, and panics are caught.

use std::any::TypeId;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::logger::LoggerTarget;
use super::registry;
use super::sys::{
    self, fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Status, fmi2String, fmi2Type,
};
use super::{status, string};
use crate::fmi2::instance::{Instance, Sink, Snapshot, Status};
use crate::fmi2::model::Model;
use crate::fmi2::resources::resource_dir;

/// What an `fmi2Component` points to.
pub struct Component<M: Model> {
    pub(crate) instance: Instance<M>,
    /// FMU states handed out by this instance and not freed yet: a pointer the master
    /// passes back is dereferenced only if it is in this list.
    pub(super) states: Vec<*mut Snapshot<M>>,
    /// The last serialization, reused by `fmi2SerializeFMUstate` after
    /// `fmi2SerializedFMUstateSize`.
    pub(super) serialized: Option<(*mut Snapshot<M>, Vec<u8>)>,
    /// The value references of one get or set call, expanded from FMI 3 array variables
    /// to the table's scalars (src/fmi3/abi.rs); sized once, so no call allocates.
    pub(crate) scratch: Vec<u32>,
}

/// A new live component holding `instance`: boxed and recorded in the registry (both
/// `fmi2Instantiate` and `fmi3InstantiateCoSimulation` end here).
pub(crate) fn register<M: Model>(instance: Instance<M>) -> *mut std::ffi::c_void {
    let scalars = instance
        .info()
        .variables
        .iter()
        .map(|v| v.len)
        .sum::<usize>();
    let c = Box::into_raw(Box::new(Component {
        instance,
        states: Vec::new(),
        serialized: None,
        scratch: Vec::with_capacity(scalars),
    }));
    registry::insert(c as usize, TypeId::of::<M>());
    c as *mut std::ffi::c_void
}

/// Runs `f` with panics caught; a panic is logged through the instance (if any) and
/// moves it to `fatal`.
fn guarded<M: Model, R>(c: fmi2Component, on_panic: R, f: impl FnOnce() -> R) -> R {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            // SAFETY: same pointer the call was made with; only state and logger are used.
            if let Some(component) = unsafe { component::<M>(c) } {
                let _ = catch_unwind(AssertUnwindSafe(|| {
                    component
                        .instance
                        .fatal(&format!("internal error (panic): {what}"))
                }));
            }
            on_panic
        }
    }
}

/// The component behind `c`, if `c` is a live component of this library: the pointer is
/// looked up in the [`registry`] before anything behind it is read.
///
/// # Safety
/// No other reference to the component may be alive (the master calls one instance from
/// one thread at a time, FMI 2.0.5 §2.1.5).
unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if !registry::contains(c as usize, TypeId::of::<M>()) {
        return None;
    }
    // SAFETY: a live component of model type M, so a `Box<Component<M>>` from
    // `instantiate`, not freed (fmi2FreeInstance removes it first).
    Some(unsafe { &mut *(c as *mut Component<M>) })
}

/// Runs `f` on the instance behind `c`; a NULL or foreign component is `fmi2Error`.
pub(crate) fn with_instance<M: Model>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Component<M>) -> Status,
) -> fmi2Status {
    guarded::<M, _>(c, status(Status::Fatal), || {
        // SAFETY: the master passes what fmi2Instantiate returned (or garbage we refuse).
        match unsafe { component::<M>(c) } {
            Some(component) => {
                component.instance.trace(|| function.to_string());
                status(f(component))
            }
            None => status(Status::Error),
        }
    })
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Pointer arguments as in FMI 2.0.5 §2.1.5.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: the struct is valid during this call; it is copied (checklist 6).
        let callbacks = unsafe { *functions };
        // SAFETY: NULL or NUL-terminated, per the standard.
        let name = unsafe { string(instance_name) };
        let guid = unsafe { string(fmu_guid) };
        let log_name = CString::new(name.unwrap_or("?")).unwrap_or_default();
        let sink: Sink = match callbacks.logger {
            Some(logger) => LoggerTarget {
                logger,
                environment: callbacks.componentEnvironment,
                name: log_name,
            }
            .sink(),
            None => Box::new(|_, _, _| {}),
        };
        let mut sink = sink;
        let Some(name) = name else {
            sink(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: instanceName is NULL",
            );
            return std::ptr::null_mut();
        };
        if fmu_type != sys::fmi2Type_fmi2CoSimulation {
            sink(
                Status::Error,
                "logStatusError",
                &format!(
                    "fmi2Instantiate: this FMU supports Co-Simulation only (fmuType = {fmu_type})"
                ),
            );
            return std::ptr::null_mut();
        }
        let Some(guid) = guid else {
            sink(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: fmuGUID is NULL",
            );
            return std::ptr::null_mut();
        };
        if name.is_empty() {
            sink(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: instanceName is empty",
            );
            return std::ptr::null_mut();
        }
        // SAFETY: NULL or NUL-terminated, per the standard.
        let resources = unsafe { string(fmu_resource_location) }.and_then(resource_dir);
        match Instance::<M>::new(name, guid, resources.as_deref(), logging_on != 0, sink) {
            Ok(instance) => register(instance) as fmi2Component,
            Err(_) => std::ptr::null_mut(),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL is a no-op; every FMU state of the instance is freed too.
/// A pointer that is not a live component of this library (already freed, an FMU state,
/// another FMU's component) is left alone: nothing behind it is read or written.
///
/// # Safety
/// Any pointer; only a live component of this library is dereferenced.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // Out of the registry first: from here on no call can reach it.
        if registry::remove(c as usize, TypeId::of::<M>()) {
            // SAFETY: it was live, so it came from Box::into_raw in instantiate and is
            // freed exactly once (remove succeeds once).
            let mut component = unsafe { Box::from_raw(c as *mut Component<M>) };
            for state in component.states.drain(..) {
                // SAFETY: every pointer in the list came from Box::into_raw.
                drop(unsafe { Box::from_raw(state) });
            }
        }
    }));
}
