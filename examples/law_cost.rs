//! What one evaluation of the general law costs (issue 12), pure Rust, no FMI, measured
//! side by side with the paper's closed-form law on the same machine:
//!
//!     cargo run --release --example law_cost -- [--rounds R]
//!
//! Interleaves R rounds (default 100) of 20,000 evaluations each of
//! `control::evaluate_robust` (the paper's 2-DOF closed forms), `chain::law` on the
//! paper's arm (N = 2), the PUMA 560's first three joints and the SCARA (N = 3), on states
//! along a circle, and prints the median ns per evaluation of each and its ratio to the
//! closed forms, by the wall clock and by the thread's CPU time (which does not count the
//! time the thread waits on a loaded machine). The FMU step (inputs, law, Euler step, outputs) is timed by
//! `cargo bench --bench fmu_step` against the no-math floor.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use adaptive_jacobian_fmu::chain::kinematics::{forward_kinematics, jacobian, task_position};
use adaptive_jacobian_fmu::chain::law::{
    default_circle, dynamic_structure, home_configuration, GainRule, RobotEstimates, RobotGains,
    RobotLaw, RobotMeasurement, RobotRobustness,
};
use adaptive_jacobian_fmu::chain::urdf::chain_from_file;
use adaptive_jacobian_fmu::chain::{Chain, ChainData, Task};
use adaptive_jacobian_fmu::control::{self, Estimates, Gains, Law, Measurement};
use adaptive_jacobian_fmu::robot::{self, ArmGeometry};
use adaptive_jacobian_fmu::robust::Robustness;
use adaptive_jacobian_fmu::trajectory::Circle;
use nalgebra::{SVector, Vector2};

const STEPS: usize = 20_000;

#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// CPU time of this thread, s (Linux CLOCK_THREAD_CPUTIME_ID): unlike the wall clock it
/// does not count the time the thread waits while others run on a shared machine.
fn thread_cpu_time() -> f64 {
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: a valid clock id and a live timespec.
    let rc = unsafe { clock_gettime(3, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

type Step = Box<dyn FnMut(usize) -> f64>;

fn general<const N: usize>(file: &str, tip: &str, task: Task) -> Step {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(file);
    let chain: Chain<N> = chain_from_file(&path, tip, task).expect("robot");
    let law = RobotLaw::new(&chain);
    let circle = default_circle(&chain);
    let structure = dynamic_structure(&chain, 24);
    let gains = RobotGains::for_chain(
        &chain,
        &structure,
        &GainRule::DEFAULT,
        circle.radius * circle.rate,
    );
    let robust = RobotRobustness::off();
    let mut est = RobotEstimates::nominal(&chain);
    est.phi_k *= 0.9;
    let home = home_configuration(&chain);
    let states: Vec<RobotMeasurement<N>> = (0..STEPS)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let theta =
                home + SVector::<f64, N>::from_fn(|i, _| 0.2 * (t * (1.0 + i as f64)).sin());
            let theta_dot = SVector::<f64, N>::from_fn(|i, _| 0.2 * (t * (1.0 + i as f64)).cos());
            let mut d = ChainData::default();
            forward_kinematics(&chain, &mut d, &theta);
            RobotMeasurement {
                theta,
                theta_dot,
                x: task_position(&d),
                x_dot: jacobian(&d) * theta_dot,
            }
        })
        .collect();
    Box::new(move |k| {
        let out = law.evaluate(
            Law::Proposed,
            &gains,
            &robust,
            &est,
            black_box(&states[k]),
            &circle.sample(k as f64 * 1e-4),
            1e-6,
        );
        out.u[0]
    })
}

fn paper_closed_forms() -> Step {
    let gains = Gains::paper_case_1();
    let est = Estimates::paper_initial();
    let phi_k = ArmGeometry::paper().phi_k();
    let circle = Circle::paper();
    let states: Vec<Measurement> = (0..STEPS)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let theta = Vector2::new(1.2 + 0.2 * t.sin(), 0.9 + 0.2 * (2.0 * t).sin());
            let theta_dot = Vector2::new(0.2 * t.cos(), 0.4 * (2.0 * t).cos());
            Measurement {
                theta,
                theta_dot,
                x: robot::forward_kinematics(&theta, &phi_k),
                x_dot: robot::jacobian(&theta, &phi_k) * theta_dot,
            }
        })
        .collect();
    Box::new(move |k| {
        control::evaluate_robust(
            Law::Proposed,
            &gains,
            &Robustness::off(),
            &est,
            black_box(&states[k]),
            &circle.sample(k as f64 * 1e-4),
            1e-6,
        )
        .u[0]
    })
}

fn main() {
    let mut rounds = 100usize;
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--rounds") {
        rounds = args[i + 1].parse().expect("--rounds R");
    }
    let mut steps: Vec<(&str, Step)> = vec![
        (
            "control::evaluate_robust (paper closed forms)",
            paper_closed_forms(),
        ),
        (
            "chain::law, paper's 2R (N = 2)",
            general::<2>("planar_2r_paper.urdf", "tool", Task::Xy),
        ),
        (
            "chain::law, PUMA 560 3 joints (N = 3)",
            general::<3>("puma560_3dof.urdf", "wrist", Task::Xyz),
        ),
        (
            "chain::law, SCARA (N = 3)",
            general::<3>("scara_3dof.urdf", "tool", Task::Xyz),
        ),
    ];
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); steps.len()];
    let mut cpu: Vec<Vec<f64>> = vec![Vec::new(); steps.len()];
    let mut sink = 0.0;
    for _ in 0..rounds {
        for (i, (_, step)) in steps.iter_mut().enumerate() {
            let start = Instant::now();
            let start_cpu = thread_cpu_time();
            for k in 0..STEPS {
                sink += step(k);
            }
            cpu[i].push((thread_cpu_time() - start_cpu) * 1e9 / STEPS as f64);
            times[i].push(start.elapsed().as_secs_f64() * 1e9 / STEPS as f64);
        }
    }
    black_box(sink);
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let base = median(&mut times[0].clone());
    let base_cpu = median(&mut cpu[0].clone());
    println!(
        "median ns per evaluation over {rounds} interleaved rounds of {STEPS} (wall clock | \
         thread CPU time):"
    );
    for (i, (name, _)) in steps.iter().enumerate() {
        let m = median(&mut times[i]);
        let c = median(&mut cpu[i]);
        println!(
            "  {name:<48} {m:8.1} ns {:6.2} x | {c:8.1} ns {:6.2} x the closed forms",
            m / base,
            c / base_cpu
        );
    }
}
