//! The C-ABI conformance suites of the FMI 2 FMUs (tests/conformance_*.rs), through FMI 3
//! (issue 21): every FMU of the catalogue from its FMI 3.0 archive (harness `fmi3::fmus`,
//! target/fmu3/*.fmu), driven through its `fmi3*` functions only.
//!
//! - the state machine: every supported function in every state an instance can reach,
//!   checked against the FMI 3.0 rules transcribed in [`TABLE`] (not against the FMU's
//!   own `allowed` sets); the functions of capabilities the model description declares
//!   false (event mode, configuration mode, clocks, derivatives, Model Exchange) are
//!   refused in every state;
//! - arguments: unknown value references, one of another type, `nValues` that is not the
//!   number of elements, `time` in a set, NULL arrays; a NaN input discards the step,
//!   naming the input, and the instance stays in Step Mode: with finite inputs again a
//!   closed loop goes on as if the discarded step had never been tried; a step that asks
//!   to terminate (a diverging plant) leaves only what ends or rewinds the run;
//! - FMU state: serialized in one instance and restored in another, both continue bit
//!   for bit; `fmi3Reset` gives a fresh instance;
//! - concurrency: closed loops on threads give the sequential runs' outputs bit for bit;
//! - a short seeded fuzz of call sequences (FUZZ_SECONDS, default 3; FUZZ_SEED replays).
//!
//! Every refusal must be fmi3Error (a non-finite input: fmi3Discard), logged with the
//! FMI 3 name of the function and no FMI 2 word (`Instance::assert_log_well_formed`),
//! and must change nothing (the serialized FMU state before and after is the same).

use std::io::Write;
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

use harness::fmi3::{
    self, sys, BaseType, Causality, Fmu, Instance, DISCARD, ERROR, FATAL, OK, WARNING,
};
use harness::{Kind, Rng};

/// The states of FMI 3.0 §4.2 (Co-Simulation) an instance of these FMUs can be in.
/// `Error` is Terminated entered through an fmi3Error of fmi3ExitInitializationMode
/// (FMI 3.0 §2.3: an fmi3Error in the super state FMU State Setable moves the FMU to
/// Terminated). `StepDiscarded` is Step Mode after fmi3DoStep returned fmi3Discard with
/// terminateSimulation = false: FMI 3.0.2 §2.2.4 (fmi3Discard: "the FMU is in the same
/// state as before the call ... the computation may continue") and §4.2.1 (fmi3DoStep)
/// keep the instance in Step Mode, so every call of Step Mode is allowed there (the
/// master has set the discarded input to a finite value again, as a master that goes on
/// does). `StepTerminating` is Step Mode after a discarded step with terminateSimulation
/// = true (a plant whose arm diverged): "the FMU requests to stop the simulation"
/// (§4.2.1); FMI 3.0 gives no table for it, and these FMUs allow what ends or rewinds the
/// run (gets, fmi3Terminate, fmi3Reset, the FMU-state functions, fmi3FreeInstance) and
/// refuse a step or a set, logged (docs/fmi3.md, "The calls").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitializationMode,
    StepMode,
    StepDiscarded,
    StepTerminating,
    Terminated,
    Error,
}

const STATES: [S; 7] = [
    S::Instantiated,
    S::InitializationMode,
    S::StepMode,
    S::StepDiscarded,
    S::StepTerminating,
    S::Terminated,
    S::Error,
];

/// The allowed calls of FMI 3.0 §2.3 (common states) and §4.2 (Co-Simulation), for the
/// functions these FMUs support, restricted to the states above. `x`: allowed; `.`: not.
/// The column `stop` (StepTerminating) is these FMUs' rule, see [`S`].
/// Sets follow the standard's conditions on the variable: in Instantiated and
/// Initialization Mode a variable with initial = exact (the sets below use a fixed
/// parameter there), in Step Mode inputs and tunable parameters only (the Int32
/// variables are fixed parameters: refused there). Gets are allowed from Initialization
/// Mode on, in Terminated too. The FMU-state functions, fmi3Reset, fmi3SetDebugLogging
/// and fmi3FreeInstance are allowed in the whole super state FMU State Setable.
#[rustfmt::skip]
const TABLE: &[(&str, &str)] = &[
    //                                 inst init step disc stop term err
    ("fmi3GetVersion",                " x    x    x    x    x    x    x"),
    ("fmi3SetDebugLogging",           " x    x    x    x    x    x    x"),
    ("fmi3FreeInstance",              " x    x    x    x    x    x    x"),
    ("fmi3EnterInitializationMode",   " x    .    .    .    .    .    ."),
    ("fmi3ExitInitializationMode",    " .    x    .    .    .    .    ."),
    ("fmi3Terminate",                 " .    .    x    x    x    .    ."),
    ("fmi3Reset",                     " x    x    x    x    x    x    x"),
    ("fmi3GetFloat64",                " .    x    x    x    x    x    x"),
    ("fmi3GetInt32",                  " .    x    x    x    x    x    x"),
    ("fmi3GetFloat32",                " .    x    x    x    x    x    x"),
    ("fmi3SetFloat64",                " x    x    x    x    .    .    ."),
    ("fmi3SetInt32",                  " x    x    .    .    .    .    ."),
    ("fmi3SetString",                 " x    x    x    x    .    .    ."),
    ("fmi3GetFMUState",               " x    x    x    x    x    x    x"),
    ("fmi3SetFMUState",               " x    x    x    x    x    x    x"),
    ("fmi3FreeFMUState",              " x    x    x    x    x    x    x"),
    ("fmi3SerializedFMUStateSize",    " x    x    x    x    x    x    x"),
    ("fmi3SerializeFMUState",         " x    x    x    x    x    x    x"),
    ("fmi3DeserializeFMUState",       " x    x    x    x    x    x    x"),
    ("fmi3DoStep",                    " .    .    x    x    .    .    ."),
];

