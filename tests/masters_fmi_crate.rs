//! Independent masters (issue 4), the Rust side: the paper's case 1 (both FMUs with their
//! default parameters, h = 1e-4 s, 2 s) run through the `fmi` crate 0.8 on the packaged
//! `.fmu` files, against the same master loop driving the models in process through the
//! shared layer's safe `Instance` (no C ABI, no packaging). Same code, so u must agree to
//! 1e-12 (it agrees bit for bit); a difference means the FMUs in target/fmu are stale
//! (scripts/build-fmus) or the ABI layer changes values.
//!
//! The crate's FMI 3.0 import (issue 21, docs/fmi3.md) drives the FMI 3 archives
//! (target/fmu3: the same binaries through their fmi3* functions, the coupled vectors as
//! arrays) in the same loop: the paper's case 1 and a generated pair (Puma3) give the FMI 2
//! archives' u bit for bit, so the FMI 3 layer (array get/set, fmi3DoStep) changes no value.
//!
//! fmpy and DNV libcosim are compared with this master in tests/python/test_masters.py,
//! which runs `examples/fmi_crate_case1` (the same case.rs). The u trace of the
//! Gauss-Seidel run is also written to target/masters/fmi_crate_u.csv for inspection.

#[allow(dead_code)]
#[path = "../examples/fmi_crate_case1/case.rs"]
mod case;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::models::controller::{self, Controller};
use adaptive_jacobian_fmu::models::plant::{self, Plant};
use adaptive_jacobian_fmu::models::{CURRENTS, MEASUREMENTS};

use case::{FmiVersion, Ports, Scheme, Slave};

/// Relative agreement required: |Δu| <= TOLERANCE max(|u|, 1).
const TOLERANCE: f64 = 1e-12;

fn fmu_dir(version: FmiVersion) -> PathBuf {
    harness::fresh::ensure_fmus_built();
    Path::new(env!("CARGO_MANIFEST_DIR")).join(version.default_fmu_dir())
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
    let joints = |first: u32| [first, first + 1];
    let c = controller::vars();
    let p = plant::vars();
    Ports {
        controller_inputs: [c.theta.vr, c.theta_dot.vr, c.x.vr, c.x_dot.vr]
            .into_iter()
            .flat_map(joints)
            .collect(),
        plant_outputs: [p.theta.vr, p.theta_dot.vr, p.x.vr, p.x_dot.vr]
            .into_iter()
            .flat_map(joints)
            .collect(),
        measured: MEASUREMENTS.len(),
        controller_u: joints(c.u.vr).to_vec(),
        plant_u: joints(p.u.vr).to_vec(),
        currents: CURRENTS.len(),
    }
}

fn run_in_process(scheme: Scheme, steps: usize) -> Vec<Vec<f64>> {
    let mut c = InProcess::<Controller>::new("controller");
    let mut p = InProcess::<Plant>::new("plant");
    case::run(scheme, steps, case::H, &mut c, &mut p, &in_process_ports())
}

/// The largest |Δu| / max(|u|, 1) over the traces.
fn max_relative_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            assert_eq!(x.len(), y.len());
            x.iter()
                .zip(y)
                .map(|(x, y)| (x - y).abs() / x.abs().max(1.0))
        })
        .fold(0.0, f64::max)
}

/// The first step at which two traces differ in any bit, if any.
fn first_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> Option<usize> {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).position(|(x, y)| {
        x.len() != y.len() || x.iter().zip(y).any(|(x, y)| x.to_bits() != y.to_bits())
    })
}

/// The FMI 2 archives' Gauss-Seidel trace of case 1 ([`case::DEFAULT_STEPS`] steps), run
/// once per process and shared by the tests that compare with it.
fn fmi2_gauss_seidel() -> &'static [Vec<f64>] {
    static TRACE: OnceLock<Vec<Vec<f64>>> = OnceLock::new();
    TRACE.get_or_init(|| {
        case::run_fmi_crate(
            FmiVersion::Fmi2,
            &fmu_dir(FmiVersion::Fmi2),
            Scheme::GaussSeidel,
            case::DEFAULT_STEPS,
        )
    })
}

fn assert_finite(trace: &[Vec<f64>]) {
    assert!(
        trace.iter().flatten().all(|v| v.is_finite()),
        "non-finite u"
    );
}

#[test]
fn fmi_crate_matches_the_in_process_models_gauss_seidel() {
    let ours = fmi2_gauss_seidel();
    let reference = run_in_process(Scheme::GaussSeidel, case::DEFAULT_STEPS);
    assert_eq!(ours.len(), case::DEFAULT_STEPS);
    assert_finite(ours);
    let d = max_relative_difference(ours, &reference);
    assert!(
        d <= TOLERANCE,
        "fmi crate vs in-process models, Gauss-Seidel: max |du|/max(|u|,1) = {d:e} \
         (stale FMUs? run scripts/build-fmus)"
    );
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/masters");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("fmi_crate_u.csv"), case::to_csv(ours)).unwrap();
}

