//! The online step-size check (issue 9; docs/design.md, "Online step-size check"): at
//! every sample, the largest communication step for which the sampled joint-velocity loop
//! is stable, from the current estimates and state.
//!
//! The init-time check of [`crate::robust::largest_stable_step`] sees only the sliding
//! gain. Along a run, u also depends on θ̇ through θ̈r (17), which contains the measured
//! task velocity twice (ẍr of (7) and the φ Δẋ of the adaptation (24) inside dĴ/dt), and
//! through the Coriolis term of Yd ϕ̂d (4). This module linearises the law in θ̇ exactly,
//! ∂(K u)/∂θ̇ = -G, splits G into the terms it comes from ([`Mode`]), and applies the
//! explicit-Euler bound h < 2 Re λ/|λ|² to the eigenvalues λ of A = M⁻¹ KT K⁻¹ G, with M
//! and KT of the nominal plant at the current θ.
//!
//! Nothing here allocates; [`bound`] is the per-step part, [`limiting_mode`] is for the
//! (one) warning.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::control::{ControlOutput, Estimates, Gains, Law};
use crate::robot::{
    inertia_at, jacobian_at, jacobian_time_derivative_at, kinematic_regressor_at, Trig,
};
use crate::robust::{NominalPlant, Robustness};

/// The terms of the law through which u depends on θ̇ (G = their sum).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The sliding feedback: diag(1 - ϕ̂a) Kr (22), -diag(ϕ̂a) Kr (41), Kr (42).
    Sliding,
    /// The task-space velocity feedback Ĵᵀ Kv ∂ẋ/∂θ̇ of (41).
    TaskVelocityFeedback,
    /// α Δẋ in ẍr of (7), inside θ̈r (17), weighted by M̂ in Yd ϕ̂d.
    ReferenceAcceleration,
    /// (∂Ĵ/∂θ) θ̇ in dĴ/dt of (17), weighted by M̂.
    JacobianRate,
    /// The φ Δẋ term of the kinematic adaptation (24) in dĴ/dt of (17), weighted by M̂:
    /// φ M̂ Ĵ⁻¹ Yk(θ̇r) Γk Yk(θ̇r)ᵀ ∂ẋ/∂θ̇.
    KinematicAdaptation,
    /// Ĉ(θ, θ̇) θ̇r in Yd ϕ̂d (4).
    Coriolis,
}

impl Mode {
    /// Every mode, in the order of [`FeedbackParts::parts`].
    pub const ALL: [Mode; 6] = [
        Mode::Sliding,
        Mode::TaskVelocityFeedback,
        Mode::ReferenceAcceleration,
        Mode::JacobianRate,
        Mode::KinematicAdaptation,
        Mode::Coriolis,
    ];

    /// What the mode is, for the log.
    pub fn describe(self) -> &'static str {
        match self {
            Mode::Sliding => "the sliding feedback (Kr with the actuator estimate, (22)/(41)/(42))",
            Mode::TaskVelocityFeedback => "the task-space velocity feedback J_hat^T Kv of (41)",
            Mode::ReferenceAcceleration => {
                "the alpha (x_dot - xd_dot) term of the reference acceleration (7) inside \
                 theta_ddot_r (17), weighted by M_hat"
            }
            Mode::JacobianRate => "the (dJ_hat/dtheta) theta_dot term of (17), weighted by M_hat",
            Mode::KinematicAdaptation => {
                "the phi Gamma_k term of the kinematic adaptation (24) inside theta_ddot_r \
                 (17), weighted by M_hat (phi_d_hat)"
            }
            Mode::Coriolis => "the Coriolis term C_hat(theta, theta_dot) theta_dot_r of (4)",
        }
    }
}

/// G = ∂(-K u)/∂θ̇ split by [`Mode`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedbackParts {
    /// One 2x2 gain per entry of [`Mode::ALL`], N·m·s/rad.
    pub parts: [Matrix2<f64>; 6],
}

