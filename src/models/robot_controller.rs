//! `<Name>Controller`: the adaptive inverse-Jacobian controller of `crate::chain::law` for
//! the robot whose description is in the FMU's `resources/` (robot.json + robot.urdf,
//! [`RobotResources`]). The interface is the paper controller's (src/models/controller.rs),
//! sized by the robot: n = m joints and task coordinates, P active kinematic parameters,
//! and the active dynamic parameters grouped by unit (mass, first moment, inertia, and the
//! viscous friction of the joints whose URDF declares a damping).
//! Each `fmi2DoStep(t, h)` samples the inputs, sets u from them with the estimates at t,
//! then advances the estimates to t + h by explicit Euler (control-law.md,
//! "Discretisation").
//!
//! One binary per N (the cdylib crates export [`RobotController2`], [`RobotController3`]);
//! the number of ϕk and ϕd entries is the robot's, read at `fmi2Instantiate`: the step path
//! keeps the full fixed-size offset (3 x N) and dynamic (11 x N) matrices and copies the
//! active entries from and to the store through index lists built once (docs/robot-controller.md).

use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{SVector, Vector1};
use serde::{Deserialize, Serialize};

use super::controller::{Reference, VelocitySource};
use super::robot_resources::RobotResources;
use crate::chain::defaults::{self, DEFAULT_BLEND_TIME};
use crate::chain::kinematics::{forward_kinematics, task_position};
use crate::chain::law::{
    advance_estimates, dynamic_structure, home_configuration, nominal_dynamic_parameters,
    sigma_min, with_offsets, DynamicParameters, Offsets, RobotEstimates, RobotGains, RobotLaw,
    RobotMeasurement, RobotOutput, RobotRobustness, TaskCircle, TaskDesired, TaskSmoothStart,
    FRICTION_ROW,
};
use crate::chain::{Chain, ChainData, JointKind, INERTIAL_PARAMETER_NAMES};
use crate::control::{Law, DEFAULT_SINGULARITY_THRESHOLD};
use crate::fmi2::model::{Category, DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::{Choice, EnumerationItem, OptionEnum, Reals, TableBuilder};
use crate::robust;

/// The controller for a robot of N moving joints.
pub type RobotController2 = RobotController<2>;
/// The controller for a robot of 3 moving joints (task xyz).
pub type RobotController3 = RobotController<3>;

/// The default communication step: the default gains (κ = 10 1/s) keep h λ ≈ 0.01.
pub const DEFAULT_STEP: f64 = 1e-3;
/// The default experiment's stop time (s).
pub const DEFAULT_STOP_TIME: f64 = 60.0;
/// With `circle_center_source = start`, the most communication steps the start of the
/// reference waits for a measurement consistent with the kinematics (`start_consistent`)
/// before it is latched anyway, with a warning. One is what fmpy's `simulate_ssp` needs
/// (its connectors start at 0, so the first step sees θ = 0, x = 0); the margin covers a
/// master that delays its inputs by a few steps, at a cost of at most 10 steps of u = 0.
pub const START_HOLD_MAX_STEPS: u32 = 10;

/// Where the built-in circle's centre comes from (option `circle_center_source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CircleCenterSource {
    /// The task position x measured at the first step: the arm starts at the centre.
    Start,
    /// The parameter `circle_center`.
    Parameter,
}

impl OptionEnum for CircleCenterSource {
    const TYPE_NAME: &'static str = "CircleCenterSource";
    const VARIANTS: &'static [Self] = &[CircleCenterSource::Start, CircleCenterSource::Parameter];
    const ITEMS: &'static [EnumerationItem] = &[
        EnumerationItem {
            name: "start",
            description: "The measured task position x at the first step",
        },
        EnumerationItem {
            name: "parameter",
            description: "The parameter circle_center",
        },
    ];
}

/// Whether the init-time step-size check runs (option `step_check`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RobotStepCheck {
    Off,
    Initial,
}

impl OptionEnum for RobotStepCheck {
    const TYPE_NAME: &'static str = "RobotStepCheck";
    const VARIANTS: &'static [Self] = &[RobotStepCheck::Off, RobotStepCheck::Initial];
    const ITEMS: &'static [EnumerationItem] = &[
        EnumerationItem {
            name: "off",
            description: "No step-size check",
        },
        EnumerationItem {
            name: "initial",
            description: "At exit-init and whenever the communication step changes, from the gains, the initial estimates, the nominal arm and step_check_KT",
        },
    ];
}

/// The three kinds of inertial parameter, each one FMI array (one unit per array).
const KINDS: [(&str, &str, &str, &str); 3] = [
    ("mass", "kg", "kg.s2/(m2.rad2)", "masses m"),
    ("first_moment", "kg.m", "kg.s2/rad2", "first moments m c"),
    (
        "inertia",
        "kg.m2",
        "kg.m2.s2/rad2",
        "inertias about the body frame's origin",
    ),
];

/// The kind of the friction entries (row [`FRICTION_ROW`] of ϕ̂d): its arrays carry each
/// entry's unit (N.m.s/rad, N.s/m), so they are declared by [`declare_damping`].
const DAMPING: usize = 3;
/// The FMI names of the four kinds: `phi_d_hat_<kind>`, `Gamma_d_<kind>`,
/// `phi_d_hat0_<kind>`.
const KIND_NAMES: [&str; 4] = ["mass", "first_moment", "inertia", "damping"];
/// Units of a friction coefficient d (revolute, prismatic) and of its gain in (25),
/// dd̂/dt = -Γ θ̇r s.
const DAMPING_UNITS: JointUnits = ("N.m.s/rad", "N.s/m");
const DAMPING_GAIN_UNITS: JointUnits = ("N.m.s2/rad3", "N.s2/m3");

fn kind_of(param: usize) -> usize {
    match param {
        0 => 0,
        1..=3 => 1,
        FRICTION_ROW => DAMPING,
        _ => 2,
    }
}

/// The typed handles of the variables.
#[derive(Clone, Debug)]
struct Vars {
    theta: Reals,
    theta_dot: Reals,
    x: Reals,
    x_dot: Reals,
    xd: Reals,
    xd_dot: Reals,
    xd_ddot: Reals,
    u: Reals,
    e: Reals,
    s: Reals,
    phi_k_hat: Reals,
    /// Per kind (mass, first moment, inertia, damping); `None` when the robot has no active
    /// entry.
    phi_d_hat: [Option<Reals>; 4],
    phi_a_hat: Reals,
    sigma_min_j_hat: Reals,
    alpha: Reals,
    phi: Reals,
    kr: Reals,
    k: Reals,
    kv: Reals,
    kp: Reals,
    gamma_k: Reals,
    gamma_d: [Option<Reals>; 4],
    gamma_a: Reals,
    phi_k_hat0: Reals,
    phi_d_hat0: [Option<Reals>; 4],
    phi_a_hat0: Reals,
    gravity: Reals,
    circle_center: Reals,
    circle_radius: Reals,
    circle_rate: Reals,
    circle_phase: Reals,
    circle_axis_a: Reals,
    circle_axis_b: Reals,
    velocity_filter_time_constant: Reals,
    singularity_threshold: Reals,
    u_max: Reals,
    phi_k_min: Reals,
    phi_k_max: Reals,
    blend_time: Reals,
    step_check_kt: Reals,
    step_bound: Reals,
    det_j_hat_min: Reals,
    kinematic_normalisation: Reals,
    law: Choice<Law>,
    reference: Choice<Reference>,
    velocity_source: Choice<VelocitySource>,
    circle_center_source: Choice<CircleCenterSource>,
    step_check: Choice<RobotStepCheck>,
}

