//! Independent masters (issue 4), the Rust side: the paper's case 1 (both FMUs with their
//! default parameters, h = 1e-4 s, 2 s) run through the `fmi` crate 0.8 on the packaged
//! `.fmu` files, against the same master loop driving the models in process through the
//! shared layer's safe `Instance` (no C ABI, no packaging). Same code, so u must agree to
//! 1e-12 (it agrees bit for bit); a difference means the FMUs in target/fmu are stale
//! (scripts/build-fmus) or the ABI layer changes values.
//!
//! fmpy and DNV libcosim are compared with this master in tests/python/test_masters.py,
//! which runs `examples/fmi_crate_case1` (the same case.rs). The u trace of the
//! Gauss-Seidel run is also written to target/masters/fmi_crate_u.csv for inspection.

#[allow(dead_code)]
#[path = "../examples/fmi_crate_case1/case.rs"]
mod case;

use std::path::{Path, PathBuf};

use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::models::controller::{self, Controller};
use adaptive_jacobian_fmu::models::plant::{self, Plant};

use case::{Ports, Scheme, Slave};

/// Relative agreement required: |Δu| <= TOLERANCE max(|u|, 1).
const TOLERANCE: f64 = 1e-12;

fn fmu_dir() -> PathBuf {
    harness::fresh::ensure_fmus_built();
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/fmu")
}

/// A model driven in process through the shared layer's `Instance`.
struct InProcess<M: Model> {
    name: &'static str,
    instance: Instance<M>,
}

impl<M: Model> InProcess<M> {
    fn new(name: &'static str) -> Self {
        let instance = Instance::<M>::new(
            name,
            &guid(&M::instantiate(None).unwrap().info()),
            None,
            false,
            Box::new(|_, _, _| {}),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        InProcess { name, instance }
    }

    fn check(&self, call: &str, status: Status) {
        assert!(
            status <= Status::Warning,
            "{}: {call} returned {status:?}",
            self.name
        );
    }
}

impl<M: Model> Slave for InProcess<M> {
    fn enter_initialization(&mut self) {
        let s = self.instance.setup_experiment(None, 0.0, None);
        self.check("setup_experiment", s);
        let s = self.instance.enter_initialization_mode();
        self.check("enter_initialization_mode", s);
    }
    fn exit_initialization(&mut self) {
        let s = self.instance.exit_initialization_mode();
        self.check("exit_initialization_mode", s);
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) {
        let s = self.instance.set_real(vrs, values);
        self.check("set_real", s);
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) {
        let s = self.instance.get_real(vrs, values);
        self.check("get_real", s);
    }
    fn do_step(&mut self, t: f64, h: f64) {
        let s = self.instance.do_step(t, h);
        self.check("do_step", s);
    }
}

fn in_process_ports() -> Ports {
    let four = |first: [u32; 4]| {
        let mut vrs = [0; 8];
        for (i, f) in first.iter().enumerate() {
            vrs[2 * i] = *f;
            vrs[2 * i + 1] = *f + 1;
        }
        vrs
    };
    Ports {
        controller_inputs: four([
            controller::vars().theta.vr,
            controller::vars().theta_dot.vr,
            controller::vars().x.vr,
            controller::vars().x_dot.vr,
        ]),
        controller_u: [controller::vars().u.vr, controller::vars().u.vr + 1],
        plant_u: [plant::vars().u.vr, plant::vars().u.vr + 1],
        plant_outputs: four([
            plant::vars().theta.vr,
            plant::vars().theta_dot.vr,
            plant::vars().x.vr,
            plant::vars().x_dot.vr,
        ]),
    }
}

fn run_in_process(scheme: Scheme, steps: usize) -> Vec<[f64; 2]> {
    let mut c = InProcess::<Controller>::new("controller");
    let mut p = InProcess::<Plant>::new("plant");
    case::run(scheme, steps, &mut c, &mut p, &in_process_ports())
}

/// The largest |Δu| / max(|u|, 1) over the traces.
fn max_relative_difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..2).map(move |i| (x[i] - y[i]).abs() / x[i].abs().max(1.0)))
        .fold(0.0, f64::max)
}

fn assert_finite(trace: &[[f64; 2]]) {
    assert!(
        trace.iter().flatten().all(|v| v.is_finite()),
        "non-finite u"
    );
}

#[test]
fn fmi_crate_matches_the_in_process_models_gauss_seidel() {
    let ours = case::run_fmi_crate(&fmu_dir(), Scheme::GaussSeidel, case::DEFAULT_STEPS);
    let reference = run_in_process(Scheme::GaussSeidel, case::DEFAULT_STEPS);
    assert_eq!(ours.len(), case::DEFAULT_STEPS);
    assert_finite(&ours);
    let d = max_relative_difference(&ours, &reference);
    assert!(
        d <= TOLERANCE,
        "fmi crate vs in-process models, Gauss-Seidel: max |du|/max(|u|,1) = {d:e} \
         (stale FMUs? run scripts/build-fmus)"
    );
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/masters");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("fmi_crate_u.csv"), case::to_csv(&ours)).unwrap();
}

#[test]
fn fmi_crate_matches_the_in_process_models_jacobi() {
    let steps = 5_000;
    let ours = case::run_fmi_crate(&fmu_dir(), Scheme::Jacobi, steps);
    let reference = run_in_process(Scheme::Jacobi, steps);
    assert_finite(&ours);
    let d = max_relative_difference(&ours, &reference);
    assert!(
        d <= TOLERANCE,
        "fmi crate vs in-process models, Jacobi: max |du|/max(|u|,1) = {d:e}"
    );
    // The schemes differ (the plant lags u by one step under Jacobi): the comparison of
    // masters is only meaningful within one scheme.
    let gs = run_in_process(Scheme::GaussSeidel, steps);
    assert!(max_relative_difference(&ours, &gs) > 1e-3);
}
