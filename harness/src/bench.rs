//! Driving packaged FMUs through their C ABI with the least overhead, for the step
//! benchmark (benches/fmu_step/main.rs) and the cost examples (examples/step_profile.rs,
//! examples/robot_plant_cost.rs): no recording logger, a recorded closed loop replayed
//! step by step. Loading is the harness's one loader ([`crate::load_archive`]).

#![allow(dead_code)]

use std::ffi::{c_void, CString};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub use adaptive_jacobian_fmu::fmi2::abi::sys;
// Criterion only where the benches are built (not for win64: Cargo.toml).
#[cfg(feature = "criterion")]
use criterion::Bencher;

pub const H: f64 = 1e-4;
pub const STEPS: usize = 20_000;
pub const OK: u32 = sys::fmi2Status_fmi2OK;

pub use adaptive_jacobian_fmu::models::{CURRENTS, MEASUREMENTS};

pub fn repo() -> PathBuf {
    crate::repo_root()
}

use crate as common;

/// A packaged FMU, unzipped and loaded.
pub struct Fmu {
    pub api: common::Api,
    pub guid: CString,
    pub resources: CString,
    pub variables: Vec<(String, u32)>,
    pub _loaded: (libloading::Library, tempfile::TempDir),
}

impl Fmu {
    pub fn load(path: &Path) -> Fmu {
        let l = common::load_archive(path);
        Fmu {
            api: l.api,
            guid: l.guid,
            resources: l.resources,
            variables: l.scalars,
            _loaded: (l.lib, l.dir),
        }
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.variables
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .1
    }

    pub fn vrs<const N: usize>(&self, names: [&str; N]) -> [u32; N] {
        names.map(|n| self.vr(n))
    }
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

pub fn callbacks() -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

pub fn check(call: &str, status: sys::fmi2Status) {
    assert_eq!(status, OK, "{call} returned {status}");
}

/// Parameters set before initialization.
#[derive(Clone, Default)]
pub struct Parameters {
    pub reals: Vec<(String, f64)>,
    pub integers: Vec<(String, i32)>,
}

impl Parameters {
    /// The controller's parameters for law 1, 2 or 3 (see the module doc).
    pub fn law(law: i32) -> Parameters {
        let mut p = Parameters {
            integers: vec![("law".into(), law)],
            ..Default::default()
        };
        if law != 1 {
            p.reals = vec![
                ("alpha".into(), 3.5),
                ("Gamma_k[1]".into(), 2.5),
                ("Gamma_k[2]".into(), 2.5),
                ("Gamma_k[3]".into(), 2.5),
                ("Kp[1]".into(), 3.5 * 3.5),
                ("Kp[2]".into(), 3.5 * 3.5),
            ];
        }
        p
    }

    /// The plant with the sub-step of the project's canonical runs (python/ajfmu/cases.py:
    /// max_substep = 1e-4 s, one RK4 step per communication step) instead of its default
    /// 2.5e-5 s.
    pub fn canonical_plant() -> Parameters {
        Parameters {
            reals: vec![("max_substep".into(), 1e-4)],
            ..Default::default()
        }
    }
}

/// One live instance of an FMU.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub c: sys::fmi2Component,
    pub _callbacks: Box<sys::fmi2CallbackFunctions>,
}

