//! The state machine of FMI 2.0.5 §4.2.4, table-driven, through the C ABI of the real
//! packaged FMUs (every FMU scripts/build-fmus builds: harness `fmus`): every exported
//! function is called, with valid arguments, in every state an instance of these FMUs can
//! reach (instantiated,
//! initializationMode, stepComplete, stepFailed, terminated, error), each pair on a
//! freshly prepared instance, and the result is checked against the standard's table
//! transcribed below (not against the FMU's own `allowed` sets).
//!
//! Design decisions checked here (taken for the project, see issue 4):
//! - a refused call (wrong state) returns fmi2Error, logs a line naming the function and
//!   the state, and changes nothing, not even the state;
//! - errors are logged even with loggingOn = false (every instance here has it false);
//! - fmi2GetXXX is allowed wherever the table allows it under any numbered condition
//!   ("2", "7", "8"): gets never change anything;
//! - inputs cannot be set in `instantiated` (condition 1: only initial = exact/approx),
//!   parameters can; the valid arguments below respect conditions 1, 3 and 6;
//! - unsupported functions (fmi2GetDirectionalDerivative, fmi2SetRealInputDerivatives,
//!   fmi2GetRealOutputDerivatives) return fmi2Error with a "not supported" log line
//!   where the table allows the call;
//! - fmi2GetStatus, fmi2GetIntegerStatus, fmi2GetStringStatus return fmi2Discard where
//!   allowed (no status is available: fmi2DoStep never returns fmi2Pending);
//! - `stepInProgress` / `stepCanceled` are never entered (fmi2DoStep is synchronous), so
//!   fmi2CancelStep is refused everywhere; `fatal` is only reached through an internal
//!   panic and is not part of the table test.

use std::ffi::{c_char, CStr};

use harness::*;
use sys::fmi2FMUstate;

/// The states of the table that instances of these FMUs can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

const STATES: [S; 6] = [
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::Terminated,
    S::Error,
];

/// FMI 2.0.5 §4.2.4, the table of allowed calls, restricted to the columns above.
/// `x`: allowed; a digit: allowed if the numbered condition holds (the arguments used
/// here make it hold); `.`: not allowed. fmi2Instantiate (column "start, end" only) is
/// covered by conformance_arguments.rs.
#[rustfmt::skip]
const TABLE: &[(&str, &str)] = &[
    //                                inst init done fail term err
    ("fmi2GetTypesPlatform",         " x    x    x    x    x    x"),
    ("fmi2GetVersion",               " x    x    x    x    x    x"),
    ("fmi2SetDebugLogging",          " x    x    x    x    x    x"),
    ("fmi2FreeInstance",             " x    x    x    x    x    x"),
    ("fmi2SetupExperiment",          " x    .    .    .    .    ."),
    ("fmi2EnterInitializationMode",  " x    .    .    .    .    ."),
    ("fmi2ExitInitializationMode",   " .    x    .    .    .    ."),
    ("fmi2Terminate",                " .    .    x    x    .    ."),
    ("fmi2Reset",                    " x    x    x    x    x    x"),
    ("fmi2GetReal",                  " .    2    x    8    x    7"),
    ("fmi2GetInteger",               " .    2    x    8    x    7"),
    ("fmi2GetBoolean",               " .    2    x    8    x    7"),
    ("fmi2GetString",                " .    2    x    8    x    7"),
    ("fmi2SetReal",                  " 1    3    6    .    .    ."),
    ("fmi2SetInteger",               " 1    3    6    .    .    ."),
    ("fmi2SetBoolean",               " 1    3    6    .    .    ."),
    ("fmi2SetString",                " 1    3    6    .    .    ."),
    ("fmi2GetFMUstate",              " x    x    x    8    x    7"),
    ("fmi2SetFMUstate",              " x    x    x    x    x    x"),
    ("fmi2FreeFMUstate",             " x    x    x    x    x    x"),
    ("fmi2SerializedFMUstateSize",   " x    x    x    x    x    x"),
    ("fmi2SerializeFMUstate",        " x    x    x    x    x    x"),
    ("fmi2DeSerializeFMUstate",      " x    x    x    x    x    x"),
    ("fmi2GetDirectionalDerivative", " .    x    x    8    x    7"),
    ("fmi2SetRealInputDerivatives",  " x    x    x    .    .    ."),
    ("fmi2GetRealOutputDerivatives", " .    .    x    8    x    7"),
    ("fmi2DoStep",                   " .    .    x    .    .    ."),
    ("fmi2CancelStep",               " .    .    .    .    .    ."),
    ("fmi2GetStatus",                " .    .    x    x    x    ."),
    ("fmi2GetRealStatus",            " .    .    x    x    x    ."),
    ("fmi2GetIntegerStatus",         " .    .    x    x    x    ."),
    ("fmi2GetBooleanStatus",         " .    .    x    x    x    ."),
    ("fmi2GetStringStatus",          " .    .    x    x    x    ."),
];

