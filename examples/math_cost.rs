//! What the pure-Rust math costs per communication step (issue 11), measured side by side:
//!
//!     cargo run --release --example math_cost -- [--rounds R]
//!
//! One controller step of the proposed law evaluates three sin/cos pairs (the joint angles
//! θ1, θ2 and the circle's phase, src/robot.rs and src/trajectory.rs); the damped inverse
//! adds two atan2, two hypot and two more sin/cos (only near a singular Ĵ), and the
//! filtered-velocity option one exp. This program times those calls on the arguments of
//! the case-1 run (θ from the paper's start, the circle's phase 0.54 + 3 t), once through
//! `adaptive_jacobian_fmu::math` (libm, what the FMUs use) and once through the platform's
//! C library (std's f64 methods), interleaved in R rounds (default 200) of 20,000 steps,
//! and prints the median ns per step of each and their difference.

use std::hint::black_box;
use std::time::Instant;

use adaptive_jacobian_fmu::math;

const STEPS: usize = 20_000;

/// The calls of one step on that step's arguments.
type StepCalls = fn(&[f64; 3]) -> f64;

fn arguments() -> Vec<[f64; 3]> {
    (0..STEPS)
        .map(|k| {
            let t = k as f64 * 1e-4;
            // Joint angles sweeping like the case-1 run, and the circle's phase.
            [
                std::f64::consts::FRAC_PI_2 - 0.6 * (t * 2.0).min(1.0),
                std::f64::consts::FRAC_PI_6 + 1.1 * (t * 2.0).min(1.0) + 0.1 * (3.0 * t).sin(),
                0.54 + 3.0 * t,
            ]
        })
        .collect()
}

fn libm_step(a: &[f64; 3]) -> f64 {
    let (s1, c1) = math::sin_cos(a[0]);
    let (s2, c2) = math::sin_cos(a[1]);
    let (s3, c3) = math::sin_cos(a[2]);
    s1 + c1 + s2 + c2 + s3 + c3
}

fn std_step(a: &[f64; 3]) -> f64 {
    let (s1, c1) = a[0].sin_cos();
    let (s2, c2) = a[1].sin_cos();
    let (s3, c3) = a[2].sin_cos();
    s1 + c1 + s2 + c2 + s3 + c3
}

fn libm_rare(a: &[f64; 3]) -> f64 {
    let p = math::atan2(a[0], a[1]) + math::atan2(a[1], a[2]);
    let q = math::hypot(a[0], a[1]) + math::hypot(a[1], a[2]);
    let (s, c) = math::sin_cos(p);
    let (s2, c2) = math::sin_cos(q);
    s + c + s2 + c2 + math::exp(-a[0])
}

fn std_rare(a: &[f64; 3]) -> f64 {
    let p = a[0].atan2(a[1]) + a[1].atan2(a[2]);
    let q = a[0].hypot(a[1]) + a[1].hypot(a[2]);
    let (s, c) = p.sin_cos();
    let (s2, c2) = q.sin_cos();
    s + c + s2 + c2 + (-a[0]).exp()
}

fn time(args: &[[f64; 3]], f: StepCalls) -> f64 {
    let start = Instant::now();
    let mut acc = 0.0;
    for a in args {
        acc += f(black_box(a));
    }
    black_box(acc);
    start.elapsed().as_nanos() as f64 / args.len() as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut rounds = 200;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rounds" => rounds = args.next().and_then(|v| v.parse().ok()).expect("a number"),
            _ => panic!("unknown argument {a}"),
        }
    }
    let inputs = arguments();
    let kinds: [(&str, StepCalls); 4] = [
        ("libm, 3 sin_cos (every step)", libm_step),
        ("std, 3 sin_cos (every step)", std_step),
        ("libm, damped inverse + filter extras", libm_rare),
        ("std, damped inverse + filter extras", std_rare),
    ];
    let mut samples = vec![Vec::new(); kinds.len()];
    for _ in 0..rounds {
        for (i, (_, f)) in kinds.iter().enumerate() {
            samples[i].push(time(&inputs, *f));
        }
    }
    let medians: Vec<f64> = samples.iter_mut().map(|s| median(s)).collect();
    for ((name, _), m) in kinds.iter().zip(&medians) {
        println!("{name:<40} {m:7.2} ns/step");
    }
    println!(
        "libm - std per step: {:+.2} ns (every step), {:+.2} ns (extras)",
        medians[0] - medians[1],
        medians[2] - medians[3]
    );
}
