//! Argument checks of every FMU (harness `fmus`) through the C ABI (FMI 2.0.5 §2.1,
//! §4.2; checklist items 4-7, 10-12, 15). Design decisions checked here (issue 4):
//! - a refused call (bad argument, unknown value reference, non-settable variable, bad
//!   communication point, h <= 0, a step past the stop time) returns fmi2Error, logs
//!   why, and changes nothing, not even the state;
//! - set is all-or-nothing: one bad value reference and no value is written;
//! - all parameters are fixed: none can be set after initialization;
//! - inputs cannot be set in `instantiated`, parameters can;
//! - errors are logged even with loggingOn = false; loggingOn = true enables every
//!   category but logCalls; fmi2SetDebugLogging honours the declared categories;
//! - every message is passed to the logger as format "%s" plus one string.

use std::ffi::{c_char, CString};
use std::ptr::{null, null_mut};

use adaptive_jacobian_fmu::fmi2::variables::{BaseType, Causality};
use harness::*;
use sys::{fmi2CallbackFunctions, fmi2Component, fmi2FMUstate};

/// fmi2Instantiate with raw arguments; the component (NULL or not) and the messages.
fn instantiate(
    fmu: &Fmu,
    name: *const c_char,
    kind: u32,
    guid: *const c_char,
    with_callbacks: bool,
) -> (fmi2Component, Vec<Message>) {
    let log = LogSink::default();
    let cb = callbacks(&log);
    let functions: *const fmi2CallbackFunctions = if with_callbacks { &cb } else { null() };
    // SAFETY: strings are NULL or NUL-terminated; the callbacks NULL or valid.
    let c = unsafe {
        (fmu.api.fmi2Instantiate)(
            name,
            kind,
            guid,
            fmu.resource_location_ptr(),
            functions,
            0,
            0,
        )
    };
    let messages = log.messages();
    if !c.is_null() {
        // SAFETY: just instantiated.
        unsafe { (fmu.api.fmi2FreeInstance)(c) };
    }
    for m in &messages {
        assert_eq!(m.fmt, "%s", "{m:?}");
    }
    (c, messages)
}

#[test]
fn instantiate_refuses_bad_arguments_with_null() {
    let name = CString::new("args").unwrap();
    let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    for fmu in fmus() {
        let other = fmu.other();
        // The valid call works.
        let (c, m) = instantiate(fmu, name.as_ptr(), CO_SIMULATION, fmu.guid.as_ptr(), true);
        assert!(!c.is_null(), "{m:?}");

        // Wrong GUID (made up, or the other FMU's): NULL and a log line saying why.
        for guid in [wrong.as_ptr(), other.guid.as_ptr()] {
            let (c, m) = instantiate(fmu, name.as_ptr(), CO_SIMULATION, guid, true);
            assert!(c.is_null(), "{}: wrong GUID accepted", fmu.identifier);
            assert!(
                m.iter().any(|m| m.status == ERROR
                    && m.category == "logStatusError"
                    && m.instance == "args"
                    && m.text.contains("GUID")),
                "{m:?}"
            );
        }
        // NULL GUID.
        let (c, m) = instantiate(fmu, name.as_ptr(), CO_SIMULATION, null(), true);
        assert!(c.is_null());
        assert!(m.iter().any(|m| m.status == ERROR), "{m:?}");
        // NULL or empty instance name.
        let (c, m) = instantiate(fmu, null(), CO_SIMULATION, fmu.guid.as_ptr(), true);
        assert!(c.is_null());
        assert!(m.iter().any(|m| m.text.contains("instanceName")), "{m:?}");
        let empty = CString::new("").unwrap();
        let (c, m) = instantiate(fmu, empty.as_ptr(), CO_SIMULATION, fmu.guid.as_ptr(), true);
        assert!(c.is_null());
        assert!(m.iter().any(|m| m.text.contains("instanceName")), "{m:?}");
        // Model Exchange (and a value that is no fmi2Type at all).
        for kind in [MODEL_EXCHANGE, 7] {
            let (c, m) = instantiate(fmu, name.as_ptr(), kind, fmu.guid.as_ptr(), true);
            assert!(c.is_null(), "fmuType {kind} accepted");
            assert!(m.iter().any(|m| m.text.contains("Co-Simulation")), "{m:?}");
        }
        // NULL callbacks: NULL, no crash (nowhere to log).
        let (c, _) = instantiate(fmu, name.as_ptr(), CO_SIMULATION, fmu.guid.as_ptr(), false);
        assert!(c.is_null());
        // Callbacks without a logger: valid (the FMU then logs nowhere).
        let cb = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        for (guid, ok) in [(fmu.guid.as_ptr(), true), (wrong.as_ptr(), false)] {
            // SAFETY: valid arguments.
            let c = unsafe {
                (fmu.api.fmi2Instantiate)(
                    name.as_ptr(),
                    CO_SIMULATION,
                    guid,
                    fmu.resource_location_ptr(),
                    &cb,
                    0,
                    1,
                )
            };
            assert_eq!(!c.is_null(), ok);
            // SAFETY: NULL or just instantiated; a refused call with no logger must not crash.
            unsafe {
                if !c.is_null() {
                    assert_eq!((fmu.api.fmi2DoStep)(c, 0.0, 1e-3, 0), ERROR);
                }
                (fmu.api.fmi2FreeInstance)(c);
            }
        }
    }
}

