//! Issue 5: after initialization, a communication step of the plant FMU (`fmi2SetReal`
//! of u, `fmi2DoStep`, `fmi2GetReal` of the 8 measured outputs and of tau) makes no heap
//! allocation. The controller's counterpart, and why this runs the `export_fmi2!`
//! functions linked into the test binary: tests/no_alloc.rs, no_alloc_support/mod.rs.
//!
//! The inputs are those of the closed loop (case 1, 2 s): the controller driven in
//! process, outside the counted calls.

#[path = "no_alloc_support/mod.rs"]
mod support;

use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::models::controller::{self, Controller};
use adaptive_jacobian_fmu::models::plant::{vr, Plant};

use support::{count_allocations, ok, H, STEPS};

#[global_allocator]
static ALLOCATOR: support::CountingAllocator = support::CountingAllocator;

adaptive_jacobian_fmu::export_fmi2!(Plant);
use fmi2_exports as fmu;

#[test]
fn the_counter_sees_allocations_inside_the_exported_functions() {
    let (name, guid) = support::c_strings("plant", &guid(&Plant::INFO));
    let (c, n) = count_allocations(|| unsafe {
        support::instantiate(Some(fmu::fmi2Instantiate), &name, &guid)
    });
    assert!(!c.is_null());
    assert!(n > 0, "fmi2Instantiate allocates: the counter must see it");
    unsafe { fmu::fmi2FreeInstance(c) };
}

#[test]
fn plant_step_allocates_nothing_after_initialization() {
    let u_vr = [vr::U, vr::U + 1];
    let outputs: [u32; 8] = support::consecutive(&[vr::THETA, vr::THETA_DOT, vr::X, vr::X_DOT], 2);
    let tau = [vr::TAU, vr::TAU + 1];
    let controller_inputs: [u32; 8] = support::consecutive(
        &[
            controller::vr::THETA,
            controller::vr::THETA_DOT,
            controller::vr::X,
            controller::vr::X_DOT,
        ],
        2,
    );
    let controller_u = [controller::vr::U, controller::vr::U + 1];

    let mut ctrl = Instance::<Controller>::new(
        "controller",
        &guid(&Controller::INFO),
        None,
        false,
        Box::new(|_, _, _| {}),
    )
    .unwrap();
    assert_eq!(ctrl.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(ctrl.enter_initialization_mode(), Status::Ok);

    let (name, guid) = support::c_strings("plant", &guid(&Plant::INFO));
    // SAFETY: every pointer below points to live data of the right length.
    let total = unsafe {
        let c = support::instantiate(Some(fmu::fmi2Instantiate), &name, &guid);
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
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
        let mut y = [0.0; 8];
        let mut u = [0.0; 2];
        let mut torque = [0.0; 2];
        ok(
            "fmi2GetReal",
            fmu::fmi2GetReal(c, outputs.as_ptr(), 8, y.as_mut_ptr()),
        );
        assert_eq!(ctrl.set_real(&controller_inputs, &y), Status::Ok);
        assert_eq!(ctrl.exit_initialization_mode(), Status::Ok);

        let mut total = 0;
        for k in 0..STEPS {
            let t = k as f64 * H;
            assert_eq!(ctrl.set_real(&controller_inputs, &y), Status::Ok);
            assert_eq!(ctrl.do_step(t, H), Status::Ok);
            assert_eq!(ctrl.get_real(&controller_u, &mut u), Status::Ok);
            let (statuses, n) = count_allocations(|| {
                [
                    fmu::fmi2SetReal(c, u_vr.as_ptr(), 2, u.as_ptr()),
                    fmu::fmi2DoStep(c, t, H, 1),
                    fmu::fmi2GetReal(c, outputs.as_ptr(), 8, y.as_mut_ptr()),
                    fmu::fmi2GetReal(c, tau.as_ptr(), 2, torque.as_mut_ptr()),
                ]
            });
            for s in statuses {
                ok(&format!("step {k}"), s);
            }
            total += n;
        }
        assert!(y.iter().all(|v| v.is_finite()));
        ok("fmi2Terminate", fmu::fmi2Terminate(c));
        fmu::fmi2FreeInstance(c);
        total
    };
    assert_eq!(
        total, 0,
        "{total} heap allocations in {STEPS} steps (set u, fmi2DoStep, get outputs)"
    );
}
