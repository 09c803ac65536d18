//! One closed-loop run of the controller FMU and the plant FMU, and its metrics.
//!
//! Any pair: the master couples by name ([`Ports`]): each output of the plant that the
//! controller has as an input of the same name (θ, θ̇, x, ẋ, in the plant's order) feeds
//! it, and the controller's `u[1..n]` goes back to the plant's `u[1..n]`; n is the length
//! of the controller's output u, m that of its output e (the task coordinates), p that of
//! its output ϕ̂k. The paper's pair and every generated pair (`<Name>Controller.fmu`,
//! `<Name>Plant.fmu`) run through the same loop.
//!
//! The loop is python/ajfmu/cosim.py's `simulate` (Gauss-Seidel), so that the metrics
//! equal the fmpy driver's: at t_k = k h, k = 0..n (n = T / h), the controller gets the
//! plant's outputs at t_k and steps; for k < n the plant gets the new u and integrates
//! [t_k, t_k + h]. At k = n only the controller steps, so that u(T) and e(T) exist.
//! With Jacobi coupling the plant integrates [t_k, t_k + h] with the u of step k - 1
//! (over the first step: the u of initialization), initialized as libcosim does
//! (examples/fmi_crate_case1/case.rs).
//!
//! Metrics (the columns after the key values; m, n, p as above):
//! - `rmse_x1` .. `rmse_xm`: RMSE (43) of e = x - xd (the controller's output e after its
//!   step at t_k, computed from the x it sampled at t_k) over the samples
//!   t_k = 0, record_dt, 2 record_dt, ... <= T (record_dt = 1 ms unless the spec says),
//!   as `ajfmu.cosim.rmse`;
//! - `err_T`: |e(T)|, as `ajfmu.cosim.error_norm_at_end`;
//! - `max_abs_u`: max over k = 0..n and every joint of |u_i| after the controller's step;
//! - `min_abs_det_J_hat` (the paper's controller only, else empty): min over k = 0..n of
//!   |det Ĵ(θ(t_k), ϕ̂k(t_k))|, the estimated
//!   Jacobian the controller inverts; det Ĵ = ϕ̂k1 (ϕ̂k2 sin θ2 + ϕ̂k3 cos θ2) for the
//!   paper's arm (src/robot.rs, `jacobian`), from the controller's output `phi_k_hat` and
//!   the measured θ2 (the controller FMU has no det output). ϕ̂k(t_k) is read after the
//!   controller's step k - 1 (the estimate it advanced to t_k), and at k = 0 after
//!   initialization.
//! - `diverged_at`: empty if the run reached T; otherwise the t of the fmi2DoStep that
//!   an FMU refused (fmi2Discard or fmi2Error). The other metrics then cover the samples
//!   and steps before it, except `err_T`, which is empty.
//! - `wall_s`: wall time of the run, instantiation to free.
//!
//! Then (after the columns above, which issue 10 fixes), the metrics of the studies of
//! docs/reproduction.md (python/ajfmu/studies.py), with ajfmu.studies' definitions:
//! - `max_abs_u_sampled`, `min_abs_det_J_hat_sampled`: as `max_abs_u` and
//!   `min_abs_det_J_hat` but over the record_dt samples only;
//! - `phi_a_hat1_T`..`phi_a_hatn_T`, `phi_k_hat1_T`..`phi_k_hatp_T`: the estimates ϕ̂a,
//!   ϕ̂k at t = T (read before the controller's step at T, as `ajfmu.cosim.simulate`
//!   records them); empty if the run diverged;
//! - per window [a, b] of the spec's `windows`: `rmse_x1_<a>_<b>` .. `rmse_xm_<a>_<b>`,
//!   the RMSE of e over the samples with a - 1e-9 <= t_k <= b + 1e-9
//!   (`ajfmu.cosim.rmse(result, a, b)`); empty if the run diverged.
//!
//! Then (issue 18):
//! - `min_sigma_J_hat`: the smallest singular value of Ĵ, min over the same steps as
//!   `min_abs_det_J_hat`. For the paper's controller computed here in closed form from θ2
//!   and ϕ̂k (Ĵ(θ) = R(θ1) Ĵ(0, θ2), so σ does not depend on θ1); for another controller
//!   its own variable `sigma_min_J_hat` (output or local) read after each of its steps
//!   (the σmin of the Ĵ it inverted at t_k); empty if it has none;
//! - `warning_steps`: the number of fmi2DoStep calls (both FMUs) that returned
//!   fmi2Warning;
//! - per `track` key: `min_<key>`, `max_<key>` over the values read after every step of
//!   its component (empty if there was none), `t_min_<key>` the t of that step at the
//!   min, per window [a, b] `min_<key>_<a>_<b>` over the steps with a - 1e-9 <= t <= b +
//!   1e-9 (empty if none), and with `below_h` `t_below_h_<key>`: the first t at which the
//!   value was < h (empty if never).
//!
//! The master's options (runner/src/spec.rs): with measurement noise or delay the
//! controller gets z (noisy, delayed) instead of the plant's y; the metrics stay those of
//! the true tracking error, e = x - xd with the plant's true x(t_k): the controller's e
//! (computed from z) plus x(t_k) - z_x. Noise: xorshift64* and Box-Muller seeded by the
//! run's `noise_seed`, one draw per noisy element in the plant's output order at each
//! measurement (at initialization, then at every t_k), as the former
//! examples/robustness_study driver (removed in issue 18). With Jacobi coupling the initialization exchanges
//! the true values.