impl<'a> Instance<'a> {
    /// Instantiated, parameters set, in initialization mode.
    pub fn new(fmu: &'a Fmu, name: &str, parameters: &Parameters) -> Instance<'a> {
        let callbacks = Box::new(callbacks());
        let name = CString::new(name).unwrap();
        // SAFETY: pointers to live, NUL-terminated data; the callbacks outlive the
        // instance.
        unsafe {
            let c = (fmu.api.fmi2Instantiate)(
                name.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                fmu.guid.as_ptr(),
                fmu.resources.as_ptr(),
                &*callbacks,
                0,
                0,
            );
            assert!(!c.is_null(), "fmi2Instantiate returned NULL");
            check(
                "fmi2SetupExperiment",
                (fmu.api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0),
            );
            for (n, v) in &parameters.reals {
                check(n, (fmu.api.fmi2SetReal)(c, &fmu.vr(n), 1, v));
            }
            for (n, v) in &parameters.integers {
                check(n, (fmu.api.fmi2SetInteger)(c, &fmu.vr(n), 1, v));
            }
            check(
                "fmi2EnterInitializationMode",
                (fmu.api.fmi2EnterInitializationMode)(c),
            );
            Instance {
                fmu,
                c,
                _callbacks: callbacks,
            }
        }
    }

    pub fn set(&self, vrs: &[u32], values: &[f64]) {
        // SAFETY: equal lengths, live component.
        check("fmi2SetReal", unsafe {
            (self.fmu.api.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr())
        });
    }

    pub fn get(&self, vrs: &[u32], values: &mut [f64]) {
        // SAFETY: equal lengths, live component.
        check("fmi2GetReal", unsafe {
            (self.fmu.api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        });
    }

    pub fn exit_initialization(&self) {
        // SAFETY: live component.
        check("fmi2ExitInitializationMode", unsafe {
            (self.fmu.api.fmi2ExitInitializationMode)(self.c)
        });
    }

    pub fn step(&self, t: f64) {
        // SAFETY: live component.
        check("fmi2DoStep", unsafe {
            (self.fmu.api.fmi2DoStep)(self.c, t, H, 1)
        });
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the component is live and freed once.
        unsafe {
            (self.fmu.api.fmi2Terminate)(self.c);
            (self.fmu.api.fmi2FreeInstance)(self.c);
        }
    }
}

/// A closed-loop run: plant outputs y_k and controller outputs u_k, k = 0..STEPS.
pub struct Recording {
    pub y: Vec<[f64; 8]>,
    pub u: Vec<[f64; 2]>,
}

pub fn record(controller: &Fmu, plant: &Fmu, parameters: &Parameters) -> Recording {
    record_with(controller, plant, parameters, &Parameters::default())
}

/// [`record`] with plant parameters.
pub fn record_with(
    controller: &Fmu,
    plant: &Fmu,
    parameters: &Parameters,
    plant_parameters: &Parameters,
) -> Recording {
    let c = Instance::new(controller, "controller", parameters);
    let p = Instance::new(plant, "plant", plant_parameters);
    let (cy, cu) = (controller.vrs(MEASUREMENTS), controller.vrs(CURRENTS));
    let (pu, py) = (plant.vrs(CURRENTS), plant.vrs(MEASUREMENTS));
    let (mut y, mut u) = ([0.0; 8], [0.0; 2]);
    let mut rec = Recording {
        y: Vec::with_capacity(STEPS),
        u: Vec::with_capacity(STEPS),
    };
    p.exit_initialization();
    p.get(&py, &mut y);
    c.set(&cy, &y);
    c.exit_initialization();
    for k in 0..STEPS {
        let t = k as f64 * H;
        c.set(&cy, &y);
        c.step(t);
        c.get(&cu, &mut u);
        rec.y.push(y);
        rec.u.push(u);
        p.set(&pu, &u);
        p.step(t);
        p.get(&py, &mut y);
    }
    rec
}

/// Replays recorded inputs into one FMU, one communication step per iteration.
pub struct Replay<'a, const NI: usize, const NO: usize> {
    pub fmu: &'a Fmu,
    pub parameters: Parameters,
    pub inputs_vr: [u32; NI],
    pub outputs_vr: [u32; NO],
    pub inputs: Vec<[f64; NI]>,
    /// Expected outputs (the recording), and the relative tolerance of the check done
    /// at the end of each replay chunk.
    pub expected: Option<(Vec<[f64; NO]>, f64)>,
    pub instance: Option<Instance<'a>>,
    pub k: usize,
}

impl<'a, const NI: usize, const NO: usize> Replay<'a, NI, NO> {
    pub fn restart(&mut self) {
        self.instance = None;
        let i = Instance::new(self.fmu, "bench", &self.parameters);
        i.set(&self.inputs_vr, &self.inputs[0]);
        i.exit_initialization();
        self.instance = Some(i);
        self.k = 0;
    }