/// A generated FMU reads its robot (robot.json, robot.urdf) from its resources/ folder at
/// fmi2Instantiate (src/models/robot_resources.rs): without a fmuResourceLocation, or
/// with one where those files are not, it returns NULL and logs why. The paper's FMUs
/// have no resources and accept a NULL location (every other test here passes one).
#[test]
fn generated_fmus_refuse_to_instantiate_without_their_resources() {
    let name = CString::new("res").unwrap();
    let empty = tempfile::tempdir().unwrap();
    let elsewhere = CString::new(adaptive_jacobian_fmu::fmi2::resources::file_uri(
        empty.path(),
    ))
    .unwrap();
    for fmu in fmus().iter().filter(|f| f.robot.is_some()) {
        for (location, words) in [
            (null(), ["resources", "fmuResourceLocation"]),
            (elsewhere.as_ptr(), ["robot.json", ""]),
        ] {
            let log = LogSink::default();
            let cb = callbacks(&log);
            // SAFETY: valid arguments but the location.
            let c = unsafe {
                (fmu.api.fmi2Instantiate)(
                    name.as_ptr(),
                    CO_SIMULATION,
                    fmu.guid.as_ptr(),
                    location,
                    &cb,
                    0,
                    0,
                )
            };
            let m = log.messages();
            assert!(
                c.is_null(),
                "{}: instantiated without its robot",
                fmu.identifier
            );
            assert!(
                m.iter().any(|m| m.status == ERROR
                    && m.category == "logStatusError"
                    && words.iter().all(|w| m.text.contains(w))),
                "{}: no error naming {words:?}: {m:?}",
                fmu.identifier
            );
        }
    }
}

#[test]
fn free_instance_of_null_is_a_noop() {
    for fmu in fmus() {
        // SAFETY: NULL is allowed.
        unsafe { (fmu.api.fmi2FreeInstance)(null_mut()) };
    }
}

/// Every function that takes a component, called with NULL and otherwise valid
/// arguments: fmi2Error, no crash.
#[test]
fn null_component_is_an_error_for_every_function() {
    for fmu in fmus() {
        // SAFETY: NULL is never dereferenced.
        let (results, state) = unsafe { call_every_function(&fmu.api, null_mut()) };
        // Every function of the API but the four that take no component.
        assert_eq!(results.len(), API_FUNCTIONS.len() - 4);
        for (function, s) in results {
            assert_eq!(s, ERROR, "{} {function}(NULL, ...)", fmu.identifier);
        }
        assert!(state.is_null(), "nothing written through a NULL component");
    }
}

/// A component that is not a live one of this FMU: freed (a second fmi2FreeInstance
/// included), the other FMU's, or an FMU state. Each is refused by every function with
/// fmi2Error before anything behind the pointer is read (the live-component registry;
/// `scripts/leak-check` runs the same calls under valgrind, examples/leak_cycles.rs).
#[test]
fn freed_and_foreign_components_are_errors_for_every_function() {
    for fmu in fmus() {
        let foreign = Instance::new(fmu.other(), "foreign", false);
        let owner = stepped(fmu);
        let state = owner.get_state();
        // Freed last: a component allocated after it could get its address (and then be
        // it, docs/design.md).
        let freed = Instance::new(fmu, "freed", false);
        let freed_c = freed.c;
        freed.free();
        for (what, c) in [
            ("a freed component", freed_c),
            ("the other FMU's component", foreign.c),
            ("an FMU state", state as fmi2Component),
        ] {
            // SAFETY: the FMU must refuse these pointers without reading through them.
            let (results, written) = unsafe { call_every_function(&fmu.api, c) };
            for (function, s) in results {
                assert_eq!(s, ERROR, "{} {function}({what}, ...)", fmu.identifier);
            }
            assert!(written.is_null(), "{what}: nothing written");
            // SAFETY: as above; fmi2FreeInstance of such a pointer does nothing.
            unsafe { (fmu.api.fmi2FreeInstance)(c) };
        }
        // The pointers that were refused still work where they belong.
        assert_eq!(
            foreign.step(0.0, 1e-4),
            ERROR,
            "not initialized: refused as usual"
        );
        assert_eq!(owner.set_state(state), OK);
        assert_eq!(
            owner.step(1e-4, 1e-4),
            OK,
            "the state of t = 1e-4 is restored"
        );
    }
}

