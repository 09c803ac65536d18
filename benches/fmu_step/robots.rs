//! Issue 12: one communication step of the controllers generated from the robots in
//! robots/ (target/fmu/<Name>Controller.fmu, built by scripts/build-fmus), in the same run
//! as the NullController floor: set θ, θ̇, x, ẋ (4n values), fmi2DoStep, get u (n values).
//!
//! Their inputs are a closed-loop run of the same law in pure Rust (crate::chain::law with
//! the FMU's default parameters, the nominal arm as the plant by RK4 of the chain's forward
//! dynamics, STEPS steps of H), so every step sees the states of a real run. A robot whose
//! FMU has not been built is skipped with a message.

use std::path::Path;

use adaptive_jacobian_fmu::chain::dynamics::forward_dynamics;
use adaptive_jacobian_fmu::chain::kinematics::{forward_kinematics, jacobian, task_position};
use adaptive_jacobian_fmu::chain::law::{
    advance_estimates, default_circle, dynamic_structure, home_configuration, GainRule,
    RobotEstimates, RobotGains, RobotLaw, RobotMeasurement, RobotRobustness,
};
use adaptive_jacobian_fmu::chain::urdf::chain_from_file;
use adaptive_jacobian_fmu::chain::{Chain, ChainData, Task};
use adaptive_jacobian_fmu::control::Law;
use nalgebra::SVector;

use crate::fmu::{repo, Fmu, Parameters, Replay, H, STEPS};

/// The robots benchmarked: FMU name, URDF, tip, task, n.
pub const ROBOTS: [(&str, &str, &str, Task, usize); 3] = [
    ("Planar2R", "planar_2r_paper.urdf", "tool", Task::Xy, 2),
    ("Puma3", "puma560_3dof.urdf", "wrist", Task::Xyz, 3),
    ("Scara3", "scara_3dof.urdf", "tool", Task::Xyz, 3),
];

/// θ, θ̇, x, ẋ (NI = 4N values) of a closed-loop run of the law with its defaults.
pub fn record<const N: usize, const NI: usize>(
    urdf: &str,
    tip: &str,
    task: Task,
) -> Vec<[f64; NI]> {
    assert_eq!(NI, 4 * N);
    let chain: Chain<N> =
        chain_from_file(&repo().join("robots").join(urdf), tip, task).expect("robot");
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
    let mut theta = home_configuration(&chain);
    let mut theta_dot = SVector::<f64, N>::zeros();
    let mut data = ChainData::<N>::default();
    let mut out = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        forward_kinematics(&chain, &mut data, &theta);
        let meas = RobotMeasurement {
            theta,
            theta_dot,
            x: task_position(&data),
            x_dot: jacobian(&data) * theta_dot,
        };
        let mut y = [0.0; NI];
        for i in 0..N {
            y[i] = meas.theta[i];
            y[N + i] = meas.theta_dot[i];
            y[2 * N + i] = meas.x[i];
            y[3 * N + i] = meas.x_dot[i];
        }
        out.push(y);
        let r = law.evaluate(
            Law::Proposed,
            &gains,
            &robust,
            &est,
            &meas,
            &circle.sample(k as f64 * H),
            1e-6,
        );
        advance_estimates(&mut est, &r.rates, H, &robust);
        // One explicit-Euler step is enough for realistic inputs; accuracy is not the point.
        let qdd = forward_dynamics(&chain, &data, &theta_dot, &r.u).expect("M > 0");
        theta += H * theta_dot;
        theta_dot += H * qdd;
    }
    out
}

/// The names of the inputs and outputs of a robot controller with n joints.
pub fn names<const N: usize, const NI: usize>() -> ([String; NI], [String; N]) {
    let inputs = std::array::from_fn(|j| {
        let (group, i) = (j / N, j % N + 1);
        format!("{}[{i}]", ["theta", "theta_dot", "x", "x_dot"][group])
    });
    (inputs, std::array::from_fn(|i| format!("u[{}]", i + 1)))
}

/// The replay of a robot controller FMU on recorded inputs (no check of the outputs).
pub fn replay<'a, const N: usize, const NI: usize>(
    fmu: &'a Fmu,
    inputs: Vec<[f64; NI]>,
) -> Replay<'a, NI, N> {
    let (i, o) = names::<N, NI>();
    Replay {
        fmu,
        parameters: Parameters::default(),
        inputs_vr: std::array::from_fn(|k| fmu.vr(&i[k])),
        outputs_vr: std::array::from_fn(|k| fmu.vr(&o[k])),
        inputs,
        expected: None,
        instance: None,
        k: 0,
    }
}

/// The FMU of robot `name`, if built.
pub fn load(dir: &Path, name: &str) -> Option<Fmu> {
    let path = dir.join(format!("{name}Controller.fmu"));
    if path.is_file() {
        Some(Fmu::load(&path))
    } else {
        eprintln!(
            "robot controller benchmark {name} skipped: {} not built (scripts/build-fmus)",
            path.display()
        );
        None
    }
}
