//! fmi2Reset and the FMU state functions (FMI 2.0.5 §2.1.8, §2.1.6; checklist 13, 20)
//! through the C ABI of the real packaged FMUs, on the closed loop of every controller
//! and plant pair (harness `pairs`: the paper's case 1 and each robot's, coupled in
//! Rust, h = 1e-4) and on every FMU alone (harness `fmus`):
//! - fmi2Reset restores every start value; a reset instance (from stepComplete, error
//!   and stepFailed) initializes and runs again bit for bit like a fresh one;
//! - fmi2GetFMUstate / fmi2SetFMUstate rewind bit for bit; serialized states
//!   deserialize, in the same and in a fresh instance, into identical continuations;
//! - truncated, corrupted, foreign, random or empty buffers and foreign state pointers
//!   are fmi2Error (never undefined behaviour) and change nothing.

use std::ffi::c_char;
use std::ptr::{null, null_mut};

use adaptive_jacobian_fmu::fmi2::instance::STATE_FORMAT_VERSION;
use adaptive_jacobian_fmu::fmi2::variables::{BaseType, Causality};
use harness::*;
use sys::fmi2FMUstate;

const ALPHA: f64 = 3.2;

type Pair = (&'static Fmu, &'static Fmu);

/// The loop of `pair`: the paper's with alpha = [`ALPHA`], a robot's at its defaults.
fn closed_loop((ctrl, plant): Pair, name: &str) -> ClosedLoop {
    if ctrl.robot.is_none() {
        ClosedLoop::new(name, ALPHA)
    } else {
        ClosedLoop::of(ctrl, plant, name)
    }
}

fn reference(pair: Pair, n: usize) -> Vec<Sample> {
    let mut fresh = closed_loop(pair, "fresh");
    fresh.initialize();
    fresh.run(n)
}

/// Every parameter and input of `inst` (in initialization mode) equals its start value,
/// bit for bit.
fn assert_start_values(inst: &Instance) {
    for causality in [Causality::Parameter, Causality::Input] {
        for (base, vr, start) in inst.fmu.scalars(causality) {
            let value = match base {
                BaseType::Real => inst.get_real(vr),
                BaseType::Integer => inst.get_integers(&[vr])[0] as f64,
                BaseType::Boolean => unreachable!("no Booleans"),
            };
            assert_eq!(
                value.to_bits(),
                start.to_bits(),
                "{} {causality:?} vr {vr} ({base:?}) is {value} after fmi2Reset, start {start}",
                inst.fmu.identifier
            );
        }
    }
}

#[test]
fn reset_restores_start_values_and_reruns_like_a_fresh_instance() {
    for pair in pairs() {
        reset_reruns(pair);
    }
}

fn reset_reruns(pair: Pair) {
    let n = 1000;
    let reference = reference(pair, n);
    let mut lp = closed_loop(pair, "reset");
    let (ctrl, plant) = pair;
    let (nc, np) = (lp.ctrl_parameters.len(), lp.plant_parameters.len());
    // Some parameters away from their start values, on top of the loop's own
    // (max_substep = h differs from the plant's start value).
    let radius = ctrl.scalar("circle_radius");
    lp.ctrl_parameters
        .push((radius.vr, 0.9 * radius.start.unwrap()));
    lp.ctrl_parameters.push((ctrl.vr("Gamma_k[1]"), 2.5));
    if plant.robot.is_none() {
        lp.plant_parameters.push((plant::vars().l1.vr, 0.32));
    }
    lp.initialize();
    assert_eq!(
        lp.ctrl.set_integers(&[ctrl.scalar("law").vr], &[2]),
        ERROR,
        "fixed after initialization"
    );
    let first = lp.run(n);
    assert_ne!(
        first, reference,
        "{}: the changed parameters matter",
        ctrl.identifier
    );
    for inst in [&lp.ctrl, &lp.plant] {
        assert_eq!(inst.reset(), OK);
        // Start values can be read from initialization mode on.
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.enter(), OK);
        assert_start_values(inst);
        assert_eq!(inst.reset(), OK, "reset from initialization mode");
    }
    lp.ctrl_parameters.truncate(nc);
    lp.plant_parameters.truncate(np);
    lp.initialize();
    let again = lp.run(n);
    assert!(
        again == reference,
        "{}: reset + rerun differs from a fresh instance",
        ctrl.identifier
    );
    // And once more (reset from stepComplete straight into the next run).
    for inst in [&lp.ctrl, &lp.plant] {
        assert_eq!(inst.reset(), OK);
    }
    lp.initialize();
    assert!(lp.run(n) == reference);
}

#[test]
fn reset_from_error_and_step_failed_reruns_like_a_fresh_instance() {
    for pair in pairs() {
        reset_from_error_reruns(pair);
    }
}

