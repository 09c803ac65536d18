//! Tests of the general law: the paper's arm against `crate::control`'s closed forms,
//! identities of (16), (17), (23)-(26) on the 3-DOF robots, θ̈r against finite differences,
//! and closed loops with the chain plant (forward dynamics).

use std::path::Path;

use nalgebra::{SMatrix, SVector, Vector2, Vector3, Vector4};

use super::*;
use crate::chain::dynamics::{coriolis_matrix, forward_dynamics, generalized_gravity};
use crate::chain::kinematics::{kinematic_regressor, task_position};
use crate::chain::urdf::chain_from_file;
use crate::chain::Task;
use crate::control::{self, Estimates, Gains, Measurement};
use crate::robot::{self, ArmGeometry};
use crate::robust::Robustness;
use crate::test_rng::Rng;
use crate::trajectory::Circle;

const SAMPLES: usize = 200;
const LAWS: [Law; 3] = [
    Law::Proposed,
    Law::TransposeJacobian,
    Law::NoActuatorAdaptation,
];

fn chain<const N: usize>(file: &str, tip: &str, task: Task) -> Chain<N> {
    chain_from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file),
        tip,
        task,
    )
    .unwrap()
}
fn paper() -> Chain<2> {
    chain("planar_2r_paper.urdf", "tool", Task::Xy)
}
fn puma() -> Chain<3> {
    chain("puma560_3dof.urdf", "wrist", Task::Xyz)
}
fn scara() -> Chain<3> {
    chain("scara_3dof.urdf", "tool", Task::Xyz)
}

fn close<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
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

/// The general parameters of the paper's arm for the paper's ϕk, ϕd: d_1 = [ϕk1, 0, 0],
/// d_2 = [ϕk2, ϕk3, 0]; Izz1 = a1 - a2, Izz2 = a2, (m cx)2 = a3 / l1, (m cy)2 = -a4 / l1
/// (the inverse of the 4 x 20 map of docs/chain.md with m2 = 0; l1 the nominal 0.31 m).
fn general_estimates(est: &Estimates) -> RobotEstimates<2> {
    let l1 = 0.31;
    let mut phi_k = Offsets::<2>::zeros();
    phi_k[(0, 0)] = est.phi_k[0];
    phi_k[(0, 1)] = est.phi_k[1];
    phi_k[(1, 1)] = est.phi_k[2];
    let mut phi_d = DynamicParameters::<2>::zeros();
    let a = est.phi_d;
    phi_d[(9, 0)] = a[0] - a[1];
    phi_d[(9, 1)] = a[1];
    phi_d[(1, 1)] = a[2] / l1;
    phi_d[(2, 1)] = -a[3] / l1;
    RobotEstimates {
        phi_k,
        phi_d,
        phi_a: est.phi_a,
    }
}

/// The 4 x 20 map T (docs/chain.md) as a function of the general ϕd (columns per body).
fn paper_map(phi_d: &DynamicParameters<2>) -> Vector4<f64> {
    let l1 = 0.31;
    Vector4::new(
        phi_d[(9, 0)] + l1 * l1 * phi_d[(0, 1)] + phi_d[(9, 1)],
        phi_d[(9, 1)],
        l1 * phi_d[(1, 1)],
        -l1 * phi_d[(2, 1)],
    )
}

fn general_gains(g: &Gains, rng: &mut Rng) -> RobotGains<2> {
    let mut gamma_k = Offsets::<2>::zeros();
    gamma_k[(0, 0)] = g.gamma_k[0];
    gamma_k[(0, 1)] = g.gamma_k[1];
    gamma_k[(1, 1)] = g.gamma_k[2];
    RobotGains {
        alpha: g.alpha,
        phi: g.phi,
        kr: g.kr,
        k: g.k,
        kv: g.kv,
        kp: g.kp,
        gamma_k,
        gamma_d: DynamicParameters::<2>::from_fn(|_, _| rng.uniform(0.001, 0.1)),
        gamma_a: g.gamma_a,
    }
}

#[test]
fn paper_arm_structure() {
    let c = paper();
    let law = RobotLaw::new(&c);
    // ϕk = joint2.x, tool.x, tool.y.
    let mask = law.kinematic;
    assert_eq!(
        mask.iter().filter(|&&a| a).count(),
        3,
        "kinematic mask {mask}"
    );
    assert!(mask[(0, 0)] && mask[(0, 1)] && mask[(1, 1)]);
    // ϕd: the paper's a1..a4 depend on Izz1, m2, (m cx)2, (m cy)2, Izz2 (horizontal arm,
    // vertical axes: the other 15 columns vanish), with 4 base parameters.
    let s = dynamic_structure(&c, 24);
    let active: Vec<(usize, usize)> = (0..2)
        .flat_map(|b| (0..10).map(move |r| (r, b)))
        .filter(|&(r, b)| s.active[(r, b)])
        .collect();
    assert_eq!(active, [(9, 0), (0, 1), (1, 1), (2, 1), (9, 1)]);
    assert_eq!(s.base_parameters, 4);
}

