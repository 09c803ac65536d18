//! `AdaptiveJacobianController`: the paper's law (22)-(26) and its comparison laws (41)
//! and (42) as a sampled-data controller. Each `fmi2DoStep(t, h)` samples the inputs,
//! sets `u` from them with the estimates at `t`, then advances the estimates to `t + h`
//! by explicit Euler (control-law.md, "Discretisation").

use std::borrow::Cow;
use std::path::Path;
use std::sync::{Arc, LazyLock};

use nalgebra::{Matrix2, Vector1, Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use crate::control::{self, Estimates, Gains, Law, Measurement};
use crate::fmi2::model::{Category, DefaultExperiment, Log, Model, ModelInfo, StepOutcome, Store};
use crate::fmi2::variables::{Choice, EnumerationItem, OptionEnum, Reals, TableBuilder};
use crate::online_step;
use crate::paper::{self, CASE1};
use crate::robot::PAPER_PHI_K;
use crate::robust::{
    self, NominalPlant, Robustness, DET_J_HAT_MIN_DESCRIPTION, KINEMATIC_NORMALISATION_DESCRIPTION,
    PHI_K_MAX_DESCRIPTION, PHI_K_MIN_DESCRIPTION, U_MAX_DESCRIPTION,
};
use crate::trajectory::{Circle, DesiredState, SmoothStart};

/// The start values of the inputs θ and x: one consistent state of the paper's arm,
/// θ(0) = [π/2, π/6] and x = f(θ(0)) with the true ϕk = [0.31, 0.35 + 0.1 cos 45°,
/// 0.1 sin 45°] (control-law.md; checked against `forward_kinematics` by a test), so that
/// a standalone run with the start values starts from a possible state.
const THETA_START: [f64; 2] = paper::THETA0;
const X_START: [f64; 2] = [-0.27159258262890673, 0.6389907958348058];

impl OptionEnum for Law {
    const TYPE_NAME: &'static str = "Law";
    const VARIANTS: &'static [Self] = &[
        Law::Proposed,
        Law::TransposeJacobian,
        Law::NoActuatorAdaptation,
    ];
    const ITEMS: &'static [EnumerationItem] = LAW_ITEMS;
}

/// Where the desired trajectory comes from (option `reference`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    InternalCircle,
    External,
}

impl OptionEnum for Reference {
    const TYPE_NAME: &'static str = "Reference";
    const VARIANTS: &'static [Self] = &[Reference::InternalCircle, Reference::External];
    const ITEMS: &'static [EnumerationItem] = REFERENCE_ITEMS;
}

/// Where the task velocity ẋ comes from (option `velocity_source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VelocitySource {
    Measured,
    FilteredPosition,
}

impl OptionEnum for VelocitySource {
    const TYPE_NAME: &'static str = "VelocitySource";
    const VARIANTS: &'static [Self] = &[VelocitySource::Measured, VelocitySource::FilteredPosition];
    const ITEMS: &'static [EnumerationItem] = VELOCITY_SOURCE_ITEMS;
}

/// When the step-size check runs (option `step_check`; docs/design.md, "Step-size check"
/// and "Online step-size check").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StepCheck {
    /// At exit-init and whenever h changes, from the gains, K, ϕ̂a(0) and the nominal
    /// plant: no cost per step.
    Initial,
    /// That, and at every step from the current estimates and state (an exact
    /// linearisation of the law in θ̇, src/online_step.rs): the output step_bound follows
    /// the run, at about the cost of the law itself per step.
    Online,
}

impl OptionEnum for StepCheck {
    const TYPE_NAME: &'static str = "StepCheck";
    const VARIANTS: &'static [Self] = &[StepCheck::Initial, StepCheck::Online];
    const ITEMS: &'static [EnumerationItem] = STEP_CHECK_ITEMS;
}

const STEP_CHECK_ITEMS: &[EnumerationItem] = &[
    EnumerationItem {
        name: "initial",
        description: "At exit-init and whenever the communication step changes, from the gains and the initial estimates",
    },
    EnumerationItem {
        name: "online",
        description: "Also at every step, from the current estimates and state (output step_bound)",
    },
];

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
    /// Whether the step-size check also runs at every step.
    step_check: StepCheck,
}

