//! Tests of the chain algorithms: the paper's arm against today's closed forms
//! (src/robot.rs), finite differences, identities between the algorithms, and the errors.

#![allow(clippy::needless_range_loop)]

use std::path::{Path, PathBuf};

use nalgebra::{Matrix2, SMatrix, SVector, Vector2, Vector3, Vector4};

use super::dynamics::{
    bilinear_coefficients, coriolis_matrix, crba, dynamic_regressor, forward_dynamics,
    generalized_gravity, regressor_products, regressor_times_parameters, rnea, spatial_inertia,
};
use super::kinematics::{
    forward_kinematics, jacobian, jacobian_constant_part, jacobian_from_parameters,
    jacobian_time_derivative, kinematic_regressor, task_position, tip_jacobian,
    tip_jacobian_time_derivative,
};
use super::urdf::{chain_from_file, read_description_file};
use super::{Chain, ChainData, ChainError, InertialParameters, Task};
use crate::robot;
use crate::test_rng::Rng;

const SAMPLES: usize = 200;

fn path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn paper() -> Chain<2> {
    chain_from_file(&path("robots/planar_2r_paper.urdf"), "tool", Task::Xy).unwrap()
}
fn puma() -> Chain<3> {
    chain_from_file(&path("robots/puma560_3dof.urdf"), "wrist", Task::Xyz).unwrap()
}
fn scara() -> Chain<3> {
    chain_from_file(&path("robots/scara_3dof.urdf"), "tool", Task::Xyz).unwrap()
}