/// An initialized instance after one step, log cleared.
fn stepped(fmu: &'static Fmu) -> Instance {
    let inst = Instance::new(fmu, "args", false);
    inst.initialize(0.0);
    assert_eq!(inst.step(0.0, 1e-4), OK);
    inst.clear_log();
    inst
}

/// Asserts `status` is fmi2Error with an error log line containing every `words`, then
/// clears the log.
fn assert_refused(inst: &Instance, status: u32, words: &[&str], what: &str) {
    let texts = inst.texts();
    assert_eq!(status, ERROR, "{} {what}: {texts:?}", inst.fmu.identifier);
    inst.assert_log_well_formed();
    assert!(
        inst.messages().iter().any(|m| m.status == ERROR
            && m.category == "logStatusError"
            && words.iter().all(|w| m.text.contains(w))),
        "{} {what}: no error log line with {words:?}: {texts:?}",
        inst.fmu.identifier
    );
    inst.clear_log();
}

#[test]
fn null_arrays_with_nvr_above_zero_are_errors() {
    for fmu in fmus() {
        let inst = stepped(fmu);
        let api = inst.api();
        let c = inst.c;
        let before = inst.snapshot();
        let vr = [0u32];
        let mut real = [7.0];
        let mut int = [7];
        let mut string: [*const c_char; 1] = [null()];
        let cases: [(&str, [u32; 3]); 8] = unsafe {
            // SAFETY: every non-NULL pointer points to one element.
            [
                (
                    "fmi2GetReal",
                    [
                        (api.fmi2GetReal)(c, null(), 1, real.as_mut_ptr()),
                        (api.fmi2GetReal)(c, vr.as_ptr(), 1, null_mut()),
                        (api.fmi2GetReal)(c, null(), 1, null_mut()),
                    ],
                ),
                (
                    "fmi2GetInteger",
                    [
                        (api.fmi2GetInteger)(c, null(), 1, int.as_mut_ptr()),
                        (api.fmi2GetInteger)(c, vr.as_ptr(), 1, null_mut()),
                        (api.fmi2GetInteger)(c, null(), 1, null_mut()),
                    ],
                ),
                (
                    "fmi2GetBoolean",
                    [
                        (api.fmi2GetBoolean)(c, null(), 1, int.as_mut_ptr()),
                        (api.fmi2GetBoolean)(c, vr.as_ptr(), 1, null_mut()),
                        (api.fmi2GetBoolean)(c, null(), 1, null_mut()),
                    ],
                ),
                (
                    "fmi2GetString",
                    [
                        (api.fmi2GetString)(c, null(), 1, string.as_mut_ptr()),
                        (api.fmi2GetString)(c, vr.as_ptr(), 1, null_mut()),
                        (api.fmi2GetString)(c, null(), 1, null_mut()),
                    ],
                ),
                (
                    "fmi2SetReal",
                    [
                        (api.fmi2SetReal)(c, null(), 1, real.as_ptr()),
                        (api.fmi2SetReal)(c, vr.as_ptr(), 1, null()),
                        (api.fmi2SetReal)(c, null(), 1, null()),
                    ],
                ),
                (
                    "fmi2SetInteger",
                    [
                        (api.fmi2SetInteger)(c, null(), 1, int.as_ptr()),
                        (api.fmi2SetInteger)(c, vr.as_ptr(), 1, null()),
                        (api.fmi2SetInteger)(c, null(), 1, null()),
                    ],
                ),
                (
                    "fmi2SetBoolean",
                    [
                        (api.fmi2SetBoolean)(c, null(), 1, int.as_ptr()),
                        (api.fmi2SetBoolean)(c, vr.as_ptr(), 1, null()),
                        (api.fmi2SetBoolean)(c, null(), 1, null()),
                    ],
                ),
                (
                    "fmi2SetString",
                    [
                        (api.fmi2SetString)(c, null(), 1, string.as_ptr()),
                        (api.fmi2SetString)(c, vr.as_ptr(), 1, null()),
                        (api.fmi2SetString)(c, null(), 1, null()),
                    ],
                ),
            ]
        };
        let messages = inst.messages();
        for (function, statuses) in cases {
            for s in statuses {
                assert_eq!(s, ERROR, "{} {function} with a NULL array", fmu.identifier);
            }
            assert!(
                messages
                    .iter()
                    .filter(|m| m.text.contains(function) && m.text.contains("NULL"))
                    .count()
                    >= 3,
                "{function}: {messages:?}"
            );
        }
        assert_eq!((real[0], int[0]), (7.0, 7), "nothing written");
        inst.clear_log();

        // The other pointer arguments.
        let mut state: fmi2FMUstate = inst.get_state();
        let mut size = 0;
        // SAFETY: NULL where the FMU must check, valid elsewhere.
        unsafe {
            let s = (api.fmi2SetDebugLogging)(c, 1, 1, null());
            assert_refused(
                &inst,
                s,
                &["fmi2SetDebugLogging", "NULL"],
                "NULL categories",
            );
            let cats = [null::<c_char>()];
            let s = (api.fmi2SetDebugLogging)(c, 1, 1, cats.as_ptr());
            assert_refused(
                &inst,
                s,
                &["fmi2SetDebugLogging", "NULL"],
                "a NULL category",
            );
            let s = (api.fmi2GetFMUstate)(c, null_mut());
            assert_refused(&inst, s, &["fmi2GetFMUstate", "NULL"], "NULL FMUstate*");
            let s = (api.fmi2SerializedFMUstateSize)(c, state, null_mut());
            assert_refused(
                &inst,
                s,
                &["fmi2SerializedFMUstateSize", "NULL"],
                "NULL size",
            );
            assert_eq!((api.fmi2SerializedFMUstateSize)(c, state, &mut size), OK);
            let s = (api.fmi2SerializeFMUstate)(c, state, null_mut(), size);
            assert_refused(&inst, s, &["fmi2SerializeFMUstate", "NULL"], "NULL buffer");
            let s = (api.fmi2DeSerializeFMUstate)(c, null(), size, &mut state);
            assert_refused(&inst, s, &["fmi2DeSerializeFMUstate", "NULL"], "NULL bytes");
            let bytes = inst.serialize(state);
            let s = (api.fmi2DeSerializeFMUstate)(
                c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                null_mut(),
            );
            assert_refused(
                &inst,
                s,
                &["fmi2DeSerializeFMUstate", "NULL"],
                "NULL FMUstate*",
            );
            let s = (api.fmi2GetStatus)(c, DO_STEP_STATUS, null_mut());
            assert_refused(&inst, s, &["fmi2GetStatus", "NULL"], "NULL value");
            let s = (api.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, null_mut());
            assert_refused(&inst, s, &["fmi2GetRealStatus", "NULL"], "NULL value");
            let s = (api.fmi2GetIntegerStatus)(c, DO_STEP_STATUS, null_mut());
            assert_refused(&inst, s, &["fmi2GetIntegerStatus", "NULL"], "NULL value");
            let s = (api.fmi2GetBooleanStatus)(c, TERMINATED, null_mut());
            assert_refused(&inst, s, &["fmi2GetBooleanStatus", "NULL"], "NULL value");
            let s = (api.fmi2GetStringStatus)(c, PENDING_STATUS, null_mut());
            assert_refused(&inst, s, &["fmi2GetStringStatus", "NULL"], "NULL value");
        }
        assert_eq!(inst.free_state(&mut state), OK);
        assert_eq!(inst.snapshot(), before, "refused calls changed nothing");
    }
}

