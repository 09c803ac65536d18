//! The math that issue 20's controllers build on, beside the paper's square position task:
//!
//! - the orientation half of a 6-D (pose) task: the error e_o of the tip frame's unit
//!   quaternion against the desired one, its rate, and the Lyapunov function whose
//!   derivative is e_oᵀ(ω - ω_d);
//! - the angular rows Jω(θ) of the Jacobian and their time derivative, which depend only on
//!   the joint axes and angles (exact from the URDF: no kinematic parameter enters them);
//! - the joint reference of a redundant arm (n > m): θ̇r from a right pseudo-inverse of Ĵ
//!   plus a null-space term, and θ̈r, its exact time derivative, which (17) becomes;
//! - a quadratic secondary objective (joint-limit avoidance or a posture) for that term.
//!
//! Pure functions on fixed-size nalgebra types, no FMI and no heap.
//! docs/pose-and-redundancy.md derives each one next to the paper's (16), (17) and its
//! Lyapunov argument, and says where that argument carries over and where it does not.

use nalgebra::{Cholesky, Matrix3, Quaternion, SMatrix, SVector, UnitQuaternion, Vector3};

use crate::chain::kinematics::offset_regressor_blocks;
use crate::chain::{Chain, ChainData, JointKind};

/// `q` or `-q` (the same rotation), whichever has a non-negative scalar product with `q_d`,
/// so that the error below is that of the shorter of the two rotations from `q_d` to `q`
/// (a quaternion and its negative give errors of opposite signs).
pub fn aligned(q: &UnitQuaternion<f64>, q_d: &UnitQuaternion<f64>) -> Quaternion<f64> {
    let q = *q.quaternion();
    if q.coords.dot(&q_d.coords) < 0.0 {
        -q
    } else {
        q
    }
}

/// The orientation error e_o = vec(q ⊗ q_d⁻¹) = η_d ε - η ε_d + ε_d × ε, with q = (η, ε) the
/// tip frame's orientation (taken in the hemisphere of q_d, [`aligned`]) and q_d = (η_d, ε_d)
/// the desired one, both in the base frame. It is sin(φ/2) times the axis of the rotation
/// q ⊗ q_d⁻¹ (the one from the desired to the actual frame, in the base frame), φ its angle:
/// zero exactly when the frames agree, and the sign convention of the paper's Δx = x - xd.
pub fn orientation_error(q: &UnitQuaternion<f64>, q_d: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = aligned(q, q_d);
    let (eta, eps) = (q.w, q.imag());
    let (eta_d, eps_d) = (q_d.w, q_d.imag());
    eps * eta_d - eps_d * eta + eps_d.cross(&eps)
}

/// The rate of a unit quaternion q = (η, ε) turning at the angular velocity ω (base frame):
/// q̇ = ½ (0, ω) ⊗ q, i.e. η̇ = -½ εᵀω and ε̇ = ½ (η ω + ω × ε).
fn quaternion_rate(q: &Quaternion<f64>, omega: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let eps = q.imag();
    (
        -0.5 * eps.dot(omega),
        (omega * q.w + omega.cross(&eps)) * 0.5,
    )
}

/// d e_o / dt of [`orientation_error`] for the tip turning at ω and the desired frame at
/// ω_d (both in the base frame): the derivative of η_d ε - η ε_d + ε_d × ε with the rates of
/// [`quaternion_rate`]. The pose reference's ẍr needs it, as the position rows need Δẋ.
pub fn orientation_error_rate(
    q: &UnitQuaternion<f64>,
    q_d: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
    omega_d: &Vector3<f64>,
) -> Vector3<f64> {
    let q = aligned(q, q_d);
    let q_d = *q_d.quaternion();
    let (eta, eps) = (q.w, q.imag());
    let (eta_d, eps_d) = (q_d.w, q_d.imag());
    let (eta_dot, eps_dot) = quaternion_rate(&q, omega);
    let (eta_d_dot, eps_d_dot) = quaternion_rate(&q_d, omega_d);
    eps * eta_d_dot + eps_dot * eta_d - eps_d * eta_dot - eps_d_dot * eta
        + eps_d_dot.cross(&eps)
        + eps_d.cross(&eps_dot)
}