fn vec<const N: usize>(rng: &mut Rng, r: f64) -> SVector<f64, N> {
    SVector::from_fn(|_, _| rng.uniform(-r, r))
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

fn data_at<const N: usize>(chain: &Chain<N>, q: &SVector<f64, N>) -> ChainData<N> {
    let mut d = ChainData::default();
    forward_kinematics(chain, &mut d, q);
    d
}

/// The paper's ϕd = [a1, a2, a3, a4] as a linear map T of the general 20 (with l1 = d_1.x,
/// a constant of the nominal geometry): a1 = Izz1 + l1² m2 + Izz2, a2 = Izz2,
/// a3 = l1 (m cx)2, a4 = -l1 (m cy)2 (Izz about the joint axes, i.e. the body origins).
fn paper_map(l1: f64) -> SMatrix<f64, 4, 20> {
    let mut t = SMatrix::<f64, 4, 20>::zeros();
    t[(0, 9)] = 1.0;
    t[(0, 10)] = l1 * l1;
    t[(0, 19)] = 1.0;
    t[(1, 19)] = 1.0;
    t[(2, 11)] = l1;
    t[(3, 12)] = -l1;
    t
}

fn flat<const N: usize>(phi: &[InertialParameters; N]) -> Vec<f64> {
    phi.iter().flatten().copied().collect()
}

#[test]
fn paper_arm_has_the_papers_parameters() {
    let c = paper();
    assert_eq!(
        c.kinematic_parameters
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>(),
        ["joint2.x", "tool.x", "tool.y"]
    );
    let phi_k = Vector3::from_vec(c.phi_k());
    close(&phi_k, &robot::ArmGeometry::paper().phi_k(), 1e-15, "ϕk");
    let phi_d = SVector::<f64, 20>::from_vec(flat(&c.phi_d()));
    let a = paper_map(phi_k[0]) * phi_d;
    close(&a, &Vector4::from(robot::PAPER_PHI_D), 1e-15, "ϕd");
}

#[test]
fn paper_arm_equals_the_closed_forms() {
    let c = paper();
    let phi_k = Vector3::from_vec(c.phi_k());
    let t = paper_map(phi_k[0]);
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    for _ in 0..SAMPLES {
        let q: Vector2<f64> = vec(&mut rng, std::f64::consts::PI);
        let qd: Vector2<f64> = vec(&mut rng, 5.0);
        let (zeta, qd_r, qdd_r): (Vector2<f64>, Vector2<f64>, Vector2<f64>) =
            (vec(&mut rng, 3.0), vec(&mut rng, 5.0), vec(&mut rng, 50.0));
        let d = data_at(&c, &q);
        close(
            &task_position(&d),
            &robot::forward_kinematics(&q, &phi_k),
            1e-12,
            "x",
        );
        close(&jacobian(&d), &robot::jacobian(&q, &phi_k), 1e-12, "J");
        close(
            &jacobian_time_derivative(&d, &qd),
            &robot::jacobian_time_derivative(&q, &qd, &phi_k, &Vector3::zeros()),
            1e-12,
            "dJ/dt",
        );
        close(
            &kinematic_regressor::<2, 3>(&c, &d, &zeta),
            &robot::kinematic_regressor(&q, &zeta),
            1e-12,
            "Yk",
        );
        // Yd: the general 2 x 20 regressor equals the paper's 2 x 4 one times T, for any of
        // the 20 parameters a planar arm with vertical axes depends on.
        let blocks = dynamic_regressor(&c, &d, &qd, &qd_r, &qdd_r);
        let y = SMatrix::<f64, 2, 20>::from_fn(|r, col| blocks[col / 10][(r, col % 10)]);
        close(
            &y,
            &(robot::dynamic_regressor(&q, &qd, &qd_r, &qdd_r) * t),
            1e-12,
            "Yd",
        );
        let phi_d = Vector4::from(robot::PAPER_PHI_D);
        close(&crba(&c, &d), &robot::inertia(&q, &phi_d), 1e-12, "M");
        close(
            &coriolis_matrix(&c, &d, &qd),
            &robot::coriolis(&q, &qd, &phi_d),
            1e-12,
            "C",
        );
        close(&generalized_gravity(&c, &d), &Vector2::zeros(), 1e-12, "g");
    }
}

/// Every generic identity, on one robot.
fn check_identities<const N: usize, const P: usize>(c: &Chain<N>, seed: u64) {
    assert_eq!(c.kinematic_parameters.len(), P);
    let mut rng = Rng(seed);
    let h = 1e-6;
    let phi_d = c.phi_d();
    for _ in 0..SAMPLES {
        let q: SVector<f64, N> = vec(&mut rng, 2.5);
        let qd: SVector<f64, N> = vec(&mut rng, 3.0);
        let qdd: SVector<f64, N> = vec(&mut rng, 10.0);
        let zeta: SVector<f64, N> = vec(&mut rng, 2.0);
        let qd_r: SVector<f64, N> = vec(&mut rng, 3.0);
        let qdd_r: SVector<f64, N> = vec(&mut rng, 10.0);
        let d = data_at(c, &q);
        let at = |dq: SVector<f64, N>| data_at(c, &(q + dq));

        // J by central differences of the tip position, dJ/dt of J along θ̇.
        let fd_j = SMatrix::<f64, 3, N>::from_fn(|r, col| {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == col { h } else { 0.0 });
            (at(e).tip[r] - at(-e).tip[r]) / (2.0 * h)
        });
        close(&tip_jacobian(&d), &fd_j, 1e-8, "J vs finite differences");
        let fd_dj = (tip_jacobian(&at(qd * h)) - tip_jacobian(&at(-qd * h))) / (2.0 * h);
        close(
            &tip_jacobian_time_derivative(&d, &qd),
            &fd_dj,
            1e-7,
            "dJ/dt vs finite differences",
        );

        // Yk ϕk + J0 ζ = J ζ; Ĵ(ϕk) = J of the chain with those offsets.
        let phi_k = SVector::<f64, P>::from_vec(c.phi_k());
        let yk = kinematic_regressor::<N, P>(c, &d, &zeta);
        close(
            &(yk * phi_k + jacobian_constant_part(c, &d) * zeta),
            &(jacobian(&d) * zeta),
            1e-12,
            "Yk ϕk + J0 ζ = J ζ",
        );
        let other: SVector<f64, P> = phi_k.map(|v| v * rng.uniform(0.5, 1.5));
        let c_other = c.with_phi_k(other.as_slice());
        close(
            &jacobian_from_parameters(c, &d, &other),
            &jacobian(&data_at(&c_other, &q)),
            1e-12,
            "Ĵ(ϕk) = J of the chain with ϕk",
        );

        // M by CRBA = RNEA columns; C θ̇ + g = RNEA at θ̈ = 0; g = RNEA at rest.
        let m = crba(c, &d);
        let g = generalized_gravity(c, &d);
        let zero = SVector::<f64, N>::zeros();
        close(&g, &rnea(c, &q, &zero, &zero), 1e-12, "g = RNEA(θ, 0, 0)");
        let m_rnea = SMatrix::<f64, N, N>::from_fn(|r, col| {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == col { 1.0 } else { 0.0 });
            (rnea(c, &q, &zero, &e) - g)[r]
        });
        close(&m, &m_rnea, 1e-12, "M = RNEA columns");
        assert!(m.cholesky().is_some(), "M positive definite");
        let cm = coriolis_matrix(c, &d, &qd);
        close(&(cm * qd + g), &rnea(c, &q, &qd, &zero), 1e-12, "C θ̇ + g");

        // Ṁ - 2C skew-symmetric, Ṁ by central differences along θ̇.
        let m_dot = (crba(c, &at(qd * h)) - crba(c, &at(-qd * h))) / (2.0 * h);
        let n = m_dot - 2.0 * cm;
        close(&(n + n.transpose()), &SMatrix::zeros(), 1e-7, "Ṁ - 2C skew");
        // C is the Christoffel matrix: C_ij = Σ_k ½ (∂k Mij + ∂j Mik - ∂i Mjk) θ̇k.
        let dm: [SMatrix<f64, N, N>; N] = std::array::from_fn(|k| {
            let e = SVector::<f64, N>::from_fn(|i, _| if i == k { h } else { 0.0 });
            (crba(c, &at(e)) - crba(c, &at(-e))) / (2.0 * h)
        });
        let christoffel = SMatrix::<f64, N, N>::from_fn(|i, j| {
            (0..N)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum()
        });
        close(&cm, &christoffel, 1e-7, "C vs Christoffel symbols of M");

        // Yd ϕd = M θ̈r + C θ̇r + g, and = RNEA when θ̇r = θ̇, θ̈r = θ̈.
        let yd = dynamic_regressor(c, &d, &qd, &qd_r, &qdd_r);
        close(
            &regressor_times_parameters(&yd, &phi_d),
            &(m * qdd_r + cm * qd_r + g),
            1e-12,
            "Yd ϕd = M θ̈r + C θ̇r + g",
        );
        let yd_rnea = dynamic_regressor(c, &d, &qd, &qd, &qdd);
        close(
            &regressor_times_parameters(&yd_rnea, &phi_d),
            &rnea(c, &q, &qd, &qdd),
            1e-12,
            "Yd ϕd = RNEA",
        );

        // The law's products without Yd (issue 17): Yd ϕ̂d and Ydᵀ s from the blocks, for
        // parameters ϕ̂d other than the chain's and any s.
        let phi_hat: SMatrix<f64, 10, N> =
            SMatrix::from_fn(|k, b| phi_d[b][k] * rng.uniform(0.5, 1.5));
        let sliding = vec::<N>(&mut rng, 1.0);
        let (yd_phi_hat, yd_t_s) =
            regressor_products(c, &d, &qd, &qd_r, &qdd_r, &phi_hat, &sliding);
        let blocks_times_phi_hat: SVector<f64, N> = (0..N).map(|b| yd[b] * phi_hat.column(b)).sum();
        close(
            &yd_phi_hat,
            &blocks_times_phi_hat,
            1e-12,
            "Yd ϕ̂d without Yd",
        );
        let blocks_t_s = SMatrix::<f64, 10, N>::from_fn(|k, b| yd[b].column(k).dot(&sliding));
        close(&yd_t_s, &blocks_t_s, 1e-12, "Ydᵀ s without Yd");

        // Forward dynamics inverts RNEA + friction.
        let tau = rnea(c, &q, &qd, &qdd) + c.damping().component_mul(&qd);
        close(
            &forward_dynamics(c, &d, &qd, &tau).unwrap(),
            &qdd,
            1e-9,
            "forward dynamics",
        );
    }
}