/// What is built once from the robot description and shared by every copy of the model
/// (FMU states included): the interface, the law, the index lists.
#[derive(Clone, Debug)]
struct Robot<const N: usize> {
    info: Arc<ModelInfo>,
    vars: Vars,
    law: RobotLaw<N>,
    /// (component, column of d̂) of each ϕk entry, in the order of `phi_k_hat`.
    k_index: Vec<(usize, usize)>,
    /// (parameter, body) of each active ϕd entry, per kind, in the order of the arrays.
    d_index: [Vec<(usize, usize)>; 4],
    /// The description's dynamic parameters (the inactive entries of ϕ̂d keep them).
    nominal_phi_d: DynamicParameters<N>,
}

fn list(names: &[String]) -> String {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| format!("[{}] {n}", i + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Units of a joint-space quantity per joint kind (revolute, prismatic), as the plant's.
type JointUnits = (&'static str, &'static str);

#[derive(Clone, Copy)]
enum Causal {
    Input,
    Output,
    StateOutput,
    Parameter,
}

/// Declares a joint-space array `name[1..N]`: one array when every joint has the same kind,
/// else one scalar `name[i]` per joint (consecutive value references, the same FMI names)
/// so that each element carries its joint's unit (the plant's convention).
fn joint_reals<const N: usize>(
    t: &mut TableBuilder,
    chain: &Chain<N>,
    causal: Causal,
    name: &str,
    units: JointUnits,
    start: &[f64],
    description: String,
) -> Reals {
    let unit = |i: usize| match chain.joints[i].kind {
        JointKind::Revolute => units.0,
        JointKind::Prismatic => units.1,
    };
    let mut declare = |name: String, len: usize, unit, start: Vec<f64>, d: String| match causal {
        Causal::Input => t.input(name, len, unit, start, d),
        Causal::Output => t.output(name, len, unit, d),
        Causal::StateOutput => t.state_output(name, len, unit, d),
        Causal::Parameter => t.parameter(name, len, unit, start, d),
    };
    if (0..N).all(|i| unit(i) == unit(0)) {
        return declare(name.into(), N, unit(0), start.to_vec(), description);
    }
    let first = declare(
        format!("{name}[1]"),
        1,
        unit(0),
        start.get(0..1).unwrap_or_default().to_vec(),
        format!("{description} (joint {})", chain.joints[0].name),
    );
    for i in 1..N {
        let value = start
            .get(i)
            .or(start.first())
            .map(|&v| vec![v])
            .unwrap_or_default();
        declare(
            format!("{name}[{}]", i + 1),
            1,
            unit(i),
            value,
            format!("{description} (joint {})", chain.joints[i].name),
        );
    }
    Reals {
        vr: first.vr,
        len: N,
    }
}

/// Declares the friction entries `name` of the joints `joints` (the damped ones, in
/// order): one array when they all have the same kind, else one scalar `name[i]` per entry
/// (consecutive value references, the same FMI names) with its joint's unit, as
/// [`joint_reals`] does for the joint-space arrays.
#[allow(clippy::too_many_arguments)]
fn declare_damping<const N: usize>(
    t: &mut TableBuilder,
    chain: &Chain<N>,
    joints: &[usize],
    causal: Causal,
    name: &str,
    units: JointUnits,
    start: &[f64],
    description: String,
) -> Reals {
    let unit = |b: usize| match chain.joints[b].kind {
        JointKind::Revolute => units.0,
        JointKind::Prismatic => units.1,
    };
    let mut declare = |name: String, len: usize, unit, start: Vec<f64>, d: String| match causal {
        Causal::Input => t.input(name, len, unit, start, d),
        Causal::Output => t.output(name, len, unit, d),
        Causal::StateOutput => t.state_output(name, len, unit, d),
        Causal::Parameter => t.parameter(name, len, unit, start, d),
    };
    if joints.iter().all(|&b| unit(b) == unit(joints[0])) {
        return declare(
            name.into(),
            joints.len(),
            unit(joints[0]),
            start.to_vec(),
            description,
        );
    }
    let mut first = None;
    for (i, &b) in joints.iter().enumerate() {
        let r = declare(
            format!("{name}[{}]", i + 1),
            1,
            unit(b),
            start.get(i..i + 1).unwrap_or_default().to_vec(),
            format!(
                "{description} (entry {}: joint {})",
                i + 1,
                chain.joints[b].name
            ),
        );
        first.get_or_insert(r);
    }
    Reals {
        vr: first.expect("at least one damped joint").vr,
        len: joints.len(),
    }
}

/// The interface and the law for a robot description.
fn build<const N: usize>(robot: &RobotResources) -> Result<Robot<N>, String> {
    let chain: Chain<N> = robot.chain::<N>()?;
    if robot.identifier.is_empty()
        || !robot
            .identifier
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_')
        || robot.identifier.starts_with(|c: char| c.is_ascii_digit())
    {
        return Err(format!(
            "robot.json: identifier {:?} must be a C identifier (letters, digits, _)",
            robot.identifier
        ));
    }
    let law = RobotLaw::new(&chain);
    let structure = dynamic_structure(&chain, 24);
    let uncertainty = robot.phi_k_uncertainty;
    let circle = defaults::default_circle(&chain, uncertainty);
    let gains = RobotGains::for_chain(
        &chain,
        &structure,
        &defaults::GAIN_RULE,
        circle.radius * circle.rate,
    );
    let nominal = RobotEstimates::nominal(&chain);
    let home = home_configuration(&chain);
    let mut data = ChainData::<N>::default();
    forward_kinematics(&chain, &mut data, &home);
    let x_home = task_position(&data);

    let k_index: Vec<(usize, usize)> = chain
        .kinematic_parameters
        .iter()
        .map(|p| (p.component, p.offset - 1))
        .collect();
    let k_names: Vec<String> = chain
        .kinematic_parameters
        .iter()
        .map(|p| p.name.clone())
        .collect();
    if k_index.is_empty() {
        return Err("the robot has no non-zero joint offset: nothing to adapt in phi_k".into());
    }
    let mut d_index: [Vec<(usize, usize)>; 4] = Default::default();
    let mut d_names: [Vec<String>; 4] = Default::default();
    for b in 0..N {
        for c in 0..10 {
            if law.dynamic[(c, b)] {
                d_index[kind_of(c)].push((c, b));
                d_names[kind_of(c)].push(format!(
                    "{}.{}",
                    chain.joints[b].child_link, INERTIAL_PARAMETER_NAMES[c]
                ));
            }
        }
    }
    for b in 0..N {
        if law.dynamic[(FRICTION_ROW, b)] {
            d_index[DAMPING].push((FRICTION_ROW, b));
            d_names[DAMPING].push(chain.joints[b].name.clone());
        }
    }
    let damped: Vec<usize> = d_index[DAMPING].iter().map(|&(_, b)| b).collect();
    let pick_k = |m: &Offsets<N>| -> Vec<f64> { k_index.iter().map(|&(r, c)| m[(r, c)]).collect() };
    let pick_d = |m: &DynamicParameters<N>, kind: usize| -> Vec<f64> {
        d_index[kind].iter().map(|&(r, c)| m[(r, c)]).collect()
    };
    let n = N;
    let m = N;
    let p = k_index.len();
    let axes = if m == 2 { "x, y" } else { "x, y, z" };
    let k_list = list(&k_names);

    let mut t = TableBuilder::new();
    let joint_names = chain
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let theta = joint_reals(
        &mut t,
        &chain,
        Causal::Input,
        "theta",
        ("rad", "m"),
        home.as_slice(),
        format!(
            "Joint positions theta of {joint_names} (start: the home configuration, where \
             the default circle is centred)"
        ),
    );
    let theta_dot = joint_reals(
        &mut t,
        &chain,
        Causal::Input,
        "theta_dot",
        ("rad/s", "m/s"),
        &[0.0],
        "Joint rates theta_dot".into(),
    );
    let x = t.input(
        "x",
        m,
        "m",
        x_home.as_slice().to_vec(),
        format!(
            "Measured task position x = ({axes}) of the origin of link {} in the frame of {} \
             (start: the nominal forward kinematics of the start theta)",
            chain.tip_link, chain.root_link
        ),
    );
    let x_dot = t.input(
        "x_dot",
        m,
        "m/s",
        vec![0.0],
        "Measured task velocity x_dot (used when velocity_source = measured)",
    );
    let xd = t.input(
        "xd",
        m,
        "m",
        vec![0.0],
        "Desired position xd (used when reference = external)",
    );
    let xd_dot = t.input(
        "xd_dot",
        m,
        "m/s",
        vec![0.0],
        "Desired velocity xd_dot (used when reference = external)",
    );
    let xd_ddot = t.input(
        "xd_ddot",
        m,
        "m/s2",
        vec![0.0],
        "Desired acceleration xd_ddot (used when reference = external)",
    );
    let u = t.output("u", n, "A", "Motor currents u, (22) / (41) / (42), computed from the inputs sampled at the start of the step");
    let e = t.output("e", m, "m", "Tracking error e = x - xd, (6)");
    let s = joint_reals(
        &mut t,
        &chain,
        Causal::Output,
        "s",
        ("rad/s", "m/s"),
        &[],
        "Sliding vector s = theta_dot - theta_dot_r, (9)".into(),
    );
    let phi_k_hat = t.state_output(
        "phi_k_hat",
        p,
        "m",
        format!("Kinematic parameter estimate, (24): the non-zero joint-origin offsets of the description (docs/chain.md), {k_list}"),
    );
    let mut phi_d_hat = [None; 4];
    for (kind, (name, unit, _, what)) in KINDS.iter().enumerate() {
        if !d_index[kind].is_empty() {
            phi_d_hat[kind] = Some(t.state_output(
                format!("phi_d_hat_{name}"),
                d_index[kind].len(),
                unit,
                format!(
                    "Dynamic parameter estimate, (25), the {what} of the bodies (Pinocchio's \
                     inertial parameters in the body frame), {}",
                    list(&d_names[kind])
                ),
            ));
        }
    }
    if !damped.is_empty() {
        phi_d_hat[DAMPING] = Some(declare_damping(
            &mut t,
            &chain,
            &damped,
            Causal::StateOutput,
            "phi_d_hat_damping",
            DAMPING_UNITS,
            &[],
            format!(
                "Dynamic parameter estimate, (25), the viscous friction coefficients d of the \
                 joints whose URDF declares <dynamics damping> (the term d theta_dot_r of \
                 Yd phi_d_hat; docs/robot-controller.md, \"Joint friction\"), {}",
                list(&d_names[DAMPING])
            ),
        ));
    }
    let phi_a_hat = t.state_output("phi_a_hat", n, "1", "Actuator parameter estimate, (26)");
    let sigma_min_j_hat = t.local(
        "sigma_min_J_hat",
        1,
        if chain.joints.iter().all(|j| j.kind == JointKind::Revolute) {
            "m"
        } else {
            "1"
        },
        "Smallest singular value of the estimated Jacobian J_hat(theta, phi_k_hat) that the \
         law inverts at the last sample (a diagnostic: 0 at a singularity of J_hat; unit 1 \
         when revolute and prismatic joints mix; read by the native runner, \
         runner/src/sim.rs)",
    );
    let alpha = t.parameter(
        "alpha",
        1,
        "1/s",
        vec![gains.alpha],
        "Task-space error gain alpha of (7); alpha > 0",
    );
    let phi = t.parameter(
        "phi",
        1,
        "s",
        vec![gains.phi],
        "Weight phi of the velocity error in (24); phi >= 0, alpha*phi <= 1",
    );
    let kr = joint_reals(
        &mut t,
        &chain,
        Causal::Parameter,
        "Kr",
        ("N.m.s/rad", "N.s/m"),
        gains.kr.as_slice(),
        "Diagonal of the sliding gain Kr of (22), (23); > 0 (default: 10/s times the largest \
         M_ii, docs/robot-controller.md)"
            .into(),
    );
    let k = joint_reals(
        &mut t,
        &chain,
        Causal::Parameter,
        "K",
        ("N.m/A", "N/A"),
        gains.k.as_slice(),
        "Diagonal of the nominal actuator gain K of (22); > 0".into(),
    );
    let kv = t.parameter(
        "Kv",
        m,
        "N.s/m",
        gains.kv.as_slice().to_vec(),
        "Diagonal of the velocity gain Kv of law (41); > 0",
    );
    let kp = t.parameter(
        "Kp",
        m,
        "N/m",
        gains.kp.as_slice().to_vec(),
        "Diagonal of the position gain Kp of law (41) (alpha Kv by default); > 0",
    );
    let gamma_k = t.parameter(
        "Gamma_k",
        p,
        "1/rad",
        pick_k(&gains.gamma_k),
        "Diagonal of the kinematic adaptation gain of (24), entries as phi_k_hat; > 0 (default: 0.3/s alpha (reach / speed of the default circle)^2, docs/robot-controller.md)",
    );
    let mut gamma_d = [None; 4];
    for (kind, (name, _, gunit, _)) in KINDS.iter().enumerate() {
        if !d_index[kind].is_empty() {
            gamma_d[kind] = Some(t.parameter(
                format!("Gamma_d_{name}"),
                d_index[kind].len(),
                gunit,
                pick_d(&gains.gamma_d, kind),
                format!("Diagonal of the dynamic adaptation gain of (25), entries as phi_d_hat_{name}; > 0"),
            ));
        }
    }
    if !damped.is_empty() {
        gamma_d[DAMPING] = Some(declare_damping(
            &mut t,
            &chain,
            &damped,
            Causal::Parameter,
            "Gamma_d_damping",
            DAMPING_GAIN_UNITS,
            &pick_d(&gains.gamma_d, DAMPING),
            format!(
                "Diagonal of the dynamic adaptation gain of (25), entries as \
                 phi_d_hat_damping; > 0 (default: {} d^2 / M_ref, d the URDF's damping, \
                 docs/robot-controller.md)",
                defaults::GAIN_RULE.gamma_d
            ),
        ));
    }
    let gamma_a = t.parameter(
        "Gamma_a",
        n,
        "1/(N.m.rad)",
        gains.gamma_a.as_slice().to_vec(),
        "Diagonal of the actuator adaptation gain of (26); >= 0 (0 switches it off)",
    );
    let phi_k_hat0 = t.parameter(
        "phi_k_hat0",
        p,
        "m",
        pick_k(&nominal.phi_k),
        format!("Initial kinematic estimate (default: the description's offsets), {k_list}"),
    );
    let mut phi_d_hat0 = [None; 4];
    for (kind, (name, unit, _, _)) in KINDS.iter().enumerate() {
        if !d_index[kind].is_empty() {
            phi_d_hat0[kind] = Some(t.parameter(
                format!("phi_d_hat0_{name}"),
                d_index[kind].len(),
                unit,
                pick_d(&nominal.phi_d, kind),
                format!("Initial dynamic estimate (default: the description's), entries as phi_d_hat_{name}"),
            ));
        }
    }
    if !damped.is_empty() {
        phi_d_hat0[DAMPING] = Some(declare_damping(
            &mut t,
            &chain,
            &damped,
            Causal::Parameter,
            "phi_d_hat0_damping",
            DAMPING_UNITS,
            &pick_d(&nominal.phi_d, DAMPING),
            "Initial friction estimate (default: the URDF's <dynamics damping>), entries as \
             phi_d_hat_damping"
                .into(),
        ));
    }
    let phi_a_hat0 = t.parameter(
        "phi_a_hat0",
        n,
        "1",
        vec![0.0],
        "Initial actuator estimate (0: K = KT assumed; 1 - K/KT would be exact)",
    );
    let gravity = t.parameter(
        "gravity",
        3,
        "m/s2",
        chain.gravity.as_slice().to_vec(),
        format!("Gravitational acceleration in the frame of {} used by the regressor Yd (0 for a horizontal arm)", chain.root_link),
    );
    let circle_center = t.parameter(
        "circle_center",
        m,
        "m",
        circle.center.as_slice().to_vec(),
        "Centre c of the built-in reference xd = c + r (sin(phase + rate t) a + cos(phase + rate t) b) when circle_center_source = parameter (default: the nominal tip at the home configuration)",
    );
    let circle_radius = t.parameter(
        "circle_radius",
        1,
        "m",
        vec![circle.radius],
        "Radius r of the built-in reference (default: 0.05 x the reach, halved until arms with offsets 1 -/+ the packer's phi_k uncertainty follow it inside the joint limits; docs/robot-loops.md); >= 0",
    );
    let circle_rate = t.parameter(
        "circle_rate",
        1,
        "rad/s",
        vec![circle.rate],
        "Angular rate of the built-in reference",
    );
    let circle_phase = t.parameter(
        "circle_phase",
        1,
        "rad",
        vec![circle.phase],
        "Phase of the built-in reference at t = 0",
    );
    let circle_axis_a = t.parameter(
        "circle_axis_a",
        m,
        "1",
        circle.axis_a.as_slice().to_vec(),
        "First axis a of the built-in reference's plane (orthonormal a, b give a circle of radius r; any other pair an ellipse); a, b linearly independent (default: the two task directions of largest manipulability at the home configuration)",
    );
    let circle_axis_b = t.parameter(
        "circle_axis_b",
        m,
        "1",
        circle.axis_b.as_slice().to_vec(),
        "Second axis b of the built-in reference's plane",
    );
    let velocity_filter_time_constant = t.parameter("velocity_filter_time_constant", 1, "s", vec![0.002], "Time constant of the filter that differentiates x (velocity_source = filtered_position); > 0");
    let singularity_threshold = t.parameter(
        "singularity_threshold",
        1,
        if n == 2 { "m2" } else { "m3" },
        vec![DEFAULT_SINGULARITY_THRESHOLD],
        "Below this |det J_hat| the damped inverse is used (with a warning); >= 0",
    );
    let u_max_default = current_limits(&chain, &gains);
    // The model description holds no ±INF start: a joint without <limit effort> gets 0,
    // the off value of u_max (robust::current_limit).
    let u_max_start: Vec<f64> = u_max_default
        .iter()
        .map(|&u| if u.is_finite() { u } else { 0.0 })
        .collect();
    let u_max = t.parameter(
        "u_max",
        n,
        "A",
        u_max_start,
        format!(
            "{} (default: the URDF's <limit effort> over K_i, 0 where the URDF gives none)",
            robust::U_MAX_DESCRIPTION
        ),
    );
    let phi_k0 = pick_k(&nominal.phi_k);
    let phi_k_min = t.parameter(
        "phi_k_min",
        p,
        "m",
        phi_k_box(&phi_k0, -uncertainty),
        format!(
            "{} (default here: the nominal value - {} |nominal value|)",
            robust::PHI_K_MIN_DESCRIPTION,
            uncertainty
        ),
    );
    let phi_k_max = t.parameter(
        "phi_k_max",
        p,
        "m",
        phi_k_box(&phi_k0, uncertainty),
        format!(
            "{} (default here: the nominal value + {} |nominal value|)",
            robust::PHI_K_MAX_DESCRIPTION,
            uncertainty
        ),
    );
    let blend_time = t.parameter("blend_time", 1, "s", vec![DEFAULT_BLEND_TIME], "Smooth start: the built-in reference is entered from x at the first step at rest by a quintic blend over this time; >= 0, 0 = off");
    let step_check_kt = joint_reals(
        &mut t,
        &chain,
        Causal::Parameter,
        "step_check_KT",
        ("N.m/A", "N/A"),
        gains.k.as_slice(),
        "Step-size check: the largest actuator gain KT of the plant expected (default K); the law never reads it; > 0".into(),
    );
    let step_bound = t.local("step_bound", 1, "s", "Step-size check: the largest stable communication step estimated at exit-init from the gains, the initial estimates, the nominal arm's M over the home grid and step_check_KT (INF: no fast mode, or step_check = off); docs/robot-controller.md");
    // The remedies of the kinematic adaptation (issue 18), off by default; after the older
    // reals so that their value references stay.
    let det_j_hat_min = t.parameter(
        "det_J_hat_min",
        1,
        if n == 2 { "m2" } else { "m3" },
        vec![0.0],
        robust::DET_J_HAT_MIN_DESCRIPTION,
    );
    let kinematic_normalisation = t.parameter(
        "kinematic_normalisation",
        1,
        "s2/rad2",
        vec![0.0],
        robust::KINEMATIC_NORMALISATION_DESCRIPTION,
    );
    // The options are the paper controller's enumerations (the same Rust enums).
    let law_var = t.option(
        "law",
        Law::Proposed,
        "Control law: proposed (22), transpose_jacobian (41), no_actuator_adaptation (42)",
    );
    let reference = t.option(
        "reference",
        Reference::InternalCircle,
        "Desired trajectory: built-in circle or the xd inputs",
    );
    let velocity_source = t.option(
        "velocity_source",
        VelocitySource::Measured,
        "Task velocity: the x_dot input, or x differentiated by a filter",
    );
    let circle_center_source = t.option(
        "circle_center_source",
        CircleCenterSource::Start,
        "Centre of the built-in circle: the task position x measured at the first step (start), or circle_center (parameter)",
    );
    let step_check = t.option(
        "step_check",
        RobotStepCheck::Initial,
        "Step-size check at exit-init and on a change of h (initial, logStepSize warning when h > step_bound), or none (off)",
    );
    let variables = t.finish();

    let info = ModelInfo {
        identifier: Cow::Owned(robot.identifier.clone()),
        description: Cow::Owned(format!(
            "Adaptive inverse-Jacobian tracking controller (Zhou et al., Complexity 2020, \
             5070354: laws (22), (41), (42) with adaptation (24)-(26)) for the robot {} ({n} \
             joints, tip {}, task {}), its regressors computed from the URDF in resources/",
            chain.name, chain.tip_link, chain.task
        )),
        variables: Cow::Owned(variables),
        enumerations: vec![
            Law::enumeration(),
            Reference::enumeration(),
            VelocitySource::enumeration(),
            CircleCenterSource::enumeration(),
            RobotStepCheck::enumeration(),
        ]
        .into(),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: DEFAULT_STOP_TIME,
            step_size: DEFAULT_STEP,
        },
    };
    Ok(Robot {
        info: Arc::new(info),
        vars: Vars {
            theta,
            theta_dot,
            x,
            x_dot,
            xd,
            xd_dot,
            xd_ddot,
            u,
            e,
            s,
            phi_k_hat,
            phi_d_hat,
            phi_a_hat,
            sigma_min_j_hat,
            alpha,
            phi,
            kr,
            k,
            kv,
            kp,
            gamma_k,
            gamma_d,
            gamma_a,
            phi_k_hat0,
            phi_d_hat0,
            phi_a_hat0,
            gravity,
            circle_center,
            circle_radius,
            circle_rate,
            circle_phase,
            circle_axis_a,
            circle_axis_b,
            velocity_filter_time_constant,
            singularity_threshold,
            u_max,
            phi_k_min,
            phi_k_max,
            blend_time,
            step_check_kt,
            step_bound,
            det_j_hat_min,
            kinematic_normalisation,
            law: law_var,
            reference,
            velocity_source,
            circle_center_source,
            step_check,
        },
        nominal_phi_d: nominal_dynamic_parameters(&chain),
        law,
        k_index,
        d_index,
    })
}

/// The default current limit: effort_i / K_i where the URDF gives `<limit effort>`, +∞
/// elsewhere.
pub fn current_limits<const N: usize>(chain: &Chain<N>, gains: &RobotGains<N>) -> SVector<f64, N> {
    SVector::from_fn(|i, _| match chain.joints[i].limits.effort {
        Some(effort) => effort / gains.k[i],
        None => f64::INFINITY,
    })
}

/// The default box of the projection: ϕk + `share` |ϕk| per entry.
fn phi_k_box(phi_k0: &[f64], share: f64) -> Vec<f64> {
    phi_k0.iter().map(|v| v + share * v.abs()).collect()
}

/// The interface of the controller FMU for a robot description: what the packer writes to
/// modelDescription.xml and what `fmi2Instantiate` builds (the same function, so the GUIDs
/// agree). N must be the robot's number of moving joints.
pub fn model_info<const N: usize>(robot: &RobotResources) -> Result<ModelInfo, String> {
    Ok((*build::<N>(robot)?.info).clone())
}

/// The parameters in the law's types, fixed from `fmi2ExitInitializationMode` on.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Config<const N: usize> {
    law: Law,
    gains: RobotGains<N>,
    robust: RobotRobustness<N>,
    /// `None`: the reference comes from the inputs.
    circle: Option<TaskCircle<N>>,
    smooth_start: Option<TaskSmoothStart<N>>,
    /// `Some(τ)`: ẋ estimated by the filter of time constant τ.
    filter_time_constant: Option<f64>,
    singularity_threshold: f64,
    /// The built-in circle's first step is still to come: it checks the circle against the
    /// joint limits and, with `circle_center_source = start`, sets the centre (and the
    /// smooth start's start) to the measured x.
    first_step_pending: bool,
    center_from_start: bool,
    /// How far the measured x may be from the forward kinematics of the measured θ with
    /// the initial estimates ϕ̂k(0) for (θ, x) to be a measurement of an arm inside the ϕ̂k
    /// box: Σ_i max ‖d_i - d̂_i(0)‖ over the box (x is linear in the offsets d_i and every
    /// rotation keeps lengths, kinematics.rs). `None`: some entry unbounded (no box), every
    /// sample is consistent.
    start_tolerance: Option<f64>,
    /// Steps the start of the reference has waited for a consistent measurement.
    start_held: u32,
    step_check: RobotStepCheck,
    step_check_kt: SVector<f64, N>,
}

