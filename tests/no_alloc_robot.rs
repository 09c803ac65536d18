//! Issue 12: after initialization, a communication step of a controller generated from a
//! robot description (`fmi2SetReal` of θ, θ̇, x, ẋ, `fmi2DoStep`, `fmi2GetReal` of u and of
//! the estimates) makes no heap allocation, for each law, on the PUMA 560's first three
//! joints and the SCARA (3 joints, one prismatic). As tests/no_alloc.rs, through the
//! `export_fmi2!` functions linked into the test binary (no_alloc_support/mod.rs says why).
//!
//! The robot is read from a resources/ folder written with `RobotResources::files`, as the
//! packer writes it; the inputs come from a closed loop with the chain's forward dynamics
//! in process, outside the counted calls.

#[path = "no_alloc_support/mod.rs"]
mod support;

use std::ffi::CString;
use std::path::Path;

use adaptive_jacobian_fmu::chain::dynamics::forward_dynamics;
use adaptive_jacobian_fmu::chain::kinematics::{forward_kinematics, jacobian, task_position};
use adaptive_jacobian_fmu::chain::{Chain, ChainData, Task};
use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::model::ModelInfo;
use adaptive_jacobian_fmu::fmi2::resources::file_uri;
use adaptive_jacobian_fmu::models::robot_controller::{model_info, RobotController3};
use adaptive_jacobian_fmu::models::robot_resources::RobotResources;
use nalgebra::SVector;

use support::{count_allocations, ok, sys};

#[global_allocator]
static ALLOCATOR: support::CountingAllocator = support::CountingAllocator;

adaptive_jacobian_fmu::export_fmi2!(RobotController3);
use fmi2_exports as fmu;

const H: f64 = 1e-3;
const STEPS: usize = 3000;

fn robot(file: &str, tip: &str) -> RobotResources {
    RobotResources {
        identifier: "Robot3Controller".into(),
        tip: tip.into(),
        task: Task::Xyz,
        urdf: std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("robots")
                .join(file),
        )
        .unwrap(),
        phi_k_uncertainty: adaptive_jacobian_fmu::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
        sub_chain: Default::default(),
    }
}

/// The value references of `names` (arrays or per-joint scalars, `name[i]`).
fn vrs<const K: usize>(info: &ModelInfo, names: [&str; K]) -> [u32; K] {
    names.map(|n| {
        let (base, i) = match n.find('[') {
            Some(at) => (&n[..at], n[at + 1..n.len() - 1].parse::<u32>().unwrap()),
            None => (n, 1),
        };
        info.variables
            .iter()
            .find_map(|v| {
                if v.name == n {
                    Some(v.vr)
                } else if v.name == base {
                    Some(v.vr + i - 1)
                } else {
                    None
                }
            })
            .unwrap_or_else(|| panic!("no variable {n}"))
    })
}

