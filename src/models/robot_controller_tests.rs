//! Tests of the robot controller model: its interface for the robots in robots/, the
//! paper's arm against the paper's controller model step by step, the range checks, and
//! the FMU state's serialization.

use nalgebra::{Vector2, Vector3};

use super::*;
use crate::chain::Task;
use crate::fmi2::model::Category;
use crate::fmi2::variables::{check_table, VarSpec};
use crate::models::controller::{vars as paper_vars, Controller};
use crate::robot::{self, ArmGeometry};

struct NoLog(Vec<String>);

impl Log for NoLog {
    fn enabled(&self, _category: Category) -> bool {
        true
    }
    fn log(&mut self, _category: Category, message: &str) {
        self.0.push(message.to_string());
    }
}

fn resources(file: &str, tip: &str, task: Task, identifier: &str) -> RobotResources {
    RobotResources {
        identifier: identifier.into(),
        tip: tip.into(),
        task,
        urdf: std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("robots")
                .join(file),
        )
        .unwrap(),
        phi_k_uncertainty: crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
        sub_chain: Default::default(),
    }
}

fn paper() -> RobotResources {
    resources(
        "planar_2r_paper.urdf",
        "tool",
        Task::Xy,
        "Planar2RController",
    )
}
fn puma() -> RobotResources {
    resources("puma560_3dof.urdf", "wrist", Task::Xyz, "Puma3Controller")
}
fn scara() -> RobotResources {
    resources("scara_3dof.urdf", "tool", Task::Xyz, "Scara3Controller")
}

/// The number of elements of `name`: one array, or scalars `name[1]`, `name[2]`, ...
/// (joint-space quantities of an arm with revolute and prismatic joints).
fn len_of(info: &ModelInfo, name: &str) -> usize {
    match info.variables.iter().find(|v| v.name == name) {
        Some(v) => v.len,
        None => (1..)
            .take_while(|i| {
                info.variables
                    .iter()
                    .any(|v| v.name == format!("{name}[{i}]"))
            })
            .count(),
    }
}

fn var<'a>(info: &'a ModelInfo, name: &str) -> &'a VarSpec {
    info.variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

#[test]
fn interface_is_sized_by_the_robot() {
    for (robot, n, p, kinds) in [
        (paper(), 2, 3, [1, 2, 2]),
        (puma(), 3, 4, [0, 0, 0]),
        (scara(), 3, 3, [0, 0, 0]),
    ] {
        let info = if n == 2 {
            model_info::<2>(&robot).unwrap()
        } else {
            model_info::<3>(&robot).unwrap()
        };
        check_table(&info.variables, &info.enumerations).unwrap();
        assert_eq!(info.identifier, robot.identifier);
        for name in [
            "theta",
            "theta_dot",
            "u",
            "s",
            "Kr",
            "K",
            "Gamma_a",
            "phi_a_hat",
        ] {
            assert_eq!(len_of(&info, name), n, "{name}");
        }
        for name in [
            "x",
            "x_dot",
            "xd",
            "xd_dot",
            "xd_ddot",
            "e",
            "Kv",
            "Kp",
            "circle_center",
        ] {
            assert_eq!(var(&info, name).len, n, "{name} (m = n)");
        }
        for name in [
            "phi_k_hat",
            "phi_k_hat0",
            "Gamma_k",
            "phi_k_min",
            "phi_k_max",
        ] {
            assert_eq!(var(&info, name).len, p, "{name}");
        }
        // Every ϕk entry is named in the descriptions.
        let chain_names: Vec<String> = if n == 2 {
            robot
                .chain::<2>()
                .unwrap()
                .kinematic_parameters
                .iter()
                .map(|k| k.name.clone())
                .collect()
        } else {
            robot
                .chain::<3>()
                .unwrap()
                .kinematic_parameters
                .iter()
                .map(|k| k.name.clone())
                .collect()
        };
        for (i, name) in chain_names.iter().enumerate() {
            let d = &var(&info, "phi_k_hat").description;
            assert!(d.contains(&format!("[{}] {name}", i + 1)), "{d}");
        }
        if n == 2 {
            // The paper's arm: m2; (m cx)2, (m cy)2; Izz1, Izz2.
            for (kind, len) in ["mass", "first_moment", "inertia"].iter().zip(kinds) {
                assert_eq!(var(&info, &format!("phi_d_hat_{kind}")).len, len);
            }
            assert!(var(&info, "phi_d_hat_inertia")
                .description
                .contains("[1] link1.Izz, [2] link2.Izz"));
        }
        // Every Real has a unit (check_table: a known one) and every variable a description.
        assert!(info.variables.iter().all(|v| !v.description.is_empty()));
    }
    // The three robots' interfaces differ, so do their GUIDs.
    let g = [
        crate::fmi2::guid(&model_info::<2>(&paper()).unwrap()),
        crate::fmi2::guid(&model_info::<3>(&puma()).unwrap()),
        crate::fmi2::guid(&model_info::<3>(&scara()).unwrap()),
    ];
    assert!(g[0] != g[1] && g[1] != g[2]);
    // The SCARA's quill is prismatic: its joint-space elements carry m, N.s/m, N/A.
    let info = model_info::<3>(&scara()).unwrap();
    for (name, unit) in [
        ("theta[3]", "m"),
        ("theta_dot[3]", "m/s"),
        ("s[3]", "m/s"),
        ("Kr[3]", "N.s/m"),
        ("K[3]", "N/A"),
        ("theta[1]", "rad"),
        ("Kr[1]", "N.m.s/rad"),
    ] {
        assert_eq!(
            var(&info, name).kind,
            crate::fmi2::variables::Kind::Real { unit },
            "{name}"
        );
    }
    // model_info is what instantiate builds.
    let c = RobotController2::from_resources(&paper()).unwrap();
    assert_eq!(*c.info(), model_info::<2>(&paper()).unwrap());
}