#[test]
fn paper_arm_equals_the_closed_forms() {
    let c = paper();
    let law = RobotLaw::new(&c);
    let phi_k_true = ArmGeometry::paper().phi_k();
    let mut rng = Rng(0x5EED_0012);
    let mut robust_cases = 0;
    for n in 0..SAMPLES {
        let theta = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(0.4, 2.4));
        let theta_dot = rng.vec2(3.0);
        let meas = Measurement {
            theta,
            theta_dot,
            x: robot::forward_kinematics(&theta, &phi_k_true),
            x_dot: robot::jacobian(&theta, &phi_k_true) * theta_dot,
        };
        let est = Estimates {
            phi_k: phi_k_true.map(|v| v * rng.uniform(0.6, 1.4)),
            phi_d: rng.vec4(1.0),
            phi_a: rng.vec2(20.0),
        };
        let t = rng.uniform(0.0, 20.0);
        let desired = Circle::paper().sample(t);
        let mut gains = Gains::paper_case_1();
        gains.kr = Vector2::new(rng.uniform(0.5, 5.0), rng.uniform(0.5, 5.0));
        gains.k = Vector2::new(rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0));
        gains.kv = Vector2::new(rng.uniform(0.5, 5.0), rng.uniform(0.5, 5.0));
        gains.kp = Vector2::new(rng.uniform(0.5, 15.0), rng.uniform(0.5, 15.0));
        gains.gamma_a = Vector2::new(rng.uniform(0.0, 0.1), rng.uniform(0.0, 0.1));
        let general = general_gains(&gains, &mut rng);
        // Half of the cases with the robust options on (a current limit that sometimes
        // binds, a box the estimate sits on the edge of).
        let (robust, general_robust) = if n % 2 == 0 {
            (Robustness::off(), RobotRobustness::<2>::off())
        } else {
            let u_max = Vector2::new(rng.uniform(1.0, 60.0), rng.uniform(1.0, 60.0));
            let lo = est.phi_k - Vector3::new(0.0, 0.01, 0.02);
            let hi = est.phi_k + Vector3::new(0.02, 0.0, 0.01);
            let mut g = RobotRobustness::<2>::off();
            g.u_max = u_max;
            for (i, (r, col)) in [(0, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                g.phi_k_min[(r, col)] = lo[i];
                g.phi_k_max[(r, col)] = hi[i];
            }
            robust_cases += 1;
            // The remedies of issue 18 on: a floor of |det Ĵ| around its value here
            // (active in about half of these cases), a normalisation c in [0, 1] s².
            let det = robot::jacobian(&theta, &est.phi_k).determinant().abs();
            let floor = det * rng.uniform(0.5, 1.5);
            let c = rng.uniform(0.0, 1.0);
            g.det_j_hat_min = floor;
            g.kinematic_normalisation = c;
            (
                Robustness {
                    u_max,
                    phi_k_min: lo,
                    phi_k_max: hi,
                    ..Robustness::off()
                }
                .with_kinematic_remedies(floor, c),
                g,
            )
        };
        // The general circle with axes e1, e2 is the paper's.
        let circle = TaskCircle::<2> {
            center: Vector2::new(0.33, 0.41),
            radius: 0.1,
            rate: 3.0,
            phase: 0.54,
            axis_a: Vector2::new(1.0, 0.0),
            axis_b: Vector2::new(0.0, 1.0),
        }
        .sample(t);
        close(&circle.x, &desired.x, 1e-15, "xd");
        close(&circle.x_dot, &desired.x_dot, 1e-15, "xd_dot");
        close(&circle.x_ddot, &desired.x_ddot, 1e-15, "xd_ddot");
        let gest = general_estimates(&est);
        let gmeas = RobotMeasurement {
            theta,
            theta_dot,
            x: meas.x,
            x_dot: meas.x_dot,
        };
        for l in LAWS {
            let p = control::evaluate_robust(l, &gains, &robust, &est, &meas, &desired, 1e-9);
            let g = law.evaluate(l, &general, &general_robust, &gest, &gmeas, &circle, 1e-9);
            let what = format!("{l:?}, case {n}");
            assert_eq!(p.jacobian_damped, g.jacobian_damped, "{what}");
            assert_eq!(p.saturated, g.saturated, "{what}");
            close(&g.u, &p.u, 1e-12, &format!("u, {what}"));
            close(&g.sliding, &p.sliding, 1e-12, "s");
            close(&g.theta_dot_r, &p.theta_dot_r, 1e-12, "θ̇r");
            close(&g.theta_ddot_r, &p.theta_ddot_r, 1e-12, "θ̈r");
            close(&g.delta_o, &p.delta_o, 1e-12, "δo");
            close(&g.task_error, &p.task_error, 1e-15, "Δx");
            close(&g.rates.phi_a, &p.rates.phi_a, 1e-12, "ϕ̂a rate");
            let k_rate = Vector3::new(
                g.rates.phi_k[(0, 0)],
                g.rates.phi_k[(0, 1)],
                g.rates.phi_k[(1, 1)],
            );
            close(&k_rate, &p.rates.phi_k, 1e-12, "ϕ̂k rate");
            assert_eq!(
                g.rates.phi_k.iter().filter(|v| **v != 0.0).count(),
                k_rate.iter().filter(|v| **v != 0.0).count(),
                "inactive offsets are not adapted"
            );
            // (25): the general rate is -Γd Ydᵀ s with Yd = Yd,paper T, i.e.
            // -Γd Tᵀ (Yd,paperᵀ s), and Yd,paperᵀ s = -(paper rate) / Γd,paper.
            let yp_s = -p.rates.phi_d.component_div(&gains.gamma_d);
            if !p.saturated {
                let mut expected = DynamicParameters::<2>::zeros();
                let l1 = 0.31;
                expected[(9, 0)] = yp_s[0];
                expected[(0, 1)] = l1 * l1 * yp_s[0];
                expected[(9, 1)] = yp_s[0] + yp_s[1];
                expected[(1, 1)] = l1 * yp_s[2];
                expected[(2, 1)] = -l1 * yp_s[3];
                close(
                    &g.rates.phi_d,
                    &(-general.gamma_d.component_mul(&expected)),
                    1e-12,
                    "ϕ̂d rate",
                );
            } else {
                assert_eq!(g.rates.phi_d, DynamicParameters::<2>::zeros());
            }
        }
        // The map back: T of the general estimate is the paper's.
        close(&paper_map(&gest.phi_d), &est.phi_d, 1e-15, "T ϕd");
    }
    assert!(robust_cases > 0);
}

