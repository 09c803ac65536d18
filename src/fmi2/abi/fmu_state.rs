//! The FMU-state functions. A state pointer the master passes is dereferenced only if it
//! is in the instance's list of the states it handed out and has not freed.

use super::component::{with_instance, Component};
use super::sys::{fmi2Byte, fmi2Component, fmi2FMUstate, fmi2Status};
use super::{null_argument, slice, slice_mut};
use crate::fmi2::instance::{Snapshot, Status};
use crate::fmi2::model::Model;

impl<M: Model> Component<M> {
    /// The state behind `p`, if this instance handed it out and has not freed it.
    fn own_state(&mut self, p: fmi2FMUstate) -> Option<*mut Snapshot<M>> {
        let p = p as *mut Snapshot<M>;
        self.states.contains(&p).then_some(p)
    }

    fn foreign_state(&mut self, function: &str) -> Status {
        self.instance.error(&format!(
            "{function}: the FMU state is not one this instance created (or it was freed)"
        ))
    }

    fn keep(&mut self, snapshot: Snapshot<M>) -> fmi2FMUstate {
        let p = Box::into_raw(Box::new(snapshot));
        self.states.push(p);
        p as fmi2FMUstate
    }
}

/// `fmi2GetFMUstate`.
///
/// # Safety
/// `state` is NULL or points to an `fmi2FMUstate` (NULL or one from this instance).
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return null_argument(&mut comp.instance, "fmi2GetFMUstate", "FMUstate");
        }
        // SAFETY: checked non-NULL.
        let current = unsafe { *state };
        if current.is_null() {
            match comp.instance.get_fmu_state(None) {
                Ok(Some(snapshot)) => {
                    let p = comp.keep(snapshot);
                    // SAFETY: checked non-NULL.
                    unsafe { *state = p };
                    Status::Ok
                }
                Ok(None) => Status::Ok,
                Err(s) => s,
            }
        } else {
            let Some(p) = comp.own_state(current) else {
                return comp.foreign_state("fmi2GetFMUstate");
            };
            comp.serialized = None;
            // SAFETY: p is in our list of live states.
            match comp.instance.get_fmu_state(Some(unsafe { &mut *p })) {
                Ok(_) => Status::Ok,
                Err(s) => s,
            }
        }
    })
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `state` is any pointer; only one from this instance is dereferenced.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetFMUstate", |comp| {
        if let Err(s) = comp.instance.check_fmu_state_call("fmi2SetFMUstate") {
            return s;
        }
        let Some(p) = comp.own_state(state) else {
            return comp.foreign_state("fmi2SetFMUstate");
        };
        // SAFETY: p is in our list of live states.
        let snapshot = unsafe { &*p };
        comp.instance.set_fmu_state(snapshot)
    })
}

/// `fmi2FreeFMUstate`: a NULL state is a no-op.
///
/// # Safety
/// `state` is NULL or points to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2FreeFMUstate", |comp| {
        if let Err(s) = comp.instance.check_fmu_state_call("fmi2FreeFMUstate") {
            return s;
        }
        // SAFETY: checked for NULL before reading.
        if state.is_null() || unsafe { *state }.is_null() {
            return Status::Ok;
        }
        // SAFETY: non-NULL.
        let Some(p) = comp.own_state(unsafe { *state }) else {
            return comp.foreign_state("fmi2FreeFMUstate");
        };
        comp.states.retain(|&q| q != p);
        if comp.serialized.as_ref().is_some_and(|(q, _)| *q == p) {
            comp.serialized = None;
        }
        // SAFETY: p came from Box::into_raw and is now out of the list.
        drop(unsafe { Box::from_raw(p) });
        // SAFETY: non-NULL.
        unsafe { *state = std::ptr::null_mut() };
        Status::Ok
    })
}

fn serialized_bytes<M: Model>(
    comp: &mut Component<M>,
    function: &str,
    state: fmi2FMUstate,
) -> Result<usize, Status> {
    comp.instance.check_fmu_state_call(function)?;
    let Some(p) = comp.own_state(state) else {
        return Err(comp.foreign_state(function));
    };
    if comp.serialized.as_ref().is_some_and(|(q, _)| *q == p) {
        return Ok(comp.serialized.as_ref().map_or(0, |(_, b)| b.len()));
    }
    // SAFETY: p is in our list of live states.
    match comp.instance.serialize(unsafe { &*p }) {
        Ok(bytes) => {
            let n = bytes.len();
            comp.serialized = Some((p, bytes));
            Ok(n)
        }
        Err(message) => Err(comp.instance.error(&format!("{function}: {message}"))),
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `size` is NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SerializedFMUstateSize", |comp| {
        if size.is_null() {
            return null_argument(&mut comp.instance, "fmi2SerializedFMUstateSize", "size");
        }
        match serialized_bytes(comp, "fmi2SerializedFMUstateSize", state) {
            Ok(n) => {
                // SAFETY: checked non-NULL.
                unsafe { *size = n };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `bytes` is NULL or points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SerializeFMUstate", |comp| {
        let n = match serialized_bytes(comp, "fmi2SerializeFMUstate", state) {
            Ok(n) => n,
            Err(s) => return s,
        };
        if size < n {
            return comp.instance.error(&format!(
                "fmi2SerializeFMUstate: the buffer has {size} bytes, the state needs {n} \
                 (ask fmi2SerializedFMUstateSize)"
            ));
        }
        // SAFETY: the master provides `size` bytes.
        let Some(out) = (unsafe { slice_mut(bytes as *mut u8, n) }) else {
            return null_argument(
                &mut comp.instance,
                "fmi2SerializeFMUstate",
                "serializedState",
            );
        };
        if let Some((_, data)) = &comp.serialized {
            out.copy_from_slice(data);
        }
        Status::Ok
    })
}

/// `fmi2DeSerializeFMUstate`.
///
/// # Safety
/// `bytes` points to `size` readable bytes; `state` is NULL or points to an `fmi2FMUstate`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DeSerializeFMUstate", |comp| {
        if let Err(s) = comp
            .instance
            .check_fmu_state_call("fmi2DeSerializeFMUstate")
        {
            return s;
        }
        if state.is_null() {
            return null_argument(&mut comp.instance, "fmi2DeSerializeFMUstate", "FMUstate");
        }
        // SAFETY: the master provides `size` bytes.
        let Some(data) = (unsafe { slice(bytes as *const u8, size) }) else {
            return null_argument(
                &mut comp.instance,
                "fmi2DeSerializeFMUstate",
                "serializedState",
            );
        };
        let snapshot = match comp.instance.deserialize(data) {
            Ok(s) => s,
            Err(message) => {
                return comp
                    .instance
                    .error(&format!("fmi2DeSerializeFMUstate: {message}"))
            }
        };
        // SAFETY: checked non-NULL.
        let current = unsafe { *state };
        if current.is_null() {
            let p = comp.keep(snapshot);
            // SAFETY: checked non-NULL.
            unsafe { *state = p };
        } else {
            let Some(p) = comp.own_state(current) else {
                return comp.foreign_state("fmi2DeSerializeFMUstate");
            };
            comp.serialized = None;
            // SAFETY: p is in our list of live states.
            unsafe { *p = snapshot };
        }
        Status::Ok
    })
}
