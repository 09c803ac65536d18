//! Options that make the controller of [`crate::control`] usable outside the paper's
//! conditions (issue 9), each off by default so that the paper's cases stay bit for bit:
//!
//! * a current limit |u_i| ≤ u_max,i with conditional integration of the adaptation laws
//!   (24)-(26) while a channel is saturated (anti-windup);
//! * a box projection of the kinematic estimate ϕ̂k into [ϕk,min, ϕk,max];
//! * an estimate of the largest communication step for which the sampled loop is stable.
//!
//! See docs/design.md, "Robust options", for the schemes and the derivation.

use nalgebra::{Complex, Matrix2, Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

pub use crate::adaptive::{
    adjugate, keep_det_above, normalisation_factor, project_rate_onto_box, saturate, Limits,
};
use crate::control::{DesignRuleViolation, Estimates, Gains, Law};
use crate::robot::{inertia, jacobian};

/// Current limit and parameter box of the paper's arm ([`Limits`] with ϕk 3 x 1):
/// |u_i| ≤ u_max,i, A (+∞: no limit); the box [ϕk,min, ϕk,max] for ϕ̂k, m (∓∞: unbounded).
/// Serialized as the bit patterns of its entries, so that ±∞ survive JSON.
pub type Robustness = Limits<2, 3, 1>;

/// The model description's text of `u_max` (both controllers).
pub const U_MAX_DESCRIPTION: &str = "Current limit: |u_i| <= u_max_i; while a channel is \
    limited the adaptation (24)-(26) stops (anti-windup); > 0, or 0 (the default) = no limit";
/// The model description's text of `phi_k_min` (both controllers).
pub const PHI_K_MIN_DESCRIPTION: &str = "Lower corner of the box that the projection keeps \
    phi_k_hat in; < phi_k_max; phi_k_min = phi_k_max (the default: both 0) = no bound on that \
    component";
/// The model description's text of `phi_k_max` (both controllers).
pub const PHI_K_MAX_DESCRIPTION: &str = "Upper corner of the box that the projection keeps \
    phi_k_hat in; > phi_k_min; phi_k_max = phi_k_min (the default: both 0) = no bound on that \
    component";

/// The current limit an FMU's `u_max[i]` stands for: 0 (the default) is no limit, +∞;
/// any other value is itself (a negative one is refused by the validation). The model
/// description has no ±∞ start value (docs/design.md, "Model descriptions").
#[inline]
pub fn current_limit(value: f64) -> f64 {
    if value == 0.0 {
        f64::INFINITY
    } else {
        value
    }
}

/// The interval an FMU's `phi_k_min[i]`, `phi_k_max[i]` stand for: equal bounds (the
/// default 0, 0) are no bound, (-∞, +∞); any other pair is itself (lo > hi is refused by
/// the validation).
#[inline]
pub fn box_side(lo: f64, hi: f64) -> (f64, f64) {
    if lo == hi {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (lo, hi)
    }
}

impl Robustness {
    /// The options an FMU's parameter values stand for ([`current_limit`], [`box_side`]).
    pub fn from_parameters(
        u_max: Vector2<f64>,
        phi_k_min: Vector3<f64>,
        phi_k_max: Vector3<f64>,
    ) -> Self {
        let mut r = Robustness {
            u_max: u_max.map(current_limit),
            phi_k_min,
            phi_k_max,
            ..Self::off()
        };
        for i in 0..3 {
            (r.phi_k_min[i], r.phi_k_max[i]) = box_side(phi_k_min[i], phi_k_max[i]);
        }
        r
    }

    /// u_max > 0 (NaN refused, +∞ allowed); ϕk,min < ϕk,max elementwise (no NaN).
    /// Indices in the violation are 1-based.
    pub fn validate(&self) -> Result<(), DesignRuleViolation> {
        for (i, &v) in self.u_max.iter().enumerate() {
            if v.is_nan() || v <= 0.0 {
                return Err(DesignRuleViolation {
                    parameter: "u_max",
                    index: Some(i + 1),
                    rule: "must be > 0 (0 or +inf: no current limit)",
                    value: v,
                });
            }
        }
        check_remedies(self.det_j_hat_min, self.kinematic_normalisation)?;
        for i in 0..3 {
            let (lo, hi) = (self.phi_k_min[i], self.phi_k_max[i]);
            if lo.is_nan()
                || hi.is_nan()
                || lo >= hi
                || lo == f64::INFINITY
                || hi == f64::NEG_INFINITY
            {
                return Err(DesignRuleViolation {
                    parameter: "phi_k_min",
                    index: Some(i + 1),
                    rule: "must be < phi_k_max (same index; equal bounds: no bound), neither NaN",
                    value: lo,
                });
            }
        }
        Ok(())
    }

    /// Does the box contain `phi_k` (bounds included)?
    pub fn box_contains(&self, phi_k: &Vector3<f64>) -> bool {
        (0..3).all(|i| phi_k[i] >= self.phi_k_min[i] && phi_k[i] <= self.phi_k_max[i])
    }
}

/// `det_J_hat_min` and `kinematic_normalisation` finite and ≥ 0 (0: off); both families.
pub fn check_remedies(
    det_j_hat_min: f64,
    kinematic_normalisation: f64,
) -> Result<(), DesignRuleViolation> {
    for (parameter, v) in [
        ("det_J_hat_min", det_j_hat_min),
        ("kinematic_normalisation", kinematic_normalisation),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(DesignRuleViolation {
                parameter,
                index: None,
                rule: "must be finite and >= 0 (0: off)",
                value: v,
            });
        }
    }
    Ok(())
}

