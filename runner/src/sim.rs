//! One closed-loop run of the controller FMU and the plant FMU, and its metrics.
//!
//! The loop is python/ajfmu/cosim.py's `simulate` (Gauss-Seidel), so that the metrics
//! equal the fmpy driver's: at t_k = k h, k = 0..n (n = T / h), the controller gets the
//! plant's outputs at t_k and steps; for k < n the plant gets the new u and integrates
//! [t_k, t_k + h]. At k = n only the controller steps, so that u(T) and e(T) exist.
//! With Jacobi coupling the plant integrates [t_k, t_k + h] with the u of step k - 1
//! (over the first step: the u of initialization), initialized as libcosim does
//! (examples/fmi_crate_case1/case.rs).
//!
//! Metrics (the columns after the key values):
//! - `rmse_x1`, `rmse_x2`: RMSE (43) of e = x - xd (the controller's output e after its
//!   step at t_k, computed from the x it sampled at t_k) over the samples
//!   t_k = 0, record_dt, 2 record_dt, ... <= T (record_dt = 1 ms unless the spec says),
//!   as `ajfmu.cosim.rmse`;
//! - `err_T`: |e(T)|, as `ajfmu.cosim.error_norm_at_end`;
//! - `max_abs_u`: max over k = 0..n and both joints of |u_i| after the controller's step;
//! - `min_abs_det_J_hat`: min over k = 0..n of |det Ĵ(θ(t_k), ϕ̂k(t_k))|, the estimated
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
//! - `phi_a_hat1_T`, `phi_a_hat2_T`, `phi_k_hat1_T`..`phi_k_hat3_T`: the estimates ϕ̂a,
//!   ϕ̂k at t = T (read before the controller's step at T, as `ajfmu.cosim.simulate`
//!   records them); empty if the run diverged;
//! - per window [a, b] of the spec's `windows`: `rmse_x1_<a>_<b>`, `rmse_x2_<a>_<b>`, the
//!   RMSE of e over the samples with a - 1e-9 <= t_k <= b + 1e-9
//!   (`ajfmu.cosim.rmse(result, a, b)`); empty if the run diverged.

use std::fmt::Write as _;
use std::time::Instant;

use crate::fmu::{Component, LoadedFmu, Refused, Slave};
use crate::spec::{Coupling, Run, Spec};

/// The controller inputs that come from the plant and the plant outputs that feed them
/// (same names on both sides).
const MEASUREMENTS: [&str; 8] = [
    "theta[1]",
    "theta[2]",
    "theta_dot[1]",
    "theta_dot[2]",
    "x[1]",
    "x[2]",
    "x_dot[1]",
    "x_dot[2]",
];

/// The metrics issue 10 asks for, in its order.
pub const METRICS: [&str; 7] = [
    "rmse_x1",
    "rmse_x2",
    "err_T",
    "max_abs_u",
    "min_abs_det_J_hat",
    "diverged_at",
    "wall_s",
];

/// The metrics added after [`METRICS`] (then the window columns, [`header`]).
pub const STUDY_METRICS: [&str; 7] = [
    "max_abs_u_sampled",
    "min_abs_det_J_hat_sampled",
    "phi_a_hat1_T",
    "phi_a_hat2_T",
    "phi_k_hat1_T",
    "phi_k_hat2_T",
    "phi_k_hat3_T",
];

/// Value references of the coupled variables, from the modelDescription.xml files.
pub struct Ports {
    pub controller_inputs: [u32; 8],
    /// u[1], u[2], phi_k_hat[1..3]: read after every controller step.
    pub controller_step_outputs: [u32; 5],
    pub controller_e: [u32; 2],
    pub controller_phi_a: [u32; 2],
    pub plant_u: [u32; 2],
    pub plant_outputs: [u32; 8],
}

impl Ports {
    pub fn new(controller: &LoadedFmu, plant: &LoadedFmu) -> Result<Ports, String> {
        let c = &controller.variables;
        let p = &plant.variables;
        Ok(Ports {
            controller_inputs: c.real_vrs(MEASUREMENTS)?,
            controller_step_outputs: c.real_vrs([
                "u[1]",
                "u[2]",
                "phi_k_hat[1]",
                "phi_k_hat[2]",
                "phi_k_hat[3]",
            ])?,
            controller_e: c.real_vrs(["e[1]", "e[2]"])?,
            controller_phi_a: c.real_vrs(["phi_a_hat[1]", "phi_a_hat[2]"])?,
            plant_u: p.real_vrs(["u[1]", "u[2]"])?,
            plant_outputs: p.real_vrs(MEASUREMENTS)?,
        })
    }
}

