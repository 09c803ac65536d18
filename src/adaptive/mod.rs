//! One adaptive inverse-Jacobian law for every arm (issue 17): the evaluation of laws (22),
//! (41), (42) with the adaptation laws (24)-(26) of Zhou et al. (Complexity 2020), written
//! once, generic over [`AdaptiveArm`], which supplies what differs between arms: the
//! per-sample kinematics, Ĵ(θ; ϕ̂k), its inverse, the kinematic regressor Yk and the
//! ϕ̂k-part of dĴ/dt, the dynamic regressor Yd, and the layout of the estimates.
//!
//! Two implementations: the paper's closed forms for its 2-DOF arm
//! ([`crate::control::PaperArm`]: ϕk 3 x 1, ϕd 4 x 1, the 2 x 2 closed-form inverse) and the
//! general form for any URDF chain ([`crate::chain::law::RobotLaw`]: ϕk the 3 x N offset
//! matrix, ϕd the 10 x N inertial parameters). Both keep their float operation order (the
//! paper FMUs' results are bit for bit those of before the refactor, tests/paper_bits.rs):
//! where the two families compute a product differently, the trait supplies it.
//!
//! Shapes are const generics: N joints = m task coordinates, ϕk a KR x KC matrix, ϕd a
//! DR x DC matrix; every quantity is a fixed-size nalgebra matrix on the stack, and the
//! evaluation is static dispatch (no `dyn`, no allocation).

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::trajectory::Desired;

/// Which control law [`evaluate`] computes (re-exported as `crate::control::Law`). All
/// three share (6)-(17), (23) and the adaptation laws (24), (25); see the variants for u
/// and (26).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Law {
    /// The proposed inverse-Jacobian law (22): u = K⁻¹(-Kr s + Yd ϕ̂d + diag(δo) ϕ̂a),
    /// with actuator adaptation (26).
    Proposed,
    /// Transpose-Jacobian feedback (41):
    /// u = K⁻¹(-Ĵᵀ(Kv Δẋ + Kp Δx) + Yd ϕ̂d + diag(δo) ϕ̂a), with actuator adaptation (26).
    TransposeJacobian,
    /// No actuator adaptation (42): u = K⁻¹(-Kr s + Yd ϕ̂d). ϕ̂a does not enter u; it is
    /// still integrated by (26), as control-law.md says the comparison laws keep the same
    /// adaptation laws (it only shows in the `phi_a_hat` output).
    NoActuatorAdaptation,
}

/// What differs between arms. `N` joints (= task coordinates), ϕk of shape `KR` x `KC`,
/// ϕd of shape `DR` x `DC`.
pub trait AdaptiveArm<
    const N: usize,
    const KR: usize,
    const KC: usize,
    const DR: usize,
    const DC: usize,