fn allocations_per_run(robot: &RobotResources, law: i32) -> usize {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("resources")).unwrap();
    for f in robot.files() {
        std::fs::write(dir.path().join(&f.path), &f.contents).unwrap();
    }
    let info = model_info::<3>(robot).unwrap();
    let chain: Chain<3> = robot.chain::<3>().unwrap();
    let inputs = vrs(
        &info,
        [
            "theta[1]",
            "theta[2]",
            "theta[3]",
            "theta_dot[1]",
            "theta_dot[2]",
            "theta_dot[3]",
            "x[1]",
            "x[2]",
            "x[3]",
            "x_dot[1]",
            "x_dot[2]",
            "x_dot[3]",
        ],
    );
    let outputs = vrs(&info, ["u[1]", "u[2]", "u[3]"]);
    let estimates = vrs(
        &info,
        [
            "phi_k_hat[1]",
            "phi_k_hat[2]",
            "phi_k_hat[3]",
            "phi_a_hat[1]",
        ],
    );
    let law_vr = vrs(&info, ["law"]);
    let name = CString::new("controller").unwrap();
    let guid = CString::new(guid(&info)).unwrap();
    let location = CString::new(file_uri(&dir.path().join("resources"))).unwrap();
    let callbacks = support::callbacks();
    let mut theta: SVector<f64, 3> = SVector::zeros();
    let mut theta_dot: SVector<f64, 3> = SVector::zeros();
    let mut data = ChainData::<3>::default();
    let mut y = [0.0; 12];
    let mut u = [0.0; 3];
    let mut est = [0.0; 4];
    // SAFETY: every pointer points to live data of the announced length.
    unsafe {
        let c = fmu::fmi2Instantiate(
            name.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            location.as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        ok(
            "fmi2SetupExperiment",
            fmu::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
        );
        ok(
            "fmi2SetInteger(law)",
            fmu::fmi2SetInteger(c, law_vr.as_ptr(), 1, &law),
        );
        ok(
            "fmi2EnterInitializationMode",
            fmu::fmi2EnterInitializationMode(c),
        );
        // Start where the FMU's start values say (the home configuration, at rest).
        let mut start = [0.0; 12];
        ok(
            "fmi2GetReal(start)",
            fmu::fmi2GetReal(c, inputs.as_ptr(), 12, start.as_mut_ptr()),
        );
        for i in 0..3 {
            theta[i] = start[i];
        }
        let measure = |theta: &SVector<f64, 3>, theta_dot: &SVector<f64, 3>, y: &mut [f64; 12]| {
            let mut data = ChainData::<3>::default();
            forward_kinematics(&chain, &mut data, theta);
            let (x, x_dot) = (task_position(&data), jacobian(&data) * theta_dot);
            for i in 0..3 {
                y[i] = theta[i];
                y[3 + i] = theta_dot[i];
                y[6 + i] = x[i];
                y[9 + i] = x_dot[i];
            }
        };
        measure(&theta, &theta_dot, &mut y);
        ok(
            "fmi2SetReal",
            fmu::fmi2SetReal(c, inputs.as_ptr(), 12, y.as_ptr()),
        );
        ok(
            "fmi2ExitInitializationMode",
            fmu::fmi2ExitInitializationMode(c),
        );
        let mut total = 0;
        for k in 0..STEPS {
            let t = k as f64 * H;
            let (statuses, n) = count_allocations(|| {
                [
                    fmu::fmi2SetReal(c, inputs.as_ptr(), 12, y.as_ptr()),
                    fmu::fmi2DoStep(c, t, H, 1),
                    fmu::fmi2GetReal(c, outputs.as_ptr(), 3, u.as_mut_ptr()),
                    fmu::fmi2GetReal(c, estimates.as_ptr(), 4, est.as_mut_ptr()),
                ]
            });
            for s in statuses {
                ok(&format!("step {k} (law {law})"), s);
            }
            total += n;
            // The plant: the nominal arm, KT = K = 1, four explicit-Euler sub-steps.
            let tau = SVector::<f64, 3>::from_column_slice(&u);
            for _ in 0..4 {
                forward_kinematics(&chain, &mut data, &theta);
                let qdd = forward_dynamics(&chain, &data, &theta_dot, &tau)
                    .unwrap_or_else(|| panic!("law {law}, step {k}: u = {u:?}, theta = {theta}"));
                theta += 0.25 * H * theta_dot;
                theta_dot += 0.25 * H * qdd;
            }
            measure(&theta, &theta_dot, &mut y);
        }
        assert!(u.iter().chain(&est).all(|v| v.is_finite()));
        ok("fmi2Terminate", fmu::fmi2Terminate(c));
        fmu::fmi2FreeInstance(c);
        total
    }
}

#[test]
fn robot_controller_step_allocates_nothing_after_initialization() {
    for (file, tip) in [("puma560_3dof.urdf", "wrist"), ("scara_3dof.urdf", "tool")] {
        let robot = robot(file, tip);
        for (law, name) in [(1, "proposed (22)"), (2, "(41)"), (3, "(42)")] {
            let n = allocations_per_run(&robot, law);
            assert_eq!(
                n, 0,
                "{file}, law {name}: {n} heap allocations in {STEPS} steps (set 12 inputs, \
                 fmi2DoStep, get outputs)"
            );
        }
    }
}