pub struct Outcome {
    pub rmse: [f64; 2],
    pub err_t: Option<f64>,
    pub max_abs_u: f64,
    pub min_abs_det_j_hat: f64,
    pub diverged_at: Option<f64>,
    pub max_abs_u_sampled: f64,
    pub min_abs_det_j_hat_sampled: f64,
    /// ϕ̂a then ϕ̂k at T (None if the run diverged).
    pub estimates_t: Option<[f64; 5]>,
    /// Per window of the spec: the RMSE of e1, e2 (None if the run diverged).
    pub window_rmse: Vec<Option<[f64; 2]>>,
    /// Why the run stopped early (for stderr).
    pub message: Option<String>,
    pub wall_s: f64,
}

/// Samples of the time series (with `--series`): t, θ, x, e, u, ϕ̂k, det Ĵ at record_dt.
pub const SERIES_HEADER: &str =
    "t,theta1,theta2,x1,x2,e1,e2,u1,u2,phi_k_hat1,phi_k_hat2,phi_k_hat3,det_J_hat";

/// det Ĵ(θ, ϕ̂k) of the paper's arm, src/robot.rs: det J = ϕk1 (ϕk2 s2 + ϕk3 c2).
fn det_j_hat(theta2: f64, phi_k: &[f64]) -> f64 {
    phi_k[0] * (phi_k[1] * theta2.sin() + phi_k[2] * theta2.cos())
}

struct Accumulator {
    sum_sq: [f64; 2],
    samples: usize,
    max_abs_u: f64,
    min_abs_det: f64,
    err_t: Option<f64>,
    max_abs_u_sampled: f64,
    min_abs_det_sampled: f64,
    estimates_t: Option<[f64; 5]>,
    /// Per window: sum of e1², e2² and the sample count.
    windows: Vec<([f64; 2], usize)>,
}

impl Accumulator {
    fn det(&mut self, theta2: f64, phi_k: &[f64]) -> f64 {
        let d = det_j_hat(theta2, phi_k);
        self.min_abs_det = self.min_abs_det.min(d.abs());
        d
    }
}