>
{
    /// What the arm computes once per sample from θ and ϕ̂k and reuses for Ĵ, Yk, dĴ/dt,
    /// Yd (the paper's sin/cos terms; a chain's placements).
    type Kinematics;
    /// The kinematic regressor Yk(θ, ζ) (25)-(27) in the arm's layout.
    type KinematicRegressor;
    /// The dynamic regressor Yd(θ, θ̇, ζ, ζ̇) (4), (21) in the arm's layout.
    type DynamicRegressor;

    /// The per-sample kinematics at θ with the estimate ϕ̂k.
    fn kinematics(&self, theta: &SVector<f64, N>, phi_k: &SMatrix<f64, KR, KC>)
        -> Self::Kinematics;
    /// Ĵ = J(θ; ϕ̂k).
    fn jacobian(&self, kin: &Self::Kinematics, phi_k: &SMatrix<f64, KR, KC>) -> SMatrix<f64, N, N>;
    /// Ĵ⁻¹, or a damped inverse near a singularity (`true`); see
    /// [`crate::control::inverse_or_damped`].
    fn inverse_or_damped(
        &self,
        j: &SMatrix<f64, N, N>,
        singularity_threshold: f64,
    ) -> (SMatrix<f64, N, N>, bool);
    /// Yk(θ, ζ): Ĵ ζ is linear in ϕ̂k (Property 2), J(θ; ϕk) ζ = Yk(θ, ζ) ϕk.
    fn kinematic_regressor(
        &self,
        kin: &Self::Kinematics,
        zeta: &SVector<f64, N>,
    ) -> Self::KinematicRegressor;
    /// Ykᵀ e in the layout of ϕ̂k (the gradient of (24)).
    fn kinematic_regressor_transpose_times(
        &self,
        yk: &Self::KinematicRegressor,
        e: &SVector<f64, N>,
    ) -> SMatrix<f64, KR, KC>;
    /// |Yk|², the squared Frobenius norm of the kinematic regressor over the adapted entries
    /// of ϕ̂k, for the normalised (24) ([`normalisation_factor`]).
    fn kinematic_regressor_norm_sq(&self, yk: &Self::KinematicRegressor) -> f64;
    /// det Ĵ and ∂det Ĵ/∂ϕ̂k in the layout of ϕ̂k, for the floor of |det Ĵ|
    /// ([`keep_det_above`]).
    fn det_and_gradient(
        &self,
        kin: &Self::Kinematics,
        j_hat: &SMatrix<f64, N, N>,
    ) -> (f64, SMatrix<f64, KR, KC>);
    /// Sets to 0 the rates of the entries of ϕ̂k that are not adapted (default: none).
    #[inline]
    fn mask_kinematic_rate(&self, _rate: &mut SMatrix<f64, KR, KC>) {}
    /// (dĴ/dt) θ̇r with dĴ/dt = (∂Ĵ/∂θ) θ̇ + J(θ; dϕ̂k/dt) (Ĵ is linear in ϕ̂k), as (17) needs.
    #[allow(clippy::too_many_arguments)]
    fn jacobian_time_derivative_times(
        &self,
        kin: &Self::Kinematics,
        yk: &Self::KinematicRegressor,
        theta_dot: &SVector<f64, N>,
        phi_k: &SMatrix<f64, KR, KC>,
        phi_k_rate: &SMatrix<f64, KR, KC>,
        theta_dot_r: &SVector<f64, N>,
    ) -> SVector<f64, N>;
    /// Yd(θ, θ̇, θ̇r, θ̈r).
    fn dynamic_regressor(
        &self,
        kin: &Self::Kinematics,
        theta_dot: &SVector<f64, N>,
        theta_dot_r: &SVector<f64, N>,
        theta_ddot_r: &SVector<f64, N>,
    ) -> Self::DynamicRegressor;
    /// Yd ϕ̂d.
    fn dynamic_regressor_times(
        &self,
        yd: &Self::DynamicRegressor,
        phi_d: &SMatrix<f64, DR, DC>,
    ) -> SVector<f64, N>;
    /// Ydᵀ s in the layout of ϕ̂d (the gradient of (25)).
    fn dynamic_regressor_transpose_times(
        &self,
        yd: &Self::DynamicRegressor,
        s: &SVector<f64, N>,
    ) -> SMatrix<f64, DR, DC>;
}

/// The adapted parameters ϕ̂k (24), ϕ̂d (25), ϕ̂a (26) of an arm; the same type carries
/// their time derivatives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimates<
    const N: usize,
    const KR: usize,
    const KC: usize,
    const DR: usize,
    const DC: usize,
> {
    /// Kinematic parameter estimate ϕ̂k.
    pub phi_k: SMatrix<f64, KR, KC>,
    /// Dynamic parameter estimate ϕ̂d.
    pub phi_d: SMatrix<f64, DR, DC>,
    /// Actuator parameter estimate ϕ̂a, one per joint.
    pub phi_a: SVector<f64, N>,
}