/// The projection operator for a box and a diagonal adaptation gain (Ioannou & Sun,
/// Robust Adaptive Control, 1996, the gradient projection onto a convex set): a component
/// of the rate that points out of the box from its boundary is set to 0, every other
/// component is left as it is (bit for bit inside the box).
#[inline]
pub fn project_rate(
    rate: &Vector3<f64>,
    phi_k: &Vector3<f64>,
    robust: &Robustness,
) -> Vector3<f64> {
    project_rate_onto_box(rate, phi_k, &robust.phi_k_min, &robust.phi_k_max)
}

/// The sampled-data form of the projection: after the Euler step of (24), ϕ̂k is put back
/// into the box (componentwise clipping, the Euclidean projection onto the box in the
/// metric Γk⁻¹ for a diagonal Γk). A no-op inside the box.
#[inline]
pub fn clip_to_box(est: &mut Estimates, robust: &Robustness) {
    for i in 0..3 {
        let v = est.phi_k[i];
        if v > robust.phi_k_max[i] {
            est.phi_k[i] = robust.phi_k_max[i];
        } else if v < robust.phi_k_min[i] {
            est.phi_k[i] = robust.phi_k_min[i];
        }
    }
}

// --- Remedies for the kinematic adaptation (issue 18) ---------------------------------
//
// Two options of the kinematic adaptation law (24), off by default (0), for both model
// families: the functions below are generic over the size of ϕ̂k (a 3-vector for the
// paper's arm, the 3 x N offsets d̂ of a generated chain), so that both controllers call
// the same code. See docs/robustness.md, "Remedies", for why and for the rules that set
// them.

/// The model description's text of `det_J_hat_min` (both controllers).
pub const DET_J_HAT_MIN_DESCRIPTION: &str = "Floor of |det J_hat| kept by the projection of \
    the kinematic adaptation (24): while |det J_hat| <= det_J_hat_min, the part of \
    d(phi_k_hat)/dt that would decrease |det J_hat| is projected out (Ioannou & Sun 1996, \
    ch. 4 gradient projection); >= 0, 0 (the default) = off";
/// The model description's text of `kinematic_normalisation` (both controllers).
pub const KINEMATIC_NORMALISATION_DESCRIPTION: &str = "Normalisation c of the kinematic \
    adaptation (24): d(phi_k_hat)/dt = Gamma_k Yk^T (phi dx_dot + dx) / (1 + c |Yk|^2), |Yk| \
    the Frobenius norm of the kinematic regressor Yk(theta, theta_dot_r) (Ioannou & Sun \
    1996, ch. 4 normalised gradient); >= 0, 0 (the default) = off";

/// What the step-size check needs of the plant: the largest motor gains KT expected, a
/// nominal dynamic parameter vector ϕd (for M(θ)) and, for the online check
/// ([`crate::online_step`]), a nominal kinematic parameter vector ϕk (for ∂ẋ/∂θ̇ = J(θ)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NominalPlant {
    /// Largest expected diagonal of KT, N·m/A.
    pub kt: Vector2<f64>,
    /// Nominal ϕd = [a1, a2, a3, a4], kg·m².
    pub phi_d: Vector4<f64>,
    /// Nominal ϕk = [l1, l2 + lo cos θo, lo sin θo], m.
    pub phi_k: Vector3<f64>,
}