/// V_o = (η - η_d)² + |ε - ε_d|² = 2 (1 - |q · q_d|), the orientation term of the pose task's
/// Lyapunov function (Siciliano et al., Robotics, §3.7.3): zero exactly when the frames agree,
/// and dV_o/dt = e_oᵀ (ω - ω_d) with e_o of [`orientation_error`].
pub fn orientation_lyapunov(q: &UnitQuaternion<f64>, q_d: &UnitQuaternion<f64>) -> f64 {
    let d = aligned(q, q_d) - q_d.quaternion();
    d.coords.norm_squared()
}

/// The angular rows Jω(θ) of the tip frame's Jacobian (base frame) at the placements in
/// `data` (filled by `chain::kinematics::forward_kinematics`): column i is joint i's axis
/// for a revolute joint and 0 for a prismatic one. They hold no kinematic parameter, which is
/// why the pose task's Ĵ = [Ĵv(θ; ϕ̂k); Jω(θ)] adapts only its linear rows.
pub fn angular_jacobian<const N: usize>(data: &ChainData<N>) -> SMatrix<f64, 3, N> {
    SMatrix::from_fn(|r, c| data.motion_subspace[c][r])
}

/// dJω/dt along the joint velocity `qd`: column i is ω_{i-1} × z_i, with
/// ω_{i-1} = Σ_{k<i} Jω_k θ̇_k the angular velocity of the body joint i is mounted on
/// (the angular part of Ṡ_i = v_{i-1} × S_i).
pub fn angular_jacobian_time_derivative<const N: usize>(
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
) -> SMatrix<f64, 3, N> {
    let jw = angular_jacobian(data);
    let mut out = SMatrix::<f64, 3, N>::zeros();
    let mut omega_parent = Vector3::zeros();
    for i in 0..N {
        let z = jw.column(i).into_owned();
        out.set_column(i, &omega_parent.cross(&z));
        omega_parent += z * qd[i];
    }
    out
}

/// The kinematic regressor of the tip position's three rows, Yk(θ, ζ) (3 x P) with
/// Yk ϕk = Jv(θ) ζ - Jv0(θ) ζ: the linear rows Ĵv(θ; ϕ̂k) of a pose task adapt through it with
/// (24), as the square task's N rows do through `chain::kinematics::kinematic_regressor`.
pub fn position_kinematic_regressor<const N: usize, const P: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    zeta: &SVector<f64, N>,
) -> SMatrix<f64, 3, P> {
    debug_assert_eq!(P, chain.kinematic_parameters.len());
    let blocks = offset_regressor_blocks(data, zeta);
    let mut y = SMatrix::<f64, 3, P>::zeros();
    for (col, p) in chain.kinematic_parameters.iter().take(P).enumerate() {
        y.set_column(col, &blocks[p.offset - 1].column(p.component));
    }
    y
}

/// The part Jv0(θ) of the tip position's Jacobian (3 x N) that no offset enters (prismatic
/// joints: column j = [j prismatic] z_j + Σ_{prismatic i > j} (ω_j × z_i) θ_i; zero for
/// revolute chains), so that Ĵv = Jv0 + Σ ϕ̂k,i Jv,i is affine in ϕ̂k.
pub fn position_jacobian_constant_part<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
) -> SMatrix<f64, 3, N> {
    let mut j0 = SMatrix::<f64, 3, N>::zeros();
    for j in 0..N {
        let mut col = Vector3::zeros();
        if chain.joints[j].kind == JointKind::Prismatic {
            col += data.motion_subspace[j].fixed_rows::<3>(3);
        }
        let omega_j: Vector3<f64> = data.motion_subspace[j].fixed_rows::<3>(0).into_owned();
        for i in (j + 1)..N {
            if chain.joints[i].kind == JointKind::Prismatic {
                col += omega_j.cross(&data.motion_subspace[i].fixed_rows::<3>(3).into_owned())
                    * data.q[i];
            }
        }
        j0.set_column(j, &col);
    }
    j0
}

