//! Model of the 2-DOF planar arm of Zhou et al. (Complexity 2020), Sec. 2 and Sec. 4.1.
//!
//! * Dynamics (1) in the horizontal plane (G = 0), linear in the 4 dynamic parameters
//!   ϕd = [a1, a2, a3, a4] (Property 3, eq. (4)):
//!   M11 = a1 + 2 a3 c2 + 2 a4 s2, M12 = M21 = a2 + a3 c2 + a4 s2, M22 = a2,
//!   h = a3 s2 - a4 c2, C = [[-h θ̇2, -h (θ̇1 + θ̇2)], [h θ̇1, 0]].
//! * Kinematics (2), (3), linear in the 3 kinematic parameters
//!   ϕk = [l1, l2 + lo cos θo, lo sin θo] (Property 4, eqs. (5), (40)):
//!   x = ϕk1 [c1, s1] + ϕk2 [c12, s12] + ϕk3 [-s12, c12].
//!
//! Abbreviations: c1 = cos θ1, s1 = sin θ1, c2 = cos θ2, s2 = sin θ2,
//! c12 = cos(θ1 + θ2), s12 = sin(θ1 + θ2).
//!
//! Every function takes the parameter vector explicitly, so the same code serves the
//! true plant (true ϕk, ϕd) and the controller (estimates ϕ̂k, ϕ̂d).

use crate::math;
use nalgebra::{Matrix2, Matrix2x3, Matrix2x4, Vector2, Vector3, Vector4};

/// True dynamic parameters ϕd = [a1, a2, a3, a4] of the paper's arm (Sec. 4.2.1), in kg m².
pub const PAPER_PHI_D: [f64; 4] = crate::paper::PHI_D;

/// True kinematic parameters ϕk = [l1, l2 + lo cos θo, lo sin θo] of the paper's arm
/// ([`ArmGeometry::paper`], checked by a test), in m.
pub const PAPER_PHI_K: [f64; 3] = [0.31, 0.42071067811865476, 0.07071067811865475];

/// Trigonometric terms of the joint angles shared by (2)-(5), (40): computed once per
/// controller step (two sin/cos pairs; those of θ1 + θ2 by the addition theorem).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    c1: f64,
    s1: f64,
    c2: f64,
    s2: f64,
    c12: f64,
    s12: f64,
}

impl Trig {
    /// The terms of `theta`.
    #[inline]
    pub fn new(theta: &Vector2<f64>) -> Self {
        let (s1, c1) = math::sin_cos(theta[0]);
        let (s2, c2) = math::sin_cos(theta[1]);
        Self {
            c1,
            s1,
            c2,
            s2,
            c12: c1 * c2 - s1 * s2,
            s12: s1 * c2 + c1 * s2,
        }
    }
}

impl Trig {
    /// (sin θ2, cos θ2).
    #[inline]
    pub fn sin_cos_theta2(&self) -> (f64, f64) {
        (self.s2, self.c2)
    }
}

/// [`inertia`] from precomputed [`Trig`] terms.
#[inline]
pub fn inertia_at(t: &Trig, phi_d: &Vector4<f64>) -> Matrix2<f64> {
    let m12 = phi_d[1] + phi_d[2] * t.c2 + phi_d[3] * t.s2;
    Matrix2::new(
        phi_d[0] + 2.0 * (phi_d[2] * t.c2 + phi_d[3] * t.s2),
        m12,
        m12,
        phi_d[1],
    )
}

/// Geometry of the arm holding a tool (Sec. 4.1): link lengths `l1`, `l2` (m), the
/// equivalent length `lo` (m) of the grasped object and its grasp angle `theta_o` (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmGeometry {
    /// Length of link 1, m.
    pub l1: f64,
    /// Length of link 2, m.
    pub l2: f64,
    /// Equivalent length of the grasped object, m.
    pub lo: f64,
    /// Grasp angle of the object relative to link 2, rad.
    pub theta_o: f64,
}

