//! `PlanarArmPlant`: the paper's 2-DOF planar arm with DC motors,
//! M(θ)θ̈ + C(θ, θ̇)θ̇ = KT u, (1)-(3), with a time-varying actuator gain KT(t).
//! Across each communication step u is held and the state is integrated by RK4 with
//! sub-steps of at most `max_substep`.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_6};

use nalgebra::{Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, LazyLock};

use crate::fmi2::model::{DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::{EnumerationItem, EnumerationType, VarSpec};
use crate::robot::{self, ArmGeometry};

/// Value references (Reals unless noted).
pub mod vr {
    pub const U: u32 = 0;
    pub const KT: u32 = 2;
    pub const THETA: u32 = 4;
    pub const THETA_DOT: u32 = 6;
    pub const X: u32 = 8;
    pub const X_DOT: u32 = 10;
    pub const TAU: u32 = 12;
    pub const PHI_D: u32 = 14;
    pub const L1: u32 = 18;
    pub const L2: u32 = 19;
    pub const LO: u32 = 20;
    pub const THETA_O: u32 = 21;
    pub const THETA0: u32 = 22;
    pub const THETA_DOT0: u32 = 24;
    pub const KT0: u32 = 26;
    pub const KT1: u32 = 28;
    pub const KT2: u32 = 30;
    pub const T_KT1: u32 = 32;
    pub const T_KT2: u32 = 33;
    pub const MAX_SUBSTEP: u32 = 34;
    pub const MAX_JOINT_RATE: u32 = 35;
    /// Integer (Enumeration) value references.
    pub const KT_SOURCE: u32 = 0;
}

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
const KT_FROM_SCHEDULE: i32 = 1;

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
        l1: store.real(vr::L1),
        l2: store.real(vr::L2),
        lo: store.real(vr::LO),
        theta_o: store.real(vr::THETA_O),
    }
}

/// KT at time `t`: the schedule, or the input.
fn actuator_gain(store: &Store, t: f64) -> Vector2<f64> {
    if store.integer(vr::KT_SOURCE) != KT_FROM_SCHEDULE {
        store.vector(vr::KT)
    } else if t < store.real(vr::T_KT1) {
        store.vector(vr::KT0)
    } else if t < store.real(vr::T_KT2) {
        store.vector(vr::KT1)
    } else {
        store.vector(vr::KT2)
    }
}

/// Writes x, ẋ (true kinematics) and τ for the state in the store.
fn write_outputs(store: &mut Store, phi_k: &Vector3<f64>, torque: &Vector2<f64>) {
    let theta: Vector2<f64> = store.vector(vr::THETA);
    let theta_dot: Vector2<f64> = store.vector(vr::THETA_DOT);
    let trig = robot::Trig::new(&theta);
    store.set_vector(vr::X, &robot::forward_kinematics_at(&trig, phi_k));
    store.set_vector(vr::X_DOT, &(robot::jacobian_at(&trig, phi_k) * theta_dot));
    store.set_vector(vr::TAU, torque);
}

