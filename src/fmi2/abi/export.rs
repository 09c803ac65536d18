/// Emits the `extern "C"` functions of the FMI 2.0 common and Co-Simulation API for a
/// [`Model`] type, each checked at compile time against the standard's typedef from
/// `fmi2FunctionTypes.h` (through `fmi-sys`). Invoke once, in the FMU's cdylib crate.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use std::ffi::{c_char, c_void};
            use $crate::fmi2::abi;
            use $crate::fmi2::abi::sys::*;
            use $crate::fmi2::instance::allowed;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                abi::get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                abi::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                unsafe { abi::set_debug_logging::<M>(c, on, n, categories) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe {
                    abi::instantiate::<M>(name, ty, guid, resources, functions, visible, logging_on)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { abi::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                abi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop)
            }
            #[no_mangle]
            pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                abi::enter_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                abi::exit_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                abi::terminate::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                abi::reset::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { abi::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { abi::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { abi::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { abi::string_access::<M>(c, "fmi2GetString", vr, n, v as *const c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { abi::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { abi::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { abi::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { abi::string_access::<M>(c, "fmi2SetString", vr, n, v as *const c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { abi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { abi::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _u: *const fmi2ValueReference,
                _nu: usize,
                _z: *const fmi2ValueReference,
                _nz: usize,
                _du: *const fmi2Real,
                _dz: *mut fmi2Real,
            ) -> fmi2Status {
                abi::unsupported::<M>(
                    c,
                    "fmi2GetDirectionalDerivative",
                    allowed::GET_DIRECTIONAL_DERIVATIVE,
                    "providesDirectionalDerivative=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> fmi2Status {
                abi::unsupported::<M>(
                    c,
                    "fmi2SetRealInputDerivatives",
                    allowed::SET_REAL_INPUT_DERIVATIVES,
                    "canInterpolateInputs=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                abi::unsupported::<M>(
                    c,
                    "fmi2GetRealOutputDerivatives",
                    allowed::GET_REAL_OUTPUT_DERIVATIVES,
                    "maxOutputDerivativeOrder=\"0\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                abi::do_step::<M>(c, t, h, no_prior)
            }
            #[no_mangle]
            pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                abi::cancel_step::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { abi::get_status::<M>(c, "fmi2GetStatus", kind, v as *mut c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { abi::get_real_status::<M>(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { abi::get_status::<M>(c, "fmi2GetIntegerStatus", kind, v as *mut c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { abi::get_boolean_status::<M>(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { abi::get_status::<M>(c, "fmi2GetStringStatus", kind, v as *mut c_void) }
            }

            // Every signature is the standard's own (fmi2FunctionTypes.h).
            const _: () = {
                let _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
                let _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
                let _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
                let _: fmi2InstantiateTYPE = Some(fmi2Instantiate);
                let _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
                let _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
                let _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
                let _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
                let _: fmi2TerminateTYPE = Some(fmi2Terminate);
                let _: fmi2ResetTYPE = Some(fmi2Reset);
                let _: fmi2GetRealTYPE = Some(fmi2GetReal);
                let _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);
                let _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
                let _: fmi2GetStringTYPE = Some(fmi2GetString);
                let _: fmi2SetRealTYPE = Some(fmi2SetReal);
                let _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);
                let _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
                let _: fmi2SetStringTYPE = Some(fmi2SetString);
                let _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
                let _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
                let _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
                let _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
                let _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
                let _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
                let _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
                let _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
                let _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
                let _: fmi2DoStepTYPE = Some(fmi2DoStep);
                let _: fmi2CancelStepTYPE = Some(fmi2CancelStep);
                let _: fmi2GetStatusTYPE = Some(fmi2GetStatus);
                let _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
                let _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
                let _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
                let _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
            };
        }
    };
}
