//! What `package-fmus --robot` checks before it writes anything: the robot descriptions
//! (the controller's nominal one and the plant's true one, `--plant-robot`), read and
//! validated by [`crate::chain::urdf`], and their structural agreement: the true arm must
//! be the nominal arm with other numbers (offsets, inertias, friction), never another
//! chain, since the controller's parametrization (ϕk, ϕd, one actuator gain per joint) is
//! built from the nominal description.

use std::path::{Path, PathBuf};

use super::robot_resources::RobotResources;
use super::{robot_controller, robot_plant};
use crate::chain::urdf::{read_description, ChainDescription};
use crate::chain::{JointKind, Task};
use crate::fmi2::model::ModelInfo;
use crate::fmi2::package::ArchiveFile;
use crate::fmi2::variables::check_table;

/// What `package-fmus --robot` is asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotRequest {
    /// `--name`: the FMUs are `<name>Controller` and `<name>Plant`.
    pub name: String,
    /// `--robot`: the nominal description (the controller's).
    pub robot: PathBuf,
    /// `--plant-robot`: the true arm (the plant's); `None`: the nominal one.
    pub plant_robot: Option<PathBuf>,
    /// `--tip`: the link whose origin is the task point.
    pub tip: String,
    /// `--task`: `xy` or `xyz`.
    pub task: String,
    /// `--phi-k-uncertainty`: the relative uncertainty of the offsets (default 0.3).
    pub phi_k_uncertainty: f64,
}

impl Default for RobotRequest {
    fn default() -> Self {
        Self {
            name: String::new(),
            robot: PathBuf::new(),
            plant_robot: None,
            tip: String::new(),
            task: String::new(),
            phi_k_uncertainty: crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
        }
    }
}

/// One FMU to write: its interface, the cdylib crate whose binary it ships (renamed to the
/// identifier), its `resources/` files and the name of its prose in docs/fmu/.
pub struct PlannedFmu {
    pub info: ModelInfo,
    pub crate_name: String,
    pub resources: Vec<ArchiveFile>,
    pub prose: &'static str,
}

fn read_robot(path: &Path, tip: &str, task: Task) -> Result<(String, ChainDescription), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let description =
        read_description(&text, tip, task).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((text, description))
}

/// Reads and checks everything `request` names and returns the FMUs to write; nothing is
/// written, so a bad description writes no FMU. The errors name the file and the element.
pub fn plan(request: &RobotRequest) -> Result<Vec<PlannedFmu>, String> {
    check_name(&request.name)?;
    let task: Task = request.task.parse().map_err(|e| format!("--task: {e}"))?;
    let (nominal_text, nominal) = read_robot(&request.robot, &request.tip, task)?;
    let (true_text, truth) = match &request.plant_robot {
        Some(path) => {
            let (text, truth) = read_robot(path, &request.tip, task)?;
            check_same_structure(&nominal, &truth).map_err(|e| {
                format!(
                    "--plant-robot {} does not have the structure of --robot {}: {e}",
                    path.display(),
                    request.robot.display()
                )
            })?;
            (text, truth)
        }
        None => (nominal_text.clone(), nominal.clone()),
    };
    debug_assert_eq!(nominal.joints.len(), truth.joints.len());
    let n = nominal.joints.len();
    let plant = RobotResources {
        identifier: format!("{}Plant", request.name),
        tip: request.tip.clone(),
        task,
        urdf: true_text,
        phi_k_uncertainty: request.phi_k_uncertainty,
    };
    let controller = RobotResources {
        identifier: format!("{}Controller", request.name),
        tip: request.tip.clone(),
        task,
        urdf: nominal_text,
        phi_k_uncertainty: request.phi_k_uncertainty,
    };
    let (controller_info, plant_info) = match n {
        2 => (
            robot_controller::model_info::<2>(&controller)?,
            robot_plant::model_info::<2>(&plant)?,
        ),
        3 => (
            robot_controller::model_info::<3>(&controller)?,
            robot_plant::model_info::<3>(&plant)?,
        ),
        _ => {
            return Err(format!(
                "{}: {n} moving joints; the FMU binaries are built for arms of 2 (task xy) \
                 and 3 (task xyz) joints",
                request.robot.display()
            ))
        }
    };
    for (resources, info) in [(&controller, &controller_info), (&plant, &plant_info)] {
        check_table(&info.variables, &info.enumerations)
            .map_err(|e| format!("{}: the variable table: {e}", resources.identifier))?;
    }
    Ok(vec![
        PlannedFmu {
            info: controller_info,
            crate_name: format!("robot{n}_controller"),
            resources: controller.files(),
            prose: "RobotController",
        },
        PlannedFmu {
            info: plant_info,
            crate_name: format!("robot{n}_plant"),
            resources: plant.files(),
            prose: "RobotPlant",
        },
    ])
}

