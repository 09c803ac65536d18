//! Adaptive inverse-Jacobian tracking controller of Zhou et al. (Complexity 2020),
//! eqs. (6)-(26), and the two comparison laws (41), (42).
//!
//! The controller is a sampled-data system: [`evaluate`] maps the samples taken at t_k
//! (measurement, desired state, current estimates) to the motor current u, which is held
//! over the step, and to the adaptation rates (24)-(26); [`advance_estimates`] then moves
//! the estimates over the step with explicit Euler.
//!
//! All diagonal gain matrices are stored as vectors of their diagonals.

use core::fmt;

use nalgebra::{Matrix2, Matrix2x3, Matrix2x4, Vector2, Vector3, Vector4};

use crate::adaptive::{AdaptiveArm, Limits};

use crate::math;
use crate::robot::{
    dynamic_regressor_at, jacobian_at, jacobian_time_derivative_at, kinematic_regressor_at, Trig,
};
use crate::trajectory::DesiredState;

/// A suggested value for the `singularity_threshold` of [`evaluate`] and
/// [`inverse_or_damped`] (in units of det Ĵ, m²). The paper's arm has |det J| ≈ 0.03-0.07 m²
/// away from the stretched-out configuration.
pub const DEFAULT_SINGULARITY_THRESHOLD: f64 = 1e-6;

/// Damping λ² used when the caller's threshold is ≤ 0 (or NaN) and the exact inverse fails.
const FALLBACK_DAMPING: f64 = 1e-12;

pub use crate::adaptive::Law;

/// Controller gains (Sec. 3.3, 4.2) of the paper's arm: Γk 3 x 1, Γd 4 x 1
/// ([`crate::adaptive::Gains`]).
pub type Gains = crate::adaptive::Gains<2, 3, 1, 4, 1>;

impl Gains {
    /// Paper case 1 (Sec. 4.2.1; control-law.md table): α = 3.2, Γk = 2.8 I3, φ = 0.11,
    /// Γa = 0.001 I2, Γd = 0.001 I4, Kr = 3.5 I2, K = diag(0.8, 0.9), and for (41)
    /// Kv = 3.5 I2, Kp = α Kv.
    pub fn paper_case_1() -> Self {
        Self::paper_with(3.2, 2.8)
    }

    /// Paper case 2 (Sec. 4.2.2; control-law.md table): as case 1 but α = 3.5,
    /// Γk = 2.5 I3 (so Kp = 3.5 · 3.5 I2). The KT switching of case 2 belongs to the plant.
    pub fn paper_case_2() -> Self {
        Self::paper_with(3.5, 2.5)
    }

    fn paper_with(alpha: f64, gamma_k: f64) -> Self {
        let kv = Vector2::repeat(3.5);
        Self {
            alpha,
            phi: 0.11,
            kr: Vector2::repeat(3.5),
            k: Vector2::new(0.8, 0.9),
            kv,
            kp: alpha * kv,
            gamma_k: Vector3::repeat(gamma_k),
            gamma_d: Vector4::repeat(0.001),
            gamma_a: Vector2::repeat(0.001),
        }
    }

    /// Checks the design rules of Sec. 3.3 and returns the first violation.
    ///
    /// Every gain must be finite; α > 0, φ ≥ 0, αφ ≤ 1; K, Kr, Kv, Kp, Γk, Γd > 0
    /// elementwise. Γa ≥ 0 elementwise: the paper asks Γa > 0, but Γa = 0 is accepted so
    /// that actuator adaptation can be switched off. Indices in the violation are 1-based.
    pub fn validate(&self) -> Result<(), DesignRuleViolation> {
        const POS: &str = "must be > 0 (Sec. 3.3)";
        check("alpha", None, self.alpha, self.alpha > 0.0, POS)?;
        check(
            "phi",
            None,
            self.phi,
            self.phi >= 0.0,
            "must be >= 0 (Sec. 3.3)",
        )?;
        check(
            "phi",
            None,
            self.phi,
            self.alpha * self.phi <= 1.0,
            "must satisfy alpha*phi <= 1 (Sec. 3.3)",
        )?;
        check_all(
            "Kr",
            self.kr.as_slice(),
            |v| v > 0.0,
            "must be > 0 (Kr positive definite, Sec. 3.3)",
        )?;
        check_all(
            "K",
            self.k.as_slice(),
            |v| v > 0.0,
            "must be > 0 (K positive diagonal, Sec. 3.3)",
        )?;
        check_all(
            "Kv",
            self.kv.as_slice(),
            |v| v > 0.0,
            "must be > 0 (Kv positive definite, (41))",
        )?;
        check_all(
            "Kp",
            self.kp.as_slice(),
            |v| v > 0.0,
            "must be > 0 (Kp positive definite, (41))",
        )?;
        check_all(
            "Gamma_k",
            self.gamma_k.as_slice(),
            |v| v > 0.0,
            "must be > 0 (Gamma_k positive definite, Sec. 3.3)",
        )?;
        check_all(
            "Gamma_d",
            self.gamma_d.as_slice(),
            |v| v > 0.0,
            "must be > 0 (Gamma_d positive definite, Sec. 3.3)",
        )?;
        check_all(
            "Gamma_a",
            self.gamma_a.as_slice(),
            |v| v >= 0.0,
            "must be >= 0 (Gamma_a diagonal, Sec. 3.3; 0 disables actuator adaptation)",
        )
    }
}

/// Checks finiteness, then `ok`, for one gain value.
#[inline]
fn check(
    parameter: &'static str,
    index: Option<usize>,
    value: f64,
    ok: bool,
    rule: &'static str,
) -> Result<(), DesignRuleViolation> {
    let rule = if !value.is_finite() {
        "must be finite"
    } else if !ok {
        rule
    } else {
        return Ok(());
    };
    Err(DesignRuleViolation {
        parameter,
        index,
        rule,
        value,
    })
}

/// Checks every diagonal element of one gain matrix (1-based indices).
#[inline]
fn check_all(
    parameter: &'static str,
    values: &[f64],
    ok: impl Fn(f64) -> bool,
    rule: &'static str,
) -> Result<(), DesignRuleViolation> {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| check(parameter, Some(i + 1), v, ok(v), rule))
}