#[test]
fn nvr_zero_with_null_arrays_is_ok() {
    for fmu in fmus() {
        let inst = stepped(fmu);
        let api = inst.api();
        let c = inst.c;
        let before = inst.snapshot();
        // SAFETY: nvr = 0: the arrays are not read (FMI 2.0.5 §2.1.7).
        let statuses = unsafe {
            [
                (api.fmi2GetReal)(c, null(), 0, null_mut()),
                (api.fmi2GetInteger)(c, null(), 0, null_mut()),
                (api.fmi2GetBoolean)(c, null(), 0, null_mut()),
                (api.fmi2GetString)(c, null(), 0, null_mut()),
                (api.fmi2SetReal)(c, null(), 0, null()),
                (api.fmi2SetInteger)(c, null(), 0, null()),
                (api.fmi2SetBoolean)(c, null(), 0, null()),
                (api.fmi2SetString)(c, null(), 0, null()),
                // nCategories = 0: "the value of categories is undefined" (§2.1.5).
                (api.fmi2SetDebugLogging)(c, 0, 0, null()),
            ]
        };
        assert_eq!(statuses, [OK; 9], "{}: {:?}", fmu.identifier, inst.texts());
        assert_eq!(inst.snapshot(), before);
    }
}

#[test]
fn unknown_value_references_are_errors_and_nothing_is_written() {
    for fmu in fmus() {
        let inst = stepped(fmu);
        let api = inst.api();
        let c = inst.c;
        let before = inst.snapshot();
        let nr = real_count(fmu);
        let ni = integer_count(fmu);
        // An input, settable now; an Integer read back.
        let input = fmu.vr(match fmu.kind {
            Kind::Controller | Kind::Null => "x_dot[1]",
            Kind::Plant => "u[1]",
        });
        let input_value = inst.get_real(input);
        for bad in [nr, nr + 1, 1000, u32::MAX] {
            // Get: nothing written, not even for the valid reference before the bad one.
            let (s, v) = inst.get_reals_status(&[input, bad]);
            assert_refused(&inst, s, &["fmi2GetReal", &bad.to_string()], "unknown vr");
            assert!(v.iter().all(|x| x.is_nan()), "fmi2GetReal wrote {v:?}");
            // Set: all or nothing.
            let s = inst.set_reals(&[input, bad], &[123.0, 1.0]);
            assert_refused(&inst, s, &["fmi2SetReal", &bad.to_string()], "unknown vr");
            assert_eq!(inst.get_real(input).to_bits(), input_value.to_bits());
        }
        // A valid Integer before the bad one (NullController has none).
        let valid: &[u32] = if ni > 0 { &[0] } else { &[] };
        for bad in [ni, ni + 5, u32::MAX] {
            let vrs = [valid, &[bad]].concat();
            let (s, v) = inst.get_integers_status(&vrs);
            assert_refused(
                &inst,
                s,
                &["fmi2GetInteger", &bad.to_string()],
                "unknown vr",
            );
            assert!(v.iter().all(|&x| x == i32::MIN), "fmi2GetInteger wrote");
            let s = inst.set_integers(&[bad], &[1]);
            assert_refused(
                &inst,
                s,
                &["fmi2SetInteger", &bad.to_string()],
                "unknown vr",
            );
        }
        // No Boolean or String variables: every reference is unknown.
        for bad in [0u32, 1, u32::MAX] {
            let mut b = [-7, -7];
            let vrs = [bad, bad];
            let mut strings: [*const c_char; 2] = [null(); 2];
            let sentinel = CString::new("x").unwrap();
            let values = [sentinel.as_ptr(); 2];
            // SAFETY: arrays of 2 elements.
            unsafe {
                let s = (api.fmi2GetBoolean)(c, vrs.as_ptr(), 2, b.as_mut_ptr());
                assert_refused(
                    &inst,
                    s,
                    &["fmi2GetBoolean", &bad.to_string()],
                    "unknown vr",
                );
                assert_eq!(b, [-7, -7]);
                let s = (api.fmi2SetBoolean)(c, vrs.as_ptr(), 2, b.as_ptr());
                assert_refused(
                    &inst,
                    s,
                    &["fmi2SetBoolean", &bad.to_string()],
                    "unknown vr",
                );
                let s = (api.fmi2GetString)(c, vrs.as_ptr(), 2, strings.as_mut_ptr());
                assert_refused(&inst, s, &["fmi2GetString", &bad.to_string()], "unknown vr");
                assert!(strings.iter().all(|p| p.is_null()));
                let s = (api.fmi2SetString)(c, vrs.as_ptr(), 2, values.as_ptr());
                assert_refused(&inst, s, &["fmi2SetString", &bad.to_string()], "unknown vr");
            }
        }
        assert_eq!(inst.snapshot(), before, "refused calls changed nothing");
    }
}

