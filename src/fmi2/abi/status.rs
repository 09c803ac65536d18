//! `fmi2GetStatus` and its typed variants.

use std::ffi::c_void;

use super::component::with_instance;
use super::null_argument;
use super::sys::{fmi2Boolean, fmi2Component, fmi2Real, fmi2Status};
use crate::fmi2::instance::Status;
use crate::fmi2::model::Model;

/// `fmi2GetStatus`, `fmi2GetIntegerStatus`, `fmi2GetStringStatus`: no such status.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    function: &'static str,
    kind: u32,
    value: *mut c_void,
) -> fmi2Status {
    with_instance::<M>(c, function, |comp| {
        if value.is_null() {
            return null_argument(&mut comp.instance, function, "value");
        }
        comp.instance.get_status(function, kind)
    })
}

/// `fmi2GetRealStatus`.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: u32,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetRealStatus", |comp| {
        if value.is_null() {
            return null_argument(&mut comp.instance, "fmi2GetRealStatus", "value");
        }
        match comp.instance.get_real_status(kind) {
            Ok(v) => {
                // SAFETY: checked non-NULL; the master provides the storage.
                unsafe { *value = v };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// `fmi2GetBooleanStatus`.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: u32,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetBooleanStatus", |comp| {
        if value.is_null() {
            return null_argument(&mut comp.instance, "fmi2GetBooleanStatus", "value");
        }
        match comp.instance.get_boolean_status(kind) {
            Ok(v) => {
                // SAFETY: checked non-NULL.
                unsafe { *value = v as fmi2Boolean };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}
