//! Issue 12: after initialization, a communication step of the plant of any arm
//! (`RobotPlant<N>`, here the PUMA 560's first three joints with gravity and the SCARA with
//! its prismatic quill: fmi2SetReal of u, fmi2DoStep, fmi2GetReal of θ, θ̇, x, ẋ and τ)
//! makes no heap allocation. Through the shared layer's `Instance` (what the exported
//! functions call), with the robot read from a resources folder as fmi2Instantiate does.

#[path = "no_alloc_support/mod.rs"]
mod support;

use adaptive_jacobian_fmu::chain::Task;
use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::models::robot_plant::{model_info, RobotPlant3};
use adaptive_jacobian_fmu::models::robot_resources::RobotResources;

use support::{count_allocations, H};

#[global_allocator]
static ALLOCATOR: support::CountingAllocator = support::CountingAllocator;

fn vrs(info: &adaptive_jacobian_fmu::fmi2::model::ModelInfo, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .flat_map(|name| {
            (1..=3).map(move |i| {
                let element = format!("{name}[{i}]");
                info.variables
                    .iter()
                    .find_map(|v| {
                        (0..v.len)
                            .find(|&j| v.element_name(j) == element)
                            .map(|j| v.vr + j as u32)
                    })
                    .unwrap_or_else(|| panic!("no {element}"))
            })
        })
        .collect()
}

fn steps_allocate_nothing(urdf: &str, tip: &str) {
    let robot = RobotResources {
        identifier: "Arm3Plant".into(),
        tip: tip.into(),
        task: Task::Xyz,
        urdf: std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("robots")
                .join(urdf),
        )
        .unwrap(),
        phi_k_uncertainty: adaptive_jacobian_fmu::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
        sub_chain: Default::default(),
    };
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("resources")).unwrap();
    for f in robot.files() {
        std::fs::write(dir.path().join(&f.path), &f.contents).unwrap();
    }
    let info = model_info::<3>(&robot).unwrap();
    let mut plant = Instance::<RobotPlant3>::new(
        "plant",
        &guid(&info),
        Some(&dir.path().join("resources")),
        false,
        Box::new(|_, _, _| {}),
    )
    .expect("the GUID of model_info is the instance's");
    let u_vr = vrs(&info, &["u"]);
    let outputs = vrs(&info, &["theta", "theta_dot", "x", "x_dot", "tau"]);
    assert_eq!(plant.setup_experiment(None, 0.0, None), Status::Ok);
    // Open loop with sinusoidal currents: the URDF's rate limits (the default
    // max_joint_rate, e.g. the SCARA quill's 1 m/s) would discard steps; the hard stops
    // (the URDF's position limits) stay on and are exercised.
    let rate_vr = vrs(&info, &["max_joint_rate"]);
    assert_eq!(plant.set_real(&rate_vr, &[1e4; 3]), Status::Ok);
    assert_eq!(plant.enter_initialization_mode(), Status::Ok);
    assert_eq!(plant.exit_initialization_mode(), Status::Ok);
    let mut y = [0.0; 15];
    let (_, seen) = count_allocations(|| Box::new(1.0));
    assert!(seen > 0, "the counter must see an allocation");
    let mut total = 0;
    for k in 0..5000 {
        let t = k as f64 * H;
        let u: [f64; 3] = std::array::from_fn(|i| 3.0 * ((1.0 + i as f64) * t).sin());
        let (statuses, n) = count_allocations(|| {
            [
                plant.set_real(&u_vr, &u),
                plant.do_step(t, H),
                plant.get_real(&outputs, &mut y),
            ]
        });
        assert_eq!(statuses, [Status::Ok; 3], "step {k}");
        total += n;
    }
    assert!(y.iter().all(|v| v.is_finite()));
    assert_eq!(total, 0, "{urdf}: {total} heap allocations in 5000 steps");
}

#[test]
fn puma_plant_step_allocates_nothing() {
    steps_allocate_nothing("puma560_3dof.urdf", "wrist");
}

#[test]
fn scara_plant_step_allocates_nothing() {
    steps_allocate_nothing("scara_3dof.urdf", "tool");
}