#[test]
fn variables_are_settable_only_as_the_standard_says() {
    for fmu in fmus() {
        let input = fmu.vr(match fmu.kind {
            Kind::Controller | Kind::Null => "x[1]",
            Kind::Plant => "u[1]",
        });
        let output = fmu.vr(match fmu.kind {
            Kind::Controller | Kind::Null => "u[1]",
            Kind::Plant => "x[1]",
        });
        // NullController has no parameter: only the input and output checks apply.
        let param = fmu.invalid_parameter().map(|(vr, _, _)| vr);
        let enumeration = fmu
            .variables
            .iter()
            .find(|v| v.causality == Causality::Parameter && v.items.is_some())
            .map(|v| (v.vr, v.items.unwrap()));
        assert_eq!(param.is_some(), enumeration.is_some(), "{}", fmu.identifier);
        let inst = Instance::new(fmu, "args", false);
        // instantiated: parameters yes (condition 1); inputs also, deliberately (fmpy's
        // simulate_fmu sets input start values here; docs/design.md); outputs no.
        if let Some(param) = param {
            assert_eq!(inst.set_real(param, 0.3), OK);
        }
        assert_eq!(inst.set_real(input, 0.1), OK);
        let s = inst.set_real(output, 0.1);
        assert_refused(&inst, s, &["fmi2SetReal", "calculated"], "an output");
        // An Enumeration takes one of its items only; all or nothing.
        if let Some((enum_vr, enum_items)) = enumeration {
            for bad in [0, -1, enum_items + 1, 7, i32::MIN, i32::MAX] {
                let s = inst.set_integers(&[enum_vr], &[bad]);
                assert_refused(
                    &inst,
                    s,
                    &["fmi2SetInteger", &bad.to_string()],
                    "not an item",
                );
            }
            assert_eq!(inst.set_integers(&[enum_vr], &[enum_items]), OK);
            assert_eq!(inst.set_integers(&[enum_vr], &[1]), OK);
            let s = inst.set_integers(&[enum_vr, enum_vr], &[2, 7]);
            assert_eq!(s, ERROR);
            inst.clear_log();
        }
        // initialization mode: parameters and inputs yes, outputs no.
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.enter(), OK);
        if let Some((enum_vr, _)) = enumeration {
            assert_eq!(
                inst.get_integers(&[enum_vr]),
                [1],
                "the refused set wrote nothing"
            );
        }
        let start = param.map(|param| {
            assert_eq!(inst.get_real(param), 0.3);
            assert_eq!(inst.set_real(param, 0.31), OK);
            fmu.real_scalar(param).start.expect("a start value")
        });
        assert_eq!(inst.set_real(input, 0.0), OK);
        let s = inst.set_real(output, 0.1);
        assert_refused(&inst, s, &["fmi2SetReal", "calculated"], "an output");
        // Back to the start value before initializing.
        if let (Some(param), Some(start)) = (param, start) {
            assert_eq!(inst.set_real(param, start), OK);
        }
        assert_eq!(inst.exit(), OK, "{:?}", inst.texts());
        // stepComplete: inputs yes; every parameter is fixed but the tunable ones (the
        // paper controller's step_check_KT, the online step-size check's KT, issue 9);
        // outputs no.
        let out_before = inst.get_real(output);
        assert_eq!(inst.set_real(input, 0.0), OK);
        for v in fmu
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
        {
            if v.variability == "tunable" {
                assert_eq!(inst.set_real(v.vr, 1.0), OK, "tunable parameter {}", v.name);
                continue;
            }
            let s = match v.base {
                BaseType::Real => inst.set_real(v.vr, 1.0),
                _ => inst.set_integers(&[v.vr], &[1]),
            };
            assert_refused(
                &inst,
                s,
                &["fixed parameter", "StepComplete"],
                "a parameter",
            );
        }
        if let (Some(param), Some(start)) = (param, start) {
            assert_eq!(inst.get_real(param), start);
        }
        let s = inst.set_real(output, 0.1);
        assert_refused(&inst, s, &["fmi2SetReal", "calculated"], "an output");
        assert_eq!(inst.get_real(output).to_bits(), out_before.to_bits());
        assert_eq!(inst.step(0.0, 1e-4), OK);
        // terminated: nothing.
        assert_eq!(inst.terminate(), OK);
        let s = inst.set_real(input, 0.0);
        assert_refused(&inst, s, &["fmi2SetReal", "Terminated"], "after terminate");
    }
}