fn allowed(row: &str, state: S) -> bool {
    let cells: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(cells.len(), STATES.len(), "table row {row:?}");
    let i = STATES.iter().position(|&s| s == state).unwrap();
    cells[i] != "."
}

/// Communication step used to prepare and probe.
const H: f64 = 1e-4; // below the controller's step-size bound: steps return fmi2OK

/// The states of the table an instance of `fmu` can be put in (NullController: no
/// stepFailed and no Error, [`Fmu::invalid_parameter`], [`Fmu::discards_non_finite_inputs`]).
fn states(fmu: &Fmu) -> Vec<S> {
    STATES
        .into_iter()
        .filter(|s| match s {
            S::StepFailed => fmu.discards_non_finite_inputs(),
            S::Error => fmu.invalid_parameter().is_some(),
            _ => true,
        })
        .collect()
}

/// A Real that may be set in `instantiated` and its start value: the parameter of
/// [`Fmu::invalid_parameter`], else (NullController) the probe input.
fn settable(fmu: &Fmu) -> (u32, f64) {
    fmu.invalid_parameter()
        .map_or(fmu.probe_input(), |(vr, start, _)| (vr, start))
}

/// An instance in a given state, with one FMU state taken in it (the valid FMU state
/// argument of fmi2SetFMUstate & co.) and that state's serialization.
struct Prepared {
    inst: Instance,
    time: f64,
    fmu_state: fmi2FMUstate,
    fmu_state_bytes: Vec<u8>,
}

fn prepare(fmu: &'static Fmu, state: S) -> Prepared {
    let inst = Instance::new(fmu, "table", false);
    let mut time = 0.0;
    let (in_vr, _) = fmu.probe_input();
    match state {
        S::Instantiated => {}
        S::InitializationMode => {
            assert_eq!(inst.setup(0.0, None), OK);
            assert_eq!(inst.enter(), OK);
        }
        S::StepComplete | S::StepFailed | S::Terminated => {
            inst.initialize(0.0);
            for _ in 0..2 {
                assert_eq!(inst.step(time, H), OK);
                time += H;
            }
            match state {
                S::StepFailed => {
                    assert_eq!(inst.set_real(in_vr, f64::NAN), OK);
                    assert_eq!(inst.step(time, H), DISCARD);
                }
                S::Terminated => assert_eq!(inst.terminate(), OK),
                _ => {}
            }
        }
        S::Error => {
            let (p_vr, _, bad) = fmu.invalid_parameter().expect("a parameter with a rule");
            assert_eq!(inst.setup(0.0, None), OK);
            assert_eq!(inst.set_real(p_vr, bad), OK);
            assert_eq!(inst.enter(), OK);
            assert_eq!(inst.exit(), ERROR);
        }
    }
    let fmu_state = inst.get_state();
    let fmu_state_bytes = inst.serialize(fmu_state);
    inst.clear_log();
    Prepared {
        inst,
        time,
        fmu_state,
        fmu_state_bytes,
    }
}

