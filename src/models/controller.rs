//! `AdaptiveJacobianController`: the paper's law (22)-(26) and its comparison laws (41)
//! and (42) as a sampled-data controller. Each `fmi2DoStep(t, h)` samples the inputs,
//! sets `u` from them with the estimates at `t`, then advances the estimates to `t + h`
//! by explicit Euler (control-law.md, "Discretisation").

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};

use nalgebra::{Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::control::{self, Estimates, Gains, Law, Measurement};
use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, LazyLock};

use crate::fmi2::model::{Category, DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::{EnumerationItem, EnumerationType, VarSpec};
use crate::robot::PAPER_PHI_D;
use crate::robust::{self, NominalPlant, Robustness};
use crate::trajectory::{Circle, DesiredState, SmoothStart};

/// The start values of the inputs θ and x: one consistent state of the paper's arm,
/// θ(0) = [π/2, π/6] and x = f(θ(0)) with the true ϕk = [0.31, 0.35 + 0.1 cos 45°,
/// 0.1 sin 45°] (control-law.md; checked against `forward_kinematics` by a test), so that
/// a standalone run with the start values starts from a possible state.
const THETA_START: [f64; 2] = [FRAC_PI_2, FRAC_PI_6];
const X_START: [f64; 2] = [-0.27159258262890673, 0.6389907958348058];

/// Value references (Reals unless noted). Arrays take consecutive references.
pub mod vr {
    pub const THETA: u32 = 0;
    pub const THETA_DOT: u32 = 2;
    pub const X: u32 = 4;
    pub const X_DOT: u32 = 6;
    pub const XD: u32 = 8;
    pub const XD_DOT: u32 = 10;
    pub const XD_DDOT: u32 = 12;
    pub const U: u32 = 14;
    pub const E: u32 = 16;
    pub const S: u32 = 18;
    pub const PHI_K_HAT: u32 = 20;
    pub const PHI_D_HAT: u32 = 23;
    pub const PHI_A_HAT: u32 = 27;
    pub const ALPHA: u32 = 29;
    pub const PHI: u32 = 30;
    pub const KR: u32 = 31;
    pub const K: u32 = 33;
    pub const KV: u32 = 35;
    pub const KP: u32 = 37;
    pub const GAMMA_K: u32 = 39;
    pub const GAMMA_D: u32 = 42;
    pub const GAMMA_A: u32 = 46;
    pub const PHI_K_HAT0: u32 = 48;
    pub const PHI_D_HAT0: u32 = 51;
    pub const PHI_A_HAT0: u32 = 55;
    pub const CIRCLE_CENTER: u32 = 57;
    pub const CIRCLE_RADIUS: u32 = 59;
    pub const CIRCLE_RATE: u32 = 60;
    pub const CIRCLE_PHASE: u32 = 61;
    pub const VELOCITY_FILTER_TIME_CONSTANT: u32 = 62;
    pub const SINGULARITY_THRESHOLD: u32 = 63;
    pub const U_MAX: u32 = 64;
    pub const PHI_K_MIN: u32 = 66;
    pub const PHI_K_MAX: u32 = 69;
    pub const BLEND_TIME: u32 = 72;
    pub const STEP_CHECK_KT: u32 = 73;
    pub const STEP_CHECK_PHI_D: u32 = 75;
    /// Integer (Enumeration) value references.
    pub const LAW: u32 = 0;
    pub const REFERENCE: u32 = 1;
    pub const VELOCITY_SOURCE: u32 = 2;
}

const LAW_ITEMS: &[EnumerationItem] = &[
    EnumerationItem {
        name: "proposed",
        description: "Adaptive inverse-Jacobian law with actuator adaptation, (22)",
    },
    EnumerationItem {
        name: "transpose_jacobian",
        description: "Comparison law (41): transpose-Jacobian task-space feedback",
    },
    EnumerationItem {
        name: "no_actuator_adaptation",
        description: "Comparison law (42): no actuator-gain adaptation",
    },
];
const REFERENCE_ITEMS: &[EnumerationItem] = &[
    EnumerationItem {
        name: "internal_circle",
        description:
            "The built-in circle xd(t) = center + radius [sin(phase + rate t), cos(phase + rate t)]",
    },
    EnumerationItem {
        name: "external",
        description: "The inputs xd, xd_dot, xd_ddot",
    },
];
const VELOCITY_SOURCE_ITEMS: &[EnumerationItem] = &[
    EnumerationItem {
        name: "measured",
        description: "The input x_dot (measured task velocity)",
    },
    EnumerationItem {
        name: "filtered_position",
        description: "x differentiated inside the FMU by a first-order filter",
    },
];

const LAW_PROPOSED: i32 = 1;
const LAW_TRANSPOSE: i32 = 2;
const REFERENCE_INTERNAL: i32 = 1;
const VELOCITY_MEASURED: i32 = 1;

/// The parameters, fixed from `fmi2ExitInitializationMode` on, in the math core's types
/// (read once there instead of from the store at every step).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Config {
    law: Law,
    gains: Gains,
    /// `None`: the reference comes from the inputs xd, xd_dot, xd_ddot.
    circle: Option<Circle>,
    /// `Some(τ)`: ẋ is estimated by the filter of time constant τ instead of measured.
    filter_time_constant: Option<f64>,
    singularity_threshold: f64,
    /// Current limit and ϕ̂k box (issue 9), off by default.
    robust: Robustness,
    /// `Some`: the internal circle is entered by a smooth start from x(t0).
    smooth_start: Option<SmoothStart>,
    /// The plant the step-size check assumes.
    nominal: NominalPlant,
}