fn reset_from_error_reruns(pair: Pair) {
    let n = 200;
    let reference = reference(pair, n);
    // Error: a parameter that breaks a design rule, then fmi2ExitInitializationMode.
    let template = closed_loop(pair, "template");
    let (ctrl_parameters, plant_parameters) = (
        template.ctrl_parameters.clone(),
        template.plant_parameters.clone(),
    );
    drop(template);
    let ctrl = Instance::new(pair.0, "err.controller", false);
    let plant = Instance::new(pair.1, "err.plant", false);
    for inst in [&ctrl, &plant] {
        let (vr, _, bad) = inst.fmu.invalid_parameter().unwrap();
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.set_real(vr, bad), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), ERROR);
        assert_eq!(
            inst.step(0.0, 1e-4),
            ERROR,
            "nothing but reset & co. in Error"
        );
        assert_eq!(inst.reset(), OK);
    }
    let mut lp = ClosedLoop::with(ctrl, plant);
    lp.ctrl_parameters = ctrl_parameters;
    lp.plant_parameters = plant_parameters;
    lp.initialize();
    assert!(
        lp.run(n) == reference,
        "rerun after reset from Error differs"
    );

    // stepFailed: a NaN input, then fmi2DoStep -> fmi2Discard.
    for (inst, vr) in [
        (&lp.ctrl, pair.0.vr("x[1]")),
        (&lp.plant, pair.1.vr("u[1]")),
    ] {
        assert_eq!(inst.set_real(vr, f64::NAN), OK);
        assert_eq!(inst.step(lp.time(), lp.h), DISCARD);
        assert_eq!(inst.reset(), OK);
    }
    lp.initialize();
    assert!(
        lp.run(n) == reference,
        "rerun after reset from StepFailed differs"
    );
}

#[test]
fn capability_flags_promise_fmu_state() {
    for fmu in fmus() {
        let md = &fmu.model_description;
        let cs = &md[md.find("<CoSimulation").expect("<CoSimulation>")..];
        let cs = &cs[..cs.find('>').unwrap()];
        assert_eq!(attribute(cs, "canGetAndSetFMUstate"), Some("true"), "{cs}");
        assert_eq!(attribute(cs, "canSerializeFMUstate"), Some("true"), "{cs}");
        assert_eq!(
            attribute(cs, "modelIdentifier"),
            Some(fmu.identifier.as_str())
        );
    }
}

#[test]
fn fmu_state_rewinds_bit_for_bit() {
    for pair in pairs() {
        rewinds(pair);
    }
}

fn rewinds(pair: Pair) {
    let mut lp = closed_loop(pair, "rewind");
    lp.initialize();
    lp.run(500);
    let mut sc = lp.ctrl.get_state();
    let mut sp = lp.plant.get_state();
    let recorded = lp.run(500);
    let end = lp.outputs();

    // Set back and rerun 500..1000.
    assert_eq!(lp.ctrl.set_state(sc), OK);
    assert_eq!(lp.plant.set_state(sp), OK);
    lp.k = 500;
    assert!(lp.run(500) == recorded, "rewound run differs");
    // The state is reusable: rewind twice.
    assert_eq!(lp.ctrl.set_state(sc), OK);
    assert_eq!(lp.plant.set_state(sp), OK);
    lp.k = 500;
    assert!(lp.run(500) == recorded, "second rewind differs");

    // fmi2GetFMUstate into an existing state overwrites it.
    let mut later_c = sc;
    let mut later_p = sp;
    let (c, p) = (lp.ctrl.c, lp.plant.c);
    // SAFETY: our components and states.
    unsafe {
        assert_eq!((lp.ctrl.api().fmi2GetFMUstate)(c, &mut later_c), OK);
        assert_eq!((lp.plant.api().fmi2GetFMUstate)(p, &mut later_p), OK);
    }
    assert_eq!((later_c, later_p), (sc, sp), "reused in place");
    assert_eq!(lp.ctrl.set_state(sc), OK);
    assert_eq!(lp.plant.set_state(sp), OK);
    assert!(lp.outputs() == end, "overwritten state holds t = 0.1");
    assert_eq!(lp.ctrl.free_state(&mut sc), OK);
    assert_eq!(lp.plant.free_state(&mut sp), OK);
    assert!(sc.is_null() && sp.is_null());
}

#[test]
fn serialized_fmu_state_continues_identically_here_and_in_a_fresh_instance() {
    for pair in pairs() {
        continues(pair);
    }
}

