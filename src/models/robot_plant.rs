//! `RobotPlant<N>`: the plant FMU of any serial arm read from a URDF (issue 12), the general
//! form of [`PlanarArmPlant`](super::plant): the true arm's forward dynamics
//! M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) + D θ̇ = τ, τ = KT(t) u (the paper's (1)-(3) with gravity and
//! viscous friction), DC-motor currents u as inputs, KT(t) piecewise constant (a schedule,
//! as in the paper plant) or an input. Across each communication step u and KT are held and
//! the state is integrated by RK4 with equal sub-steps of at most `max_substep`, as in the
//! paper plant; M by the composite-rigid-body algorithm and a Cholesky solve, C θ̇ + g by
//! recursive Newton-Euler ([`crate::chain::dynamics::forward_dynamics`]).
//!
//! Position limits (`theta_min`, `theta_max`, default the URDF's `<limit lower upper>`) are
//! hard stops after every RK4 sub-step ([`HardStops`]); a joint rate beyond its
//! `max_joint_rate` (default the URDF's `<limit velocity>`) discards the step.
//!
//! The arm is the one in the FMU's `resources/robot.urdf` (with its tip link and task in
//! `resources/robot.json`), read at `fmi2Instantiate`; its size N is fixed per binary
//! ([`RobotPlant2`], [`RobotPlant3`]).

use std::borrow::Cow;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Matrix3, SVector, Vector3};
use serde::{Deserialize, Serialize};

use super::plant::KtSource;
use super::robot_resources::RobotResources;
use crate::chain::dynamics::forward_dynamics;
use crate::chain::kinematics::{forward_kinematics, jacobian, task_position};
use crate::chain::{BodyInertia, Chain, ChainData, Joint, JointKind, Task};
use crate::fmi2::model::{Category, DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::{Choice, OptionEnum, Reals, TableBuilder, VarSpec};

/// θ̈ = M⁻¹ (τ - C θ̇ - g - D θ̇) of `chain` at (q, qd); `None` where M is not positive
/// definite or the result is not finite. `data` is the workspace (left placed at q).
#[inline]
pub fn acceleration<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    torque: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    forward_kinematics(chain, data, q);
    forward_dynamics(chain, data, qd, torque)
}

/// One classical RK4 step of (θ, θ̇) over `h` with the torque held (the scheme of the
/// paper plant, [`super::plant`]).
pub fn rk4<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &mut SVector<f64, N>,
    theta_dot: &mut SVector<f64, N>,
    torque: &SVector<f64, N>,
    h: f64,
) -> Option<()> {
    let (q, v) = (*theta, *theta_dot);
    let a1 = acceleration(chain, data, &q, &v, torque)?;
    let (q2, v2) = (q + v * (h / 2.0), v + a1 * (h / 2.0));
    let a2 = acceleration(chain, data, &q2, &v2, torque)?;
    let (q3, v3) = (q + v2 * (h / 2.0), v + a2 * (h / 2.0));
    let a3 = acceleration(chain, data, &q3, &v3, torque)?;
    let (q4, v4) = (q + v3 * h, v + a3 * h);
    let a4 = acceleration(chain, data, &q4, &v4, torque)?;
    *theta = q + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
    *theta_dot = v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
    Some(())
}

/// The number of equal RK4 sub-steps of at most `max_substep` in a step of `step`: the
/// fewest; the factor keeps a ratio that rounding lifts just above an integer
/// (1e-4 / 2.5e-5) from costing a sub-step more (the paper plant's rule).
pub fn substeps(step: f64, max_substep: f64) -> f64 {
    (step / max_substep * (1.0 - 1e-12)).ceil().max(1.0)
}

/// The position limits an FMU's `theta_min[i]`, `theta_max[i]` stand for: equal values (0, 0
/// where the URDF gives no limit) are no limit, (-∞, +∞); the model description has no ±∞
/// start value (as `robust::box_side` for the controller's ϕ̂k box).
#[inline]
fn position_limits(lo: f64, hi: f64) -> (f64, f64) {
    crate::robust::box_side(lo, hi)
}

/// Joint position limits: θ_i stays in [lower_i, upper_i] (±∞: none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HardStops<const N: usize> {
    pub lower: SVector<f64, N>,
    pub upper: SVector<f64, N>,
}