/// A random state of a 3-DOF robot away from singularities of the true and estimated J.
struct Case3 {
    est: RobotEstimates<3>,
    meas: RobotMeasurement<3>,
    circle: TaskCircle<3>,
    t: f64,
}

fn random_case3(c: &Chain<3>, rng: &mut Rng, home: &SVector<f64, 3>) -> Case3 {
    let law = RobotLaw::new(c);
    loop {
        let theta = home + SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-0.4, 0.4));
        let theta_dot = SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let mut data = ChainData::default();
        forward_kinematics(c, &mut data, &theta);
        let j = jacobian(&data);
        let mut est = RobotEstimates::nominal(c);
        est.phi_k = est.phi_k.zip_map(&law.kinematic, |v, a| {
            if a {
                v * rng.uniform(0.8, 1.2)
            } else {
                0.0
            }
        });
        est.phi_d = est.phi_d.map(|v| v * rng.uniform(0.5, 1.5));
        est.phi_a = SVector::from_fn(|_, _| rng.uniform(-0.5, 0.5));
        let placed = with_offsets(c, &data, &est.phi_k);
        if determinant(&j).abs() < 1e-3 || determinant(&jacobian(&placed)).abs() < 1e-3 {
            continue;
        }
        let x = task_position(&data);
        let a = Vector3::new(1.0, 0.0, 0.0);
        let b = Vector3::new(0.0, 0.8, 0.6); // a plane tilted by 37° about x
        return Case3 {
            est,
            meas: RobotMeasurement {
                theta,
                theta_dot,
                x,
                x_dot: j * theta_dot,
            },
            circle: TaskCircle {
                center: x + SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-0.05, 0.05)),
                radius: 0.05,
                rate: rng.uniform(0.5, 2.0),
                phase: rng.uniform(-3.0, 3.0),
                axis_a: a,
                axis_b: b,
            },
            t: rng.uniform(0.0, 10.0),
        };
    }
}