impl ArmGeometry {
    /// The geometry stated in Sec. 4.1: l1 = 0.31 m, l2 = 0.35 m, lo = 0.10 m, θo = 45°.
    ///
    /// This (not the paper's inconsistent "actual" ϕk = [0.30, 0.31, 0.087]) defines the
    /// true kinematics; see control-law.md, item 1.
    #[inline]
    pub fn paper() -> Self {
        Self {
            l1: 0.31,
            l2: 0.35,
            lo: 0.10,
            theta_o: 45.0_f64.to_radians(),
        }
    }

    /// Kinematic parameter vector ϕk = [l1, l2 + lo cos θo, lo sin θo] of (40).
    #[inline]
    pub fn phi_k(&self) -> Vector3<f64> {
        let (so, co) = math::sin_cos(self.theta_o);
        Vector3::new(self.l1, self.l2 + self.lo * co, self.lo * so)
    }
}

/// Forward kinematics x = f(θ; ϕk) (2), in the parameterisation of (40):
/// x = ϕk1 [c1, s1] + ϕk2 [c12, s12] + ϕk3 [-s12, c12].
#[inline]
pub fn forward_kinematics(theta: &Vector2<f64>, phi_k: &Vector3<f64>) -> Vector2<f64> {
    forward_kinematics_at(&Trig::new(theta), phi_k)
}

/// [`forward_kinematics`] from precomputed [`Trig`] terms.
#[inline]
pub fn forward_kinematics_at(t: &Trig, phi_k: &Vector3<f64>) -> Vector2<f64> {
    Vector2::new(
        phi_k[0] * t.c1 + phi_k[1] * t.c12 - phi_k[2] * t.s12,
        phi_k[0] * t.s1 + phi_k[1] * t.s12 + phi_k[2] * t.c12,
    )
}

/// Manipulator Jacobian J(θ; ϕk) = ∂f/∂θ of (3), linear in ϕk (Property 4, (5), (40)).
///
/// Its determinant is det J = ϕk1 (ϕk2 s2 + ϕk3 c2).
#[inline]
pub fn jacobian(theta: &Vector2<f64>, phi_k: &Vector3<f64>) -> Matrix2<f64> {
    jacobian_at(&Trig::new(theta), phi_k)
}

/// [`jacobian`] from precomputed [`Trig`] terms.
#[inline]
pub fn jacobian_at(t: &Trig, phi_k: &Vector3<f64>) -> Matrix2<f64> {
    // Column 2: ∂x/∂θ2 = ϕk2 [-s12, c12] + ϕk3 [-c12, -s12].
    let j12 = -phi_k[1] * t.s12 - phi_k[2] * t.c12;
    let j22 = phi_k[1] * t.c12 - phi_k[2] * t.s12;
    // Column 1: ∂x/∂θ1 = ϕk1 [-s1, c1] + column 2.
    Matrix2::new(-phi_k[0] * t.s1 + j12, j12, phi_k[0] * t.c1 + j22, j22)
}

/// Total time derivative of the Jacobian along a motion in which both the joint angles and
/// the kinematic parameters change, as needed by (17):
///
/// d/dt J(θ; ϕk) = (∂J/∂θ) θ̇ + J(θ; ϕ̇k)   (J is linear in ϕk).
///
/// With the estimate ϕ̂k and its adaptation rate (24) this is dĴ/dt of (17).
#[inline]
pub fn jacobian_time_derivative(
    theta: &Vector2<f64>,
    theta_dot: &Vector2<f64>,
    phi_k: &Vector3<f64>,
    phi_k_dot: &Vector3<f64>,
) -> Matrix2<f64> {
    jacobian_time_derivative_at(&Trig::new(theta), theta_dot, phi_k, phi_k_dot)
}