/// The controller model of a robot of N joints. The robot (interface, law) is behind an
/// `Arc` and not serialized: [`Model::restore_unserialized`] takes it back.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RobotController<const N: usize> {
    #[serde(skip)]
    robot: Option<Arc<Robot<N>>>,
    config: Option<Config<N>>,
    /// State z of the velocity filter ż = (x - z)/τ.
    filter_state: SVector<f64, N>,
    /// The near-singularity warning was logged and Ĵ has not recovered since.
    singular_warned: bool,
    /// The communication step last compared with the step-size bound.
    checked_step: Option<f64>,
    /// The step-size warning was logged (once per initialization).
    step_warned: bool,
    /// The init-time step-size bound, as f64 bits (it may be +∞).
    step_bound_bits: u64,
    /// The note that θ reached a joint limit of the description was logged (once per
    /// initialization).
    limit_noted: bool,
}

fn vector<const N: usize>(store: &Store, r: Reals) -> SVector<f64, N> {
    store.vector::<N>(r.vr)
}

fn check_finite(store: &Store, name: &str, r: Reals) -> Result<(), String> {
    for i in 0..r.len {
        let v = store.real(r.at(i));
        if !v.is_finite() {
            return Err(format!("{name}[{}] = {v} must be finite", i + 1));
        }
    }
    Ok(())
}