fn identities_3dof(c: &Chain<3>, seed: u64) {
    let law = RobotLaw::new(c);
    let structure = dynamic_structure(c, 24);
    let gains = RobotGains::for_chain(c, &structure, &GainRule::DEFAULT, 0.1);
    gains.validate(&law.kinematic, &law.dynamic).unwrap();
    let robust = RobotRobustness::<3>::off();
    let home = home_configuration(c);
    let mut rng = Rng(seed);
    let p = c.kinematic_parameters.len();
    for _ in 0..SAMPLES {
        let case = random_case3(c, &mut rng, &home);
        let des = case.circle.sample(case.t);
        let out = law.evaluate(
            Law::Proposed,
            &gains,
            &robust,
            &case.est,
            &case.meas,
            &des,
            1e-9,
        );
        assert!(!out.jacobian_damped);
        // (16): Ĵ θ̇r = ẋr, Ĵ the Jacobian of the chain with offsets ϕ̂k.
        let active: Vec<f64> = c
            .kinematic_parameters
            .iter()
            .map(|k| case.est.phi_k[(k.component, k.offset - 1)])
            .collect();
        let c_hat = c.with_phi_k(&active);
        let mut d_hat = ChainData::default();
        forward_kinematics(&c_hat, &mut d_hat, &case.meas.theta);
        let xr_dot = des.x_dot - gains.alpha * (case.meas.x - des.x);
        close(
            &(jacobian(&d_hat) * out.theta_dot_r),
            &xr_dot,
            1e-12,
            "Ĵ θ̇r = ẋr",
        );
        // (24) against the kinematic regressor of src/chain (P columns, active order).
        let mut d = ChainData::default();
        forward_kinematics(c, &mut d, &case.meas.theta);
        let e = gains.phi * out.task_velocity_error + out.task_error;
        let yk_e: Vec<f64> = match p {
            3 => (kinematic_regressor::<3, 3>(c, &d, &out.theta_dot_r).transpose() * e)
                .as_slice()
                .to_vec(),
            4 => (kinematic_regressor::<3, 4>(c, &d, &out.theta_dot_r).transpose() * e)
                .as_slice()
                .to_vec(),
            _ => unreachable!(),
        };
        for (i, k) in c.kinematic_parameters.iter().enumerate() {
            let (r, col) = (k.component, k.offset - 1);
            let expected = gains.gamma_k[(r, col)] * yk_e[i];
            let got = out.rates.phi_k[(r, col)];
            assert!(
                (got - expected).abs() <= 1e-12 * (1.0 + expected.abs()),
                "{got} vs {expected}"
            );
        }
        let total_active = out.rates.phi_k.iter().filter(|v| **v != 0.0).count();
        assert!(total_active <= p);
        // (23), (25): Yd ϕ̂d = M̂ θ̈r + Ĉ θ̇r + ĝ of the nominal geometry with inertias ϕ̂d.
        let bodies: [[f64; 10]; 3] =
            std::array::from_fn(|b| std::array::from_fn(|r| case.est.phi_d[(r, b)]));
        let c_d = c.with_phi_d(&bodies);
        let m = crba(&c_d, &d);
        let cm = coriolis_matrix(&c_d, &d, &case.meas.theta_dot);
        let g = generalized_gravity(&c_d, &d);
        // The friction term D̂ θ̇r of the joints with a declared damping (none on the PUMA).
        let friction = SVector::<f64, 3>::from_fn(|b, _| {
            if c.joints[b].damping > 0.0 {
                case.est.phi_d[(FRICTION_ROW, b)] * out.theta_dot_r[b]
            } else {
                0.0
            }
        });
        let yd_phi = m * out.theta_ddot_r + cm * out.theta_dot_r + g + friction;
        close(
            &out.delta_o,
            &(gains.kr.component_mul(&out.sliding) - yd_phi),
            1e-11,
            "δo = Kr s - Yd ϕ̂d",
        );
        // (22) = -K⁻¹ diag(1 - ϕ̂a) δo; (26).
        close(
            &out.u,
            &(-(SVector::<f64, 3>::repeat(1.0) - case.est.phi_a)
                .component_mul(&out.delta_o)
                .component_div(&gains.k)),
            1e-12,
            "u (22)",
        );
        close(
            &out.rates.phi_a,
            &(-gains
                .gamma_a
                .component_mul(&out.delta_o.component_mul(&out.sliding))),
            1e-12,
            "ϕ̂a rate",
        );
        // (25) through a contraction: the rate is -Γd Ydᵀ s on the active entries, so
        // Σ_active (rate / -Γd) ϕ̂d = sᵀ Yd ϕ̂d (the inactive columns of Yd vanish).
        let contraction: f64 = (0..3)
            .flat_map(|b| (0..DYNAMIC_ROWS).map(move |r| (r, b)))
            .filter(|&(r, b)| gains.gamma_d[(r, b)] > 0.0)
            .map(|(r, b)| -out.rates.phi_d[(r, b)] / gains.gamma_d[(r, b)] * case.est.phi_d[(r, b)])
            .sum();
        let s_yd_phi = out.sliding.dot(&yd_phi);
        assert!(
            (contraction - s_yd_phi).abs() <= 1e-10 * (1.0 + s_yd_phi.abs()),
            "{contraction} vs {s_yd_phi}"
        );
    }
}

#[test]
fn puma_identities() {
    identities_3dof(&puma(), 31);
}

#[test]
fn scara_identities() {
    identities_3dof(&scara(), 32);
}

/// θ̈r of (17) is the time derivative of θ̇r(t) = Ĵ(θ(t); ϕ̂k(t))⁻¹ (ẋd(t) - α(x(t) - xd(t)))
/// along a consistent motion: θ(τ) = θ + τ θ̇, ϕ̂k(τ) = ϕ̂k + τ ϕ̂̇k, x(τ) from the true
/// kinematics, the desired state at t + τ. Central differences, every law (they share θ̈r).
fn reference_acceleration_is_derivative(c: &Chain<3>, seed: u64) {
    let law = RobotLaw::new(c);
    let structure = dynamic_structure(c, 24);
    let gains = RobotGains::for_chain(c, &structure, &GainRule::DEFAULT, 0.1);
    let robust = RobotRobustness::<3>::off();
    let home = home_configuration(c);
    let mut rng = Rng(seed);
    let eps = 1e-6;
    for _ in 0..SAMPLES {
        let case = random_case3(c, &mut rng, &home);
        let at = |tau: f64, rate: &Offsets<3>| {
            let theta = case.meas.theta + tau * case.meas.theta_dot;
            let mut d = ChainData::default();
            forward_kinematics(c, &mut d, &theta);
            let meas = RobotMeasurement {
                theta,
                theta_dot: case.meas.theta_dot,
                x: task_position(&d),
                x_dot: jacobian(&d) * case.meas.theta_dot,
            };
            let mut est = case.est;
            est.phi_k += tau * rate;
            law.evaluate(
                Law::Proposed,
                &gains,
                &robust,
                &est,
                &meas,
                &case.circle.sample(case.t + tau),
                1e-9,
            )
        };
        let out0 = at(0.0, &Offsets::zeros());
        let rate = out0.rates.phi_k;
        let fd = (at(eps, &rate).theta_dot_r - at(-eps, &rate).theta_dot_r) / (2.0 * eps);
        close(&out0.theta_ddot_r, &fd, 1e-6, "θ̈r vs finite differences");
    }
}

#[test]
fn puma_reference_acceleration_is_derivative() {
    reference_acceleration_is_derivative(&puma(), 41);
}

#[test]
fn scara_reference_acceleration_is_derivative() {
    reference_acceleration_is_derivative(&scara(), 42);
}