/// Functions the FMU must refuse in every state: their capability is declared false in
/// the model description (`hasEventMode`, no structural parameters, no Clocks,
/// `providesDirectionalDerivatives`, `providesAdjointDerivatives`,
/// `maxOutputDerivativeOrder="0"`, `providesPerElementDependencies`, Co-Simulation only).
const NEVER: &[&str] = &[
    "fmi3EnterEventMode",
    "fmi3EnterStepMode",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3GetOutputDerivatives",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetIntervalDecimal",
    "fmi3SetTime",
    "fmi3EnterContinuousTimeMode",
    "fmi3GetNumberOfContinuousStates",
];

fn allowed(function: &str, fmu: &Fmu, state: S) -> bool {
    // Without an Int32 variable an Int32 call has no value reference: the FMU checks
    // only the state, as for the types no variable has.
    let function = match function {
        "fmi3SetInt32" if int32(fmu).is_none() => "fmi3SetString",
        other => other,
    };
    let row = TABLE
        .iter()
        .find(|(f, _)| *f == function)
        .unwrap_or_else(|| panic!("{function} is not in the table"))
        .1;
    let i = STATES.iter().position(|&s| s == state).unwrap();
    row.split_whitespace().nth(i).expect("a cell per state") == "x"
}

/// Below the controllers' step-size bound: steps return fmi3OK.
const H: f64 = 1e-4;

/// A current so large that the arm's state is no longer finite within one step: the
/// plant discards the step with terminateSimulation = true. (1e12 A is not enough for
/// Planar2R in a running loop: its joints hit the hard stops of the URDF limits within
/// the step, which zero the rates before the `max_joint_rate` check.)
const DIVERGING_U: f64 = 1e300;

/// The states an instance of `fmu` can be put in (NullController: no discard, no error;
/// only a plant's step asks to terminate, when its arm diverges).
fn states(fmu: &Fmu) -> Vec<S> {
    STATES
        .into_iter()
        .filter(|s| match s {
            S::StepDiscarded => fmu.kind.discards_non_finite_inputs(),
            S::StepTerminating => fmu.kind == Kind::Plant,
            S::Error => fmu.invalid_parameter().is_some(),
            _ => true,
        })
        .collect()
}

/// What [`probe`] answers for an instance in `state`: Error is Terminated, and Step Mode
/// after a discard is Step Mode.
fn observed(state: S) -> S {
    match state {
        S::Error => S::Terminated,
        S::StepDiscarded => S::StepMode,
        other => other,
    }
}

/// The first Int32 variable (a choice: its start is one of its items) and its start.
fn int32(fmu: &Fmu) -> Option<(u32, i32)> {
    fmu.variables
        .iter()
        .find(|v| v.base == BaseType::Integer)
        .map(|v| (v.vr, v.start[0] as i32))
}

/// A Float64 that may be set in the state, and its start values: a fixed parameter
/// before Step Mode (NullController: the probed input), the probed input after.
fn settable(fmu: &Fmu, state: S) -> (Vec<u32>, Vec<f64>) {
    match (state, fmu.invalid_parameter()) {
        (S::Instantiated | S::InitializationMode, Some((vr, start, _))) => (vec![vr], vec![start]),
        _ => fmu.probe_input(),
    }
}

/// An instance in `state`, the time of its next step, and an FMU state taken in it (the
/// valid argument of the FMU-state functions) with its serialization.
struct Prepared {
    inst: Instance,
    time: f64,
    fmu_state: sys::fmi3FMUState,
    bytes: Vec<u8>,
}

fn prepare(fmu: &'static Fmu, state: S) -> Prepared {
    let inst = Instance::new(fmu, "table", false);
    let mut time = 0.0;
    match state {
        S::Instantiated => {}
        S::InitializationMode => assert_eq!(inst.enter(0.0, None), OK),
        S::StepMode | S::StepDiscarded | S::StepTerminating | S::Terminated => {
            inst.initialize(0.0);
            for _ in 0..2 {
                assert_eq!(inst.step(time, H), OK);
                time += H;
            }
            if state == S::StepDiscarded {
                let (vrs, start) = fmu.probe_input();
                let mut values = start.clone();
                values[0] = f64::NAN;
                assert_eq!(inst.set_f64(&vrs, &values), OK);
                let (s, o) = inst.step_outputs(time, H);
                assert_eq!(s, DISCARD, "{:?}", inst.texts());
                assert!(!o.terminate_simulation);
                // The master goes on: the input finite again.
                assert_eq!(inst.set_f64(&vrs, &start), OK, "{:?}", inst.texts());
            } else if state == S::StepTerminating {
                let (vrs, start) = fmu.probe_input();
                assert_eq!(inst.set_f64(&vrs, &vec![DIVERGING_U; start.len()]), OK);
                let (s, o) = inst.step_outputs(time, H);
                assert_eq!(s, DISCARD, "{}: {:?}", fmu.identifier, inst.texts());
                assert!(o.terminate_simulation, "{}", fmu.identifier);
                assert_eq!(o.last_successful_time, time);
            } else if state == S::Terminated {
                assert_eq!(inst.terminate(), OK);
            }
        }
        S::Error => {
            let (vr, _, bad) = fmu.invalid_parameter().expect("a parameter with a rule");
            assert_eq!(inst.set_f64(&[vr], &[bad]), OK);
            assert_eq!(inst.enter(0.0, None), OK);
            assert_eq!(inst.exit(), ERROR);
        }
    }
    let fmu_state = inst.get_state();
    let bytes = inst.serialize(fmu_state);
    inst.clear_log();
    Prepared {
        inst,
        time,
        fmu_state,
        bytes,
    }
}