#[test]
fn fmi_crate_matches_the_in_process_models_jacobi() {
    let steps = 5_000;
    let ours = case::run_fmi_crate(
        FmiVersion::Fmi2,
        &fmu_dir(FmiVersion::Fmi2),
        Scheme::Jacobi,
        steps,
    );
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

/// The whole 20 s of case 1 (200,000 steps, as tests/python/test_fmi3.py through fmpy).
const CASE_1_STEPS: usize = 200_000;

#[test]
fn fmi3_import_gives_the_fmi2_u_bit_for_bit_case_1() {
    let run = |version| {
        case::run_fmi_crate(
            version,
            &fmu_dir(version),
            Scheme::GaussSeidel,
            CASE_1_STEPS,
        )
    };
    let fmi3 = run(FmiVersion::Fmi3);
    assert_eq!(fmi3.len(), CASE_1_STEPS);
    assert!(fmi3.iter().all(|u| u.len() == CURRENTS.len()));
    assert_finite(&fmi3);
    // Not a trivially constant u: case 1 converges from its initial error.
    assert!(fmi3.windows(2).filter(|w| w[0] != w[1]).count() > CASE_1_STEPS / 2);
    // The FMI 3 import's first 2 s are the in-process models' (as the FMI 2 import's).
    let reference = run_in_process(Scheme::GaussSeidel, case::DEFAULT_STEPS);
    let d = max_relative_difference(&fmi3[..case::DEFAULT_STEPS], &reference);
    assert!(d <= TOLERANCE, "FMI 3 vs in-process models: {d:e}");
    assert_eq!(
        first_difference(&fmi3, &run(FmiVersion::Fmi2)),
        None,
        "fmi crate, FMI 3 archives vs FMI 2 archives, Gauss-Seidel: first differing step \
         (stale FMUs? run scripts/build-fmus)"
    );
}

#[test]
fn fmi3_import_gives_the_fmi2_u_bit_for_bit_generated_pair() {
    // A 3-joint spatial arm of robots/robots.txt, whose plant reads its robot from the
    // archive's resources (fmi3InstantiateCoSimulation's resourcePath, a native path).
    let (controller, plant, steps) = ("Puma3Controller", "Puma3Plant", 500);
    let run = |version| {
        case::run_pair(
            version,
            &fmu_dir(version),
            controller,
            plant,
            Scheme::GaussSeidel,
            steps,
            None,
        )
    };
    let (fmi2, fmi3) = (run(FmiVersion::Fmi2), run(FmiVersion::Fmi3));
    assert_eq!(fmi3.len(), steps);
    assert!(fmi3.iter().all(|u| u.len() == 3), "three joints");
    assert_finite(&fmi3);
    assert!(fmi3.iter().flatten().any(|&u| u != 0.0));
    assert_eq!(
        first_difference(&fmi3, &fmi2),
        None,
        "{controller}, {plant}: FMI 3 vs FMI 2 archives through the fmi crate"
    );
}

/// The master's rewrite of an FMI 3 description for fmi-schema 0.8.0 changes nothing but
/// the three attributes it names (`case::fmi_schema_0_8_compatible`), in every FMI 3
/// archive of scripts/build-fmus: element for element, the same tags, text and
/// attributes, except `<BaseUnit A, K>` renamed `a`, `k` and `<Float64 unit>` dropped.
#[test]
fn the_fmi3_description_rewrite_changes_only_base_unit_a_k_and_float64_unit() {
    harness::fresh::ensure_fmus_built();
    let dir = fmu_dir(FmiVersion::Fmi3);
    let (mut renamed, mut dropped) = (0, 0);
    for (identifier, _, _) in harness::catalogue() {
        let path = dir.join(format!("{identifier}.fmu"));
        let mut archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut xml = String::new();
        std::io::Read::read_to_string(
            &mut archive.by_name("modelDescription.xml").unwrap(),
            &mut xml,
        )
        .unwrap();
        let rewritten = case::fmi_schema_0_8_compatible(&xml);
        let (a, b) = (
            roxmltree::Document::parse(&xml).unwrap(),
            roxmltree::Document::parse(&rewritten).unwrap(),
        );
        let (ea, eb): (Vec<_>, Vec<_>) = (
            a.descendants().filter(|n| n.is_element()).collect(),
            b.descendants().filter(|n| n.is_element()).collect(),
        );
        assert_eq!(ea.len(), eb.len(), "{identifier}");
        for (x, y) in ea.iter().zip(&eb) {
            let tag = x.tag_name().name();
            assert_eq!(tag, y.tag_name().name(), "{identifier}");
            assert_eq!(x.text(), y.text(), "{identifier}: {tag}");
            let expected: Vec<(String, &str)> = x
                .attributes()
                .filter(|at| !(tag == "Float64" && at.name() == "unit"))
                .map(|at| match (tag, at.name()) {
                    ("BaseUnit", "A") => ("a".to_string(), at.value()),
                    ("BaseUnit", "K") => ("k".to_string(), at.value()),
                    (_, name) => (name.to_string(), at.value()),
                })
                .collect();
            let got: Vec<(String, &str)> = y
                .attributes()
                .map(|at| (at.name().to_string(), at.value()))
                .collect();
            assert_eq!(got, expected, "{identifier}: <{tag}>");
            renamed += x
                .attributes()
                .filter(|at| tag == "BaseUnit" && matches!(at.name(), "A" | "K"))
                .count();
            dropped += usize::from(tag == "Float64" && x.attribute("unit").is_some());
        }
    }
    // Every archive has a current (A) and units on its Float64 variables.
    assert!(renamed >= harness::catalogue().len() && dropped > 100);
}