use std::fmt::Write as _;
use std::time::Instant;

use crate::fmu::{Component, LoadedFmu, ModelVariables, Refused, Slave, VarType};
use crate::spec::{Coupling, Run, Spec, Tracked};

/// The model name of the paper's controller, whose Ĵ the runner knows in closed form.
const PAPER_CONTROLLER: &str = "AdaptiveJacobianController";

/// The metrics issue 10 asks for, in its order (rmse_x1 .. rmse_xm first).
pub const METRICS: [&str; 5] = [
    "err_T",
    "max_abs_u",
    "min_abs_det_J_hat",
    "diverged_at",
    "wall_s",
];

/// The metrics added after [`METRICS`] (then the estimates at T, the window columns and
/// the issue-18 columns, [`header`]).
pub const STUDY_METRICS: [&str; 2] = ["max_abs_u_sampled", "min_abs_det_J_hat_sampled"];

/// Value references of the coupled variables, from the modelDescription.xml files.
pub struct Ports {
    /// Joints (length of u), task coordinates (length of e), kinematic parameters (ϕ̂k).
    pub n: usize,
    pub m: usize,
    pub p: usize,
    /// The coupled measurements: plant outputs that are controller inputs of the same name.
    pub measurements: Vec<String>,
    pub controller_inputs: Vec<u32>,
    pub plant_outputs: Vec<u32>,
    /// u[1..n], phi_k_hat[1..p], then sigma_min_J_hat if the controller has it: read after
    /// every controller step.
    pub controller_step_outputs: Vec<u32>,
    pub controller_sigma: bool,
    pub controller_e: Vec<u32>,
    pub controller_phi_a: Vec<u32>,
    pub plant_u: Vec<u32>,
    /// The paper's controller: Ĵ known in closed form here.
    pub paper: bool,
    /// Positions of theta[1..n] and x[1..m] in the measurements.
    pub theta_index: Vec<usize>,
    pub x_index: Vec<usize>,
    /// The controller's step_check_KT[1..n] and the plant's KT0, KT1, KT2 (n each), t_KT1,
    /// t_KT2 (empty if either FMU lacks them; `kt_from_plant` then is refused).
    pub controller_kt: Vec<u32>,
    pub plant_kt_schedule: Vec<u32>,
    /// The spec's `track` keys.
    pub tracked: Vec<Tracked>,
}

fn is_real(v: &ModelVariables, name: &str, causality: &str) -> bool {
    v.get(name)
        .is_some_and(|x| x.var_type == VarType::Real && x.causality == causality)
}