/// The orientation of the last body's frame in the base frame (the joint frame of the last
/// joint, as URDF and Pinocchio place it).
pub fn last_body_rotation<const N: usize>(data: &ChainData<N>) -> Matrix3<f64> {
    data.rotation[N - 1]
}

/// The 6-D task reference (7) for a pose: ẋr = [ṗd - α Δp; ω_d - α_o e_o] and
/// ẍr = [p̈d - α Δṗ; ω̇_d - α_o ė_o], with Δp = p - pd, Δṗ = ṗ - ṗd, e_o and ė_o of
/// [`orientation_error`] and [`orientation_error_rate`]. `position` and `orientation` are the
/// measured and desired (value, rate, acceleration) of each half.
pub struct PoseReferenceInput<'a> {
    pub alpha: f64,
    pub alpha_orientation: f64,
    pub p: &'a Vector3<f64>,
    pub p_dot: &'a Vector3<f64>,
    pub p_d: &'a Vector3<f64>,
    pub p_d_dot: &'a Vector3<f64>,
    pub p_d_ddot: &'a Vector3<f64>,
    pub q: &'a UnitQuaternion<f64>,
    pub omega: &'a Vector3<f64>,
    pub q_d: &'a UnitQuaternion<f64>,
    pub omega_d: &'a Vector3<f64>,
    pub omega_d_dot: &'a Vector3<f64>,
}

/// (ẋr, ẍr) of [`PoseReferenceInput`], position rows first.
pub fn pose_reference(r: &PoseReferenceInput) -> (SVector<f64, 6>, SVector<f64, 6>) {
    let e_o = orientation_error(r.q, r.q_d);
    let e_o_dot = orientation_error_rate(r.q, r.q_d, r.omega, r.omega_d);
    let v_lin = r.p_d_dot - (r.p - r.p_d) * r.alpha;
    let v_ang = r.omega_d - e_o * r.alpha_orientation;
    let a_lin = r.p_d_ddot - (r.p_dot - r.p_d_dot) * r.alpha;
    let a_ang = r.omega_d_dot - e_o_dot * r.alpha_orientation;
    let stack = |a: &Vector3<f64>, b: &Vector3<f64>| {
        SVector::<f64, 6>::from_fn(|i, _| if i < 3 { a[i] } else { b[i - 3] })
    };
    (stack(&v_lin, &v_ang), stack(&a_lin, &a_ang))
}

/// The right pseudo-inverse Ĵ⁺ = Ĵᵀ (Ĵ Ĵᵀ + λ² I)⁻¹ of an m x n Ĵ (m ≤ n), damped by
/// `damping_sq` = λ² (0: the exact Moore-Penrose inverse of a full-row-rank Ĵ, for which
/// Ĵ Ĵ⁺ = I). `None` where Ĵ Ĵᵀ + λ² I is not positive definite (rank-deficient Ĵ, λ = 0).
pub fn right_pseudo_inverse<const M: usize, const N: usize>(
    j: &SMatrix<f64, M, N>,
    damping_sq: f64,
) -> Option<SMatrix<f64, N, M>> {
    let a = j * j.transpose() + SMatrix::<f64, M, M>::identity() * damping_sq;
    let inverse = Cholesky::new(a)?.inverse();
    Some(j.transpose() * inverse)
}