/// [`jacobian_time_derivative`] from precomputed [`Trig`] terms.
#[inline]
pub fn jacobian_time_derivative_at(
    t: &Trig,
    theta_dot: &Vector2<f64>,
    phi_k: &Vector3<f64>,
    phi_k_dot: &Vector3<f64>,
) -> Matrix2<f64> {
    let w1 = theta_dot[0];
    let w12 = theta_dot[0] + theta_dot[1];
    // d/dt of column 2: (ϕk2 [-c12, -s12] + ϕk3 [s12, -c12]) (θ̇1 + θ̇2).
    let d12 = (-phi_k[1] * t.c12 + phi_k[2] * t.s12) * w12;
    let d22 = (-phi_k[1] * t.s12 - phi_k[2] * t.c12) * w12;
    // d/dt of column 1: ϕk1 [-c1, -s1] θ̇1 + d/dt of column 2.
    let partial = Matrix2::new(
        -phi_k[0] * t.c1 * w1 + d12,
        d12,
        -phi_k[0] * t.s1 * w1 + d22,
        d22,
    );
    partial + jacobian_at(t, phi_k_dot)
}

/// Kinematic regressor Yk(θ, ζ) of (5), (40), a 2x3 matrix with Yk(θ, ζ) ϕk = J(θ; ϕk) ζ:
/// Yk = [[-s1 ζ1, -s12 (ζ1+ζ2), -c12 (ζ1+ζ2)], [c1 ζ1, c12 (ζ1+ζ2), -s12 (ζ1+ζ2)]].
#[inline]
pub fn kinematic_regressor(theta: &Vector2<f64>, zeta: &Vector2<f64>) -> Matrix2x3<f64> {
    kinematic_regressor_at(&Trig::new(theta), zeta)
}

/// [`kinematic_regressor`] from precomputed [`Trig`] terms.
#[inline]
pub fn kinematic_regressor_at(t: &Trig, zeta: &Vector2<f64>) -> Matrix2x3<f64> {
    let z1 = zeta[0];
    let z12 = zeta[0] + zeta[1];
    Matrix2x3::new(
        -t.s1 * z1,
        -t.s12 * z12,
        -t.c12 * z12,
        t.c1 * z1,
        t.c12 * z12,
        -t.s12 * z12,
    )
}

/// Dynamic regressor Yd(θ, θ̇, v, a) of (4), a 2x4 matrix with
/// Yd(θ, θ̇, v, a) ϕd = M(θ; ϕd) a + C(θ, θ̇; ϕd) v (G = 0, horizontal plane).
///
/// In (21)-(25) it is evaluated at v = θ̇r, a = θ̈r.
#[inline]
pub fn dynamic_regressor(
    theta: &Vector2<f64>,
    theta_dot: &Vector2<f64>,
    v: &Vector2<f64>,
    a: &Vector2<f64>,
) -> Matrix2x4<f64> {
    dynamic_regressor_at(&Trig::new(theta), theta_dot, v, a)
}

/// [`dynamic_regressor`] from precomputed [`Trig`] terms.
#[inline]
pub fn dynamic_regressor_at(
    t: &Trig,
    theta_dot: &Vector2<f64>,
    v: &Vector2<f64>,
    a: &Vector2<f64>,
) -> Matrix2x4<f64> {
    let (s2, c2) = (t.s2, t.c2);
    let w1 = theta_dot[0];
    let w2 = theta_dot[1];
    // Row 1: M11 a1 + M12 a2 - h θ̇2 v1 - h (θ̇1 + θ̇2) v2, with h = a3 s2 - a4 c2.
    let cor1 = w2 * v[0] + (w1 + w2) * v[1];
    // Row 2: M21 a1 + M22 a2 + h θ̇1 v1.
    let cor2 = w1 * v[0];
    Matrix2x4::new(
        a[0],
        a[1],
        c2 * (2.0 * a[0] + a[1]) - s2 * cor1,
        s2 * (2.0 * a[0] + a[1]) + c2 * cor1,
        0.0,
        a[0] + a[1],
        c2 * a[0] + s2 * cor2,
        s2 * a[0] - c2 * cor2,
    )
}

/// Inertia matrix M(θ; ϕd) of (1): symmetric, and positive definite for physical ϕd
/// (Property 1).
#[inline]
pub fn inertia(theta: &Vector2<f64>, phi_d: &Vector4<f64>) -> Matrix2<f64> {
    let (s2, c2) = math::sin_cos(theta[1]);
    let m12 = phi_d[1] + phi_d[2] * c2 + phi_d[3] * s2;
    Matrix2::new(
        phi_d[0] + 2.0 * (phi_d[2] * c2 + phi_d[3] * s2),
        m12,
        m12,
        phi_d[1],
    )
}