impl Config {
    fn from_store(store: &Store, time: f64) -> Config {
        let blend_time = store.real(vr::BLEND_TIME);
        Config {
            robust: Robustness {
                u_max: store.vector(vr::U_MAX),
                phi_k_min: store.vector(vr::PHI_K_MIN),
                phi_k_max: store.vector(vr::PHI_K_MAX),
            },
            smooth_start: (blend_time > 0.0).then(|| SmoothStart {
                start: store.vector(vr::X),
                start_time: time,
                duration: blend_time,
            }),
            nominal: NominalPlant {
                kt: store.vector(vr::STEP_CHECK_KT),
                phi_d: store.vector(vr::STEP_CHECK_PHI_D),
            },
            law: law(store),
            gains: gains(store),
            circle: (store.integer(vr::REFERENCE) == REFERENCE_INTERNAL).then(|| circle(store)),
            filter_time_constant: (store.integer(vr::VELOCITY_SOURCE) != VELOCITY_MEASURED)
                .then(|| store.real(vr::VELOCITY_FILTER_TIME_CONSTANT)),
            singularity_threshold: store.real(vr::SINGULARITY_THRESHOLD),
        }
    }
}

/// The controller model. Everything that is a variable lives in the [`Store`]; this
/// struct holds only the state that is not a variable.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Controller {
    /// Set by `exit_initialization`.
    config: Option<Config>,
    /// State z of the velocity filter ż = (x - z)/τ; the estimate of ẋ is (x - z)/τ.
    filter_state: [f64; 2],
    /// A warning about a nearly singular Ĵ was logged and Ĵ has not recovered since.
    singular_warned: bool,
    /// The communication step last compared with the step-size bound.
    checked_step: Option<f64>,
    /// The step-size warning was logged (once per initialization).
    step_warned: bool,
    /// The step-size bound computed at initialization, as f64 bits (it may be +∞).
    step_bound_bits: u64,
}

fn gains(store: &Store) -> Gains {
    Gains {
        alpha: store.real(vr::ALPHA),
        phi: store.real(vr::PHI),
        kr: store.vector(vr::KR),
        k: store.vector(vr::K),
        kv: store.vector(vr::KV),
        kp: store.vector(vr::KP),
        gamma_k: store.vector(vr::GAMMA_K),
        gamma_d: store.vector(vr::GAMMA_D),
        gamma_a: store.vector(vr::GAMMA_A),
    }
}

fn estimates(store: &Store) -> Estimates {
    Estimates {
        phi_k: store.vector(vr::PHI_K_HAT),
        phi_d: store.vector(vr::PHI_D_HAT),
        phi_a: store.vector(vr::PHI_A_HAT),
    }
}

