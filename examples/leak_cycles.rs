//! Instantiate / set up / initialize / step / get-set-serialize FMU state / free, over
//! and over, for every packaged FMU (target/fmu/*.fmu, harness `fmus`, through the
//! C ABI): CYCLES for each of the paper's controller and plant, CYCLES / 500 (at least
//! 10; cycle 0 takes every rare path) for NullController and each generated FMU (the same
//! FMI layer, src/fmi2, with their own instantiate, resource and restore paths; under
//! valgrind a generated FMU's cycle costs about 25 paper cycles, its instantiation
//! building the chain from the URDF). The workload
//! `scripts/leak-check` runs under valgrind to show that nothing leaks and no memory
//! error happens. Every cycle also takes one of the less common paths (a refused call,
//! a discarded step and fmi2Reset (FMI 3: a discarded step, the next step, then
//! fmi3Reset), an invalid parameter and the Error state, a refused
//! instantiation, FMU states left for fmi2FreeInstance to free, logging on). Every 10th
//! cycle also passes pointers that are not live components of the FMU to every function
//! of its API (freed, a second fmi2FreeInstance, the other FMU's component, an FMU state):
//! each must be refused without reading the memory behind it, which valgrind would
//! report as an invalid read.
//!
//!
//! The same FMUs through FMI 3 (issue 21: target/fmu3/*.fmu, harness `fmi3::fmus`, the
//! same binaries' `fmi3*` functions): [`cycle3`], CYCLES / 10 (at least 10) for each of
//! the paper's controller and plant and 1 for every other FMU (cycle 0, which takes every
//! rare path; the FMI 3 functions are the same generic code for every model, which the
//! paper pair's cycles run through every branch, and under FMI 3 is the shared layer the
//! FMI 2 cycles check: what FMI 3 adds is instantiation, the array get/set and
//! fmi3DoStep's outputs).
//!
//! Usage: leak_cycles [CYCLES (default 10000)] [STEPS per cycle (default 3)]

use std::ffi::CString;
use std::ptr::null;

use harness::fmi3;
use harness::*;

fn cycle(fmu: &'static Fmu, i: usize, steps: usize) -> u32 {
    let h = 1e-4; // below the controller's step-size bound: steps return fmi2OK
    let mut refused = 0;
    if i.is_multiple_of(13) {
        // A refused instantiation (wrong GUID): NULL, one message, nothing kept.
        let log = LogSink::default();
        let cb = callbacks(&log);
        let name = CString::new("leak").unwrap();
        let guid = CString::new("{not-the-guid}").unwrap();
        // SAFETY: valid arguments.
        let c = unsafe {
            (fmu.api.fmi2Instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                null(),
                &cb,
                0,
                0,
            )
        };
        assert!(c.is_null());
        refused += 1;
    }
    let inst = Instance::new(fmu, "leak", i.is_multiple_of(3));
    if let Some((vr, _, bad)) = fmu.invalid_parameter().filter(|_| i.is_multiple_of(11)) {
        // An invalid parameter: exit -> Error, then fmi2Reset.
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.set_real(vr, bad), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), ERROR);
        assert_eq!(inst.reset(), OK);
    }
    inst.initialize(0.0);
    let mut t = 0.0;
    for _ in 0..steps {
        assert_eq!(inst.step(t, h), OK);
        t += h;
    }
    let mut s = inst.get_state();
    assert_eq!(inst.step(t, h), OK);
    assert_eq!(inst.set_state(s), OK);
    if i.is_multiple_of(2) {
        let bytes = inst.serialize(s);
        let mut d = inst.deserialize(&bytes).expect("own state");
        assert_eq!(inst.set_state(d), OK);
        assert_eq!(inst.free_state(&mut d), OK);
        // A broken buffer: refused, nothing allocated.
        assert_eq!(inst.deserialize(&bytes[..bytes.len() / 2]), Err(ERROR));
        refused += 1;
    }
    if !i.is_multiple_of(3) {
        assert_eq!(inst.free_state(&mut s), OK);
    } // else: left for fmi2FreeInstance to free
      // A refused call (logged although loggingOn may be false).
    assert_eq!(inst.step(t + 1.0, h), ERROR);
    refused += 1;
    if i.is_multiple_of(7) && fmu.discards_non_finite_inputs() {
        // A discarded step, then fmi2Reset.
        let (vr, _) = fmu.probe_input();
        assert_eq!(inst.set_real(vr, f64::NAN), OK);
        assert_eq!(inst.step(t, h), DISCARD);
        assert_eq!(inst.reset(), OK);
        inst.initialize(0.0);
        assert_eq!(inst.step(0.0, h), OK);
    }
    if i.is_multiple_of(10) {
        refused += stale_pointers(fmu, &inst);
    }
    assert_eq!(inst.terminate(), OK);
    inst.free();
    refused
}

