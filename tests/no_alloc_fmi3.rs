//! Issue 21: after initialization, a communication step through FMI 3 makes no heap
//! allocation, for every kind of FMU: the paper's controller (each law) with its plant,
//! NullController with the paper's plant, and each robot's generated pair. Counted:
//! fmi3GetFloat64 of the plant's measurement arrays, fmi3SetFloat64 of them into the
//! controller, fmi3DoStep, fmi3GetFloat64 of u and of every controller output,
//! fmi3SetFloat64 of u into the plant, the plant's fmi3DoStep.
//!
//! The FMI 3 get and set expand each array value reference into the table's scalars
//! through a buffer of the instance sized at instantiation for every scalar
//! (src/fmi2/abi/component.rs `scratch`, src/fmi3/abi.rs): these calls pass several
//! arrays at once, the largest requests a master makes, so a buffer that had to grow
//! would be counted here.
//!
//! Through the functions the exported `fmi3*` call (`fmi3::abi::*::<M>`, what
//! `export_fmi3!` forwards to, with the registry lookup and the panic guard), in the test
//! binary: a global allocator only sees the allocations of its own binary
//! (no_alloc_support/mod.rs), and one binary must serve every model (the exported
//! symbols are `#[no_mangle]`, one model per binary). The value references, tokens and
//! resources are the packaged FMI 3 archives' (harness `fmi3::fmus`).

#[path = "no_alloc_support/mod.rs"]
mod support;

use std::ptr::null_mut;

use adaptive_jacobian_fmu::fmi2::abi as abi2;
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::fmi2::variables::{BaseType, Causality};
use adaptive_jacobian_fmu::fmi3::abi::{self, sys};
use adaptive_jacobian_fmu::models::controller::Controller;
use adaptive_jacobian_fmu::models::null::NullController;
use adaptive_jacobian_fmu::models::plant::Plant;
use adaptive_jacobian_fmu::models::robot_controller::RobotController;
use adaptive_jacobian_fmu::models::robot_plant::RobotPlant;

use support::count_allocations;

/// The packaged FMI 3 archive's description, token and resources (its binary is loaded
/// by the harness but never called here).
type Fmu = harness::fmi3::Fmu;

fn fmu_named(identifier: &str) -> &'static Fmu {
    harness::fmi3::fmu_named(identifier)
}

#[global_allocator]
static ALLOCATOR: support::CountingAllocator = support::CountingAllocator;

const MEASUREMENTS: [&str; 4] = ["theta", "theta_dot", "x", "x_dot"];

/// One instance of model `M` through FMI 3, freed on drop.
struct Inst<M: Model> {
    c: sys::fmi3Instance,
    _model: std::marker::PhantomData<M>,
}

