//! `PlanarArmPlant`: the paper's 2-DOF planar arm with DC motors,
//! M(θ)θ̈ + C(θ, θ̇)θ̇ = KT u, (1)-(3), with a time-varying actuator gain KT(t).
//! Across each communication step u is held and the state is integrated by RK4 with
//! sub-steps of at most `max_substep`.

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, LazyLock};

use nalgebra::{Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::fmi2::model::{DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::{Choice, EnumerationItem, OptionEnum, Reals, TableBuilder};
use crate::paper;
use crate::robot::{self, ArmGeometry};

const KT_SOURCE_ITEMS: &[EnumerationItem] = &[
    EnumerationItem {
        name: "schedule",
        description: "KT0 before t_KT1, KT1 until t_KT2, KT2 after (parameters)",
    },
    EnumerationItem {
        name: "input",
        description: "The input KT",
    },
];

/// Where the actuator gain KT comes from (option `kt_source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KtSource {
    Schedule,
    Input,
}

impl OptionEnum for KtSource {
    const TYPE_NAME: &'static str = "ActuatorGainSource";
    const VARIANTS: &'static [Self] = &[KtSource::Schedule, KtSource::Input];
    const ITEMS: &'static [EnumerationItem] = KT_SOURCE_ITEMS;
}

/// The plant model; its state (θ, θ̇) lives in the store's outputs.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Plant {
    /// The true kinematic parameters ϕk of (40), from the fixed geometry parameters
    /// (computed once at initialization, not at every step).
    phi_k: [f64; 3],
}

/// The arm's constants for one step.
struct Arm {
    phi_d: Vector4<f64>,
    torque: Vector2<f64>,
}

impl Arm {
    /// θ̈ = M⁻¹ (KT u - C θ̇), (1); `None` where M is not invertible.
    #[inline]
    fn acceleration(&self, theta: &Vector2<f64>, theta_dot: &Vector2<f64>) -> Option<Vector2<f64>> {
        robot::forward_dynamics(theta, theta_dot, &self.phi_d, &self.torque)
    }

    /// One classical RK4 step of (θ, θ̇) over `h`.
    fn rk4(&self, theta: &mut Vector2<f64>, theta_dot: &mut Vector2<f64>, h: f64) -> Option<()> {
        let (q, v) = (*theta, *theta_dot);
        let a1 = self.acceleration(&q, &v)?;
        let (q2, v2) = (q + v * (h / 2.0), v + a1 * (h / 2.0));
        let a2 = self.acceleration(&q2, &v2)?;
        let (q3, v3) = (q + v2 * (h / 2.0), v + a2 * (h / 2.0));
        let a3 = self.acceleration(&q3, &v3)?;
        let (q4, v4) = (q + v3 * h, v + a3 * h);
        let a4 = self.acceleration(&q4, &v4)?;
        *theta = q + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        *theta_dot = v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
        Some(())
    }
}

fn geometry(store: &Store) -> ArmGeometry {
    ArmGeometry {
        l1: store.real(vars().l1.vr),
        l2: store.real(vars().l2.vr),
        lo: store.real(vars().lo.vr),
        theta_o: store.real(vars().theta_o.vr),
    }
}

/// KT at time `t`: the schedule, or the input.
fn actuator_gain(store: &Store, t: f64) -> Vector2<f64> {
    let vars = vars();
    if store.option(vars.kt_source) == KtSource::Input {
        store.vector(vars.kt.vr)
    } else if t < store.real(vars.t_kt1.vr) {
        store.vector(vars.kt0.vr)
    } else if t < store.real(vars.t_kt2.vr) {
        store.vector(vars.kt1.vr)
    } else {
        store.vector(vars.kt2.vr)
    }
}

