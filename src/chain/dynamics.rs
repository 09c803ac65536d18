//! Joint-space dynamics M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) = τ of a [`Chain`], and the Slotine-Li
//! regressor Yd(θ, θ̇, θ̇r, θ̈r) ϕd = M θ̈r + C θ̇r + g.
//!
//! Every function but [`rnea`] reads the placements that
//! [`forward_kinematics`](super::kinematics::forward_kinematics) left in [`ChainData`]; the
//! world-frame (root-frame) motion subspaces S_i and body inertias I_b are those of
//! Featherstone's spatial algebra. C is the Christoffel matrix,
//! C_ij = Σ_k Γ_ijk θ̇_k, Γ_ijk = ½ (∂_k M_ij + ∂_j M_ik - ∂_i M_jk), for which Ṁ - 2C is
//! skew-symmetric (the paper's Property 2; the convention of Pinocchio's
//! `computeCoriolisMatrix`). The derivatives of M are analytic: with m = max(i, j, k),
//! ∂_k M_ij = -[k > i] (S_k × S_i)ᵀ Ic_m S_j - [k > j] S_iᵀ Ic_m (S_k × S_j), Ic_m the
//! composite inertia of bodies m..N-1 (moving joint k moves S_i for i > k and I_b for b ≥ k).

#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

use super::spatial::{
    ang, axis_angle, cross_force, cross_motion, force_to_parent, join, lin, motion_to_child,
};
use super::{BodyInertia, Chain, ChainData, InertialParameters, JointKind};

/// The matrix of [`motion_to_child`] for a body with rotation `r` and origin `p`.
fn child_from_parent(r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix6<f64> {
    let rt = r.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
    x.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(-rt * p.cross_matrix()));
    x
}

/// A body's inertia seen from the root frame, body frame at rotation `r` and origin `p`:
/// m, h^w = R h + m p and, about the root origin (from Ī = -Σ m_k [r_k]×² with
/// r_k^w = p + R r_k and [a]×[b]× = b aᵀ - (a·b) 1),
/// Ī^w = R Ī Rᵀ + m (|p|² 1 - p pᵀ) + 2 (p·Rh) 1 - (p (Rh)ᵀ + Rh pᵀ):
/// the same as Xᵀ I X with X the root-to-body motion transform, in some 60 products
/// instead of two 6 x 6 matrix products (issue 17, item 4).
#[inline]
fn world_inertia(body: &BodyInertia, r: &Matrix3<f64>, p: &Vector3<f64>) -> BodyInertia {
    let rh = r * body.first_moment;
    let m = body.mass;
    let rotated = r * body.inertia_origin * r.transpose();
    let diagonal = m * p.norm_squared() + 2.0 * p.dot(&rh);
    let mut inertia = rotated - m * p * p.transpose() - (p * rh.transpose() + rh * p.transpose());
    for k in 0..3 {
        inertia[(k, k)] += diagonal;
    }
    BodyInertia {
        mass: m,
        first_moment: rh + m * p,
        inertia_origin: inertia,
    }
}

/// The spatial inertia of `body` times the motion vector `u` (= `body.spatial() * u`):
/// [Ī ω + h × v; m v - h × ω].
#[inline]
pub(crate) fn inertia_times(body: &BodyInertia, u: &Vector6<f64>) -> Vector6<f64> {
    let (w, v) = (ang(u), lin(u));
    let h = &body.first_moment;
    join(
        &(body.inertia_origin * w + h.cross(&v)),
        &(body.mass * v - h.cross(&w)),
    )
}

/// Body inertias in the root frame (I_b^w = Xᵀ I_b X with X the root-to-body motion
/// transform), at the placements in `data`.
fn world_inertias<const N: usize>(chain: &Chain<N>, data: &ChainData<N>) -> [BodyInertia; N] {
    std::array::from_fn(|b| world_inertia(&chain.bodies[b], &data.rotation[b], &data.position[b]))
}