/// What the packer tells the user about the defaults it chose from the descriptions (after
/// [`plan`] accepted them): the limits taken from the URDFs and, where a URDF gives none,
/// which default it used; the built-in circle and the step-size bound.
pub fn default_notes(request: &RobotRequest) -> Result<Vec<String>, String> {
    let task: Task = request.task.parse().map_err(|e| format!("--task: {e}"))?;
    let read = |path: &Path, identifier: String| -> Result<RobotResources, String> {
        Ok(RobotResources {
            identifier,
            tip: request.tip.clone(),
            task,
            urdf: std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?,
            phi_k_uncertainty: request.phi_k_uncertainty,
        })
    };
    let controller = read(&request.robot, format!("{}Controller", request.name))?;
    let plant = read(
        request.plant_robot.as_deref().unwrap_or(&request.robot),
        format!("{}Plant", request.name),
    )?;
    match task.dimension() {
        2 => notes::<2>(&controller, &plant, request.phi_k_uncertainty),
        _ => notes::<3>(&controller, &plant, request.phi_k_uncertainty),
    }
}

fn notes<const N: usize>(
    controller: &RobotResources,
    plant: &RobotResources,
    uncertainty: f64,
) -> Result<Vec<String>, String> {
    use crate::chain::defaults;
    use crate::chain::law::{dynamic_structure, nominal_offsets, RobotGains};
    let nominal = controller.chain::<N>()?;
    let truth = plant.chain::<N>()?;
    let circle = defaults::default_circle(&nominal, uncertainty);
    let gains = RobotGains::for_chain(
        &nominal,
        &dynamic_structure(&nominal, 24),
        &defaults::GAIN_RULE,
        circle.radius * circle.rate,
    );
    let u_max = robot_controller::current_limits(&nominal, &gains);
    let mut out = Vec::new();
    let c = &controller.identifier;
    for (i, j) in nominal.joints.iter().enumerate() {
        match j.limits.effort {
            Some(e) => out.push(format!(
                "{c}: u_max[{}] = {} A (joint '{}': <limit effort> {e} over K = {})",
                i + 1,
                u_max[i],
                j.name,
                gains.k[i]
            )),
            None => out.push(format!(
                "{c}: joint '{}' has no <limit effort>: u_max[{}] = INF (no current limit); \
                 set u_max to the actuator's limit",
                j.name,
                i + 1
            )),
        }
    }
    out.push(format!(
        "{c}: phi_k_hat projected onto the nominal offsets +/- {} % (--phi-k-uncertainty \
         {uncertainty}); smooth start over blend_time = {} s; the circle centred on the tip \
         measured at the first step (circle_center_source = start), radius {:.4} m, axes a = \
         {:.4?}, b = {:.4?}, {} rad/s",
        100.0 * uncertainty,
        defaults::DEFAULT_BLEND_TIME,
        circle.radius,
        circle.axis_a.as_slice(),
        circle.axis_b.as_slice(),
        circle.rate
    ));
    let est = nominal_offsets(&nominal);
    let bound = defaults::step_bound(
        &nominal,
        crate::control::Law::Proposed,
        &gains,
        &est,
        &nalgebra::SVector::zeros(),
        &gains.k,
    );
    out.push(format!(
        "{c}: step-size check (step_check = initial): h < {bound:.3e} s for KT = K; the \
         default experiment's step is {} s",
        robot_controller::DEFAULT_STEP
    ));
    let p = &plant.identifier;
    for (i, j) in truth.joints.iter().enumerate() {
        match j.limits.position {
            Some((lo, hi)) => out.push(format!(
                "{p}: joint '{}': hard stops theta_min[{1}] = {lo}, theta_max[{1}] = {hi}",
                j.name,
                i + 1
            )),
            None => out.push(format!(
                "{p}: joint '{}' has no position limits: theta_min[{1}] = -INF, \
                 theta_max[{1}] = INF (no hard stop)",
                j.name,
                i + 1
            )),
        }
        match j.limits.velocity {
            Some(v) => out.push(format!(
                "{p}: joint '{}': max_joint_rate[{}] = {v} (<limit velocity>)",
                j.name,
                i + 1
            )),
            None => out.push(format!(
                "{p}: joint '{}' has no <limit velocity>: max_joint_rate[{}] = {} (divergence \
                 only)",
                j.name,
                i + 1,
                robot_plant::DEFAULT_MAX_JOINT_RATE
            )),
        }
    }
    Ok(out)
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Rotations and axes are structure (they are not parameters of the law): equal to this.
const STRUCTURE_TOLERANCE: f64 = 1e-9;

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
    }
}