/// The joint reference of a redundant arm (n > m), which replaces (16) and (17):
///
///   θ̇r = Ĵ⁺ ẋr + (I - Ĵ⁺Ĵ) ξ,
///   θ̈r = Ĵ⁺ (ẍr - (dĴ/dt) θ̇r) + (I - Ĵ⁺Ĵ) (ξ̇ + (dĴ/dt)ᵀ Ĵ⁺ᵀ Ĵ⁺ (ẋr - Ĵ ξ)),
///
/// θ̈r the exact time derivative of θ̇r for a full-row-rank Ĵ and λ = 0 (the second term is
/// the null-space part of d/dt [Ĵ⁺ ẋr + (I - Ĵ⁺Ĵ) ξ]; the range part follows from
/// Ĵ θ̇r = ẋr, as (17) does). ξ and ξ̇ are the secondary objective's joint velocity and its
/// rate, `j_hat_dot` the total derivative dĴ/dt of (17). With m = n and λ = 0 the projector
/// vanishes and this is (16), (17). `None` where [`right_pseudo_inverse`] is.
#[allow(clippy::too_many_arguments)]
pub fn redundant_reference<const M: usize, const N: usize>(
    j_hat: &SMatrix<f64, M, N>,
    j_hat_dot: &SMatrix<f64, M, N>,
    x_r_dot: &SVector<f64, M>,
    x_r_ddot: &SVector<f64, M>,
    xi: &SVector<f64, N>,
    xi_dot: &SVector<f64, N>,
    damping_sq: f64,
) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
    let pinv = right_pseudo_inverse(j_hat, damping_sq)?;
    let null = SMatrix::<f64, N, N>::identity() - pinv * j_hat;
    let theta_r_dot = pinv * x_r_dot + null * xi;
    let null_rate =
        xi_dot + j_hat_dot.transpose() * (pinv.transpose() * (pinv * (x_r_dot - j_hat * xi)));
    let theta_r_ddot = pinv * (x_r_ddot - j_hat_dot * theta_r_dot) + null * null_rate;
    Some((theta_r_dot, theta_r_ddot))
}

/// A quadratic secondary objective w(θ) = ½ Σ wᵢ (θᵢ - cᵢ)² for the null-space term:
/// ξ = -k₀ ∇w = -k₀ W (θ - c) and ξ̇ = -k₀ W θ̇ (W = diag(wᵢ) constant). The joint-limit
/// objective of [`joint_limit_objective`] and a posture (c the posture, wᵢ = 1) are both of
/// this form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadraticObjective<const N: usize> {
    pub weights: SVector<f64, N>,
    pub centre: SVector<f64, N>,
}

impl<const N: usize> QuadraticObjective<N> {
    /// w(θ).
    pub fn value(&self, theta: &SVector<f64, N>) -> f64 {
        0.5 * (theta - self.centre)
            .component_mul(&(theta - self.centre))
            .dot(&self.weights)
    }

    /// (ξ, ξ̇) = (-k₀ ∇w(θ), -k₀ ∇²w θ̇) for the gain k₀ = `gain` ≥ 0.
    pub fn null_space_velocity(
        &self,
        gain: f64,
        theta: &SVector<f64, N>,
        theta_dot: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        (
            -(theta - self.centre).component_mul(&self.weights) * gain,
            -theta_dot.component_mul(&self.weights) * gain,
        )
    }
}

/// Liégeois's joint-limit objective (IEEE SMC 1977) w(θ) = (1/2n) Σ ((θᵢ - θ̄ᵢ)/(θmax,ᵢ - θmin,ᵢ))²,
/// θ̄ the middle of each joint's range: its gradient pushes every joint towards the middle of
/// its range, relative to the range's width. `None` if a range is empty or not finite.
pub fn joint_limit_objective<const N: usize>(
    lower: &SVector<f64, N>,
    upper: &SVector<f64, N>,
) -> Option<QuadraticObjective<N>> {
    let mut weights = SVector::zeros();
    for i in 0..N {
        let width = upper[i] - lower[i];
        if !(width.is_finite() && width > 0.0) {
            return None;
        }
        weights[i] = 1.0 / (N as f64 * width * width);
    }
    Some(QuadraticObjective {
        weights,
        centre: (lower + upper) * 0.5,
    })
}

#[cfg(test)]
#[path = "pose_tests.rs"]
mod tests;