/// Writes x, ẋ (true kinematics) and τ for the state in the store.
fn write_outputs(store: &mut Store, phi_k: &Vector3<f64>, torque: &Vector2<f64>) {
    let vars = vars();
    let theta: Vector2<f64> = store.vector(vars.theta.vr);
    let theta_dot: Vector2<f64> = store.vector(vars.theta_dot.vr);
    let trig = robot::Trig::new(&theta);
    store.set_vector(vars.x.vr, &robot::forward_kinematics_at(&trig, phi_k));
    store.set_vector(
        vars.x_dot.vr,
        &(robot::jacobian_at(&trig, phi_k) * theta_dot),
    );
    store.set_vector(vars.tau.vr, torque);
}

/// The plant's variables: one handle per variable, in the order of the table, from one
/// declaration ([`declare`]) that computes the value references.
#[derive(Debug)]
pub struct Vars {
    pub u: Reals,
    pub kt: Reals,
    pub theta: Reals,
    pub theta_dot: Reals,
    pub x: Reals,
    pub x_dot: Reals,
    pub tau: Reals,
    pub phi_d: Reals,
    pub l1: Reals,
    pub l2: Reals,
    pub lo: Reals,
    pub theta_o: Reals,
    pub theta0: Reals,
    pub theta_dot0: Reals,
    pub kt0: Reals,
    pub kt1: Reals,
    pub kt2: Reals,
    pub t_kt1: Reals,
    pub t_kt2: Reals,
    pub max_substep: Reals,
    pub max_joint_rate: Reals,
    pub kt_source: Choice<KtSource>,
}

/// Borrowed start values (the table keeps them without a copy).
fn s(values: &'static [f64]) -> Cow<'static, [f64]> {
    Cow::Borrowed(values)
}

/// The one declaration of the plant's interface: the paper's arm and case 1's KT schedule
/// ([`paper`]).
fn declare() -> (Vars, ModelInfo) {
    let mut t = TableBuilder::new();
    let kt = paper::CASE1.kt;
    let vars = Vars {
        u: t.input(
            "u",
            2,
            "A",
            s(&[0.0]),
            "Motor currents u, held over each communication step",
        ),
        kt: t.input(
            "KT",
            2,
            "N.m/A",
            s(&paper::KT0),
            "Actuator gain KT (used when kt_source = input)",
        ),
        theta: t.state_output("theta", 2, "rad", "Joint angles theta"),
        theta_dot: t.state_output("theta_dot", 2, "rad/s", "Joint rates theta_dot"),
        x: t.state_output(
            "x",
            2,
            "m",
            "End-effector position x = f(theta), (40), true kinematics",
        ),
        x_dot: t.state_output(
            "x_dot",
            2,
            "m/s",
            "End-effector velocity x_dot = J(theta) theta_dot, true kinematics",
        ),
        tau: t.output("tau", 2, "N.m", "Joint torque KT u over the last step"),
        phi_d: t.parameter(
            "phi_d",
            4,
            "kg.m2",
            s(&paper::PHI_D),
            "Dynamic parameters [a1, a2, a3, a4] of M and C",
        ),
        l1: t.parameter("l1", 1, "m", s(&[paper::L1]), "Length of link 1"),
        l2: t.parameter("l2", 1, "m", s(&[paper::L2]), "Length of link 2"),
        lo: t.parameter("lo", 1, "m", s(&[paper::LO]), "Tool offset length"),
        theta_o: t.parameter(
            "theta_o",
            1,
            "rad",
            s(&[paper::THETA_O]),
            "Tool offset angle; phi_k = [l1, l2 + lo cos theta_o, lo sin theta_o]",
        ),
        theta0: t.parameter(
            "theta0",
            2,
            "rad",
            s(&paper::THETA0),
            "Initial joint angles",
        ),
        theta_dot0: t.parameter("theta_dot0", 2, "rad/s", s(&[0.0]), "Initial joint rates"),
        kt0: t.parameter(
            "KT0",
            2,
            "N.m/A",
            kt[0].to_vec(),
            "Actuator gain for t < t_KT1 (kt_source = schedule)",
        ),
        kt1: t.parameter(
            "KT1",
            2,
            "N.m/A",
            kt[1].to_vec(),
            "Actuator gain for t_KT1 <= t < t_KT2",
        ),
        kt2: t.parameter(
            "KT2",
            2,
            "N.m/A",
            kt[2].to_vec(),
            "Actuator gain for t >= t_KT2",
        ),
        t_kt1: t.parameter(
            "t_KT1",
            1,
            "s",
            s(&[paper::KT_SWITCH_TIMES[0]]),
            "First switching time of the KT schedule",
        ),
        t_kt2: t.parameter(
            "t_KT2",
            1,
            "s",
            s(&[paper::KT_SWITCH_TIMES[1]]),
            "Second switching time of the KT schedule; >= t_KT1",
        ),
        max_substep: t.parameter(
            "max_substep",
            1,
            "s",
            s(&[2.5e-5]),
            "Largest RK4 sub-step inside a communication step; > 0",
        ),
        max_joint_rate: t.parameter(
            "max_joint_rate",
            1,
            "rad/s",
            s(&[1e4]),
            "A joint rate beyond this counts as divergence: the step is discarded",
        ),
        kt_source: t.option(
            "kt_source",
            KtSource::Schedule,
            "Where KT comes from: the schedule parameters or the KT input",
        ),
    };
    let info = ModelInfo {
        identifier: Cow::Borrowed(Plant::MODEL_IDENTIFIER),
        description: Cow::Borrowed(
            "2-DOF planar arm in a horizontal plane with DC motors, M(theta) theta_ddot + C \
             theta_dot = KT u (Zhou et al., Complexity 2020, 5070354, (1)-(3)), KT piecewise \
             constant in time or an input",
        ),
        variables: t.finish().into(),
        enumerations: vec![KtSource::enumeration()].into(),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 20.0,
            step_size: 1e-4,
        },
    };
    (vars, info)
}