/// Composite inertias Ic_i = Σ_{b ≥ i} I_b^w from the root-frame body inertias.
fn composite_from_world<const N: usize>(world: &[BodyInertia; N]) -> [BodyInertia; N] {
    let mut ic = *world;
    for i in (0..N.saturating_sub(1)).rev() {
        let next = ic[i + 1];
        ic[i] = ic[i].merged(&next);
    }
    ic
}

/// Composite inertias Ic_i = Σ_{b ≥ i} I_b^w in the root frame.
fn composite_inertias<const N: usize>(chain: &Chain<N>, data: &ChainData<N>) -> [BodyInertia; N] {
    composite_from_world(&world_inertias(chain, data))
}

/// M from composite inertias: M_ij = S_iᵀ Ic_j S_j for i ≤ j (Ic_max(i,j)), one inertia
/// product per column.
fn crba_from_composite<const N: usize>(
    ic: &[BodyInertia; N],
    s: &[Vector6<f64>; N],
) -> SMatrix<f64, N, N> {
    let mut m = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let f = inertia_times(&ic[j], &s[j]);
        for i in 0..=j {
            let v = s[i].dot(&f);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// The joint-space inertia matrix M(θ) by the composite-rigid-body algorithm:
/// M_ij = S_iᵀ Ic_max(i,j) S_j.
pub fn crba<const N: usize>(chain: &Chain<N>, data: &ChainData<N>) -> SMatrix<f64, N, N> {
    crba_from_composite(&composite_inertias(chain, data), &data.motion_subspace)
}

/// Inverse dynamics M θ̈ + C θ̇ + g by Newton-Euler in the root frame, at the placements in
/// `data` and with the root-frame body inertias `world` (Featherstone §5.3 in one frame):
/// V_i = V_{i-1} + S_i θ̇_i, A_i = A_{i-1} + S_i θ̈_i + V_i × S_i θ̇_i (Ṡ_i = V_i × S_i),
/// A_0 = [0; -gravity], f_i = I_i^w A_i + V_i ×* I_i^w V_i, τ_i = S_iᵀ Σ_{b ≥ i} f_b. No
/// trigonometry: it reuses the placements of the forward kinematics.
fn rnea_placed<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    world: &[BodyInertia; N],
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
) -> SVector<f64, N> {
    let s = &data.motion_subspace;
    let mut force = [Vector6::zeros(); N];
    let mut v = Vector6::zeros();
    let mut a = join(&Vector3::zeros(), &(-chain.gravity));
    for i in 0..N {
        let vj = s[i] * qd[i];
        v += vj;
        a += s[i] * qdd[i] + cross_motion(&v, &vj);
        force[i] = inertia_times(&world[i], &a) + cross_force(&v, &inertia_times(&world[i], &v));
    }
    let mut tau = SVector::<f64, N>::zeros();
    let mut f = Vector6::zeros();
    for i in (0..N).rev() {
        f += force[i];
        tau[i] = s[i].dot(&f);
    }
    tau
}

/// The Christoffel Coriolis matrix C(θ, θ̇) (see the module documentation).
pub fn coriolis_matrix<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let ic = composite_inertias(chain, data);
    let s = &data.motion_subspace;
    // cross[k][i] = S_k × S_i.
    let cross: [[Vector6<f64>; N]; N] =
        std::array::from_fn(|k| std::array::from_fn(|i| cross_motion(&s[k], &s[i])));
    // dm(k, i, j) = ∂_k M_ij.
    let dm = |k: usize, i: usize, j: usize| -> f64 {
        let m = &ic[i.max(j).max(k)];
        let mut d = 0.0;
        if k > i {
            d -= cross[k][i].dot(&inertia_times(m, &s[j]));
        }
        if k > j {
            d -= s[i].dot(&inertia_times(m, &cross[k][j]));
        }
        d
    };
    let mut c = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        for j in 0..N {
            let mut cij = 0.0;
            for k in 0..N {
                cij += 0.5 * (dm(k, i, j) + dm(j, i, k) - dm(i, j, k)) * qd[k];
            }
            c[(i, j)] = cij;
        }
    }
    c
}

