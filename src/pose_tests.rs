//! Checks of src/pose.rs against quaternion algebra done by nalgebra, central finite
//! differences and the identities the derivation in docs/pose-and-redundancy.md rests on.

use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

use super::*;
use crate::chain::kinematics::forward_kinematics;
use crate::chain::urdf::read_description_unchecked;
use crate::chain::{Chain, ChainData};
use crate::test_rng::Rng;

fn random_rotation(rng: &mut Rng) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(rng.vec3(3.0))
}

/// q(t) for a frame turning at the constant angular velocity ω (base frame) from q0.
fn turned(q0: &UnitQuaternion<f64>, omega: &Vector3<f64>, t: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(omega * t) * q0
}

#[test]
fn orientation_error_is_the_vector_part_of_the_relative_rotation() {
    let mut rng = Rng(0x5eed_0001);
    for _ in 0..200 {
        let q = random_rotation(&mut rng);
        let q_d = random_rotation(&mut rng);
        let e = orientation_error(&q, &q_d);
        // q ⊗ q_d⁻¹ by nalgebra, in the hemisphere of a non-negative scalar part.
        let mut rel = *(q * q_d.inverse()).quaternion();
        if rel.w < 0.0 {
            rel = -rel;
        }
        assert!((e - rel.imag()).norm() < 1e-14, "{e} vs {}", rel.imag());
        // |e_o| = sin(φ/2), φ the angle from the desired to the actual frame.
        let phi = (q * q_d.inverse()).angle();
        assert!((e.norm() - (phi / 2.0).sin()).abs() < 1e-12);
        // q and -q are one rotation: one error.
        let minus_q = UnitQuaternion::new_unchecked(-*q.quaternion());
        assert!((orientation_error(&minus_q, &q_d) - e).norm() < 1e-15);
    }
    let q = random_rotation(&mut rng);
    assert_eq!(orientation_error(&q, &q).norm(), 0.0);
    assert_eq!(orientation_lyapunov(&q, &q), 0.0);
}

#[test]
fn orientation_error_rate_is_the_derivative_of_the_error() {
    let mut rng = Rng(0x5eed_0002);
    let h = 1e-6;
    for _ in 0..100 {
        let (q0, qd0) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let (w, wd) = (rng.vec3(2.0), rng.vec3(2.0));
        let e = |t: f64| orientation_error(&turned(&q0, &w, t), &turned(&qd0, &wd, t));
        let fd = (e(h) - e(-h)) / (2.0 * h);
        let rate = orientation_error_rate(&q0, &qd0, &w, &wd);
        assert!(
            (fd - rate).norm() < 1e-8 * (1.0 + rate.norm()),
            "{fd} vs {rate}"
        );
    }
}

#[test]
fn lyapunov_derivative_is_error_times_angular_velocity_error() {
    let mut rng = Rng(0x5eed_0003);
    let h = 1e-6;
    for _ in 0..100 {
        let (q0, qd0) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let (w, wd) = (rng.vec3(2.0), rng.vec3(2.0));
        let v = |t: f64| orientation_lyapunov(&turned(&q0, &w, t), &turned(&qd0, &wd, t));
        let fd = (v(h) - v(-h)) / (2.0 * h);
        let expected = orientation_error(&q0, &qd0).dot(&(w - wd));
        assert!((fd - expected).abs() < 1e-8, "{fd} vs {expected}");
        // V_o = 2 (1 - cos(φ/2)) ≥ 0, φ the relative angle.
        let phi = (q0 * qd0.inverse()).angle();
        assert!((v(0.0) - 2.0 * (1.0 - (phi / 2.0).cos())).abs() < 1e-12);
    }
}

/// The whole 6- and 7-joint chains of robots/ (UR5 and Panda, as example-robot-data ships
/// them), for the angular Jacobian checks.
fn whole_chain<const N: usize>(file: &str, tip: &str) -> Chain<N> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(file);
    let xml = std::fs::read_to_string(path).unwrap();
    read_description_unchecked(&xml, tip)
        .unwrap()
        .try_into()
        .unwrap()
}

fn rotation_at<const N: usize>(chain: &Chain<N>, q: &SVector<f64, N>) -> UnitQuaternion<f64> {
    let mut d = ChainData::default();
    forward_kinematics(chain, &mut d, q);
    UnitQuaternion::from_matrix(&last_body_rotation(&d))
}