impl<const N: usize, const KR: usize, const KC: usize, const DR: usize, const DC: usize>
    Estimates<N, KR, KC, DR, DC>
{
    /// All zero (the rates while the current is limited: conditional integration).
    #[inline]
    pub fn zeros() -> Self {
        Self {
            phi_k: SMatrix::zeros(),
            phi_d: SMatrix::zeros(),
            phi_a: SVector::zeros(),
        }
    }

    /// ϕ̂(t_k + h) = ϕ̂(t_k) + h ϕ̂̇(t_k): explicit Euler over one communication step with
    /// the rates of the samples at t_k (sampled-data form of (24)-(26)).
    #[inline]
    pub fn advance(&mut self, rates: &Self, h: f64) {
        self.phi_k += h * rates.phi_k;
        self.phi_d += h * rates.phi_d;
        self.phi_a += h * rates.phi_a;
    }
}

/// Controller gains (Sec. 3.3), diagonal matrices by their diagonals; Γk, Γd in the
/// layouts of ϕ̂k, ϕ̂d.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gains<const N: usize, const KR: usize, const KC: usize, const DR: usize, const DC: usize>
{
    /// α in (7): task-space position-error gain, α > 0, 1/s.
    pub alpha: f64,
    /// φ in (24): weight of Δẋ in the kinematic adaptation, φ ≥ 0, αφ ≤ 1, s.
    pub phi: f64,
    /// Diagonal of Kr in (22), (23).
    pub kr: SVector<f64, N>,
    /// Diagonal of K in (22), (41), (42): the controller's approximation of KT.
    pub k: SVector<f64, N>,
    /// Diagonal of Kv in (41) (used by [`Law::TransposeJacobian`] only).
    pub kv: SVector<f64, N>,
    /// Diagonal of Kp in (41) (used by [`Law::TransposeJacobian`] only).
    pub kp: SVector<f64, N>,
    /// Diagonal of Γk in (24), in the layout of ϕ̂k.
    pub gamma_k: SMatrix<f64, KR, KC>,
    /// Diagonal of Γd in (25), in the layout of ϕ̂d.
    pub gamma_d: SMatrix<f64, DR, DC>,
    /// Diagonal of Γa in (26); 0 switches actuator adaptation off.
    pub gamma_a: SVector<f64, N>,
}

/// Sampled measurements: joint angles and velocities, and the task-space position and
/// velocity (the paper's camera; ẋ is measured, not computed from Ĵ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<const N: usize> {
    /// Joint coordinates θ (rad, m for a prismatic joint).
    pub theta: SVector<f64, N>,
    /// Joint velocities θ̇.
    pub theta_dot: SVector<f64, N>,
    /// Task position x, m.
    pub x: SVector<f64, N>,
    /// Task velocity ẋ, m/s.
    pub x_dot: SVector<f64, N>,
}

/// The robust options (crate::robust) the law applies: the current limit |u_i| ≤ u_max,i
/// (conditional integration while limited) and the box [ϕk,min, ϕk,max] that the rate of
/// ϕ̂k is projected onto. ±∞ switch them off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Limits<const N: usize, const KR: usize, const KC: usize> {
    /// |u_i| ≤ u_max,i, A.
    #[serde(with = "matrix_bits")]
    pub u_max: SVector<f64, N>,
    /// Lower corner of the box for ϕ̂k (entries not adapted: -∞).
    #[serde(with = "matrix_bits")]
    pub phi_k_min: SMatrix<f64, KR, KC>,
    /// Upper corner of the box for ϕ̂k (entries not adapted: +∞).
    #[serde(with = "matrix_bits")]
    pub phi_k_max: SMatrix<f64, KR, KC>,
    /// Floor of |det Ĵ| kept by [`keep_det_above`], m² for the paper's arm; 0: off
    /// (issue 18).
    pub det_j_hat_min: f64,
    /// c of the normalised kinematic adaptation ([`normalisation_factor`]), s²/rad² (the
    /// units of 1/|Yk|², Yk(θ, θ̇r) in rad/s); 0: off (issue 18).
    pub kinematic_normalisation: f64,
}

impl<const N: usize, const KR: usize, const KC: usize> Default for Limits<N, KR, KC> {
    fn default() -> Self {
        Self::off()
    }
}

