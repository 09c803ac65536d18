//! The C ABI, the only `unsafe` code of the project. [`export_fmi2!`](crate::export_fmi2)
//! emits every function of the FMI 2.0 common and Co-Simulation API into an FMU's cdylib
//! and forwards each to a generic function here, which checks its pointers, converts them
//! to slices and strings, and calls the safe [`Instance`]. No panic crosses this boundary:
//! each call runs inside `catch_unwind`, and a panic becomes `fmi2Fatal` with a log line.
//!
//! - `registry`: the live components of this library, consulted before a component is
//!   dereferenced;
//! - `component`: what an `fmi2Component` points to, `fmi2Instantiate`,
//!   `fmi2FreeInstance`, and the guard every other call runs in;
//! - `logger`: the master's logger callback;
//! - `lifecycle`: the calls of the state machine (setup, initialization, step, reset);
//! - `get_set`: `fmi2Get*` / `fmi2Set*`;
//! - `status`: `fmi2Get*Status`;
//! - `fmu_state`: `fmi2GetFMUstate` and the other FMU-state functions;
//! - `export`: the [`export_fmi2!`](crate::export_fmi2) macro.

use std::ffi::{c_char, CStr};

pub use fmi_sys::fmi2 as sys;
use sys::{fmi2Status, fmi2String};

use super::instance::{Instance, Status};
use super::model::Model;

mod component;
mod export;
mod fmu_state;
mod get_set;
mod lifecycle;
mod logger;
mod registry;
mod status;

pub use component::{free_instance, instantiate, Component};
pub(crate) use component::{register, with_instance};
pub use fmu_state::*;
pub use get_set::*;
pub use lifecycle::*;
pub use status::*;

pub(crate) fn status(s: Status) -> fmi2Status {
    s as fmi2Status
}

/// A C string argument, or `None` if NULL.
///
/// # Safety
/// `s` must be NULL or point to a NUL-terminated string.
pub(crate) unsafe fn string<'a>(s: fmi2String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: per the contract above.
        Some(
            unsafe { CStr::from_ptr(s) }
                .to_str()
                .unwrap_or("<invalid UTF-8>"),
        )
    }
}

/// `n` elements at `p` as a slice; `None` if `p` is NULL with `n > 0`.
///
/// # Safety
/// `p` must be NULL or point to `n` valid elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: per the contract above.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// `p` must be NULL or point to `n` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: per the contract above.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

pub(crate) fn null_argument(
    instance: &mut Instance<impl Model>,
    function: &str,
    what: &str,
) -> Status {
    instance.error(&format!("{function}: {what} is NULL"))
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}