#[test]
fn exact_estimates_on_the_reference_give_computed_torque() {
    // Exact d̂, ϕ̂d, Δx = 0, θ̇ = θ̇r: s = 0, no adaptation, and K u = M θ̈r + C θ̇r + g
    // (the chain's RNEA-independent CRBA/Christoffel/gravity), gravity included.
    let c = puma();
    let law = RobotLaw::new(&c);
    let structure = dynamic_structure(&c, 24);
    let gains = RobotGains::for_chain(&c, &structure, &GainRule::DEFAULT, 0.1);
    let home = home_configuration(&c);
    let mut rng = Rng(51);
    for _ in 0..SAMPLES {
        let theta = home + SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-0.3, 0.3));
        let mut d = ChainData::default();
        forward_kinematics(&c, &mut d, &theta);
        let j = jacobian(&d);
        let x = task_position(&d);
        let des = TaskDesired {
            x,
            x_dot: SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-0.3, 0.3)),
            x_ddot: SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-2.0, 2.0)),
        };
        let theta_dot = j.try_inverse().unwrap() * des.x_dot;
        let meas = RobotMeasurement {
            theta,
            theta_dot,
            x,
            x_dot: j * theta_dot,
        };
        let est = RobotEstimates::nominal(&c);
        for l in LAWS {
            let out = law.evaluate(l, &gains, &RobotRobustness::off(), &est, &meas, &des, 1e-9);
            assert!(out.sliding.amax() < 1e-12);
            assert!(out.rates.phi_k.amax() < 1e-12 && out.rates.phi_d.amax() < 1e-10);
            let tau = crba(&c, &d) * out.theta_ddot_r
                + coriolis_matrix(&c, &d, &theta_dot) * out.theta_dot_r
                + generalized_gravity(&c, &d);
            close(&gains.k.component_mul(&out.u), &tau, 1e-12, "K u = τ");
        }
    }
}

#[test]
fn inverse_or_damped_3x3() {
    let mut rng = Rng(61);
    for _ in 0..SAMPLES {
        let j = SMatrix::<f64, 3, 3>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        if determinant(&j).abs() > 1e-2 {
            let (inv, damped) = inverse_or_damped(&j, 1e-3);
            assert!(!damped);
            close(&(j * inv), &SMatrix::identity(), 1e-12, "J J⁻¹");
        }
        // Rank 1: the damped inverse equals Jᵀ(JJᵀ + λ²I)⁻¹ and is finite.
        let u = Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let r = u * Vector3::from_fn(|_, _| rng.uniform(-1.0, 1.0)).transpose();
        let (inv, damped) = inverse_or_damped(&r, 0.01);
        assert!(damped);
        let reference = r.transpose()
            * (r * r.transpose() + 0.01 * SMatrix::<f64, 3, 3>::identity())
                .try_inverse()
                .unwrap();
        close(&inv, &reference, 1e-10, "damped inverse");
    }
    for j in [
        SMatrix::<f64, 3, 3>::zeros(),
        SMatrix::<f64, 3, 3>::repeat(1e300),
        SMatrix::<f64, 3, 3>::repeat(f64::NAN),
    ] {
        for thr in [1e-6, 0.0, -1.0, f64::NAN] {
            let (inv, damped) = inverse_or_damped(&j, thr);
            assert!(
                damped && inv.iter().all(|v| v.is_finite()),
                "{j} {thr}: {inv}"
            );
        }
    }
}

/// Closed loop of the general law with the chain plant: M θ̈ + C θ̇ + g + D θ̇ = KT(t) u by
/// RK4 (forward dynamics of the true chain), u held over 4 substeps of the step h. The
/// estimates start from the description scaled (ϕ̂k by `k_scale`, ϕ̂d by `d_scale`), the
/// true arm is the description; KT switches at t_switch. Returns the largest |e| over the
/// run and the largest |e| over its last second (every sample must stay finite).
#[allow(clippy::too_many_arguments)]
fn closed_loop<const N: usize>(
    c: &Chain<N>,
    circle: &TaskCircle<N>,
    theta0: SVector<f64, N>,
    k_scale: f64,
    d_scale: f64,
    kt: [SVector<f64, N>; 2],
    t_switch: f64,
    t_end: f64,
    h: f64,
) -> (f64, f64) {
    let law = RobotLaw::new(c);
    let structure = dynamic_structure(c, 24);
    let gains = RobotGains::for_chain(
        c,
        &structure,
        &GainRule::DEFAULT,
        circle.radius * circle.rate,
    );
    let robust = RobotRobustness::<N>::off();
    let mut est = RobotEstimates::nominal(c);
    est.phi_k *= k_scale;
    est.phi_d *= d_scale;
    let mut theta = theta0;
    let mut theta_dot = SVector::<f64, N>::zeros();
    let accel = |q: &SVector<f64, N>, w: &SVector<f64, N>, tau: &SVector<f64, N>| {
        let mut d = ChainData::default();
        forward_kinematics(c, &mut d, q);
        forward_dynamics(c, &d, w, tau).expect("M positive definite")
    };
    let steps = (t_end / h).round() as usize;
    let sub = 4;
    let dt = h / sub as f64;
    let mut e0 = 0.0;
    let mut e_last = 0.0f64;
    for k in 0..=steps {
        let t = k as f64 * h;
        let mut d = ChainData::default();
        forward_kinematics(c, &mut d, &theta);
        let meas = RobotMeasurement {
            theta,
            theta_dot,
            x: task_position(&d),
            x_dot: jacobian(&d) * theta_dot,
        };
        let des = circle.sample(t);
        let err = (meas.x - des.x).norm();
        assert!(err.is_finite(), "diverged at t = {t}");
        e0 = f64::max(e0, err);
        if t >= t_end - 1.0 {
            e_last = e_last.max(err);
        }
        if k == steps {
            break;
        }
        let out = law.evaluate(Law::Proposed, &gains, &robust, &est, &meas, &des, 1e-6);
        advance_estimates(&mut est, &out.rates, h, &robust);
        let tau = if t < t_switch { kt[0] } else { kt[1] }.component_mul(&out.u);
        for _ in 0..sub {
            let (q, w) = (theta, theta_dot);
            let k1q = w;
            let k1w = accel(&q, &w, &tau);
            let k2q = w + 0.5 * dt * k1w;
            let k2w = accel(&(q + 0.5 * dt * k1q), &k2q, &tau);
            let k3q = w + 0.5 * dt * k2w;
            let k3w = accel(&(q + 0.5 * dt * k2q), &k3q, &tau);
            let k4q = w + dt * k3w;
            let k4w = accel(&(q + dt * k3q), &k4q, &tau);
            theta = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
            theta_dot = w + dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        }
    }
    (e0, e_last)
}