/// The generalized gravity g(θ) = Σ_{b ≥ i} S_iᵀ I_b^w [0; -gravity].
pub fn generalized_gravity<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
) -> SVector<f64, N> {
    let ic = composite_inertias(chain, data);
    let a0 = join(&Vector3::zeros(), &(-chain.gravity));
    SVector::from_fn(|i, _| data.motion_subspace[i].dot(&inertia_times(&ic[i], &a0)))
}

/// Inverse dynamics τ = M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) by the recursive Newton-Euler algorithm
/// in body frames (Featherstone, Table 5.1), gravity as a base acceleration; independent of
/// [`ChainData`]. Friction is not included (see [`forward_dynamics`]).
pub fn rnea<const N: usize>(
    chain: &Chain<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qdd: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut rot = [Matrix3::identity(); N];
    let mut trans = [Vector3::zeros(); N];
    let mut subspace = [Vector6::zeros(); N];
    let mut force = [Vector6::zeros(); N];
    let mut v = Vector6::zeros();
    let mut a = join(&Vector3::zeros(), &(-chain.gravity));
    for i in 0..N {
        let j = &chain.joints[i];
        let (r, p, s) = match j.kind {
            JointKind::Revolute => (
                j.origin_rotation * axis_angle(&j.axis, q[i]),
                j.origin_translation,
                join(&j.axis, &Vector3::zeros()),
            ),
            JointKind::Prismatic => (
                j.origin_rotation,
                j.origin_translation + j.origin_rotation * j.axis * q[i],
                join(&Vector3::zeros(), &j.axis),
            ),
        };
        let vj = s * qd[i];
        v = motion_to_child(&r, &p, &v) + vj;
        a = motion_to_child(&r, &p, &a) + s * qdd[i] + cross_motion(&v, &vj);
        let inertia = chain.bodies[i].spatial();
        force[i] = inertia * a + cross_force(&v, &(inertia * v));
        rot[i] = r;
        trans[i] = p;
        subspace[i] = s;
    }
    let mut tau = SVector::<f64, N>::zeros();
    for i in (0..N).rev() {
        tau[i] = subspace[i].dot(&force[i]);
        if i > 0 {
            let f = force_to_parent(&rot[i], &trans[i], &force[i]);
            force[i - 1] += f;
        }
    }
    tau
}

/// Forward dynamics θ̈ = M⁻¹ (τ - C θ̇ - g - D θ̇) with D = diag(damping) the joints' viscous
/// friction, M by the composite-rigid-body algorithm ([`crba`]) and the bias C θ̇ + g by
/// Newton-Euler at θ̈ = 0, both in the root frame from the same body inertias and the
/// placements in `data` (the same bias as [`rnea`], which a test checks), solved by
/// Cholesky. `None` where M is not positive definite or the result is not finite.
pub fn forward_dynamics<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
    tau: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let world = world_inertias(chain, data);
    let m = crba_from_composite(&composite_from_world(&world), &data.motion_subspace);
    let bias = rnea_placed(chain, data, &world, qd, &SVector::zeros());
    let friction = chain.damping().component_mul(qd);
    let qdd = m.cholesky()?.solve(&(tau - bias - friction));
    qdd.iter().all(|x| x.is_finite()).then_some(qdd)
}

/// The coefficients K(u, w) with uᵀ I(φ) w = K(u, w) · φ for the spatial inertia I(φ) of
/// the 10 parameters φ ([`InertialParameters`] order), u, w motion vectors in the body frame.
#[inline]
pub fn bilinear_coefficients(u: &Vector6<f64>, w: &Vector6<f64>) -> InertialParameters {
    let (a, vu) = (ang(u), lin(u));
    let (b, vw) = (ang(w), lin(w));
    let h = vw.cross(&a) + vu.cross(&b);
    [
        vu.dot(&vw),
        h.x,
        h.y,
        h.z,
        a.x * b.x,
        a.x * b.y + a.y * b.x,
        a.y * b.y,
        a.x * b.z + a.z * b.x,
        a.y * b.z + a.z * b.y,
        a.z * b.z,
    ]
}

