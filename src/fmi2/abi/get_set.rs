//! `fmi2Get*` / `fmi2Set*`: value references and values as slices, to the instance.

use std::ffi::c_void;

use super::component::with_instance;
use super::sys::{
    fmi2Boolean, fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2ValueReference,
};
use super::{null_argument, slice, slice_mut};
use crate::fmi2::model::Model;

macro_rules! get_set {
    ($get:ident, $set:ident, $t:ty, $get_name:literal, $set_name:literal, $iget:ident, $iset:ident) => {
        #[doc = concat!("`", $get_name, "`.")]
        ///
        /// # Safety
        /// `vr` and `values` point to `n` elements (or may be NULL when `n == 0`).
        pub unsafe fn $get<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            values: *mut $t,
        ) -> fmi2Status {
            with_instance::<M>(c, $get_name, |comp| {
                // SAFETY: per the contract above.
                let (Some(vrs), Some(values)) =
                    (unsafe { slice(vr, n) }, unsafe { slice_mut(values, n) })
                else {
                    return null_argument(
                        &mut comp.instance,
                        $get_name,
                        "vr or value with nvr > 0",
                    );
                };
                comp.instance.$iget(vrs, values)
            })
        }

        #[doc = concat!("`", $set_name, "`.")]
        ///
        /// # Safety
        /// `vr` and `values` point to `n` elements (or may be NULL when `n == 0`).
        pub unsafe fn $set<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            values: *const $t,
        ) -> fmi2Status {
            with_instance::<M>(c, $set_name, |comp| {
                // SAFETY: per the contract above.
                let (Some(vrs), Some(values)) =
                    (unsafe { slice(vr, n) }, unsafe { slice(values, n) })
                else {
                    return null_argument(
                        &mut comp.instance,
                        $set_name,
                        "vr or value with nvr > 0",
                    );
                };
                comp.instance.$iset(vrs, values)
            })
        }
    };
}

get_set!(
    get_real,
    set_real,
    fmi2Real,
    "fmi2GetReal",
    "fmi2SetReal",
    get_real,
    set_real
);
get_set!(
    get_integer,
    set_integer,
    fmi2Integer,
    "fmi2GetInteger",
    "fmi2SetInteger",
    get_integer,
    set_integer
);
get_set!(
    get_boolean,
    set_boolean,
    fmi2Boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    get_boolean,
    set_boolean
);

/// `fmi2GetString` / `fmi2SetString` (no String variables).
///
/// # Safety
/// `vr` points to `n` elements (or may be NULL when `n == 0`); `values` is not read.
pub unsafe fn string_access<M: Model>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *const c_void,
) -> fmi2Status {
    with_instance::<M>(c, function, |comp| {
        // SAFETY: per the contract above.
        let Some(vrs) = (unsafe { slice(vr, n) }) else {
            return null_argument(&mut comp.instance, function, "vr with nvr > 0");
        };
        if n > 0 && values.is_null() {
            return null_argument(&mut comp.instance, function, "value with nvr > 0");
        }
        comp.instance.string_access(function, vrs)
    })
}