/// The default circle of a robot in the plane of `a`, `b`, and the home configuration.
fn default_circle_in<const N: usize>(
    c: &Chain<N>,
    a: SVector<f64, N>,
    b: SVector<f64, N>,
) -> (TaskCircle<N>, SVector<f64, N>) {
    (circle_through_home(c, a, b), home_configuration(c))
}

/// The closed loop of a robot: ϕ̂k(0) 20 % short, ϕ̂d(0) 50 % of the description, KT = K
/// then 1.5 K from 4 s, the default circle in the plane of `a`, `b`; the error must fall:
/// over the last second of 20 s below 40 % of its peak, and below the last second of 10 s.
fn converges<const N: usize>(c: &Chain<N>, a: SVector<f64, N>, b: SVector<f64, N>) {
    let (circle, home) = default_circle_in(c, a, b);
    let kt = [SVector::repeat(1.0), SVector::repeat(1.5)];
    let (peak, e10) = closed_loop(c, &circle, home, 0.8, 0.5, kt, 4.0, 10.0, 1e-3);
    let (peak20, e20) = closed_loop(c, &circle, home, 0.8, 0.5, kt, 4.0, 20.0, 1e-3);
    assert_eq!(peak, peak20, "the same run");
    assert!(
        peak > 0.05 * circle.radius,
        "the wrong estimates move the arm off: {peak}"
    );
    assert!(
        e20 < 0.4 * peak && e20 < e10,
        "max |e| = {peak}, over the last second of 10 s {e10}, of 20 s {e20}"
    );
}

#[test]
fn puma_closed_loop_converges_in_a_tilted_plane() {
    converges(
        &puma(),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 0.8, 0.6),
    );
}

#[test]
fn scara_closed_loop_converges_in_a_tilted_plane() {
    converges(
        &scara(),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 0.8, 0.6),
    );
}

#[test]
fn paper_arm_closed_loop_with_default_gains_converges() {
    converges(&paper(), Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0));
}

/// The closed loops for reporting (docs/robots.md):
/// `cargo test --release --lib chain::law::tests::report -- --ignored --nocapture`.
#[test]
#[ignore]
fn report_closed_loops() {
    let off = [SVector::repeat(1.0), SVector::repeat(1.5)];
    let tilted = (Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 0.8, 0.6));
    for t_end in [10.0, 20.0, 40.0] {
        let c = puma();
        let (circle, home) = default_circle_in(&c, tilted.0, tilted.1);
        let r = closed_loop(&c, &circle, home, 0.8, 0.5, off, 4.0, t_end, 1e-3);
        println!("PUMA 560 (3 joints), {t_end} s: max |e|, max |e| over the last second = {r:?}");
        let c = scara();
        let (circle, home) = default_circle_in(&c, tilted.0, tilted.1);
        let r = closed_loop(&c, &circle, home, 0.8, 0.5, off, 4.0, t_end, 1e-3);
        println!("SCARA, {t_end} s: {r:?}");
        let c = paper();
        let (circle, home) = default_circle_in(&c, Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0));
        let r = closed_loop(
            &c,
            &circle,
            home,
            0.8,
            0.5,
            [SVector::repeat(1.0), SVector::repeat(1.5)],
            4.0,
            t_end,
            1e-3,
        );
        println!("paper's 2R, {t_end} s: {r:?}");
    }
}

fn fast_regressor_equals_reference<const N: usize>(c: &Chain<N>, seed: u64) {
    use crate::chain::dynamics::dynamic_regressor;
    let mut rng = Rng(seed);
    for _ in 0..SAMPLES {
        let v = |rng: &mut Rng, r: f64| SVector::<f64, N>::from_fn(|_, _| rng.uniform(-r, r));
        let (q, qd, qd_r, qdd_r) = (
            v(&mut rng, 3.0),
            v(&mut rng, 3.0),
            v(&mut rng, 3.0),
            v(&mut rng, 10.0),
        );
        let mut d = ChainData::default();
        forward_kinematics(c, &mut d, &q);
        let a = dynamic_regressor(c, &d, &qd, &qd_r, &qdd_r);
        let b = dynamic_regressor_fast(c, &d, &qd, &qd_r, &qdd_r);
        for k in 0..N {
            close(&a[k], &b[k], 1e-13, "fast Yd block");
        }
    }
}