/// The Slotine-Li dynamic regressor in blocks, one N x 10 block per body:
/// Σ_b Yd_b ϕd_b = M(θ) θ̈r + C(θ, θ̇) θ̇r + g(θ), ϕd_b = the body's [`InertialParameters`].
///
/// Column by column it is the same expression with the body's inertia replaced by a unit
/// parameter; every term is a bilinear form uᵀ I_b w of world-frame motion vectors, mapped to
/// body b's frame and turned into coefficients by [`bilinear_coefficients`]. With (all sums
/// over indices ≤ b) V = Σ S_k θ̇_k, Vr = Σ S_j θ̇r_j, V_{>i}, V_{<i} the partial sums,
/// P = Σ_j (V_{>j} × S_j) θ̇r_j and Q = Σ_k (Vr_{>k} × S_k) θ̇_k, row i ≤ b of block b is
/// K(S_i, Σ S_j θ̈r_j) + K(S_i, [0; -gravity]) + ½ [-K(V_{>i} × S_i, Vr) - K(S_i, P) -
/// K(Vr_{>i} × S_i, V) - K(S_i, Q) + K(S_i × Vr_{<i}, V) + K(Vr, S_i × V_{<i})],
/// the Christoffel sum Σ_jk Γ_ijk θ̇_k θ̇r_j written out with the ∂M of the module docs.
pub fn dynamic_regressor<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
    qd_r: &SVector<f64, N>,
    qdd_r: &SVector<f64, N>,
) -> [SMatrix<f64, N, 10>; N] {
    let mut blocks = [SMatrix::<f64, N, 10>::zeros(); N];
    let a0_world = join(&Vector3::zeros(), &(-chain.gravity));
    for b in 0..N {
        let x = child_from_parent(&data.rotation[b], &data.position[b]);
        let s: [Vector6<f64>; N] = std::array::from_fn(|j| x * data.motion_subspace[j]);
        let a0 = x * a0_world;
        let sum = |w: &SVector<f64, N>, from: usize, to: usize| -> Vector6<f64> {
            (from..to).fold(Vector6::zeros(), |acc, k| acc + s[k] * w[k])
        };
        let n = b + 1;
        let v = sum(qd, 0, n);
        let vr = sum(qd_r, 0, n);
        let acc = sum(qdd_r, 0, n);
        let mut p = Vector6::zeros();
        let mut q = Vector6::zeros();
        for j in 0..n {
            p += cross_motion(&sum(qd, j + 1, n), &s[j]) * qd_r[j];
            q += cross_motion(&sum(qd_r, j + 1, n), &s[j]) * qd[j];
        }
        for i in 0..n {
            let si = &s[i];
            let terms: [(f64, Vector6<f64>, Vector6<f64>); 8] = [
                (1.0, *si, acc),
                (1.0, *si, a0),
                (-0.5, cross_motion(&sum(qd, i + 1, n), si), vr),
                (-0.5, *si, p),
                (-0.5, cross_motion(&sum(qd_r, i + 1, n), si), v),
                (-0.5, *si, q),
                (0.5, cross_motion(si, &sum(qd_r, 0, i)), v),
                (0.5, vr, cross_motion(si, &sum(qd, 0, i))),
            ];
            for (scale, u, w) in terms {
                let k = bilinear_coefficients(&u, &w);
                for c in 0..10 {
                    blocks[b][(i, c)] += scale * k[c];
                }
            }
        }
    }
    blocks
}