/// Calls every function with a freed component, a component of the other FMU and an FMU
/// state of `inst` passed as a component; all refused. Returns the number of calls.
fn stale_pointers(fmu: &'static Fmu, inst: &Instance) -> u32 {
    let foreign = Instance::new(fmu.other(), "foreign", false);
    let mut state = inst.get_state();
    // Freed last: an allocation after it could reuse its address.
    let freed = Instance::new(fmu, "freed", true);
    let freed_c = freed.c;
    freed.free();
    let mut refused = 0;
    for c in [freed_c, foreign.c, state as sys::fmi2Component] {
        // SAFETY: the FMU must refuse these without reading through them.
        let (results, written) = unsafe { call_every_function(&fmu.api, c) };
        assert!(written.is_null());
        for (function, s) in results {
            assert_eq!(s, ERROR, "{function}");
            refused += 1;
        }
        // SAFETY: a second free (or a free of a foreign pointer) does nothing.
        unsafe { (fmu.api.fmi2FreeInstance)(c) };
    }
    assert_eq!(inst.free_state(&mut state), OK);
    refused
}

/// One FMI 3 cycle of `fmu` (the FMI 2 [`cycle`]'s paths, in FMI 3 calls).
fn cycle3(fmu: &'static fmi3::Fmu, i: usize, steps: usize) -> u32 {
    let h = 1e-4;
    let mut refused = 0;
    if i.is_multiple_of(13) {
        let log = LogSink::default();
        let c = fmi3::instantiate(fmu, "leak", c"{not-the-token}".as_ptr(), false, &log);
        assert!(c.is_null());
        refused += 1;
    }
    let inst = fmi3::Instance::new(fmu, "leak", i.is_multiple_of(3));
    if let Some((vr, _, bad)) = fmu.invalid_parameter().filter(|_| i.is_multiple_of(11)) {
        assert_eq!(inst.set_f64(&[vr], &[bad]), fmi3::OK);
        assert_eq!(inst.enter(0.0, None), fmi3::OK);
        assert_eq!(inst.exit(), fmi3::ERROR);
        assert_eq!(inst.reset(), fmi3::OK);
    }
    inst.initialize(0.0);
    let (input, start) = fmu.probe_input();
    let outputs = fmu.vrs_of(fmi3::Causality::Output, fmi3::BaseType::Real);
    let mut t = 0.0;
    for _ in 0..steps {
        assert_eq!(inst.set_f64(&input, &start), fmi3::OK);
        assert_eq!(inst.step(t, h), fmi3::OK);
        assert!(inst.get_f64(&outputs).iter().all(|v| v.is_finite()));
        t += h;
    }
    let mut s = inst.get_state();
    assert_eq!(inst.step(t, h), fmi3::OK);
    assert_eq!(inst.set_state(s), fmi3::OK);
    if i.is_multiple_of(2) {
        let bytes = inst.serialize(s);
        let mut d = inst.deserialize(&bytes).expect("own state");
        assert_eq!(inst.set_state(d), fmi3::OK);
        assert_eq!(inst.free_state(&mut d), fmi3::OK);
        assert_eq!(
            inst.deserialize(&bytes[..bytes.len() / 2]),
            Err(fmi3::ERROR)
        );
        refused += 1;
    }
    if !i.is_multiple_of(3) {
        assert_eq!(inst.free_state(&mut s), fmi3::OK);
    } // else: left for fmi3FreeInstance to free
      // Refused: a step at the wrong time, a get with a wrong count (both logged).
    assert_eq!(inst.step(t + 1.0, h), fmi3::ERROR);
    assert_eq!(inst.get_f64_n(&outputs, 1).0, fmi3::ERROR);
    refused += 2;
    if i.is_multiple_of(7) && fmu.kind.discards_non_finite_inputs() {
        let nan = vec![f64::NAN; start.len()];
        assert_eq!(inst.set_f64(&input, &nan), fmi3::OK);
        assert_eq!(inst.step(t, h), fmi3::DISCARD);
        // Still Step Mode (FMI 3.0.2 §2.2.4): finite inputs again, and it goes on.
        assert_eq!(inst.set_f64(&input, &start), fmi3::OK);
        assert_eq!(inst.step(t, h), fmi3::OK);
        assert_eq!(inst.reset(), fmi3::OK);
        inst.initialize(0.0);
        assert_eq!(inst.step(0.0, h), fmi3::OK);
    }
    if i.is_multiple_of(10) {
        // A freed instance and one of the other FMU: refused without being read.
        let foreign = fmi3::Instance::new(fmu.other(), "foreign", false);
        let freed = fmi3::Instance::new(fmu, "freed", true);
        let freed_c = freed.c;
        freed.free();
        for c in [freed_c, foreign.c] {
            let mut v = [0.0; 2];
            // SAFETY: the FMU must refuse these pointers without reading through them.
            unsafe {
                assert_eq!(
                    (fmu.api.fmi3DoStep)(
                        c, 0.0, h, true, &mut false, &mut false, &mut false, &mut v[0]
                    ),
                    fmi3::ERROR
                );
                assert_eq!(
                    (fmu.api.fmi3GetFloat64)(c, input.as_ptr(), 1, v.as_mut_ptr(), 1),
                    fmi3::ERROR
                );
                assert_eq!((fmu.api.fmi3Reset)(c), fmi3::ERROR);
                (fmu.api.fmi3FreeInstance)(c);
            }
            refused += 3;
        }
    }
    assert_eq!(inst.terminate(), fmi3::OK);
    inst.free();
    refused
}