/// Issue 22: the joints whose URDF declares `<dynamics damping>` get a friction entry of ϕ̂d
/// (the SCARA: every joint, the quill prismatic, so one scalar per entry with its unit; the
/// PUMA and the paper's arm: none, their interface has no damping variable), started at the
/// URDF's damping (read here from the URDF text), with a positive default gain; a zero
/// gain is refused naming the variable; a run adapts it.
#[test]
fn declared_joint_friction_is_a_dynamic_parameter() {
    for info in [
        model_info::<2>(&paper()).unwrap(),
        model_info::<3>(&puma()).unwrap(),
    ] {
        assert!(info.variables.iter().all(|v| !v.name.contains("damping")));
    }
    let urdf = scara().urdf;
    let declared: Vec<f64> = urdf
        .split("damping=\"")
        .skip(1)
        .map(|rest| rest.split('"').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(declared, [0.8, 0.5, 2.0]);
    let mut c = RobotController3::from_resources(&scara()).unwrap();
    let info = c.info();
    check_table(&info.variables, &info.enumerations).unwrap();
    for (name, units) in [
        ("phi_d_hat_damping", ["N.m.s/rad", "N.m.s/rad", "N.s/m"]),
        ("phi_d_hat0_damping", ["N.m.s/rad", "N.m.s/rad", "N.s/m"]),
        ("Gamma_d_damping", ["N.m.s2/rad3", "N.m.s2/rad3", "N.s2/m3"]),
    ] {
        assert_eq!(len_of(&info, name), 3, "{name}");
        for (i, unit) in units.iter().enumerate() {
            let v = var(&info, &format!("{name}[{}]", i + 1));
            assert_eq!(
                v.kind,
                crate::fmi2::variables::Kind::Real { unit },
                "{name}"
            );
        }
    }
    assert!(var(&info, "phi_d_hat_damping[3]")
        .description
        .contains("[1] axis1, [2] axis2, [3] quill"));
    let start = Store::from_start_values(&info.variables);
    let scalars = |store: &Store, name: &str| -> Vec<f64> {
        (1..=3)
            .map(|i| store.real(var(&info, &format!("{name}[{i}]")).vr))
            .collect()
    };
    assert_eq!(scalars(&start, "phi_d_hat0_damping"), declared);
    assert!(scalars(&start, "Gamma_d_damping").iter().all(|&g| g > 0.0));
    let mut log = NoLog(Vec::new());
    let mut store = start.clone();
    store.reals[var(&info, "Gamma_d_damping[2]").vr as usize] = 0.0;
    let e = c
        .clone()
        .exit_initialization(&mut store, 0.0, &mut log)
        .unwrap_err();
    assert!(e.starts_with("Gamma_d_damping[2] = 0"), "{e}");
    let mut store = start.clone();
    c.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    assert_eq!(scalars(&store, "phi_d_hat_damping"), declared);
    // A moving arm: θ̇ ≠ 0 (and θ̇r ≠ 0 once the circle starts) adapts d̂ by (25).
    for (i, w) in [0.3, -0.2, 0.05].into_iter().enumerate() {
        store.reals[var(&info, &format!("theta_dot[{}]", i + 1)).vr as usize] = w;
    }
    for k in 0..50 {
        c.do_step(&mut store, k as f64 * 1e-3, 1e-3, &mut log);
    }
    let d_hat = scalars(&store, "phi_d_hat_damping");
    assert!(d_hat.iter().all(|d| d.is_finite()));
    assert_ne!(d_hat, declared);
}

#[test]
fn wrong_descriptions_are_refused() {
    let e = model_info::<3>(&paper()).unwrap_err();
    assert!(e.contains('3') || e.contains('2'), "{e}");
    let mut bad = paper();
    bad.identifier = "9lives".into();
    assert!(model_info::<2>(&bad).unwrap_err().contains("identifier"));
    let e = RobotController2::instantiate(None).unwrap_err();
    assert!(e.contains("resources"), "{e}");
}

fn set(store: &mut Store, info: &ModelInfo, name: &str, values: &[f64]) {
    let v = var(info, name);
    assert!(
        values.len() == v.len,
        "{name}: {} values for {}",
        values.len(),
        v.len
    );
    for (i, &x) in values.iter().enumerate() {
        store.reals[v.vr as usize + i] = x;
    }
}

fn get(store: &Store, info: &ModelInfo, name: &str) -> Vec<f64> {
    let v = var(info, name);
    (0..v.len).map(|i| store.reals[v.vr as usize + i]).collect()
}

/// The paper's case 1 in the general controller: the same gains, ϕ̂k(0), ϕ̂a(0), circle,
/// ϕ̂d(0) = 0 and gravity 0; the dynamic adaptation gains tiny (the general law adapts five
/// inertial parameters whose map T to the paper's four cannot reproduce Γd = 0.001 I4:
/// T Γ Tᵀ is not diagonal), so that ϕ̂d stays 0 in both and everything else must agree.
#[test]
fn paper_arm_follows_the_paper_controller_step_by_step() {
    let general_robot = paper();
    let mut general = RobotController2::from_resources(&general_robot).unwrap();
    let info = general.info();
    let mut gs = Store::from_start_values(&info.variables);
    let mut paper_model = Controller::new();
    let mut ps = Store::from_start_values(&Controller::interface().variables);
    let tiny = 1e-300;
    for i in 0..4 {
        ps.reals[(paper_vars().gamma_d.vr + i) as usize] = tiny;
    }
    set(&mut gs, &info, "alpha", &[3.2]);
    set(&mut gs, &info, "phi", &[0.11]);
    set(&mut gs, &info, "Kr", &[3.5, 3.5]);
    set(&mut gs, &info, "K", &[0.8, 0.9]);
    set(&mut gs, &info, "Kv", &[3.5, 3.5]);
    set(&mut gs, &info, "Kp", &[11.2, 11.2]);
    set(&mut gs, &info, "Gamma_k", &[2.8, 2.8, 2.8]);
    set(&mut gs, &info, "Gamma_a", &[0.001, 0.001]);
    set(&mut gs, &info, "Gamma_d_mass", &[tiny]);
    set(&mut gs, &info, "Gamma_d_first_moment", &[tiny, tiny]);
    set(&mut gs, &info, "Gamma_d_inertia", &[tiny, tiny]);
    set(&mut gs, &info, "phi_k_hat0", &[0.26, 0.08, 0.07]);
    set(&mut gs, &info, "phi_d_hat0_mass", &[0.0]);
    set(&mut gs, &info, "phi_d_hat0_first_moment", &[0.0, 0.0]);
    set(&mut gs, &info, "phi_d_hat0_inertia", &[0.0, 0.0]);
    set(&mut gs, &info, "phi_a_hat0", &[-19.0, -16.0]);
    set(&mut gs, &info, "gravity", &[0.0, 0.0, 0.0]);
    // The generated controller's safe defaults off: the paper controller's defaults.
    set(&mut gs, &info, "u_max", &[f64::INFINITY; 2]);
    set(&mut gs, &info, "phi_k_min", &[f64::NEG_INFINITY; 3]);
    set(&mut gs, &info, "phi_k_max", &[f64::INFINITY; 3]);
    set(&mut gs, &info, "blend_time", &[0.0]);
    gs.integers[var(&info, "circle_center_source").vr as usize] = 2;
    // The circle through the start position (the paper's start is 0.65 m off its circle,
    // and the violent first 10 ms amplify rounding differences beyond any tolerance).
    let x0 = robot::forward_kinematics(
        &Vector2::new(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_6),
        &ArmGeometry::paper().phi_k(),
    );
    let center = x0 - 0.1 * Vector2::new(0.54f64.sin(), 0.54f64.cos());
    set(&mut gs, &info, "circle_center", center.as_slice());
    ps.set_vector(paper_vars().circle_center.vr, &center);
    set(&mut gs, &info, "circle_radius", &[0.1]);
    set(&mut gs, &info, "circle_rate", &[3.0]);
    set(&mut gs, &info, "circle_phase", &[0.54]);
    set(&mut gs, &info, "circle_axis_a", &[1.0, 0.0]);
    set(&mut gs, &info, "circle_axis_b", &[0.0, 1.0]);
    // Each controller in closed loop with its own copy of the paper's plant (RK4 of
    // M θ̈ + C θ̇ = KT u, true ϕk, ϕd, KT = diag(1.2, 1)), u held over the step.
    let phi_k = ArmGeometry::paper().phi_k();
    let phi_d = nalgebra::Vector4::from(robot::PAPER_PHI_D);
    let kt = Vector2::new(1.2, 1.0);
    let h = 1e-4;
    let plant_step = |theta: &mut Vector2<f64>, theta_dot: &mut Vector2<f64>, u: &Vector2<f64>| {
        let accel = |q: &Vector2<f64>, w: &Vector2<f64>| {
            robot::inertia(q, &phi_d).try_inverse().unwrap()
                * (kt.component_mul(u) - robot::coriolis(q, w, &phi_d) * w)
        };
        let (q, w) = (*theta, *theta_dot);
        let k1w = accel(&q, &w);
        let k2q = w + 0.5 * h * k1w;
        let k2w = accel(&(q + 0.5 * h * w), &k2q);
        let k3q = w + 0.5 * h * k2w;
        let k3w = accel(&(q + 0.5 * h * k2q), &k3q);
        let k4q = w + h * k3w;
        let k4w = accel(&(q + h * k3q), &k4q);
        *theta = q + h / 6.0 * (w + 2.0 * k2q + 2.0 * k3q + k4q);
        *theta_dot = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    };
    let measure = |theta: &Vector2<f64>, theta_dot: &Vector2<f64>| {
        [
            *theta,
            *theta_dot,
            robot::forward_kinematics(theta, &phi_k),
            robot::jacobian(theta, &phi_k) * theta_dot,
        ]
    };
    let mut log = NoLog(Vec::new());
    let mut worst = 0.0f64;
    for velocity_source in [1, 2] {
        for law in [1, 2, 3] {
            let mut gs = gs.clone();
            let mut ps = ps.clone();
            gs.integers[var(&info, "law").vr as usize] = law;
            ps.integers[paper_vars().law.vr as usize] = law;
            gs.integers[var(&info, "velocity_source").vr as usize] = velocity_source;
            ps.integers[paper_vars().velocity_source.vr as usize] = velocity_source;
            let start = Vector2::new(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_6);
            let (mut gq, mut gw) = (start, Vector2::zeros());
            let (mut pq, mut pw) = (start, Vector2::zeros());
            let put =
                |gs: &mut Store, ps: &mut Store, g: [Vector2<f64>; 4], p: [Vector2<f64>; 4]| {
                    for (i, (name, vr)) in [
                        ("theta", paper_vars().theta.vr),
                        ("theta_dot", paper_vars().theta_dot.vr),
                        ("x", paper_vars().x.vr),
                        ("x_dot", paper_vars().x_dot.vr),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        set(gs, &info, name, g[i].as_slice());
                        ps.set_vector(vr, &p[i]);
                    }
                };
            put(&mut gs, &mut ps, measure(&gq, &gw), measure(&pq, &pw));
            general.exit_initialization(&mut gs, 0.0, &mut log).unwrap();
            paper_model
                .exit_initialization(&mut ps, 0.0, &mut log)
                .unwrap();
            for k in 0..3000 {
                let t = k as f64 * h;
                put(&mut gs, &mut ps, measure(&gq, &gw), measure(&pq, &pw));
                assert_eq!(general.do_step(&mut gs, t, h, &mut log), StepOutcome::Ok);
                paper_model.do_step(&mut ps, t, h, &mut log);
                let pu: Vector2<f64> = ps.vector(paper_vars().u.vr);
                let gu = Vector2::from_column_slice(&get(&gs, &info, "u"));
                let pk: Vector3<f64> = ps.vector(paper_vars().phi_k_hat.vr);
                let gk = Vector3::from_column_slice(&get(&gs, &info, "phi_k_hat"));
                let pa: Vector2<f64> = ps.vector(paper_vars().phi_a_hat.vr);
                let ga = Vector2::from_column_slice(&get(&gs, &info, "phi_a_hat"));
                let dev = ((gu - pu).amax() / (1.0 + pu.amax()))
                    .max((gk - pk).amax())
                    .max((ga - pa).amax() / (1.0 + pa.amax()));
                worst = worst.max(dev);
                assert!(
                    dev <= 1e-11,
                    "law {law}, velocity source {velocity_source}, step {k}: u {gu} vs {pu}, \
                     phi_k_hat {gk} vs {pk}, phi_a_hat {ga} vs {pa}"
                );
                plant_step(&mut gq, &mut gw, &gu);
                plant_step(&mut pq, &mut pw, &pu);
            }
        }
    }
    println!("largest relative deviation of u, phi_k_hat, phi_a_hat: {worst:e}");
}

#[test]
fn bad_parameters_are_refused_at_exit_initialization() {
    let c = RobotController3::from_resources(&puma()).unwrap();
    let info = c.info();
    let start = Store::from_start_values(&info.variables);
    let mut log = NoLog(Vec::new());
    let mut ok = c.clone();
    ok.exit_initialization(&mut start.clone(), 0.0, &mut log)
        .unwrap();
    let cases: [(&str, usize, f64, &str); 11] = [
        ("Gamma_k", 2, -1.0, "Gamma_k[3]"),
        ("Kr", 0, 0.0, "Kr[1]"),
        ("alpha", 0, f64::NAN, "alpha"),
        ("phi", 0, 1.0, "alpha*phi"),
        ("circle_radius", 0, -0.1, "circle_radius"),
        ("u_max", 1, -1.0, "u_max[2]"),
        ("phi_k_min", 0, 10.0, "phi_k_max[1]"),
        ("phi_k_min", 0, 0.5, "phi_k_hat0[1]"),
        ("step_check_KT", 2, 0.0, "step_check_KT[3]"),
        ("gravity", 2, f64::INFINITY, "gravity[3]"),
        (
            "velocity_filter_time_constant",
            0,
            0.0,
            "velocity_filter_time_constant",
        ),
    ];
    for (name, i, value, expected) in cases {
        let mut store = start.clone();
        store.reals[var(&info, name).vr as usize + i] = value;
        let e = c
            .clone()
            .exit_initialization(&mut store, 0.0, &mut log)
            .unwrap_err();
        assert!(e.contains(expected), "{name}[{}] = {value}: {e}", i + 1);
    }
    let mut store = start.clone();
    store.reals[var(&info, "phi_k_min").vr as usize] = 10.0;
    store.reals[var(&info, "phi_k_max").vr as usize] = 20.0;
    let e = c
        .clone()
        .exit_initialization(&mut store, 0.0, &mut log)
        .unwrap_err();
    assert!(e.contains("phi_k_hat0[1]"), "{e}");
    let mut store = start.clone();
    store.reals[var(&info, "Gamma_d_inertia").vr as usize + 1] = 0.0;
    let e = c
        .clone()
        .exit_initialization(&mut store, 0.0, &mut log)
        .unwrap_err();
    assert!(e.starts_with("Gamma_d_inertia[2] = 0"), "{e}");
    let mut store = start.clone();
    let a = get(&start, &info, "circle_axis_a");
    set(
        &mut store,
        &info,
        "circle_axis_b",
        &[2.0 * a[0], 2.0 * a[1], 2.0 * a[2]],
    );
    let e = c
        .clone()
        .exit_initialization(&mut store, 0.0, &mut log)
        .unwrap_err();
    assert!(e.contains("linearly independent"), "{e}");
}

#[test]
fn serialized_state_restores_the_run() {
    let mut c = RobotController3::from_resources(&scara()).unwrap();
    let info = c.info();
    let mut store = Store::from_start_values(&info.variables);
    let mut log = NoLog(Vec::new());
    c.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    for k in 0..10 {
        c.do_step(&mut store, k as f64 * 1e-3, 1e-3, &mut log);
    }
    let bytes = serde_json::to_vec(&c).unwrap();
    let mut back: RobotController3 = serde_json::from_slice(&bytes).unwrap();
    back.restore_unserialized(&c);
    let mut store_back = store.clone();
    for k in 10..20 {
        c.do_step(&mut store, k as f64 * 1e-3, 1e-3, &mut log);
        back.do_step(&mut store_back, k as f64 * 1e-3, 1e-3, &mut log);
    }
    assert_eq!(store, store_back);
    // The default run moves: the estimates adapt, u is finite and non-zero.
    assert!(get(&store, &info, "u").iter().all(|u| u.is_finite()));
    assert!(
        get(&store, &info, "phi_k_hat")
            != get(
                &Store::from_start_values(&info.variables),
                &info,
                "phi_k_hat0"
            )
    );
}

/// Issue 22: the generated controller's defaults are the safe ones. u_max is the URDF's
/// effort over K (read here from the URDF text, not through the chain), the box is the
/// nominal offsets -/+ 30 %, the smooth start and the circle centred at the start are on,
/// the step-size check gives a finite bound above the default step at exit-init and warns
/// (once) at a step above it; the centre is the x measured at the first step.
#[test]
fn generated_defaults_are_the_safe_ones() {
    let r = puma();
    let c = RobotController3::from_resources(&r).unwrap();
    let info = c.info();
    let start = Store::from_start_values(&info.variables);
    let efforts: Vec<f64> = r
        .urdf
        .split("effort=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(efforts.len(), 3);
    let v = var(&info, "u_max");
    assert_eq!(&start.reals[v.vr as usize..v.vr as usize + 3], &efforts[..]);
    let k0 = var(&info, "phi_k_hat0");
    let lo = var(&info, "phi_k_min");
    let hi = var(&info, "phi_k_max");
    for i in 0..k0.len {
        let x = start.reals[k0.vr as usize + i];
        assert!((start.reals[lo.vr as usize + i] - (x - 0.3 * x.abs())).abs() < 1e-15);
        assert!((start.reals[hi.vr as usize + i] - (x + 0.3 * x.abs())).abs() < 1e-15);
    }
    assert_eq!(start.reals[var(&info, "blend_time").vr as usize], 1.0);
    assert_eq!(
        start.integers[var(&info, "circle_center_source").vr as usize],
        1
    );
    assert_eq!(start.integers[var(&info, "step_check").vr as usize], 2);
    assert_eq!(info.default_experiment.step_size, DEFAULT_STEP);
    let mut log = NoLog(Vec::new());
    let mut store = start.clone();
    // The arm measured elsewhere than the start values say (another pose of an arm 20 %
    // shorter than the nominal one, inside the box): the centre follows it.
    let (theta, measured) = true_arm_sample(&c, 0.8, [0.3, -0.2, 0.4]);
    set(&mut store, &info, "theta", theta.as_slice());
    set(&mut store, &info, "x", measured.as_slice());
    let measured = measured.as_slice().to_vec();
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    let bound = store.reals[var(&info, "step_bound").vr as usize];
    assert!(bound.is_finite() && bound > DEFAULT_STEP, "{bound}");
    assert_eq!(
        ctrl.do_step(&mut store, 0.0, DEFAULT_STEP, &mut log),
        StepOutcome::Ok
    );
    let circle = ctrl.config.unwrap().circle.unwrap();
    assert_eq!(circle.center.as_slice(), &measured[..]);
    assert_eq!(
        ctrl.config.unwrap().smooth_start.unwrap().start.as_slice(),
        &measured[..]
    );
    // A step above the bound: one warning in logStepSize, then no more.
    let long = 2.0 * bound;
    assert_eq!(
        ctrl.do_step(&mut store, DEFAULT_STEP, long, &mut log),
        StepOutcome::Warning
    );
    assert!(log
        .0
        .iter()
        .any(|m| m.contains("exceeds the estimated stability bound")));
    assert_eq!(
        ctrl.do_step(&mut store, DEFAULT_STEP + long, 3.0 * bound, &mut log),
        StepOutcome::Ok
    );
    // step_check = off: no bound, no warning.
    let mut store = start.clone();
    store.integers[var(&info, "step_check").vr as usize] = 1;
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    assert_eq!(
        store.reals[var(&info, "step_bound").vr as usize],
        f64::INFINITY
    );
    assert_eq!(
        ctrl.do_step(&mut store, 0.0, 1.0, &mut log),
        StepOutcome::Ok
    );
}

/// Issue 22 (issue 19 item 4): the controller reports, as a log line and not an error,
/// when its built-in circle leaves the description's joint limits (a circle three times
/// the reach cannot be followed), and once when a measured joint is beyond a limit.
#[test]
fn reference_outside_the_joint_limits_is_reported_not_refused() {
    let c = RobotController3::from_resources(&puma()).unwrap();
    let info = c.info();
    let start = Store::from_start_values(&info.variables);
    let mut log = NoLog(Vec::new());
    c.clone()
        .exit_initialization(&mut start.clone(), 0.0, &mut log)
        .unwrap();
    assert!(
        !log.0.iter().any(|m| m.contains("leaves the joint limits")),
        "the default circle is inside: {:?}",
        log.0
    );
    let mut store = start.clone();
    set(&mut store, &info, "circle_radius", &[3.0]);
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    assert!(log.0.iter().any(|m| m.contains("leaves the joint limits")));
    // theta[2] beyond the shoulder's lower limit (-1.9199 rad): one line, then no more.
    // (x the tip there, so that the first sample is a measurement and latches.)
    let theta = var(&info, "theta").vr as usize;
    store.reals[theta + 1] = -2.0;
    let beyond = SVector::<f64, 3>::from_column_slice(&store.reals[theta..theta + 3]);
    set(&mut store, &info, "x", tip_of(&c, 1.0, &beyond).as_slice());
    log.0.clear();
    for k in 0..3 {
        ctrl.do_step(&mut store, k as f64 * 1e-3, 1e-3, &mut log);
    }
    let notes = log
        .0
        .iter()
        .filter(|m| m.contains("at or beyond its limit"))
        .count();
    assert_eq!(notes, 1, "{:?}", log.0);
}

/// θ = home + `dtheta` and the tip x there of the arm whose offsets are the nominal ones
/// times `scale` (computed here from the chain, not by the controller's check).
fn true_arm_sample(
    c: &RobotController3,
    scale: f64,
    dtheta: [f64; 3],
) -> (SVector<f64, 3>, SVector<f64, 3>) {
    let theta = home_configuration(&c.robot().law.nominal) + SVector::<f64, 3>::from(dtheta);
    (theta, tip_of(c, scale, &theta))
}

/// The tip at `theta` of the arm whose offsets are the nominal ones times `scale`.
fn tip_of(c: &RobotController3, scale: f64, theta: &SVector<f64, 3>) -> SVector<f64, 3> {
    let nominal = &c.robot().law.nominal;
    let arm = nominal.with_phi_k(
        &nominal
            .phi_k()
            .iter()
            .map(|v| v * scale)
            .collect::<Vec<_>>(),
    );
    let mut data = ChainData::<3>::default();
    forward_kinematics(&arm, &mut data, theta);
    task_position(&data)
}

/// Issue 22: a master that starts every connection at 0 (fmpy's simulate_ssp) gives the
/// first step θ = 0, x = 0, which no arm inside the ϕ̂k box measures (the PUMA's tip at
/// θ = 0 is 1.03 m from the origin, the box allows 0.27 m: 0.3 x the offsets' lengths). The
/// controller holds u = 0 and the estimates, logs once, and latches the centre and the
/// smooth start at the first consistent sample; a sample that stays inconsistent is latched
/// after START_HOLD_MAX_STEPS steps with a warning; with the box off the first sample is
/// latched, as before the rule.
#[test]
fn zero_inputs_hold_the_start_until_the_measurement_is_consistent() {
    let c = RobotController3::from_resources(&puma()).unwrap();
    let info = c.info();
    let start = Store::from_start_values(&info.variables);
    let h = DEFAULT_STEP;
    let zero = [0.0; 3];
    let (theta, x) = true_arm_sample(&c, 0.8, [0.1, 0.2, -0.3]);
    // The tolerance is the box's: Σ_i ‖0.3 d_i‖ for the PUMA's offsets.
    let nominal = c.robot().law.nominal.clone();
    let tolerance: f64 = (1..=3).map(|i| 0.3 * nominal.offset(i).norm()).sum();

    let mut store = start.clone();
    let mut log = NoLog(Vec::new());
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    let config = ctrl.config.unwrap();
    assert!((config.start_tolerance.unwrap() - tolerance).abs() < 1e-12);
    let estimates = get(&store, &info, "phi_k_hat");
    log.0.clear();
    for k in 0..3 {
        set(&mut store, &info, "theta", &zero);
        set(&mut store, &info, "x", &zero);
        set(&mut store, &info, "u", &[1.0; 3]);
        let outcome = ctrl.do_step(&mut store, k as f64 * h, h, &mut log);
        assert_eq!(outcome, StepOutcome::Ok);
        assert_eq!(get(&store, &info, "u"), zero);
        assert_eq!(get(&store, &info, "phi_k_hat"), estimates);
        assert!(ctrl.config.unwrap().first_step_pending);
    }
    assert_eq!(log.0.len(), 1, "{:?}", log.0);
    assert!(log.0[0].contains("not yet a measurement"), "{}", log.0[0]);
    // A consistent sample at t = 3 h: latched there.
    set(&mut store, &info, "theta", theta.as_slice());
    set(&mut store, &info, "x", x.as_slice());
    assert_eq!(
        ctrl.do_step(&mut store, 3.0 * h, h, &mut log),
        StepOutcome::Ok
    );
    let config = ctrl.config.unwrap();
    assert!(!config.first_step_pending);
    assert_eq!(config.circle.unwrap().center, x);
    let blend = config.smooth_start.unwrap();
    assert_eq!((blend.start, blend.start_time), (x, 3.0 * h));
    assert_eq!(ctrl.filter_state, x);
    assert!(get(&store, &info, "u").iter().any(|u| *u != 0.0));
    assert_eq!(log.0.len(), 1, "{:?}", log.0);

    // Inconsistent at every sample: latched after START_HOLD_MAX_STEPS holds, warned.
    let mut store = start.clone();
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    set(&mut store, &info, "theta", &zero);
    set(&mut store, &info, "x", &zero);
    log.0.clear();
    for k in 0..START_HOLD_MAX_STEPS {
        assert_eq!(
            ctrl.do_step(&mut store, k as f64 * h, h, &mut log),
            StepOutcome::Ok
        );
        assert!(ctrl.config.unwrap().first_step_pending);
    }
    let t = START_HOLD_MAX_STEPS as f64 * h;
    assert_eq!(
        ctrl.do_step(&mut store, t, h, &mut log),
        StepOutcome::Warning
    );
    assert!(!ctrl.config.unwrap().first_step_pending);
    assert_eq!(
        ctrl.config.unwrap().circle.unwrap().center,
        SVector::<f64, 3>::zeros()
    );
    assert!(
        log.0.iter().any(|m| m.contains("latched here anyway")),
        "{:?}",
        log.0
    );

    // The box off (equal bounds): no tolerance, the first sample is latched.
    let mut store = start.clone();
    let lo = get(&store, &info, "phi_k_min");
    set(&mut store, &info, "phi_k_max", &lo);
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    assert_eq!(ctrl.config.unwrap().start_tolerance, None);
    set(&mut store, &info, "theta", &zero);
    set(&mut store, &info, "x", &zero);
    ctrl.do_step(&mut store, 0.0, h, &mut log);
    assert!(!ctrl.config.unwrap().first_step_pending);

    // circle_center_source = parameter: nothing waits, whatever the inputs.
    let mut store = start.clone();
    store.integers[var(&info, "circle_center_source").vr as usize] = 2;
    let mut ctrl = c.clone();
    ctrl.exit_initialization(&mut store, 0.0, &mut log).unwrap();
    set(&mut store, &info, "theta", &zero);
    set(&mut store, &info, "x", &zero);
    ctrl.do_step(&mut store, 0.0, h, &mut log);
    assert!(!ctrl.config.unwrap().first_step_pending);
}