/// Checks that `truth` (the plant's description) has the structure of `nominal` (the
/// controller's): the same moving joints in the same order (names, types, axes, origin
/// rotations), the same tip link, and the same non-zero offset components, so that the
/// nominal ϕk names every offset of the true arm. Masses, inertias, friction and the
/// values of the offsets may differ. The error names the joint (or the tip link).
pub fn check_same_structure(
    nominal: &ChainDescription,
    truth: &ChainDescription,
) -> Result<(), String> {
    for i in 0..nominal.joints.len().max(truth.joints.len()) {
        let (a, b) = match (nominal.joints.get(i), truth.joints.get(i)) {
            (Some(a), Some(b)) => (a, b),
            (Some(a), None) => {
                return Err(format!(
                    "moving joint '{}' (number {}) of the nominal description is missing in \
                     the plant's",
                    a.name,
                    i + 1
                ))
            }
            (None, Some(b)) => {
                return Err(format!(
                    "the plant's description has a moving joint '{}' (number {}) that the \
                     nominal description does not have",
                    b.name,
                    i + 1
                ))
            }
            (None, None) => unreachable!(),
        };
        if a.name != b.name {
            return Err(format!(
                "moving joint number {} is '{}' in the nominal description and '{}' in the \
                 plant's",
                i + 1,
                a.name,
                b.name
            ));
        }
        let joint = &a.name;
        if a.kind != b.kind {
            return Err(format!(
                "joint '{joint}' is {} in the nominal description and {} in the plant's",
                kind_name(a.kind),
                kind_name(b.kind)
            ));
        }
        if (a.axis - b.axis).amax() > STRUCTURE_TOLERANCE {
            return Err(format!(
                "joint '{joint}' has axis {:?} in the nominal description and {:?} in the \
                 plant's",
                a.axis.as_slice(),
                b.axis.as_slice()
            ));
        }
        if (a.origin_rotation - b.origin_rotation).amax() > STRUCTURE_TOLERANCE {
            return Err(format!(
                "joint '{joint}' has another origin rotation (rpy) in the plant's description \
                 than in the nominal one"
            ));
        }
        // d_0 (the first joint's origin) is constant and not a parameter; the others are.
        if i > 0 {
            offsets_match(
                &a.origin_translation,
                &b.origin_translation,
                &format!("joint '{joint}'"),
            )?;
        }
    }
    if nominal.tip_link != truth.tip_link {
        return Err(format!(
            "tip link '{}' of the nominal description, '{}' in the plant's",
            nominal.tip_link, truth.tip_link
        ));
    }
    offsets_match(
        &nominal.tip_offset,
        &truth.tip_offset,
        &format!("tip link '{}'", nominal.tip_link),
    )
}