/// A gain that violates a design rule of Sec. 3.3, as reported by [`Gains::validate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignRuleViolation {
    /// Name of the gain: "alpha", "phi", "Kr", "K", "Kv", "Kp", "Gamma_k", "Gamma_d" or
    /// "Gamma_a".
    pub parameter: &'static str,
    /// 1-based index of the diagonal element, `None` for the scalars α and φ.
    pub index: Option<usize>,
    /// The rule that is violated, e.g. "must be > 0 (Kr positive definite, Sec. 3.3)".
    pub rule: &'static str,
    /// The offending value (for the αφ ≤ 1 rule: φ).
    pub value: f64,
}

impl fmt::Display for DesignRuleViolation {
    /// Formats as e.g. "Kr[2] = -1: must be > 0 (Kr positive definite, Sec. 3.3)".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(i) => write!(
                f,
                "{}[{}] = {}: {}",
                self.parameter, i, self.value, self.rule
            ),
            None => write!(f, "{} = {}: {}", self.parameter, self.value, self.rule),
        }
    }
}

impl std::error::Error for DesignRuleViolation {}

/// The adapted parameters of the paper's arm: ϕ̂k (24) (40), 3 x 1, ϕ̂d (25) (4), 4 x 1,
/// ϕ̂a (26), 2 x 1 ([`crate::adaptive::Estimates`]). The same type carries their time
/// derivatives in [`ControlOutput::rates`].
pub type Estimates = crate::adaptive::Estimates<2, 3, 1, 4, 1>;

impl Estimates {
    /// The paper's initial estimates (Sec. 4.2.1): ϕ̂k(0) = [0.26, 0.08, 0.07], ϕ̂d(0) = 0,
    /// ϕ̂a(0) = [-19, -16].
    pub fn paper_initial() -> Self {
        Self {
            phi_k: Vector3::new(0.26, 0.08, 0.07),
            phi_d: Vector4::zeros(),
            phi_a: Vector2::new(-19.0, -16.0),
        }
    }
}

/// Sampled measurements θ, θ̇, x, ẋ of the paper's arm ([`crate::adaptive::Measurement`]).
pub type Measurement = crate::adaptive::Measurement<2>;

/// Everything [`evaluate`] computes at one sample ([`crate::adaptive::Output`]); its
/// `kinematics` are the sin/cos terms of θ, which the online step-size check
/// (src/online_step.rs) uses with `j_hat_inv`.
pub type ControlOutput = crate::adaptive::Output<2, 3, 1, 4, 1, Trig>;

/// Inverse of a 2x2 Jacobian, or a damped least-squares inverse near a singularity.
///
/// The paper assumes Ĵ stays nonsingular (Remark 1); this function makes the controller
/// total anyway:
///
/// * `singularity_threshold > 0`: if |det J| ≥ threshold and the exact inverse is finite,
///   returns (J⁻¹, false). Otherwise returns the damped least-squares inverse
///   Jᵀ(JJᵀ + λ²I)⁻¹ with λ² = threshold, and `true`.
/// * `singularity_threshold ≤ 0` (or NaN): always the exact inverse, unless det J == 0
///   exactly or the exact inverse is not finite; then the damped inverse with λ² = 1e-12,
///   and `true`.
///
/// The damped inverse is computed from a closed-form SVD of J scaled to unit max-norm, as
/// V diag(σi / (σi² + λ²)) Uᵀ, so it is finite (each gain is at most 1/(2λ)) for any
/// finite J, including the zero matrix (result 0). A J with non-finite entries gives the
/// zero matrix and `true`.
pub fn inverse_or_damped(j: &Matrix2<f64>, singularity_threshold: f64) -> (Matrix2<f64>, bool) {
    if !j.iter().all(|v| v.is_finite()) {
        return (Matrix2::zeros(), true);
    }
    let positive = singularity_threshold > 0.0;
    let det = j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)];
    let use_exact = if positive {
        det.abs() >= singularity_threshold
    } else {
        det != 0.0
    };
    if use_exact {
        let inv = Matrix2::new(j[(1, 1)], -j[(0, 1)], -j[(1, 0)], j[(0, 0)]) * det.recip();
        if inv.iter().all(|v| v.is_finite()) {
            return (inv, false);
        }
    }
    let lambda_sq = if positive {
        singularity_threshold
    } else {
        FALLBACK_DAMPING
    };
    (damped_inverse(j, lambda_sq), true)
}

/// Damped least-squares inverse Jᵀ(JJᵀ + λ²I)⁻¹ = V diag(σ/(σ² + λ²)) Uᵀ of a finite
/// 2x2 matrix, via the closed-form SVD J = R(φ) diag(σx, σy) R(ϑ) (σy signed).
fn damped_inverse(j: &Matrix2<f64>, lambda_sq: f64) -> Matrix2<f64> {
    let scale = j.amax();
    if scale == 0.0 {
        return Matrix2::zeros();
    }
    let js = j / scale;
    let (a, b, c, d) = (js[(0, 0)], js[(0, 1)], js[(1, 0)], js[(1, 1)]);
    // js = E I + F diag(1, -1) + G [[0, 1], [1, 0]] + H [[0, -1], [1, 0]].
    let e = 0.5 * (a + d);
    let f = 0.5 * (a - d);
    let g = 0.5 * (c + b);
    let h = 0.5 * (c - b);
    let q = math::hypot(e, h);
    let r = math::hypot(f, g);
    let sx = q + r; // > 0 since js != 0
    let sy = (a * d - b * c) / sx; // signed; sx sy = det js, avoids cancellation in q - r
    let a1 = math::atan2(g, f);
    let a2 = math::atan2(h, e);
    let vt_angle = 0.5 * (a2 - a1); // js = R(u_angle) diag(sx, sy) R(vt_angle)
    let u_angle = 0.5 * (a2 + a1);
    let lambda = lambda_sq.sqrt();
    let gx = damped_gain(scale * sx, lambda, lambda_sq);
    let gy = damped_gain(scale * sy, lambda, lambda_sq);
    // J⁺ = R(vt_angle)ᵀ diag(gx, gy) R(u_angle)ᵀ.
    rotation(-vt_angle) * Matrix2::new(gx, 0.0, 0.0, gy) * rotation(-u_angle)
}