impl FeedbackParts {
    /// G, the sum of the parts.
    #[inline]
    pub fn total(&self) -> Matrix2<f64> {
        self.parts.iter().fold(Matrix2::zeros(), |acc, p| acc + p)
    }

    /// G without the part of `mode`.
    pub fn without(&self, mode: Mode) -> Matrix2<f64> {
        Mode::ALL
            .iter()
            .zip(self.parts.iter())
            .filter(|(m, _)| **m != mode)
            .fold(Matrix2::zeros(), |acc, (_, p)| acc + p)
    }
}

/// The exact linearisation of the law of [`crate::control::evaluate_robust`] in θ̇ at one
/// sample, everything else (θ, x, the reference, the estimates) held.
///
/// `nominal_phi_k`: ∂ẋ/∂θ̇ of the task-velocity input is the arm's J(θ; ϕk) for a measured
/// ẋ; the check takes the nominal ϕk (not ϕ̂k: the fast mode of (42) appears while ϕ̂k is
/// far from ϕk, and J(θ; ϕ̂k) in its place misplaces it by a factor 4 in case 1). `None`:
/// ẋ comes from the FMU's filter of x and does not move with θ̇ within the sample. `out` is the law's output at this sample (θ̇r,
/// Δx, Δẋ, u, and its Trig terms and Ĵ⁻¹). A channel at the current limit does not depend on θ̇: its row is 0. A
/// component of (24) blocked by the projection does not either.
///
/// Derivation (docs/design.md): with P = ∂ẋ/∂θ̇ and r = θ̇r,
/// ∂θ̈r/∂θ̇ = -R, R = Ĵ⁻¹ (α P + D(r) + φ Yk(r) Π Γk Yk(r)ᵀ P), D(r) = (∂Ĵ/∂θ) r;
/// ∂(Yd ϕ̂d)/∂θ̇ = -M̂ R + E(r), E(r) w = Ĉ(θ, w) r; N = M̂ R - E;
/// (42): G = Kr + N; (22): G = diag(1 - ϕ̂a) (Kr + N);
/// (41): G = Ĵᵀ Kv P - diag(ϕ̂a) Kr + diag(1 - ϕ̂a) N.
#[allow(clippy::too_many_arguments)]
pub fn feedback_parts(
    law: Law,
    gains: &Gains,
    robust: &Robustness,
    est: &Estimates,
    out: &ControlOutput,
    nominal_phi_k: Option<&Vector3<f64>>,
) -> FeedbackParts {
    let trig = &out.kinematics;
    let j_hat = jacobian_at(trig, &est.phi_k);
    let j_inv = out.j_hat_inv;
    let p = match nominal_phi_k {
        Some(phi_k) => jacobian_at(trig, phi_k),
        None => Matrix2::zeros(),
    };
    let r = out.theta_dot_r;
    let yk = kinematic_regressor_at(trig, &r);
    // Π: the components of (24) that the projection leaves free at this sample.
    let raw_rate = gains
        .gamma_k
        .component_mul(&(yk.transpose() * (gains.phi * out.task_velocity_error + out.task_error)));
    let mut free = Vector3::repeat(1.0);
    for i in 0..3 {
        if (est.phi_k[i] >= robust.phi_k_max[i] && raw_rate[i] > 0.0)
            || (est.phi_k[i] <= robust.phi_k_min[i] && raw_rate[i] < 0.0)
        {
            free[i] = 0.0;
        }
    }
    let gamma_free = gains.gamma_k.component_mul(&free);
    let m_hat = inertia_at(trig, &est.phi_d);
    let d = jacobian_time_derivative_at(trig, &r, &est.phi_k, &Vector3::zeros());
    // Ĉ(θ, w) r = E w, Ĉ = [[-ĥ w2, -ĥ (w1 + w2)], [ĥ w1, 0]], ĥ = ϕ̂d3 s2 - ϕ̂d4 c2.
    let (s2, c2) = trig.sin_cos_theta2();
    let h = est.phi_d[2] * s2 - est.phi_d[3] * c2;
    let e = Matrix2::new(-h * r[1], -h * (r[0] + r[1]), h * r[0], 0.0);

    let m_j_inv = m_hat * j_inv;
    let n_alpha = m_j_inv * (gains.alpha * p);
    let n_rate = m_j_inv * d;
    let n_adapt =
        m_j_inv * (yk * Matrix2x3Diag(gamma_free).apply(&yk.transpose()) * (gains.phi * p));
    let n_coriolis = -e;
    let kr = Matrix2::from_diagonal(&gains.kr);
    let one_minus_a = Matrix2::from_diagonal(&est.phi_a.map(|a| 1.0 - a));
    let (sliding, task, weight) = match law {
        Law::Proposed => (one_minus_a * kr, Matrix2::zeros(), one_minus_a),
        Law::TransposeJacobian => (
            -Matrix2::from_diagonal(&est.phi_a) * kr,
            j_hat.transpose() * Matrix2::from_diagonal(&gains.kv) * p,
            one_minus_a,
        ),
        Law::NoActuatorAdaptation => (kr, Matrix2::zeros(), Matrix2::identity()),
    };
    let mut parts = [
        sliding,
        task,
        weight * n_alpha,
        weight * n_rate,
        weight * n_adapt,
        weight * n_coriolis,
    ];
    // A channel held at the current limit does not respond to θ̇.
    for i in 0..2 {
        if out.u[i].abs() >= robust.u_max[i] {
            for part in parts.iter_mut() {
                part[(i, 0)] = 0.0;
                part[(i, 1)] = 0.0;
            }
        }
    }
    FeedbackParts { parts }
}