impl Ports {
    pub fn new(controller: &LoadedFmu, plant: &LoadedFmu, spec: &Spec) -> Result<Ports, String> {
        let c = &controller.variables;
        let pl = &plant.variables;
        let (cn, pn) = (&c.model_name, &pl.model_name);
        let n = c.array_len("u");
        if n == 0 || !(1..=n).all(|i| is_real(c, &format!("u[{i}]"), "output")) {
            return Err(format!("the controller {cn} has no Real outputs u[1..n]"));
        }
        if pl.array_len("u") != n || !(1..=n).all(|i| is_real(pl, &format!("u[{i}]"), "input")) {
            return Err(format!(
                "the plant {pn} has no Real inputs u[1..{n}] for the controller {cn}'s u[1..{n}]"
            ));
        }
        let m = c.array_len("e");
        let p = c.array_len("phi_k_hat");
        let measurements: Vec<String> = pl
            .in_order()
            .filter(|(name, v)| {
                v.causality == "output" && v.var_type == VarType::Real && is_real(c, name, "input")
            })
            .map(|(name, _)| name.to_string())
            .collect();
        if measurements.is_empty() {
            return Err(format!(
                "no output of the plant {pn} is an input of the controller {cn} (the master \
                 couples them by name)"
            ));
        }
        let position = |name: String| {
            measurements.iter().position(|x| *x == name).ok_or_else(|| {
                format!(
                    "the plant {pn} has no output {name} for the controller {cn}'s input of \
                     that name"
                )
            })
        };
        let theta_index = (1..=n)
            .map(|i| position(format!("theta[{i}]")))
            .collect::<Result<_, _>>()?;
        let x_index = (1..=m)
            .map(|i| position(format!("x[{i}]")))
            .collect::<Result<_, _>>()?;
        let names: Vec<&str> = measurements.iter().map(String::as_str).collect();
        let vrs = |v: &ModelVariables| -> Result<Vec<u32>, String> {
            names.iter().map(|nm| v.real_vr(nm)).collect()
        };
        let controller_sigma = c.get("sigma_min_J_hat").is_some();
        let mut controller_step_outputs = c.real_array("u", n)?;
        controller_step_outputs.extend(c.real_array("phi_k_hat", p)?);
        if controller_sigma {
            controller_step_outputs.push(c.real_vr("sigma_min_J_hat")?);
        }
        let paper = *cn == PAPER_CONTROLLER && n == 2 && m == 2 && p == 3;
        let controller_kt = c.real_array("step_check_KT", n).unwrap_or_default();
        let mut plant_kt_schedule = Vec::new();
        for base in ["KT0", "KT1", "KT2"] {
            plant_kt_schedule.extend(pl.real_array(base, n).unwrap_or_default());
        }
        for name in ["t_KT1", "t_KT2"] {
            plant_kt_schedule.extend(pl.real_vr(name));
        }
        if plant_kt_schedule.len() != 3 * n + 2 {
            plant_kt_schedule.clear();
        }
        Ok(Ports {
            n,
            m,
            p,
            controller_inputs: vrs(c)?,
            plant_outputs: vrs(pl)?,
            measurements,
            controller_step_outputs,
            controller_sigma,
            controller_e: c.real_array("e", m)?,
            controller_phi_a: c.real_array("phi_a_hat", c.array_len("phi_a_hat"))?,
            plant_u: pl.real_array("u", n)?,
            paper,
            theta_index,
            x_index,
            controller_kt,
            plant_kt_schedule,
            tracked: spec.tracked(c, pl)?,
        })
    }

    /// The measurements that the noise of `run` applies to, with their standard deviation;
    /// refuses a noise key that names no coupled plant output, or `kt_from_plant` when an
    /// FMU lacks its variables.
    pub fn check_run(&self, run: &Run) -> Result<Vec<(usize, f64)>, String> {
        let mut noisy = Vec::new();
        for (name, sd) in &run.master.noise {
            let prefix = format!("{name}[");
            let at: Vec<usize> = (0..self.measurements.len())
                .filter(|&i| {
                    self.measurements[i] == *name || self.measurements[i].starts_with(&prefix)
                })
                .collect();
            if at.is_empty() {
                return Err(format!(
                    "run {}: \"noise.{name}\": {name} is no plant output the controller gets \
                     (coupled: {})",
                    run.id,
                    self.measurements.join(", ")
                ));
            }
            if *sd > 0.0 {
                noisy.extend(at.into_iter().map(|i| (i, *sd)));
            }
        }
        noisy.sort_by_key(|(i, _)| *i);
        if run.master.kt_from_plant
            && (self.controller_kt.is_empty() || self.plant_kt_schedule.is_empty())
        {
            return Err(format!(
                "run {}: \"kt_from_plant\" needs the controller's step_check_KT[1..{n}] and the \
                 plant's KT0, KT1, KT2 [1..{n}], t_KT1, t_KT2",
                run.id,
                n = self.n
            ));
        }
        Ok(noisy)
    }