/// σ / (σ² + λ²), odd in σ, evaluated without overflow; bounded by 1/(2λ).
#[inline]
fn damped_gain(sigma: f64, lambda: f64, lambda_sq: f64) -> f64 {
    let m = sigma.abs();
    let g = if m == 0.0 || m.is_infinite() {
        0.0
    } else if m >= lambda {
        1.0 / (m + lambda_sq / m)
    } else {
        m / (m * m + lambda_sq)
    };
    g.copysign(sigma)
}

/// Rotation matrix R(a) = [[cos a, -sin a], [sin a, cos a]].
#[inline]
fn rotation(angle: f64) -> Matrix2<f64> {
    let (s, c) = math::sin_cos(angle);
    Matrix2::new(c, -s, s, c)
}

/// Evaluates the controller at one sample (all estimates at the sample, i.e. ϕ̂(t_k)).
///
/// Order of computation:
/// Ĵ = J(θ; ϕ̂k); Δx, Δẋ (6); ẋr, ẍr (7); Ĵ⁻¹ from [`inverse_or_damped`]; θ̇r = Ĵ⁻¹ẋr (16);
/// dϕ̂k/dt = Γk Ykᵀ(θ, θ̇r)(φΔẋ + Δx) (24); dĴ/dt = (∂Ĵ/∂θ)θ̇ + J(θ; dϕ̂k/dt);
/// θ̈r = Ĵ⁻¹(ẍr - (dĴ/dt)θ̇r) (17); s = θ̇ - θ̇r (9); Yd = Yd(θ, θ̇, θ̇r, θ̈r);
/// δo = Kr s - Yd ϕ̂d (23); u from (22), (41) or (42) according to `law`;
/// dϕ̂d/dt = -Γd Ydᵀ s (25); dϕ̂a/dt = -Γa diag(δo) s (26), for all three laws.
///
/// When Ĵ is (nearly) singular the damped inverse replaces Ĵ⁻¹ in (16) and (17) and
/// `jacobian_damped` is set; (17) is then no longer the exact derivative of (16).
/// The gains are not checked here; use [`Gains::validate`] once beforehand.
pub fn evaluate(
    law: Law,
    gains: &Gains,
    est: &Estimates,
    meas: &Measurement,
    desired: &DesiredState,
    singularity_threshold: f64,
) -> ControlOutput {
    evaluate_robust(
        law,
        gains,
        &Limits::off(),
        est,
        meas,
        desired,
        singularity_threshold,
    )
}

/// [`evaluate`] with the robust options of `crate::robust::Robustness` (= [`Limits`];
/// issue 9; docs/design.md, "Robust options"), through the one law of every arm,
/// [`crate::adaptive::evaluate`] (this module does not import crate::robust: no cycle):
///
/// * the rate (24) of ϕ̂k is projected ([`crate::adaptive::project_rate_onto_box`]) before it enters
///   dĴ/dt in (17) and the update, so that ϕ̂k stays in its box;
/// * u is saturated to |u_i| ≤ u_max,i; while any channel is saturated, all rates
///   (24)-(26) are 0 (conditional integration: the estimates are frozen, no wind-up).
///
/// With [`Limits::off`] the result is [`evaluate`]'s, bit for bit.
pub fn evaluate_robust(
    law: Law,
    gains: &Gains,
    robust: &Limits<2, 3, 1>,
    est: &Estimates,
    meas: &Measurement,
    desired: &DesiredState,
    singularity_threshold: f64,
) -> ControlOutput {
    crate::adaptive::evaluate(
        &PaperArm,
        law,
        gains,
        robust,
        est,
        meas,
        desired,
        singularity_threshold,
    )
}

/// det Ĵ(θ, ϕ̂k) and its gradient ∂det Ĵ/∂ϕ̂k for the paper's arm: Ĵ = J(θ; ϕ̂k) is
/// linear in ϕ̂k, Ĵ e_j = Yk(θ, e_j) ϕ̂k, so ∂det/∂ϕ̂k = Σ_j Yk(θ, e_j)ᵀ adj(Ĵ)_j,: (from
/// d det = tr(adj(Ĵ) dĴ)).
pub fn paper_det_gradient(trig: &Trig, j_hat: &Matrix2<f64>) -> (f64, Vector3<f64>) {
    let adj = crate::adaptive::adjugate(j_hat);
    let mut grad = Vector3::zeros();
    for j in 0..2 {
        let yk = kinematic_regressor_at(trig, &Vector2::from_fn(|r, _| f64::from(r == j)));
        grad += yk.transpose() * adj.row(j).transpose();
    }
    (j_hat.determinant(), grad)
}

/// The paper's 2-DOF arm (Sec. 4.1) for [`crate::adaptive::evaluate`]: its closed forms
/// (src/robot.rs) with ϕk = [l1, l2 + lo cos θo, lo sin θo] (40), ϕd = [a1..a4] (4), the
/// closed-form 2 x 2 inverse of [`inverse_or_damped`], and the products in the order the
/// paper FMUs have always computed them (bit for bit, tests/paper_bits.rs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PaperArm;

impl AdaptiveArm<2, 3, 1, 4, 1> for PaperArm {
    /// One set of sin/cos of the joint angles serves Ĵ, Yk, dĴ/dt and Yd.
    type Kinematics = Trig;
    type KinematicRegressor = Matrix2x3<f64>;
    type DynamicRegressor = Matrix2x4<f64>;