impl Plant {
    pub const MODEL_IDENTIFIER: &'static str = "PlanarArmPlant";
    pub const DESCRIPTION: &'static str = "2-DOF planar arm in a horizontal plane with DC \
        motors, M(theta) theta_ddot + C theta_dot = KT u (Zhou et al., Complexity 2020, \
        5070354, (1)-(3)), KT piecewise constant in time or an input";
    pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-4,
    };
    pub const ENUMERATIONS: &'static [EnumerationType] = &[EnumerationType {
        name: "ActuatorGainSource",
        items: KT_SOURCE_ITEMS,
    }];
    pub const VARIABLES: &'static [VarSpec] = &[
        VarSpec::input(
            "u",
            2,
            vr::U,
            "A",
            &[0.0],
            "Motor currents u, held over each communication step",
        ),
        VarSpec::input(
            "KT",
            2,
            vr::KT,
            "N.m/A",
            &[1.2, 1.0],
            "Actuator gain KT (used when kt_source = input)",
        ),
        VarSpec::output("theta", 2, vr::THETA, "rad", "Joint angles theta"),
        VarSpec::output(
            "theta_dot",
            2,
            vr::THETA_DOT,
            "rad/s",
            "Joint rates theta_dot",
        ),
        VarSpec::output(
            "x",
            2,
            vr::X,
            "m",
            "End-effector position x = f(theta), (40), true kinematics",
        ),
        VarSpec::output(
            "x_dot",
            2,
            vr::X_DOT,
            "m/s",
            "End-effector velocity x_dot = J(theta) theta_dot, true kinematics",
        ),
        VarSpec::output(
            "tau",
            2,
            vr::TAU,
            "N.m",
            "Joint torque KT u over the last step",
        ),
        VarSpec::parameter(
            "phi_d",
            4,
            vr::PHI_D,
            "kg.m2",
            &[0.6278, 0.2875, 0.1162, 0.2013],
            "Dynamic parameters [a1, a2, a3, a4] of M and C",
        ),
        VarSpec::parameter("l1", 1, vr::L1, "m", &[0.31], "Length of link 1"),
        VarSpec::parameter("l2", 1, vr::L2, "m", &[0.35], "Length of link 2"),
        VarSpec::parameter("lo", 1, vr::LO, "m", &[0.10], "Tool offset length"),
        VarSpec::parameter(
            "theta_o",
            1,
            vr::THETA_O,
            "rad",
            &[FRAC_PI_4],
            "Tool offset angle; phi_k = [l1, l2 + lo cos theta_o, lo sin theta_o]",
        ),
        VarSpec::parameter(
            "theta0",
            2,
            vr::THETA0,
            "rad",
            &[FRAC_PI_2, FRAC_PI_6],
            "Initial joint angles",
        ),
        VarSpec::parameter(
            "theta_dot0",
            2,
            vr::THETA_DOT0,
            "rad/s",
            &[0.0],
            "Initial joint rates",
        ),
        VarSpec::parameter(
            "KT0",
            2,
            vr::KT0,
            "N.m/A",
            &[1.2, 1.0],
            "Actuator gain for t < t_KT1 (kt_source = schedule)",
        ),
        VarSpec::parameter(
            "KT1",
            2,
            vr::KT1,
            "N.m/A",
            &[1.2, 1.0],
            "Actuator gain for t_KT1 <= t < t_KT2",
        ),
        VarSpec::parameter(
            "KT2",
            2,
            vr::KT2,
            "N.m/A",
            &[1.2, 1.0],
            "Actuator gain for t >= t_KT2",
        ),
        VarSpec::parameter(
            "t_KT1",
            1,
            vr::T_KT1,
            "s",
            &[5.0],
            "First switching time of the KT schedule",
        ),
        VarSpec::parameter(
            "t_KT2",
            1,
            vr::T_KT2,
            "s",
            &[13.0],
            "Second switching time of the KT schedule; >= t_KT1",
        ),
        VarSpec::parameter(
            "max_substep",
            1,
            vr::MAX_SUBSTEP,
            "s",
            &[2.5e-5],
            "Largest RK4 sub-step inside a communication step; > 0",
        ),
        VarSpec::parameter(
            "max_joint_rate",
            1,
            vr::MAX_JOINT_RATE,
            "rad/s",
            &[1e4],
            "A joint rate beyond this counts as divergence: the step is discarded",
        ),
        VarSpec::enum_parameter(
            "kt_source",
            vr::KT_SOURCE,
            "ActuatorGainSource",
            1,
            "Where KT comes from: the schedule parameters or the KT input",
        ),
    ];

    /// The model before initialization.
    pub fn new() -> Self {
        Plant::default()
    }

    /// The interface, from the constants above.
    pub const INFO: ModelInfo = ModelInfo {
        identifier: Cow::Borrowed(Self::MODEL_IDENTIFIER),
        description: Cow::Borrowed(Self::DESCRIPTION),
        variables: Cow::Borrowed(Self::VARIABLES),
        enumerations: Cow::Borrowed(Self::ENUMERATIONS),
        default_experiment: Self::DEFAULT_EXPERIMENT,
    };
}