impl<const N: usize> HardStops<N> {
    /// No limits.
    pub fn none() -> Self {
        Self {
            lower: SVector::repeat(f64::NEG_INFINITY),
            upper: SVector::repeat(f64::INFINITY),
        }
    }

    /// The hard stop after a sub-step: a joint beyond a limit is put back on it and its
    /// rate into the stop is set to 0 (an inelastic stop of that joint alone; the other
    /// joints keep their state). Returns whether a joint was stopped.
    #[inline]
    pub fn apply(&self, theta: &mut SVector<f64, N>, theta_dot: &mut SVector<f64, N>) -> bool {
        let mut stopped = false;
        for i in 0..N {
            if theta[i] < self.lower[i] {
                theta[i] = self.lower[i];
                theta_dot[i] = theta_dot[i].max(0.0);
                stopped = true;
            } else if theta[i] > self.upper[i] {
                theta[i] = self.upper[i];
                theta_dot[i] = theta_dot[i].min(0.0);
                stopped = true;
            }
        }
        stopped
    }
}

/// Integrates (θ, θ̇) over `substeps` RK4 steps of `h`, with the hard stops of `stops`
/// after each; `None` (state undefined) if the arm diverges: M singular, a value not
/// finite, or a joint rate beyond its `max_rate`; else whether a hard stop acted.
#[allow(clippy::too_many_arguments)]
pub fn integrate<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &mut SVector<f64, N>,
    theta_dot: &mut SVector<f64, N>,
    torque: &SVector<f64, N>,
    h: f64,
    substeps: u64,
    max_rate: &SVector<f64, N>,
    stops: &HardStops<N>,
) -> Option<bool> {
    let mut stopped = false;
    for _ in 0..substeps {
        rk4(chain, data, theta, theta_dot, torque, h)?;
        stopped |= stops.apply(theta, theta_dot);
        let ok = theta.iter().chain(theta_dot.iter()).all(|v| v.is_finite())
            && (0..N).all(|i| theta_dot[i].abs() <= max_rate[i]);
        if !ok {
            return None;
        }
    }
    Some(stopped)
}

/// The plant's outputs x (task position of the tip, true kinematics) and ẋ = J(θ) θ̇ at
/// (θ, θ̇).
pub fn task_motion<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &SVector<f64, N>,
    theta_dot: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    forward_kinematics(chain, data, theta);
    (task_position(data), jacobian(data) * theta_dot)
}

/// Kinetic plus potential energy ½ θ̇ᵀ M θ̇ - Σ_b m_b gravityᵀ c_b (c_b body b's centre of
/// mass in the root frame): constant along the motion when τ = 0 and D = 0.
pub fn energy<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &SVector<f64, N>,
    theta_dot: &SVector<f64, N>,
) -> f64 {
    forward_kinematics(chain, data, theta);
    let m = crate::chain::dynamics::crba(chain, data);
    let kinetic = 0.5 * theta_dot.dot(&(m * theta_dot));
    let potential: f64 = (0..N)
        .map(|b| {
            let body = &chain.bodies[b];
            let c = data.position[b] + data.rotation[b] * body.com();
            -body.mass * chain.gravity.dot(&c)
        })
        .sum();
    kinetic + potential
}

// ---------------------------------------------------------------------------------------
// The FMU model
// ---------------------------------------------------------------------------------------

/// The plant's variables: typed handles into the store, from [`table`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlantVariables {
    pub u: Reals,
    pub kt: Reals,
    pub theta: Reals,
    pub theta_dot: Reals,
    pub x: Reals,
    pub x_dot: Reals,
    pub tau: Reals,
    pub theta0: Reals,
    pub theta_dot0: Reals,
    pub kt0: Reals,
    pub kt1: Reals,
    pub kt2: Reals,
    pub t_kt1: Reals,
    pub t_kt2: Reals,
    pub gravity: Reals,
    pub damping: Reals,
    pub max_substep: Reals,
    pub max_joint_rate: Reals,
    pub theta_min: Reals,
    pub theta_max: Reals,
    pub kt_source: Choice<KtSource>,
}

/// The joint rate bound where the URDF gives no `<limit velocity>` (rad/s or m/s): only
/// divergence is caught.
pub const DEFAULT_MAX_JOINT_RATE: f64 = 1e4;