impl<M: Model> Inst<M> {
    fn new(fmu: &Fmu) -> Self {
        // SAFETY: valid C strings; no log callback.
        let c = unsafe {
            abi::instantiate_co_simulation::<M>(
                c"no_alloc".as_ptr(),
                fmu.token.as_ptr(),
                fmu.resource_path_ptr(),
                false,
                null_mut(),
                None,
            )
        };
        assert!(!c.is_null(), "{}: instantiation failed", fmu.identifier);
        Inst {
            c,
            _model: std::marker::PhantomData,
        }
    }
    fn enter(&self) {
        assert_eq!(
            abi::enter_initialization_mode::<M>(self.c, false, 0.0, 0.0, false, 0.0),
            0
        );
    }
    fn exit(&self) {
        assert_eq!(abi2::exit_initialization_mode::<M>(self.c), 0);
    }
    fn set(&self, vrs: &[u32], values: &[f64]) -> u32 {
        // SAFETY: arrays of the lengths passed.
        unsafe {
            abi::set_float64::<M>(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }
    fn get(&self, vrs: &[u32], values: &mut [f64]) -> u32 {
        // SAFETY: arrays of the lengths passed.
        unsafe {
            abi::get_float64::<M>(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        }
    }
    fn step(&self, t: f64, h: f64) -> u32 {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        // SAFETY: four writable outputs.
        unsafe {
            abi::do_step::<M>(
                self.c,
                t,
                h,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        }
    }
}

/// A set through any model's instance (the first-call check of [`allocations`]).
trait Settable {
    fn set_all(&self, vrs: &[u32], values: &[f64]) -> u32;
}

impl<M: Model> Settable for Inst<M> {
    fn set_all(&self, vrs: &[u32], values: &[f64]) -> u32 {
        self.set(vrs, values)
    }
}

impl<M: Model> Drop for Inst<M> {
    fn drop(&mut self) {
        // SAFETY: our instance, freed once.
        unsafe { abi2::free_instance::<M>(self.c) }
    }
}

/// The value references of the vectors `names` (arrays, or scalars where the elements
/// differ in unit), in order.
fn vrs(fmu: &Fmu, names: &[&str]) -> Vec<u32> {
    names.iter().flat_map(|n| fmu.vector(n)).collect()
}

/// Heap allocations of `steps` closed-loop steps of controller `C` and plant `P` through
/// FMI 3; `setup` sets the controller's parameters before its initialization.
fn allocations<C: Model, P: Model>(
    ctrl: &Fmu,
    plant: &Fmu,
    steps: usize,
    h: f64,
    setup: impl Fn(&Inst<C>),
) -> usize {
    let c = Inst::<C>::new(ctrl);
    let p = Inst::<P>::new(plant);
    let (c_in, p_out) = (vrs(ctrl, &MEASUREMENTS), vrs(plant, &MEASUREMENTS));
    let (c_u, p_u) = (ctrl.vector("u"), plant.vector("u"));
    let c_outputs = ctrl.vrs_of(Causality::Output, BaseType::Real);
    let mut y = vec![0.0; ctrl.n_values(&c_in)];
    let mut u = vec![0.0; ctrl.n_values(&c_u)];
    let mut everything = vec![0.0; ctrl.n_values(&c_outputs)];
    assert_eq!(y.len(), plant.n_values(&p_out));

    // The first get/set of a fresh instance, the largest a master can make (every input
    // and parameter at its start value, arrays in full, in one call), allocates nothing:
    // the buffer the array references expand into was sized at instantiation.
    for (inst, fmu) in [(&c as &dyn Settable, ctrl), (&p as &dyn Settable, plant)] {
        let all: Vec<u32> = [Causality::Input, Causality::Parameter]
            .into_iter()
            .flat_map(|k| fmu.vrs_of(k, BaseType::Real))
            .collect();
        let starts = fmu.starts(&all);
        let (s, n) = count_allocations(|| inst.set_all(&all, &starts));
        assert_eq!(
            (s, n),
            (0, 0),
            "{}: the first set of {} values",
            fmu.identifier,
            starts.len()
        );
    }
    p.enter();
    p.exit();
    setup(&c);
    c.enter();
    assert_eq!(p.get(&p_out, &mut y), 0);
    assert_eq!(c.set(&c_in, &y), 0);
    c.exit();

    // The counter sees the allocations of this path: a refused set formats its message.
    let (s, n) = count_allocations(|| c.set(&c_in, &y[1..]));
    assert!(
        s == 3 && n > 0,
        "a refused fmi3SetFloat64 allocates its message ({n})"
    );

    let mut total = 0;
    for k in 0..steps {
        let t = k as f64 * h;
        let (statuses, n) = count_allocations(|| {
            [
                p.get(&p_out, &mut y),
                c.set(&c_in, &y),
                c.step(t, h),
                c.get(&c_u, &mut u),
                c.get(&c_outputs, &mut everything),
                p.set(&p_u, &u),
                p.step(t, h),
            ]
        });
        assert_eq!(statuses, [0; 7], "{} step {k}: u = {u:?}", ctrl.identifier);
        total += n;
    }
    assert!(u.iter().chain(&y).chain(&everything).all(|v| v.is_finite()));
    total
}

fn assert_none(what: &str, n: usize, steps: usize) {
    assert_eq!(
        n, 0,
        "{what}: {n} heap allocations in {steps} closed-loop steps through FMI 3 (get y, \
         set inputs, fmi3DoStep, get u and every output, set u, plant step)"
    );
}

#[test]
fn the_paper_fmus_step_without_allocating_through_fmi3() {
    harness::fresh::ensure_fmus_built();
    let (ctrl, plant) = (
        fmu_named("AdaptiveJacobianController"),
        fmu_named("PlanarArmPlant"),
    );
    const STEPS: usize = 2000;
    for law in [1, 2, 3] {
        let n = allocations::<Controller, Plant>(ctrl, plant, STEPS, 1e-4, |c| {
            let law_vr = [ctrl.vr("law")];
            // SAFETY: arrays of one element.
            let s = unsafe { abi::set_int32::<Controller>(c.c, law_vr.as_ptr(), 1, &law, 1) };
            assert_eq!(s, 0);
            if law != 1 {
                // The case-2 gains of Table 1 (as tests/no_alloc.rs): alpha, Gamma_k, Kp.
                let gains = vrs(ctrl, &["alpha", "Gamma_k", "Kp"]);
                let values = [3.5, 2.5, 2.5, 2.5, 3.5 * 3.5, 3.5 * 3.5];
                assert_eq!(c.set(&gains, &values), 0);
            }
        });
        assert_none(&format!("law {law}"), n, STEPS);
    }
    let null = fmu_named("NullController");
    let n = allocations::<NullController, Plant>(null, plant, STEPS, 1e-4, |_| {});
    assert_none("NullController", n, STEPS);
}

#[test]
fn every_generated_pair_steps_without_allocating_through_fmi3() {
    harness::fresh::ensure_fmus_built();
    const STEPS: usize = 1000;
    for robot in harness::robot_names() {
        let ctrl = fmu_named(&format!("{robot}Controller"));
        let plant = fmu_named(&format!("{robot}Plant"));
        // The controllers' default communication step (src/models/robot_controller.rs).
        let h = 1e-3;
        let n = match ctrl.n_values(&ctrl.vector("theta")) {
            2 => allocations::<RobotController<2>, RobotPlant<2>>(ctrl, plant, STEPS, h, |_| {}),
            3 => allocations::<RobotController<3>, RobotPlant<3>>(ctrl, plant, STEPS, h, |_| {}),
            other => panic!("{robot}: {other} joints: add RobotController<{other}> here"),
        };
        assert_none(&robot, n, STEPS);
    }
}
