//! Issues 12 and 17: after initialization, a communication step of every generated FMU
//! (the controller and the plant of each robot of robots/robots.txt, read from their
//! packaged <name>{Controller,Plant}.fmu, `harness::unpack_archive`: their resources/
//! folder and GUID)
//! makes no heap allocation, for each law. The pair runs its own closed loop in process:
//! the plant's θ, θ̇, x, ẋ set as the controller's inputs, `do_step` of both, u set as the
//! plant's input; every one of those calls is counted.
//!
//! Through the shared layer's `Instance<M>` (src/fmi2/instance, what the exported
//! `fmi2*` functions call after finding the component), in the test binary: a global
//! allocator only sees the allocations of its own binary (no_alloc_support/mod.rs), and
//! the robots need both `N` = 2 and 3 in one binary, where `export_fmi2!` exports one
//! model. tests/no_alloc.rs and tests/no_alloc_plant.rs count the paper's FMUs through
//! the exported functions themselves.

#[path = "no_alloc_support/mod.rs"]
mod support;

use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::fmi2::variables::Causality;
use adaptive_jacobian_fmu::models::robot_controller::RobotController;
use adaptive_jacobian_fmu::models::robot_plant::RobotPlant;

use support::count_allocations;

#[global_allocator]
static ALLOCATOR: support::CountingAllocator = support::CountingAllocator;

/// The controllers' default communication step (src/models/robot_controller.rs).
const H: f64 = 1e-3;
/// 1 s of the loop per law (the default circle's smooth start is over by then).
const STEPS: usize = 1000;

/// One packaged FMU, unpacked (its binary not loaded): resources/, GUID, scalars.
struct Packaged(harness::Unpacked);

impl Packaged {
    fn load(identifier: &str) -> Packaged {
        harness::fresh::ensure_fmus_built();
        Packaged(harness::unpack_archive(&harness::fmu_path(identifier)))
    }

    fn resources(&self) -> std::path::PathBuf {
        self.0.resources()
    }

    fn guid(&self) -> &str {
        self.0.guid.to_str().unwrap()
    }

    /// Real vrs of the scalars of `causality` named `prefix[i]`, in order.
    fn reals(&self, causality: Causality, prefix: &str) -> Vec<u32> {
        self.0
            .variables
            .iter()
            .filter(|s| s.causality == causality && s.name.starts_with(&format!("{prefix}[")))
            .map(|s| s.vr)
            .collect()
    }

    fn vr(&self, name: &str) -> u32 {
        self.0
            .variables
            .iter()
            .find(|s| s.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .vr
    }
}

fn instance<M: Model>(fmu: &Packaged, name: &str) -> Instance<M> {
    Instance::<M>::new(
        name,
        fmu.guid(),
        Some(&fmu.resources()),
        false,
        Box::new(|_, _, _| {}),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Heap allocations of STEPS closed-loop steps of the pair, with the controller's `law`.
fn allocations_per_run<const N: usize>(ctrl: &Packaged, plant: &Packaged, law: i32) -> usize {
    let mut c = instance::<RobotController<N>>(ctrl, "controller");
    let mut p = instance::<RobotPlant<N>>(plant, "plant");
    let measured: Vec<u32> = ["theta", "theta_dot", "x", "x_dot"]
        .iter()
        .flat_map(|n| ctrl.reals(Causality::Input, n))
        .collect();
    let measurements: Vec<u32> = ["theta", "theta_dot", "x", "x_dot"]
        .iter()
        .flat_map(|n| plant.reals(Causality::Output, n))
        .collect();
    assert_eq!(measured.len(), measurements.len());
    let (u_out, u_in) = (
        ctrl.reals(Causality::Output, "u"),
        plant.reals(Causality::Input, "u"),
    );
    assert_eq!((u_out.len(), u_in.len()), (N, N));
    let estimates = ctrl.reals(Causality::Output, "phi_k_hat");
    let mut y = vec![0.0; measured.len()];
    let mut u = vec![0.0; N];
    let mut est = vec![0.0; estimates.len()];

    assert_eq!(p.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(p.enter_initialization_mode(), Status::Ok);
    assert_eq!(p.exit_initialization_mode(), Status::Ok);
    assert_eq!(c.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(c.set_integer(&[ctrl.vr("law")], &[law]), Status::Ok);
    assert_eq!(c.enter_initialization_mode(), Status::Ok);
    assert_eq!(p.get_real(&measurements, &mut y), Status::Ok);
    assert_eq!(c.set_real(&measured, &y), Status::Ok);
    assert_eq!(c.exit_initialization_mode(), Status::Ok);

    let (_, seen) = count_allocations(|| Box::new(1.0));
    assert!(seen > 0, "the counter must see an allocation");
    let mut total = 0;
    for k in 0..STEPS {
        let t = k as f64 * H;
        let (statuses, n) = count_allocations(|| {
            [
                p.get_real(&measurements, &mut y),
                c.set_real(&measured, &y),
                c.do_step(t, H),
                c.get_real(&u_out, &mut u),
                c.get_real(&estimates, &mut est),
                p.set_real(&u_in, &u),
                p.do_step(t, H),
            ]
        });
        assert_eq!(statuses, [Status::Ok; 7], "step {k} (law {law}): u = {u:?}");
        total += n;
    }
    assert!(u.iter().chain(&est).chain(&y).all(|v| v.is_finite()));
    total
}

#[test]
fn every_generated_pair_steps_without_allocating() {
    for robot in harness::robot_names() {
        let ctrl = Packaged::load(&format!("{robot}Controller"));
        let plant = Packaged::load(&format!("{robot}Plant"));
        let joints = ctrl.reals(Causality::Input, "theta").len();
        for (law, name) in [(1, "proposed (22)"), (2, "(41)"), (3, "(42)")] {
            let n = match joints {
                2 => allocations_per_run::<2>(&ctrl, &plant, law),
                3 => allocations_per_run::<3>(&ctrl, &plant, law),
                other => panic!("{robot}: {other} joints: add RobotController<{other}> here"),
            };
            assert_eq!(
                n, 0,
                "{robot}, law {name}: {n} heap allocations in {STEPS} closed-loop steps \
                 (get y, set inputs, fmi2DoStep, get u and estimates, set u, plant step)"
            );
        }
    }
}