fn law(store: &Store) -> Law {
    match store.integer(vr::LAW) {
        LAW_PROPOSED => Law::Proposed,
        LAW_TRANSPOSE => Law::TransposeJacobian,
        _ => Law::NoActuatorAdaptation,
    }
}

fn circle(store: &Store) -> Circle {
    Circle {
        center: store.vector(vr::CIRCLE_CENTER),
        radius: store.real(vr::CIRCLE_RADIUS),
        rate: store.real(vr::CIRCLE_RATE),
        phase: store.real(vr::CIRCLE_PHASE),
    }
}

impl Controller {
    fn desired(config: &Config, store: &Store, time: f64) -> DesiredState {
        match &config.circle {
            Some(circle) => match &config.smooth_start {
                None => circle.sample(time),
                Some(blend) => blend.apply(time, circle.sample(time)),
            },
            None => DesiredState {
                x: store.vector(vr::XD),
                x_dot: store.vector(vr::XD_DOT),
                x_ddot: store.vector(vr::XD_DDOT),
            },
        }
    }

    fn measurement(&self, config: &Config, store: &Store) -> Measurement {
        let x: Vector2<f64> = store.vector(vr::X);
        let x_dot = match config.filter_time_constant {
            None => store.vector(vr::X_DOT),
            Some(tau) => (x - Vector2::from(self.filter_state)) / tau,
        };
        Measurement {
            theta: store.vector(vr::THETA),
            theta_dot: store.vector(vr::THETA_DOT),
            x,
            x_dot,
        }
    }

    /// Evaluates the law at the samples in `store` and the estimates at `time`.
    fn evaluate(
        &self,
        config: &Config,
        est: &Estimates,
        store: &Store,
        time: f64,
    ) -> control::ControlOutput {
        control::evaluate_robust(
            config.law,
            &config.gains,
            &config.robust,
            est,
            &self.measurement(config, store),
            &Self::desired(config, store, time),
            config.singularity_threshold,
        )
    }

    /// The estimates at their initial values, the filter at rest at x, and u, e, s from
    /// the current inputs; returns whether Ĵ needed the damped inverse.
    fn initial_outputs_and_damping(&mut self, store: &mut Store, time: f64) -> bool {
        let phi_k: Vector3<f64> = store.vector(vr::PHI_K_HAT0);
        let phi_d: Vector4<f64> = store.vector(vr::PHI_D_HAT0);
        let phi_a: Vector2<f64> = store.vector(vr::PHI_A_HAT0);
        store.set_vector(vr::PHI_K_HAT, &phi_k);
        store.set_vector(vr::PHI_D_HAT, &phi_d);
        store.set_vector(vr::PHI_A_HAT, &phi_a);
        let x: Vector2<f64> = store.vector(vr::X);
        self.filter_state = [x[0], x[1]];
        let config = Config::from_store(store, time);
        self.config = Some(config);
        let out = self.evaluate(&config, &estimates(store), store, time);
        Self::write_outputs(store, &out);
        out.jacobian_damped
    }

    fn write_outputs(store: &mut Store, out: &control::ControlOutput) {
        store.set_vector(vr::U, &out.u);
        store.set_vector(vr::E, &out.task_error);
        store.set_vector(vr::S, &out.sliding);
    }

    /// The step-size check (docs/design.md, "Step-size check"): the largest stable step
    /// estimated from the gains, K, ϕ̂a(0) and the nominal plant.
    fn step_bound(config: &Config, store: &Store) -> f64 {
        let est0 = Estimates {
            phi_k: store.vector(vr::PHI_K_HAT0),
            phi_d: store.vector(vr::PHI_D_HAT0),
            phi_a: store.vector(vr::PHI_A_HAT0),
        };
        robust::largest_stable_step(
            config.law,
            &config.gains,
            &est0,
            store.real(vr::THETA),
            &config.nominal,
        )
    }