fn main() {
    let mut args = std::env::args().skip(1);
    let cycles: usize = args.next().map_or(10_000, |a| a.parse().expect("CYCLES"));
    let steps: usize = args.next().map_or(3, |a| a.parse().expect("STEPS"));
    let start = std::time::Instant::now();
    let mut refused = 0;
    let mut total = 0;
    for fmu in fmus() {
        let n = if fmu.robot.is_none() && fmu.kind != Kind::Null {
            cycles
        } else {
            (cycles / 500).max(10)
        };
        for i in 0..n {
            refused += cycle(fmu, i, steps);
        }
        total += n;
    }
    let fmi2_seconds = start.elapsed().as_secs_f64();
    let fmi3_cycles = (cycles / 10).max(10);
    for fmu in fmi3::fmus() {
        let n = if fmu.robot.is_none() && fmu.kind != Kind::Null {
            fmi3_cycles
        } else {
            1
        };
        for i in 0..n {
            refused += cycle3(fmu, i, steps);
        }
        total += n;
    }
    println!(
        "leak_cycles: {total} cycles over {} FMUs ({cycles} for each paper controller and \
         plant, {} for each other; then through FMI 3, {fmi3_cycles} and 1; {steps} steps \
         each, {refused} refused calls) in {:.1} s (FMI 2: {fmi2_seconds:.1} s)",
        fmus().len(),
        (cycles / 500).max(10),
        start.elapsed().as_secs_f64()
    );
}