#[test]
fn fast_regressor_equals_the_reference_one() {
    fast_regressor_equals_reference(&paper(), 71);
    fast_regressor_equals_reference(&puma(), 72);
    fast_regressor_equals_reference(&scara(), 73);
}

/// The parameter structure of the robots for docs/robot-controller.md:
/// `cargo test --release --lib chain::law::tests::report_structure -- --ignored --nocapture`.
#[test]
#[ignore]
fn report_structure() {
    fn show<const N: usize>(name: &str, c: &Chain<N>) {
        let s = dynamic_structure(c, 24);
        let circle = default_circle(c);
        let g = RobotGains::for_chain(c, &s, &GainRule::DEFAULT, circle.radius * circle.rate);
        let names = c.phi_d_names();
        let active: Vec<&str> = (0..N)
            .flat_map(|b| (0..10).map(move |r| (r, b)))
            .filter(|&(r, b)| s.active[(r, b)])
            .map(|(r, b)| names[b * 10 + r].as_str())
            .collect();
        let friction: Vec<&str> = (0..N)
            .filter(|&b| s.active[(FRICTION_ROW, b)])
            .map(|b| c.joints[b].name.as_str())
            .collect();
        println!(
            "{name}: phi_k {} entries, phi_d {} active of {} ({}), friction of [{}], {} base \
             parameters; home {:?}, \
             reach {:.4} m, circle r = {:.4} m at {} rad/s; Kr {:?}, Kv {:.3}, Gamma_k {:.3}, \
             Gamma_a {:.4}",
            c.kinematic_parameters.len(),
            active.len(),
            10 * N,
            active.join(", "),
            friction.join(", "),
            s.base_parameters,
            home_configuration(c).as_slice(),
            reach(c),
            circle.radius,
            circle.rate,
            g.kr.as_slice(),
            g.kv[0],
            g.gamma_k.max(),
            g.gamma_a[0],
        );
    }
    show("planar_2r_paper", &paper());
    show("puma560_3dof", &puma());
    show("scara_3dof", &scara());
}

/// σmin of [`sigma_min`] against nalgebra's SVD, on random matrices and on ones built as
/// U diag(σ) Vᵀ with σmin down to 1e-9 σmax (near a singularity), to 1e-9 relative plus
/// 1e-14 σmax (the SVD's own accuracy is absolute, about ε σmax).
#[test]
fn sigma_min_equals_the_svd() {
    macro_rules! check {
        ($n:literal, $rng:expr) => {
            for k in 0..SAMPLES {
                let a = SMatrix::<f64, $n, $n>::from_fn(|_, _| $rng.uniform(-1.0, 1.0));
                let j = if k % 2 == 0 {
                    a
                } else {
                    // orthogonal factors from QR, singular values 1, 2, .. and 10^-(k % 10)
                    let u = a.qr().q();
                    let v = SMatrix::<f64, $n, $n>::from_fn(|_, _| $rng.uniform(-1.0, 1.0))
                        .qr()
                        .q();
                    let mut s = SMatrix::<f64, $n, $n>::zeros();
                    for i in 0..$n {
                        s[(i, i)] = if i == $n - 1 {
                            10f64.powi(-((k % 10) as i32))
                        } else {
                            1.0 + i as f64
                        };
                    }
                    u * s * v.transpose()
                };
                let sv = j.singular_values();
                let reference = sv.min();
                let ours = sigma_min(&j);
                assert!(
                    (ours - reference).abs() <= 1e-9 * reference + 1e-14 * sv.max(),
                    "N = {}: {ours} vs {reference} for {j}",
                    $n
                );
            }
        };
    }
    let mut rng = Rng(0x5EED_0018);
    check!(1, rng);
    check!(2, rng);
    check!(3, rng);
    assert_eq!(sigma_min(&SMatrix::<f64, 3, 3>::zeros()), 0.0);
}

/// The PUMA with a viscous friction declared on its second joint only (a subset: the
/// friction column exists for that joint alone).
fn puma_damped_shoulder() -> Chain<3> {
    let mut c = puma();
    c.joints[1].damping = 0.7;
    c
}

#[test]
fn friction_is_adapted_where_the_description_declares_it() {
    let row = |law: &RobotLaw<3>| [0, 1, 2].map(|b| law.dynamic[(FRICTION_ROW, b)]);
    assert_eq!(row(&RobotLaw::new(&puma())), [false; 3]);
    assert_eq!(row(&RobotLaw::new(&scara())), [true; 3]);
    assert_eq!(
        row(&RobotLaw::new(&puma_damped_shoulder())),
        [false, true, false]
    );
    let paper_law = RobotLaw::new(&paper());
    assert!((0..2).all(|b| !paper_law.dynamic[(FRICTION_ROW, b)]));
    // Its start is the declared damping; its gain the rule's γd d² / M_ref (> 0, valid).
    let c = scara();
    let s = dynamic_structure(&c, 24);
    let g = RobotGains::for_chain(&c, &s, &GainRule::DEFAULT, 0.1);
    g.validate(&RobotLaw::new(&c).kinematic, &s.active).unwrap();
    let est = RobotEstimates::nominal(&c);
    for b in 0..3 {
        assert_eq!(est.phi_d[(FRICTION_ROW, b)], c.joints[b].damping);
        assert!(g.gamma_d[(FRICTION_ROW, b)] > 0.0);
    }
    // The friction columns are independent of the inertial ones: each adds a base
    // parameter.
    assert_eq!(
        dynamic_structure(&puma_damped_shoulder(), 24).base_parameters,
        dynamic_structure(&puma(), 24).base_parameters + 1
    );
}