fn continues(pair: Pair) {
    let mut lp = closed_loop(pair, "serialize");
    lp.initialize();
    lp.run(500);
    let mut sc = lp.ctrl.get_state();
    let mut sp = lp.plant.get_state();
    let bc = lp.ctrl.serialize(sc);
    let bp = lp.plant.serialize(sp);
    assert_eq!(lp.ctrl.free_state(&mut sc), OK);
    assert_eq!(lp.plant.free_state(&mut sp), OK);
    let recorded = lp.run(500);

    // Deserialized in the same instances.
    let dc = lp
        .ctrl
        .deserialize(&bc)
        .expect("deserialize controller state");
    let dp = lp.plant.deserialize(&bp).expect("deserialize plant state");
    assert_eq!(lp.ctrl.serialize(dc), bc, "re-serialization is identical");
    assert_eq!(lp.plant.serialize(dp), bp);
    assert_eq!(lp.ctrl.set_state(dc), OK);
    assert_eq!(lp.plant.set_state(dp), OK);
    lp.k = 500;
    assert!(
        lp.run(500) == recorded,
        "same-instance continuation differs"
    );

    // Deserialized in fresh instances that were never initialized.
    let mut fresh = closed_loop(pair, "fresh");
    let fc = fresh
        .ctrl
        .deserialize(&bc)
        .expect("deserialize in a fresh controller");
    let fp = fresh
        .plant
        .deserialize(&bp)
        .expect("deserialize in a fresh plant");
    assert_eq!(fresh.ctrl.set_state(fc), OK);
    assert_eq!(fresh.plant.set_state(fp), OK);
    fresh.k = 500;
    assert!(
        fresh.run(500) == recorded,
        "fresh-instance continuation differs"
    );
    // The states are freed with the instances (checked by scripts/leak-check).
}

/// A serialized state of `fmu` in stepComplete after a few steps.
fn serialized(fmu: &'static Fmu) -> Vec<u8> {
    let inst = Instance::new(fmu, "bytes", false);
    inst.initialize(0.0);
    for k in 0..5 {
        assert_eq!(inst.step(k as f64 * 1e-4, 1e-4), OK);
    }
    inst.snapshot()
}

/// Deserializes `bytes` into `inst`, expecting fmi2Error and a log line.
fn assert_refused(inst: &Instance, bytes: &[u8], what: &str) {
    let r = inst.deserialize(bytes);
    assert_eq!(r, Err(ERROR), "{} accepted {what}", inst.fmu.identifier);
    assert!(
        inst.messages()
            .iter()
            .any(|m| m.status == ERROR && m.text.contains("fmi2DeSerializeFMUstate")),
        "{what}: {:?}",
        inst.texts()
    );
    inst.clear_log();
}

#[test]
fn broken_serialized_states_are_errors() {
    let mut rng = Rng::new(0x5eed_f0fa);
    for fmu in fmus() {
        let own = &serialized(fmu);
        let foreign = &serialized(fmu.other());
        // Every truncation and flipped byte of the paper's FMUs' states; about 400 of
        // each, evenly spaced, and fewer random mutations for the others (their states
        // are longer and their deserialization is the same code, src/fmi2/instance):
        // the suite's time grows little with the number of robots.
        let (stride, mutations) = if fmu.robot.is_none() {
            (1, 2000)
        } else {
            (own.len().div_ceil(400), 300)
        };
        let inst = Instance::new(fmu, "broken", false);
        inst.initialize(0.0);
        assert_eq!(inst.step(0.0, 1e-4), OK);
        let before = inst.snapshot();
        // The intact buffer works.
        let mut s = inst.deserialize(own).expect("intact buffer");
        assert_eq!(inst.free_state(&mut s), OK);

        // Every truncation.
        for len in (0..own.len()).step_by(stride) {
            assert_refused(&inst, &own[..len], &format!("a buffer truncated to {len}"));
        }
        // Every byte flipped (x ^ 0xff is never valid UTF-8 JSON).
        for at in (0..own.len()).step_by(stride) {
            let mut b = own.clone();
            b[at] ^= 0xff;
            assert_refused(&inst, &b, &format!("byte {at} flipped"));
        }
        // Random bytes replaced at random places: refused, or (if it still parses as a
        // state of this FMU) a state that can be set and stepped without crashing.
        let mut parsed = 0;
        for _ in 0..mutations {
            let mut b = own.clone();
            for _ in 0..1 + rng.below(3) {
                let at = rng.below(b.len() as u64) as usize;
                b[at] = rng.next_u64() as u8;
            }
            match inst.deserialize(&b) {
                Err(s) => assert_eq!(s, ERROR),
                Ok(mut s) => {
                    parsed += 1;
                    let other = Instance::new(fmu, "mutant", false);
                    let mut t = other.deserialize(&b).expect("same bytes");
                    let status = other.set_state(t);
                    assert!(status == OK || status == ERROR);
                    let step = other.step(5e-4, 1e-4);
                    assert!(step <= DISCARD || step == ERROR, "{}", status_name(step));
                    assert_eq!(other.free_state(&mut t), OK);
                    assert_eq!(inst.free_state(&mut s), OK);
                }
            }
        }
        println!(
            "{}: state of {} bytes; {parsed} of {mutations} random mutations still parse",
            fmu.identifier,
            own.len()
        );
        inst.clear_log();
        // Another FMU's state.
        assert_refused(&inst, foreign, "the other FMU's state");
        // Random bytes, of many sizes.
        for size in [1usize, 2, 7, 64, 1000, own.len(), 100_000] {
            let b: Vec<u8> = (0..size).map(|_| rng.next_u64() as u8).collect();
            assert_refused(&inst, &b, &format!("{size} random bytes"));
        }
        // JSON that is not a state, or a state of another format version.
        for text in ["{}", "[]", "null", "0", "\"\"", "{\"format\":1}"] {
            assert_refused(&inst, text.as_bytes(), text);
        }
        let text = String::from_utf8(own.clone()).expect("JSON");
        let key = format!("\"version\":{STATE_FORMAT_VERSION}");
        assert!(
            text.contains(&key),
            "the envelope carries its format version"
        );
        let other_version =
            text.replace(&key, &format!("\"version\":{}", STATE_FORMAT_VERSION + 1));
        assert_refused(&inst, other_version.as_bytes(), "another format version");
        // Size 0 and NULL.
        let mut state: fmi2FMUstate = null_mut();
        let api = inst.api();
        // SAFETY: a valid pointer with size 0, and NULL pointers the FMU must check.
        unsafe {
            for (bytes, size) in [
                (own.as_ptr() as *const c_char, 0),
                (null(), 0),
                (null(), own.len()),
            ] {
                let s = (api.fmi2DeSerializeFMUstate)(inst.c, bytes, size, &mut state);
                assert_eq!(s, ERROR, "size {size}");
                assert!(state.is_null());
            }
        }
        inst.assert_log_well_formed();
        // Nothing changed, and the instance goes on.
        assert_eq!(inst.snapshot(), before);
        assert_eq!(inst.step(1e-4, 1e-4), OK);
    }
}