/// The joint-space feedback gain G on θ̇ of the law, u ≈ -K⁻¹ G θ̇ + (terms slow in θ̇):
/// (22): diag(1 - ϕ̂a) Kr, from u = -K⁻¹ diag(1 - ϕ̂a) δo with δo ≈ Kr s;
/// (41): Ĵᵀ Kv Ĵ - diag(ϕ̂a) Kr;  (42): Kr.
pub fn feedback_gain(
    law: Law,
    gains: &Gains,
    est: &Estimates,
    theta: &Vector2<f64>,
) -> Matrix2<f64> {
    let kr = Matrix2::from_diagonal(&gains.kr);
    match law {
        Law::Proposed => Matrix2::from_diagonal(&est.phi_a.map(|a| 1.0 - a)) * kr,
        Law::TransposeJacobian => {
            let j = jacobian(theta, &est.phi_k);
            j.transpose() * Matrix2::from_diagonal(&gains.kv) * j
                - Matrix2::from_diagonal(&est.phi_a) * kr
        }
        Law::NoActuatorAdaptation => kr,
    }
}

/// Eigenvalues of a real 2x2 matrix.
fn eigenvalues(a: &Matrix2<f64>) -> [Complex<f64>; 2] {
    let tr = a[(0, 0)] + a[(1, 1)];
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        let r = disc.sqrt();
        [
            Complex::new(0.5 * tr + r, 0.0),
            Complex::new(0.5 * tr - r, 0.0),
        ]
    } else {
        let r = (-disc).sqrt();
        [Complex::new(0.5 * tr, r), Complex::new(0.5 * tr, -r)]
    }
}

/// Number of θ2 samples over [-π, π) in [`largest_stable_step`].
pub const STEP_CHECK_SAMPLES: usize = 360;