/// Units of a joint-space quantity per joint kind: (revolute, prismatic).
type JointUnits = (&'static str, &'static str);
const ANGLE: JointUnits = ("rad", "m");
const RATE: JointUnits = ("rad/s", "m/s");
const EFFORT: JointUnits = ("N.m", "N");
const GAIN: JointUnits = ("N.m/A", "N/A");
const FRICTION: JointUnits = ("N.m.s/rad", "N.s/m");

/// Declares a joint-space array `name[1..N]`: one array when every joint has the same
/// kind, else one scalar `name[i]` per joint (consecutive value references, the same FMI
/// names) so that each element carries its joint's unit (rad or m, N.m or N, ...).
fn joint_array<const N: usize>(
    chain: &Chain<N>,
    units: JointUnits,
    name: &str,
    start: Option<[f64; N]>,
    description: &str,
    mut declare: impl FnMut(String, usize, &'static str, Option<Vec<f64>>, String) -> Reals,
) -> Reals {
    let unit = |i: usize| match chain.joints[i].kind {
        JointKind::Revolute => units.0,
        JointKind::Prismatic => units.1,
    };
    if (0..N).all(|i| unit(i) == unit(0)) {
        return declare(
            name.into(),
            N,
            unit(0),
            start.map(|s| s.to_vec()),
            description.into(),
        );
    }
    let first = (0..N)
        .map(|i| {
            declare(
                format!("{name}[{}]", i + 1),
                1,
                unit(i),
                start.map(|s| vec![s[i]]),
                format!("{description} (joint {})", chain.joints[i].name),
            )
        })
        .collect::<Vec<_>>()[0];
    Reals {
        vr: first.vr,
        len: N,
    }
}

/// The variable table of the plant for `chain` and its handles.
pub fn table<const N: usize>(chain: &Chain<N>) -> (Vec<VarSpec>, PlantVariables) {
    let joints = chain
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let b = std::cell::RefCell::new(TableBuilder::new());
    let input = |n: String, len, unit, start: Option<Vec<f64>>, d: String| {
        b.borrow_mut()
            .input(n, len, unit, start.unwrap_or_default(), d)
    };
    let output = |n: String, len, unit, _: Option<Vec<f64>>, d: String| {
        b.borrow_mut().output(n, len, unit, d)
    };
    let state_output = |n: String, len, unit, _: Option<Vec<f64>>, d: String| {
        b.borrow_mut().state_output(n, len, unit, d)
    };
    let parameter = |n: String, len, unit, start: Option<Vec<f64>>, d: String| {
        b.borrow_mut()
            .parameter(n, len, unit, start.unwrap_or_default(), d)
    };
    let ones = Some([1.0; N]);
    let zeros = Some([0.0; N]);
    let u = b.borrow_mut().input(
        "u",
        N,
        "A",
        vec![0.0; N],
        "Motor currents u, held over each communication step",
    );
    let kt = joint_array(
        chain,
        GAIN,
        "KT",
        ones,
        "Actuator gain KT (used when kt_source = input)",
        &input,
    );
    let theta = joint_array(
        chain,
        ANGLE,
        "theta",
        None,
        &format!("Joint coordinates theta (joints {joints})"),
        &state_output,
    );
    let theta_dot = joint_array(chain, RATE, "theta_dot", None, "Joint rates", &state_output);
    let x = b.borrow_mut().state_output(
        "x",
        N,
        "m",
        format!(
            "Task position x: the {} components of the origin of link '{}' in the frame of \
             '{}', true kinematics",
            chain.task, chain.tip_link, chain.root_link
        ),
    );
    let x_dot = b.borrow_mut().state_output(
        "x_dot",
        N,
        "m/s",
        "Task velocity x_dot = J(theta) theta_dot, true kinematics",
    );
    let tau = joint_array(
        chain,
        EFFORT,
        "tau",
        None,
        "Joint torque (force) KT u over the last step",
        &output,
    );
    // The home configuration (where the controller's default circle is): the grid pose of
    // the best-conditioned Jacobian, so that the default experiment starts well posed.
    let home = crate::chain::law::home_configuration(chain);
    let theta0 = joint_array(
        chain,
        ANGLE,
        "theta0",
        Some(std::array::from_fn(|i| home[i])),
        "Initial joint coordinates (default: the home configuration of the controller's \
         default circle)",
        &parameter,
    );
    let theta_dot0 = joint_array(
        chain,
        RATE,
        "theta_dot0",
        zeros,
        "Initial joint rates",
        &parameter,
    );
    let kt0 = joint_array(
        chain,
        GAIN,
        "KT0",
        ones,
        "Actuator gain for t < t_KT1 (kt_source = schedule)",
        &parameter,
    );
    let kt1 = joint_array(
        chain,
        GAIN,
        "KT1",
        ones,
        "Actuator gain for t_KT1 <= t < t_KT2",
        &parameter,
    );
    let kt2 = joint_array(
        chain,
        GAIN,
        "KT2",
        ones,
        "Actuator gain for t >= t_KT2",
        &parameter,
    );
    let t_kt1 = b.borrow_mut().parameter(
        "t_KT1",
        1,
        "s",
        &[5.0][..],
        "First switching time of the KT schedule",
    );
    let t_kt2 = b.borrow_mut().parameter(
        "t_KT2",
        1,
        "s",
        &[13.0][..],
        "Second switching time of the KT schedule; >= t_KT1",
    );
    let g = chain.gravity;
    let gravity = b.borrow_mut().parameter(
        "gravity",
        3,
        "m/s2",
        vec![g.x, g.y, g.z],
        format!(
            "Gravitational acceleration in the frame of '{}' (the robot's root link)",
            chain.root_link
        ),
    );
    let damping = joint_array(
        chain,
        FRICTION,
        "damping",
        Some(std::array::from_fn(|i| chain.joints[i].damping)),
        "Viscous friction coefficient (URDF <dynamics damping>)",
        &parameter,
    );
    let max_substep = b.borrow_mut().parameter(
        "max_substep",
        1,
        "s",
        &[2.5e-5][..],
        "Largest RK4 sub-step inside a communication step; > 0",
    );
    let max_joint_rate = joint_array(
        chain,
        RATE,
        "max_joint_rate",
        Some(std::array::from_fn(|i| {
            chain.joints[i]
                .limits
                .velocity
                .unwrap_or(DEFAULT_MAX_JOINT_RATE)
        })),
        "A joint rate beyond this bound discards the step (the arm is out of its \
         specification or diverging); > 0 (default: the URDF's <limit velocity>, 1e4 where \
         it gives none)",
        &parameter,
    );
    let theta_min = joint_array(
        chain,
        ANGLE,
        "theta_min",
        Some(std::array::from_fn(|i| {
            chain.joints[i].limits.position.map_or(0.0, |l| l.0)
        })),
        "Lower position limit: a hard stop (theta held at the limit, its rate into the stop \
         set to 0, a log line once per initialization) (default: the URDF's <limit lower>, \
         0 where it gives none); < theta_max; theta_min = theta_max (0, 0 where the URDF \
         gives no limit) = no limit on that joint",
        &parameter,
    );
    let theta_max = joint_array(
        chain,
        ANGLE,
        "theta_max",
        Some(std::array::from_fn(|i| {
            chain.joints[i].limits.position.map_or(0.0, |l| l.1)
        })),
        "Upper position limit: a hard stop as theta_min (default: the URDF's <limit upper>, \
         0 where it gives none); > theta_min; theta_max = theta_min = no limit on that joint",
        &parameter,
    );
    // The paper plant's option enum, so both plants read the same start values.
    let kt_source = b.borrow_mut().option(
        "kt_source",
        KtSource::Schedule,
        "Where KT comes from: the schedule parameters or the KT input",
    );
    let vars = PlantVariables {
        u,
        kt,
        theta,
        theta_dot,
        x,
        x_dot,
        tau,
        theta0,
        theta_dot0,
        kt0,
        kt1,
        kt2,
        t_kt1,
        t_kt2,
        gravity,
        damping,
        max_substep,
        max_joint_rate,
        theta_min,
        theta_max,
        kt_source,
    };
    (b.into_inner().finish(), vars)
}

/// The model description's facts for the plant of `chain` named `identifier`.
fn info_for<const N: usize>(identifier: &str, chain: &Chain<N>) -> (ModelInfo, PlantVariables) {
    let (variables, vars) = table(chain);
    let joints = chain
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let info = ModelInfo {
        identifier: Cow::Owned(identifier.to_string()),
        description: Cow::Owned(format!(
            "Serial arm '{}' from resources/robot.urdf ({N} moving joints: {joints}; tip \
             '{}', task {}) with DC motors, M(theta) theta_ddot + C theta_dot + g + D \
             theta_dot = KT u (Zhou et al., Complexity 2020, 5070354, (1)-(3), with gravity \
             and viscous friction), KT piecewise constant in time or an input",
            chain.name, chain.tip_link, chain.task
        )),
        variables: variables.into(),
        enumerations: vec![KtSource::enumeration()].into(),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: super::robot_controller::DEFAULT_STOP_TIME,
            step_size: super::robot_controller::DEFAULT_STEP,
        },
    };
    (info, vars)
}