/// Γk as a diagonal acting on the 3 x 2 matrix Ykᵀ (row scaling), without building a 3x3.
struct Matrix2x3Diag(Vector3<f64>);

impl Matrix2x3Diag {
    #[inline]
    fn apply(&self, ykt: &nalgebra::Matrix3x2<f64>) -> nalgebra::Matrix3x2<f64> {
        let mut out = *ykt;
        for i in 0..3 {
            out[(i, 0)] *= self.0[i];
            out[(i, 1)] *= self.0[i];
        }
        out
    }
}

/// M⁻¹ KT K⁻¹ of the nominal plant at the θ of `trig` (M symmetric positive definite by the
/// exit-init check of step_check_phi_d).
#[inline]
pub fn plant_factor(trig: &Trig, nominal: &NominalPlant, k: &Vector2<f64>) -> Matrix2<f64> {
    let m = inertia_at(trig, &nominal.phi_d);
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let m_inv = Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) / det;
    m_inv * Matrix2::from_diagonal(&nominal.kt.component_div(k))
}

/// The explicit-Euler bound min over the eigenvalues λ of `a` with Re λ > 0 of
/// 2 Re λ/|λ|² (+∞ if there is none). An eigenvalue with Re λ ≤ 0 is a mode that does not
/// decay in continuous time either: no step size makes it decay, so it is not a
/// step-size matter and is left out (non-finite entries give 0).
#[inline]
pub fn euler_bound(a: &Matrix2<f64>) -> f64 {
    let tr = a[(0, 0)] + a[(1, 1)];
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    if !(tr.is_finite() && det.is_finite()) {
        return 0.0;
    }
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        // real eigenvalues: 2/λ for the largest positive one
        let lambda_max = 0.5 * tr + disc.sqrt();
        if lambda_max > 0.0 {
            2.0 / lambda_max
        } else {
            f64::INFINITY
        }
    } else {
        // λ = tr/2 ± i √(-disc), |λ|² = det
        let re = 0.5 * tr;
        if re > 0.0 {
            2.0 * re / det
        } else {
            f64::INFINITY
        }
    }
}

/// The online bound at one sample: [`euler_bound`] of M⁻¹ KT K⁻¹ G.
#[inline]
pub fn bound(parts: &FeedbackParts, plant: &Matrix2<f64>) -> f64 {
    euler_bound(&(plant * parts.total()))
}