impl<const N: usize, const KR: usize, const KC: usize> Limits<N, KR, KC> {
    /// Every option off: no current limit, no box (the paper's controller).
    pub fn off() -> Self {
        Self {
            u_max: SVector::repeat(f64::INFINITY),
            phi_k_min: SMatrix::repeat(f64::NEG_INFINITY),
            phi_k_max: SMatrix::repeat(f64::INFINITY),
            det_j_hat_min: 0.0,
            kinematic_normalisation: 0.0,
        }
    }

    /// With the remedies of the kinematic adaptation (issue 18): the floor of |det Ĵ| and
    /// the normalisation c, both 0 = off.
    pub fn with_kinematic_remedies(self, det_j_hat_min: f64, kinematic_normalisation: f64) -> Self {
        Self {
            det_j_hat_min,
            kinematic_normalisation,
            ..self
        }
    }
}

/// Serde helper: a fixed-size f64 matrix as the bit patterns of its entries, so that ±∞
/// (the "off" value of the robust options) survive JSON.
pub mod matrix_bits {
    use nalgebra::SMatrix;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, const R: usize, const C: usize>(
        m: &SMatrix<f64, R, C>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        m.iter()
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const R: usize, const C: usize>(
        d: D,
    ) -> Result<SMatrix<f64, R, C>, D::Error> {
        let bits = Vec::<u64>::deserialize(d)?;
        if bits.len() != R * C {
            return Err(serde::de::Error::custom(format!(
                "expected {} values, got {}",
                R * C,
                bits.len()
            )));
        }
        Ok(SMatrix::from_iterator(bits.into_iter().map(f64::from_bits)))
    }
}

/// Saturates u componentwise to [-u_max, u_max]; returns whether any channel was
/// limited. With u_max = +∞ the current is returned unchanged, bit for bit. For any
/// number of joints. The robust layer (crate::robust) re-exports it.
#[inline]
pub fn saturate<const N: usize>(
    u: &SVector<f64, N>,
    u_max: &SVector<f64, N>,
) -> (SVector<f64, N>, bool) {
    let mut out = *u;
    let mut saturated = false;
    for i in 0..N {
        if out[i] > u_max[i] {
            out[i] = u_max[i];
            saturated = true;
        } else if out[i] < -u_max[i] {
            out[i] = -u_max[i];
            saturated = true;
        }
    }
    (out, saturated)
}

/// The projection operator for a box and a diagonal adaptation gain (Ioannou & Sun,
/// Robust Adaptive Control, 1996, the gradient projection onto a convex set), for an
/// estimate of any layout: a component of the rate that points out of the box [`lo`, `hi`]
/// from its boundary is set to 0, every other component is left as it is (bit for bit
/// inside the box). The robust layer (crate::robust) re-exports it.
#[inline]
pub fn project_rate_onto_box<const R: usize, const C: usize>(
    rate: &SMatrix<f64, R, C>,
    phi_k: &SMatrix<f64, R, C>,
    lo: &SMatrix<f64, R, C>,
    hi: &SMatrix<f64, R, C>,
) -> SMatrix<f64, R, C> {
    let mut out = *rate;
    for i in 0..R * C {
        if (phi_k[i] >= hi[i] && out[i] > 0.0) || (phi_k[i] <= lo[i] && out[i] < 0.0) {
            out[i] = 0.0;
        }
    }
    out
}

// --- Remedies for the kinematic adaptation (issue 18) ---------------------------------
//
// Two options of the kinematic adaptation law (24), off by default (0), for every arm:
// generic over the layout of ϕ̂k (a 3-vector for the paper's arm, the 3 x N offsets d̂ of a
// generated chain). See docs/robustness.md, "Remedies", for why and for the rules that set
// them.

/// The divisor 1/m² of the normalised adaptation law, m² = 1 + c |Yk|² (Ioannou & Sun,
/// Robust Adaptive Control, 1996, Sec. 4.3-4.5: the normalised gradient law
/// θ̇ = Γ ε φ / m², m² = 1 + n_s², n_s² = c φᵀφ): the rate of ϕ̂k then stays bounded by
/// |Γk| |e| / (2 √c) however large the regressor grows (a fast transient, θ̇r large near a
/// folded pose), while for |Yk|² ≪ 1/c the law is (24). 1 when `c` is 0 (off).
#[inline]
pub fn normalisation_factor(c: f64, regressor_norm_sq: f64) -> f64 {
    1.0 / (1.0 + c * regressor_norm_sq)
}

/// The adjugate adj(M) (M adj(M) = det(M) I) of a small square matrix: closed forms for
/// N ≤ 3 (finite and exact at a singular M, unlike det(M) M⁻¹); det(M) M⁻¹ above.
pub fn adjugate<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    match N {
        1 => SMatrix::identity(),
        2 => SMatrix::from_fn(|r, c| match (r, c) {
            (0, 0) => m[(1, 1)],
            (1, 1) => m[(0, 0)],
            _ => -m[(r, c)],
        }),
        3 => SMatrix::from_fn(|r, c| {
            // adj(M)_rc = cofactor_cr.
            let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
            let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
            m[(r1, c1)] * m[(r2, c2)] - m[(r1, c2)] * m[(r2, c1)]
        }),
        // N > 3 (no arm of today's controllers): det(M) M⁻¹ through a dynamic matrix.
        _ => {
            let d = nalgebra::DMatrix::from_fn(N, N, |r, c| m[(r, c)]);
            let det = d.clone().determinant();
            match d.try_inverse() {
                Some(inv) => SMatrix::from_fn(|r, c| inv[(r, c)] * det),
                None => SMatrix::zeros(),
            }
        }
    }
}