/// The interface of the plant FMU of the robot in `resources` (what `fmi2Instantiate`
/// builds too, so the GUID of the packed model description matches the binary's).
pub fn model_info<const N: usize>(resources: &RobotResources) -> Result<ModelInfo, String> {
    let chain = resources.chain::<N>()?;
    Ok(info_for(&resources.identifier, &chain).0)
}

/// What is read from the resources at instantiation and not serialized with the state.
#[derive(Clone, Debug)]
struct Robot<const N: usize> {
    /// The true arm; its gravity and damping are set from the parameters at each step.
    chain: Chain<N>,
    data: ChainData<N>,
    info: Arc<ModelInfo>,
    vars: PlantVariables,
}

impl<const N: usize> Default for Robot<N> {
    /// An empty placeholder (what serde puts in a deserialized model before
    /// [`Model::restore_unserialized`] brings the running model's robot back).
    fn default() -> Self {
        let none = Reals { vr: 0, len: 0 };
        Robot {
            chain: placeholder_chain(),
            data: ChainData::default(),
            info: Arc::new(ModelInfo {
                identifier: Cow::Borrowed(""),
                description: Cow::Borrowed(""),
                variables: Vec::new().into(),
                enumerations: Vec::new().into(),
                default_experiment: DefaultExperiment {
                    start_time: 0.0,
                    stop_time: 0.0,
                    step_size: 0.0,
                },
            }),
            vars: PlantVariables {
                u: none,
                kt: none,
                theta: none,
                theta_dot: none,
                x: none,
                x_dot: none,
                tau: none,
                theta0: none,
                theta_dot0: none,
                kt0: none,
                kt1: none,
                kt2: none,
                t_kt1: none,
                t_kt2: none,
                gravity: none,
                damping: none,
                max_substep: none,
                max_joint_rate: none,
                theta_min: none,
                theta_max: none,
                kt_source: Choice::at(0),
            },
        }
    }
}