#[test]
fn foreign_state_pointers_are_errors() {
    for fmu in fmus() {
        let a = Instance::new(fmu, "a", false);
        let b = Instance::new(fmu, "b", false);
        let other = Instance::new(fmu.other(), "other", false);
        a.initialize(0.0);
        b.initialize(0.0);
        let mut sa = a.get_state();
        let so = other.get_state();
        let mut freed = b.get_state();
        let freed_address = freed;
        assert_eq!(b.free_state(&mut freed), OK);
        let mut local = 0u64;
        let local_address = &mut local as *mut u64 as fmi2FMUstate;
        let before = b.snapshot();
        let api = b.api();
        for (what, s) in [
            ("another instance's state", sa),
            ("another FMU's state", so),
            ("a freed state", freed_address),
            ("the address of a local variable", local_address),
        ] {
            let mut size = 0;
            let mut buffer = [0 as c_char; 64];
            let mut copy = s;
            // SAFETY: the FMU must only compare the pointer against its own states.
            let statuses = unsafe {
                [
                    (api.fmi2SetFMUstate)(b.c, s),
                    (api.fmi2FreeFMUstate)(b.c, &mut copy),
                    (api.fmi2SerializedFMUstateSize)(b.c, s, &mut size),
                    (api.fmi2SerializeFMUstate)(b.c, s, buffer.as_mut_ptr(), buffer.len()),
                    (api.fmi2GetFMUstate)(b.c, &mut copy),
                ]
            };
            assert_eq!(statuses, [ERROR; 5], "{}: {what}", fmu.identifier);
            assert_eq!(copy, s, "{what}: the pointer was not touched");
            assert!(
                b.messages()
                    .iter()
                    .any(|m| m.text.contains("not one this instance created")),
                "{:?}",
                b.texts()
            );
            b.clear_log();
        }
        assert_eq!(local, 0);
        assert_eq!(b.snapshot(), before);
        // The other instance's state is intact and usable by its owner.
        assert_eq!(a.set_state(sa), OK);
        assert_eq!(a.free_state(&mut sa), OK);
        // FreeFMUstate with NULL: no-op.
        let mut null_state: fmi2FMUstate = null_mut();
        assert_eq!(b.free_state(&mut null_state), OK);
        // SAFETY: a NULL pointer to a state is a no-op as well.
        assert_eq!(unsafe { (api.fmi2FreeFMUstate)(b.c, null_mut()) }, OK);
        // fmi2SetFMUstate(NULL) is an error.
        assert_eq!(b.set_state(null_mut()), ERROR);
        b.assert_log_well_formed();
    }
}