/// The projection that keeps |det Ĵ| above a floor (the gradient projection of Ioannou &
/// Sun 1996, Sec. 4.4, onto {ϕ̂k : g(ϕ̂k) = floor - |det Ĵ(θ, ϕ̂k)| ≤ 0}, at the current θ):
/// on or beyond the boundary, |det Ĵ| ≤ `floor`, a rate that would decrease |det Ĵ|
/// (∇|det|ᵀ ϕ̂̇k < 0) loses its component along Γk ∇|det|,
///
///   ϕ̂̇k ← ϕ̂̇k - Γf ∇ (∇ᵀ ϕ̂̇k) / (∇ᵀ Γf ∇),   ∇ = sign(det Ĵ) ∂det Ĵ/∂ϕ̂k,
///
/// so that |det Ĵ| stays constant to first order; every other rate is returned as it is,
/// bit for bit. Adaptive Jacobian control needs Ĵ invertible along the run (Cheah, Liu &
/// Slotine, IEEE TAC 51(6), 2006, assume a projection that keeps it so): near det Ĵ = 0,
/// Ĵ⁻¹ in (16), (17) and the fast loop's gain grow without bound.
///
/// `boxed` is the rate after the box projection ([`project_rate_onto_box`]) and `raw` before it:
/// an entry the box has stopped (raw ≠ 0, boxed = 0) and an entry with zero gain stay 0
/// (Γf is Γk with those entries 0). `floor` ≤ 0 is off.
pub fn keep_det_above<const R: usize, const C: usize>(
    raw: &SMatrix<f64, R, C>,
    boxed: &SMatrix<f64, R, C>,
    gamma: &SMatrix<f64, R, C>,
    det: f64,
    det_gradient: &SMatrix<f64, R, C>,
    floor: f64,
) -> SMatrix<f64, R, C> {
    if !(floor > 0.0 && det.abs() <= floor) {
        return *boxed;
    }
    let grad = if det < 0.0 {
        -det_gradient
    } else {
        *det_gradient
    };
    let descent = grad.dot(boxed);
    if descent >= 0.0 || descent.is_nan() {
        return *boxed;
    }
    let free_gain = SMatrix::<f64, R, C>::from_fn(|r, c| {
        if raw[(r, c)] != 0.0 && boxed[(r, c)] == 0.0 {
            0.0
        } else {
            gamma[(r, c)]
        }
    });
    let w = free_gain.component_mul(&grad);
    let denom = grad.dot(&w);
    if denom > 0.0 {
        boxed - w * (descent / denom)
    } else {
        SMatrix::zeros()
    }
}