    /// Runs `n` steps (k .. k + n), timed; returns the time.
    pub fn run(&mut self, n: usize) -> Duration {
        let inst = self.instance.as_ref().unwrap();
        let api = &self.fmu.api;
        let c = inst.c;
        let mut out = [0.0; NO];
        let mut status = OK;
        let start = Instant::now();
        for k in self.k..self.k + n {
            // SAFETY: live component, arrays of the announced lengths.
            unsafe {
                status |=
                    (api.fmi2SetReal)(c, self.inputs_vr.as_ptr(), NI, self.inputs[k].as_ptr());
                status |= (api.fmi2DoStep)(c, k as f64 * H, H, 1);
                status |= (api.fmi2GetReal)(c, self.outputs_vr.as_ptr(), NO, out.as_mut_ptr());
            }
            black_box(&out);
        }
        let elapsed = start.elapsed();
        assert_eq!(
            status,
            OK,
            "a call failed during steps {}..{}",
            self.k,
            self.k + n
        );
        self.k += n;
        check_replay(&self.expected, self.k, &out);
        elapsed
    }

    #[cfg(feature = "criterion")]
    pub fn bench(&mut self, b: &mut Bencher) {
        bench_replay(self, b);
    }
}

/// A replay that [`bench_replay`] can drive: restarted on a fresh instance when its
/// inputs run out, `run(n)` timing n steps.
pub trait Replayed {
    fn started(&self) -> bool;
    fn remaining(&self) -> usize;
    fn restart(&mut self);
    fn run(&mut self, n: usize) -> Duration;
}

impl<const NI: usize, const NO: usize> Replayed for Replay<'_, NI, NO> {
    fn started(&self) -> bool {
        self.instance.is_some()
    }
    fn remaining(&self) -> usize {
        self.inputs.len() - self.k
    }
    fn restart(&mut self) {
        Replay::restart(self)
    }
    fn run(&mut self, n: usize) -> Duration {
        Replay::run(self, n)
    }
}

#[cfg(feature = "criterion")]
/// Criterion's `iter_custom` over a replay: the iterations in chunks, each within the
/// recording, the instance re-created (untimed) whenever the recording is used up.
pub fn bench_replay(r: &mut impl Replayed, b: &mut Bencher) {
    b.iter_custom(|iters| {
        let mut elapsed = Duration::ZERO;
        let mut remaining = iters as usize;
        while remaining > 0 {
            if !r.started() || r.remaining() == 0 {
                r.restart();
            }
            let n = remaining.min(r.remaining());
            elapsed += r.run(n);
            remaining -= n;
        }
        elapsed
    });
}

/// Panics unless the last outputs `out`, after step `k - 1`, match the recording within
/// its relative tolerance (when the replay has one).
fn check_replay<const NO: usize>(
    expected: &Option<(Vec<[f64; NO]>, f64)>,
    k: usize,
    out: &[f64; NO],
) {
    if let Some((expected, tol)) = expected {
        let want = &expected[k - 1];
        for i in 0..NO {
            let d = (out[i] - want[i]).abs() / want[i].abs().max(1.0);
            assert!(
                d <= *tol,
                "step {}: output {i} = {} instead of {} (replay diverged)",
                k - 1,
                out[i],
                want[i]
            );
        }
    }
}

/// The controller's measured inputs, vector by vector (FMI 3 arrays).
pub const MEASUREMENT_VECTORS: [&str; 4] = ["theta", "theta_dot", "x", "x_dot"];

/// The paper controller's FMI 3 archive, target/fmu3/AdaptiveJacobianController.fmu, as
/// it is (the benchmark measures the FMUs there, never rebuilds them), loaded once.
pub fn fmi3_controller() -> &'static crate::fmi3::Fmu {
    static FMU: std::sync::OnceLock<crate::fmi3::Fmu> = std::sync::OnceLock::new();
    FMU.get_or_init(|| {
        crate::fmi3::load_archive(
            &repo().join("target/fmu3/AdaptiveJacobianController.fmu"),
            crate::Kind::Controller,
            None,
        )
    })
}