/// The state the instance is in, told apart by calls that are refused (changing
/// nothing) or harmless, and finally by fmi3Terminate (destructive). Error and
/// Terminated answer alike (both are FMI 3's Terminated), and so do Step Mode and Step
/// Mode after a discard ([`observed`]).
fn probe(inst: &Instance) -> S {
    let fmu = inst.fmu;
    let out = fmu.probe_output();
    let get = inst.get_f64_n(&out, fmu.n_values(&out)).0 == OK;
    let (vrs, start) = fmu.probe_input();
    let set = inst.set_f64(&vrs, &start) == OK;
    let terminate = inst.terminate() == OK;
    match (get, set, terminate) {
        (false, true, false) => S::Instantiated,
        (true, true, false) => S::InitializationMode,
        (true, true, true) => S::StepMode,
        (true, false, true) => S::StepTerminating,
        (true, false, false) => S::Terminated,
        other => panic!("no state answers (get, set, terminate) = {other:?}"),
    }
}

/// Calls `function` with valid arguments for `state`; its status (fmi3GetVersion:
/// fmi3OK if it returns "3.0"; fmi3FreeInstance: fmi3OK).
fn call(p: &mut Prepared, function: &str, state: S) -> u32 {
    let inst = &p.inst;
    let (api, c, fmu) = (inst.api(), inst.c, inst.fmu);
    let out = fmu.probe_output();
    let (set_vrs, set_values) = settable(fmu, state);
    let ints = int32(fmu);
    let (int_vrs, int_values): (Vec<u32>, Vec<i32>) = ints.into_iter().unzip();
    let mut f32s = [0f32; 1];
    let strings: [*const std::ffi::c_char; 1] = [null()];
    let mut size = 0usize;
    let mut real = [0.0f64; 4];
    let vr0 = [fmu.time_vr];
    // SAFETY: every pointer points to as many elements as the count passed with it.
    unsafe {
        match function {
            "fmi3GetVersion" => {
                if fmi3::version(fmu) == "3.0" {
                    OK
                } else {
                    ERROR
                }
            }
            "fmi3SetDebugLogging" => inst.set_debug_logging(true, &["logStatusWarning"]),
            "fmi3FreeInstance" => {
                (api.fmi3FreeInstance)(c);
                p.inst.c = null_mut();
                OK
            }
            "fmi3EnterInitializationMode" => inst.enter(0.0, None),
            "fmi3ExitInitializationMode" => inst.exit(),
            "fmi3Terminate" => inst.terminate(),
            "fmi3Reset" => inst.reset(),
            "fmi3GetFloat64" => inst.get_f64_n(&out, fmu.n_values(&out)).0,
            "fmi3GetInt32" => inst.get_i32_n(&int_vrs, int_vrs.len()).0,
            "fmi3GetFloat32" => (api.fmi3GetFloat32)(c, vr0.as_ptr(), 0, f32s.as_mut_ptr(), 0),
            "fmi3SetFloat64" => inst.set_f64(&set_vrs, &set_values),
            "fmi3SetInt32" => inst.set_i32(&int_vrs, &int_values),
            "fmi3SetString" => (api.fmi3SetString)(c, vr0.as_ptr(), 0, strings.as_ptr(), 0),
            "fmi3GetFMUState" => {
                let mut s = null_mut();
                let st = (api.fmi3GetFMUState)(c, &mut s);
                if st == OK {
                    assert_eq!(inst.free_state(&mut s), OK);
                }
                st
            }
            "fmi3SetFMUState" => inst.set_state(p.fmu_state),
            "fmi3FreeFMUState" => inst.free_state(&mut p.fmu_state),
            "fmi3SerializedFMUStateSize" => {
                let st = (api.fmi3SerializedFMUStateSize)(c, p.fmu_state, &mut size);
                if st == OK && size != p.bytes.len() {
                    ERROR
                } else {
                    st
                }
            }
            "fmi3SerializeFMUState" => {
                let mut bytes = vec![0u8; p.bytes.len()];
                let st =
                    (api.fmi3SerializeFMUState)(c, p.fmu_state, bytes.as_mut_ptr(), bytes.len());
                if st == OK && bytes != p.bytes {
                    ERROR
                } else {
                    st
                }
            }
            "fmi3DeserializeFMUState" => match inst.deserialize(&p.bytes) {
                Ok(mut s) => inst.free_state(&mut s),
                Err(st) => st,
            },
            "fmi3DoStep" => inst.step(p.time, H),
            // The capabilities declared false: any arguments (none is read).
            "fmi3EnterEventMode" => (api.fmi3EnterEventMode)(c),
            "fmi3EnterStepMode" => (api.fmi3EnterStepMode)(c),
            "fmi3EnterConfigurationMode" => (api.fmi3EnterConfigurationMode)(c),
            "fmi3ExitConfigurationMode" => (api.fmi3ExitConfigurationMode)(c),
            "fmi3EvaluateDiscreteStates" => (api.fmi3EvaluateDiscreteStates)(c),
            "fmi3UpdateDiscreteStates" => {
                let mut b = [false; 5];
                let [b0, b1, b2, b3, b4] = &mut b;
                (api.fmi3UpdateDiscreteStates)(c, b0, b1, b2, b3, b4, &mut real[0])
            }
            "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => {
                let f = if function == "fmi3GetDirectionalDerivative" {
                    api.fmi3GetDirectionalDerivative
                } else {
                    api.fmi3GetAdjointDerivative
                };
                let (o, i) = ([out[0]], [fmu.probe_input().0[0]]);
                let seed = [1.0; 4];
                f(
                    c,
                    o.as_ptr(),
                    1,
                    i.as_ptr(),
                    1,
                    seed.as_ptr(),
                    1,
                    real.as_mut_ptr(),
                    1,
                )
            }
            "fmi3GetOutputDerivatives" => {
                let order = [1i32];
                (api.fmi3GetOutputDerivatives)(
                    c,
                    out.as_ptr(),
                    1,
                    order.as_ptr(),
                    real.as_mut_ptr(),
                    1,
                )
            }
            "fmi3GetNumberOfVariableDependencies" => {
                (api.fmi3GetNumberOfVariableDependencies)(c, out[0], &mut size)
            }
            "fmi3GetIntervalDecimal" => {
                let mut q = 0;
                (api.fmi3GetIntervalDecimal)(c, vr0.as_ptr(), 1, real.as_mut_ptr(), &mut q)
            }
            "fmi3SetTime" => (api.fmi3SetTime)(c, 0.0),
            "fmi3EnterContinuousTimeMode" => (api.fmi3EnterContinuousTimeMode)(c),
            "fmi3GetNumberOfContinuousStates" => {
                (api.fmi3GetNumberOfContinuousStates)(c, &mut size)
            }
            other => panic!("no call for {other}"),
        }
    }
}