/// Coriolis and centrifugal matrix C(θ, θ̇; ϕd) of (1), the Christoffel-consistent choice
/// for which Ṁ - 2C is skew-symmetric (Property 2):
/// C = [[-h θ̇2, -h (θ̇1 + θ̇2)], [h θ̇1, 0]], h = a3 s2 - a4 c2.
#[inline]
pub fn coriolis(
    theta: &Vector2<f64>,
    theta_dot: &Vector2<f64>,
    phi_d: &Vector4<f64>,
) -> Matrix2<f64> {
    let (s2, c2) = math::sin_cos(theta[1]);
    let h = phi_d[2] * s2 - phi_d[3] * c2;
    Matrix2::new(
        -h * theta_dot[1],
        -h * (theta_dot[0] + theta_dot[1]),
        h * theta_dot[0],
        0.0,
    )
}

/// Time derivative Ṁ = (∂M/∂θ) θ̇ of the inertia matrix (Property 2):
/// Ṁ11 = -2 h θ̇2, Ṁ12 = Ṁ21 = -h θ̇2, Ṁ22 = 0, h = a3 s2 - a4 c2.
#[inline]
pub fn inertia_time_derivative(
    theta: &Vector2<f64>,
    theta_dot: &Vector2<f64>,
    phi_d: &Vector4<f64>,
) -> Matrix2<f64> {
    let (s2, c2) = math::sin_cos(theta[1]);
    let h = phi_d[2] * s2 - phi_d[3] * c2;
    let m12_dot = -h * theta_dot[1];
    Matrix2::new(2.0 * m12_dot, m12_dot, m12_dot, 0.0)
}