/// Which state the instance is in, told apart by calls that are refused (changing
/// nothing) or harmless, and finally by fmi2Terminate (destructive: the instance is
/// not used afterwards).
fn probe(inst: &Instance) -> S {
    let (in_vr, in_start) = inst.fmu.probe_input();
    let get = inst.get_reals_status(&[inst.fmu.probe_output()]).0 == OK;
    let status = inst.get_real_status(LAST_SUCCESSFUL_TIME).0 == OK;
    let set = inst.set_real(in_vr, in_start) == OK;
    let terminate = inst.terminate() == OK;
    match (get, status, set, terminate) {
        // Inputs are settable in instantiated too (docs/design.md).
        (false, false, true, false) => S::Instantiated,
        (true, false, true, false) => S::InitializationMode,
        (true, true, true, true) => S::StepComplete,
        (true, true, false, true) => S::StepFailed,
        (true, true, false, false) => S::Terminated,
        (true, false, false, false) => S::Error,
        other => panic!("no state of the table answers (get, status, set, terminate) = {other:?}"),
    }
}

/// Every Real and Integer as bit patterns, where fmi2GetXXX is allowed.
fn values(inst: &Instance) -> Option<Vec<u64>> {
    let reals: Vec<u32> = (0..real_count(inst.fmu)).collect();
    let integers: Vec<u32> = (0..integer_count(inst.fmu)).collect();
    let (s, r) = inst.get_reals_status(&reals);
    if s != OK {
        return None;
    }
    let (s, i) = inst.get_integers_status(&integers);
    assert_eq!(s, OK);
    Some(
        r.iter()
            .map(|v| v.to_bits())
            .chain(i.iter().map(|&v| v as u64))
            .collect(),
    )
}