    #[inline]
    fn kinematics(&self, theta: &Vector2<f64>, _phi_k: &Vector3<f64>) -> Trig {
        Trig::new(theta)
    }
    #[inline]
    fn jacobian(&self, trig: &Trig, phi_k: &Vector3<f64>) -> Matrix2<f64> {
        jacobian_at(trig, phi_k)
    }
    #[inline]
    fn inverse_or_damped(&self, j: &Matrix2<f64>, threshold: f64) -> (Matrix2<f64>, bool) {
        inverse_or_damped(j, threshold)
    }
    #[inline]
    fn kinematic_regressor(&self, trig: &Trig, zeta: &Vector2<f64>) -> Matrix2x3<f64> {
        kinematic_regressor_at(trig, zeta)
    }
    #[inline]
    fn kinematic_regressor_norm_sq(&self, yk: &Matrix2x3<f64>) -> f64 {
        yk.norm_squared()
    }
    #[inline]
    fn det_and_gradient(&self, trig: &Trig, j_hat: &Matrix2<f64>) -> (f64, Vector3<f64>) {
        paper_det_gradient(trig, j_hat)
    }
    fn kinematic_regressor_transpose_times(
        &self,
        yk: &Matrix2x3<f64>,
        e: &Vector2<f64>,
    ) -> Vector3<f64> {
        yk.transpose() * e
    }
    #[inline]
    fn jacobian_time_derivative_times(
        &self,
        trig: &Trig,
        _yk: &Matrix2x3<f64>,
        theta_dot: &Vector2<f64>,
        phi_k: &Vector3<f64>,
        phi_k_rate: &Vector3<f64>,
        theta_dot_r: &Vector2<f64>,
    ) -> Vector2<f64> {
        jacobian_time_derivative_at(trig, theta_dot, phi_k, phi_k_rate) * theta_dot_r
    }
    #[inline]
    fn dynamic_regressor(
        &self,
        trig: &Trig,
        theta_dot: &Vector2<f64>,
        theta_dot_r: &Vector2<f64>,
        theta_ddot_r: &Vector2<f64>,
    ) -> Matrix2x4<f64> {
        dynamic_regressor_at(trig, theta_dot, theta_dot_r, theta_ddot_r)
    }
    #[inline]
    fn dynamic_regressor_times(&self, yd: &Matrix2x4<f64>, phi_d: &Vector4<f64>) -> Vector2<f64> {
        yd * phi_d
    }
    #[inline]
    fn dynamic_regressor_transpose_times(
        &self,
        yd: &Matrix2x4<f64>,
        s: &Vector2<f64>,
    ) -> Vector4<f64> {
        yd.transpose() * s
    }
}