fn placeholder_chain<const N: usize>() -> Chain<N> {
    Chain {
        name: String::new(),
        root_link: String::new(),
        joints: std::array::from_fn(|_| Joint {
            name: String::new(),
            child_link: String::new(),
            kind: JointKind::Revolute,
            axis: Vector3::z(),
            origin_rotation: Matrix3::identity(),
            origin_translation: Vector3::zeros(),
            damping: 0.0,
            limits: Default::default(),
        }),
        bodies: [BodyInertia::zero(); N],
        tip_link: String::new(),
        tip_offset: Vector3::zeros(),
        task: Task::Xy,
        gravity: Vector3::zeros(),
        kinematic_parameters: Vec::new(),
    }
}

/// The plant FMU model of an N-joint arm; its state (θ, θ̇) lives in the store's outputs.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RobotPlant<const N: usize> {
    #[serde(skip)]
    robot: Robot<N>,
    /// A hard stop acted and was logged (once per initialization).
    #[serde(default)]
    stop_noted: bool,
}

/// The plant of a 2-joint arm (task xy), one FMU binary.
pub type RobotPlant2 = RobotPlant<2>;
/// The plant of a 3-joint arm (task xyz), one FMU binary.
pub type RobotPlant3 = RobotPlant<3>;

impl<const N: usize> RobotPlant<N> {
    /// The plant of the robot `resources` describes.
    pub fn from_resources(resources: &RobotResources) -> Result<Self, String> {
        let chain = resources.chain::<N>()?;
        let (info, vars) = info_for(&resources.identifier, &chain);
        Ok(RobotPlant {
            robot: Robot {
                chain,
                data: ChainData::default(),
                info: Arc::new(info),
                vars,
            },
            stop_noted: false,
        })
    }

    /// KT at time `t`: the schedule, or the input.
    fn actuator_gain(&self, store: &Store, t: f64) -> SVector<f64, N> {
        let v = &self.robot.vars;
        if store.option(v.kt_source) == KtSource::Input {
            store.vector(v.kt.vr)
        } else if t < store.real(v.t_kt1.vr) {
            store.vector(v.kt0.vr)
        } else if t < store.real(v.t_kt2.vr) {
            store.vector(v.kt1.vr)
        } else {
            store.vector(v.kt2.vr)
        }
    }