#[test]
fn identities_paper_arm() {
    check_identities::<2, 3>(&paper(), 11);
}

#[test]
fn identities_puma() {
    check_identities::<3, 4>(&puma(), 12);
}

#[test]
fn identities_scara() {
    let c = scara();
    assert!(c.damping().iter().all(|&b| b > 0.0));
    check_identities::<3, 3>(&c, 13);
}

#[test]
fn bilinear_coefficients_give_the_spatial_inertia() {
    let mut rng = Rng(99);
    for _ in 0..100 {
        let p: InertialParameters = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
        let u: SVector<f64, 6> = vec(&mut rng, 1.0);
        let w: SVector<f64, 6> = vec(&mut rng, 1.0);
        let k = bilinear_coefficients(&u, &w);
        let lhs: f64 = k.iter().zip(&p).map(|(a, b)| a * b).sum();
        let rhs = u.dot(&(spatial_inertia(&p) * w));
        assert!((lhs - rhs).abs() < 1e-12, "{lhs} vs {rhs}");
    }
}

#[test]
fn fixed_links_are_merged_with_the_parallel_axis_theorem() {
    // The SCARA's tool (0.3 kg at z = 0.02 in the tool frame, 0.2 m below the quill frame)
    // is merged into the quill: mass, first moment and inertia about the quill origin.
    let c = scara();
    let quill = &c.bodies[2];
    assert!((quill.mass - 1.8).abs() < 1e-15);
    let c_tool = Vector3::new(0.0, 0.0, -0.18);
    let expected_h = 1.5 * Vector3::new(0.0, 0.0, -0.1) + 0.3 * c_tool;
    close(&quill.first_moment, &expected_h, 1e-15, "first moment");
    // Ixx about the quill origin: Σ (Ixx_com + m z²).
    let ixx = 0.006 + 1.5 * 0.01 + 0.0002 + 0.3 * 0.18 * 0.18;
    assert!((quill.inertia_origin[(0, 0)] - ixx).abs() < 1e-15);
    close(
        &c.tip_offset,
        &Vector3::new(0.0, 0.0, -0.2),
        0.0,
        "tip offset",
    );
    // The PUMA's tip offset composes two fixed joints.
    close(
        &puma().tip_offset,
        &Vector3::new(0.0203, 0.4318, 0.15005),
        1e-15,
        "PUMA tip offset",
    );
}