/// Yd(θ, θ̇, θ̇, θ̈) ϕd = τ along the plant's own motion: θ̈ = forward_dynamics(τ) of the
/// chain (CRBA, Newton-Euler bias, D θ̇, Cholesky), ϕd the description's dynamic
/// parameters with its damping, the law's regressor (the Slotine-Li blocks and the
/// friction columns) at θ̇r = θ̇, θ̈r = θ̈. Without the friction columns Yd ϕd would miss
/// D θ̇. Also Ydᵀ s is the adjoint of Yd: sᵀ (Yd ϕ) = <Ydᵀ s, ϕ> for any ϕ.
fn regressor_matches_the_plant_with_friction(c: &Chain<3>, seed: u64) {
    use crate::adaptive::AdaptiveArm;
    let law = RobotLaw::new(c);
    let phi_d = RobotEstimates::nominal(c).phi_d;
    let phi_k = nominal_offsets(c);
    let mut rng = Rng(seed);
    let v = |rng: &mut Rng, r: f64| SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-r, r));
    let mut friction_share = 0.0f64;
    for _ in 0..SAMPLES {
        let (theta, theta_dot, tau) = (v(&mut rng, 2.0), v(&mut rng, 2.0), v(&mut rng, 20.0));
        let kin = law.kinematics(&theta, &phi_k);
        let qdd = forward_dynamics(c, &kin.nominal, &theta_dot, &tau).unwrap();
        let yd = law.dynamic_regressor(&kin, &theta_dot, &theta_dot, &qdd);
        let yd_phi = law.dynamic_regressor_times(&yd, &phi_d);
        close(&yd_phi, &tau, 1e-10, "Yd ϕd = τ");
        let friction = c.damping().component_mul(&theta_dot);
        friction_share = friction_share.max(friction.amax() / tau.amax());
        let s = v(&mut rng, 1.0);
        let any = DynamicParameters::<3>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let lhs = s.dot(&law.dynamic_regressor_times(&yd, &any));
        let rhs = law
            .dynamic_regressor_transpose_times(&yd, &s)
            .component_mul(&any)
            .sum();
        assert!(
            (lhs - rhs).abs() <= 1e-11 * (1.0 + lhs.abs()),
            "{lhs} vs {rhs}"
        );
    }
    // The check can fail: the friction is a visible part of τ.
    assert!(friction_share > 0.01, "{friction_share}");
}

#[test]
fn scara_regressor_with_friction_matches_the_plant() {
    regressor_matches_the_plant_with_friction(&scara(), 81);
}

#[test]
fn puma_regressor_with_friction_on_one_joint_matches_the_plant() {
    regressor_matches_the_plant_with_friction(&puma_damped_shoulder(), 82);
}

/// The closed loop's reason for the friction column (docs/robot-controller.md, "Joint
/// friction"): with exact estimates on the reference (s = 0, θ̇ = θ̇r), K u = M θ̈r + C θ̇r
/// + g + D θ̇r, the torque that keeps a damped arm on it.
#[test]
fn exact_estimates_compensate_the_friction() {
    let c = scara();
    let law = RobotLaw::new(&c);
    let structure = dynamic_structure(&c, 24);
    let gains = RobotGains::for_chain(&c, &structure, &GainRule::DEFAULT, 0.1);
    let home = home_configuration(&c);
    let mut rng = Rng(83);
    for _ in 0..SAMPLES {
        let theta = home + SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-0.3, 0.3));
        let mut d = ChainData::default();
        forward_kinematics(&c, &mut d, &theta);
        let j = jacobian(&d);
        if determinant(&j).abs() < 1e-3 {
            continue;
        }
        let x = task_position(&d);
        let des = TaskDesired {
            x,
            x_dot: SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-0.3, 0.3)),
            x_ddot: SVector::<f64, 3>::from_fn(|_, _| rng.uniform(-2.0, 2.0)),
        };
        let theta_dot = j.try_inverse().unwrap() * des.x_dot;
        let meas = RobotMeasurement {
            theta,
            theta_dot,
            x,
            x_dot: j * theta_dot,
        };
        let est = RobotEstimates::nominal(&c);
        let out = law.evaluate(
            Law::Proposed,
            &gains,
            &RobotRobustness::off(),
            &est,
            &meas,
            &des,
            1e-9,
        );
        assert!(out.sliding.amax() < 1e-12);
        let tau = crba(&c, &d) * out.theta_ddot_r
            + coriolis_matrix(&c, &d, &theta_dot) * out.theta_dot_r
            + generalized_gravity(&c, &d)
            + c.damping().component_mul(&out.theta_dot_r);
        close(
            &gains.k.component_mul(&out.u),
            &tau,
            1e-12,
            "K u = τ + D θ̇r",
        );
    }
}