    /// The header of `--series`: t, θ, x, e, u, ϕ̂k, det Ĵ (the paper's), σmin(Ĵ).
    pub fn series_header(&self) -> String {
        let mut cols = vec!["t".to_string()];
        for (base, len) in [
            ("theta", self.n),
            ("x", self.m),
            ("e", self.m),
            ("u", self.n),
            ("phi_k_hat", self.p),
        ] {
            cols.extend((1..=len).map(|i| format!("{base}{i}")));
        }
        cols.push("det_J_hat".into());
        cols.push("sigma_min_J_hat".into());
        cols.join(",")
    }
}

/// det Ĵ(θ, ϕ̂k) of the paper's arm, src/robot.rs: det J = ϕk1 (ϕk2 s2 + ϕk3 c2).
fn det_j_hat(theta2: f64, phi_k: &[f64]) -> f64 {
    phi_k[0] * (phi_k[1] * theta2.sin() + phi_k[2] * theta2.cos())
}

/// The smallest singular value of the paper's Ĵ(θ, ϕ̂k), from (5): x = ϕk1 [c1, s1] +
/// ϕk2 [c12, s12] + ϕk3 [-s12, c12]. Ĵ(θ) = R(θ1) Ĵ(0, θ2), so at θ1 = 0 its columns are
/// a = (-(ϕk2 s2 + ϕk3 c2), ϕk1 + ϕk2 c2 - ϕk3 s2) and b = (-(ϕk2 s2 + ϕk3 c2),
/// ϕk2 c2 - ϕk3 s2); with S = |Ĵ|²_F and D = |det Ĵ|, σmax ± σmin = √(S ± 2D), so
/// σmin = 2D / (√(S + 2D) + √(S - 2D)) (no cancellation).
pub fn sigma_min_j_hat(theta2: f64, phi_k: &[f64]) -> f64 {
    let (s2, c2) = theta2.sin_cos();
    let q = phi_k[1] * s2 + phi_k[2] * c2;
    let r = phi_k[1] * c2 - phi_k[2] * s2;
    let a = [-q, phi_k[0] + r];
    let b = [-q, r];
    let frob = a[0] * a[0] + a[1] * a[1] + b[0] * b[0] + b[1] * b[1];
    let d = (a[0] * b[1] - a[1] * b[0]).abs();
    let sum = (frob + 2.0 * d).sqrt() + (frob - 2.0 * d).max(0.0).sqrt();
    if sum > 0.0 {
        2.0 * d / sum
    } else {
        0.0
    }
}

pub struct Outcome {
    pub rmse: Vec<f64>,
    pub err_t: Option<f64>,
    pub max_abs_u: f64,
    /// The paper's controller only.
    pub min_abs_det_j_hat: Option<f64>,
    pub diverged_at: Option<f64>,
    pub max_abs_u_sampled: f64,
    pub min_abs_det_j_hat_sampled: Option<f64>,
    /// ϕ̂a then ϕ̂k at T (None if the run diverged).
    pub estimates_t: Option<Vec<f64>>,
    /// Per window of the spec: the RMSE of e1..em (None if the run diverged).
    pub window_rmse: Vec<Option<Vec<f64>>>,
    pub min_sigma_j_hat: Option<f64>,
    pub warning_steps: usize,
    /// Per `track` key: its [`TrackedStats`].
    pub tracked: Vec<TrackedStats>,
    /// Why the run stopped early (for stderr).
    pub message: Option<String>,
    pub wall_s: f64,
}

/// Seeded Gaussian noise: xorshift64* and Box-Muller (the former
/// examples/robustness_study's, so that its studies can be rerun through the runner).
struct Noise(u64);