impl Config {
    fn from_store(store: &Store, time: f64) -> Config {
        let vars = vars();
        let blend_time = store.real(vars.blend_time.vr);
        Config {
            robust: Robustness::from_parameters(
                store.vector(vars.u_max.vr),
                store.vector(vars.phi_k_min.vr),
                store.vector(vars.phi_k_max.vr),
            )
            .with_kinematic_remedies(
                store.real(vars.det_j_hat_min.vr),
                store.real(vars.kinematic_normalisation.vr),
            ),
            smooth_start: (blend_time > 0.0).then(|| SmoothStart {
                start: store.vector(vars.x.vr),
                start_time: time,
                duration: blend_time,
            }),
            nominal: NominalPlant {
                kt: store.vector(vars.step_check_kt.vr),
                phi_d: store.vector(vars.step_check_phi_d.vr),
                phi_k: store.vector(vars.step_check_phi_k.vr),
            },
            step_check: store.option(vars.step_check),
            law: store.option(vars.law),
            gains: gains(store),
            circle: (store.option(vars.reference) == Reference::InternalCircle)
                .then(|| circle(store)),
            filter_time_constant: (store.option(vars.velocity_source)
                == VelocitySource::FilteredPosition)
                .then(|| store.real(vars.velocity_filter_time_constant.vr)),
            singularity_threshold: store.real(vars.singularity_threshold.vr),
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
    let vars = vars();
    Gains {
        alpha: store.real(vars.alpha.vr),
        phi: store.real(vars.phi.vr),
        kr: store.vector(vars.kr.vr),
        k: store.vector(vars.k.vr),
        kv: store.vector(vars.kv.vr),
        kp: store.vector(vars.kp.vr),
        gamma_k: store.vector(vars.gamma_k.vr),
        gamma_d: store.vector(vars.gamma_d.vr),
        gamma_a: store.vector(vars.gamma_a.vr),
    }
}

fn estimates(store: &Store) -> Estimates {
    let vars = vars();
    Estimates {
        phi_k: store.vector(vars.phi_k_hat.vr),
        phi_d: store.vector(vars.phi_d_hat.vr),
        phi_a: store.vector(vars.phi_a_hat.vr),
    }
}

fn circle(store: &Store) -> Circle {
    Circle {
        center: store.vector(vars().circle_center.vr),
        radius: store.real(vars().circle_radius.vr),
        rate: store.real(vars().circle_rate.vr),
        phase: store.real(vars().circle_phase.vr),
    }
}

impl Controller {
    fn desired(config: &Config, store: &Store, time: f64) -> DesiredState {
        let vars = vars();
        match &config.circle {
            Some(circle) => match &config.smooth_start {
                None => circle.sample(time),
                Some(blend) => blend.apply(time, circle.sample(time)),
            },
            None => DesiredState {
                x: store.vector(vars.xd.vr),
                x_dot: store.vector(vars.xd_dot.vr),
                x_ddot: store.vector(vars.xd_ddot.vr),
            },
        }
    }

    fn measurement(&self, config: &Config, store: &Store) -> Measurement {
        let vars = vars();
        let x: Vector2<f64> = store.vector(vars.x.vr);
        let x_dot = match config.filter_time_constant {
            None => store.vector(vars.x_dot.vr),
            Some(tau) => (x - Vector2::from(self.filter_state)) / tau,
        };
        Measurement {
            theta: store.vector(vars.theta.vr),
            theta_dot: store.vector(vars.theta_dot.vr),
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
        let phi_k: Vector3<f64> = store.vector(vars().phi_k_hat0.vr);
        let phi_d: Vector4<f64> = store.vector(vars().phi_d_hat0.vr);
        let phi_a: Vector2<f64> = store.vector(vars().phi_a_hat0.vr);
        store.set_vector(vars().phi_k_hat.vr, &phi_k);
        store.set_vector(vars().phi_d_hat.vr, &phi_d);
        store.set_vector(vars().phi_a_hat.vr, &phi_a);
        let x: Vector2<f64> = store.vector(vars().x.vr);
        self.filter_state = [x[0], x[1]];
        let config = Config::from_store(store, time);
        self.config = Some(config);
        let est = estimates(store);
        let out = self.evaluate(&config, &est, store, time);
        Self::write_outputs(store, &out);
        let bound = match config.step_check {
            StepCheck::Online => {
                let (parts, plant) = Self::online_parts(&config, &est, store, &out);
                online_step::bound(&parts, &plant)
            }
            // Until exit-init computes it (Model::exit_initialization).
            StepCheck::Initial => f64::INFINITY,
        };
        store.set_vector(vars().step_bound.vr, &Vector1::new(bound));
        out.jacobian_damped
    }

    /// The online step-size check's linearisation at this sample (src/online_step.rs).
    fn online_parts(
        config: &Config,
        est: &Estimates,
        store: &Store,
        out: &control::ControlOutput,
    ) -> (online_step::FeedbackParts, Matrix2<f64>) {
        let parts = online_step::feedback_parts(
            config.law,
            &config.gains,
            &config.robust,
            est,
            out,
            config
                .filter_time_constant
                .is_none()
                .then_some(&config.nominal.phi_k),
        );
        // step_check_KT is tunable: the KT in effect, as far as the master knows it.
        let nominal = NominalPlant {
            kt: store.vector(vars().step_check_kt.vr),
            ..config.nominal
        };
        let plant = online_step::plant_factor(&out.kinematics, &nominal, &config.gains.k);
        (parts, plant)
    }

    fn write_outputs(store: &mut Store, out: &control::ControlOutput) {
        let vars = vars();
        store.set_vector(vars.u.vr, &out.u);
        store.set_vector(vars.e.vr, &out.task_error);
        store.set_vector(vars.s.vr, &out.sliding);
    }

    /// The step-size check (docs/design.md, "Step-size check"): the largest stable step
    /// estimated from the gains, K, ϕ̂a(0) and the nominal plant.
    fn step_bound(config: &Config, store: &Store) -> f64 {
        let est0 = Estimates {
            phi_k: store.vector(vars().phi_k_hat0.vr),
            phi_d: store.vector(vars().phi_d_hat0.vr),
            phi_a: store.vector(vars().phi_a_hat0.vr),
        };
        robust::largest_stable_step(
            config.law,
            &config.gains,
            &est0,
            store.real(vars().theta.vr),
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

    /// The online check: the first time h exceeds the bound at the current sample, logs
    /// the warning (category logStepSize) with the limiting mode. Shares the once-per-
    /// initialization flag with the init-time check.
    fn check_online(
        &mut self,
        step: f64,
        bound: f64,
        parts: &online_step::FeedbackParts,
        plant: &Matrix2<f64>,
        time: f64,
        log: &mut dyn Log,
    ) -> bool {
        if self.step_warned || step <= bound {
            return false;
        }
        self.step_warned = true;
        if log.enabled(Category::StepSize) {
            let (mode, without) = online_step::limiting_mode(parts, plant);
            log.log(
                Category::StepSize,
                &format!(
                    "t = {time}: communication step h = {step} s exceeds the online estimate \
                     {bound:.3e} s of the largest stable step of the sampled loop at this \
                     sample (2 Re(lambda)/|lambda|^2 over the eigenvalues of M^-1 KT K^-1 G, \
                     G = -d(K u)/d(theta_dot) from the current estimates and state); the \
                     limiting mode is {} (without it the bound would be {without:.3e} s); \
                     see docs/design.md, Online step-size check: use a smaller step or \
                     smaller gains",
                    mode.describe()
                ),
            );
        }
        true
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

/// The controller's variables: one handle per variable, in the order of the table. The
/// handles and the table come from one declaration ([`declare`]), which computes the
/// value references.
#[derive(Debug)]
pub struct Vars {
    pub theta: Reals,
    pub theta_dot: Reals,
    pub x: Reals,
    pub x_dot: Reals,
    pub xd: Reals,
    pub xd_dot: Reals,
    pub xd_ddot: Reals,
    pub u: Reals,
    pub e: Reals,
    pub s: Reals,
    pub phi_k_hat: Reals,
    pub phi_d_hat: Reals,
    pub phi_a_hat: Reals,
    pub alpha: Reals,
    pub phi: Reals,
    pub kr: Reals,
    pub k: Reals,
    pub kv: Reals,
    pub kp: Reals,
    pub gamma_k: Reals,
    pub gamma_d: Reals,
    pub gamma_a: Reals,
    pub phi_k_hat0: Reals,
    pub phi_d_hat0: Reals,
    pub phi_a_hat0: Reals,
    pub circle_center: Reals,
    pub circle_radius: Reals,
    pub circle_rate: Reals,
    pub circle_phase: Reals,
    pub velocity_filter_time_constant: Reals,
    pub singularity_threshold: Reals,
    pub u_max: Reals,
    pub phi_k_min: Reals,
    pub phi_k_max: Reals,
    pub blend_time: Reals,
    pub step_check_kt: Reals,
    pub step_check_phi_d: Reals,
    pub step_bound: Reals,
    pub step_check_phi_k: Reals,
    pub det_j_hat_min: Reals,
    pub kinematic_normalisation: Reals,
    pub law: Choice<Law>,
    pub reference: Choice<Reference>,
    pub velocity_source: Choice<VelocitySource>,
    pub step_check: Choice<StepCheck>,
}

/// Borrowed start values (the table keeps them without a copy).
fn s(values: &'static [f64]) -> Cow<'static, [f64]> {
    Cow::Borrowed(values)
}

/// The one declaration of the controller's interface. The defaults are the paper's case 1
/// ([`paper::CASE1`], checked by a test against the SSP parameter set `case1`).
fn declare() -> (Vars, ModelInfo) {
    let mut t = TableBuilder::new();
    let case = CASE1;
    let vars = Vars {
        theta: t.input("theta", 2, "rad", s(&THETA_START), "Joint angles theta"),
        theta_dot: t.input("theta_dot", 2, "rad/s", s(&[0.0]), "Joint rates theta_dot"),
        x: t.input("x", 2, "m", s(&X_START), "Measured end-effector position x (start: the forward kinematics of the start theta for the paper's arm)"),
        x_dot: t.input("x_dot", 2, "m/s", s(&[0.0]), "Measured end-effector velocity x_dot (used when velocity_source = measured)"),
        xd: t.input("xd", 2, "m", s(&[0.0]), "Desired position xd (used when reference = external)"),
        xd_dot: t.input("xd_dot", 2, "m/s", s(&[0.0]), "Desired velocity xd_dot (used when reference = external)"),
        xd_ddot: t.input("xd_ddot", 2, "m/s2", s(&[0.0]), "Desired acceleration xd_ddot (used when reference = external)"),
        u: t.output("u", 2, "A", "Motor currents u, (22) / (41) / (42), computed from the inputs sampled at the start of the step"),
        e: t.output("e", 2, "m", "Tracking error e = x - xd, (6)"),
        s: t.output("s", 2, "rad/s", "Sliding vector s = theta_dot - theta_dot_r, (9)"),
        phi_k_hat: t.state_output("phi_k_hat", 3, "m", "Kinematic parameter estimate, (24)"),
        phi_d_hat: t.state_output("phi_d_hat", 4, "kg.m2", "Dynamic parameter estimate, (25)"),
        phi_a_hat: t.state_output("phi_a_hat", 2, "1", "Actuator parameter estimate, (26)"),
        alpha: t.parameter("alpha", 1, "1/s", vec![case.alpha], "Task-space error gain alpha of (7); alpha > 0"),
        phi: t.parameter("phi", 1, "s", s(&[paper::PHI]), "Weight phi of the velocity error in (24); phi >= 0, alpha*phi <= 1"),
        kr: t.parameter("Kr", 2, "N.m.s/rad", s(&[paper::KR]), "Diagonal of the sliding gain Kr of (22), (23); > 0"),
        k: t.parameter("K", 2, "N.m/A", s(&paper::K), "Diagonal of the nominal actuator gain K of (22); > 0"),
        kv: t.parameter("Kv", 2, "N.s/m", s(&[paper::KV]), "Diagonal of the velocity gain Kv of law (41); > 0"),
        // 11.2, not case.alpha * KV = 11.200000000000001 (one ulp above) as the cases set
        // it: the published default (only law (41) reads Kp; the case test names it).
        kp: t.parameter("Kp", 2, "N/m", s(&[11.2]), "Diagonal of the position gain Kp of law (41) (alpha Kv by default); > 0"),
        gamma_k: t.parameter("Gamma_k", 3, "1/rad", vec![case.gamma_k], "Diagonal of the kinematic adaptation gain of (24); > 0"),
        gamma_d: t.parameter("Gamma_d", 4, "kg.m2.s2/rad2", s(&[paper::GAMMA_D]), "Diagonal of the dynamic adaptation gain of (25); > 0"),
        gamma_a: t.parameter("Gamma_a", 2, "1/(N.m.rad)", s(&[paper::GAMMA_A]), "Diagonal of the actuator adaptation gain of (26); >= 0 (0 switches it off)"),
        phi_k_hat0: t.parameter("phi_k_hat0", 3, "m", s(&paper::PHI_K_HAT0), "Initial kinematic estimate"),
        phi_d_hat0: t.parameter("phi_d_hat0", 4, "kg.m2", s(&[0.0]), "Initial dynamic estimate"),
        phi_a_hat0: t.parameter("phi_a_hat0", 2, "1", s(&paper::PHI_A_HAT0), "Initial actuator estimate (the paper's; 1 - K/KT would be exact)"),
        circle_center: t.parameter("circle_center", 2, "m", s(&paper::CIRCLE_CENTER), "Centre of the built-in desired circle"),
        circle_radius: t.parameter("circle_radius", 1, "m", s(&[paper::CIRCLE_RADIUS]), "Radius of the built-in desired circle; >= 0"),
        circle_rate: t.parameter("circle_rate", 1, "rad/s", s(&[paper::CIRCLE_RATE]), "Angular rate of the built-in desired circle"),
        circle_phase: t.parameter("circle_phase", 1, "rad", s(&[paper::CIRCLE_PHASE]), "Phase of the built-in desired circle at t = 0"),
        velocity_filter_time_constant: t.parameter("velocity_filter_time_constant", 1, "s", s(&[0.002]), "Time constant of the filter that differentiates x (velocity_source = filtered_position); > 0"),
        singularity_threshold: t.parameter("singularity_threshold", 1, "m2", s(&[control::DEFAULT_SINGULARITY_THRESHOLD]), "Below this |det J_hat| the damped inverse is used (with a warning); >= 0"),
        u_max: t.parameter("u_max", 2, "A", s(&[0.0]), U_MAX_DESCRIPTION),
        phi_k_min: t.parameter("phi_k_min", 3, "m", s(&[0.0]), PHI_K_MIN_DESCRIPTION),
        phi_k_max: t.parameter("phi_k_max", 3, "m", s(&[0.0]), PHI_K_MAX_DESCRIPTION),
        blend_time: t.parameter("blend_time", 1, "s", s(&[0.0]), "Smooth start: the built-in circle is entered from x(t0) at rest by a quintic blend over this time; >= 0, 0 = off"),
        // Tunable: the online check uses the KT in effect if the master knows it.
        step_check_kt: t.tunable_parameter("step_check_KT", 2, "N.m/A", s(&paper::KT0), "Motor gain KT the step-size check assumes (not used by the law): at exit-init the largest expected (init check); tunable, the online check uses its current value, so a master that knows KT(t) may set it; finite, > 0"),
        step_check_phi_d: t.parameter("step_check_phi_d", 4, "kg.m2", s(&paper::PHI_D), "Nominal dynamic parameters the step-size check assumes (not used by the law); M(theta) positive definite"),
        // A diagnostic to read, not a signal to connect: causality local.
        step_bound: t.local("step_bound", 1, "s", "Step-size check: the largest stable communication step estimated from the initial estimates (step_check = initial) or at the last sample from the current estimates and state (step_check = online); INF: no fast mode; see docs/design.md"),
        step_check_phi_k: t.parameter("step_check_phi_k", 3, "m", s(&PAPER_PHI_K), "Nominal kinematic parameters the online step-size check assumes for d(x_dot)/d(theta_dot) = J(theta) (not used by the law); finite"),
        // Appended after the older parameters: their value references stay as they were.
        det_j_hat_min: t.parameter("det_J_hat_min", 1, "m2", s(&[0.0]), DET_J_HAT_MIN_DESCRIPTION),
        kinematic_normalisation: t.parameter("kinematic_normalisation", 1, "s2/rad2", s(&[0.0]), KINEMATIC_NORMALISATION_DESCRIPTION),
        law: t.option("law", Law::Proposed, "Control law: proposed (22), transpose_jacobian (41), no_actuator_adaptation (42)"),
        reference: t.option("reference", Reference::InternalCircle, "Desired trajectory: built-in circle or the xd inputs"),
        velocity_source: t.option("velocity_source", VelocitySource::Measured, "Task velocity: the x_dot input, or x differentiated by a filter"),
        step_check: t.option("step_check", StepCheck::Initial, "Step-size check: at exit-init and on a change of h (initial), or also at every step from the current state (online, output step_bound)"),
    };
    let info = ModelInfo {
        identifier: Cow::Borrowed(Controller::MODEL_IDENTIFIER),
        description: Cow::Borrowed(
            "Adaptive inverse-Jacobian tracking controller for a 2-DOF arm with uncertain \
             kinematics, dynamics and actuator gains (Zhou et al., Complexity 2020, 5070354): \
             laws (22), (41), (42) with adaptation (24)-(26)",
        ),
        variables: t.finish().into(),
        enumerations: vec![
            Law::enumeration(),
            Reference::enumeration(),
            VelocitySource::enumeration(),
            StepCheck::enumeration(),
        ]
        .into(),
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

/// The controller's variable handles (value references: `vars().alpha.vr`).
pub fn vars() -> &'static Vars {
    &DECLARED.0
}

impl Controller {
    pub const MODEL_IDENTIFIER: &'static str = "AdaptiveJacobianController";

    /// The interface (what modelDescription.xml is generated from).
    pub fn interface() -> &'static ModelInfo {
        &DECLARED.1
    }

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
        DECLARED.1.clone()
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
        check_finite(store, "phi_k_hat0", vars().phi_k_hat0.vr, 3)?;
        check_finite(store, "phi_d_hat0", vars().phi_d_hat0.vr, 4)?;
        check_finite(store, "phi_a_hat0", vars().phi_a_hat0.vr, 2)?;
        check_finite(store, "circle_center", vars().circle_center.vr, 2)?;
        for (name, at) in [
            ("circle_rate", vars().circle_rate.vr),
            ("circle_phase", vars().circle_phase.vr),
        ] {
            if !store.real(at).is_finite() {
                return Err(format!("{name} = {} must be finite", store.real(at)));
            }
        }
        let radius = store.real(vars().circle_radius.vr);
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(format!("circle_radius = {radius} must be finite and >= 0"));
        }
        let tau = store.real(vars().velocity_filter_time_constant.vr);
        if !(tau.is_finite() && tau > 0.0) {
            return Err(format!(
                "velocity_filter_time_constant = {tau} must be finite and > 0"
            ));
        }
        let threshold = store.real(vars().singularity_threshold.vr);
        if !(threshold.is_finite() && threshold >= 0.0) {
            return Err(format!(
                "singularity_threshold = {threshold} must be finite and >= 0"
            ));
        }
        let robust = Robustness::from_parameters(
            store.vector(vars().u_max.vr),
            store.vector(vars().phi_k_min.vr),
            store.vector(vars().phi_k_max.vr),
        )
        .with_kinematic_remedies(
            store.real(vars().det_j_hat_min.vr),
            store.real(vars().kinematic_normalisation.vr),
        );
        robust.validate().map_err(|v| v.to_string())?;
        for i in 0..3 {
            let (v, lo, hi) = (
                store.real(vars().phi_k_hat0.vr + i),
                robust.phi_k_min[i as usize],
                robust.phi_k_max[i as usize],
            );
            if !(v >= lo && v <= hi) {
                return Err(format!(
                    "phi_k_hat0[{}] = {v} must lie in [phi_k_min, phi_k_max] = [{lo}, {hi}]",
                    i + 1
                ));
            }
        }
        let blend_time = store.real(vars().blend_time.vr);
        if !(blend_time.is_finite() && blend_time >= 0.0) {
            return Err(format!("blend_time = {blend_time} must be finite and >= 0"));
        }
        if blend_time > 0.0 {
            check_finite(store, "x (the start of the smooth start)", vars().x.vr, 2)?;
        }
        for i in 0..2 {
            let v = store.real(vars().step_check_kt.vr + i);
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "step_check_KT[{}] = {v} must be finite and > 0",
                    i + 1
                ));
            }
        }
        check_finite(store, "step_check_phi_d", vars().step_check_phi_d.vr, 4)?;
        check_finite(store, "step_check_phi_k", vars().step_check_phi_k.vr, 3)?;
        let [a1, a2, a3, a4] = [0, 1, 2, 3].map(|i| store.real(vars().step_check_phi_d.vr + i));
        if !(a2 > 0.0 && a2 * (a1 - a2) > a3 * a3 + a4 * a4) {
            return Err(format!(
                "step_check_phi_d = [{a1}, {a2}, {a3}, {a4}] must give a positive definite \
                 M(theta) for every theta (a2 > 0 and a2 (a1 - a2) > a3^2 + a4^2)"
            ));
        }
        let damped = self.initial_outputs_and_damping(store, time);
        if !store.vector::<2>(vars().u.vr).iter().all(|v| v.is_finite()) {
            return Err("the initial motor current u is not finite".into());
        }
        self.singular_warned = false;
        self.checked_step = None;
        self.step_warned = false;
        if let Some(config) = self.config.as_ref() {
            let bound = Self::step_bound(config, store);
            self.step_bound_bits = bound.to_bits();
            if config.step_check == StepCheck::Initial {
                store.set_vector(vars().step_bound.vr, &Vector1::new(bound));
            }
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
        let vars = vars();
        let Some(config) = self.config.as_ref() else {
            return StepOutcome::Discard {
                message: "the controller is not initialized".into(),
                terminate: true,
            };
        };
        if config.step_check == StepCheck::Online {
            for i in 0..2 {
                let kt = store.real(vars.step_check_kt.vr + i);
                if !(kt.is_finite() && kt > 0.0) {
                    return StepOutcome::Discard {
                        message: format!(
                            "step_check_KT[{}] = {kt} must be finite and > 0 (the state is \
                             unchanged)",
                            i + 1
                        ),
                        terminate: false,
                    };
                }
            }
        }
        let filter_time_constant = config.filter_time_constant;
        let robust = config.robust;
        let step_check = config.step_check;
        let mut next = estimates(store);
        let out = self.evaluate(config, &next, store, time);
        let online = (step_check == StepCheck::Online)
            .then(|| Self::online_parts(config, &next, store, &out));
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
        let warned =
            super::note_singularity(&mut self.singular_warned, out.jacobian_damped, time, log);
        let warned = self.check_step(step, log) || warned;
        let warned = match online {
            Some((parts, plant)) => {
                let bound = online_step::bound(&parts, &plant);
                store.set_vector(vars.step_bound.vr, &Vector1::new(bound));
                self.check_online(step, bound, &parts, &plant, time, log) || warned
            }
            None => warned,
        };
        Self::write_outputs(store, &out);
        store.set_vector(vars.phi_k_hat.vr, &next.phi_k);
        store.set_vector(vars.phi_d_hat.vr, &next.phi_d);
        store.set_vector(vars.phi_a_hat.vr, &next.phi_a);
        if let Some(tau) = filter_time_constant {
            // Exact discretisation of ż = (x - z)/τ with x held over the step.
            let decay = crate::math::exp(-step / tau);
            let x: Vector2<f64> = store.vector(vars.x.vr);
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