/// The values exchanged in a run (for `--bench`): the plant outputs the controller got
/// at each step, k = 0..n, and the u the plant got, k = 0..n-1.
#[derive(Default)]
pub struct Trace {
    pub y: Vec<[f64; 8]>,
    pub u: Vec<[f64; 2]>,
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

/// Runs `run` from t = 0 to T. `series`, if given, receives the samples as CSV rows;
/// `trace`, if given, the exchanged values.
pub fn simulate(
    spec: &Spec,
    run: &Run,
    controller_fmu: &LoadedFmu,
    plant_fmu: &LoadedFmu,
    ports: &Ports,
    mut series: Option<&mut String>,
    mut trace: Option<&mut Trace>,
) -> Outcome {
    let wall = Instant::now();
    let mut acc = Accumulator {
        sum_sq: [0.0; 2],
        samples: 0,
        max_abs_u: 0.0,
        min_abs_det: f64::INFINITY,
        err_t: None,
        max_abs_u_sampled: 0.0,
        min_abs_det_sampled: f64::INFINITY,
        estimates_t: None,
        windows: vec![([0.0; 2], 0); spec.windows.len()],
    };
    let result = (|| -> Result<(), Refused> {
        let (mut controller, mut plant) = instantiate(run, controller_fmu, plant_fmu)?;
        let (h, n, every) = (run.h, run.steps, run.record_every);
        let mut y = [0.0; 8];
        // u then ϕ̂k, as read after a controller step.
        let mut out = [0.0; 5];
        let mut u_prev = [0.0; 2];
        let mut e = [0.0; 2];
        controller.enter_initialization()?;
        plant.enter_initialization()?;
        match spec.coupling {
            Coupling::GaussSeidel => {
                plant.exit_initialization()?;
                plant.get_real(&ports.plant_outputs, &mut y)?;
                controller.set_real(&ports.controller_inputs, &y)?;
                controller.exit_initialization()?;
            }
            Coupling::Jacobi => {
                for _ in 0..2 {
                    plant.get_real(&ports.plant_outputs, &mut y)?;
                    controller.get_real(&ports.controller_step_outputs, &mut out)?;
                    controller.set_real(&ports.controller_inputs, &y)?;
                    plant.set_real(&ports.plant_u, &out[..2])?;
                }
                controller.exit_initialization()?;
                plant.exit_initialization()?;
                plant.get_real(&ports.plant_outputs, &mut y)?;
            }
        }
        controller.get_real(&ports.controller_step_outputs, &mut out)?;
        u_prev.copy_from_slice(&out[..2]);
        let mut det = acc.det(y[1], &out[2..]);
        for k in 0..=n {
            let t = k as f64 * h;
            let phi_k = [out[2], out[3], out[4]];
            controller.set_real(&ports.controller_inputs, &y)?;
            if let Some(tr) = trace.as_deref_mut() {
                tr.y.push(y);
            }
            if spec.coupling == Coupling::Jacobi && k < n {
                plant.set_real(&ports.plant_u, &u_prev)?;
            }
            if k == n {
                let mut phi_a = [0.0; 2];
                controller.get_real(&ports.controller_phi_a, &mut phi_a)?;
                acc.estimates_t = Some([phi_a[0], phi_a[1], phi_k[0], phi_k[1], phi_k[2]]);
            }
            controller.do_step(t, h)?;
            controller.get_real(&ports.controller_step_outputs, &mut out)?;
            acc.max_abs_u = acc.max_abs_u.max(out[0].abs()).max(out[1].abs());
            let sample = k % every == 0;
            if sample || k == n {
                controller.get_real(&ports.controller_e, &mut e)?;
            }
            if sample {
                acc.sum_sq[0] += e[0] * e[0];
                acc.sum_sq[1] += e[1] * e[1];
                acc.samples += 1;
                acc.max_abs_u_sampled = acc.max_abs_u_sampled.max(out[0].abs()).max(out[1].abs());
                acc.min_abs_det_sampled = acc.min_abs_det_sampled.min(det.abs());
                for (w, (sum, count)) in spec.windows.iter().zip(acc.windows.iter_mut()) {
                    if t >= w.0 - 1e-9 && t <= w.1 + 1e-9 {
                        sum[0] += e[0] * e[0];
                        sum[1] += e[1] * e[1];
                        *count += 1;
                    }
                }
                if let Some(s) = series.as_deref_mut() {
                    let _ = writeln!(
                        s,
                        "{t},{},{},{},{},{},{},{},{},{},{},{},{det}",
                        y[0],
                        y[1],
                        y[4],
                        y[5],
                        e[0],
                        e[1],
                        out[0],
                        out[1],
                        phi_k[0],
                        phi_k[1],
                        phi_k[2]
                    );
                }
            }
            if k == n {
                acc.err_t = Some(e[0].hypot(e[1]));
                break;
            }
            if spec.coupling == Coupling::GaussSeidel {
                plant.set_real(&ports.plant_u, &out[..2])?;
            }
            if let Some(tr) = trace.as_deref_mut() {
                tr.u.push(match spec.coupling {
                    Coupling::GaussSeidel => [out[0], out[1]],
                    Coupling::Jacobi => u_prev,
                });
            }
            plant.do_step(t, h)?;
            plant.get_real(&ports.plant_outputs, &mut y)?;
            u_prev.copy_from_slice(&out[..2]);
            det = acc.det(y[1], &out[2..]);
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
    let rmse = acc.sum_sq.map(|s| (s / acc.samples as f64).sqrt());
    let reached_t = diverged_at.is_none();
    let window_rmse = acc
        .windows
        .iter()
        .map(|(sum, count)| reached_t.then(|| sum.map(|s| (s / *count as f64).sqrt())))
        .collect();
    Outcome {
        rmse,
        err_t: if diverged_at.is_none() {
            acc.err_t
        } else {
            None
        },
        max_abs_u: acc.max_abs_u,
        min_abs_det_j_hat: acc.min_abs_det,
        diverged_at,
        max_abs_u_sampled: acc.max_abs_u_sampled,
        min_abs_det_j_hat_sampled: acc.min_abs_det_sampled,
        estimates_t: if reached_t { acc.estimates_t } else { None },
        window_rmse,
        message,
        wall_s: wall.elapsed().as_secs_f64(),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// The CSV header: `run`, the key columns, the metrics.
pub fn header(spec: &Spec) -> String {
    let mut cols = vec!["run".to_string()];
    cols.extend(spec.key_names.iter().cloned());
    cols.extend(METRICS.iter().map(|s| s.to_string()));
    cols.extend(STUDY_METRICS.iter().map(|s| s.to_string()));
    for (a, b) in &spec.windows {
        cols.push(format!("rmse_x1_{a}_{b}"));
        cols.push(format!("rmse_x2_{a}_{b}"));
    }
    cols.join(",")
}

/// One CSV row. Numbers in Rust's shortest round-trip form, so a row is bit-exact.
pub fn row(run: &Run, o: &Outcome) -> String {
    let mut cols = vec![run.id.to_string()];
    cols.extend(run.key_values.iter().cloned());
    cols.push(o.rmse[0].to_string());
    cols.push(o.rmse[1].to_string());
    cols.push(opt(o.err_t));
    cols.push(o.max_abs_u.to_string());
    cols.push(o.min_abs_det_j_hat.to_string());
    cols.push(opt(o.diverged_at));
    cols.push(format!("{:.6}", o.wall_s));
    cols.push(o.max_abs_u_sampled.to_string());
    cols.push(o.min_abs_det_j_hat_sampled.to_string());
    match o.estimates_t {
        Some(v) => cols.extend(v.iter().map(f64::to_string)),
        None => cols.extend(std::iter::repeat_n(String::new(), 5)),
    }
    for w in &o.window_rmse {
        match w {
            Some([a, b]) => {
                cols.push(a.to_string());
                cols.push(b.to_string());
            }
            None => cols.extend([String::new(), String::new()]),
        }
    }
    cols.join(",")
}