impl<const N: usize> RobotController<N> {
    /// The model for a robot description (what `fmi2Instantiate` does with resources/).
    pub fn from_resources(robot: &RobotResources) -> Result<Self, String> {
        Ok(Self {
            robot: Some(Arc::new(build::<N>(robot)?)),
            config: None,
            filter_state: SVector::zeros(),
            singular_warned: false,
            checked_step: None,
            step_warned: false,
            step_bound_bits: f64::INFINITY.to_bits(),
            limit_noted: false,
        })
    }

    fn robot(&self) -> &Robot<N> {
        self.robot
            .as_deref()
            .expect("the robot is set at instantiation and restored after deserialization")
    }

    /// The estimates in the store, in the law's layout.
    fn estimates(robot: &Robot<N>, store: &Store) -> RobotEstimates<N> {
        let v = &robot.vars;
        let mut phi_k = Offsets::<N>::zeros();
        for (i, &(r, c)) in robot.k_index.iter().enumerate() {
            phi_k[(r, c)] = store.real(v.phi_k_hat.at(i));
        }
        let mut phi_d = robot.nominal_phi_d;
        for kind in 0..4 {
            if let Some(h) = v.phi_d_hat[kind] {
                for (i, &(r, c)) in robot.d_index[kind].iter().enumerate() {
                    phi_d[(r, c)] = store.real(h.at(i));
                }
            }
        }
        RobotEstimates {
            phi_k,
            phi_d,
            phi_a: vector(store, v.phi_a_hat),
        }
    }