#[test]
fn setup_experiment_checks_its_arguments() {
    for fmu in fmus() {
        let inst = Instance::new(fmu, "args", false);
        let api = inst.api();
        let before = inst.snapshot();
        // SAFETY: valid component.
        unsafe {
            for (tol_defined, tol, start, stop_defined, stop) in [
                (0, 0.0, f64::NAN, 0, 0.0),
                (0, 0.0, f64::INFINITY, 0, 0.0),
                (0, 0.0, 1.0, 1, 0.5),
                (0, 0.0, 0.0, 1, f64::NAN),
                (1, 0.0, 0.0, 0, 0.0),
                (1, -1e-6, 0.0, 0, 0.0),
                (1, f64::NAN, 0.0, 0, 0.0),
            ] {
                let s =
                    (api.fmi2SetupExperiment)(inst.c, tol_defined, tol, start, stop_defined, stop);
                assert_refused(&inst, s, &["fmi2SetupExperiment"], "bad setup");
            }
            // Undefined tolerance / stop time: their values are ignored.
            assert_eq!(
                (api.fmi2SetupExperiment)(inst.c, 0, f64::NAN, 0.0, 0, f64::NAN),
                OK
            );
        }
        assert_eq!(inst.snapshot(), before);
        assert_eq!(inst.setup(2.0, Some(2.5)), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        assert_eq!(inst.get_real_status(LAST_SUCCESSFUL_TIME), (OK, 2.0));
        // 0.5 s is far beyond the controller's step-size bound: fmi2Warning, done anyway.
        // A plant with gravity (Puma3Plant, UR5Plant, ...) held at u = 0 falls for 0.5 s
        // past its max_joint_rate: fmi2Discard, the log saying it diverges.
        assert_eq!(inst.set_debug_logging(true, &["logStatusDiscard"]), OK);
        inst.clear_log();
        let s = inst.step(2.0, 0.5);
        let diverged = fmu.kind == Kind::Plant
            && s == DISCARD
            && inst.texts().iter().any(|t| t.contains("diverges"));
        assert!(
            matches!(s, OK | WARNING) || diverged,
            "{}: {} {:?}",
            fmu.identifier,
            status_name(s),
            inst.texts()
        );
    }
}

/// After a refused fmi2DoStep the instance is still in stepComplete at the same time,
/// with the same data, and the next valid step works.
#[test]
fn do_step_refuses_bad_communication_points_and_step_sizes() {
    for fmu in fmus() {
        let inst = Instance::new(fmu, "args", false);
        let h = 1e-4; // below the controller's step-size bound (no fmi2Warning)
        let stop = 10.0 * h;
        assert_eq!(inst.setup(0.0, Some(stop)), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        let mut t = 0.0;
        for _ in 0..3 {
            assert_eq!(inst.step(t, h), OK);
            t += h;
        }
        inst.clear_log();
        let before = inst.snapshot();
        for (ct, ch, words) in [
            (t + h, h, &["currentCommunicationPoint"][..]),
            (t - h, h, &["currentCommunicationPoint"]),
            (0.0, h, &["currentCommunicationPoint"]),
            (f64::NAN, h, &["currentCommunicationPoint"]),
            (f64::INFINITY, h, &["currentCommunicationPoint"]),
            (t, 0.0, &["communicationStepSize"]),
            (t, -0.0, &["communicationStepSize"]),
            (t, -h, &["communicationStepSize"]),
            (t, f64::NAN, &["communicationStepSize"]),
            (t, f64::INFINITY, &["communicationStepSize"]),
            (t, stop, &["stop time"]),
            (t, stop - t + 1e-6, &["stop time"]),
        ] {
            let s = inst.step(ct, ch);
            assert_refused(&inst, s, words, &format!("fmi2DoStep({ct}, {ch})"));
            assert_eq!(
                inst.snapshot(),
                before,
                "fmi2DoStep({ct}, {ch}) changed data"
            );
            assert_eq!(inst.get_real_status(LAST_SUCCESSFUL_TIME), (OK, t));
        }
        // Still stepComplete: the valid steps up to the stop time work, the summed
        // communication points (not exact multiples) included.
        while t + h <= stop * (1.0 + 1e-12) {
            assert_eq!(inst.step(t, h), OK, "{:?}", inst.texts());
            t += h;
        }
        assert!((t - stop).abs() < 1e-12);
        let s = inst.step(t, h);
        assert_refused(&inst, s, &["stop time"], "past the stop time");
        assert_eq!(inst.terminate(), OK);
    }
}

#[test]
fn set_debug_logging_honours_categories() {
    for fmu in fmus() {
        // loggingOn = false: errors only.
        let inst = Instance::new(fmu, "log", false);
        assert_eq!(inst.reset(), OK);
        assert!(inst.messages().is_empty(), "{:?}", inst.texts());
        assert_eq!(inst.step(0.0, 1e-3), ERROR);
        assert_eq!(
            inst.messages().len(),
            1,
            "errors are logged with loggingOn = false"
        );
        inst.clear_log();

        // An unknown category: fmi2Error, nothing changed (still only errors).
        let s = inst.set_debug_logging(true, &["logEvents", "logNoSuchCategory"]);
        assert_refused(&inst, s, &["logNoSuchCategory"], "an unknown category");
        assert_eq!(inst.reset(), OK);
        assert!(
            inst.messages().is_empty(),
            "logEvents was switched on: {:?}",
            inst.texts()
        );
        // A category named like a format string travels as text ("%s" + message).
        let s = inst.set_debug_logging(true, &["%s%n%x%s"]);
        assert_refused(&inst, s, &["%s%n%x%s"], "a printf-like category");

        // logEvents on, then off again.
        assert_eq!(inst.set_debug_logging(true, &["logEvents"]), OK);
        assert_eq!(inst.reset(), OK);
        let m = inst.messages();
        assert!(
            !m.is_empty() && m.iter().all(|m| m.category == "logEvents"),
            "{m:?}"
        );
        inst.clear_log();
        assert_eq!(inst.set_debug_logging(false, &["logEvents"]), OK);
        assert_eq!(inst.reset(), OK);
        assert!(inst.messages().is_empty());

        // logStatusError off: refused calls stay silent; on again: they speak.
        assert_eq!(inst.set_debug_logging(false, &["logStatusError"]), OK);
        assert_eq!(inst.step(0.0, 1e-3), ERROR);
        assert!(inst.messages().is_empty(), "{:?}", inst.texts());
        assert_eq!(inst.set_debug_logging(true, &["logStatusError"]), OK);
        assert_eq!(inst.step(0.0, 1e-3), ERROR);
        assert_eq!(inst.messages().len(), 1);
        inst.clear_log();

        // logCalls: every call, by name.
        assert_eq!(inst.set_debug_logging(true, &["logCalls"]), OK);
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.enter(), OK);
        let calls: Vec<String> = inst
            .messages()
            .into_iter()
            .filter(|m| m.category == "logCalls")
            .map(|m| m.text)
            .collect();
        assert!(
            calls.iter().any(|t| t.contains("fmi2SetupExperiment"))
                && calls
                    .iter()
                    .any(|t| t.contains("fmi2EnterInitializationMode")),
            "{calls:?}"
        );
        assert_eq!(inst.set_debug_logging(false, &["logCalls"]), OK);
        inst.clear_log();
        assert_eq!(inst.exit(), OK);
        assert!(inst.messages().iter().all(|m| m.category != "logCalls"));

        // logStatusDiscard: a discarded step is reported only when enabled. (NullController
        // never discards.)
        if fmu.discards_non_finite_inputs() {
            let (in_vr, _) = fmu.probe_input();
            assert_eq!(inst.set_real(in_vr, f64::NAN), OK);
            let state = inst.get_state();
            assert_eq!(inst.step(0.0, 1e-3), DISCARD);
            assert!(inst.messages().is_empty(), "discard logged while disabled");
            assert_eq!(inst.set_state(state), OK);
            assert_eq!(inst.set_debug_logging(true, &["logStatusDiscard"]), OK);
            assert_eq!(inst.step(0.0, 1e-3), DISCARD);
            let m = inst.messages();
            assert!(
                m.len() == 1 && m[0].category == "logStatusDiscard" && m[0].status == DISCARD,
                "{m:?}"
            );
            inst.assert_log_well_formed();
        }

        // nCategories = 0 switches every category, logCalls included (§2.1.5).
        let inst = Instance::new(fmu, "log", false);
        assert_eq!(inst.set_debug_logging(true, &[]), OK);
        assert_eq!(inst.reset(), OK);
        let cats: Vec<String> = inst.messages().into_iter().map(|m| m.category).collect();
        assert!(cats.contains(&"logCalls".to_string()), "{cats:?}");
        assert!(cats.contains(&"logEvents".to_string()), "{cats:?}");
        inst.assert_log_well_formed();
        assert_eq!(inst.set_debug_logging(false, &[]), OK);
        inst.clear_log(); // (the call itself was logged, logCalls being on)
        assert_eq!(inst.reset(), OK);
        assert!(inst.messages().is_empty());

        // loggingOn = true: every category but logCalls.
        let inst = Instance::new(fmu, "log", true);
        let m = inst.messages();
        assert!(m.iter().all(|m| m.category != "logCalls"));
        inst.initialize(0.0);
        let cats: Vec<String> = inst.messages().into_iter().map(|m| m.category).collect();
        assert!(cats.contains(&"logEvents".to_string()), "{cats:?}");
        assert!(!cats.contains(&"logCalls".to_string()), "{cats:?}");
        inst.assert_log_well_formed();
    }
}

#[test]
fn log_categories_are_declared() {
    for fmu in fmus() {
        let declared = declared_categories(fmu);
        for c in [
            "logStatusError",
            "logStatusFatal",
            "logStatusDiscard",
            "logStatusWarning",
            "logEvents",
            "logCalls",
        ] {
            assert!(
                declared.iter().any(|d| d == c),
                "{}: {c} not declared",
                fmu.identifier
            );
        }
        // Every declared category is accepted by fmi2SetDebugLogging.
        let inst = Instance::new(fmu, "log", false);
        let names: Vec<&str> = declared.iter().map(String::as_str).collect();
        assert_eq!(inst.set_debug_logging(true, &names), OK);
    }
}