/// Estimate of the largest communication step h for which the sampled loop is stable.
///
/// Derivation (docs/design.md, "Step-size check"): with u held over [t_k, t_k + h] and
/// the fast part of the law u ≈ -K⁻¹ G s, the arm obeys M(θ) ṡ ≈ -KT K⁻¹ G s, and since
/// s is dominated by θ̇ (which the plant integrates while u is held), one step maps
/// s_(k+1) = (I - h A) s_k with A = M(θ)⁻¹ KT K⁻¹ G. This is stable iff |1 - h λ| < 1
/// for both eigenvalues λ of A, i.e. h < 2 Re λ / |λ|² (= 2/λ for real λ). The bound is
/// the minimum over θ2 ∈ [-π, π) (M depends on θ2 only; θ1 = θ(0)1 for the Ĵ of (41)),
/// evaluated with the nominal plant and the estimates at initialization. Returns 0 if
/// some A has an eigenvalue with Re λ ≤ 0 (the fast loop is not stabilising at all), and
/// +∞ if G = 0.
pub fn largest_stable_step(
    law: Law,
    gains: &Gains,
    est: &Estimates,
    theta1: f64,
    plant: &NominalPlant,
) -> f64 {
    let kt_over_k = Matrix2::from_diagonal(&plant.kt.component_div(&gains.k));
    let mut bound = f64::INFINITY;
    for n in 0..STEP_CHECK_SAMPLES {
        let theta2 = -core::f64::consts::PI
            + 2.0 * core::f64::consts::PI * n as f64 / STEP_CHECK_SAMPLES as f64;
        let theta = Vector2::new(theta1, theta2);
        let g = feedback_gain(law, gains, est, &theta);
        let Some(m_inv) = inertia(&theta, &plant.phi_d).try_inverse() else {
            return 0.0;
        };
        let a = m_inv * kt_over_k * g;
        for lambda in eigenvalues(&a) {
            let norm_sq = lambda.norm_sqr();
            if norm_sq == 0.0 {
                continue;
            }
            if lambda.re.is_nan() || lambda.re <= 0.0 {
                return 0.0;
            }
            bound = bound.min(2.0 * lambda.re / norm_sq);
        }
    }
    bound
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::law::{chain_det_gradient, Offsets};
    use crate::chain::ChainData;
    use crate::control::paper_det_gradient;
    use crate::robot::{Trig, PAPER_PHI_D, PAPER_PHI_K};
    use nalgebra::{SMatrix, SVector};

    #[test]
    fn the_finite_off_values_stand_for_the_infinities_of_off() {
        // the defaults of the model description (no start is INF, issue 18)
        let r = Robustness::from_parameters(Vector2::zeros(), Vector3::zeros(), Vector3::zeros());
        assert_eq!(r, Robustness::off());
        // ±∞ set by the master mean the same; other values are themselves
        let inf = Robustness::from_parameters(
            Vector2::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
            Vector3::repeat(f64::INFINITY),
        );
        assert_eq!(inf, Robustness::off());
        let some = Robustness::from_parameters(
            Vector2::new(20.0, 0.0),
            Vector3::new(0.2, 0.0, 0.0),
            Vector3::new(0.5, 0.6, 0.0),
        );
        assert_eq!(some.u_max, Vector2::new(20.0, f64::INFINITY));
        assert_eq!(some.phi_k_min, Vector3::new(0.2, 0.0, f64::NEG_INFINITY));
        assert_eq!(some.phi_k_max, Vector3::new(0.5, 0.6, f64::INFINITY));
        some.validate().unwrap();
        // what stays refused: a negative limit, NaN, lo > hi (a one-sided box left at 0)
        for (u, lo, hi, parameter) in [
            (-1.0, 0.0, 0.0, "u_max"),
            (f64::NAN, 0.0, 0.0, "u_max"),
            (1.0, 0.3, 0.0, "phi_k_min"),
            (1.0, f64::NAN, 0.0, "phi_k_min"),
        ] {
            let r = Robustness::from_parameters(
                Vector2::repeat(u),
                Vector3::new(lo, 0.0, 0.0),
                Vector3::new(hi, 0.0, 0.0),
            );
            assert_eq!(
                r.validate().unwrap_err().parameter,
                parameter,
                "{u} {lo} {hi}"
            );
        }
    }

    fn paper_plant() -> NominalPlant {
        NominalPlant {
            kt: Vector2::new(1.2, 1.0),
            phi_d: Vector4::from(PAPER_PHI_D),
            phi_k: Vector3::from(PAPER_PHI_K),
        }
    }

    #[test]
    fn off_changes_nothing() {
        let r = Robustness::off();
        r.validate().unwrap();
        for &v in &[0.0, -0.0, 1e300, -1e300, 3.25, f64::MIN_POSITIVE] {
            let u = Vector2::new(v, -v);
            let (s, sat) = saturate(&u, &r.u_max);
            assert!(!sat);
            assert_eq!(s[0].to_bits(), u[0].to_bits());
            assert_eq!(s[1].to_bits(), u[1].to_bits());
            let phi = Vector3::new(v, -v, 0.5);
            let rate = Vector3::new(-v, v, 1.0);
            assert_eq!(project_rate(&rate, &phi, &r), rate);
            let mut est = Estimates::paper_initial();
            est.phi_k = phi;
            clip_to_box(&mut est, &r);
            assert_eq!(est.phi_k, phi);
        }
    }

    #[test]
    fn saturation_limits_each_channel() {
        let u_max = Vector2::new(20.0, 5.0);
        let (s, sat) = saturate(&Vector2::new(30.0, -1.0), &u_max);
        assert!(sat);
        assert_eq!(s, Vector2::new(20.0, -1.0));
        let (s, sat) = saturate(&Vector2::new(-1.0, -7.0), &u_max);
        assert!(sat);
        assert_eq!(s, Vector2::new(-1.0, -5.0));
        let (s, sat) = saturate(&Vector2::new(20.0, -5.0), &u_max);
        assert!(!sat);
        assert_eq!(s, Vector2::new(20.0, -5.0));
    }

    #[test]
    fn projection_blocks_only_outward_rates_on_the_boundary() {
        let r = Robustness {
            phi_k_min: Vector3::new(0.1, 0.2, -0.1),
            phi_k_max: Vector3::new(0.5, 0.6, 0.2),
            ..Robustness::off()
        };
        let rate = Vector3::new(1.0, -1.0, 1.0);
        // interior: unchanged
        let inside = Vector3::new(0.3, 0.3, 0.0);
        assert_eq!(project_rate(&rate, &inside, &r), rate);
        // on the upper bound of 1 and lower bound of 2, pushing out: blocked
        let on = Vector3::new(0.5, 0.2, 0.0);
        assert_eq!(project_rate(&rate, &on, &r), Vector3::new(0.0, 0.0, 1.0));
        // on the boundary pushing in: unchanged
        assert_eq!(project_rate(&-rate, &on, &r), -rate);
        let mut est = Estimates::paper_initial();
        est.phi_k = Vector3::new(0.7, -3.0, 0.05);
        clip_to_box(&mut est, &r);
        assert_eq!(est.phi_k, Vector3::new(0.5, 0.2, 0.05));
        assert!(r.box_contains(&est.phi_k));
    }

    #[test]
    fn validate_refuses_bad_bounds() {
        let mut r = Robustness::off();
        r.u_max[1] = 0.0;
        let v = r.validate().unwrap_err();
        assert_eq!((v.parameter, v.index), ("u_max", Some(2)));
        r.u_max[1] = f64::NAN;
        assert!(r.validate().is_err());
        let mut r = Robustness::off();
        r.phi_k_min[2] = 0.3;
        r.phi_k_max[2] = 0.3;
        let v = r.validate().unwrap_err();
        assert_eq!((v.parameter, v.index), ("phi_k_min", Some(3)));
        r.phi_k_max[2] = f64::NAN;
        assert!(r.validate().is_err());
        let mut r = Robustness::off();
        r.phi_k_min[0] = f64::INFINITY;
        assert!(r.validate().is_err());
    }

    #[test]
    fn step_bound_is_two_over_the_largest_eigenvalue() {
        // (42) with Kr = 3.5 I, KT = K: A = 3.5 M⁻¹; check against the eigenvalues of
        // M⁻¹ on the same grid computed through nalgebra's symmetric eigen solver.
        let mut gains = Gains::paper_case_1();
        let plant = NominalPlant {
            kt: gains.k,
            phi_d: Vector4::from(PAPER_PHI_D),
            phi_k: Vector3::from(PAPER_PHI_K),
        };
        let est = Estimates::paper_initial();
        let h = largest_stable_step(Law::NoActuatorAdaptation, &gains, &est, 0.3, &plant);
        let mut lambda_max = 0.0_f64;
        for n in 0..STEP_CHECK_SAMPLES {
            let t2 = -core::f64::consts::PI
                + 2.0 * core::f64::consts::PI * n as f64 / STEP_CHECK_SAMPLES as f64;
            let m = inertia(&Vector2::new(0.0, t2), &plant.phi_d);
            let e = m.try_inverse().unwrap().symmetric_eigen();
            lambda_max = lambda_max.max(e.eigenvalues.max());
        }
        let expected = 2.0 / (3.5 * lambda_max);
        assert!((h - expected).abs() < 1e-12 * expected, "{h} vs {expected}");
        // the proposed law multiplies the gain by 1 - ϕ̂a(0) = [20, 17]: a smaller step
        let hp = largest_stable_step(Law::Proposed, &gains, &est, 0.3, &plant);
        assert!(hp < h / 15.0 && hp > h / 21.0, "{hp} vs {h}");
        // twice the gain halves the step
        gains.kr *= 2.0;
        let h2 = largest_stable_step(Law::NoActuatorAdaptation, &gains, &est, 0.3, &plant);
        assert!((h2 - 0.5 * h).abs() < 1e-12 * h);
    }

    #[test]
    fn step_bound_for_the_paper_gains_lies_between_the_measured_steps() {
        // docs/reproduction.md, study 1: the proposed law converges at h = 0.5 ms and
        // diverges at 1 ms in case 1.
        let h = largest_stable_step(
            Law::Proposed,
            &Gains::paper_case_1(),
            &Estimates::paper_initial(),
            core::f64::consts::FRAC_PI_2,
            &paper_plant(),
        );
        assert!(h > 5e-4 && h < 1e-3, "{h}");
    }

    #[test]
    fn unstabilising_gain_gives_zero() {
        let gains = Gains::paper_case_1();
        let mut est = Estimates::paper_initial();
        est.phi_a = Vector2::new(2.0, 2.0); // 1 - ϕ̂a < 0
        let h = largest_stable_step(Law::Proposed, &gains, &est, 0.0, &paper_plant());
        assert_eq!(h, 0.0);
    }

    // --- the remedies of the kinematic adaptation (issue 18) ---

    #[test]
    fn adjugate_times_matrix_is_the_determinant() {
        fn check<const N: usize>(m: SMatrix<f64, N, N>) {
            let det = crate::chain::law::determinant(&m);
            let lhs = m * adjugate(&m);
            let rhs = SMatrix::<f64, N, N>::identity() * det;
            assert!(
                (lhs - rhs).amax() <= 1e-14 * (1.0 + m.amax().powi(N as i32)),
                "{m}"
            );
        }
        check(SMatrix::<f64, 1, 1>::new(-0.7));
        check(Matrix2::new(0.3, -1.2, 0.8, 0.45));
        check(SMatrix::<f64, 3, 3>::new(
            0.3, -1.2, 0.8, 0.45, 0.1, -0.6, 2.0, 0.7, 0.2,
        ));
        // singular: adj(M) still finite and M adj(M) = 0
        check(Matrix2::new(1.0, 2.0, 0.5, 1.0));
        check(SMatrix::<f64, 3, 3>::new(
            1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.1, 0.2, 0.7,
        ));
        assert_eq!(
            adjugate(&Matrix2::new(1.0, 2.0, 0.5, 1.0)),
            Matrix2::new(1.0, -2.0, -0.5, 1.0)
        );
    }

    #[test]
    fn paper_det_gradient_matches_finite_differences() {
        for (theta, phi_k) in [
            (Vector2::new(0.4, 2.8), Vector3::new(0.26, 0.08, 0.07)),
            (Vector2::new(-2.0, 0.5), Vector3::from(PAPER_PHI_K)),
            (Vector2::new(1.0, -1.3), Vector3::new(0.3, 0.05, 0.0)),
        ] {
            let trig = Trig::new(&theta);
            let (det, grad) = paper_det_gradient(&trig, &jacobian(&theta, &phi_k));
            // the closed form det J = ϕk1 (ϕk2 sin θ2 + ϕk3 cos θ2)
            let closed = phi_k[0] * (phi_k[1] * theta[1].sin() + phi_k[2] * theta[1].cos());
            assert!((det - closed).abs() < 1e-15, "{det} {closed}");
            for i in 0..3 {
                let h = 1e-6;
                let mut p = phi_k;
                p[i] += h;
                let mut m = phi_k;
                m[i] -= h;
                let fd = (jacobian(&theta, &p).determinant() - jacobian(&theta, &m).determinant())
                    / (2.0 * h);
                assert!(
                    (grad[i] - fd).abs() < 1e-9,
                    "∂det/∂ϕk{}: {} vs {fd}",
                    i + 1,
                    grad[i]
                );
            }
        }
    }

    #[test]
    fn chain_det_gradient_matches_finite_differences() {
        use crate::chain::kinematics::{forward_kinematics, jacobian as chain_jacobian};
        use crate::chain::law::{determinant, with_offsets};
        use crate::chain::urdf::robots_chain;
        use crate::chain::Task;
        fn check<const N: usize>(chain: &crate::chain::Chain<N>, q: SVector<f64, N>) {
            let mut nominal = ChainData::<N>::default();
            forward_kinematics(chain, &mut nominal, &q);
            let nominal_offsets = crate::chain::law::nominal_offsets(chain);
            // estimated offsets away from the nominal ones, so that no entry is special
            let offsets = nominal_offsets.map(|v| 0.9 * v + 0.01);
            let det_at =
                |d: &Offsets<N>| determinant(&chain_jacobian(&with_offsets(chain, &nominal, d)));
            let placed = with_offsets(chain, &nominal, &offsets);
            let (det, grad) = chain_det_gradient(&placed, &chain_jacobian(&placed));
            assert_eq!(det, det_at(&offsets));
            let scale = grad.amax().max(det.abs());
            for k in 0..N {
                for c in 0..3 {
                    let h = 1e-6;
                    let (mut p, mut m) = (offsets, offsets);
                    p[(c, k)] += h;
                    m[(c, k)] -= h;
                    let fd = (det_at(&p) - det_at(&m)) / (2.0 * h);
                    assert!(
                        (grad[(c, k)] - fd).abs() < 1e-8 * scale,
                        "{}: ∂det/∂d[{c},{k}] = {} vs {fd}",
                        chain.name,
                        grad[(c, k)]
                    );
                }
            }
        }
        check(
            &robots_chain::<2>("planar_2r_paper.urdf", "tool", Task::Xy),
            SVector::from([0.3, 2.5]),
        );
        check(
            &robots_chain::<3>("puma560_3dof.urdf", "wrist", Task::Xyz),
            SVector::from([0.3, -0.7, 1.1]),
        );
        check(
            &robots_chain::<3>("scara_3dof.urdf", "tool", Task::Xyz),
            SVector::from([0.3, 1.2, -0.1]),
        );
    }

    #[test]
    fn det_floor_projection_stops_only_the_decrease_of_abs_det() {
        let gamma = Vector3::new(2.0, 1.0, 3.0);
        let grad = Vector3::new(0.5, -1.0, 0.25);
        let down = Vector3::new(-1.0, 1.0, 0.4); // grad·down = -1.4
        let up = -down;
        let floor = 0.01;
        // off, above the floor, or not decreasing |det|: bit for bit
        assert_eq!(
            keep_det_above(&down, &down, &gamma, 0.005, &grad, 0.0),
            down
        );
        assert_eq!(
            keep_det_above(&down, &down, &gamma, 0.02, &grad, floor),
            down
        );
        assert_eq!(keep_det_above(&up, &up, &gamma, 0.005, &grad, floor), up);
        // a negative det: |det| decreases along +grad
        assert_eq!(
            keep_det_above(&down, &down, &gamma, -0.005, &grad, floor),
            down
        );
        // on the boundary, decreasing: the rate of |det| becomes 0, and the change is along Γ∇
        let out = keep_det_above(&down, &down, &gamma, 0.005, &grad, floor);
        assert!(grad.dot(&out).abs() < 1e-15, "{out}");
        let change = (down - out).component_div(&gamma.component_mul(&grad));
        assert!((change[0] - change[1]).abs() < 1e-15 && (change[1] - change[2]).abs() < 1e-15);
        let out = keep_det_above(&up, &up, &gamma, -0.005, &grad, floor);
        assert!(grad.dot(&out).abs() < 1e-15, "{out}");
        // an entry stopped by the box stays 0; the others take the whole correction
        let boxed = Vector3::new(0.0, 1.0, 0.4);
        let out = keep_det_above(&down, &boxed, &gamma, 0.005, &grad, floor);
        assert_eq!(out[0], 0.0);
        assert!(grad.dot(&out).abs() < 1e-15, "{out}");
        // zero-gain entries (inactive offsets) likewise
        let g0 = Vector3::new(2.0, 0.0, 3.0);
        let r0 = Vector3::new(-1.0, 0.0, 0.4);
        let out = keep_det_above(&r0, &r0, &g0, 0.005, &grad, floor);
        assert_eq!(out[1], 0.0);
        assert!(grad.dot(&out).abs() < 1e-15, "{out}");
    }

    #[test]
    fn normalisation_bounds_the_rate_and_is_one_when_off() {
        assert_eq!(normalisation_factor(0.0, 1e300), 1.0);
        assert_eq!(normalisation_factor(0.5, 0.0), 1.0);
        // |Yk| |e| / (1 + c |Yk|²) ≤ |e| / (2 √c), with equality at |Yk|² = 1/c
        let c = 0.04;
        for y in [0.1, 1.0, 5.0, 50.0, 1e4] {
            let rate: f64 = y * normalisation_factor(c, y * y);
            assert!(
                rate <= 1.0 / (2.0 * c.sqrt()) * (1.0 + 1e-15),
                "{y}: {rate}"
            );
        }
        assert!((5.0 * normalisation_factor(c, 25.0) - 2.5).abs() < 1e-15);
    }

    #[test]
    fn the_remedies_are_checked_and_off_by_default() {
        let r = Robustness::off();
        assert_eq!((r.det_j_hat_min, r.kinematic_normalisation), (0.0, 0.0));
        assert!(r.validate().is_ok());
        for (d, c, name) in [
            (-1e-3, 0.0, "det_J_hat_min"),
            (f64::NAN, 0.0, "det_J_hat_min"),
            (0.0, -1.0, "kinematic_normalisation"),
            (0.0, f64::INFINITY, "kinematic_normalisation"),
        ] {
            let e = r.with_kinematic_remedies(d, c).validate().unwrap_err();
            assert_eq!(e.parameter, name);
        }
        let on = r.with_kinematic_remedies(1e-3, 0.5);
        assert!(on.validate().is_ok());
        // the serialized form keeps them
        let back: Robustness = serde_json::from_str(&serde_json::to_string(&on).unwrap()).unwrap();
        assert_eq!(back, on);
    }
}