#[test]
fn planar_closed_form_inertia_is_physical() {
    // The paper's arm's M at θ2 = 0 from the URDF equals [[a1 + 2 a3, a2 + a3], [.., a2]].
    let c = paper();
    let d = data_at(&c, &Vector2::zeros());
    let [a1, a2, a3, _] = robot::PAPER_PHI_D;
    close(
        &crba(&c, &d),
        &Matrix2::new(a1 + 2.0 * a3, a2 + a3, a2 + a3, a2),
        1e-12,
        "M(0)",
    );
}

fn error_of(file: &str, tip: &str, task: Task) -> ChainError {
    read_description_file(&path(file), tip, task).unwrap_err()
}

#[test]
fn bad_descriptions_name_the_element() {
    let cases: [(&str, &str, Task, &str); 7] = [
        (
            "tests/urdf/malformed.urdf",
            "l1",
            Task::Xy,
            "malformed URDF",
        ),
        ("tests/urdf/loop.urdf", "link2", Task::Xy, "'link2'"),
        ("tests/urdf/spherical.urdf", "link2", Task::Xy, "'elbow'"),
        (
            "tests/urdf/redundant_3r_planar.urdf",
            "tip",
            Task::Xy,
            "'j3'",
        ),
        ("tests/urdf/zero_mass.urdf", "tip", Task::Xy, "'link2'"),
        ("tests/urdf/bad_inertia.urdf", "tip", Task::Xy, "'link2'"),
        (
            "robots/planar_2r_paper.urdf",
            "gripper",
            Task::Xy,
            "'gripper'",
        ),
    ];
    for (file, tip, task, needle) in cases {
        let e = error_of(file, tip, task);
        let text = e.to_string();
        assert!(text.contains(needle), "{file}: {text:?} lacks {needle}");
    }
    assert!(matches!(
        error_of("tests/urdf/loop.urdf", "link2", Task::Xy),
        ChainError::Loop { link } if link == "link2"
    ));
    assert!(matches!(
        error_of("tests/urdf/spherical.urdf", "link2", Task::Xy),
        ChainError::UnsupportedJoint { joint, kind } if joint == "elbow" && kind == "spherical"
    ));
    assert!(matches!(
        error_of("tests/urdf/redundant_3r_planar.urdf", "tip", Task::Xy),
        ChainError::DofMismatch { task: Some(Task::Xy), joints } if joints.len() == 3
    ));
    assert!(matches!(
        error_of("tests/urdf/zero_mass.urdf", "tip", Task::Xy),
        ChainError::ZeroMass { link } if link == "link2"
    ));
    assert!(matches!(
        error_of("tests/urdf/bad_inertia.urdf", "tip", Task::Xy),
        ChainError::InertiaNotPositiveDefinite { link, detail }
            if link == "link2" && detail.contains("izz = -0.01")
    ));
    assert!(matches!(
        error_of("robots/planar_2r_paper.urdf", "gripper", Task::Xy),
        ChainError::MissingTip { link } if link == "gripper"
    ));
    assert!(matches!(
        error_of("tests/urdf/malformed.urdf", "l1", Task::Xy),
        ChainError::MalformedXml { .. }
    ));
    // A moving joint beyond the tip (off the path: one joint left), the wrong task, the
    // wrong size, a missing file.
    assert!(matches!(
        error_of("robots/planar_2r_paper.urdf", "link1", Task::Xy),
        ChainError::DofMismatch { joints, .. } if joints == ["joint1"]
    ));
    assert!(matches!(
        error_of("robots/puma560_3dof.urdf", "wrist", Task::Xy),
        ChainError::DofMismatch { .. }
    ));
    assert!(matches!(
        chain_from_file::<2>(&path("robots/puma560_3dof.urdf"), "wrist", Task::Xyz),
        Err(ChainError::SizeMismatch {
            expected: 2,
            found: 3
        })
    ));
    assert!(matches!(
        error_of("robots/nonexistent.urdf", "tip", Task::Xy),
        ChainError::Io { .. }
    ));
    assert!(matches!(
        "xw".parse::<Task>(),
        Err(ChainError::UnknownTask { .. })
    ));
}

