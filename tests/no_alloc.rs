//! Issue 5: after initialization, a communication step of the controller FMU
//! (`fmi2SetReal` of the 8 measured inputs, `fmi2DoStep`, `fmi2GetReal` of u and of
//! every other output) makes no heap allocation, for each law. The plant's counterpart
//! is tests/no_alloc_plant.rs; why this runs the `export_fmi2!` functions linked into
//! the test binary rather than the `.so` is explained in no_alloc_support/mod.rs.
//!
//! The inputs are those of the closed loop over 2 s: a plant driven in process, outside
//! the counted calls. The proposed law runs case 1 (the FMU's defaults); the comparison
//! laws (41) and (42) run with the case-2 gains, as in the paper's Table 1 (with the
//! case-1 gains, (42) drives the arm unstable at t = 0.597 s).

#[path = "no_alloc_support/mod.rs"]
mod support;

use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::models::controller::{vr, Controller};
use adaptive_jacobian_fmu::models::plant::{self, Plant};

use support::{count_allocations, ok, sys, H, STEPS};

#[global_allocator]
static ALLOCATOR: support::CountingAllocator = support::CountingAllocator;

adaptive_jacobian_fmu::export_fmi2!(Controller);
use fmi2_exports as fmu;

/// The plant, in process (its allocations are not counted).
fn plant() -> Instance<Plant> {
    let mut p = Instance::<Plant>::new(
        "plant",
        &guid(&Plant::INFO),
        None,
        false,
        Box::new(|_, _, _| {}),
    )
    .unwrap();
    assert_eq!(p.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(p.enter_initialization_mode(), Status::Ok);
    assert_eq!(p.exit_initialization_mode(), Status::Ok);
    p
}

/// alpha, Gamma_k and Kp = alpha Kv of case 2.
fn case2_gains() -> ([u32; 6], [f64; 6]) {
    (
        [
            vr::ALPHA,
            vr::GAMMA_K,
            vr::GAMMA_K + 1,
            vr::GAMMA_K + 2,
            vr::KP,
            vr::KP + 1,
        ],
        [3.5, 2.5, 2.5, 2.5, 3.5 * 3.5, 3.5 * 3.5],
    )
}

/// Runs the closed loop with law `law` and returns the allocations counted over all
/// steps (the calls of the controller FMU only).
fn allocations_per_run(law: i32) -> usize {
    let inputs: [u32; 8] = support::consecutive(&[vr::THETA, vr::THETA_DOT, vr::X, vr::X_DOT], 2);
    let outputs: [u32; 2] = [vr::U, vr::U + 1];
    let all_outputs: [u32; 15] = support::consecutive(&[vr::U], 15);
    let plant_outputs: [u32; 8] = support::consecutive(
        &[
            plant::vr::THETA,
            plant::vr::THETA_DOT,
            plant::vr::X,
            plant::vr::X_DOT,
        ],
        2,
    );
    let plant_u = [plant::vr::U, plant::vr::U + 1];

    let (name, guid) = support::c_strings("controller", &guid(&Controller::INFO));
    // SAFETY: every pointer below points to live data of the right length.
    unsafe {
        let c = support::instantiate(Some(fmu::fmi2Instantiate), &name, &guid);
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        ok(
            "fmi2SetupExperiment",
            fmu::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
        );
        ok(
            "fmi2SetInteger(law)",
            fmu::fmi2SetInteger(c, &vr::LAW, 1, &law),
        );
        if law != 1 {
            let (vrs, values) = case2_gains();
            ok(
                "fmi2SetReal(case-2 gains)",
                fmu::fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr()),
            );
        }
        ok(
            "fmi2EnterInitializationMode",
            fmu::fmi2EnterInitializationMode(c),
        );
        let mut p = plant();
        let mut y = [0.0; 8];
        let mut u = [0.0; 2];
        let mut everything = [0.0; 15];
        assert_eq!(p.get_real(&plant_outputs, &mut y), Status::Ok);
        ok(
            "fmi2SetReal",
            fmu::fmi2SetReal(c, inputs.as_ptr(), 8, y.as_ptr()),
        );
        ok(
            "fmi2ExitInitializationMode",
            fmu::fmi2ExitInitializationMode(c),
        );

        let mut total = 0;
        for k in 0..STEPS {
            let t = k as f64 * H;
            let (statuses, n) = count_allocations(|| {
                [
                    fmu::fmi2SetReal(c, inputs.as_ptr(), 8, y.as_ptr()),
                    fmu::fmi2DoStep(c, t, H, 1),
                    fmu::fmi2GetReal(c, outputs.as_ptr(), 2, u.as_mut_ptr()),
                    fmu::fmi2GetReal(c, all_outputs.as_ptr(), 15, everything.as_mut_ptr()),
                ]
            });
            for s in statuses {
                ok(&format!("step {k} (law {law})"), s);
            }
            total += n;
            assert_eq!(p.set_real(&plant_u, &u), Status::Ok);
            assert_eq!(p.do_step(t, H), Status::Ok, "plant step {k}, law {law}");
            assert_eq!(p.get_real(&plant_outputs, &mut y), Status::Ok);
        }
        assert!(u.iter().all(|v| v.is_finite()));
        ok("fmi2Terminate", fmu::fmi2Terminate(c));
        fmu::fmi2FreeInstance(c);
        total
    }
}

#[test]
fn the_counter_sees_allocations_inside_the_exported_functions() {
    let (name, guid) = support::c_strings("controller", &guid(&Controller::INFO));
    let (c, n) = count_allocations(|| unsafe {
        support::instantiate(Some(fmu::fmi2Instantiate), &name, &guid)
    });
    assert!(!c.is_null());
    assert!(n > 0, "fmi2Instantiate allocates: the counter must see it");
    // A refused fmi2DoStep formats its error message: the counter sees allocations on
    // the very path the no-allocation test measures.
    unsafe {
        ok(
            "fmi2SetupExperiment",
            fmu::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
        );
        ok(
            "fmi2EnterInitializationMode",
            fmu::fmi2EnterInitializationMode(c),
        );
        ok(
            "fmi2ExitInitializationMode",
            fmu::fmi2ExitInitializationMode(c),
        );
        let (status, n) = count_allocations(|| fmu::fmi2DoStep(c, 1.0, H, 1));
        assert_eq!(status, sys::fmi2Status_fmi2Error);
        assert!(n > 0, "the refused step's message must be counted");
        fmu::fmi2FreeInstance(c);
    }
}

#[test]
fn controller_step_allocates_nothing_after_initialization() {
    for (law, name) in [(1, "proposed (22)"), (2, "(41)"), (3, "(42)")] {
        let n = allocations_per_run(law);
        assert_eq!(
            n, 0,
            "law {name}: {n} heap allocations in {STEPS} steps (set 8 inputs, fmi2DoStep, \
             get outputs)"
        );
    }
}