fn offsets_match(
    nominal: &nalgebra::Vector3<f64>,
    truth: &nalgebra::Vector3<f64>,
    what: &str,
) -> Result<(), String> {
    for c in 0..3 {
        if (nominal[c] == 0.0) != (truth[c] == 0.0) {
            return Err(format!(
                "{what}: offset component {} is {} in the nominal description and {} in the \
                 plant's; the kinematic parameters phi_k are the components that are non-zero \
                 in the nominal description, so both must have the same non-zero components",
                AXES[c], nominal[c], truth[c]
            ));
        }
    }
    Ok(())
}

/// A model identifier that is also a portable file name and C identifier prefix.
pub fn check_name(name: &str) -> Result<(), String> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "--name {name:?}: the FMUs' modelIdentifier must be a letter or '_' followed by \
             letters, digits or '_'"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::urdf::read_description;
    use crate::chain::Task;

    fn puma() -> String {
        std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/robots/puma560_3dof.urdf"
        ))
        .unwrap()
    }

    fn describe(xml: &str) -> ChainDescription {
        read_description(xml, "wrist", Task::Xyz).unwrap()
    }

    #[test]
    fn other_numbers_are_the_same_structure() {
        let a = describe(&puma());
        let b = describe(
            &puma()
                .replace("0.4318 0 0", "0.5 0 0")
                .replace("17.4", "20"),
        );
        check_same_structure(&a, &b).unwrap();
    }

    #[test]
    fn mismatches_name_the_joint() {
        let a = describe(&puma());
        let cases = [
            (
                puma().replace(
                    "<joint name=\"elbow\" type=\"revolute\">",
                    "<joint name=\"elbow\" type=\"prismatic\">",
                ),
                "joint 'elbow' is revolute in the nominal description and prismatic",
            ),
            (
                puma().replace("0.4318 0 0", "0.4318 0.1 0"),
                "joint 'elbow': offset component y",
            ),
            (
                puma().replace(
                    "<origin xyz=\"0 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n    <parent link=\"link1\"/>",
                    "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n    <parent link=\"link1\"/>",
                ),
                "joint 'shoulder' has another origin rotation",
            ),
            (
                puma().replace("name=\"elbow\"", "name=\"knee\""),
                "moving joint number 3 is 'elbow' in the nominal description and 'knee'",
            ),
        ];
        for (xml, needle) in cases {
            let err = check_same_structure(&a, &describe(&xml)).unwrap_err();
            assert!(err.contains(needle), "{err}\nexpected: {needle}");
        }
    }

    /// The packer says which default it used where the URDF gives no limit (issue 22).
    #[test]
    fn notes_name_the_defaults_used_for_missing_limits() {
        let dir = tempfile::tempdir().unwrap();
        let bare = dir.path().join("bare.urdf");
        std::fs::write(
            &bare,
            // urdf-rs reads an absent attribute as 0; 0 (or lower >= upper) is "not given".
            puma()
                .replace("effort=\"97.6\"", "effort=\"0\"")
                .replace("lower=\"-1.9199\" upper=\"1.9199\"", "")
                .replacen("velocity=\"8\"", "velocity=\"0\"", 1),
        )
        .unwrap();
        let request = RobotRequest {
            name: "Bare".into(),
            robot: bare,
            tip: "wrist".into(),
            task: "xyz".into(),
            ..RobotRequest::default()
        };
        plan(&request).unwrap();
        let notes = default_notes(&request).unwrap().join("\n");
        for needle in [
            "joint 'waist' has no <limit effort>: u_max[1] = INF",
            "u_max[2] = 186.4 A",
            "joint 'shoulder' has no position limits: theta_min[2] = -INF",
            "joint 'waist' has no <limit velocity>: max_joint_rate[1] = 10000",
            "+/- 30 %",
            "step-size check",
        ] {
            assert!(notes.contains(needle), "{needle}\n{notes}");
        }
    }

    #[test]
    fn names() {
        check_name("Puma3").unwrap();
        check_name("_x1").unwrap();
        for bad in ["", "3dof", "my arm", "a-b", "ä"] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
    }
}