impl Noise {
    fn new(seed: u64) -> Noise {
        Noise(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn uniform(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        ((x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gaussian(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The measurement model: noise, then a delay line of `delay` steps (a ring of
/// delay + 1 slots, allocated once per run).
struct Measurement {
    noisy: Vec<(usize, f64)>,
    rng: Noise,
    delay: usize,
    len: usize,
    ring: Vec<f64>,
    oldest: usize,
}

impl Measurement {
    fn new(noisy: Vec<(usize, f64)>, seed: u64, delay: usize, len: usize) -> Measurement {
        Measurement {
            noisy,
            rng: Noise::new(seed),
            delay,
            len,
            ring: vec![0.0; (delay + 1) * len],
            oldest: 0,
        }
    }

    fn noise_into(&mut self, y: &[f64], slot: usize) {
        let dst = &mut self.ring[slot * self.len..(slot + 1) * self.len];
        dst.copy_from_slice(y);
        for &(i, sd) in &self.noisy {
            dst[i] += sd * self.rng.gaussian();
        }
    }

    /// The first measurement (at initialization): z, and the delay line full of it.
    fn first(&mut self, y: &[f64], z: &mut [f64]) {
        self.noise_into(y, 0);
        for slot in 1..self.delay {
            self.ring.copy_within(0..self.len, slot * self.len);
        }
        z.copy_from_slice(&self.ring[..self.len]);
        self.oldest = 0;
    }

    /// The measurement of y enters the line; z is the one that leaves it.
    fn step(&mut self, y: &[f64], z: &mut [f64]) {
        let slots = self.delay + 1;
        self.noise_into(y, (self.oldest + self.delay) % slots);
        let at = self.oldest * self.len;
        z.copy_from_slice(&self.ring[at..at + self.len]);
        self.oldest = (self.oldest + 1) % slots;
    }
}

/// What the output reports of a `track` key.
#[derive(Clone, Debug)]
pub struct TrackedStats {
    pub min: f64,
    pub max: f64,
    pub t_min: f64,
    /// Per spec window: the min over its steps.
    pub window_min: Vec<f64>,
    pub t_below_h: Option<f64>,
}

impl TrackedStats {
    fn new(windows: usize) -> TrackedStats {
        TrackedStats {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            t_min: f64::NAN,
            window_min: vec![f64::INFINITY; windows],
            t_below_h: None,
        }
    }
}

struct Accumulator {
    sum_sq: Vec<f64>,
    samples: usize,
    max_abs_u: f64,
    min_abs_det: f64,
    min_sigma: f64,
    err_t: Option<f64>,
    max_abs_u_sampled: f64,
    min_abs_det_sampled: f64,
    estimates_t: Option<Vec<f64>>,
    /// Per window: sum of e_i² and the sample count.
    windows: Vec<(Vec<f64>, usize)>,
    warnings: usize,
    tracked: Vec<TrackedStats>,
}

impl Accumulator {
    /// det Ĵ (paper) at θ, ϕ̂k; the min |det Ĵ| and σmin(Ĵ) updated.
    fn jacobian(&mut self, paper: bool, y: &[f64], theta2: usize, phi_k: &[f64]) -> f64 {
        if !paper {
            return f64::NAN;
        }
        let d = det_j_hat(y[theta2], phi_k);
        self.min_abs_det = self.min_abs_det.min(d.abs());
        self.min_sigma = self.min_sigma.min(sigma_min_j_hat(y[theta2], phi_k));
        d
    }
}

/// The values exchanged in a run (for `--bench`): the plant outputs the controller got
/// at each step, k = 0..n, and the u the plant got, k = 0..n-1.
#[derive(Default)]
pub struct Trace {
    pub y: Vec<Vec<f64>>,
    pub u: Vec<Vec<f64>>,
}

/// Instantiates both FMUs of `run` with its settings applied (not initialized).
pub fn instantiate(
    run: &Run,
    controller_fmu: &LoadedFmu,
    plant_fmu: &LoadedFmu,
) -> Result<(Slave, Slave), Refused> {
    let mut controller = controller_fmu
        .instantiate("controller")
        .map_err(Refused::Call)?;
    let mut plant = plant_fmu.instantiate("plant").map_err(Refused::Call)?;
    for s in &run.settings {
        match s.component {
            Component::Controller => controller.set(s.value_reference, s.value)?,
            Component::Plant => plant.set(s.value_reference, s.value)?,
        }
    }
    Ok((controller, plant))
}

/// Reads the `track` keys of `component` after its step at `t` (step `h`).
fn track(
    acc: &mut Accumulator,
    spec: &Spec,
    tracked: &[Tracked],
    component: Component,
    slave: &mut Slave,
    (t, h): (f64, f64),
) -> Result<(), Refused> {
    for (key, st) in tracked.iter().zip(acc.tracked.iter_mut()) {
        if key.component != component {
            continue;
        }
        let mut v = [0.0];
        slave.get_real(&[key.value_reference], &mut v)?;
        let v = v[0];
        if v < st.min {
            st.min = v;
            st.t_min = t;
        }
        st.max = st.max.max(v);
        for (w, m) in spec.windows.iter().zip(st.window_min.iter_mut()) {
            if t >= w.0 - 1e-9 && t <= w.1 + 1e-9 {
                *m = m.min(v);
            }
        }
        if key.below_h && st.t_below_h.is_none() && v < h {
            st.t_below_h = Some(t);
        }
    }
    Ok(())
}

/// The plant's KT(t) from its schedule parameters KT0, KT1, KT2, t_KT1, t_KT2.
fn scheduled_kt(schedule: &[f64], n: usize, t: f64) -> &[f64] {
    let (t1, t2) = (schedule[3 * n], schedule[3 * n + 1]);
    let which = if t < t1 {
        0
    } else if t < t2 {
        1
    } else {
        2
    };
    &schedule[which * n..(which + 1) * n]
}

/// Runs `run` from t = 0 to T. `series`, if given, receives the samples as CSV rows;
/// `trace`, if given, the exchanged values. `noisy`: [`Ports::check_run`] of the run.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    spec: &Spec,
    run: &Run,
    controller_fmu: &LoadedFmu,
    plant_fmu: &LoadedFmu,
    ports: &Ports,
    noisy: Vec<(usize, f64)>,
    mut series: Option<&mut String>,
    mut trace: Option<&mut Trace>,
) -> Outcome {
    let wall = Instant::now();
    let (n, m, p) = (ports.n, ports.m, ports.p);
    let paper = ports.paper;
    let theta2 = if paper { ports.theta_index[1] } else { 0 };
    let mut acc = Accumulator {
        sum_sq: vec![0.0; m],
        samples: 0,
        max_abs_u: 0.0,
        min_abs_det: f64::INFINITY,
        min_sigma: f64::INFINITY,
        err_t: None,
        max_abs_u_sampled: 0.0,
        min_abs_det_sampled: f64::INFINITY,
        estimates_t: None,
        windows: vec![(vec![0.0; m], 0); spec.windows.len()],
        warnings: 0,
        tracked: vec![TrackedStats::new(spec.windows.len()); ports.tracked.len()],
    };
    let altered = run.master.alters_measurements();
    let ny = ports.measurements.len();
    let mut measurement =
        Measurement::new(noisy, run.master.noise_seed, run.master.delay_steps, ny);
    let result = (|| -> Result<(), Refused> {
        let (mut controller, mut plant) = instantiate(run, controller_fmu, plant_fmu)?;
        let (h, steps, every) = (run.h, run.steps, run.record_every);
        let mut y = vec![0.0; ny];
        // what the controller gets (y, or y noisy and delayed)
        let mut z = vec![0.0; ny];
        // u, ϕ̂k (and σmin), as read after a controller step
        let mut out = vec![0.0; ports.controller_step_outputs.len()];
        let mut phi_k = vec![0.0; p];
        let mut u_prev = vec![0.0; n];
        let mut e = vec![0.0; m];
        let mut phi_a = vec![0.0; ports.controller_phi_a.len()];
        let mut kt_schedule = vec![0.0; ports.plant_kt_schedule.len()];
        controller.enter_initialization()?;
        plant.enter_initialization()?;
        match spec.coupling {
            Coupling::GaussSeidel => {
                plant.exit_initialization()?;
                plant.get_real(&ports.plant_outputs, &mut y)?;
                measurement.first(&y, &mut z);
                controller.set_real(&ports.controller_inputs, if altered { &z } else { &y })?;
                controller.exit_initialization()?;
            }
            Coupling::Jacobi => {
                for _ in 0..2 {
                    plant.get_real(&ports.plant_outputs, &mut y)?;
                    controller.get_real(&ports.controller_step_outputs, &mut out)?;
                    controller.set_real(&ports.controller_inputs, &y)?;
                    plant.set_real(&ports.plant_u, &out[..n])?;
                }
                controller.exit_initialization()?;
                plant.exit_initialization()?;
                plant.get_real(&ports.plant_outputs, &mut y)?;
                measurement.first(&y, &mut z);
            }
        }
        if run.master.kt_from_plant {
            plant.get_real(&ports.plant_kt_schedule, &mut kt_schedule)?;
        }
        controller.get_real(&ports.controller_step_outputs, &mut out)?;
        u_prev.copy_from_slice(&out[..n]);
        let mut det = acc.jacobian(paper, &y, theta2, &out[n..n + p]);
        for k in 0..=steps {
            let t = k as f64 * h;
            phi_k.copy_from_slice(&out[n..n + p]);
            if altered {
                measurement.step(&y, &mut z);
                controller.set_real(&ports.controller_inputs, &z)?;
            } else {
                controller.set_real(&ports.controller_inputs, &y)?;
            }
            if run.master.kt_from_plant {
                let kt = scheduled_kt(&kt_schedule, n, t);
                controller.set_real(&ports.controller_kt, kt)?;
            }
            if let Some(tr) = trace.as_deref_mut() {
                tr.y.push(y.clone());
            }
            if spec.coupling == Coupling::Jacobi && k < steps {
                plant.set_real(&ports.plant_u, &u_prev)?;
            }
            if k == steps {
                controller.get_real(&ports.controller_phi_a, &mut phi_a)?;
                let mut est = phi_a.clone();
                est.extend_from_slice(&phi_k);
                acc.estimates_t = Some(est);
            }
            acc.warnings += usize::from(controller.do_step(t, h)?);
            controller.get_real(&ports.controller_step_outputs, &mut out)?;
            let th = (t, h);
            track(
                &mut acc,
                spec,
                &ports.tracked,
                Component::Controller,
                &mut controller,
                th,
            )?;
            for ui in &out[..n] {
                acc.max_abs_u = acc.max_abs_u.max(ui.abs());
            }
            if ports.controller_sigma {
                acc.min_sigma = acc.min_sigma.min(out[n + p]);
            }
            let sample = k % every == 0;
            if sample || k == steps {
                controller.get_real(&ports.controller_e, &mut e)?;
                if altered {
                    // the true error: x(t_k) - xd(t_k) = e + x(t_k) - z_x
                    for (ei, &xi) in e.iter_mut().zip(&ports.x_index) {
                        *ei += y[xi] - z[xi];
                    }
                }
            }
            if sample {
                for (s, ei) in acc.sum_sq.iter_mut().zip(&e) {
                    *s += ei * ei;
                }
                acc.samples += 1;
                for ui in &out[..n] {
                    acc.max_abs_u_sampled = acc.max_abs_u_sampled.max(ui.abs());
                }
                acc.min_abs_det_sampled = acc.min_abs_det_sampled.min(det.abs());
                for (w, (sum, count)) in spec.windows.iter().zip(acc.windows.iter_mut()) {
                    if t >= w.0 - 1e-9 && t <= w.1 + 1e-9 {
                        for (s, ei) in sum.iter_mut().zip(&e) {
                            *s += ei * ei;
                        }
                        *count += 1;
                    }
                }
                if let Some(s) = series.as_deref_mut() {
                    let _ = write!(s, "{t}");
                    for &i in ports.theta_index.iter().chain(&ports.x_index) {
                        let _ = write!(s, ",{}", y[i]);
                    }
                    for v in e.iter().chain(&out[..n]).chain(&phi_k) {
                        let _ = write!(s, ",{v}");
                    }
                    let sigma = if paper {
                        sigma_min_j_hat(y[theta2], &phi_k).to_string()
                    } else if ports.controller_sigma {
                        out[n + p].to_string()
                    } else {
                        String::new()
                    };
                    let det = if paper {
                        det.to_string()
                    } else {
                        String::new()
                    };
                    let _ = writeln!(s, ",{det},{sigma}");
                }
            }
            if k == steps {
                acc.err_t = Some(e.iter().fold(0.0, |a: f64, ei| a.hypot(*ei)));
                break;
            }
            if spec.coupling == Coupling::GaussSeidel {
                plant.set_real(&ports.plant_u, &out[..n])?;
            }
            if let Some(tr) = trace.as_deref_mut() {
                tr.u.push(match spec.coupling {
                    Coupling::GaussSeidel => out[..n].to_vec(),
                    Coupling::Jacobi => u_prev.clone(),
                });
            }
            acc.warnings += usize::from(plant.do_step(t, h)?);
            plant.get_real(&ports.plant_outputs, &mut y)?;
            track(
                &mut acc,
                spec,
                &ports.tracked,
                Component::Plant,
                &mut plant,
                (t, h),
            )?;
            u_prev.copy_from_slice(&out[..n]);
            det = acc.jacobian(paper, &y, theta2, &out[n..n + p]);
        }
        controller.terminate();
        plant.terminate();
        Ok(())
    })();
    let (diverged_at, message) = match result {
        Ok(()) => (None, None),
        Err(Refused::Step { t, message }) => (Some(t), Some(message)),
        // A run whose FMUs refuse their settings or initialization stops at t = 0.
        Err(Refused::Call(message)) => (Some(0.0), Some(message)),
    };
    let rmse = acc
        .sum_sq
        .iter()
        .map(|s| (s / acc.samples as f64).sqrt())
        .collect();
    let reached_t = diverged_at.is_none();
    let window_rmse = acc
        .windows
        .iter()
        .map(|(sum, count)| {
            reached_t.then(|| sum.iter().map(|s| (s / *count as f64).sqrt()).collect())
        })
        .collect();
    let has_sigma = paper || ports.controller_sigma;
    Outcome {
        rmse,
        err_t: if reached_t { acc.err_t } else { None },
        max_abs_u: acc.max_abs_u,
        min_abs_det_j_hat: paper.then_some(acc.min_abs_det),
        diverged_at,
        max_abs_u_sampled: acc.max_abs_u_sampled,
        min_abs_det_j_hat_sampled: paper.then_some(acc.min_abs_det_sampled),
        estimates_t: if reached_t { acc.estimates_t } else { None },
        window_rmse,
        min_sigma_j_hat: (has_sigma && acc.min_sigma.is_finite()).then_some(acc.min_sigma),
        warning_steps: acc.warnings,
        tracked: acc.tracked,
        message,
        wall_s: wall.elapsed().as_secs_f64(),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The CSV header: `run`, the key columns, the metrics.
pub fn header(spec: &Spec, ports: &Ports) -> String {
    let mut cols = vec!["run".to_string()];
    cols.extend(spec.key_names.iter().cloned());
    cols.extend((1..=ports.m).map(|i| format!("rmse_x{i}")));
    cols.extend(METRICS.iter().map(|s| s.to_string()));
    cols.extend(STUDY_METRICS.iter().map(|s| s.to_string()));
    cols.extend((1..=ports.controller_phi_a.len()).map(|i| format!("phi_a_hat{i}_T")));
    cols.extend((1..=ports.p).map(|i| format!("phi_k_hat{i}_T")));
    for (a, b) in &spec.windows {
        cols.extend((1..=ports.m).map(|i| format!("rmse_x{i}_{a}_{b}")));
    }
    cols.push("min_sigma_J_hat".into());
    cols.push("warning_steps".into());
    for t in &ports.tracked {
        cols.push(format!("min_{}", t.key));
        cols.push(format!("max_{}", t.key));
        cols.push(format!("t_min_{}", t.key));
        for (a, b) in &spec.windows {
            cols.push(format!("min_{}_{a}_{b}", t.key));
        }
        if t.below_h {
            cols.push(format!("t_below_h_{}", t.key));
        }
    }
    cols.join(",")
}

/// One CSV row. Numbers in Rust's shortest round-trip form, so a row is bit-exact.
pub fn row(run: &Run, ports: &Ports, o: &Outcome) -> String {
    let mut cols = vec![run.id.to_string()];
    cols.extend(run.key_values.iter().cloned());
    cols.extend(o.rmse.iter().map(f64::to_string));
    cols.push(opt(o.err_t));
    cols.push(o.max_abs_u.to_string());
    cols.push(opt(o.min_abs_det_j_hat));
    cols.push(opt(o.diverged_at));
    cols.push(format!("{:.6}", o.wall_s));
    cols.push(o.max_abs_u_sampled.to_string());
    cols.push(opt(o.min_abs_det_j_hat_sampled));
    let estimates = ports.controller_phi_a.len() + ports.p;
    match &o.estimates_t {
        Some(v) => cols.extend(v.iter().map(f64::to_string)),
        None => cols.extend(std::iter::repeat_n(String::new(), estimates)),
    }
    for w in &o.window_rmse {
        match w {
            Some(v) => cols.extend(v.iter().map(f64::to_string)),
            None => cols.extend(std::iter::repeat_n(String::new(), ports.m)),
        }
    }
    cols.push(opt(o.min_sigma_j_hat));
    cols.push(o.warning_steps.to_string());
    let finite = |x: f64| {
        if x.is_finite() {
            x.to_string()
        } else {
            String::new()
        }
    };
    for (t, key) in o.tracked.iter().zip(&ports.tracked) {
        let sampled = t.min <= t.max;
        cols.push(if sampled {
            t.min.to_string()
        } else {
            String::new()
        });
        cols.push(if sampled {
            t.max.to_string()
        } else {
            String::new()
        });
        cols.push(if sampled {
            t.t_min.to_string()
        } else {
            String::new()
        });
        cols.extend(t.window_min.iter().map(|&m| finite(m)));
        if key.below_h {
            cols.push(opt(t.t_below_h));
        }
    }
    cols.join(",")
}