/// The state after an allowed call; None: the instance is gone.
fn after(function: &str, state: S) -> Option<S> {
    Some(match function {
        "fmi3FreeInstance" => return None,
        "fmi3EnterInitializationMode" => S::InitializationMode,
        "fmi3ExitInitializationMode" => S::StepMode,
        "fmi3Terminate" => S::Terminated,
        "fmi3Reset" => S::Instantiated,
        _ => observed(state),
    })
}

/// Allowed calls that change the instance's data (the others leave it bit for bit).
fn changes_data(function: &str) -> bool {
    matches!(
        function,
        "fmi3EnterInitializationMode"
            | "fmi3ExitInitializationMode"
            | "fmi3Terminate"
            | "fmi3Reset"
            | "fmi3DoStep"
    )
}

/// One (function, state) pair on a fresh instance; a failure message, if any.
fn check(fmu: &'static Fmu, function: &str, state: S) -> Result<(), String> {
    let mut p = prepare(fmu, state);
    let before = p.inst.snapshot();
    let status = call(&mut p, function, state);
    let texts = p.inst.texts();
    let ctx = format!(
        "{} {function} in {state:?}: {} {texts:?}",
        fmu.identifier,
        fmi3::status_name(status)
    );
    if !p.inst.c.is_null() {
        p.inst.assert_log_well_formed();
    }
    let ok = NEVER.iter().all(|f| *f != function) && allowed(function, fmu, state);
    if ok {
        if status != OK && !(function == "fmi3DoStep" && status == WARNING) {
            return Err(format!("{ctx}: allowed by FMI 3.0: want fmi3OK"));
        }
        let Some(expected) = after(function, state) else {
            return Ok(());
        };
        if !changes_data(function) && p.inst.snapshot() != before {
            return Err(format!(
                "{ctx}: an allowed call changed the instance's data"
            ));
        }
        let now = probe(&p.inst);
        if now != expected {
            return Err(format!("{ctx}: in {now:?} afterwards, want {expected:?}"));
        }
    } else {
        if status != ERROR {
            return Err(format!("{ctx}: not allowed by FMI 3.0: want fmi3Error"));
        }
        let logged = p.inst.messages().iter().any(|m| {
            m.status == ERROR && m.category == "logStatusError" && m.text.contains(function)
        });
        if !logged {
            return Err(format!("{ctx}: refused without an error naming {function}"));
        }
        if p.inst.snapshot() != before {
            return Err(format!("{ctx}: a refused call changed the instance's data"));
        }
        let expected = observed(state);
        let now = probe(&p.inst);
        if now != expected {
            return Err(format!(
                "{ctx}: a refused call moved the instance to {now:?}"
            ));
        }
    }
    Ok(())
}