fn check_angular_rows<const N: usize>(chain: &Chain<N>, seed: u64) {
    let mut rng = Rng(seed);
    let h = 1e-6;
    for _ in 0..20 {
        let q = SVector::<f64, N>::from_fn(|_, _| rng.uniform(-2.0, 2.0));
        let qd = SVector::<f64, N>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let mut d = ChainData::default();
        forward_kinematics(chain, &mut d, &q);
        let jw = angular_jacobian(&d);
        // ω = Jω θ̇: the rotation vector of R(θ + h θ̇) R(θ - h θ̇)ᵀ over 2h.
        let turn = rotation_at(chain, &(q + qd * h)) * rotation_at(chain, &(q - qd * h)).inverse();
        let omega_fd = turn.scaled_axis() / (2.0 * h);
        assert!(
            (omega_fd - jw * qd).norm() < 1e-8,
            "{omega_fd} vs {}",
            jw * qd
        );
        // dJω/dt along θ̇: central difference of Jω(θ ± h θ̇).
        let jw_at = |q: SVector<f64, N>| {
            let mut d = ChainData::default();
            forward_kinematics(chain, &mut d, &q);
            angular_jacobian(&d)
        };
        let jw_dot_fd: SMatrix<f64, 3, N> = (jw_at(q + qd * h) - jw_at(q - qd * h)) / (2.0 * h);
        let jw_dot = angular_jacobian_time_derivative(&d, &qd);
        assert!(
            (jw_dot_fd - jw_dot).norm() < 1e-8,
            "{jw_dot_fd} vs {jw_dot}"
        );
    }
}

#[test]
fn angular_rows_of_the_ur5_and_panda_match_finite_differences() {
    let ur5: Chain<6> = whole_chain("ur5_robot.urdf", "wrist_3_link");
    check_angular_rows(&ur5, 0x5eed_0004);
    let panda: Chain<7> = whole_chain("panda.urdf", "panda_link7");
    check_angular_rows(&panda, 0x5eed_0005);
}

fn random_matrix<const R: usize, const C: usize>(rng: &mut Rng) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|_, _| rng.uniform(-1.0, 1.0))
}

#[test]
fn right_pseudo_inverse_satisfies_the_penrose_conditions() {
    let mut rng = Rng(0x5eed_0006);
    for _ in 0..50 {
        let j: SMatrix<f64, 3, 5> = random_matrix(&mut rng);
        let p = right_pseudo_inverse(&j, 0.0).unwrap();
        assert!((j * p - SMatrix::<f64, 3, 3>::identity()).norm() < 1e-10);
        assert!((p * j * p - p).norm() < 1e-10);
        let pj = p * j;
        assert!((pj - pj.transpose()).norm() < 1e-10);
        // Square: the inverse.
        let s: SMatrix<f64, 4, 4> = random_matrix(&mut rng);
        if s.determinant().abs() > 1e-3 {
            let inv = s.try_inverse().unwrap();
            let p = right_pseudo_inverse(&s, 0.0).unwrap();
            assert!((p - inv).norm() < 1e-8 * inv.norm().max(1.0));
        }
    }
    // Rank-deficient and undamped: refused; damped: finite.
    let mut j: SMatrix<f64, 2, 3> = random_matrix(&mut rng);
    let row = j.row(0).into_owned();
    j.set_row(1, &row);
    assert!(right_pseudo_inverse(&j, 0.0).is_none());
    assert!(right_pseudo_inverse(&j, 1e-6)
        .unwrap()
        .iter()
        .all(|v| v.is_finite()));
}

/// Time-varying Ĵ(t), ẋr(t), ξ(t) with known derivatives, for the θ̈r check.
struct Signals<const M: usize, const N: usize> {
    j: [SMatrix<f64, M, N>; 3],
    x: [SVector<f64, M>; 3],
    xi: [SVector<f64, N>; 3],
}

impl<const M: usize, const N: usize> Signals<M, N> {
    fn j(&self, t: f64) -> SMatrix<f64, M, N> {
        self.j[0] + self.j[1] * t.sin() + self.j[2] * (t * t)
    }
    fn j_dot(&self, t: f64) -> SMatrix<f64, M, N> {
        self.j[1] * t.cos() + self.j[2] * (2.0 * t)
    }
    fn x(&self, t: f64) -> SVector<f64, M> {
        self.x[0] + self.x[1] * (2.0 * t).sin() + self.x[2] * t
    }
    fn x_dot(&self, t: f64) -> SVector<f64, M> {
        self.x[1] * (2.0 * (2.0 * t).cos()) + self.x[2]
    }
    fn xi(&self, t: f64) -> SVector<f64, N> {
        self.xi[0] + self.xi[1] * t.cos() + self.xi[2] * (t * t)
    }
    fn xi_dot(&self, t: f64) -> SVector<f64, N> {
        -self.xi[1] * t.sin() + self.xi[2] * (2.0 * t)
    }
    fn reference(&self, t: f64) -> (SVector<f64, N>, SVector<f64, N>) {
        // ẍr is not needed for θ̇r; pass the true one for θ̈r.
        redundant_reference(
            &self.j(t),
            &self.j_dot(t),
            &self.x(t),
            &self.x_dot(t),
            &self.xi(t),
            &self.xi_dot(t),
            0.0,
        )
        .unwrap()
    }
}