    fn write_estimates(robot: &Robot<N>, store: &mut Store, est: &RobotEstimates<N>) {
        let v = &robot.vars;
        for (i, &(r, c)) in robot.k_index.iter().enumerate() {
            store.reals[v.phi_k_hat.at(i) as usize] = est.phi_k[(r, c)];
        }
        for kind in 0..4 {
            if let Some(h) = v.phi_d_hat[kind] {
                for (i, &(r, c)) in robot.d_index[kind].iter().enumerate() {
                    store.reals[h.at(i) as usize] = est.phi_d[(r, c)];
                }
            }
        }
        store.set_vector(v.phi_a_hat.vr, &est.phi_a);
    }

    /// The active entries of a per-parameter array into the full layout (`fill` elsewhere).
    fn offsets_from(robot: &Robot<N>, store: &Store, h: Reals, fill: f64) -> Offsets<N> {
        let mut m = Offsets::<N>::repeat(fill);
        for (i, &(r, c)) in robot.k_index.iter().enumerate() {
            m[(r, c)] = store.real(h.at(i));
        }
        m
    }

    /// The robust options the parameters stand for ([`robust::current_limit`],
    /// [`robust::box_side`]); inactive entries of the box are unbounded.
    fn robustness(robot: &Robot<N>, store: &Store) -> RobotRobustness<N> {
        let v = &robot.vars;
        let mut r = RobotRobustness {
            u_max: vector::<N>(store, v.u_max).map(robust::current_limit),
            det_j_hat_min: store.real(v.det_j_hat_min.vr),
            kinematic_normalisation: store.real(v.kinematic_normalisation.vr),
            ..RobotRobustness::off()
        };
        for (i, &(row, col)) in robot.k_index.iter().enumerate() {
            let (lo, hi) =
                robust::box_side(store.real(v.phi_k_min.at(i)), store.real(v.phi_k_max.at(i)));
            r.phi_k_min[(row, col)] = lo;
            r.phi_k_max[(row, col)] = hi;
        }
        r
    }