/// Advances the estimates over one communication step of length `h` with explicit Euler,
/// ϕ̂(t_k + h) = ϕ̂(t_k) + h ϕ̂̇(t_k), using the rates computed by [`evaluate`] from the
/// samples at t_k (sampled-data form of (24)-(26)).
#[inline]
pub fn advance_estimates(est: &mut Estimates, rates: &Estimates, h: f64) {
    est.advance(rates, h);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{coriolis, forward_kinematics, inertia, ArmGeometry, PAPER_PHI_D};
    use crate::robot::{dynamic_regressor, jacobian, kinematic_regressor};
    use crate::trajectory::Circle;

    use crate::test_rng::Rng;

    const SAMPLES: usize = 300;
    const THRESHOLD: f64 = 1e-9;

    fn close(a: &Vector2<f64>, b: &Vector2<f64>, tol: f64) -> bool {
        (a - b).amax() <= tol * (1.0 + a.amax().max(b.amax()))
    }

    fn true_phi_k() -> Vector3<f64> {
        ArmGeometry::paper().phi_k()
    }

    /// A random sample away from the kinematic singularity: the arm's true state, a
    /// perturbed kinematic estimate, arbitrary dynamic/actuator estimates and a desired
    /// state from the paper's circle at a random time.
    fn random_case(rng: &mut Rng) -> (Estimates, Measurement, DesiredState) {
        let phi_k = true_phi_k();
        let theta = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(0.4, 2.4));
        let theta_dot = rng.vec2(3.0);
        let meas = Measurement {
            theta,
            theta_dot,
            x: forward_kinematics(&theta, &phi_k),
            x_dot: jacobian(&theta, &phi_k) * theta_dot,
        };
        let est = Estimates {
            phi_k: phi_k.map(|v| v * rng.uniform(0.6, 1.4)),
            phi_d: rng.vec4(1.0),
            phi_a: rng.vec2(20.0),
        };
        let desired = Circle::paper().sample(rng.uniform(0.0, 20.0));
        (est, meas, desired)
    }

    fn random_gains(rng: &mut Rng) -> Gains {
        let mut g = Gains::paper_case_1();
        g.kr = Vector2::new(rng.uniform(0.5, 5.0), rng.uniform(0.5, 5.0));
        g.k = Vector2::new(rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0));
        g.kv = Vector2::new(rng.uniform(0.5, 5.0), rng.uniform(0.5, 5.0));
        g.kp = Vector2::new(rng.uniform(0.5, 15.0), rng.uniform(0.5, 15.0));
        g.gamma_a = Vector2::new(rng.uniform(0.0, 0.1), rng.uniform(0.0, 0.1));
        g
    }

    #[test]
    fn reference_velocity_satisfies_estimated_kinematics() {
        // (15), (16): Ĵ θ̇r = ẋr = ẋd - α(x - xd).
        let mut rng = Rng(1);
        for _ in 0..SAMPLES {
            let (est, meas, des) = random_case(&mut rng);
            let gains = random_gains(&mut rng);
            let out = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            assert!(!out.jacobian_damped);
            let xr_dot = des.x_dot - gains.alpha * (meas.x - des.x);
            let lhs = jacobian(&meas.theta, &est.phi_k) * out.theta_dot_r;
            assert!(close(&lhs, &xr_dot, 1e-12));
            assert_eq!(out.task_error, meas.x - des.x);
            assert_eq!(out.task_velocity_error, meas.x_dot - des.x_dot);
            assert!(close(
                &out.sliding,
                &(meas.theta_dot - out.theta_dot_r),
                0.0
            ));
        }
    }

    #[test]
    fn proposed_law_equals_factored_form() {
        // (22) = -K⁻¹ diag(1 - ϕ̂a) δo.
        let mut rng = Rng(2);
        for _ in 0..SAMPLES {
            let (est, meas, des) = random_case(&mut rng);
            let gains = random_gains(&mut rng);
            let out = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            let factored = -(Vector2::repeat(1.0) - est.phi_a)
                .component_mul(&out.delta_o)
                .component_div(&gains.k);
            assert!(close(&out.u, &factored, 1e-12));
        }
    }

    #[test]
    fn delta_o_and_rates_match_definitions() {
        // (23), (24), (25), (26) recomputed from the returned θ̇r, θ̈r, s.
        let mut rng = Rng(3);
        for _ in 0..SAMPLES {
            let (est, meas, des) = random_case(&mut rng);
            let gains = random_gains(&mut rng);
            let out = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            let s = out.sliding;
            let yd = dynamic_regressor(
                &meas.theta,
                &meas.theta_dot,
                &out.theta_dot_r,
                &out.theta_ddot_r,
            );
            let delta_o = Matrix2::from_diagonal(&gains.kr) * s - yd * est.phi_d;
            assert!(close(&out.delta_o, &delta_o, 1e-12));
            let yk = kinematic_regressor(&meas.theta, &out.theta_dot_r);
            let e = gains.phi * out.task_velocity_error + out.task_error;
            let rk = nalgebra::Matrix3::from_diagonal(&gains.gamma_k) * yk.transpose() * e;
            assert!((out.rates.phi_k - rk).amax() < 1e-12);
            let rd = -nalgebra::Matrix4::from_diagonal(&gains.gamma_d) * yd.transpose() * s;
            assert!((out.rates.phi_d - rd).amax() < 1e-12);
            let ra = -Matrix2::from_diagonal(&gains.gamma_a) * Matrix2::from_diagonal(&delta_o) * s;
            assert!(close(&out.rates.phi_a, &ra, 1e-12));
        }
    }

    #[test]
    fn zero_actuator_estimate_makes_proposed_equal_no_adaptation() {
        let mut rng = Rng(4);
        for _ in 0..SAMPLES {
            let (mut est, meas, des) = random_case(&mut rng);
            est.phi_a = Vector2::zeros();
            let gains = random_gains(&mut rng);
            let p = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            let n = evaluate(
                Law::NoActuatorAdaptation,
                &gains,
                &est,
                &meas,
                &des,
                THRESHOLD,
            );
            assert!(close(&p.u, &n.u, 1e-13));
            // Everything but u is shared, the adaptation laws included.
            assert_eq!(p.rates.phi_a, n.rates.phi_a);
            assert_eq!(p.theta_ddot_r, n.theta_ddot_r);
            assert_eq!(p.rates.phi_k, n.rates.phi_k);
            assert_eq!(p.rates.phi_d, n.rates.phi_d);
        }
    }

    #[test]
    fn transpose_jacobian_law_differs_only_in_feedback_term() {
        // u(41) - u(22) = K⁻¹(Kr s - Ĵᵀ(Kv Δẋ + Kp Δx)).
        let mut rng = Rng(5);
        for _ in 0..SAMPLES {
            let (est, meas, des) = random_case(&mut rng);
            let gains = random_gains(&mut rng);
            let p = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            let t = evaluate(Law::TransposeJacobian, &gains, &est, &meas, &des, THRESHOLD);
            let j_hat = jacobian(&meas.theta, &est.phi_k);
            let fb = Matrix2::from_diagonal(&gains.kv) * (meas.x_dot - des.x_dot)
                + Matrix2::from_diagonal(&gains.kp) * (meas.x - des.x);
            let diff = (Matrix2::from_diagonal(&gains.kr) * p.sliding - j_hat.transpose() * fb)
                .component_div(&gains.k);
            assert!(close(&(t.u - p.u), &diff, 1e-11));
            assert_eq!(p.rates, t.rates);
        }
    }

    #[test]
    fn transpose_jacobian_law_equals_proposed_when_feedbacks_agree() {
        // Construct Ĵᵀ(Kv Δẋ + Kp Δx) = Kr s: exact kinematics (Ĵ = J), Δx = 0, so
        // Δẋ = J θ̇ - ẋd = J s, and Kv is chosen elementwise so that Ĵᵀ Kv J s = Kr s.
        let mut rng = Rng(6);
        let mut checked = 0;
        for _ in 0..SAMPLES {
            let (mut est, mut meas, des) = random_case(&mut rng);
            let mut gains = random_gains(&mut rng);
            est.phi_k = true_phi_k();
            meas.x = des.x;
            let j = jacobian(&meas.theta, &est.phi_k);
            let s = meas.theta_dot - j.try_inverse().unwrap() * des.x_dot;
            let w = j * s;
            let target = j.transpose().try_inverse().unwrap() * gains.kr.component_mul(&s);
            if w.amin() < 1e-3 {
                continue;
            }
            gains.kv = target.component_div(&w);
            let p = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            let t = evaluate(Law::TransposeJacobian, &gains, &est, &meas, &des, THRESHOLD);
            assert!(close(&p.sliding, &s, 1e-12));
            assert!(close(&p.u, &t.u, 1e-9), "{} vs {}", p.u, t.u);
            checked += 1;
        }
        assert!(checked > SAMPLES / 4);
    }

    /// Exact kinematic and dynamic estimates, arm exactly on the reference.
    fn on_reference_case(rng: &mut Rng) -> (Estimates, Measurement, DesiredState) {
        let phi_k = true_phi_k();
        let theta = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(0.4, 2.4));
        let j = jacobian(&theta, &phi_k);
        let x = forward_kinematics(&theta, &phi_k);
        let desired = DesiredState {
            x,
            x_dot: rng.vec2(0.5),
            x_ddot: rng.vec2(3.0),
        };
        // Δx = 0 ⇒ ẋr = ẋd; θ̇ = θ̇r = J⁻¹ẋd ⇒ ẋ = J θ̇ = ẋd.
        let theta_dot = j.try_inverse().unwrap() * desired.x_dot;
        let meas = Measurement {
            theta,
            theta_dot,
            x,
            x_dot: j * theta_dot,
        };
        let est = Estimates {
            phi_k,
            phi_d: Vector4::from(PAPER_PHI_D),
            phi_a: Vector2::zeros(),
        };
        (est, meas, desired)
    }

    #[test]
    fn on_reference_with_true_estimates_gives_computed_torque() {
        let mut rng = Rng(7);
        let phi_d = Vector4::from(PAPER_PHI_D);
        for _ in 0..SAMPLES {
            let (mut est, meas, des) = on_reference_case(&mut rng);
            let mut gains = random_gains(&mut rng);
            for law in [
                Law::Proposed,
                Law::TransposeJacobian,
                Law::NoActuatorAdaptation,
            ] {
                // K = KT, so the true ϕa = KT K⁻¹ - 1 = 0 (28).
                est.phi_a = Vector2::zeros();
                let out = evaluate(law, &gains, &est, &meas, &des, THRESHOLD);
                assert!(out.sliding.amax() < 1e-12);
                assert!(out.task_error.amax() == 0.0);
                assert!(out.task_velocity_error.amax() < 1e-15);
                assert!(out.rates.phi_k.amax() < 1e-12);
                assert!(out.rates.phi_d.amax() < 1e-12);
                assert!(out.rates.phi_a.amax() < 1e-12);
                let torque = inertia(&meas.theta, &phi_d) * out.theta_ddot_r
                    + coriolis(&meas.theta, &meas.theta_dot, &phi_d) * out.theta_dot_r;
                assert!(close(&gains.k.component_mul(&out.u), &torque, 1e-12));
            }
            // K ≠ KT with the ideal actuator estimate ϕ̂a = 1 - K KT⁻¹ (control-law.md item
            // 2): the applied torque KT u is again M θ̈r + C θ̇r.
            let kt = Vector2::new(rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0));
            gains.k = Vector2::new(rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0));
            est.phi_a = Vector2::repeat(1.0) - gains.k.component_div(&kt);
            let out = evaluate(Law::Proposed, &gains, &est, &meas, &des, THRESHOLD);
            let torque = inertia(&meas.theta, &phi_d) * out.theta_ddot_r
                + coriolis(&meas.theta, &meas.theta_dot, &phi_d) * out.theta_dot_r;
            assert!(close(&kt.component_mul(&out.u), &torque, 1e-12));
        }
    }

    #[test]
    fn reference_acceleration_is_derivative_of_reference_velocity() {
        // θ̇r(t) = Ĵ(θ(t); ϕ̂k(t))⁻¹ (ẋd(t) - α(x(t) - xd(t))). Move along a consistent
        // motion: θ(τ) = θ + τθ̇, ϕ̂k(τ) = ϕ̂k + τ ϕ̂̇k (rate from (24) at τ = 0),
        // x(τ) = f(θ(τ); ϕk) with the true kinematics (so dx/dτ = ẋ = J θ̇), desired at
        // t0 + τ. The central difference of θ̇r must equal θ̈r of (17).
        let mut rng = Rng(8);
        let circle = Circle::paper();
        let phi_k = true_phi_k();
        let eps = 1e-6;
        for _ in 0..SAMPLES {
            let gains = random_gains(&mut rng);
            let (est0, _, _) = random_case(&mut rng);
            let theta0 = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(0.4, 2.4));
            let theta_dot = rng.vec2(3.0);
            let t0 = rng.uniform(0.0, 20.0);
            let at = |tau: f64, phi_k_rate: &Vector3<f64>| {
                let theta = theta0 + tau * theta_dot;
                let meas = Measurement {
                    theta,
                    theta_dot,
                    x: forward_kinematics(&theta, &phi_k),
                    x_dot: jacobian(&theta, &phi_k) * theta_dot,
                };
                let mut est = est0;
                est.phi_k += tau * phi_k_rate;
                evaluate(
                    Law::Proposed,
                    &gains,
                    &est,
                    &meas,
                    &circle.sample(t0 + tau),
                    THRESHOLD,
                )
            };
            let out0 = at(0.0, &Vector3::zeros());
            let rate = out0.rates.phi_k;
            let fd = (at(eps, &rate).theta_dot_r - at(-eps, &rate).theta_dot_r) / (2.0 * eps);
            assert!(
                close(&out0.theta_ddot_r, &fd, 1e-6),
                "theta_ddot_r {} vs fd {}",
                out0.theta_ddot_r,
                fd
            );
        }
    }

    #[test]
    fn euler_step_of_estimates() {
        let mut est = Estimates::paper_initial();
        let start = est;
        let rates = Estimates {
            phi_k: Vector3::new(1.0, -2.0, 0.5),
            phi_d: Vector4::new(0.1, 0.2, -0.3, 0.4),
            phi_a: Vector2::new(-5.0, 3.0),
        };
        let h = 1e-4;
        advance_estimates(&mut est, &rates, h);
        for i in 0..3 {
            assert!((est.phi_k[i] - (start.phi_k[i] + h * rates.phi_k[i])).abs() < 1e-16);
        }
        for i in 0..4 {
            assert!((est.phi_d[i] - (start.phi_d[i] + h * rates.phi_d[i])).abs() < 1e-16);
        }
        for i in 0..2 {
            assert!((est.phi_a[i] - (start.phi_a[i] + h * rates.phi_a[i])).abs() < 1e-15);
        }
        // A zero step changes nothing.
        let before = est;
        advance_estimates(&mut est, &rates, 0.0);
        assert_eq!(est, before);
    }

    /// Damped least squares computed directly from its definition (moderate matrices only).
    fn reference_damped(j: &Matrix2<f64>, lambda_sq: f64) -> Matrix2<f64> {
        j.transpose()
            * (j * j.transpose() + lambda_sq * Matrix2::identity())
                .try_inverse()
                .unwrap()
    }

    #[test]
    fn inverse_is_exact_for_well_conditioned_matrices() {
        let mut rng = Rng(9);
        for _ in 0..SAMPLES {
            let j = rng.mat2(1.0);
            if j.determinant().abs() < 1e-2 {
                continue;
            }
            let (inv, damped) = inverse_or_damped(&j, 1e-3);
            assert!(!damped);
            assert!((j * inv - Matrix2::identity()).amax() < 1e-12);
            let (inv0, damped0) = inverse_or_damped(&j, 0.0);
            assert!(!damped0);
            assert_eq!(inv, inv0);
        }
    }

    #[test]
    fn damped_inverse_matches_definition() {
        let mut rng = Rng(10);
        for _ in 0..SAMPLES {
            // Rank-1-ish matrices and generic ones with a large threshold.
            let u = rng.vec2(1.0);
            let v = rng.vec2(1.0);
            let j = u * v.transpose() + 1e-4 * rng.mat2(1.0);
            let threshold = 0.01;
            let (inv, damped) = inverse_or_damped(&j, threshold);
            assert!(damped);
            let r = reference_damped(&j, threshold);
            assert!((inv - r).amax() < 1e-10 * (1.0 + r.amax()), "{inv} vs {r}");
            let g = rng.mat2(1.0);
            let (inv_g, damped_g) = inverse_or_damped(&g, 10.0);
            assert!(damped_g);
            assert!((inv_g - reference_damped(&g, 10.0)).amax() < 1e-12);
        }
    }

    #[test]
    fn damped_inverse_is_finite_for_degenerate_matrices() {
        let big = 1e300;
        let tiny = 1e-300;
        let cases = [
            Matrix2::zeros(),
            Matrix2::new(1.0, 2.0, 2.0, 4.0),
            Matrix2::new(1.0, 1.0, 1.0, 1.0 + 1e-15),
            Matrix2::new(big, big, big, big),
            Matrix2::new(big, -big, big, big),
            Matrix2::new(f64::MAX, f64::MAX, -f64::MAX, f64::MAX),
            Matrix2::new(tiny, 0.0, 0.0, tiny),
            Matrix2::new(5e-324, 0.0, 0.0, 0.0),
            Matrix2::new(0.0, 1e-170, 1e-170, 0.0),
            Matrix2::new(1e200, 0.0, 0.0, 1e-200),
        ];
        for j in cases {
            for threshold in [1e-6, 1.0, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300] {
                let (inv, _) = inverse_or_damped(&j, threshold);
                assert!(
                    inv.iter().all(|v| v.is_finite()),
                    "J = {j}, thr = {threshold}: {inv}"
                );
            }
        }
        let (z, damped) = inverse_or_damped(&Matrix2::zeros(), 1e-6);
        assert!(damped);
        assert_eq!(z, Matrix2::zeros());
        let (_, damped) = inverse_or_damped(&Matrix2::zeros(), 0.0);
        assert!(damped);
        // Threshold ≤ 0: a tiny but nonzero determinant still gets the exact inverse.
        let j = Matrix2::new(1.0, 0.0, 0.0, 1e-10);
        let (inv, damped) = inverse_or_damped(&j, 0.0);
        assert!(!damped);
        assert_eq!(inv, Matrix2::new(1.0, 0.0, 0.0, 1e10));
        // ... and the same matrix is damped with a positive threshold; the damped inverse
        // inverts the well-conditioned direction and suppresses the weak one.
        let (inv, damped) = inverse_or_damped(&j, 1e-6);
        assert!(damped);
        assert!((inv[(0, 0)] - 1.0 / (1.0 + 1e-6)).abs() < 1e-15);
        assert!((inv[(1, 1)] - 1e-10 / (1e-20 + 1e-6)).abs() < 1e-12);
        // The damped gain never exceeds 1/(2λ).
        let mut rng = Rng(11);
        for _ in 0..SAMPLES {
            let u = rng.vec2(1.0);
            let j = u * rng.vec2(1.0).transpose();
            let (inv, damped) = inverse_or_damped(&j, 1e-4);
            assert!(damped);
            assert!(inv.norm() <= 1.0 / (2.0 * 1e-2) * (1.0 + 1e-12));
        }
    }

    #[test]
    fn singular_kinematic_estimate_gives_finite_damped_output() {
        let gains = Gains::paper_case_1();
        let mut rng = Rng(12);
        for _ in 0..SAMPLES {
            let (mut est, meas, des) = random_case(&mut rng);
            est.phi_k = Vector3::new(0.3, 0.0, 0.0); // det Ĵ = 0 for every θ
            for law in [
                Law::Proposed,
                Law::TransposeJacobian,
                Law::NoActuatorAdaptation,
            ] {
                for threshold in [1e-6, 0.0] {
                    let out = evaluate(law, &gains, &est, &meas, &des, threshold);
                    assert!(out.jacobian_damped);
                    assert!(out.u.iter().all(|v| v.is_finite()));
                    assert!(out.theta_ddot_r.iter().all(|v| v.is_finite()));
                    assert!(out.rates.phi_k.iter().all(|v| v.is_finite()));
                    assert!(out.rates.phi_d.iter().all(|v| v.is_finite()));
                    assert!(out.rates.phi_a.iter().all(|v| v.is_finite()));
                }
            }
        }
    }

    #[test]
    fn validate_accepts_paper_cases() {
        assert_eq!(Gains::paper_case_1().validate(), Ok(()));
        assert_eq!(Gains::paper_case_2().validate(), Ok(()));
        let g = Gains::paper_case_1();
        assert_eq!(g.alpha, 3.2);
        assert_eq!(g.gamma_k, Vector3::repeat(2.8));
        assert_eq!(g.kp, 3.2 * g.kv);
        let g = Gains::paper_case_2();
        assert_eq!(g.alpha, 3.5);
        assert_eq!(g.gamma_k, Vector3::repeat(2.5));
        assert_eq!(g.kp, Vector2::repeat(3.5 * 3.5));
        let mut off = g;
        off.gamma_a = Vector2::zeros();
        assert_eq!(off.validate(), Ok(()));
    }

    #[test]
    fn validate_rejects_design_rule_violations() {
        let base = Gains::paper_case_1();
        let reject = |g: Gains, parameter: &str, index: Option<usize>| {
            let err = g.validate().expect_err("must be rejected");
            assert_eq!(err.parameter, parameter, "{err}");
            assert_eq!(err.index, index, "{err}");
            err
        };
        for alpha in [0.0, -1.0] {
            reject(Gains { alpha, ..base }, "alpha", None);
        }
        reject(Gains { phi: -0.01, ..base }, "phi", None);
        let e = reject(Gains { phi: 0.5, ..base }, "phi", None); // αφ = 1.6
        assert!(e.rule.contains("alpha*phi <= 1"));
        // αφ = 1 exactly is allowed.
        assert_eq!(
            Gains {
                alpha: 2.0,
                phi: 0.5,
                ..base
            }
            .validate(),
            Ok(())
        );
        for v in [0.0, -1.0] {
            let mut g = base;
            g.kr[1] = v;
            reject(g, "Kr", Some(2));
        }
        let mut g = base;
        g.kr[1] = -1.0;
        assert_eq!(
            g.validate().unwrap_err().to_string(),
            "Kr[2] = -1: must be > 0 (Kr positive definite, Sec. 3.3)"
        );
        let mut g = base;
        g.k[0] = 0.0;
        reject(g, "K", Some(1));
        let mut g = base;
        g.kv[1] = -3.0;
        reject(g, "Kv", Some(2));
        let mut g = base;
        g.kp[0] = 0.0;
        reject(g, "Kp", Some(1));
        let mut g = base;
        g.gamma_k[2] = 0.0;
        reject(g, "Gamma_k", Some(3));
        let mut g = base;
        g.gamma_d[3] = -1e-3;
        reject(g, "Gamma_d", Some(4));
        let mut g = base;
        g.gamma_a[1] = -1e-3;
        reject(g, "Gamma_a", Some(2));
        // Non-finite gains.
        let e = reject(
            Gains {
                alpha: f64::NAN,
                ..base
            },
            "alpha",
            None,
        );
        assert_eq!(e.rule, "must be finite");
        assert_eq!(e.to_string(), "alpha = NaN: must be finite");
        reject(
            Gains {
                phi: f64::NAN,
                ..base
            },
            "phi",
            None,
        );
        reject(
            Gains {
                alpha: f64::INFINITY,
                phi: 0.0,
                ..base
            },
            "alpha",
            None,
        );
        let mut g = base;
        g.kr[0] = f64::NAN;
        reject(g, "Kr", Some(1));
        let mut g = base;
        g.gamma_a[0] = f64::INFINITY;
        assert_eq!(reject(g, "Gamma_a", Some(1)).rule, "must be finite");
        let mut g = base;
        g.gamma_d[0] = f64::NEG_INFINITY;
        reject(g, "Gamma_d", Some(1));
    }

    /// Closed loop: RK4 plant M θ̈ + C θ̇ = KT u with true ϕd, ϕk, controller sampled at h
    /// with u held over 4 RK4 substeps. Returns (initial error norm, final error norm,
    /// RMSE per coordinate over samples every `rmse_every` steps).
    fn simulate_case_1(t_end: f64, h: f64, rmse_every: usize) -> (f64, f64, Vector2<f64>) {
        let gains = Gains::paper_case_1();
        let phi_k = true_phi_k();
        let phi_d = Vector4::from(PAPER_PHI_D);
        let kt = Vector2::new(1.2, 1.0);
        let circle = Circle::paper();
        let mut est = Estimates::paper_initial();
        let mut theta = Vector2::new(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_6);
        let mut theta_dot = Vector2::zeros();
        let accel = |th: &Vector2<f64>, thd: &Vector2<f64>, u: &Vector2<f64>| {
            let m = inertia(th, &phi_d);
            let rhs = kt.component_mul(u) - coriolis(th, thd, &phi_d) * thd;
            m.try_inverse().unwrap() * rhs
        };
        let steps = (t_end / h).round() as usize;
        let sub = 4;
        let dt = h / sub as f64;
        let mut e0 = 0.0;
        let mut e_end = 0.0;
        let mut sq = Vector2::zeros();
        let mut n = 0usize;
        for k in 0..=steps {
            let t = k as f64 * h;
            let meas = Measurement {
                theta,
                theta_dot,
                x: forward_kinematics(&theta, &phi_k),
                x_dot: jacobian(&theta, &phi_k) * theta_dot,
            };
            let des = circle.sample(t);
            let err = meas.x - des.x;
            if k == 0 {
                e0 = err.norm();
            }
            if k % rmse_every == 0 {
                sq += err.component_mul(&err);
                n += 1;
            }
            if k == steps {
                e_end = err.norm();
                break;
            }
            let out = evaluate(
                Law::Proposed,
                &gains,
                &est,
                &meas,
                &des,
                DEFAULT_SINGULARITY_THRESHOLD,
            );
            advance_estimates(&mut est, &out.rates, h);
            let u = out.u;
            for _ in 0..sub {
                let (q, w) = (theta, theta_dot);
                let k1q = w;
                let k1w = accel(&q, &w, &u);
                let k2q = w + 0.5 * dt * k1w;
                let k2w = accel(&(q + 0.5 * dt * k1q), &k2q, &u);
                let k3q = w + 0.5 * dt * k2w;
                let k3w = accel(&(q + 0.5 * dt * k2q), &k3q, &u);
                let k4q = w + dt * k3w;
                let k4w = accel(&(q + dt * k3q), &k4q, &u);
                theta = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
                theta_dot = w + dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
            }
        }
        let rmse = (sq / n as f64).map(f64::sqrt);
        (e0, e_end, rmse)
    }

    #[test]
    fn closed_loop_case_1_reduces_tracking_error() {
        let (e0, e_end, _) = simulate_case_1(2.0, 1e-4, 10);
        assert!(e0 > 0.5, "the arm starts away from the circle: {e0}");
        assert!(
            e_end.is_finite() && e_end < e0,
            "e(0) = {e0}, e(2 s) = {e_end}"
        );
    }

    /// 20 s run for reporting; `cargo test --release -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn closed_loop_case_1_report_20s() {
        let (e0, e2, _) = simulate_case_1(2.0, 1e-4, 10);
        let (_, e20, rmse) = simulate_case_1(20.0, 1e-4, 10);
        println!("e(0) = {e0:.6e}, e(2 s) = {e2:.6e}, e(20 s) = {e20:.6e}");
        println!("RMSE x1 = {:.6e}, x2 = {:.6e}", rmse[0], rmse[1]);
    }
}