/// The `<limit>` elements of the robot descriptions, as their URDF texts state them.
#[test]
fn joint_limits_are_read_as_the_urdf_states_them() {
    let scara = scara();
    let limits: Vec<_> = scara.joints.iter().map(|j| j.limits).collect();
    assert_eq!(limits[0].position, Some((-2.9, 2.9)));
    assert_eq!(limits[1].effort, Some(30.0));
    assert_eq!(limits[2].position, Some((-0.2, 0.0)));
    assert_eq!(limits[2].velocity, Some(1.0));
    // A continuous joint has no position limits; an absent effort (read as 0) is none, and
    // so are lower = upper (both absent).
    let link = |name: &str| {
        format!(
            r#"<link name="{name}"><inertial><mass value="1"/><origin xyz="0.5 0 0"/>
            <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
        )
    };
    let xml = format!(
        r#"<robot name="c"><link name="base"/>{}{}<link name="tool"/>
      <joint name="j1" type="continuous"><parent link="base"/><child link="a1"/>
        <axis xyz="0 0 1"/><limit effort="0" velocity="3"/></joint>
      <joint name="j2" type="revolute"><parent link="a1"/><child link="a2"/>
        <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit effort="5" velocity="2"/></joint>
      <joint name="t" type="fixed"><parent link="a2"/><child link="tool"/>
        <origin xyz="1 0 0"/></joint></robot>"#,
        link("a1"),
        link("a2")
    );
    let d = super::urdf::read_description(&xml, "tool", Task::Xy).unwrap();
    assert_eq!(d.joints[0].limits.position, None);
    assert_eq!(d.joints[0].limits.effort, None);
    assert_eq!(d.joints[0].limits.velocity, Some(3.0));
    assert_eq!(d.joints[1].limits.position, None);
    assert_eq!(d.joints[1].limits.effort, Some(5.0));
}