    /// Writes x, ẋ (true kinematics) and τ for the state in the store.
    fn write_outputs(&mut self, store: &mut Store, torque: &SVector<f64, N>) {
        let v = self.robot.vars;
        let theta: SVector<f64, N> = store.vector(v.theta.vr);
        let theta_dot: SVector<f64, N> = store.vector(v.theta_dot.vr);
        let (x, x_dot) = task_motion(&self.robot.chain, &mut self.robot.data, &theta, &theta_dot);
        store.set_vector(v.x.vr, &x);
        store.set_vector(v.x_dot.vr, &x_dot);
        store.set_vector(v.tau.vr, torque);
    }

    /// Gravity and friction from the parameters into the arm (a few copies, no
    /// allocation: they are parameters of the model, read when the step uses them).
    fn apply_parameters(&mut self, store: &Store) {
        let v = self.robot.vars;
        self.robot.chain.gravity = store.vector(v.gravity.vr);
        for i in 0..N {
            self.robot.chain.joints[i].damping = store.real(v.damping.at(i));
        }
    }
}

impl<const N: usize> Model for RobotPlant<N> {
    fn instantiate(resources: Option<&Path>) -> Result<Self, String> {
        let dir = resources.ok_or(
            "no resources folder (fmuResourceLocation missing or not a local file: URI): \
             the robot description is in resources/robot.urdf",
        )?;
        Self::from_resources(&RobotResources::read(dir)?)
    }

    fn info(&self) -> Arc<ModelInfo> {
        self.robot.info.clone()
    }

    fn restore_unserialized(&mut self, running: &Self) {
        self.robot = running.robot.clone();
    }

    fn initial_outputs(&mut self, store: &mut Store, time: f64) {
        let v = self.robot.vars;
        let theta0: SVector<f64, N> = store.vector(v.theta0.vr);
        let theta_dot0: SVector<f64, N> = store.vector(v.theta_dot0.vr);
        store.set_vector(v.theta.vr, &theta0);
        store.set_vector(v.theta_dot.vr, &theta_dot0);
        let u: SVector<f64, N> = store.vector(v.u.vr);
        let torque = self.actuator_gain(store, time).component_mul(&u);
        self.write_outputs(store, &torque);
    }