#[test]
fn every_function_in_every_state_follows_the_fmi3_rules() {
    // The table and the refused list cover every exported function but the three
    // instantiations (checked below) and the rest of the never-supported ones, which
    // share `NEVER`'s implementation (src/fmi3/abi.rs `unsupported`, `no_such_type`).
    for f in TABLE.iter().map(|(f, _)| *f).chain(NEVER.iter().copied()) {
        assert!(
            fmi3::API_FUNCTIONS.contains(&f),
            "{f} is not an FMI 3 function"
        );
    }
    let mut failures = Vec::new();
    let mut pairs = 0;
    for fmu in fmi3::fmus() {
        for state in states(fmu) {
            for function in TABLE.iter().map(|(f, _)| *f).chain(NEVER.iter().copied()) {
                pairs += 1;
                if let Err(e) = check(fmu, function, state) {
                    failures.push(e);
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {pairs} (FMU, function, state) checks failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn instantiation_checks_its_arguments() {
    for fmu in fmi3::fmus() {
        let log = harness::LogSink::default();
        let wrong = c"{not-the-token}";
        let c = fmi3::instantiate(fmu, "i", wrong.as_ptr(), false, &log);
        assert!(c.is_null(), "{}: a wrong token is refused", fmu.identifier);
        let texts: Vec<String> = log.messages().into_iter().map(|m| m.text).collect();
        assert!(
            texts.len() == 1
                && texts[0].contains("fmi3InstantiateCoSimulation")
                && texts[0].contains("instantiationToken"),
            "{}: {texts:?}",
            fmu.identifier
        );
        log.clear();
        let other = fmu.other();
        let c = fmi3::instantiate(fmu, "i", other.token.as_ptr(), false, &log);
        assert!(
            c.is_null(),
            "{}: {}'s token",
            fmu.identifier,
            other.identifier
        );
        let c = fmi3::instantiate(fmu, "", fmu.token.as_ptr(), false, &log);
        assert!(c.is_null(), "{}: an empty instance name", fmu.identifier);
        // Model Exchange and Scheduled Execution: Co-Simulation only, logged.
        log.clear();
        let env = &log as *const harness::LogSink as sys::fmi3InstanceEnvironment;
        // SAFETY: valid strings; the callbacks are the recording one or NULL.
        let (me, se) = unsafe {
            (
                (fmu.api.fmi3InstantiateModelExchange)(
                    c"i".as_ptr(),
                    fmu.token.as_ptr(),
                    fmu.resource_path_ptr(),
                    false,
                    false,
                    env,
                    fmi3::logger(),
                ),
                (fmu.api.fmi3InstantiateScheduledExecution)(
                    c"i".as_ptr(),
                    fmu.token.as_ptr(),
                    fmu.resource_path_ptr(),
                    false,
                    false,
                    env,
                    fmi3::logger(),
                    None,
                    None,
                    None,
                ),
            )
        };
        assert!(me.is_null() && se.is_null(), "{}", fmu.identifier);
        let texts: Vec<String> = log.messages().into_iter().map(|m| m.text).collect();
        assert!(
            texts.len() == 2
                && texts[0].contains("fmi3InstantiateModelExchange")
                && texts[1].contains("fmi3InstantiateScheduledExecution"),
            "{}: {texts:?}",
            fmu.identifier
        );
        if fmu.robot.is_some() {
            // A generated FMU reads its robot from resources/: none, no instance.
            let name = c"i";
            // SAFETY: valid strings, NULL resourcePath.
            let c = unsafe {
                (fmu.api.fmi3InstantiateCoSimulation)(
                    name.as_ptr(),
                    fmu.token.as_ptr(),
                    null(),
                    false,
                    false,
                    false,
                    false,
                    null(),
                    0,
                    env,
                    fmi3::logger(),
                    None,
                )
            };
            assert!(c.is_null(), "{}: no resources", fmu.identifier);
        }
    }
}

/// Every refusal of a get or set with these arguments: fmi3Error, logged with the
/// function's name and `what`, nothing written to the values, nothing changed.
#[test]
fn bad_value_references_counts_types_and_time_are_refused() {
    for fmu in fmi3::fmus() {
        let inst = Instance::new(fmu, "args", false);
        inst.initialize(0.0);
        assert_eq!(inst.step(0.0, H), OK);
        let before = inst.snapshot();
        let (input, start) = fmu.probe_input();
        let out = fmu.probe_output();
        let n_out = fmu.n_values(&out);
        let past = fmu.variables.iter().map(|v| v.vr).max().unwrap() + 1;
        let refused = |status: u32, function: &str, what: &str| {
            assert_eq!(status, ERROR, "{} {function} ({what})", fmu.identifier);
            let last = inst.texts().pop().unwrap_or_default();
            assert!(
                last.contains(function) && last.contains(what),
                "{} {function}: the message names {what:?}: {last:?}",
                fmu.identifier
            );
            inst.assert_log_well_formed();
            assert!(
                inst.snapshot() == before,
                "{}: {function} changed data",
                fmu.identifier
            );
        };
        for n in [n_out - 1, n_out + 1, 0] {
            let (s, v) = inst.get_f64_n(&out, n);
            refused(s, "fmi3GetFloat64", &format!("nValues = {n}"));
            assert!(v.iter().all(|x| x.is_nan()), "nothing written");
        }
        let mut longer = start.clone();
        longer.push(0.0);
        refused(
            inst.set_f64(&input, &longer),
            "fmi3SetFloat64",
            &format!("nValues = {}", longer.len()),
        );
        refused(
            inst.set_f64(&input, &start[..start.len() - 1]),
            "fmi3SetFloat64",
            "nValues",
        );
        refused(
            inst.get_f64_n(&[past], 1).0,
            "fmi3GetFloat64",
            &format!("{past}"),
        );
        refused(
            inst.set_f64(&[past], &[0.0]),
            "fmi3SetFloat64",
            &format!("{past}"),
        );
        refused(
            inst.set_f64(&[fmu.time_vr], &[0.0]),
            "fmi3SetFloat64",
            "time",
        );
        // A Float64 variable through the Int32 functions, an Int32 through Float64.
        refused(
            inst.get_i32_n(&out, n_out).0,
            "fmi3GetInt32",
            fmu.kind.probe_output_name(),
        );
        if let Some((vr, _)) = int32(fmu) {
            refused(inst.get_f64_n(&[vr], 1).0, "fmi3GetFloat64", "Int32");
        }
        refused(
            // SAFETY: a NULL values array with nValues > 0: refused before any access.
            unsafe { (fmu.api.fmi3GetFloat64)(inst.c, out.as_ptr(), out.len(), null_mut(), n_out) },
            "fmi3GetFloat64",
            "NULL",
        );
        let mut b = [false; 1];
        // SAFETY: arrays of the lengths passed.
        let s = unsafe { (fmu.api.fmi3GetBoolean)(inst.c, out.as_ptr(), 1, b.as_mut_ptr(), 1) };
        refused(s, "fmi3GetBoolean", fmu.kind.probe_output_name());
        // The time reads back as the end of the last step; with the probed output.
        let with_time: Vec<u32> = std::iter::once(fmu.time_vr)
            .chain(out.iter().copied())
            .collect();
        let (s, v) = inst.get_f64_n(&with_time, 1 + n_out);
        assert_eq!(s, OK);
        assert_eq!(v[0], H, "{}: time after one step", fmu.identifier);
        assert!(v[1..].iter().all(|x| x.is_finite()));
    }
}

#[test]
fn a_non_finite_input_discards_the_step_naming_the_input() {
    for fmu in fmi3::fmus() {
        if !fmu.kind.discards_non_finite_inputs() {
            continue;
        }
        for bad in [f64::NAN, f64::INFINITY] {
            // Logging on: a discard is reported in logStatusDiscard, which loggingOn
            // enables (errors are logged regardless).
            let inst = Instance::new(fmu, "nan", true);
            inst.initialize(0.0);
            let (input, mut values) = fmu.probe_input();
            let k = values.len() - 1;
            values[k] = bad;
            assert_eq!(inst.set_f64(&input, &values), OK);
            inst.clear_log();
            let (s, o) = inst.step_outputs(0.0, H);
            assert_eq!(s, DISCARD, "{}: {:?}", fmu.identifier, inst.texts());
            assert_eq!(o.last_successful_time, 0.0, "no step succeeded");
            assert!(!o.event_handling_needed && !o.early_return);
            let name = format!("{}[{}]", fmu.kind.probe_input_name(), k + 1);
            let discards: Vec<_> = inst
                .messages()
                .into_iter()
                .filter(|m| m.status == DISCARD)
                .collect();
            assert!(
                discards.len() == 1
                    && discards[0].category == "logStatusDiscard"
                    && discards[0].text.contains(&name)
                    && discards[0].text.contains("fmi3DoStep"),
                "{}: one discard naming {name}: {:?}",
                fmu.identifier,
                inst.texts()
            );
            inst.assert_log_well_formed();
            // Still Step Mode (FMI 3.0.2 §2.2.4, §4.2.1): the same call discards again, and
            // with the input finite again the instance is the one that never saw the bad
            // value (its FMU state bit for bit) and steps as that one does.
            assert!(!o.terminate_simulation, "{}", fmu.identifier);
            assert_eq!(inst.step(0.0, H), DISCARD, "{}", fmu.identifier);
            let (_, start) = fmu.probe_input();
            assert_eq!(inst.set_f64(&input, &start), OK, "{:?}", inst.texts());
            let fresh = Instance::new(fmu, "nan", true);
            fresh.initialize(0.0);
            assert_eq!(fresh.set_f64(&input, &start), OK);
            assert!(
                inst.snapshot() == fresh.snapshot(),
                "{}: the FMU state after the discard",
                fmu.identifier
            );
            assert_eq!(
                drive(&inst, 0.0, 5),
                drive(&fresh, 0.0, 5),
                "{}",
                fmu.identifier
            );
            inst.assert_log_well_formed();
        }
    }
}

/// A closed loop goes on after discarded steps (FMI 3.0.2 §2.2.4: "the computation may
/// continue"): at step 30 the controller's theta and then the plant's u are NaN, both
/// steps are discarded without terminateSimulation, the master sets the measured values
/// again and the loop continues; the next 30 steps equal those of a loop that never
/// saw the bad values, bit for bit. Then the plant's arm diverges under a huge current:
/// terminateSimulation = true, a further step or set is refused naming it, and
/// fmi3SetFMUState to the state before rewinds the plant into Step Mode, from where the
/// run again equals the undisturbed one.
#[test]
fn a_closed_loop_goes_on_after_a_discarded_step_as_if_it_never_happened() {
    const STEPS: usize = 60;
    for (c, p) in fmi3::pairs() {
        let who = format!("{} + {}", c.identifier, p.identifier);
        let mut want = fmi3::ClosedLoop::of(c, p, "undisturbed");
        want.initialize();
        let want = want.run(STEPS);
        let mut l = fmi3::ClosedLoop::of(c, p, "disturbed");
        l.initialize();
        let mut got = l.run(STEPS / 2);
        let t = l.k as f64 * l.h;
        let (theta, u) = (c.vector("theta"), p.vector("u"));
        for (inst, vrs) in [(&l.ctrl, &theta), (&l.plant, &u)] {
            let nan = vec![f64::NAN; inst.fmu.n_values(vrs)];
            assert_eq!(inst.set_f64(vrs, &nan), OK);
            let (s, o) = inst.step_outputs(t, l.h);
            assert_eq!(s, DISCARD, "{who}: {:?}", inst.texts());
            assert!(
                !o.terminate_simulation && o.last_successful_time == t,
                "{who}"
            );
        }
        // The plant: a step under a diverging current asks to terminate.
        let before = l.plant.get_state();
        let n_u = p.n_values(&u);
        assert_eq!(l.plant.set_f64(&u, &vec![DIVERGING_U; n_u]), OK);
        let (s, o) = l.plant.step_outputs(t, l.h);
        assert_eq!(s, DISCARD, "{who}: {:?}", l.plant.texts());
        assert!(
            o.terminate_simulation && o.last_successful_time == t,
            "{who}"
        );
        l.plant.clear_log();
        assert_eq!(l.plant.step(t, l.h), ERROR);
        assert_eq!(l.plant.set_f64(&u, &vec![0.0; n_u]), ERROR);
        let refusals = l.plant.texts();
        assert!(
            refusals.len() == 2
                && refusals[0].contains("fmi3DoStep")
                && refusals[1].contains("fmi3SetFloat64")
                && refusals
                    .iter()
                    .all(|m| m.contains("terminateSimulation = true")),
            "{who}: {refusals:?}"
        );
        l.plant.assert_log_well_formed();
        let mut before = before;
        assert_eq!(l.plant.set_state(before), OK);
        assert_eq!(l.plant.free_state(&mut before), OK);
        got.extend(l.run(STEPS - STEPS / 2));
        assert!(
            got == want,
            "{who}: the run after the discarded steps differs"
        );
    }
}

/// A controller's first step discarded for a non-finite control-law output (finite
/// inputs: huge joint and task rates, and x 1 µm off) changes nothing of the model (FMI 3.0.2
/// §2.2.4: "the FMU is in the same state as before the call"): retried with the plant's
/// measurement it is the step of a fresh instance, and so is the FMU state afterwards,
/// bit for bit. (A generated controller latches the start of its reference at its first
/// step, `circle_center_source = start`: the discarded step must not.)
#[test]
fn a_discarded_first_step_changes_nothing_of_the_controller() {
    let names = ["theta", "theta_dot", "x", "x_dot"];
    for (c, p) in fmi3::pairs() {
        if c.kind != Kind::Controller {
            continue;
        }
        let plant = Instance::new(p, "plant", false);
        plant.initialize(0.0);
        let p_vrs: Vec<u32> = names.iter().flat_map(|n| p.vector(n)).collect();
        let c_vrs: Vec<u32> = names.iter().flat_map(|n| c.vector(n)).collect();
        let y = plant.get_f64(&p_vrs);
        let sizes: Vec<usize> = names.iter().map(|n| c.n_values(&c.vector(n))).collect();
        let mut bad = y.clone();
        let x_at = sizes[0] + sizes[1];
        bad[sizes[0]..x_at].fill(1e300);
        bad[x_at + sizes[2]..].fill(1e300);
        bad[x_at] += 1e-6;
        let [a, b] = ["retried", "fresh"].map(|name| {
            // Logging on: the discard is logged (logStatusDiscard).
            let inst = Instance::new(c, name, true);
            // No current limit (0 = off): a generated controller would clip u.
            for u_max in c
                .variables
                .iter()
                .filter(|v| v.name.split('[').next() == Some("u_max"))
            {
                assert_eq!(inst.set_f64(&[u_max.vr], &vec![0.0; u_max.len]), OK);
            }
            assert_eq!(inst.enter(0.0, None), OK);
            assert_eq!(inst.set_f64(&c_vrs, &y), OK);
            assert_eq!(inst.exit(), OK, "{:?}", inst.texts());
            inst
        });
        assert_eq!(a.set_f64(&c_vrs, &bad), OK);
        assert_eq!(a.step(0.0, H), DISCARD, "{}: {:?}", c.identifier, a.texts());
        assert!(
            a.texts().iter().any(|m| m.contains("non-finite current")),
            "{}: {:?}",
            c.identifier,
            a.texts()
        );
        assert_eq!(a.set_f64(&c_vrs, &y), OK);
        assert!(
            a.snapshot() == b.snapshot(),
            "{}: the FMU state after the discarded step",
            c.identifier
        );
        assert_eq!(a.step(0.0, H), b.step(0.0, H), "{}", c.identifier);
        let outputs = c.vrs_of(Causality::Output, BaseType::Real);
        let bits = |i: &Instance| -> Vec<u64> {
            i.get_f64(&outputs).iter().map(|v| v.to_bits()).collect()
        };
        assert_eq!(bits(&a), bits(&b), "{}", c.identifier);
        assert!(a.snapshot() == b.snapshot(), "{}", c.identifier);
    }
}

/// Runs `n` steps of `inst` from `t0`, the probed input following a fixed signal; every
/// Float64 output after each step, as bit patterns.
fn drive(inst: &Instance, t0: f64, n: usize) -> Vec<Vec<u64>> {
    let fmu = inst.fmu;
    let (input, start) = fmu.probe_input();
    let outputs = fmu.vrs_of(Causality::Output, BaseType::Real);
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * H;
            let values: Vec<f64> = start
                .iter()
                .enumerate()
                .map(|(i, s)| s + 0.01 * (t * (i + 1) as f64 * 7.0).sin())
                .collect();
            assert_eq!(inst.set_f64(&input, &values), OK);
            let s = inst.step(t, H);
            assert!(
                s == OK || s == WARNING,
                "{}: {:?}",
                fmu.identifier,
                inst.texts()
            );
            inst.get_f64(&outputs).iter().map(|v| v.to_bits()).collect()
        })
        .collect()
}

#[test]
fn fmu_state_moves_between_instances_and_reset_gives_a_fresh_instance() {
    for fmu in fmi3::fmus() {
        let a = Instance::new(fmu, "a", false);
        a.initialize(0.0);
        drive(&a, 0.0, 30);
        let mut sa = a.get_state();
        let bytes = a.serialize(sa);
        let continued = drive(&a, 30.0 * H, 30);
        // Back to the state: the same continuation, in A and in a second instance B
        // (initialized elsewhere, at another time) that deserializes A's bytes.
        assert_eq!(a.set_state(sa), OK);
        assert_eq!(
            drive(&a, 30.0 * H, 30),
            continued,
            "{}: A again",
            fmu.identifier
        );
        let b = Instance::new(fmu, "b", false);
        b.initialize(1.0);
        let mut sb = b.deserialize(&bytes).expect("A's state");
        assert_eq!(b.set_state(sb), OK, "{:?}", b.texts());
        assert_eq!(drive(&b, 30.0 * H, 30), continued, "{}: B", fmu.identifier);
        // Another FMU's state is refused, naming the function.
        let other = Instance::new(fmu.other(), "o", false);
        other.initialize(0.0);
        let foreign = other.snapshot();
        assert_eq!(b.deserialize(&foreign), Err(ERROR), "{}", fmu.identifier);
        assert!(b.texts().pop().unwrap().contains("fmi3DeserializeFMUState"));
        // A's FMU state pointer is not B's.
        assert_eq!(b.set_state(sa), ERROR);
        assert_eq!(a.free_state(&mut sa), OK);
        assert_eq!(b.free_state(&mut sb), OK);
        assert!(sa.is_null() && sb.is_null());
        // fmi3Reset, then the run of a fresh instance.
        let fresh = Instance::new(fmu, "fresh", false);
        fresh.initialize(0.0);
        let want = drive(&fresh, 0.0, 20);
        for inst in [&a, &b] {
            assert_eq!(inst.reset(), OK);
            inst.initialize(0.0);
            assert_eq!(
                drive(inst, 0.0, 20),
                want,
                "{}: after reset",
                fmu.identifier
            );
        }
        a.assert_log_well_formed();
        b.assert_log_well_formed();
    }
}

#[test]
fn closed_loops_on_threads_match_sequential_runs() {
    const LOOPS: usize = 8;
    const THREADS: usize = 4;
    const STEPS: usize = 400;
    let pairs = fmi3::pairs();
    let make = |i: usize| {
        let (c, p) = pairs[i % pairs.len()];
        let mut l = fmi3::ClosedLoop::of(c, p, &format!("loop{i}"));
        let radius = c.variable("circle_radius");
        l.ctrl_parameters
            .push((radius.vr, vec![radius.start[0] * (0.5 + 0.05 * i as f64)]));
        l
    };
    let expected: Vec<Vec<Vec<u64>>> = (0..LOOPS)
        .map(|i| {
            let mut l = make(i);
            l.initialize();
            l.run(STEPS)
        })
        .collect();
    for i in 0..LOOPS {
        for j in 0..i {
            assert_ne!(expected[i], expected[j], "loops {i} and {j} must differ");
        }
    }
    let mut loops: Vec<fmi3::ClosedLoop> = (0..LOOPS).map(make).collect();
    let mut got: Vec<Vec<Vec<u64>>> = vec![Vec::new(); LOOPS];
    std::thread::scope(|scope| {
        let per = LOOPS / THREADS;
        for (chunk, out) in loops.chunks_mut(per).zip(got.chunks_mut(per)) {
            scope.spawn(move || {
                chunk.iter_mut().for_each(fmi3::ClosedLoop::initialize);
                for _ in 0..STEPS {
                    for (l, r) in chunk.iter_mut().zip(out.iter_mut()) {
                        r.push(l.step());
                    }
                }
            });
        }
    });
    for (i, (g, w)) in got.iter().zip(&expected).enumerate() {
        assert!(
            g == w,
            "loop {i}: the threaded run differs from the sequential one"
        );
    }
    for l in &loops {
        assert!(l.ctrl.messages().is_empty() && l.plant.messages().is_empty());
    }
}

/// One random call with random (valid-pointer) arguments; its name and status.
fn random_call(
    rng: &mut Rng,
    inst: &Instance,
    states: &mut Vec<sys::fmi3FMUState>,
) -> (&'static str, u32) {
    let fmu = inst.fmu;
    let vars = &fmu.variables;
    let pick_vr = |rng: &mut Rng| match rng.below(10) {
        0 => fmu.time_vr,
        1 => rng.below(1000) as u32,
        _ => rng.pick(vars).vr,
    };
    let real = |rng: &mut Rng| match rng.below(6) {
        0 => *rng.pick(&[f64::NAN, f64::INFINITY, -0.0, 1e300, 5e-324]),
        1 => f64::from_bits(rng.next_u64()),
        _ => rng.uniform(-2.0, 2.0),
    };
    let nvr = rng.below(4) as usize;
    let vrs: Vec<u32> = (0..nvr).map(|_| pick_vr(rng)).collect();
    // Mostly the right count, sometimes off by one.
    let right: usize = vrs
        .iter()
        .map(|&v| vars.iter().find(|x| x.vr == v).map_or(1, |x| x.len))
        .sum();
    let n = match rng.below(8) {
        0 => right + 1,
        1 => right.saturating_sub(1),
        _ => right,
    };
    let t = rng.below(5) as f64 * H;
    match rng.below(16) {
        0 => (
            "fmi3EnterInitializationMode",
            inst.enter(t, rng.chance(30).then_some(t + 1.0)),
        ),
        1 => ("fmi3ExitInitializationMode", inst.exit()),
        2..=4 => ("fmi3DoStep", inst.step(t, *rng.pick(&[H, 0.0, -H, 1.0]))),
        5 => ("fmi3Terminate", inst.terminate()),
        6 => ("fmi3Reset", inst.reset()),
        7 | 8 => ("fmi3GetFloat64", inst.get_f64_n(&vrs, n).0),
        9 | 10 => {
            let values: Vec<f64> = (0..n).map(|_| real(rng)).collect();
            ("fmi3SetFloat64", inst.set_f64(&vrs, &values))
        }
        11 => ("fmi3GetInt32", inst.get_i32_n(&vrs, n).0),
        12 => {
            let values: Vec<i32> = (0..n).map(|_| rng.below(5) as i32 - 1).collect();
            ("fmi3SetInt32", inst.set_i32(&vrs, &values))
        }
        13 => {
            let mut s = null_mut();
            // SAFETY: our instance, a state variable to write.
            let st = unsafe { (fmu.api.fmi3GetFMUState)(inst.c, &mut s) };
            if st == OK {
                states.push(s);
            }
            ("fmi3GetFMUState", st)
        }
        14 => {
            let s = if states.is_empty() {
                null_mut()
            } else {
                *rng.pick(states)
            };
            ("fmi3SetFMUState", inst.set_state(s))
        }
        _ => {
            let bytes = inst.snapshot();
            let cut = rng.below(bytes.len() as u64 + 1) as usize;
            match inst.deserialize(&bytes[..cut]) {
                Ok(s) => {
                    states.push(s);
                    ("fmi3DeserializeFMUState", OK)
                }
                Err(st) => ("fmi3DeserializeFMUState", st),
            }
        }
    }
}

#[test]
fn random_call_sequences_keep_every_instance_usable() {
    let budget = Duration::from_secs_f64(
        std::env::var("FUZZ_SECONDS")
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(3.0),
    );
    let seed: u64 = std::env::var("FUZZ_SEED").map_or_else(
        |_| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
        },
        |s| s.trim().parse().expect("FUZZ_SEED is a u64"),
    );
    // Straight to stderr: visible even if a crash aborts the process.
    let _ = writeln!(
        std::io::stderr(),
        "fmi3 fuzz: FUZZ_SEED={seed} FUZZ_SECONDS={}",
        budget.as_secs_f64()
    );
    let fmus = fmi3::fmus();
    let start = Instant::now();
    let (mut sequences, mut calls) = (0u64, 0u64);
    while sequences < fmus.len() as u64 || start.elapsed() < budget {
        let fmu = &fmus[sequences as usize % fmus.len()];
        let mut rng = Rng::new(seed ^ sequences.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let inst = Instance::new(fmu, "fuzz", rng.chance(50));
        let mut states = Vec::new();
        for _ in 0..200 {
            let (f, s) = random_call(&mut rng, &inst, &mut states);
            calls += 1;
            assert!(
                s < FATAL,
                "seed {seed}, sequence {sequences} ({}): {f} returned {s}",
                fmu.identifier
            );
        }
        inst.assert_log_well_formed();
        for mut s in states {
            let _ = inst.free_state(&mut s);
        }
        assert_eq!(inst.reset(), OK, "seed {seed}, sequence {sequences}");
        inst.initialize(0.0);
        for k in 0..10 {
            assert_eq!(
                inst.step(k as f64 * H, H),
                OK,
                "seed {seed}, sequence {sequences}"
            );
        }
        sequences += 1;
    }
    let _ = writeln!(
        std::io::stderr(),
        "fmi3 fuzz: {sequences} sequences, {calls} calls, seed {seed}"
    );
}