/// Everything [`evaluate`] computes at one sample; `K` is the arm's per-sample
/// kinematics ([`AdaptiveArm::Kinematics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<
    const N: usize,
    const KR: usize,
    const KC: usize,
    const DR: usize,
    const DC: usize,
    K,
> {
    /// Motor current u, (22) / (41) / (42).
    pub u: SVector<f64, N>,
    /// Δx = x - xd (6).
    pub task_error: SVector<f64, N>,
    /// Δẋ = ẋ - ẋd (6).
    pub task_velocity_error: SVector<f64, N>,
    /// s = θ̇ - θ̇r (9).
    pub sliding: SVector<f64, N>,
    /// θ̇r = Ĵ⁻¹ ẋr (16).
    pub theta_dot_r: SVector<f64, N>,
    /// θ̈r = Ĵ⁻¹(ẍr - (dĴ/dt) θ̇r) (17).
    pub theta_ddot_r: SVector<f64, N>,
    /// δo = Kr s - Yd ϕ̂d (23).
    pub delta_o: SVector<f64, N>,
    /// Rates of the estimates (24)-(26); all 0 while u is limited.
    pub rates: Estimates<N, KR, KC, DR, DC>,
    /// The damped inverse of Ĵ was used.
    pub jacobian_damped: bool,
    /// u was limited to u_max (the rates are then 0).
    pub saturated: bool,
    /// Ĵ of this sample.
    pub j_hat: SMatrix<f64, N, N>,
    /// Ĵ⁻¹ (possibly damped) as used in (16), (17).
    pub j_hat_inv: SMatrix<f64, N, N>,
    /// The arm's kinematics of this sample (the paper's sin/cos terms, for the online
    /// step-size check of src/online_step.rs, which linearises this law).
    pub kinematics: K,
}

/// Evaluates the controller at one sample (all estimates at the sample, ϕ̂(t_k)).
///
/// Order of computation: Ĵ = J(θ; ϕ̂k); Δx, Δẋ (6); ẋr, ẍr (7); Ĵ⁻¹ (16);
/// dϕ̂k/dt = Γk Ykᵀ(θ, θ̇r)(φΔẋ + Δx) (24), projected onto the box
/// ([`project_rate_onto_box`]); θ̈r = Ĵ⁻¹(ẍr - (dĴ/dt)θ̇r) (17) with the
/// total derivative of Ĵ; s = θ̇ - θ̇r (9); Yd(θ, θ̇, θ̇r, θ̈r); δo = Kr s - Yd ϕ̂d (23);
/// u from (22), (41) or (42), limited ([`saturate`]);
/// dϕ̂d/dt = -Γd Ydᵀ s (25); dϕ̂a/dt = -Γa diag(δo) s (26) for all three laws (the
/// comparison laws keep the same adaptation laws, control-law.md); all rates 0 while u is
/// limited (conditional integration).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn evaluate<
    A,
    const N: usize,
    const KR: usize,
    const KC: usize,
    const DR: usize,
    const DC: usize,