    /// Compares a new communication step with the bound; logs the warning (category
    /// logStepSize) the first time h exceeds it. Returns whether it warned.
    fn check_step(&mut self, step: f64, log: &mut dyn Log) -> bool {
        if self.checked_step == Some(step) {
            return false;
        }
        self.checked_step = Some(step);
        if self.step_warned {
            return false;
        }
        let bound = f64::from_bits(self.step_bound_bits);
        if step > bound {
            self.step_warned = true;
            if log.enabled(Category::StepSize) {
                log.log(
                    Category::StepSize,
                    &format!(
                        "communication step h = {step} s exceeds the estimated stability \
                         bound {bound:.3e} s of the sampled loop (2 Re(lambda)/|lambda|^2 over \
                         the eigenvalues lambda of M^-1 KT K^-1 G for the nominal plant; see \
                         docs/design.md); the closed loop is likely to diverge: use a smaller \
                         step or smaller gains"
                    ),
                );
            }
            return true;
        }
        false
    }

    /// Logs a warning when Ĵ becomes nearly singular (once per episode).
    fn note_singularity(&mut self, damped: bool, time: f64, log: &mut dyn Log) -> bool {
        if damped && !self.singular_warned {
            self.singular_warned = true;
            if log.enabled(Category::Warning) {
                log.warning(&format!(
                    "t = {time}: the estimated Jacobian J(theta; phi_k_hat) is nearly singular \
                 (|det| < singularity_threshold); using the damped inverse J^T (J J^T + \
                 threshold I)^-1 until it recovers"
                ));
            }
            return true;
        }
        if !damped {
            self.singular_warned = false;
        }
        false
    }
}

fn check_finite(store: &Store, name: &str, first: u32, len: usize) -> Result<(), String> {
    for i in 0..len {
        let v = store.real(first + i as u32);
        if !v.is_finite() {
            return Err(format!("{name}[{}] = {v} must be finite", i + 1));
        }
    }
    Ok(())
}