/// The mode that limits the bound: the part without which the bound would be largest,
/// with that bound.
pub fn limiting_mode(parts: &FeedbackParts, plant: &Matrix2<f64>) -> (Mode, f64) {
    let mut best = (Mode::Sliding, f64::NEG_INFINITY);
    for mode in Mode::ALL {
        let b = euler_bound(&(plant * parts.without(mode)));
        if b > best.1 {
            best = (mode, b);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{evaluate_robust, Measurement};
    use crate::robot::{jacobian, PAPER_PHI_D};
    use crate::test_rng::Rng;
    use crate::trajectory::DesiredState;
    use nalgebra::Vector4;

    /// K u at θ̇ with ẋ = P θ̇ (P fixed), everything else fixed.
    #[allow(clippy::too_many_arguments)]
    fn k_u(
        law: Law,
        gains: &Gains,
        robust: &Robustness,
        est: &Estimates,
        theta: &Vector2<f64>,
        w: &Vector2<f64>,
        x: &Vector2<f64>,
        p: &Matrix2<f64>,
        desired: &DesiredState,
    ) -> Vector2<f64> {
        let meas = Measurement {
            theta: *theta,
            theta_dot: *w,
            x: *x,
            x_dot: p * w,
        };
        evaluate_robust(law, gains, robust, est, &meas, desired, 1e-9)
            .u
            .component_mul(&gains.k)
    }

    #[test]
    fn the_feedback_gain_is_the_derivative_of_the_law_in_theta_dot() {
        let mut rng = Rng(0x5eed_1234_abcd_0077);
        for law in [
            Law::Proposed,
            Law::TransposeJacobian,
            Law::NoActuatorAdaptation,
        ] {
            for _ in 0..200 {
                let mut gains = Gains::paper_case_1();
                gains.gamma_k = Vector3::new(
                    rng.uniform(0.5, 30.0),
                    rng.uniform(0.5, 30.0),
                    rng.uniform(0.5, 30.0),
                );
                gains.phi = rng.uniform(0.0, 0.3);
                let est = Estimates {
                    phi_k: Vector3::new(0.31, 0.42, 0.07) + rng.vec3(0.05),
                    phi_d: Vector4::from(PAPER_PHI_D) * rng.uniform(0.0, 1.0) + rng.vec4(0.02),
                    phi_a: Vector2::new(rng.uniform(-20.0, 0.5), rng.uniform(-20.0, 0.5)),
                };
                let theta = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(0.4, 2.7));
                let w = rng.vec2(30.0);
                let x = crate::robot::forward_kinematics(&theta, &est.phi_k) + rng.vec2(0.2);
                let desired = DesiredState {
                    x: x + rng.vec2(0.3),
                    x_dot: rng.vec2(1.0),
                    x_ddot: rng.vec2(5.0),
                };
                let robust = Robustness::off();
                let phi_true = Vector3::new(0.31, 0.42, 0.07) + rng.vec3(0.05);
                let p = jacobian(&theta, &phi_true);
                let meas = Measurement {
                    theta,
                    theta_dot: w,
                    x,
                    x_dot: p * w,
                };
                let out = evaluate_robust(law, &gains, &robust, &est, &meas, &desired, 1e-9);
                let g = feedback_parts(law, &gains, &robust, &est, &out, Some(&phi_true)).total();
                let mut fd = Matrix2::zeros();
                for i in 0..2 {
                    let eps = 1e-6 * (1.0 + w[i].abs());
                    let mut wp = w;
                    let mut wm = w;
                    wp[i] += eps;
                    wm[i] -= eps;
                    let up = k_u(law, &gains, &robust, &est, &theta, &wp, &x, &p, &desired);
                    let um = k_u(law, &gains, &robust, &est, &theta, &wm, &x, &p, &desired);
                    fd.set_column(i, &(-(up - um) / (2.0 * eps)));
                }
                let scale = 1.0 + g.amax();
                assert!(
                    (g - fd).amax() < 1e-6 * scale,
                    "{law:?}: analytic {g} vs finite differences {fd}"
                );
            }
        }
    }

    #[test]
    fn with_zero_phi_d_the_online_gain_is_the_init_gain() {
        // ϕ̂d = 0 (the paper's start) leaves only the sliding part (and Kv for (41)):
        // the same G as robust::feedback_gain (with the nominal ϕk = ϕ̂k).
        let gains = Gains::paper_case_1();
        let est = Estimates::paper_initial();
        let theta = Vector2::new(1.2, 0.8);
        let meas = Measurement {
            theta,
            theta_dot: Vector2::new(0.3, -2.0),
            x: Vector2::new(0.1, 0.5),
            x_dot: Vector2::new(0.2, 0.1),
        };
        let desired = DesiredState {
            x: Vector2::new(0.3, 0.4),
            x_dot: Vector2::new(-0.1, 0.3),
            x_ddot: Vector2::new(1.0, 0.0),
        };
        for law in [
            Law::Proposed,
            Law::TransposeJacobian,
            Law::NoActuatorAdaptation,
        ] {
            let robust = Robustness::off();
            let out = evaluate_robust(law, &gains, &robust, &est, &meas, &desired, 1e-9);
            let g = feedback_parts(law, &gains, &robust, &est, &out, Some(&est.phi_k)).total();
            let g0 = crate::robust::feedback_gain(law, &gains, &est, &theta);
            assert!((g - g0).amax() < 1e-12 * g0.amax(), "{law:?}: {g} vs {g0}");
        }
    }

    #[test]
    fn euler_bound_matches_the_eigenvalues() {
        // real: diag(100, 10) -> 2/100
        assert_eq!(euler_bound(&Matrix2::new(100.0, 0.0, 0.0, 10.0)), 0.02);
        // complex: λ = 3 ± 4i -> 2·3/25
        let a = Matrix2::new(3.0, -4.0, 4.0, 3.0);
        assert!((euler_bound(&a) - 6.0 / 25.0).abs() < 1e-15);
        // a growing mode is not a step-size matter; a zero gain has no bound
        assert_eq!(
            euler_bound(&Matrix2::new(-1.0, 0.0, 0.0, -2.0)),
            f64::INFINITY
        );
        assert_eq!(euler_bound(&Matrix2::zeros()), f64::INFINITY);
        assert_eq!(euler_bound(&Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)), 0.0);
    }

    #[test]
    fn saturated_channels_and_filtered_velocity_drop_their_terms() {
        let gains = Gains::paper_case_1();
        let mut est = Estimates::paper_initial();
        est.phi_d = Vector4::from(PAPER_PHI_D);
        let theta = Vector2::new(0.4, 1.0);
        let meas = Measurement {
            theta,
            theta_dot: Vector2::new(3.0, -2.0),
            x: Vector2::new(0.1, 0.5),
            x_dot: Vector2::new(0.2, 0.1),
        };
        let desired = DesiredState {
            x: Vector2::new(0.3, 0.4),
            x_dot: Vector2::new(-0.1, 0.3),
            x_ddot: Vector2::new(1.0, 0.0),
        };
        let law = Law::NoActuatorAdaptation;
        let robust = Robustness {
            u_max: Vector2::new(f64::INFINITY, 1e-3),
            ..Robustness::off()
        };
        let out = evaluate_robust(law, &gains, &robust, &est, &meas, &desired, 1e-9);
        assert!(out.saturated);
        let phi_k = Vector3::from(crate::robot::PAPER_PHI_K);
        let parts = feedback_parts(law, &gains, &robust, &est, &out, Some(&phi_k));
        let g = parts.total();
        assert_eq!((g[(1, 0)], g[(1, 1)]), (0.0, 0.0));
        assert!(g[(0, 0)] != 0.0);
        let filtered = feedback_parts(law, &gains, &Robustness::off(), &est, &out, None);
        for mode in [
            Mode::ReferenceAcceleration,
            Mode::KinematicAdaptation,
            Mode::TaskVelocityFeedback,
        ] {
            let i = Mode::ALL.iter().position(|m| *m == mode).unwrap();
            assert_eq!(filtered.parts[i], Matrix2::zeros());
        }
    }
}