static DECLARED: LazyLock<(Vars, Arc<ModelInfo>)> = LazyLock::new(|| {
    let (vars, info) = declare();
    (vars, Arc::new(info))
});

/// The plant's variable handles (value references: `vars().u.vr`).
pub fn vars() -> &'static Vars {
    &DECLARED.0
}

impl Plant {
    pub const MODEL_IDENTIFIER: &'static str = "PlanarArmPlant";

    /// The interface (what modelDescription.xml is generated from).
    pub fn interface() -> &'static ModelInfo {
        &DECLARED.1
    }

    /// The model before initialization.
    pub fn new() -> Self {
        Plant::default()
    }
}

impl Model for Plant {
    fn instantiate(_resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self::new())
    }

    fn info(&self) -> Arc<ModelInfo> {
        DECLARED.1.clone()
    }

    fn initial_outputs(&mut self, store: &mut Store, time: f64) {
        let theta0: Vector2<f64> = store.vector(vars().theta0.vr);
        let theta_dot0: Vector2<f64> = store.vector(vars().theta_dot0.vr);
        store.set_vector(vars().theta.vr, &theta0);
        store.set_vector(vars().theta_dot.vr, &theta_dot0);
        let u: Vector2<f64> = store.vector(vars().u.vr);
        let torque = actuator_gain(store, time).component_mul(&u);
        let phi_k = geometry(store).phi_k();
        self.phi_k = [phi_k[0], phi_k[1], phi_k[2]];
        write_outputs(store, &phi_k, &torque);
    }

    fn exit_initialization(
        &mut self,
        store: &mut Store,
        time: f64,
        _log: &mut dyn Log,
    ) -> Result<(), String> {
        for (name, first, len) in [
            ("phi_d", vars().phi_d.vr, 4),
            ("theta0", vars().theta0.vr, 2),
            ("theta_dot0", vars().theta_dot0.vr, 2),
            ("KT0", vars().kt0.vr, 2),
            ("KT1", vars().kt1.vr, 2),
            ("KT2", vars().kt2.vr, 2),
        ] {
            for i in 0..len {
                let v = store.real(first + i);
                if !v.is_finite() {
                    return Err(format!("{name}[{}] = {v} must be finite", i + 1));
                }
            }
        }
        for (name, at) in [
            ("l1", vars().l1.vr),
            ("l2", vars().l2.vr),
            ("lo", vars().lo.vr),
        ] {
            let v = store.real(at);
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be finite and >= 0"));
            }
        }
        let theta_o = store.real(vars().theta_o.vr);
        if !theta_o.is_finite() {
            return Err(format!("theta_o = {theta_o} must be finite"));
        }
        let phi_d: Vector4<f64> = store.vector(vars().phi_d.vr);
        // M(θ) is positive definite for every θ2 iff a2 > 0 and
        // a2 (a1 - a2) > max over θ2 of (a3 c2 + a4 s2)^2 = a3² + a4² (expand det M).
        let (a1, a2, a3, a4) = (phi_d[0], phi_d[1], phi_d[2], phi_d[3]);
        if !(a2 > 0.0 && a2 * (a1 - a2) > a3 * a3 + a4 * a4) {
            return Err(format!(
                "phi_d = [{a1}, {a2}, {a3}, {a4}] does not give a positive definite inertia \
                 M(theta) for every theta (needs a2 > 0 and a2 (a1 - a2) > a3^2 + a4^2)"
            ));
        }
        let (t1, t2) = (store.real(vars().t_kt1.vr), store.real(vars().t_kt2.vr));
        if t1.is_nan() || t2.is_nan() || t2 < t1 {
            return Err(format!("t_KT1 = {t1}, t_KT2 = {t2}: need t_KT1 <= t_KT2"));
        }
        let substep = store.real(vars().max_substep.vr);
        if !(substep.is_finite() && substep > 0.0) {
            return Err(format!("max_substep = {substep} must be finite and > 0"));
        }
        let bound = store.real(vars().max_joint_rate.vr);
        if bound.is_nan() || bound <= 0.0 {
            return Err(format!("max_joint_rate = {bound} must be > 0"));
        }
        self.initial_outputs(store, time);
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        _log: &mut dyn Log,
    ) -> StepOutcome {
        let vars = vars();
        // KT is held over the step at its value at the step's midpoint, so a switch
        // time that falls on a step boundary is never blurred by rounding.
        let kt = actuator_gain(store, time + 0.5 * step);
        let u: Vector2<f64> = store.vector(vars.u.vr);
        let arm = Arm {
            phi_d: store.vector(vars.phi_d.vr),
            torque: kt.component_mul(&u),
        };
        // The fewest equal sub-steps of at most max_substep; the factor keeps a ratio that
        // rounding lifts just above an integer (1e-4 / 2.5e-5) from costing a sub-step more.
        let substeps = (step / store.real(vars.max_substep.vr) * (1.0 - 1e-12))
            .ceil()
            .max(1.0);
        if substeps > 1e7 {
            return StepOutcome::Discard {
                message: format!(
                    "a step of {step} s needs {substeps} RK4 sub-steps of max_substep; \
                     refusing (take smaller communication steps)"
                ),
                terminate: false,
            };
        }
        let h = step / substeps;
        let mut theta: Vector2<f64> = store.vector(vars.theta.vr);
        let mut theta_dot: Vector2<f64> = store.vector(vars.theta_dot.vr);
        let bound = store.real(vars.max_joint_rate.vr);
        for _ in 0..substeps as u64 {
            let ok = arm.rk4(&mut theta, &mut theta_dot, h).is_some()
                && theta.iter().chain(theta_dot.iter()).all(|v| v.is_finite())
                && theta_dot.amax() <= bound;
            if !ok {
                return StepOutcome::Discard {
                    message: format!(
                        "the arm diverges (|theta_dot| > max_joint_rate = {bound} rad/s or not \
                         finite) within [{time}, {}] with u = [{}, {}] A; state kept at t = {time}",
                        time + step,
                        u[0],
                        u[1]
                    ),
                    terminate: true,
                };
            }
        }
        store.set_vector(vars.theta.vr, &theta);
        store.set_vector(vars.theta_dot.vr, &theta_dot);
        write_outputs(store, &Vector3::from(self.phi_k), &arm.torque);
        StepOutcome::Ok
    }
}