    fn exit_initialization(
        &mut self,
        store: &mut Store,
        time: f64,
        _log: &mut dyn Log,
    ) -> Result<(), String> {
        let v = self.robot.vars;
        for (name, r) in [
            ("theta0", v.theta0),
            ("theta_dot0", v.theta_dot0),
            ("KT0", v.kt0),
            ("KT1", v.kt1),
            ("KT2", v.kt2),
            ("gravity", v.gravity),
        ] {
            for i in 0..r.len {
                let x = store.real(r.at(i));
                if !x.is_finite() {
                    return Err(format!("{name}[{}] = {x} must be finite", i + 1));
                }
            }
        }
        for i in 0..N {
            let d = store.real(v.damping.at(i));
            if !(d.is_finite() && d >= 0.0) {
                return Err(format!("damping[{}] = {d} must be finite and >= 0", i + 1));
            }
        }
        let (t1, t2) = (store.real(v.t_kt1.vr), store.real(v.t_kt2.vr));
        if t1.is_nan() || t2.is_nan() || t2 < t1 {
            return Err(format!("t_KT1 = {t1}, t_KT2 = {t2}: need t_KT1 <= t_KT2"));
        }
        let substep = store.real(v.max_substep.vr);
        if !(substep.is_finite() && substep > 0.0) {
            return Err(format!("max_substep = {substep} must be finite and > 0"));
        }
        for i in 0..N {
            let bound = store.real(v.max_joint_rate.at(i));
            if bound.is_nan() || bound <= 0.0 {
                return Err(format!("max_joint_rate[{}] = {bound} must be > 0", i + 1));
            }
            let (lo, hi) =
                position_limits(store.real(v.theta_min.at(i)), store.real(v.theta_max.at(i)));
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(format!(
                    "theta_min[{0}] = {lo} must be < theta_max[{0}] = {hi} (equal: no limit), \
                     neither NaN",
                    i + 1
                ));
            }
            let q0 = store.real(v.theta0.at(i));
            if q0 < lo || q0 > hi {
                return Err(format!(
                    "theta0[{0}] = {q0} lies outside the position limits [theta_min[{0}], \
                     theta_max[{0}]] = [{lo}, {hi}] of joint '{1}'",
                    i + 1,
                    self.robot.chain.joints[i].name
                ));
            }
        }
        self.stop_noted = false;
        self.initial_outputs(store, time);
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        log: &mut dyn Log,
    ) -> StepOutcome {
        let v = self.robot.vars;
        // KT held over the step at its value at the midpoint (as in the paper plant): a
        // switch time on a step boundary is never blurred by rounding.
        let kt = self.actuator_gain(store, time + 0.5 * step);
        let u: SVector<f64, N> = store.vector(v.u.vr);
        let torque = kt.component_mul(&u);
        let n = substeps(step, store.real(v.max_substep.vr));
        if n > 1e7 {
            return StepOutcome::Discard {
                message: format!(
                    "a step of {step} s needs {n} RK4 sub-steps of max_substep; refusing \
                     (take smaller communication steps)"
                ),
                terminate: false,
            };
        }
        self.apply_parameters(store);
        let mut theta: SVector<f64, N> = store.vector(v.theta.vr);
        let mut theta_dot: SVector<f64, N> = store.vector(v.theta_dot.vr);
        let bound: SVector<f64, N> = store.vector(v.max_joint_rate.vr);
        let mut stops = HardStops::none();
        for i in 0..N {
            (stops.lower[i], stops.upper[i]) =
                position_limits(store.real(v.theta_min.at(i)), store.real(v.theta_max.at(i)));
        }
        let robot = &mut self.robot;
        let Some(stopped) = integrate(
            &robot.chain,
            &mut robot.data,
            &mut theta,
            &mut theta_dot,
            &torque,
            step / n,
            n as u64,
            &bound,
            &stops,
        ) else {
            return StepOutcome::Discard {
                message: format!(
                    "the arm diverges (a joint rate beyond max_joint_rate = {:?}, or not \
                     finite) within [{time}, {}] with u = {:?} A; state kept at t = {time}",
                    bound.as_slice(),
                    time + step,
                    u.as_slice()
                ),
                terminate: true,
            };
        };
        if stopped && !self.stop_noted {
            self.stop_noted = true;
            if log.enabled(Category::Warning) {
                log.warning(&format!(
                    "t = {time}: a joint reached its position limit [theta_min, theta_max] \
                     (theta = {:?}): hard stop, the joint held at the limit and its rate into \
                     it set to 0 (logged once per initialization)",
                    theta.as_slice()
                ));
            }
        }
        store.set_vector(v.theta.vr, &theta);
        store.set_vector(v.theta_dot.vr, &theta_dot);
        self.write_outputs(store, &torque);
        StepOutcome::Ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Task;
    use nalgebra::{Vector2, Vector4};

    use crate::chain::urdf::robots_chain as robot;

    /// The general plant's θ̈ of the paper's arm equals the paper plant's closed form
    /// (src/robot.rs) with ϕd = [0.6278, 0.2875, 0.1162, 0.2013]: the URDF is that arm
    /// (docs/chain.md), so only rounding separates them.
    #[test]
    fn paper_arm_acceleration_is_the_closed_form() {
        let chain: Chain<2> = robot("planar_2r_paper.urdf", "tool", Task::Xy);
        let phi_d = Vector4::new(0.6278, 0.2875, 0.1162, 0.2013);
        let mut data = ChainData::default();
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let t = k as f64;
            let q = Vector2::new((1.3 * t).sin() * 3.0, (0.7 * t).cos() * 3.0);
            let qd = Vector2::new((2.1 * t).sin() * 4.0, (1.9 * t).cos() * 4.0);
            let tau = Vector2::new((0.9 * t).cos() * 5.0, (3.1 * t).sin() * 5.0);
            let ours = acceleration(&chain, &mut data, &q, &qd, &tau).unwrap();
            let paper = crate::robot::forward_dynamics(&q, &qd, &phi_d, &tau).unwrap();
            worst = worst.max((ours - paper).amax() / paper.amax().max(1.0));
        }
        assert!(worst < 1e-12, "relative difference {worst:e}");
    }

    /// With τ = 0 and no friction the RK4 plant keeps the energy (kinetic + potential,
    /// gravity on) to the integrator's error: O(h⁴) per unit time, here < 1e-9 relative
    /// over 2 s at h = 1e-4 s (drift measured 1e-12-ish; the bound is loose but would
    /// catch a wrong sign in C or g, which gives a drift of order 1).
    #[test]
    fn energy_is_conserved_without_input_and_friction() {
        fn check<const N: usize>(mut chain: Chain<N>) {
            for j in chain.joints.iter_mut() {
                j.damping = 0.0;
            }
            let mut data = ChainData::default();
            let mut q = SVector::<f64, N>::from_fn(|i, _| 0.3 + 0.2 * i as f64);
            let mut qd = SVector::<f64, N>::from_fn(|i, _| 1.5 - 0.9 * i as f64);
            if chain.joints[N - 1].kind == crate::chain::JointKind::Prismatic {
                q[N - 1] = -0.1;
                qd[N - 1] = 0.2;
            }
            let zero = SVector::<f64, N>::zeros();
            let e0 = energy(&chain, &mut data, &q, &qd);
            let mut drift: f64 = 0.0;
            let (q0, qd0) = (q, qd);
            for _ in 0..200 {
                assert!(integrate(
                    &chain,
                    &mut data,
                    &mut q,
                    &mut qd,
                    &zero,
                    1e-4,
                    100,
                    &SVector::repeat(1e4),
                    &HardStops::none(),
                )
                .is_some());
                let e = energy(&chain, &mut data, &q, &qd);
                drift = drift.max((e - e0).abs() / e0.abs().max(1.0));
            }
            assert!(drift < 1e-9, "{}: energy drift {drift:e}", chain.name);
            assert!((q - q0).amax() > 0.1 && (qd - qd0).amax() > 0.1, "it moved");
        }
        check(robot::<2>("planar_2r_paper.urdf", "tool", Task::Xy));
        check(robot::<3>("puma560_3dof.urdf", "wrist", Task::Xyz));
        check(robot::<3>("scara_3dof.urdf", "tool", Task::Xyz));
    }

    fn resources(file: &str, tip: &str, task: Task) -> RobotResources {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file);
        RobotResources {
            identifier: "TestPlant".into(),
            tip: tip.into(),
            task,
            urdf: std::fs::read_to_string(path).unwrap(),
            phi_k_uncertainty: crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
            sub_chain: Default::default(),
        }
    }

    /// The packer's model description and the instance's interface are one: same table,
    /// same GUID; every table passes the layer's checks; prismatic entries get their units.
    #[test]
    fn interface_of_every_robot() {
        use crate::fmi2::variables::{check_table, Kind};
        fn check<const N: usize>(r: &RobotResources) {
            let info = model_info::<N>(r).unwrap();
            check_table(&info.variables, &info.enumerations).unwrap();
            let plant = RobotPlant::<N>::from_resources(r).unwrap();
            assert_eq!(*plant.info(), info);
            assert_eq!(crate::fmi2::guid(&plant.info()), crate::fmi2::guid(&info));
            let unit = |name: &str| {
                info.variables
                    .iter()
                    .find(|v| v.name == name)
                    .map(|v| match v.kind {
                        Kind::Real { unit } => unit,
                        _ => "",
                    })
                    .unwrap_or_else(|| panic!("{name}"))
            };
            if r.urdf.contains("prismatic") {
                assert_eq!(unit("theta[3]"), "m");
                assert_eq!(unit("tau[3]"), "N");
                assert_eq!(unit("KT0[3]"), "N/A");
                assert_eq!(unit("theta[1]"), "rad");
            } else {
                assert_eq!(unit("theta"), "rad");
                assert_eq!(unit("tau"), "N.m");
            }
        }
        check::<2>(&resources("planar_2r_paper.urdf", "tool", Task::Xy));
        check::<3>(&resources("puma560_3dof.urdf", "wrist", Task::Xyz));
        check::<3>(&resources("scara_3dof.urdf", "tool", Task::Xyz));
        let e = model_info::<3>(&resources("planar_2r_paper.urdf", "tool", Task::Xy));
        assert!(e.is_err());
    }

    #[test]
    fn substeps_of_the_canonical_step() {
        assert_eq!(substeps(1e-4, 2.5e-5), 4.0);
        assert_eq!(substeps(1e-4, 1e-4), 1.0);
        assert_eq!(substeps(1e-5, 1e-4), 1.0);
        assert_eq!(substeps(1.1e-4, 1e-4), 2.0);
    }
}