/// Calls `function` with valid arguments for `state`; the status (for the two
/// functions returning strings: fmi2OK if the string is right; fmi2FreeInstance: fmi2OK).
fn call(p: &mut Prepared, function: &str, state: S) -> u32 {
    let inst = &p.inst;
    let api = inst.api();
    let c = inst.c;
    let fmu = inst.fmu;
    let (in_vr, in_start) = fmu.probe_input();
    let out_vr = fmu.probe_output();
    let (p_vr, p_start) = settable(fmu);
    // Integer vr 0 is a choice with item 1 in every FMU that has Integers.
    let n_int = (integer_count(fmu) > 0) as usize;
    let mut real = [0.0f64; 1];
    let mut int = [0i32; 1];
    let mut string: [*const c_char; 1] = [std::ptr::null()];
    let order = [1i32];
    // SAFETY: every pointer below points to as many elements as the count says.
    unsafe {
        match function {
            "fmi2GetTypesPlatform" => {
                let s = CStr::from_ptr((api.fmi2GetTypesPlatform)());
                if s.to_bytes() == b"default" {
                    OK
                } else {
                    ERROR
                }
            }
            "fmi2GetVersion" => {
                let s = CStr::from_ptr((api.fmi2GetVersion)());
                if s.to_bytes() == b"2.0" {
                    OK
                } else {
                    ERROR
                }
            }
            "fmi2SetDebugLogging" => inst.set_debug_logging(true, &["logStatusWarning"]),
            "fmi2FreeInstance" => {
                (api.fmi2FreeInstance)(c);
                // The instance and its FMU states are gone.
                p.inst.c = std::ptr::null_mut();
                p.fmu_state = std::ptr::null_mut();
                OK
            }
            "fmi2SetupExperiment" => (api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => inst.enter(),
            "fmi2ExitInitializationMode" => inst.exit(),
            "fmi2Terminate" => inst.terminate(),
            "fmi2Reset" => inst.reset(),
            "fmi2GetReal" => (api.fmi2GetReal)(c, &out_vr, 1, real.as_mut_ptr()),
            // No Integer outputs: the first Enumeration parameter (gets are allowed under
            // any numbered condition).
            // NullController has no Integer: nvr = 0 is its valid call.
            "fmi2GetInteger" => (api.fmi2GetInteger)(c, &0, n_int, int.as_mut_ptr()),
            // No Boolean or String variables: nvr = 0 is the valid call.
            "fmi2GetBoolean" => (api.fmi2GetBoolean)(c, &0, 0, int.as_mut_ptr()),
            "fmi2GetString" => (api.fmi2GetString)(c, &0, 0, string.as_mut_ptr()),
            // (1): a parameter in instantiated; (3), (6): an input; its current value.
            "fmi2SetReal" => match state {
                S::Instantiated => inst.set_real(p_vr, p_start),
                _ => inst.set_real(in_vr, in_start),
            },
            // The Enumeration parameter at its start value where a parameter may be set;
            // in stepComplete (6) no Integer is an input or tunable: nvr = 0.
            "fmi2SetInteger" => match state {
                S::StepComplete => (api.fmi2SetInteger)(c, &0, 0, &1),
                _ => (api.fmi2SetInteger)(c, &0, n_int, &1),
            },
            "fmi2SetBoolean" => (api.fmi2SetBoolean)(c, &0, 0, &1),
            "fmi2SetString" => (api.fmi2SetString)(c, &0, 0, string.as_ptr()),
            "fmi2GetFMUstate" => {
                let mut s: fmi2FMUstate = std::ptr::null_mut();
                let status = (api.fmi2GetFMUstate)(c, &mut s);
                if status == OK {
                    assert_eq!(inst.free_state(&mut s), OK);
                }
                status
            }
            "fmi2SetFMUstate" => inst.set_state(p.fmu_state),
            "fmi2FreeFMUstate" => {
                let status = inst.free_state(&mut p.fmu_state);
                if status == OK {
                    assert!(
                        p.fmu_state.is_null(),
                        "fmi2FreeFMUstate sets *FMUstate = NULL"
                    );
                }
                status
            }
            "fmi2SerializedFMUstateSize" => {
                let mut size = 0;
                let status = (api.fmi2SerializedFMUstateSize)(c, p.fmu_state, &mut size);
                if status == OK {
                    assert_eq!(size, p.fmu_state_bytes.len());
                }
                status
            }
            "fmi2SerializeFMUstate" => {
                let mut buffer = vec![0u8; p.fmu_state_bytes.len()];
                let status = (api.fmi2SerializeFMUstate)(
                    c,
                    p.fmu_state,
                    buffer.as_mut_ptr() as *mut c_char,
                    buffer.len(),
                );
                if status == OK {
                    assert_eq!(buffer, p.fmu_state_bytes);
                }
                status
            }
            "fmi2DeSerializeFMUstate" => match inst.deserialize(&p.fmu_state_bytes) {
                Ok(mut s) => {
                    assert_eq!(inst.free_state(&mut s), OK);
                    OK
                }
                Err(status) => status,
            },
            "fmi2GetDirectionalDerivative" => (api.fmi2GetDirectionalDerivative)(
                c,
                &out_vr,
                1,
                &in_vr,
                1,
                &1.0,
                real.as_mut_ptr(),
            ),
            "fmi2SetRealInputDerivatives" => {
                (api.fmi2SetRealInputDerivatives)(c, &in_vr, 1, order.as_ptr(), &0.0)
            }
            "fmi2GetRealOutputDerivatives" => {
                (api.fmi2GetRealOutputDerivatives)(c, &out_vr, 1, order.as_ptr(), real.as_mut_ptr())
            }
            "fmi2DoStep" => (api.fmi2DoStep)(c, p.time, H, 0),
            "fmi2CancelStep" => (api.fmi2CancelStep)(c),
            "fmi2GetStatus" => {
                let mut s = 0;
                (api.fmi2GetStatus)(c, DO_STEP_STATUS, &mut s)
            }
            "fmi2GetRealStatus" => {
                let mut t = f64::NAN;
                let status = (api.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, &mut t);
                if status == OK {
                    assert_eq!(t, p.time, "fmi2LastSuccessfulTime in {state:?}");
                }
                status
            }
            "fmi2GetIntegerStatus" => {
                let mut v = 0;
                (api.fmi2GetIntegerStatus)(c, DO_STEP_STATUS, &mut v)
            }
            "fmi2GetBooleanStatus" => {
                let mut v = -1;
                let status = (api.fmi2GetBooleanStatus)(c, TERMINATED, &mut v);
                if status == OK {
                    assert_eq!(v, 0, "no step asked to terminate in {state:?}");
                }
                status
            }
            "fmi2GetStringStatus" => {
                let mut v: *const c_char = std::ptr::null();
                (api.fmi2GetStringStatus)(c, PENDING_STATUS, &mut v)
            }
            other => panic!("no call for {other}"),
        }
    }
}

/// The state after an allowed call; `None`: the instance is gone.
fn after(function: &str, state: S) -> Option<S> {
    Some(match function {
        "fmi2FreeInstance" => return None,
        "fmi2EnterInitializationMode" => S::InitializationMode,
        "fmi2ExitInitializationMode" => S::StepComplete,
        "fmi2Terminate" => S::Terminated,
        "fmi2Reset" => S::Instantiated,
        _ => state,
    })
}

/// Allowed calls that change the instance's data (the others must leave it bit for bit).
fn changes_data(function: &str) -> bool {
    matches!(
        function,
        "fmi2FreeInstance"
            | "fmi2EnterInitializationMode"
            | "fmi2ExitInitializationMode"
            | "fmi2Terminate"
            | "fmi2Reset"
            | "fmi2DoStep"
    )
}

fn state_word(state: S) -> String {
    format!("{state:?}")
}

/// Checks one (function, state) pair on a fresh instance; a failure message, if any.
fn check_pair(fmu: &'static Fmu, function: &str, state: S, row: &str) -> Result<(), String> {
    let mut p = prepare(fmu, state);
    let before = p.inst.snapshot();
    let values_before = values(&p.inst);
    let status = call(&mut p, function, state);
    let messages = p.inst.messages();
    p.inst.assert_log_well_formed();
    let ctx = format!(
        "{} {function} in {state:?}: {} {:?}",
        fmu.identifier,
        status_name(status),
        messages.iter().map(|m| &m.text).collect::<Vec<_>>()
    );
    if allowed(row, state) {
        let unsupported = matches!(
            function,
            "fmi2GetDirectionalDerivative"
                | "fmi2SetRealInputDerivatives"
                | "fmi2GetRealOutputDerivatives"
        );
        let no_status = matches!(
            function,
            "fmi2GetStatus" | "fmi2GetIntegerStatus" | "fmi2GetStringStatus"
        );
        if unsupported {
            if status != ERROR
                || !messages
                    .iter()
                    .any(|m| m.text.contains(function) && m.text.contains("not supported"))
            {
                return Err(format!(
                    "{ctx}: allowed but unsupported: want fmi2Error + \"not supported\""
                ));
            }
        } else if no_status {
            if status != DISCARD {
                return Err(format!("{ctx}: allowed, no such status: want fmi2Discard"));
            }
        } else if function == "fmi2DoStep" {
            if status != OK && status != WARNING {
                return Err(format!("{ctx}: allowed: want fmi2OK"));
            }
        } else if status != OK {
            return Err(format!("{ctx}: allowed by the standard: want fmi2OK"));
        }
        let Some(expected) = after(function, state) else {
            return Ok(());
        };
        if !changes_data(function) && p.inst.snapshot() != before {
            return Err(format!("{ctx}: allowed call changed the instance's data"));
        }
        let now = probe(&p.inst);
        if now != expected {
            return Err(format!(
                "{ctx}: state is {now:?} afterwards, want {expected:?}"
            ));
        }
    } else {
        if status != ERROR {
            return Err(format!(
                "{ctx}: not allowed by the standard: want fmi2Error"
            ));
        }
        let word = state_word(state);
        let named = messages.iter().any(|m| {
            m.status == ERROR
                && m.category == "logStatusError"
                && m.text.contains(function)
                && m.text.contains(&word)
        });
        if !named {
            return Err(format!(
                "{ctx}: refused without an error log line naming {function} and {word} \
                 (errors are logged even with loggingOn = false)"
            ));
        }
        if messages.iter().any(|m| m.text.contains("not supported")) {
            return Err(format!("{ctx}: refused for the state, not as unsupported"));
        }
        if p.inst.snapshot() != before {
            return Err(format!("{ctx}: refused call changed the instance's data"));
        }
        if values(&p.inst) != values_before {
            return Err(format!("{ctx}: refused call changed values read back"));
        }
        let now = probe(&p.inst);
        if now != state {
            return Err(format!("{ctx}: refused call moved the instance to {now:?}"));
        }
    }
    Ok(())
}

#[test]
fn table_covers_every_exported_function() {
    let mut in_table: Vec<&str> = TABLE.iter().map(|(f, _)| *f).collect();
    in_table.push("fmi2Instantiate");
    in_table.sort_unstable();
    let mut api: Vec<&str> = API_FUNCTIONS.to_vec();
    api.sort_unstable();
    assert_eq!(in_table, api);
}

#[test]
fn every_function_in_every_state_follows_the_standards_table() {
    let mut pairs = 0;
    let mut failures = Vec::new();
    let mut per_fmu = Vec::new();
    for fmu in fmus() {
        let states = states(fmu);
        per_fmu.push(format!("{} {}", fmu.identifier, states.len()));
        for &(function, row) in TABLE {
            for &state in &states {
                pairs += 1;
                if let Err(e) = check_pair(fmu, function, state, row) {
                    failures.push(e);
                }
            }
        }
    }
    println!(
        "covered {pairs} (function, state) pairs ({} functions x the states of {} FMUs: {})",
        TABLE.len(),
        fmus().len(),
        per_fmu.join(", ")
    );
    assert!(
        failures.is_empty(),
        "{} of {pairs} (function, state) pairs break FMI 2.0.5 §4.2.4:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // 6 states for every FMU but NullController's 4 (see `states`).
    assert_eq!(
        pairs,
        TABLE.len() * (6 * (fmus().len() - 1) + 4),
        "docs/conformance.md quotes this count"
    );
}

/// The probe itself tells the prepared states apart (else the table test would prove
/// nothing about "the state is unchanged").
#[test]
fn probe_recognises_every_prepared_state() {
    for fmu in fmus() {
        for state in states(fmu) {
            let p = prepare(fmu, state);
            assert_eq!(probe(&p.inst), state, "{}", fmu.identifier);
        }
    }
}

/// After fmi2Discard (FMI 2.0.5 §4.2.3): fmi2GetRealStatus(fmi2LastSuccessfulTime) is the
/// end of the last good step, fmi2GetBooleanStatus(fmi2Terminated) says whether the
/// model can go on. Design decision: a non-finite input makes fmi2DoStep return
/// fmi2Discard (state stepFailed) and the master may go on (Terminated = false); a plant
/// that diverges asks to terminate (Terminated = true) and says why in the log.
#[test]
fn status_after_discard() {
    let h = 1e-4;
    for fmu in fmus().iter().filter(|f| f.discards_non_finite_inputs()) {
        let inst = Instance::new(fmu, "discard", true);
        inst.initialize(0.0);
        let mut t = 0.0;
        for _ in 0..3 {
            assert_eq!(inst.step(t, h), OK);
            t += h;
        }
        let good = inst.get_state();
        let (in_vr, _) = fmu.probe_input();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(inst.set_state(good), OK);
            let outputs = inst.get_range(0, real_count(fmu));
            assert_eq!(inst.set_real(in_vr, bad), OK);
            inst.clear_log();
            assert_eq!(inst.step(t, h), DISCARD, "{} input {bad}", fmu.identifier);
            assert_eq!(inst.get_real_status(LAST_SUCCESSFUL_TIME), (OK, t));
            assert_eq!(inst.get_boolean_status(TERMINATED), (OK, 0));
            let m = inst.messages();
            assert!(
                m.iter().any(|m| m.status == DISCARD
                    && m.category == "logStatusDiscard"
                    && m.text.contains("not finite")),
                "{m:?}"
            );
            // Nothing but the input changed; stepFailed refuses further steps.
            let mut after = inst.get_range(0, real_count(fmu));
            after[in_vr as usize] = outputs[in_vr as usize];
            assert_eq!(
                after.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                outputs.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(inst.step(t, h), ERROR);
            assert_eq!(probe_copy(&inst), S::StepFailed);
        }
        // A master may go back to the good state and continue.
        assert_eq!(inst.set_state(good), OK);
        assert_eq!(inst.step(t, h), OK);
        inst.assert_log_well_formed();
    }

    for plant_fmu in fmus().iter().filter(|f| f.kind == Kind::Plant) {
        let id = &plant_fmu.identifier;
        // The plant driven with 1e9 A diverges: Discard, Terminated = true, a log line.
        let plant = Instance::new(plant_fmu, "diverge", true);
        plant.initialize(0.0);
        assert_eq!(plant.step(0.0, h), OK);
        let u = plant_fmu.vrs("u");
        let huge: Vec<f64> = (0..u.len())
            .map(|i| if i % 2 == 0 { 1e9 } else { -1e9 })
            .collect();
        assert_eq!(plant.set_reals(&u, &huge), OK);
        plant.clear_log();
        assert_eq!(plant.step(h, h), DISCARD, "{id}");
        assert_eq!(plant.get_real_status(LAST_SUCCESSFUL_TIME), (OK, h), "{id}");
        assert_eq!(plant.get_boolean_status(TERMINATED), (OK, 1), "{id}");
        let m = plant.messages();
        assert!(
            m.iter().any(|m| m.status == DISCARD
                && m.category == "logStatusDiscard"
                && m.text.contains("diverges")),
            "{id}: {m:?}"
        );
        // GetStatus (fmi2DoStepStatus) has nothing to say: fmi2Discard, no crash.
        let mut s = 0;
        // SAFETY: our component, a writable status.
        assert_eq!(
            unsafe { (plant.api().fmi2GetStatus)(plant.c, DO_STEP_STATUS, &mut s) },
            DISCARD
        );
        assert_eq!(plant.terminate(), OK);
        assert_eq!(plant.get_real_status(LAST_SUCCESSFUL_TIME), (OK, h));
        plant.assert_log_well_formed();

        // A step needing more sub-steps than the plant allows: Discard, may go on.
        let plant = Instance::new(plant_fmu, "huge", false);
        plant.initialize(0.0);
        assert_eq!(plant.step(0.0, 1e3), DISCARD, "{id}");
        assert_eq!(plant.get_real_status(LAST_SUCCESSFUL_TIME), (OK, 0.0));
        assert_eq!(plant.get_boolean_status(TERMINATED), (OK, 0));
    }
}

/// [`probe`] without destroying the instance: on a copy made through the FMU state.
fn probe_copy(inst: &Instance) -> S {
    let mut s = inst.get_state();
    let state = probe(inst);
    assert_eq!(inst.set_state(s), OK);
    assert_eq!(inst.free_state(&mut s), OK);
    state
}
