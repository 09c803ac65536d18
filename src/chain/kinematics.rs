//! Forward kinematics, Jacobian, its time derivative and the kinematic regressor.
//!
//! With d_0 the first joint's origin (constant), d_i (1 ≤ i < N) the origin of joint i in
//! body i-1's frame and d_N the tip offset in body N-1's frame, and W_i(θ) the rotation of
//! body i in the root frame, the tip position is
//!
//!   p(θ) = d_0 + Σ_{prismatic i} z_i θ_i + Σ_{k=1..N} W_{k-1}(θ) d_k,
//!
//! linear in the offsets d_k (z_i = W_i a_i is joint i's axis in the root frame). Hence
//! J(θ) ζ = J0(θ) ζ + Σ_k ω_{k-1}(ζ) × W_{k-1} d_k with ω_{k-1}(ζ) = Σ_{j<k} (revolute) z_j ζ_j,
//! which is the kinematic regressor form Yk(θ, ζ) ϕk = J(θ) ζ - J0(θ) ζ of the paper's
//! Property 4 (J0 = 0 for an all-revolute chain).

#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use super::spatial::{ang, axis_angle, cross_motion, join, lin};
use super::{Chain, ChainData, JointKind};

/// Places every body for configuration `q` and returns the tip position in the root frame
/// (all three components).
pub fn forward_kinematics<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    q: &SVector<f64, N>,
) -> Vector3<f64> {
    let mut w_prev = Matrix3::identity();
    let mut o_prev = Vector3::zeros();
    for i in 0..N {
        let j = &chain.joints[i];
        let (w, o) = match j.kind {
            JointKind::Revolute => (
                rotated_about_axis(&joint_frame(&w_prev, &j.origin_rotation), &j.axis, q[i]),
                o_prev + w_prev * j.origin_translation,
            ),
            JointKind::Prismatic => (
                w_prev * j.origin_rotation,
                o_prev + w_prev * (j.origin_translation + j.origin_rotation * j.axis * q[i]),
            ),
        };
        let z = w * j.axis;
        data.motion_subspace[i] = match j.kind {
            JointKind::Revolute => join(&z, &o.cross(&z)),
            JointKind::Prismatic => join(&Vector3::zeros(), &z),
        };
        data.rotation[i] = w;
        data.position[i] = o;
        w_prev = w;
        o_prev = o;
    }
    data.q = *q;
    data.tip = o_prev + w_prev * chain.tip_offset;
    data.tip
}

/// W_{i-1} O_i, the joint frame's rotation at θ_i = 0: W_{i-1} itself where the URDF
/// gives the joint no rotation (the common case; 9 comparisons instead of 27 products).
#[inline]
fn joint_frame(w_prev: &Matrix3<f64>, origin_rotation: &Matrix3<f64>) -> Matrix3<f64> {
    if *origin_rotation == Matrix3::identity() {
        *w_prev
    } else {
        w_prev * origin_rotation
    }
}

/// A R(axis, angle): the frame `a` turned by `angle` about the unit `axis` of that frame.
/// For a coordinate axis (most URDF joints) only two columns of `a` mix (12 products
/// instead of the Rodrigues matrix and a 3 x 3 product).
#[inline]
fn rotated_about_axis(a: &Matrix3<f64>, axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = crate::math::sin_cos(angle);
    let (c0, c1, c2) = (a.column(0), a.column(1), a.column(2));
    if *axis == Vector3::z() {
        Matrix3::from_columns(&[c * c0 + s * c1, c * c1 - s * c0, c2.into()])
    } else if *axis == Vector3::x() {
        Matrix3::from_columns(&[c0.into(), c * c1 + s * c2, c * c2 - s * c1])
    } else if *axis == Vector3::y() {
        Matrix3::from_columns(&[c * c0 - s * c2, c1.into(), c * c2 + s * c0])
    } else {
        a * axis_angle(axis, angle)
    }
}

/// The task coordinates x (the first m = N components of the tip position).
pub fn task_position<const N: usize>(data: &ChainData<N>) -> SVector<f64, N> {
    SVector::from_fn(|r, _| data.tip[r])
}

/// The 3 x N Jacobian of the tip position (the linear part of Pinocchio's frame Jacobian in
/// LOCAL_WORLD_ALIGNED): column i = v_i + ω_i × p.
pub fn tip_jacobian<const N: usize>(data: &ChainData<N>) -> SMatrix<f64, 3, N> {
    SMatrix::from_fn(|r, c| point_velocity(&data.motion_subspace[c], &data.tip)[r])
}

/// The task Jacobian J(θ) = ∂x/∂θ (N x N, the first N rows of [`tip_jacobian`]).
pub fn jacobian<const N: usize>(data: &ChainData<N>) -> SMatrix<f64, N, N> {
    let j = tip_jacobian(data);
    SMatrix::from_fn(|r, c| j[(r, c)])
}

