//! Issue 9: the cost of the controller's online step-size check (src/online_step.rs)
//! against the law it checks, side by side in one run.
//!
//!     cargo bench --bench online_step
//!
//! Both benchmarks replay the same 2000 samples of the paper's case 1 (law (22), the
//! arm's state on the desired circle with a perturbed kinematic estimate and a nonzero
//! ϕ̂d, so that every term of the linearisation is active):
//! - `law`: `control::evaluate_robust` (what the controller's fmi2DoStep computes);
//! - `law+check`: the same, then `online_step::feedback_parts`, `plant_factor` and
//!   `bound` (what the online check adds to the step).
//!
//! The ratio of the two medians is the check's relative cost on the math core; the
//! FMU-level step (BENCHMARKS.md) adds the FMI layer on top of both.

use std::hint::black_box;
use std::time::Duration;

use adaptive_jacobian_fmu::control::{evaluate_robust, Estimates, Gains, Law, Measurement};
use adaptive_jacobian_fmu::online_step::{bound, feedback_parts, plant_factor};
use adaptive_jacobian_fmu::robot::{forward_kinematics, jacobian, PAPER_PHI_D, PAPER_PHI_K};
use adaptive_jacobian_fmu::robust::{NominalPlant, Robustness};
use adaptive_jacobian_fmu::trajectory::{Circle, DesiredState};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Vector2, Vector3, Vector4};

const SAMPLES: usize = 2000;

fn samples() -> Vec<(Measurement, DesiredState)> {
    let circle = Circle {
        center: Vector2::new(0.33, 0.41),
        radius: 0.1,
        rate: 3.0,
        phase: 0.54,
    };
    let phi_k = Vector3::from(PAPER_PHI_K);
    (0..SAMPLES)
        .map(|n| {
            let t = n as f64 * 1e-3;
            let theta = Vector2::new(1.2 + 0.3 * (2.0 * t).sin(), 0.9 + 0.4 * (3.0 * t).cos());
            let theta_dot = Vector2::new(0.6 * (2.0 * t).cos(), -1.2 * (3.0 * t).sin());
            let meas = Measurement {
                theta,
                theta_dot,
                x: forward_kinematics(&theta, &phi_k),
                x_dot: jacobian(&theta, &phi_k) * theta_dot,
            };
            (meas, circle.sample(t))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let data = samples();
    let gains = Gains::paper_case_1();
    let robust = Robustness::off();
    let est = Estimates {
        phi_k: Vector3::new(0.28, 0.3, 0.05),
        phi_d: Vector4::from(PAPER_PHI_D) * 0.3,
        phi_a: Vector2::new(-19.0, -16.0),
    };
    let nominal = NominalPlant {
        kt: Vector2::new(1.2, 1.0),
        phi_d: Vector4::from(PAPER_PHI_D),
        phi_k: Vector3::from(PAPER_PHI_K),
    };
    let mut group = c.benchmark_group("online_step");
    group
        .sample_size(60)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("law", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (meas, desired) in &data {
                let out = evaluate_robust(
                    Law::Proposed,
                    &gains,
                    &robust,
                    &est,
                    black_box(meas),
                    desired,
                    1e-6,
                );
                acc += out.u[0];
            }
            acc
        })
    });
    group.bench_function("law+check", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (meas, desired) in &data {
                let out = evaluate_robust(
                    Law::Proposed,
                    &gains,
                    &robust,
                    &est,
                    black_box(meas),
                    desired,
                    1e-6,
                );
                let parts = feedback_parts(
                    Law::Proposed,
                    &gains,
                    &robust,
                    &est,
                    &out,
                    Some(&nominal.phi_k),
                );
                let plant = plant_factor(&out.kinematics, &nominal, &gains.k);
                acc += out.u[0] + bound(&parts, &plant);
            }
            acc
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