/// Forward dynamics of (1): θ̈ = M(θ)⁻¹ (τ - C(θ, θ̇) θ̇), with one sin/cos of θ2 and the
/// 2x2 inverse written out (the plant's RK4 evaluates this four times per sub-step).
/// `None` where M is not positive definite or the result is not finite.
#[inline]
pub fn forward_dynamics(
    theta: &Vector2<f64>,
    theta_dot: &Vector2<f64>,
    phi_d: &Vector4<f64>,
    torque: &Vector2<f64>,
) -> Option<Vector2<f64>> {
    let (s2, c2) = math::sin_cos(theta[1]);
    let (a1, a2, a3, a4) = (phi_d[0], phi_d[1], phi_d[2], phi_d[3]);
    let m12 = a2 + a3 * c2 + a4 * s2;
    let m11 = a1 + 2.0 * (a3 * c2 + a4 * s2);
    let h = a3 * s2 - a4 * c2;
    let (w1, w2) = (theta_dot[0], theta_dot[1]);
    // τ - C θ̇, C = [[-h θ̇2, -h (θ̇1 + θ̇2)], [h θ̇1, 0]].
    let r1 = torque[0] + h * (w2 * w1 + (w1 + w2) * w2);
    let r2 = torque[1] - h * w1 * w1;
    let det = m11 * a2 - m12 * m12;
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    let acc = Vector2::new((a2 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det);
    acc.iter().all(|v| v.is_finite()).then_some(acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_rng::Rng;

    const SAMPLES: usize = 500;
    const PI: f64 = std::f64::consts::PI;

    fn assert_mat_close<const R: usize, const C: usize>(
        a: &nalgebra::SMatrix<f64, R, C>,
        b: &nalgebra::SMatrix<f64, R, C>,
        tol: f64,
        what: &str,
    ) {
        let err = (a - b).amax();
        let scale = 1.0 + a.amax().max(b.amax());
        assert!(
            err <= tol * scale,
            "{what}: |a - b| = {err:e}\n a = {a}\n b = {b}"
        );
    }

    #[test]
    fn dynamic_regressor_matches_m_a_plus_c_v() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let theta_dot = rng.vec2(5.0);
            let v = rng.vec2(5.0);
            let a = rng.vec2(50.0);
            let phi_d = rng.vec4(2.0);
            let lhs = dynamic_regressor(&theta, &theta_dot, &v, &a) * phi_d;
            let rhs = inertia(&theta, &phi_d) * a + coriolis(&theta, &theta_dot, &phi_d) * v;
            assert_mat_close(&lhs, &rhs, 1e-13, "Yd phi_d vs M a + C v");
        }
    }

    #[test]
    fn kinematic_regressor_matches_jacobian() {
        let mut rng = Rng(12345);
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let zeta = rng.vec2(5.0);
            let phi_k = rng.vec3(1.0);
            let lhs = kinematic_regressor(&theta, &zeta) * phi_k;
            let rhs = jacobian(&theta, &phi_k) * zeta;
            assert_mat_close(&lhs, &rhs, 1e-14, "Yk phi_k vs J zeta");
        }
    }

    #[test]
    fn jacobian_matches_finite_difference_of_forward_kinematics() {
        let mut rng = Rng(777);
        let eps = 1e-6;
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let phi_k = rng.vec3(1.0);
            let j = jacobian(&theta, &phi_k);
            let mut fd = Matrix2::zeros();
            for col in 0..2 {
                let mut e = Vector2::zeros();
                e[col] = eps;
                let d = (forward_kinematics(&(theta + e), &phi_k)
                    - forward_kinematics(&(theta - e), &phi_k))
                    / (2.0 * eps);
                fd.set_column(col, &d);
            }
            assert_mat_close(&j, &fd, 1e-7, "J vs finite difference");
        }
    }

    #[test]
    fn jacobian_determinant_formula() {
        let mut rng = Rng(4242);
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let phi_k = rng.vec3(1.0);
            let det = jacobian(&theta, &phi_k).determinant();
            let expected = phi_k[0] * (phi_k[1] * theta[1].sin() + phi_k[2] * theta[1].cos());
            assert!((det - expected).abs() < 1e-14, "det {det} vs {expected}");
        }
    }

    #[test]
    fn m_dot_minus_two_c_is_skew_symmetric() {
        let mut rng = Rng(99);
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let theta_dot = rng.vec2(5.0);
            let phi_d = rng.vec4(2.0);
            let n = inertia_time_derivative(&theta, &theta_dot, &phi_d)
                - 2.0 * coriolis(&theta, &theta_dot, &phi_d);
            assert_mat_close(&n, &(-n.transpose()), 1e-14, "Mdot - 2C skew");
            // Property 2 in its quadratic form: X^T (Mdot - 2C) X = 0.
            let x = rng.vec2(3.0);
            assert!((x.transpose() * n * x)[0].abs() < 1e-12);
        }
    }

    #[test]
    fn inertia_time_derivative_matches_finite_difference() {
        let mut rng = Rng(31337);
        let eps = 1e-6;
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let theta_dot = rng.vec2(5.0);
            let phi_d = rng.vec4(2.0);
            let fd = (inertia(&(theta + eps * theta_dot), &phi_d)
                - inertia(&(theta - eps * theta_dot), &phi_d))
                / (2.0 * eps);
            let md = inertia_time_derivative(&theta, &theta_dot, &phi_d);
            assert_mat_close(&md, &fd, 1e-7, "Mdot vs finite difference");
        }
    }

    #[test]
    fn jacobian_time_derivative_matches_finite_difference() {
        let mut rng = Rng(2718);
        let eps = 1e-6;
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let theta_dot = rng.vec2(5.0);
            let phi_k = rng.vec3(1.0);
            let phi_k_dot = rng.vec3(3.0);
            let j_at = |t: f64| jacobian(&(theta + t * theta_dot), &(phi_k + t * phi_k_dot));
            let fd = (j_at(eps) - j_at(-eps)) / (2.0 * eps);
            let jd = jacobian_time_derivative(&theta, &theta_dot, &phi_k, &phi_k_dot);
            assert_mat_close(&jd, &fd, 1e-7, "Jdot vs finite difference");
        }
    }

    #[test]
    fn jacobian_time_derivative_without_parameter_motion_is_partial_derivative() {
        // With ϕ̇k = 0 the total derivative reduces to (∂J/∂θ) θ̇, which is linear in θ̇.
        let mut rng = Rng(55);
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let w = rng.vec2(5.0);
            let phi_k = rng.vec3(1.0);
            let z = Vector3::zeros();
            let e1 = jacobian_time_derivative(&theta, &Vector2::new(1.0, 0.0), &phi_k, &z);
            let e2 = jacobian_time_derivative(&theta, &Vector2::new(0.0, 1.0), &phi_k, &z);
            let jd = jacobian_time_derivative(&theta, &w, &phi_k, &z);
            assert_mat_close(
                &jd,
                &(w[0] * e1 + w[1] * e2),
                1e-14,
                "linearity in theta_dot",
            );
        }
    }

    #[test]
    fn inertia_is_symmetric_positive_definite_for_paper_parameters() {
        let phi_d = Vector4::from(PAPER_PHI_D);
        let n = 2000;
        for i in 0..n {
            // θ1 does not enter M; sweep θ2 over a full turn and vary θ1 anyway.
            let theta2 = -PI + 2.0 * PI * i as f64 / n as f64;
            let theta = Vector2::new(0.37 * i as f64, theta2);
            let m = inertia(&theta, &phi_d);
            assert_eq!(m[(0, 1)], m[(1, 0)]);
            assert!(m[(0, 0)] > 0.0, "M11 > 0 at theta2 = {theta2}");
            assert!(m.determinant() > 0.0, "det M > 0 at theta2 = {theta2}");
            let eig = m.symmetric_eigenvalues();
            assert!(eig.min() > 0.0);
        }
    }

    #[test]
    fn forward_kinematics_matches_geometric_construction() {
        // Independent construction: elbow at l1 [c1, s1], wrist at + l2 [c12, s12], tool tip
        // at + lo [cos(θ1+θ2+θo), sin(θ1+θ2+θo)].
        let g = ArmGeometry::paper();
        let phi_k = g.phi_k();
        let mut rng = Rng(8080);
        for _ in 0..SAMPLES {
            let theta = rng.vec2(PI);
            let q12 = theta[0] + theta[1];
            let q12o = q12 + g.theta_o;
            let tip = Vector2::new(
                g.l1 * theta[0].cos() + g.l2 * q12.cos() + g.lo * q12o.cos(),
                g.l1 * theta[0].sin() + g.l2 * q12.sin() + g.lo * q12o.sin(),
            );
            assert_mat_close(&forward_kinematics(&theta, &phi_k), &tip, 1e-15, "tip");
        }
    }

    #[test]
    fn paper_geometry_gives_expected_phi_k() {
        let phi_k = ArmGeometry::paper().phi_k();
        let r = 0.5_f64.sqrt();
        assert!((phi_k[0] - 0.31).abs() < 1e-15);
        assert!((phi_k[1] - (0.35 + 0.1 * r)).abs() < 1e-15);
        assert!((phi_k[2] - 0.1 * r).abs() < 1e-15);
        assert!((phi_k - Vector3::from(PAPER_PHI_K)).amax() < 1e-16);
    }

    #[test]
    fn forward_dynamics_solves_the_equation_of_motion() {
        // M θ̈ + C θ̇ = τ with M and C from their own functions.
        let mut rng = Rng(77);
        let phi_d = Vector4::from(PAPER_PHI_D);
        for _ in 0..1000 {
            let theta = Vector2::new(rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0));
            let theta_dot = Vector2::new(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
            let torque = Vector2::new(rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0));
            let acc = forward_dynamics(&theta, &theta_dot, &phi_d, &torque).unwrap();
            let residual = inertia(&theta, &phi_d) * acc
                + coriolis(&theta, &theta_dot, &phi_d) * theta_dot
                - torque;
            assert!(
                residual.amax() < 1e-10 * (1.0 + torque.amax()),
                "{residual}"
            );
        }
        // A singular "inertia" (a2 = 0) is refused, not divided by.
        let singular = Vector4::new(1.0, 0.0, 0.0, 0.0);
        assert!(forward_dynamics(
            &Vector2::zeros(),
            &Vector2::zeros(),
            &singular,
            &Vector2::zeros()
        )
        .is_none());
    }
}