/// dJ/dt along the joint velocity `qd` (3 x N, tip position), at the placements in `data`:
/// Ṡ_i = (Σ_{k<i} S_k θ̇_k) × S_i and d/dt (v_i + ω_i × p) = v̇_i + ω̇_i × p + ω_i × ṗ.
pub fn tip_jacobian_time_derivative<const N: usize>(
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
) -> SMatrix<f64, 3, N> {
    let p_dot = tip_jacobian(data) * qd;
    let mut out = SMatrix::<f64, 3, N>::zeros();
    let mut v_parent = Vector6::zeros();
    for i in 0..N {
        let s = &data.motion_subspace[i];
        let s_dot = cross_motion(&v_parent, s);
        let col = point_velocity(&s_dot, &data.tip) + ang(s).cross(&p_dot);
        out.set_column(i, &col);
        v_parent += s * qd[i];
    }
    out
}

/// dJ/dt of the task coordinates (the first N rows of [`tip_jacobian_time_derivative`]).
pub fn jacobian_time_derivative<const N: usize>(
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let j = tip_jacobian_time_derivative(data, qd);
    SMatrix::from_fn(|r, c| j[(r, c)])
}

/// The full kinematic regressor of the tip position in blocks: block k-1 (k = 1..N) is the
/// 3 x 3 matrix [ω_{k-1}(ζ)×] W_{k-1} with J(θ) ζ = J0(θ) ζ + Σ_k block_{k-1} d_k.
pub fn offset_regressor_blocks<const N: usize>(
    data: &ChainData<N>,
    zeta: &SVector<f64, N>,
) -> [Matrix3<f64>; N] {
    let mut out = [Matrix3::zeros(); N];
    let mut omega = Vector3::zeros();
    for k in 0..N {
        omega += ang(&data.motion_subspace[k]) * zeta[k];
        out[k] = omega.cross_matrix() * data.rotation[k];
    }
    out
}

/// The kinematic regressor Yk(θ, ζ) (N x P) with Yk ϕk = J(θ) ζ - J0(θ) ζ, its columns in
/// the order of [`Chain::kinematic_parameters`]; `P` must be their number (checked by a
/// debug assertion; extra columns stay zero).
pub fn kinematic_regressor<const N: usize, const P: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    zeta: &SVector<f64, N>,
) -> SMatrix<f64, N, P> {
    debug_assert_eq!(P, chain.kinematic_parameters.len());
    let blocks = offset_regressor_blocks(data, zeta);
    let mut y = SMatrix::<f64, N, P>::zeros();
    for (col, p) in chain.kinematic_parameters.iter().take(P).enumerate() {
        for r in 0..N {
            y[(r, col)] = blocks[p.offset - 1][(r, p.component)];
        }
    }
    y
}

/// The part J0(θ) of the Jacobian that does not depend on the offsets (prismatic joints:
/// column j = [j prismatic] z_j + Σ_{prismatic i > j} (ω_j × z_i) θ_i; zero for revolute
/// chains), so that Ĵ = J0 + Σ ϕ̂k,i Ji is affine in ϕ̂k.
pub fn jacobian_constant_part<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
) -> SMatrix<f64, N, N> {
    let mut j0 = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut col = Vector3::zeros();
        if chain.joints[j].kind == JointKind::Prismatic {
            col += lin(&data.motion_subspace[j]);
        }
        let omega_j = ang(&data.motion_subspace[j]);
        for i in (j + 1)..N {
            if chain.joints[i].kind == JointKind::Prismatic {
                col += omega_j.cross(&lin(&data.motion_subspace[i])) * data.q[i];
            }
        }
        for r in 0..N {
            j0[(r, j)] = col[r];
        }
    }
    j0
}

/// The Jacobian of the model with kinematic parameters `phi_k` (the estimate Ĵ of the
/// paper): Ĵ = J0 + [Yk(θ, e_1) ϕk, ..., Yk(θ, e_N) ϕk].
pub fn jacobian_from_parameters<const N: usize, const P: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    phi_k: &SVector<f64, P>,
) -> SMatrix<f64, N, N> {
    let mut j = jacobian_constant_part(chain, data);
    for c in 0..N {
        let e = SVector::<f64, N>::from_fn(|r, _| if r == c { 1.0 } else { 0.0 });
        let col = kinematic_regressor::<N, P>(chain, data, &e) * phi_k;
        for r in 0..N {
            j[(r, c)] += col[r];
        }
    }
    j
}

/// Velocity of the point `p` (root frame) of a body moving with spatial velocity `s`.
#[inline]
fn point_velocity(s: &Vector6<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    lin(s) + ang(s).cross(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shortcuts for coordinate axes against the Rodrigues matrix, and the general
    /// axis path, on a frame that is not the identity.
    #[test]
    fn rotation_about_an_axis_is_the_rodrigues_matrix() {
        let a = axis_angle(&Vector3::new(0.3, -0.5, 0.8).normalize(), 0.7);
        for axis in [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            -Vector3::y(),
            Vector3::new(1.0, 2.0, -2.0) / 3.0,
        ] {
            for angle in [-2.5, -0.3, 0.0, 1.1, 3.0] {
                let want = a * axis_angle(&axis, angle);
                let got = rotated_about_axis(&a, &axis, angle);
                assert!(
                    (got - want).amax() <= 1e-15,
                    "axis {axis:?}, angle {angle}: {got} vs {want}"
                );
            }
        }
        let o = axis_angle(&Vector3::x(), 0.4);
        assert_eq!(joint_frame(&a, &Matrix3::identity()), a);
        assert!((joint_frame(&a, &o) - a * o).amax() <= 1e-15);
    }
}