    /// [`Config::start_tolerance`]: Σ over the offsets d_i of the largest distance from
    /// d̂_i(0) to a corner of the box (the inactive components are the description's
    /// zeros, fixed); `None` if the box is unbounded in any active entry.
    fn start_tolerance(
        robot: &Robot<N>,
        store: &Store,
        robust: &RobotRobustness<N>,
    ) -> Option<f64> {
        let v = &robot.vars;
        let mut worst = Offsets::<N>::zeros();
        for (i, &(r, c)) in robot.k_index.iter().enumerate() {
            let d0 = store.real(v.phi_k_hat0.at(i));
            worst[(r, c)] = (robust.phi_k_max[(r, c)] - d0).max(d0 - robust.phi_k_min[(r, c)]);
        }
        let tolerance: f64 = worst.column_iter().map(|d| d.norm()).sum();
        tolerance.is_finite().then_some(tolerance)
    }

    /// Whether the sampled θ, x can be a measurement of an arm whose offsets lie in the ϕ̂k
    /// box: |x - x̂(θ; ϕ̂k)| within [`Config::start_tolerance`] (plus 1e-9 m for
    /// rounding). Returns the distance as well. No allocation.
    fn start_consistent(&self, config: &Config<N>, store: &Store) -> (bool, f64) {
        let Some(tolerance) = config.start_tolerance else {
            return (true, 0.0);
        };
        let robot = self.robot();
        let v = &robot.vars;
        let theta: SVector<f64, N> = vector(store, v.theta);
        let x: SVector<f64, N> = vector(store, v.x);
        let est = Self::estimates(robot, store);
        let mut data = ChainData::<N>::default();
        forward_kinematics(&robot.law.nominal, &mut data, &theta);
        let placed = with_offsets(&robot.law.nominal, &data, &est.phi_k);
        let distance = (x - task_position(&placed)).norm();
        (distance <= tolerance + 1e-9, distance)
    }

    fn config(robot: &Robot<N>, store: &Store, time: f64) -> Config<N> {
        let v = &robot.vars;
        let mut gamma_d = DynamicParameters::<N>::zeros();
        for kind in 0..4 {
            if let Some(h) = v.gamma_d[kind] {
                for (i, &(r, c)) in robot.d_index[kind].iter().enumerate() {
                    gamma_d[(r, c)] = store.real(h.at(i));
                }
            }
        }
        let blend_time = store.real(v.blend_time.vr);
        let from_start = store.option(v.circle_center_source) == CircleCenterSource::Start;
        let robust = Self::robustness(robot, store);
        let center = if from_start {
            vector(store, v.x)
        } else {
            vector(store, v.circle_center)
        };
        Config {
            law: store.option(v.law),
            gains: RobotGains {
                alpha: store.real(v.alpha.vr),
                phi: store.real(v.phi.vr),
                kr: vector(store, v.kr),
                k: vector(store, v.k),
                kv: vector(store, v.kv),
                kp: vector(store, v.kp),
                gamma_k: Self::offsets_from(robot, store, v.gamma_k, 0.0),
                gamma_d,
                gamma_a: vector(store, v.gamma_a),
            },
            robust,
            circle: (store.option(v.reference) == Reference::InternalCircle).then(|| TaskCircle {
                center,
                radius: store.real(v.circle_radius.vr),
                rate: store.real(v.circle_rate.vr),
                phase: store.real(v.circle_phase.vr),
                axis_a: vector(store, v.circle_axis_a),
                axis_b: vector(store, v.circle_axis_b),
            }),
            smooth_start: (blend_time > 0.0).then(|| TaskSmoothStart {
                start: vector(store, v.x),
                start_time: time,
                duration: blend_time,
            }),
            filter_time_constant: (store.option(v.velocity_source)
                == VelocitySource::FilteredPosition)
                .then(|| store.real(v.velocity_filter_time_constant.vr)),
            singularity_threshold: store.real(v.singularity_threshold.vr),
            first_step_pending: store.option(v.reference) == Reference::InternalCircle,
            center_from_start: from_start,
            start_tolerance: Self::start_tolerance(robot, store, &robust),
            start_held: 0,
            step_check: store.option(v.step_check),
            step_check_kt: vector(store, v.step_check_kt),
        }
    }

    fn evaluate(
        &self,
        config: &Config<N>,
        est: &RobotEstimates<N>,
        store: &Store,
        time: f64,
    ) -> RobotOutput<N> {
        let robot = self.robot();
        let v = &robot.vars;
        let desired = match &config.circle {
            Some(circle) => match &config.smooth_start {
                None => circle.sample(time),
                Some(blend) => blend.apply(time, circle.sample(time)),
            },
            None => TaskDesired {
                x: vector(store, v.xd),
                x_dot: vector(store, v.xd_dot),
                x_ddot: vector(store, v.xd_ddot),
            },
        };
        let x: SVector<f64, N> = vector(store, v.x);
        let x_dot = match config.filter_time_constant {
            None => vector(store, v.x_dot),
            Some(tau) => (x - self.filter_state) / tau,
        };
        let meas = RobotMeasurement {
            theta: vector(store, v.theta),
            theta_dot: vector(store, v.theta_dot),
            x,
            x_dot,
        };
        robot.law.evaluate(
            config.law,
            &config.gains,
            &config.robust,
            est,
            &meas,
            &desired,
            config.singularity_threshold,
        )
    }

    fn write_outputs(robot: &Robot<N>, store: &mut Store, out: &RobotOutput<N>) {
        let v = &robot.vars;
        store.set_vector(v.u.vr, &out.u);
        store.set_vector(v.e.vr, &out.task_error);
        store.set_vector(v.s.vr, &out.sliding);
        store.set_vector(v.sigma_min_j_hat.vr, &Vector1::new(sigma_min(&out.j_hat)));
    }

    /// Estimates at their initial values, the filter at rest at x, u, e, s from the
    /// current inputs; returns whether Ĵ needed the damped inverse.
    fn initial_outputs_and_damping(&mut self, store: &mut Store, time: f64) -> bool {
        let robot = self.robot.clone().expect("robot set at instantiation");
        let v = &robot.vars;
        for (from, to) in [(v.phi_k_hat0, v.phi_k_hat), (v.phi_a_hat0, v.phi_a_hat)]
            .into_iter()
            .chain((0..4).filter_map(|k| Some((v.phi_d_hat0[k]?, v.phi_d_hat[k]?))))
        {
            for i in 0..from.len {
                store.reals[to.at(i) as usize] = store.real(from.at(i));
            }
        }
        self.filter_state = vector(store, v.x);
        let config = Self::config(&robot, store, time);
        // The controller's gravity parameter enters the law's nominal chain (Yd).
        let gravity = vector::<3>(store, v.gravity);
        if gravity != robot.law.nominal.gravity {
            let mut updated = (*robot).clone();
            updated.law.nominal.gravity = gravity;
            self.robot = Some(Arc::new(updated));
        }
        self.config = Some(config);
        let est = Self::estimates(self.robot(), store);
        let out = self.evaluate(&config, &est, store, time);
        Self::write_outputs(self.robot(), store, &out);
        out.jacobian_damped
    }

    /// The init-time step-size bound for the configuration and the initial estimates.
    fn step_bound(robot: &Robot<N>, config: &Config<N>, store: &Store) -> f64 {
        if config.step_check == RobotStepCheck::Off {
            return f64::INFINITY;
        }
        let est0 = Self::estimates(robot, store);
        defaults::step_bound(
            &robot.law.nominal,
            config.law,
            &config.gains,
            &est0.phi_k,
            &est0.phi_a,
            &config.step_check_kt,
        )
    }