fn check_redundant_reference<const M: usize, const N: usize>(seed: u64) {
    let mut rng = Rng(seed);
    let h = 1e-6;
    let mut checked = 0;
    for _ in 0..30 {
        let s = Signals::<M, N> {
            j: [
                random_matrix(&mut rng),
                random_matrix(&mut rng) * 0.3,
                random_matrix(&mut rng) * 0.3,
            ],
            x: [
                random_matrix(&mut rng),
                random_matrix(&mut rng),
                random_matrix(&mut rng),
            ],
            xi: [
                random_matrix(&mut rng),
                random_matrix(&mut rng),
                random_matrix(&mut rng),
            ],
        };
        let t = rng.uniform(-0.5, 0.5);
        let j = s.j(t);
        // Well away from rank deficiency (|Ĵ⁺| bounded), where the difference quotient is
        // accurate.
        match right_pseudo_inverse(&j, 0.0) {
            Some(p) if p.norm() < 30.0 => {}
            _ => continue,
        }
        let (v, a) = s.reference(t);
        // The task sees exactly ẋr: the null-space term moves no task coordinate.
        assert!((j * v - s.x(t)).norm() < 1e-10);
        // θ̈r is the time derivative of θ̇r.
        let fd = (s.reference(t + h).0 - s.reference(t - h).0) / (2.0 * h);
        assert!((fd - a).norm() < 1e-6 * (1.0 + a.norm()), "{fd} vs {a}");
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} well-conditioned samples");
}

#[test]
fn redundant_reference_is_exact_and_leaves_the_task_alone() {
    check_redundant_reference::<3, 5>(0x5eed_0007);
    check_redundant_reference::<6, 7>(0x5eed_0008);
    check_redundant_reference::<2, 3>(0x5eed_0009);
}

#[test]
fn square_redundant_reference_is_the_papers_16_and_17() {
    let mut rng = Rng(0x5eed_000a);
    for _ in 0..30 {
        let j: SMatrix<f64, 3, 3> = random_matrix(&mut rng);
        if j.determinant().abs() < 1e-2 {
            continue;
        }
        let j_dot: SMatrix<f64, 3, 3> = random_matrix(&mut rng);
        let (x, xd): (SVector<f64, 3>, SVector<f64, 3>) =
            (random_matrix(&mut rng), random_matrix(&mut rng));
        let xi: SVector<f64, 3> = random_matrix(&mut rng);
        let (v, a) = redundant_reference(&j, &j_dot, &x, &xd, &xi, &xi, 0.0).unwrap();
        let inv = j.try_inverse().unwrap();
        let v16 = inv * x;
        let a17 = inv * (xd - j_dot * v16);
        assert!((v - v16).norm() < 1e-9 * (1.0 + v16.norm()));
        assert!((a - a17).norm() < 1e-8 * (1.0 + a17.norm()));
    }
}