/// The controller's step through FMI 3 (issue 21), beside [`Replay`]'s FMI 2 one: the
/// same recorded inputs, set as the four arrays theta, theta_dot, x, x_dot (8 values) in
/// one fmi3SetFloat64, fmi3DoStep, fmi3GetFloat64 of the array u (2 values). The FMI 3
/// archive is the one of the same build (target/fmu3, the same binary).
pub struct Replay3 {
    pub fmu: &'static crate::fmi3::Fmu,
    /// The controller's `law` (1, 2, 3) and, for laws 2 and 3, the case-2 gains.
    pub law: i32,
    pub inputs: Vec<[f64; 8]>,
    pub expected: Option<(Vec<[f64; 2]>, f64)>,
    pub instance: Option<crate::fmi3::Instance>,
    pub k: usize,
    inputs_vr: Vec<u32>,
    u_vr: Vec<u32>,
}

impl Replay3 {
    pub fn new(
        fmu: &'static crate::fmi3::Fmu,
        law: i32,
        inputs: Vec<[f64; 8]>,
        expected: Option<(Vec<[f64; 2]>, f64)>,
    ) -> Replay3 {
        Replay3 {
            inputs_vr: MEASUREMENT_VECTORS
                .iter()
                .flat_map(|n| fmu.vector(n))
                .collect(),
            u_vr: fmu.vector("u"),
            fmu,
            law,
            inputs,
            expected,
            instance: None,
            k: 0,
        }
    }
}

impl Replayed for Replay3 {
    fn started(&self) -> bool {
        self.instance.is_some()
    }
    fn remaining(&self) -> usize {
        self.inputs.len() - self.k
    }
    fn restart(&mut self) {
        use crate::fmi3::OK as OK3;
        self.instance = None;
        let fmu = self.fmu;
        let i = crate::fmi3::Instance::new(fmu, "bench", false);
        assert_eq!(i.set_i32(&[fmu.vr("law")], &[self.law]), OK3);
        // The case-2 gains of the FMI 2 scalars ("Gamma_k[2]": element 2 of Gamma_k).
        let mut arrays: Vec<(u32, Vec<f64>)> = Vec::new();
        for (name, v) in Parameters::law(self.law).reals {
            let (array, element) = name
                .strip_suffix(']')
                .and_then(|n| n.split_once('['))
                .map_or((name.as_str(), 1), |(a, e)| (a, e.parse().unwrap()));
            let vr = fmu.vr(array);
            let k = arrays
                .iter()
                .position(|(a, _)| *a == vr)
                .unwrap_or_else(|| {
                    arrays.push((vr, fmu.by_vr(vr).start.clone()));
                    arrays.len() - 1
                });
            arrays[k].1[element - 1] = v;
        }
        for (vr, values) in &arrays {
            assert_eq!(i.set_f64(&[*vr], values), OK3);
        }
        assert_eq!(i.enter(0.0, None), OK3);
        assert_eq!(i.set_f64(&self.inputs_vr, &self.inputs[0]), OK3);
        assert_eq!(i.exit(), OK3);
        self.instance = Some(i);
        self.k = 0;
    }
    fn run(&mut self, n: usize) -> Duration {
        let inst = self.instance.as_ref().unwrap();
        let api = &self.fmu.api;
        let c = inst.c;
        let mut out = [0.0; 2];
        let mut status = OK;
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        let start = Instant::now();
        for k in self.k..self.k + n {
            // SAFETY: live instance, arrays of the announced lengths.
            unsafe {
                status |=
                    (api.fmi3SetFloat64)(c, self.inputs_vr.as_ptr(), 4, self.inputs[k].as_ptr(), 8);
                status |= (api.fmi3DoStep)(
                    c,
                    k as f64 * H,
                    H,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                );
                status |= (api.fmi3GetFloat64)(
                    c,
                    self.u_vr.as_ptr(),
                    self.u_vr.len(),
                    out.as_mut_ptr(),
                    2,
                );
            }
            black_box(&out);
        }
        let elapsed = start.elapsed();
        assert_eq!(
            status,
            OK,
            "an FMI 3 call failed in steps {}..{}",
            self.k,
            self.k + n
        );
        self.k += n;
        check_replay(&self.expected, self.k, &out);
        elapsed
    }
}