    /// Compares a new communication step with the bound; logs the warning (category
    /// logStepSize) the first time h exceeds it. Returns whether it warned.
    fn check_step(&mut self, step: f64, log: &mut dyn Log) -> bool {
        if self.checked_step == Some(step) {
            return false;
        }
        self.checked_step = Some(step);
        let bound = f64::from_bits(self.step_bound_bits);
        if self.step_warned || step <= bound {
            return false;
        }
        self.step_warned = true;
        if log.enabled(Category::StepSize) {
            log.log(
                Category::StepSize,
                &format!(
                    "communication step h = {step} s exceeds the estimated stability bound \
                     {bound:.3e} s of the sampled loop (2 Re(lambda)/|lambda|^2 over the \
                     eigenvalues lambda of M^-1 KT K^-1 G for the nominal arm and \
                     step_check_KT; docs/robot-controller.md); the closed loop is likely to \
                     diverge: use a smaller step or smaller gains"
                ),
            );
        }
        true
    }

    /// A step before the start of the reference is latched (`circle_center_source = start`,
    /// the inputs not yet consistent with the kinematics, [`Self::start_consistent`]): u
    /// = 0 (no torque: whatever the inputs are, no current computed from them reaches the
    /// arm), the estimates, filter and other outputs unchanged. Logs once (category
    /// logEvents) why it waits.
    fn hold_start(
        &mut self,
        mut config: Config<N>,
        store: &mut Store,
        time: f64,
        step: f64,
        distance: f64,
        log: &mut dyn Log,
    ) -> StepOutcome {
        if config.start_held == 0 && log.enabled(Category::Events) {
            log.log(
                Category::Events,
                &format!(
                    "t = {time}: the measured x is {distance:.3e} m from the forward \
                     kinematics of the measured theta with phi_k_hat0, more than the phi_k box \
                     allows ({:.3e} m): not yet a measurement of the arm (a master that starts \
                     its connections at 0, as fmpy's simulate_ssp); u = 0 and the start of \
                     the circle (circle_center_source = start) waits for a consistent sample \
                     (at most {START_HOLD_MAX_STEPS} steps)",
                    config.start_tolerance.unwrap_or(f64::INFINITY)
                ),
            );
        }
        config.start_held += 1;
        self.config = Some(config);
        let step_warned = self.check_step(step, log);
        let u = self.robot().vars.u;
        store.set_vector(u.vr, &SVector::<f64, N>::zeros());
        if step_warned {
            StepOutcome::Warning
        } else {
            StepOutcome::Ok
        }
    }

    /// At the first step with `circle_center_source = start`: the centre (and the smooth
    /// start's start) become the measured x (no allocation, no log).
    fn start_reference(config: &mut Config<N>, x: SVector<f64, N>, time: f64) {
        config.first_step_pending = false;
        if config.center_from_start {
            if let Some(circle) = config.circle.as_mut() {
                circle.center = x;
            }
            if let Some(blend) = config.smooth_start.as_mut() {
                blend.start = x;
                blend.start_time = time;
            }
        }
    }

    /// At exit-init, for the built-in circle: whether the nominal arm (offsets ϕ̂k(0))
    /// follows it from the current θ, x inside the joint limits of the description; a log
    /// line (a warning, not an error) if not.
    fn check_reference_limits(&self, store: &Store, time: f64, log: &mut dyn Log) {
        let Some(config) = self.config else {
            return;
        };
        let Some(circle) = config.circle else {
            return;
        };
        if !log.enabled(Category::Warning) {
            return;
        }
        let robot = self.robot();
        let v = &robot.vars;
        let x: SVector<f64, N> = vector(store, v.x);
        let est = Self::estimates(robot, store);
        let arm = robot.law.nominal.with_phi_k(
            &robot
                .k_index
                .iter()
                .map(|&(r, c)| est.phi_k[(r, c)])
                .collect::<Vec<_>>(),
        );
        let theta: SVector<f64, N> = vector(store, v.theta);
        if !defaults::reference_is_followed(&arm, &theta, &x, &circle, 0.0) {
            log.warning(&format!(
                "t = {time}: the built-in circle (centre {:?} m, radius {} m) leaves the \
                 joint limits of the description (or passes a singular pose) for the nominal \
                 arm starting at theta = {:?}; the plant stops at its limits: choose a smaller \
                 circle_radius or other circle axes",
                circle.center.as_slice(),
                circle.radius,
                theta.as_slice()
            ));
        }
    }

    /// Logs once per initialization that the measured θ is at or beyond a position limit
    /// of the description.
    fn note_limits(&mut self, store: &Store, time: f64, log: &mut dyn Log) {
        if self.limit_noted {
            return;
        }
        let robot = self.robot.clone().expect("robot set at instantiation");
        let theta: SVector<f64, N> = vector(store, robot.vars.theta);
        for (i, joint) in robot.law.nominal.joints.iter().enumerate() {
            if let Some((lo, hi)) = joint.limits.position {
                if theta[i] <= lo || theta[i] >= hi {
                    self.limit_noted = true;
                    if log.enabled(Category::Warning) {
                        log.warning(&format!(
                            "t = {time}: theta[{}] = {} of joint '{}' is at or beyond its \
                             limit [{lo}, {hi}] of the description (logged once per \
                             initialization)",
                            i + 1,
                            theta[i],
                            joint.name
                        ));
                    }
                    return;
                }
            }
        }
    }

    /// The range checks of `fmi2ExitInitializationMode`.
    fn check_parameters(&self, store: &Store) -> Result<(), String> {
        let robot = self.robot();
        let v = &robot.vars;
        let config = Self::config(robot, store, 0.0);
        // Γd per array first, so that the message names the FMI variable.
        for (h, name) in v.gamma_d.iter().zip(KIND_NAMES) {
            if let Some(h) = h {
                for i in 0..h.len {
                    let g = store.real(h.at(i));
                    if !(g.is_finite() && g > 0.0) {
                        return Err(format!(
                            "Gamma_d_{name}[{}] = {g}: must be finite and > 0 (positive \
                             definite, Sec. 3.3)",
                            i + 1
                        ));
                    }
                }
            }
        }
        config
            .gains
            .validate(&robot.law.kinematic, &robot.law.dynamic)
            .map_err(|e| e.to_string())?;
        check_finite(store, "phi_k_hat0", v.phi_k_hat0)?;
        for (h, name) in v.phi_d_hat0.iter().zip(KIND_NAMES) {
            if let Some(h) = h {
                check_finite(store, &format!("phi_d_hat0_{name}"), *h)?;
            }
        }
        check_finite(store, "phi_a_hat0", v.phi_a_hat0)?;
        check_finite(store, "gravity", v.gravity)?;
        check_finite(store, "circle_center", v.circle_center)?;
        check_finite(store, "circle_axis_a", v.circle_axis_a)?;
        check_finite(store, "circle_axis_b", v.circle_axis_b)?;
        for (name, h) in [
            ("circle_rate", v.circle_rate),
            ("circle_phase", v.circle_phase),
        ] {
            check_finite(store, name, h)?;
        }
        let a: SVector<f64, N> = vector(store, v.circle_axis_a);
        let b: SVector<f64, N> = vector(store, v.circle_axis_b);
        let cos = a.dot(&b) / (a.norm() * b.norm());
        if !(a.norm() > 0.0 && b.norm() > 0.0 && cos.abs() < 1.0 - 1e-9) {
            return Err(format!(
                "circle_axis_a = {:?} and circle_axis_b = {:?} must be linearly independent",
                a.as_slice(),
                b.as_slice()
            ));
        }
        let radius = store.real(v.circle_radius.vr);
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(format!("circle_radius = {radius} must be finite and >= 0"));
        }
        let tau = store.real(v.velocity_filter_time_constant.vr);
        if !(tau.is_finite() && tau > 0.0) {
            return Err(format!(
                "velocity_filter_time_constant = {tau} must be finite and > 0"
            ));
        }
        let threshold = store.real(v.singularity_threshold.vr);
        if !(threshold.is_finite() && threshold >= 0.0) {
            return Err(format!(
                "singularity_threshold = {threshold} must be finite and >= 0"
            ));
        }
        for i in 0..N {
            let u = store.real(v.u_max.at(i));
            if u.is_nan() || u < 0.0 {
                return Err(format!(
                    "u_max[{}] = {u} must be > 0 (0 or +inf: no current limit)",
                    i + 1
                ));
            }
        }
        robust::check_remedies(
            store.real(v.det_j_hat_min.vr),
            store.real(v.kinematic_normalisation.vr),
        )
        .map_err(|e| e.to_string())?;
        for i in 0..v.phi_k_hat0.len {
            let (lo, hi) =
                robust::box_side(store.real(v.phi_k_min.at(i)), store.real(v.phi_k_max.at(i)));
            let x0 = store.real(v.phi_k_hat0.at(i));
            if lo.is_nan()
                || hi.is_nan()
                || lo >= hi
                || lo == f64::INFINITY
                || hi == f64::NEG_INFINITY
            {
                return Err(format!(
                    "phi_k_min[{0}] = {lo} must be < phi_k_max[{0}] = {hi} (equal bounds: no \
                     bound), neither NaN",
                    i + 1
                ));
            }
            if !(x0 >= lo && x0 <= hi) {
                return Err(format!(
                    "phi_k_hat0[{}] = {x0} must lie in [phi_k_min, phi_k_max] = [{lo}, {hi}]",
                    i + 1
                ));
            }
        }
        let blend_time = store.real(v.blend_time.vr);
        if !(blend_time.is_finite() && blend_time >= 0.0) {
            return Err(format!("blend_time = {blend_time} must be finite and >= 0"));
        }
        for i in 0..N {
            let kt = store.real(v.step_check_kt.at(i));
            if !(kt.is_finite() && kt > 0.0) {
                return Err(format!(
                    "step_check_KT[{}] = {kt} must be finite and > 0",
                    i + 1
                ));
            }
        }
        if blend_time > 0.0 {
            check_finite(store, "x (the start of the smooth start)", v.x)?;
        }
        Ok(())
    }
}