/// The two products of the Slotine-Li regressor that the adaptive law needs, Yd ϕd (the
/// feedforward of (22)) and Ydᵀ s (the adaptation (25)), without forming the N x 10N
/// matrix Yd (issue 17, item 4): O(N) spatial operations instead of the O(N²) bilinear
/// forms of the blocks. Columns of the second are the bodies (10 x N, [`InertialParameters`]
/// order); `data` holds the placements at θ.
///
/// With V_b, Vr_b, A_b the sums of S_k θ̇_k, S_k θ̇r_k, S_k θ̈r_k over k ≤ b, P_b and Q_b the
/// recursions P_b = P_{b-1} + S_b θ̇_b × Vr_{b-1}, Q_b = Q_{b-1} + S_b θ̇r_b × V_{b-1} and
/// W_b = A_b + [0; -gravity] - ½ (P_b + Q_b), row i ≤ b of block b is
/// K(S_i, W_b) - ½ K(Vr_b × S_i, V_b) - ½ K(V_b × S_i, Vr_b) (`dynamic_regressor_fast` in
/// law.rs; K the [`bilinear_coefficients`], uᵀ I w = K(u, w) · φ, vectors in body b's
/// frame). Both products follow from bilinearity:
/// - (Yd ϕd)_i = Σ_{b ≥ i} S_iᵀ F_b with F_b = I_b W_b + ½ Vr_b ×* (I_b V_b) +
///   ½ V_b ×* (I_b Vr_b) (I_b the spatial inertia of ϕd_b; (v × m)ᵀ f = -mᵀ (v ×* f)), a
///   Newton-Euler-like backward sum;
/// - (Ydᵀ s)_b = K(U_b, W_b) - ½ K(Vr_b × U_b, V_b) - ½ K(V_b × U_b, Vr_b) with
///   U_b = Σ_{i ≤ b} s_i S_i.
#[allow(clippy::too_many_arguments)]
pub fn regressor_products<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
    qd_r: &SVector<f64, N>,
    qdd_r: &SVector<f64, N>,
    phi_d: &SMatrix<f64, 10, N>,
    s: &SVector<f64, N>,
) -> (SVector<f64, N>, SMatrix<f64, 10, N>) {
    let sub = &data.motion_subspace;
    let a0 = join(&Vector3::zeros(), &(-chain.gravity));
    let mut yd_t_s = SMatrix::<f64, 10, N>::zeros();
    let mut force = [Vector6::zeros(); N];
    let (mut v, mut vr, mut acc) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
    let (mut p, mut q, mut u) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
    for b in 0..N {
        p += cross_motion(&(sub[b] * qd[b]), &vr);
        q += cross_motion(&(sub[b] * qd_r[b]), &v);
        v += sub[b] * qd[b];
        vr += sub[b] * qd_r[b];
        acc += sub[b] * qdd_r[b];
        u += sub[b] * s[b];
        let (r, o) = (&data.rotation[b], &data.position[b]);
        let vb = motion_to_child(r, o, &v);
        let vrb = motion_to_child(r, o, &vr);
        let wb = motion_to_child(r, o, &(acc + a0 - 0.5 * (p + q)));
        let ub = motion_to_child(r, o, &u);
        let k1 = bilinear_coefficients(&ub, &wb);
        let k2 = bilinear_coefficients(&cross_motion(&vrb, &ub), &vb);
        let k3 = bilinear_coefficients(&cross_motion(&vb, &ub), &vrb);
        for c in 0..10 {
            yd_t_s[(c, b)] = k1[c] - 0.5 * (k2[c] + k3[c]);
        }
        let body = BodyInertia::from_parameters(&std::array::from_fn(|c| phi_d[(c, b)]));
        let f = inertia_times(&body, &wb)
            + 0.5
                * (cross_force(&vrb, &inertia_times(&body, &vb))
                    + cross_force(&vb, &inertia_times(&body, &vrb)));
        force[b] = force_to_parent(r, o, &f);
    }
    let mut yd_phi_d = SVector::<f64, N>::zeros();
    let mut f = Vector6::zeros();
    for i in (0..N).rev() {
        f += force[i];
        yd_phi_d[i] = sub[i].dot(&f);
    }
    (yd_phi_d, yd_t_s)
}

/// Σ_b Yd_b ϕd_b for regressor blocks and per-body parameters.
pub fn regressor_times_parameters<const N: usize>(
    blocks: &[SMatrix<f64, N, 10>; N],
    phi_d: &[InertialParameters; N],
) -> SVector<f64, N> {
    let mut out = SVector::<f64, N>::zeros();
    for (y, p) in blocks.iter().zip(phi_d) {
        out += y * SVector::<f64, 10>::from_row_slice(p);
    }
    out
}

/// The spatial inertia of a body's parameters (re-exported for tests and tools).
pub fn spatial_inertia(p: &InertialParameters) -> Matrix6<f64> {
    BodyInertia::from_parameters(p).spatial()
}