#[test]
fn joint_limit_objective_is_liegeois_and_its_velocity_its_negative_gradient() {
    let lower = SVector::<f64, 7>::from_fn(|i, _| -2.0 - 0.1 * i as f64);
    let upper = SVector::<f64, 7>::from_fn(|i, _| 1.5 + 0.2 * i as f64);
    let w = joint_limit_objective(&lower, &upper).unwrap();
    let mut rng = Rng(0x5eed_000b);
    let theta = SVector::<f64, 7>::from_fn(|i, _| rng.uniform(lower[i], upper[i]));
    let theta_dot = SVector::<f64, 7>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
    // Liégeois's w: (1/2n) Σ ((θ - θ̄)/(θmax - θmin))².
    let direct: f64 = (0..7)
        .map(|i| ((theta[i] - (lower[i] + upper[i]) / 2.0) / (upper[i] - lower[i])).powi(2))
        .sum::<f64>()
        / 14.0;
    assert!((w.value(&theta) - direct).abs() < 1e-15);
    let gain = 2.5;
    let (xi, xi_dot) = w.null_space_velocity(gain, &theta, &theta_dot);
    let h = 1e-6;
    for i in 0..7 {
        let mut e = SVector::<f64, 7>::zeros();
        e[i] = h;
        let grad = (w.value(&(theta + e)) - w.value(&(theta - e))) / (2.0 * h);
        assert!((xi[i] + gain * grad).abs() < 1e-8);
    }
    // ξ̇ is dξ/dt along θ̇.
    let xi_at = |t: f64| {
        w.null_space_velocity(gain, &(theta + theta_dot * t), &theta_dot)
            .0
    };
    assert!(((xi_at(h) - xi_at(-h)) / (2.0 * h) - xi_dot).norm() < 1e-8);
    // At the middle of every range: no push.
    let (xi0, _) = w.null_space_velocity(gain, &((lower + upper) * 0.5), &theta_dot);
    assert_eq!(xi0.norm(), 0.0);
    let mut bad = upper;
    bad[3] = lower[3];
    assert!(joint_limit_objective(&lower, &bad).is_none());
}

#[test]
fn pose_reference_reduces_to_the_desired_motion_on_the_reference() {
    let mut rng = Rng(0x5eed_000c);
    let (p, pd, pdd) = (rng.vec3(1.0), rng.vec3(1.0), rng.vec3(1.0));
    let q = random_rotation(&mut rng);
    let (w, wd) = (rng.vec3(1.0), rng.vec3(1.0));
    let input = PoseReferenceInput {
        alpha: 3.0,
        alpha_orientation: 4.0,
        p: &p,
        p_dot: &pd,
        p_d: &p,
        p_d_dot: &pd,
        p_d_ddot: &pdd,
        q: &q,
        omega: &w,
        q_d: &q,
        omega_d: &w,
        omega_d_dot: &wd,
    };
    let (v, a) = pose_reference(&input);
    for i in 0..3 {
        assert_eq!(v[i], pd[i]);
        assert_eq!(v[i + 3], w[i]);
        assert_eq!(a[i], pdd[i]);
        assert!((a[i + 3] - wd[i]).abs() < 1e-15);
    }
    // Off the reference: the angular rows are ω_d - α_o e_o, ω̇_d - α_o ė_o.
    let q_d = random_rotation(&mut rng);
    let input = PoseReferenceInput { q_d: &q_d, ..input };
    let (v, a) = pose_reference(&input);
    let e = orientation_error(&q, &q_d);
    let e_dot = orientation_error_rate(&q, &q_d, &w, &w);
    for i in 0..3 {
        assert_eq!(v[i + 3], w[i] - 4.0 * e[i]);
        assert_eq!(a[i + 3], wd[i] - 4.0 * e_dot[i]);
    }
}

fn check_position_regressor<const N: usize, const P: usize>(chain: &Chain<N>, seed: u64) {
    assert_eq!(chain.kinematic_parameters.len(), P);
    let phi = SVector::<f64, P>::from_column_slice(&chain.phi_k());
    let mut rng = Rng(seed);
    for _ in 0..20 {
        let q = SVector::<f64, N>::from_fn(|_, _| rng.uniform(-1.0, 1.0) * 0.2);
        let zeta = SVector::<f64, N>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let mut d = ChainData::default();
        forward_kinematics(chain, &mut d, &q);
        let jv = crate::chain::kinematics::tip_jacobian(&d) * zeta;
        let ours = position_kinematic_regressor::<N, P>(chain, &d, &zeta) * phi
            + position_jacobian_constant_part(chain, &d) * zeta;
        assert!(
            (jv - ours).norm() < 1e-12 * (1.0 + jv.norm()),
            "{jv} vs {ours}"
        );
    }
}

#[test]
fn position_regressor_gives_the_tip_jacobian_on_whole_and_prismatic_chains() {
    let ur5: Chain<6> = whole_chain("ur5_robot.urdf", "wrist_3_link");
    let panda: Chain<7> = whole_chain("panda.urdf", "panda_link7");
    let scara: Chain<3> = whole_chain("scara_3dof.urdf", "tool");
    macro_rules! check {
        ($chain:expr, $seed:expr, $($p:literal)*) => {
            match $chain.kinematic_parameters.len() {
                $($p => check_position_regressor::<_, $p>(&$chain, $seed),)*
                other => panic!("{other} kinematic parameters"),
            }
        };
    }
    check!(ur5, 1, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21);
    check!(panda, 2, 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21);
    check!(scara, 3, 1 2 3 4 5 6 7 8 9);
}