impl<const N: usize> Model for RobotController<N> {
    fn instantiate(resources: Option<&Path>) -> Result<Self, String> {
        let Some(resources) = resources else {
            return Err(
                "this controller is generated from a robot description and needs its \
                 resources/ folder (robot.json, robot.urdf): the master gave no local \
                 fmuResourceLocation"
                    .into(),
            );
        };
        Self::from_resources(&RobotResources::read(resources)?)
    }

    fn info(&self) -> Arc<ModelInfo> {
        self.robot().info.clone()
    }

    fn restore_unserialized(&mut self, running: &Self) {
        self.robot = running.robot.clone();
    }

    fn initial_outputs(&mut self, store: &mut Store, time: f64) {
        self.initial_outputs_and_damping(store, time);
    }

    fn exit_initialization(
        &mut self,
        store: &mut Store,
        time: f64,
        log: &mut dyn Log,
    ) -> Result<(), String> {
        self.check_parameters(store)?;
        let damped = self.initial_outputs_and_damping(store, time);
        let u = self.robot().vars.u;
        if !(0..N).all(|i| store.real(u.at(i)).is_finite()) {
            return Err("the initial motor current u is not finite".into());
        }
        self.singular_warned = false;
        self.checked_step = None;
        self.step_warned = false;
        self.limit_noted = false;
        let robot = self.robot.clone().expect("robot set at instantiation");
        if let Some(config) = self.config {
            let bound = Self::step_bound(&robot, &config, store);
            self.step_bound_bits = bound.to_bits();
            store.reals[robot.vars.step_bound.vr as usize] = bound;
            if config.step_check == RobotStepCheck::Initial && log.enabled(Category::Events) {
                log.log(
                    Category::Events,
                    &format!(
                        "step-size check: the sampled loop is estimated stable for \
                         communication steps h < {bound:.3e} s (step_check_KT = {:?})",
                        config.step_check_kt.as_slice()
                    ),
                );
            }
        }
        self.check_reference_limits(store, time, log);
        super::note_singularity(&mut self.singular_warned, damped, time, log);
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        log: &mut dyn Log,
    ) -> StepOutcome {
        let Some(mut config) = self.config else {
            return StepOutcome::Discard {
                message: "the controller is not initialized".into(),
                terminate: true,
            };
        };
        // What the step changes before it knows whether its result is finite, put back if
        // it is not (`Model::do_step`: a discarded step leaves the model as it was, so that
        // an FMI 3 master may retry it, FMI 3.0.2 §2.2.4): the start latch (first step
        // only) and the once-per-run notes.
        let latch_before = config
            .first_step_pending
            .then_some((config, self.filter_state));
        let notes_before = (self.checked_step, self.step_warned, self.limit_noted);
        let mut start_warned = false;
        if config.first_step_pending {
            if config.center_from_start {
                let (consistent, distance) = self.start_consistent(&config, store);
                if !consistent && config.start_held < START_HOLD_MAX_STEPS {
                    return self.hold_start(config, store, time, step, distance, log);
                }
                start_warned = !consistent;
                if start_warned && log.enabled(Category::Warning) {
                    log.warning(&format!(
                        "t = {time}: after {START_HOLD_MAX_STEPS} steps the measured x is \
                         still {distance:.3e} m from the forward kinematics of theta with \
                         phi_k_hat0, more than the phi_k box allows ({:.3e} m): the start of \
                         the reference is latched here anyway (is the arm outside the box?)",
                        config.start_tolerance.unwrap_or(f64::INFINITY)
                    ));
                }
                if config.start_held > 0 {
                    // The filter was at rest at the start value of x, not at the arm.
                    self.filter_state = vector(store, self.robot().vars.x);
                }
            }
            Self::start_reference(&mut config, vector(store, self.robot().vars.x), time);
            self.config = Some(config);
        }
        let step_warned = self.check_step(step, log) || start_warned;
        self.note_limits(store, time, log);
        let robot = self.robot.clone().expect("robot set at instantiation");
        let mut next = Self::estimates(&robot, store);
        let out = self.evaluate(&config, &next, store, time);
        advance_estimates(&mut next, &out.rates, step, &config.robust);
        let finite = out.u.iter().all(|v| v.is_finite())
            && out.sliding.iter().all(|v| v.is_finite())
            && next.phi_k.iter().all(|v| v.is_finite())
            && next.phi_d.iter().all(|v| v.is_finite())
            && next.phi_a.iter().all(|v| v.is_finite());
        if !finite {
            if let Some((config, filter_state)) = latch_before {
                (self.config, self.filter_state) = (Some(config), filter_state);
            }
            (self.checked_step, self.step_warned, self.limit_noted) = notes_before;
            return StepOutcome::Discard {
                message: "the control law gives a non-finite current or estimate for these \
                          inputs (the state is unchanged)"
                    .into(),
                terminate: false,
            };
        }
        let warned =
            super::note_singularity(&mut self.singular_warned, out.jacobian_damped, time, log);
        Self::write_outputs(&robot, store, &out);
        Self::write_estimates(&robot, store, &next);
        if let Some(tau) = config.filter_time_constant {
            // Exact discretisation of ż = (x - z)/τ with x held over the step.
            let decay = crate::math::exp(-step / tau);
            let x: SVector<f64, N> = vector(store, robot.vars.x);
            self.filter_state = x + (self.filter_state - x) * decay;
        }
        if warned || step_warned {
            StepOutcome::Warning
        } else {
            StepOutcome::Ok
        }
    }
}

#[cfg(test)]
#[path = "robot_controller_tests.rs"]
mod tests;
