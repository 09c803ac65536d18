/// Emits the `extern "C"` functions of the FMI 3.0 common and Co-Simulation API for a
/// [`Model`](crate::fmi2::model::Model) type, each checked at compile time against the
/// standard's typedef from `fmi3FunctionTypes.h` (through `fmi-sys`). Invoke once, in the
/// FMU's cdylib crate, beside [`export_fmi2!`](crate::export_fmi2): one binary serves
/// both the FMI 2.0 and the FMI 3.0 archive of the model.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        mod fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use std::ffi::c_char;
            use $crate::fmi2::abi as abi2;
            use $crate::fmi2::instance::allowed;
            use $crate::fmi3::abi;
            use $crate::fmi3::abi::sys::*;
            type M = $model;

            /// A get or set of a type no variable of this FMU has.
            macro_rules! no_such_type {
                ($name:ident, $set:literal, $values:ty) => {
                    #[no_mangle]
                    pub unsafe extern "C" fn $name(
                        c: fmi3Instance,
                        vr: *const fmi3ValueReference,
                        n_vr: usize,
                        _values: $values,
                        _n_values: usize,
                    ) -> fmi3Status {
                        unsafe { abi::no_such_type::<M>(c, stringify!($name), $set, vr, n_vr) }
                    }
                };
            }

            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                abi::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                c: fmi3Instance,
                on: fmi3Boolean,
                n: usize,
                categories: *const fmi3String,
            ) -> fmi3Status {
                unsafe { abi2::set_debug_logging::<M>(c, on as i32, n, categories) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                _name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
            ) -> fmi3Instance {
                abi::instantiate_other("fmi3InstantiateModelExchange", env, log)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: fmi3String,
                token: fmi3String,
                resources: fmi3String,
                _visible: fmi3Boolean,
                logging_on: fmi3Boolean,
                _event_mode_used: fmi3Boolean,
                _early_return_allowed: fmi3Boolean,
                _required_intermediate: *const fmi3ValueReference,
                _n_required_intermediate: usize,
                env: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
                _intermediate_update: fmi3IntermediateUpdateCallback,
            ) -> fmi3Instance {
                unsafe {
                    abi::instantiate_co_simulation::<M>(name, token, resources, logging_on, env, log)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: fmi3String,
                _token: fmi3String,
                _resources: fmi3String,
                _visible: fmi3Boolean,
                _logging_on: fmi3Boolean,
                env: fmi3InstanceEnvironment,
                log: fmi3LogMessageCallback,
                _clock_update: fmi3ClockUpdateCallback,
                _lock: fmi3LockPreemptionCallback,
                _unlock: fmi3UnlockPreemptionCallback,
            ) -> fmi3Instance {
                abi::instantiate_other("fmi3InstantiateScheduledExecution", env, log)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                unsafe { abi2::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterInitializationMode(
                c: fmi3Instance,
                tol_defined: fmi3Boolean,
                tol: fmi3Float64,
                start: fmi3Float64,
                stop_defined: fmi3Boolean,
                stop: fmi3Float64,
            ) -> fmi3Status {
                abi::enter_initialization_mode::<M>(c, tol_defined, tol, start, stop_defined, stop)
            }
            #[no_mangle]
            pub extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                abi2::exit_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3EnterEventMode",
                    allowed::RESET,
                    "hasEventMode=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                abi2::terminate::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                abi2::reset::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                values: *mut fmi3Float64,
                n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::get_float64::<M>(c, vr, n_vr, values, n_values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFloat64(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                values: *const fmi3Float64,
                n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::set_float64::<M>(c, vr, n_vr, values, n_values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                values: *mut fmi3Int32,
                n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::get_int32::<M>(c, vr, n_vr, values, n_values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetInt32(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                values: *const fmi3Int32,
                n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::set_int32::<M>(c, vr, n_vr, values, n_values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                values: *mut fmi3Boolean,
                n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::boolean_access::<M>(c, false, vr, n_vr, values as *mut u8, n_values) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBoolean(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                values: *const fmi3Boolean,
                n_values: usize,
            ) -> fmi3Status {
                // Read as bytes: a C importer's fmi3Boolean is not guaranteed to be 0 or 1.
                unsafe { abi::boolean_access::<M>(c, true, vr, n_vr, values as *mut u8, n_values) }
            }
            no_such_type!(fmi3GetFloat32, false, *mut fmi3Float32);
            no_such_type!(fmi3GetInt8, false, *mut fmi3Int8);
            no_such_type!(fmi3GetUInt8, false, *mut fmi3UInt8);
            no_such_type!(fmi3GetInt16, false, *mut fmi3Int16);
            no_such_type!(fmi3GetUInt16, false, *mut fmi3UInt16);
            no_such_type!(fmi3GetUInt32, false, *mut fmi3UInt32);
            no_such_type!(fmi3GetInt64, false, *mut fmi3Int64);
            no_such_type!(fmi3GetUInt64, false, *mut fmi3UInt64);
            no_such_type!(fmi3GetString, false, *mut fmi3String);
            no_such_type!(fmi3SetFloat32, true, *const fmi3Float32);
            no_such_type!(fmi3SetInt8, true, *const fmi3Int8);
            no_such_type!(fmi3SetUInt8, true, *const fmi3UInt8);
            no_such_type!(fmi3SetInt16, true, *const fmi3Int16);
            no_such_type!(fmi3SetUInt16, true, *const fmi3UInt16);
            no_such_type!(fmi3SetUInt32, true, *const fmi3UInt32);
            no_such_type!(fmi3SetInt64, true, *const fmi3Int64);
            no_such_type!(fmi3SetUInt64, true, *const fmi3UInt64);
            no_such_type!(fmi3SetString, true, *const fmi3String);
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                _sizes: *mut usize,
                _values: *mut fmi3Binary,
                _n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::no_such_type::<M>(c, "fmi3GetBinary", false, vr, n_vr) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetBinary(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                _sizes: *const usize,
                _values: *const fmi3Binary,
                _n_values: usize,
            ) -> fmi3Status {
                unsafe { abi::no_such_type::<M>(c, "fmi3SetBinary", true, vr, n_vr) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                _values: *mut fmi3Clock,
            ) -> fmi3Status {
                unsafe { abi::no_such_type::<M>(c, "fmi3GetClock", false, vr, n_vr) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetClock(
                c: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                _values: *const fmi3Clock,
            ) -> fmi3Status {
                unsafe { abi::no_such_type::<M>(c, "fmi3SetClock", true, vr, n_vr) }
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetNumberOfVariableDependencies(
                c: fmi3Instance,
                _vr: fmi3ValueReference,
                _n: *mut usize,
            ) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3GetNumberOfVariableDependencies",
                    allowed::GET,
                    "providesPerElementDependencies=\"false\" (the dependencies are in \
                     <ModelStructure>)",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetVariableDependencies(
                c: fmi3Instance,
                _dependent: fmi3ValueReference,
                _element_of_dependent: *mut usize,
                _independents: *mut fmi3ValueReference,
                _element_of_independents: *mut usize,
                _kinds: *mut fmi3DependencyKind,
                _n: usize,
            ) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3GetVariableDependencies",
                    allowed::GET,
                    "providesPerElementDependencies=\"false\" (the dependencies are in \
                     <ModelStructure>)",
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3GetFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { abi2::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                unsafe { abi2::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                c: fmi3Instance,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { abi2::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                c: fmi3Instance,
                s: fmi3FMUState,
                size: *mut usize,
            ) -> fmi3Status {
                unsafe { abi2::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                c: fmi3Instance,
                s: fmi3FMUState,
                bytes: *mut fmi3Byte,
                size: usize,
            ) -> fmi3Status {
                unsafe { abi2::serialize_fmu_state::<M>(c, s, bytes as *mut _, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                c: fmi3Instance,
                bytes: *const fmi3Byte,
                size: usize,
                s: *mut fmi3FMUState,
            ) -> fmi3Status {
                unsafe { abi2::deserialize_fmu_state::<M>(c, bytes as *const _, size, s) }
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetDirectionalDerivative(
                c: fmi3Instance,
                _unknowns: *const fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut fmi3Float64,
                _n_sensitivity: usize,
            ) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3GetDirectionalDerivative",
                    allowed::GET_DIRECTIONAL_DERIVATIVE,
                    "providesDirectionalDerivatives=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetAdjointDerivative(
                c: fmi3Instance,
                _unknowns: *const fmi3ValueReference,
                _n_unknowns: usize,
                _knowns: *const fmi3ValueReference,
                _n_knowns: usize,
                _seed: *const fmi3Float64,
                _n_seed: usize,
                _sensitivity: *mut fmi3Float64,
                _n_sensitivity: usize,
            ) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3GetAdjointDerivative",
                    allowed::GET_DIRECTIONAL_DERIVATIVE,
                    "providesAdjointDerivatives=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3EnterConfigurationMode",
                    allowed::RESET,
                    "this FMU has no structural parameters",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3ExitConfigurationMode",
                    allowed::RESET,
                    "this FMU has no structural parameters",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _intervals: *mut fmi3Float64,
                _qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3GetIntervalDecimal", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
                _qualifiers: *mut fmi3IntervalQualifier,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3GetIntervalFraction", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _shifts: *mut fmi3Float64,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3GetShiftDecimal", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *mut fmi3UInt64,
                _resolutions: *mut fmi3UInt64,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3GetShiftFraction", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetIntervalDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _intervals: *const fmi3Float64,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3SetIntervalDecimal", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetIntervalFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3SetIntervalFraction", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetShiftDecimal(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _shifts: *const fmi3Float64,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3SetShiftDecimal", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3SetShiftFraction(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n: usize,
                _counters: *const fmi3UInt64,
                _resolutions: *const fmi3UInt64,
            ) -> fmi3Status {
                abi::unsupported::<M>(c, "fmi3SetShiftFraction", allowed::RESET, "no Clocks")
            }
            #[no_mangle]
            pub extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3EvaluateDiscreteStates",
                    allowed::RESET,
                    "hasEventMode=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3UpdateDiscreteStates(
                c: fmi3Instance,
                _need_update: *mut fmi3Boolean,
                _terminate: *mut fmi3Boolean,
                _nominals_changed: *mut fmi3Boolean,
                _values_changed: *mut fmi3Boolean,
                _next_event_defined: *mut fmi3Boolean,
                _next_event_time: *mut fmi3Float64,
            ) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3UpdateDiscreteStates",
                    allowed::RESET,
                    "hasEventMode=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3EnterStepMode",
                    allowed::RESET,
                    "hasEventMode=\"false\": fmi3ExitInitializationMode enters Step Mode",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi3GetOutputDerivatives(
                c: fmi3Instance,
                _vr: *const fmi3ValueReference,
                _n_vr: usize,
                _orders: *const fmi3Int32,
                _values: *mut fmi3Float64,
                _n_values: usize,
            ) -> fmi3Status {
                abi::unsupported::<M>(
                    c,
                    "fmi3GetOutputDerivatives",
                    allowed::GET_REAL_OUTPUT_DERIVATIVES,
                    "maxOutputDerivativeOrder=\"0\"",
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi3DoStep(
                c: fmi3Instance,
                t: fmi3Float64,
                h: fmi3Float64,
                _no_prior: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean,
                terminate_simulation: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean,
                last_successful_time: *mut fmi3Float64,
            ) -> fmi3Status {
                unsafe {
                    abi::do_step::<M>(
                        c,
                        t,
                        h,
                        event_handling_needed,
                        terminate_simulation,
                        early_return,
                        last_successful_time,
                    )
                }
            }

            // Model Exchange and Scheduled Execution: exported because an FMU exports
            // every function of fmi3Functions.h (importers such as fmpy load them all),
            // refused because this FMU is Co-Simulation only.
            $crate::__fmi3_not_co_simulation!(fmi3EnterContinuousTimeMode);
            $crate::__fmi3_not_co_simulation!(
                fmi3CompletedIntegratorStep,
                no_prior: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean,
                terminate: *mut fmi3Boolean
            );
            $crate::__fmi3_not_co_simulation!(fmi3SetTime, time: fmi3Float64);
            $crate::__fmi3_not_co_simulation!(fmi3SetContinuousStates, x: *const fmi3Float64, n: usize);
            $crate::__fmi3_not_co_simulation!(fmi3GetContinuousStateDerivatives, dx: *mut fmi3Float64, n: usize);
            $crate::__fmi3_not_co_simulation!(fmi3GetEventIndicators, z: *mut fmi3Float64, n: usize);
            $crate::__fmi3_not_co_simulation!(fmi3GetContinuousStates, x: *mut fmi3Float64, n: usize);
            $crate::__fmi3_not_co_simulation!(fmi3GetNominalsOfContinuousStates, x: *mut fmi3Float64, n: usize);
            $crate::__fmi3_not_co_simulation!(fmi3GetNumberOfEventIndicators, n: *mut usize);
            $crate::__fmi3_not_co_simulation!(fmi3GetNumberOfContinuousStates, n: *mut usize);
            $crate::__fmi3_not_co_simulation!(
                fmi3ActivateModelPartition,
                clock: fmi3ValueReference,
                time: fmi3Float64
            );

            // Every signature is the standard's own (fmi3FunctionTypes.h).
            const _: () = {
                let _: fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
                let _: fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
                let _: fmi3SetTimeTYPE = Some(fmi3SetTime);
                let _: fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
                let _: fmi3GetContinuousStateDerivativesTYPE =
                    Some(fmi3GetContinuousStateDerivatives);
                let _: fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
                let _: fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
                let _: fmi3GetNominalsOfContinuousStatesTYPE =
                    Some(fmi3GetNominalsOfContinuousStates);
                let _: fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
                let _: fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
                let _: fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);
                let _: fmi3GetVersionTYPE = Some(fmi3GetVersion);
                let _: fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
                let _: fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
                let _: fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
                let _: fmi3InstantiateScheduledExecutionTYPE =
                    Some(fmi3InstantiateScheduledExecution);
                let _: fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
                let _: fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
                let _: fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
                let _: fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
                let _: fmi3TerminateTYPE = Some(fmi3Terminate);
                let _: fmi3ResetTYPE = Some(fmi3Reset);
                let _: fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
                let _: fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
                let _: fmi3GetInt8TYPE = Some(fmi3GetInt8);
                let _: fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
                let _: fmi3GetInt16TYPE = Some(fmi3GetInt16);
                let _: fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
                let _: fmi3GetInt32TYPE = Some(fmi3GetInt32);
                let _: fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
                let _: fmi3GetInt64TYPE = Some(fmi3GetInt64);
                let _: fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
                let _: fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
                let _: fmi3GetStringTYPE = Some(fmi3GetString);
                let _: fmi3GetBinaryTYPE = Some(fmi3GetBinary);
                let _: fmi3GetClockTYPE = Some(fmi3GetClock);
                let _: fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
                let _: fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
                let _: fmi3SetInt8TYPE = Some(fmi3SetInt8);
                let _: fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
                let _: fmi3SetInt16TYPE = Some(fmi3SetInt16);
                let _: fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
                let _: fmi3SetInt32TYPE = Some(fmi3SetInt32);
                let _: fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
                let _: fmi3SetInt64TYPE = Some(fmi3SetInt64);
                let _: fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
                let _: fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
                let _: fmi3SetStringTYPE = Some(fmi3SetString);
                let _: fmi3SetBinaryTYPE = Some(fmi3SetBinary);
                let _: fmi3SetClockTYPE = Some(fmi3SetClock);
                let _: fmi3GetNumberOfVariableDependenciesTYPE =
                    Some(fmi3GetNumberOfVariableDependencies);
                let _: fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
                let _: fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
                let _: fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
                let _: fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
                let _: fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
                let _: fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
                let _: fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
                let _: fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
                let _: fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
                let _: fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
                let _: fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
                let _: fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
                let _: fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
                let _: fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
                let _: fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
                let _: fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
                let _: fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
                let _: fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
                let _: fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
                let _: fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
                let _: fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
                let _: fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
                let _: fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
                let _: fmi3DoStepTYPE = Some(fmi3DoStep);
            };
        }
    };
}

/// One Model Exchange or Scheduled Execution function for [`export_fmi3!`]: refused, this
/// FMU is Co-Simulation only. (A macro of its own: a repetition inside `export_fmi3!`'s
/// body would be taken as one of `export_fmi3!`.)
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_not_co_simulation {
    ($name:ident $(, $arg:ident : $t:ty)*) => {
        #[no_mangle]
        pub extern "C" fn $name(c: fmi3Instance $(, $arg: $t)*) -> fmi3Status {
            $(let _ = $arg;)*
            abi::unsupported::<M>(
                c,
                stringify!($name),
                allowed::RESET,
                "this FMU is Co-Simulation only",
            )
        }
    };
}