impl Model for Plant {
    fn instantiate(_resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self::new())
    }

    fn info(&self) -> Arc<ModelInfo> {
        static INFO: LazyLock<Arc<ModelInfo>> = LazyLock::new(|| Arc::new(Plant::INFO));
        INFO.clone()
    }

    fn initial_outputs(&mut self, store: &mut Store, time: f64) {
        let theta0: Vector2<f64> = store.vector(vr::THETA0);
        let theta_dot0: Vector2<f64> = store.vector(vr::THETA_DOT0);
        store.set_vector(vr::THETA, &theta0);
        store.set_vector(vr::THETA_DOT, &theta_dot0);
        let u: Vector2<f64> = store.vector(vr::U);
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
            ("phi_d", vr::PHI_D, 4),
            ("theta0", vr::THETA0, 2),
            ("theta_dot0", vr::THETA_DOT0, 2),
            ("KT0", vr::KT0, 2),
            ("KT1", vr::KT1, 2),
            ("KT2", vr::KT2, 2),
        ] {
            for i in 0..len {
                let v = store.real(first + i);
                if !v.is_finite() {
                    return Err(format!("{name}[{}] = {v} must be finite", i + 1));
                }
            }
        }
        for (name, at) in [("l1", vr::L1), ("l2", vr::L2), ("lo", vr::LO)] {
            let v = store.real(at);
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be finite and >= 0"));
            }
        }
        let theta_o = store.real(vr::THETA_O);
        if !theta_o.is_finite() {
            return Err(format!("theta_o = {theta_o} must be finite"));
        }
        let phi_d: Vector4<f64> = store.vector(vr::PHI_D);
        // M(θ) is positive definite for every θ2 iff a2 > 0 and
        // a2 (a1 - a2) > max over θ2 of (a3 c2 + a4 s2)^2 = a3² + a4² (expand det M).
        let (a1, a2, a3, a4) = (phi_d[0], phi_d[1], phi_d[2], phi_d[3]);
        if !(a2 > 0.0 && a2 * (a1 - a2) > a3 * a3 + a4 * a4) {
            return Err(format!(
                "phi_d = [{a1}, {a2}, {a3}, {a4}] does not give a positive definite inertia \
                 M(theta) for every theta (needs a2 > 0 and a2 (a1 - a2) > a3^2 + a4^2)"
            ));
        }
        let (t1, t2) = (store.real(vr::T_KT1), store.real(vr::T_KT2));
        if t1.is_nan() || t2.is_nan() || t2 < t1 {
            return Err(format!("t_KT1 = {t1}, t_KT2 = {t2}: need t_KT1 <= t_KT2"));
        }
        let substep = store.real(vr::MAX_SUBSTEP);
        if !(substep.is_finite() && substep > 0.0) {
            return Err(format!("max_substep = {substep} must be finite and > 0"));
        }
        let bound = store.real(vr::MAX_JOINT_RATE);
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
        // KT is held over the step at its value at the step's midpoint, so a switch
        // time that falls on a step boundary is never blurred by rounding.
        let kt = actuator_gain(store, time + 0.5 * step);
        let u: Vector2<f64> = store.vector(vr::U);
        let arm = Arm {
            phi_d: store.vector(vr::PHI_D),
            torque: kt.component_mul(&u),
        };
        // The fewest equal sub-steps of at most max_substep; the factor keeps a ratio that
        // rounding lifts just above an integer (1e-4 / 2.5e-5) from costing a sub-step more.
        let substeps = (step / store.real(vr::MAX_SUBSTEP) * (1.0 - 1e-12))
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
        let mut theta: Vector2<f64> = store.vector(vr::THETA);
        let mut theta_dot: Vector2<f64> = store.vector(vr::THETA_DOT);
        let bound = store.real(vr::MAX_JOINT_RATE);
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
        store.set_vector(vr::THETA, &theta);
        store.set_vector(vr::THETA_DOT, &theta_dot);
        write_outputs(store, &Vector3::from(self.phi_k), &arm.torque);
        StepOutcome::Ok
    }
}