>(
    arm: &A,
    law: Law,
    gains: &Gains<N, KR, KC, DR, DC>,
    limits: &Limits<N, KR, KC>,
    est: &Estimates<N, KR, KC, DR, DC>,
    meas: &Measurement<N>,
    desired: &Desired<N>,
    singularity_threshold: f64,
) -> Output<N, KR, KC, DR, DC, A::Kinematics>
where
    A: AdaptiveArm<N, KR, KC, DR, DC>,
{
    let theta_dot = &meas.theta_dot;
    let kin = arm.kinematics(&meas.theta, &est.phi_k);
    let j_hat = arm.jacobian(&kin, &est.phi_k);

    // (6) task-space errors.
    let dx = meas.x - desired.x;
    let dx_dot = meas.x_dot - desired.x_dot;
    // (7) task-space reference velocity and acceleration.
    let xr_dot = desired.x_dot - gains.alpha * dx;
    let xr_ddot = desired.x_ddot - gains.alpha * dx_dot;

    // (16) joint reference velocity.
    let (j_inv, jacobian_damped) = arm.inverse_or_damped(&j_hat, singularity_threshold);
    let theta_dot_r = j_inv * xr_dot;

    // (24) kinematic adaptation law, projected; its rate enters dĴ/dt in (17).
    let yk = arm.kinematic_regressor(&kin, &theta_dot_r);
    let gradient = arm.kinematic_regressor_transpose_times(&yk, &(gains.phi * dx_dot + dx));
    let mut phi_k_raw = gains.gamma_k.component_mul(&gradient);
    if limits.kinematic_normalisation > 0.0 {
        // Normalised (24) (issue 18).
        phi_k_raw *= normalisation_factor(
            limits.kinematic_normalisation,
            arm.kinematic_regressor_norm_sq(&yk),
        );
    }
    let mut phi_k_rate =
        project_rate_onto_box(&phi_k_raw, &est.phi_k, &limits.phi_k_min, &limits.phi_k_max);
    arm.mask_kinematic_rate(&mut phi_k_rate);
    if limits.det_j_hat_min > 0.0 {
        // |det Ĵ| kept above its floor (issue 18).
        let (det, grad) = arm.det_and_gradient(&kin, &j_hat);
        phi_k_rate = keep_det_above(
            &phi_k_raw,
            &phi_k_rate,
            &gains.gamma_k,
            det,
            &grad,
            limits.det_j_hat_min,
        );
    }

    // (17) joint reference acceleration with the total derivative of Ĵ.
    let j_hat_dot_theta_dot_r = arm.jacobian_time_derivative_times(
        &kin,
        &yk,
        theta_dot,
        &est.phi_k,
        &phi_k_rate,
        &theta_dot_r,
    );
    let theta_ddot_r = j_inv * (xr_ddot - j_hat_dot_theta_dot_r);

    // (9) sliding vector.
    let s = theta_dot - theta_dot_r;

    // (4), (21) dynamic regressor at ξ = θ̇r; (23) δo.
    let yd = arm.dynamic_regressor(&kin, theta_dot, &theta_dot_r, &theta_ddot_r);
    let yd_phi_d = arm.dynamic_regressor_times(&yd, &est.phi_d);
    let kr_s = gains.kr.component_mul(&s);
    let delta_o = kr_s - yd_phi_d;
    // Ya(δo) ϕ̂a = diag(δo) ϕ̂a.
    let actuator_term = delta_o.component_mul(&est.phi_a);

    let k_u = match law {
        // (22)
        Law::Proposed => -kr_s + yd_phi_d + actuator_term,
        // (41)
        Law::TransposeJacobian => {
            let feedback = gains.kv.component_mul(&dx_dot) + gains.kp.component_mul(&dx);
            -(j_hat.transpose() * feedback) + yd_phi_d + actuator_term
        }
        // (42)
        Law::NoActuatorAdaptation => -kr_s + yd_phi_d,
    };
    let (u, saturated) = saturate(&k_u.component_div(&gains.k), &limits.u_max);

    let rates = if saturated {
        // Conditional integration (anti-windup): no adaptation while u is limited.
        Estimates::zeros()
    } else {
        Estimates {
            phi_k: phi_k_rate,
            // (25) dynamic adaptation law.
            phi_d: -gains
                .gamma_d
                .component_mul(&arm.dynamic_regressor_transpose_times(&yd, &s)),
            // (26) actuator adaptation law: Ya(δo)ᵀ s = diag(δo) s; (42) integrates it
            // although u ignores ϕ̂a.
            phi_a: -gains.gamma_a.component_mul(&delta_o.component_mul(&s)),
        }
    };

    Output {
        u,
        task_error: dx,
        task_velocity_error: dx_dot,
        sliding: s,
        theta_dot_r,
        theta_ddot_r,
        delta_o,
        rates,
        jacobian_damped,
        saturated,
        j_hat,
        j_hat_inv: j_inv,
        kinematics: kin,
    }
}