impl Controller {
    pub const MODEL_IDENTIFIER: &'static str = "AdaptiveJacobianController";
    pub const DESCRIPTION: &'static str = "Adaptive inverse-Jacobian tracking controller for a \
        2-DOF arm with uncertain kinematics, dynamics and actuator gains (Zhou et al., \
        Complexity 2020, 5070354): laws (22), (41), (42) with adaptation (24)-(26)";
    pub const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment {
        start_time: 0.0,
        stop_time: 20.0,
        step_size: 1e-4,
    };
    pub const ENUMERATIONS: &'static [EnumerationType] = &[
        EnumerationType {
            name: "Law",
            items: LAW_ITEMS,
        },
        EnumerationType {
            name: "Reference",
            items: REFERENCE_ITEMS,
        },
        EnumerationType {
            name: "VelocitySource",
            items: VELOCITY_SOURCE_ITEMS,
        },
    ];
    pub const VARIABLES: &'static [VarSpec] = &[
        VarSpec::input("theta", 2, vr::THETA, "rad", &THETA_START, "Joint angles theta"),
        VarSpec::input("theta_dot", 2, vr::THETA_DOT, "rad/s", &[0.0], "Joint rates theta_dot"),
        VarSpec::input("x", 2, vr::X, "m", &X_START, "Measured end-effector position x (start: the forward kinematics of the start theta for the paper's arm)"),
        VarSpec::input("x_dot", 2, vr::X_DOT, "m/s", &[0.0], "Measured end-effector velocity x_dot (used when velocity_source = measured)"),
        VarSpec::input("xd", 2, vr::XD, "m", &[0.0], "Desired position xd (used when reference = external)"),
        VarSpec::input("xd_dot", 2, vr::XD_DOT, "m/s", &[0.0], "Desired velocity xd_dot (used when reference = external)"),
        VarSpec::input("xd_ddot", 2, vr::XD_DDOT, "m/s2", &[0.0], "Desired acceleration xd_ddot (used when reference = external)"),
        VarSpec::output("u", 2, vr::U, "A", "Motor currents u, (22) / (41) / (42), computed from the inputs sampled at the start of the step"),
        VarSpec::output("e", 2, vr::E, "m", "Tracking error e = x - xd, (6)"),
        VarSpec::output("s", 2, vr::S, "rad/s", "Sliding vector s = theta_dot - theta_dot_r, (9)"),
        VarSpec::output("phi_k_hat", 3, vr::PHI_K_HAT, "m", "Kinematic parameter estimate, (24)"),
        VarSpec::output("phi_d_hat", 4, vr::PHI_D_HAT, "kg.m2", "Dynamic parameter estimate, (25)"),
        VarSpec::output("phi_a_hat", 2, vr::PHI_A_HAT, "1", "Actuator parameter estimate, (26)"),
        VarSpec::parameter("alpha", 1, vr::ALPHA, "1/s", &[3.2], "Task-space error gain alpha of (7); alpha > 0"),
        VarSpec::parameter("phi", 1, vr::PHI, "s", &[0.11], "Weight phi of the velocity error in (24); phi >= 0, alpha*phi <= 1"),
        VarSpec::parameter("Kr", 2, vr::KR, "N.m.s/rad", &[3.5], "Diagonal of the sliding gain Kr of (22), (23); > 0"),
        VarSpec::parameter("K", 2, vr::K, "N.m/A", &[0.8, 0.9], "Diagonal of the nominal actuator gain K of (22); > 0"),
        VarSpec::parameter("Kv", 2, vr::KV, "N.s/m", &[3.5], "Diagonal of the velocity gain Kv of law (41); > 0"),
        VarSpec::parameter("Kp", 2, vr::KP, "N/m", &[11.2], "Diagonal of the position gain Kp of law (41) (alpha Kv by default); > 0"),
        VarSpec::parameter("Gamma_k", 3, vr::GAMMA_K, "1/rad", &[2.8], "Diagonal of the kinematic adaptation gain of (24); > 0"),
        VarSpec::parameter("Gamma_d", 4, vr::GAMMA_D, "kg.m2.s2/rad2", &[0.001], "Diagonal of the dynamic adaptation gain of (25); > 0"),
        VarSpec::parameter("Gamma_a", 2, vr::GAMMA_A, "1/(N.m.rad)", &[0.001], "Diagonal of the actuator adaptation gain of (26); >= 0 (0 switches it off)"),
        VarSpec::parameter("phi_k_hat0", 3, vr::PHI_K_HAT0, "m", &[0.26, 0.08, 0.07], "Initial kinematic estimate"),
        VarSpec::parameter("phi_d_hat0", 4, vr::PHI_D_HAT0, "kg.m2", &[0.0], "Initial dynamic estimate"),
        VarSpec::parameter("phi_a_hat0", 2, vr::PHI_A_HAT0, "1", &[-19.0, -16.0], "Initial actuator estimate (the paper's; 1 - K/KT would be exact)"),
        VarSpec::parameter("circle_center", 2, vr::CIRCLE_CENTER, "m", &[0.33, 0.41], "Centre of the built-in desired circle"),
        VarSpec::parameter("circle_radius", 1, vr::CIRCLE_RADIUS, "m", &[0.1], "Radius of the built-in desired circle; >= 0"),
        VarSpec::parameter("circle_rate", 1, vr::CIRCLE_RATE, "rad/s", &[3.0], "Angular rate of the built-in desired circle"),
        VarSpec::parameter("circle_phase", 1, vr::CIRCLE_PHASE, "rad", &[0.54], "Phase of the built-in desired circle at t = 0"),
        VarSpec::parameter("velocity_filter_time_constant", 1, vr::VELOCITY_FILTER_TIME_CONSTANT, "s", &[0.002], "Time constant of the filter that differentiates x (velocity_source = filtered_position); > 0"),
        VarSpec::parameter("singularity_threshold", 1, vr::SINGULARITY_THRESHOLD, "m2", &[control::DEFAULT_SINGULARITY_THRESHOLD], "Below this |det J_hat| the damped inverse is used (with a warning); >= 0"),
        VarSpec::parameter("u_max", 2, vr::U_MAX, "A", &[f64::INFINITY], "Current limit: |u_i| <= u_max_i; while a channel is limited the adaptation (24)-(26) stops (anti-windup); > 0, INF = no limit"),
        VarSpec::parameter("phi_k_min", 3, vr::PHI_K_MIN, "m", &[f64::NEG_INFINITY], "Lower corner of the box that the projection keeps phi_k_hat in; < phi_k_max, -INF = unbounded"),
        VarSpec::parameter("phi_k_max", 3, vr::PHI_K_MAX, "m", &[f64::INFINITY], "Upper corner of the box that the projection keeps phi_k_hat in; > phi_k_min, INF = unbounded"),
        VarSpec::parameter("blend_time", 1, vr::BLEND_TIME, "s", &[0.0], "Smooth start: the built-in circle is entered from x(t0) at rest by a quintic blend over this time; >= 0, 0 = off"),
        VarSpec::parameter("step_check_KT", 2, vr::STEP_CHECK_KT, "N.m/A", &[1.2, 1.0], "Largest motor gain KT the step-size check assumes (not used by the law); > 0"),
        VarSpec::parameter("step_check_phi_d", 4, vr::STEP_CHECK_PHI_D, "kg.m2", &PAPER_PHI_D, "Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite"),
        VarSpec::enum_parameter("law", vr::LAW, "Law", 1, "Control law: proposed (22), transpose_jacobian (41), no_actuator_adaptation (42)"),
        VarSpec::enum_parameter("reference", vr::REFERENCE, "Reference", 1, "Desired trajectory: built-in circle or the xd inputs"),
        VarSpec::enum_parameter("velocity_source", vr::VELOCITY_SOURCE, "VelocitySource", 1, "Task velocity: the x_dot input, or x differentiated by a filter"),
    ];

    /// The model before initialization.
    pub fn new() -> Self {
        Controller {
            config: None,
            filter_state: [0.0; 2],
            singular_warned: false,
            checked_step: None,
            step_warned: false,
            step_bound_bits: f64::INFINITY.to_bits(),
        }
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

impl Default for Controller {
    fn default() -> Self {
        Self::new()
    }
}

impl Model for Controller {
    fn instantiate(_resources: Option<&Path>) -> Result<Self, String> {
        Ok(Self::new())
    }

    fn info(&self) -> Arc<ModelInfo> {
        static INFO: LazyLock<Arc<ModelInfo>> = LazyLock::new(|| Arc::new(Controller::INFO));
        INFO.clone()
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
        gains(store).validate().map_err(|v| v.to_string())?;
        check_finite(store, "phi_k_hat0", vr::PHI_K_HAT0, 3)?;
        check_finite(store, "phi_d_hat0", vr::PHI_D_HAT0, 4)?;
        check_finite(store, "phi_a_hat0", vr::PHI_A_HAT0, 2)?;
        check_finite(store, "circle_center", vr::CIRCLE_CENTER, 2)?;
        for (name, at) in [
            ("circle_rate", vr::CIRCLE_RATE),
            ("circle_phase", vr::CIRCLE_PHASE),
        ] {
            if !store.real(at).is_finite() {
                return Err(format!("{name} = {} must be finite", store.real(at)));
            }
        }
        let radius = store.real(vr::CIRCLE_RADIUS);
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(format!("circle_radius = {radius} must be finite and >= 0"));
        }
        let tau = store.real(vr::VELOCITY_FILTER_TIME_CONSTANT);
        if !(tau.is_finite() && tau > 0.0) {
            return Err(format!(
                "velocity_filter_time_constant = {tau} must be finite and > 0"
            ));
        }
        let threshold = store.real(vr::SINGULARITY_THRESHOLD);
        if !(threshold.is_finite() && threshold >= 0.0) {
            return Err(format!(
                "singularity_threshold = {threshold} must be finite and >= 0"
            ));
        }
        Robustness {
            u_max: store.vector(vr::U_MAX),
            phi_k_min: store.vector(vr::PHI_K_MIN),
            phi_k_max: store.vector(vr::PHI_K_MAX),
        }
        .validate()
        .map_err(|v| v.to_string())?;
        for i in 0..3 {
            let (v, lo, hi) = (
                store.real(vr::PHI_K_HAT0 + i),
                store.real(vr::PHI_K_MIN + i),
                store.real(vr::PHI_K_MAX + i),
            );
            if !(v >= lo && v <= hi) {
                return Err(format!(
                    "phi_k_hat0[{}] = {v} must lie in [phi_k_min, phi_k_max] = [{lo}, {hi}]",
                    i + 1
                ));
            }
        }
        let blend_time = store.real(vr::BLEND_TIME);
        if !(blend_time.is_finite() && blend_time >= 0.0) {
            return Err(format!("blend_time = {blend_time} must be finite and >= 0"));
        }
        if blend_time > 0.0 {
            check_finite(store, "x (the start of the smooth start)", vr::X, 2)?;
        }
        for i in 0..2 {
            let v = store.real(vr::STEP_CHECK_KT + i);
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "step_check_KT[{}] = {v} must be finite and > 0",
                    i + 1
                ));
            }
        }
        check_finite(store, "step_check_phi_d", vr::STEP_CHECK_PHI_D, 4)?;
        let [a1, a2, a3, a4] = [0, 1, 2, 3].map(|i| store.real(vr::STEP_CHECK_PHI_D + i));
        if !(a2 > 0.0 && a2 * (a1 - a2) > a3 * a3 + a4 * a4) {
            return Err(format!(
                "step_check_phi_d = [{a1}, {a2}, {a3}, {a4}] must give a positive definite \
                 M(theta) for every theta (a2 > 0 and a2 (a1 - a2) > a3^2 + a4^2)"
            ));
        }
        let damped = self.initial_outputs_and_damping(store, time);
        if !store.vector::<2>(vr::U).iter().all(|v| v.is_finite()) {
            return Err("the initial motor current u is not finite".into());
        }
        self.singular_warned = false;
        self.checked_step = None;
        self.step_warned = false;
        if let Some(config) = self.config.as_ref() {
            let bound = Self::step_bound(config, store);
            self.step_bound_bits = bound.to_bits();
            if log.enabled(Category::Events) {
                log.log(
                    Category::Events,
                    &format!(
                        "step-size check: the sampled loop is estimated stable for \
                         communication steps h < {bound:.3e} s"
                    ),
                );
            }
        }
        self.note_singularity(damped, time, log);
        Ok(())
    }

    fn do_step(
        &mut self,
        store: &mut Store,
        time: f64,
        step: f64,
        log: &mut dyn Log,
    ) -> StepOutcome {
        let Some(config) = self.config.as_ref() else {
            return StepOutcome::Discard {
                message: "the controller is not initialized".into(),
                terminate: true,
            };
        };
        let filter_time_constant = config.filter_time_constant;
        let robust = config.robust;
        let mut next = estimates(store);
        let out = self.evaluate(config, &next, store, time);
        control::advance_estimates(&mut next, &out.rates, step);
        robust::clip_to_box(&mut next, &robust);
        let finite = out.u.iter().all(|v| v.is_finite())
            && out.sliding.iter().all(|v| v.is_finite())
            && next.phi_k.iter().all(|v| v.is_finite())
            && next.phi_d.iter().all(|v| v.is_finite())
            && next.phi_a.iter().all(|v| v.is_finite());
        if !finite {
            return StepOutcome::Discard {
                message: "the control law gives a non-finite current or estimate for these \
                          inputs (the state is unchanged)"
                    .into(),
                terminate: false,
            };
        }
        let warned = self.note_singularity(out.jacobian_damped, time, log);
        let warned = self.check_step(step, log) || warned;
        Self::write_outputs(store, &out);
        store.set_vector(vr::PHI_K_HAT, &next.phi_k);
        store.set_vector(vr::PHI_D_HAT, &next.phi_d);
        store.set_vector(vr::PHI_A_HAT, &next.phi_a);
        if let Some(tau) = filter_time_constant {
            // Exact discretisation of ż = (x - z)/τ with x held over the step.
            let decay = crate::math::exp(-step / tau);
            let x: Vector2<f64> = store.vector(vr::X);
            for i in 0..2 {
                self.filter_state[i] = x[i] + (self.filter_state[i] - x[i]) * decay;
            }
        }
        if warned {
            StepOutcome::Warning
        } else {
            StepOutcome::Ok
        }
    }
}
