//! What `package-fmus --robot` checks before it writes anything: the robot descriptions
//! (the controller's nominal one and the plant's true one, `--plant-robot`), read and
//! validated by [`crate::chain::urdf`], and their structural agreement: the true arm must
//! be the nominal arm with other numbers (offsets, inertias, friction), never another
//! chain, since the controller's parametrization (ϕk, ϕd, one actuator gain per joint) is
//! built from the nominal description.
//!
//! Issue 19: the request names a sub-chain of the URDF ([`SubChain`]: `--base`, `--joints`,
//! `--lock`, `--tip-offset`) and optionally the task (suggested from the chain's motion when
//! not given); [`check_rank`] refuses a task Jacobian without a margin at the home pose or
//! along the default circle; the FMUs' robot.json stores the resolved sub-chain, and their
//! documentation a paragraph on the chain (docs/robots-from-urdf.md).

use std::path::{Path, PathBuf};

use nalgebra::SMatrix;

use super::robot_resources::RobotResources;
use super::{robot_controller, robot_plant};
use crate::chain::kinematics::{forward_kinematics, jacobian, task_position, tip_jacobian};
use crate::chain::law::{home_configuration, reach};
use crate::chain::urdf::{read_description_with, ChainDescription, ChainOptions, SubChain};
use crate::chain::{Chain, ChainData, JointKind, Task};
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
    /// `--tip`: the link whose origin (plus `--tip-offset`) is the task point.
    pub tip: String,
    /// `--task`: `xy`, `xz`, `yz` or `xyz`; empty: suggested from the chain's motion.
    pub task: String,
    /// `--phi-k-uncertainty`: the relative uncertainty of the offsets (default 0.3).
    pub phi_k_uncertainty: f64,
    /// `--base`, `--joints`, `--lock`, `--tip-offset`.
    pub sub_chain: SubChain,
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
            sub_chain: SubChain::default(),
        }
    }
}

impl RobotRequest {
    /// Parses `--joints A,B,C`.
    pub fn set_joints(&mut self, list: &str) -> Result<(), String> {
        let names: Vec<String> = list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if names.is_empty() {
            return Err(format!("--joints {list:?}: give the joint names, A,B,C"));
        }
        self.sub_chain.joints = Some(names);
        Ok(())
    }

    /// Parses `--lock NAME=VALUE[,NAME=VALUE..]` (repeatable).
    pub fn add_locks(&mut self, list: &str) -> Result<(), String> {
        for item in list.split(',').filter(|s| !s.trim().is_empty()) {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| format!("--lock {item:?}: expected NAME=VALUE"))?;
            let value: f64 = value
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| format!("--lock {item:?}: VALUE must be a finite number"))?;
            self.sub_chain.lock.insert(name.trim().to_string(), value);
        }
        Ok(())
    }

    /// Parses `--tip-offset x,y,z` (m, in the tip link's frame).
    pub fn set_tip_offset(&mut self, text: &str) -> Result<(), String> {
        let v: Vec<f64> = text
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("--tip-offset {text:?}: expected x,y,z (m)"))?;
        match v.as_slice() {
            [x, y, z] if v.iter().all(|c| c.is_finite()) => {
                self.sub_chain.tip_offset = [*x, *y, *z];
                Ok(())
            }
            _ => Err(format!("--tip-offset {text:?}: expected x,y,z (m)")),
        }
    }
}

/// One FMU to write: its interface, the cdylib crate whose binary it ships (renamed to the
/// identifier), its `resources/` files, the name of its prose in docs/fmu/, and a paragraph
/// of HTML saying which chain of the URDF it is (appended to the prose).
pub struct PlannedFmu {
    pub info: ModelInfo,
    pub crate_name: String,
    pub resources: Vec<ArchiveFile>,
    pub prose: &'static str,
    pub chain_html: String,
}

fn read_robot(path: &Path, options: &ChainOptions) -> Result<(String, ChainDescription), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let description =
        read_description_with(&text, options).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((text, description))
}

/// The smallest singular value of the task Jacobian relative to its largest, below which
/// the packer refuses a chain (at the home pose or along the default circle).
pub const RANK_MARGIN: f64 = 1e-3;

fn condition<const N: usize>(j: &SMatrix<f64, N, N>) -> f64 {
    // Pack time, not the step path: a dynamic matrix for the SVD of any N.
    let s = nalgebra::DMatrix::from_iterator(N, N, j.iter().copied()).singular_values();
    let max = s.max();
    if max > 0.0 {
        s.min() / max
    } else {
        0.0
    }
}

/// sigma_min / sigma_max of the task Jacobian at the home pose of `description` read with
/// `task` (2 or 3 joints).
fn home_condition(description: &ChainDescription, task: Task) -> Option<f64> {
    fn at<const N: usize>(d: &ChainDescription) -> Option<f64> {
        let chain: Chain<N> = d.clone().try_into().ok()?;
        let mut data = ChainData::<N>::default();
        forward_kinematics(&chain, &mut data, &home_configuration(&chain));
        Some(condition(&jacobian(&data)))
    }
    let mut d = description.clone();
    d.task = task;
    match d.joints.len() {
        2 => at::<2>(&d),
        3 => at::<3>(&d),
        _ => None,
    }
}

/// The plane (xy, xz or yz) in which a 2-joint chain moves its tip best (the largest
/// sigma_min / sigma_max at its home pose), with that ratio.
pub fn best_plane(description: &ChainDescription) -> (Task, f64) {
    [Task::Xy, Task::Xz, Task::Yz]
        .into_iter()
        .map(|t| (t, home_condition(description, t).unwrap_or(0.0)))
        .fold(
            (Task::Xy, -1.0),
            |best, c| if c.1 > best.1 { c } else { best },
        )
}

/// The pack-time check of a chain's task Jacobian: full rank with [`RANK_MARGIN`] at the
/// home pose and along one period of the default circle (followed by Newton steps on the
/// nominal kinematics from the home pose). The error says why and what to do.
pub fn check_rank<const N: usize>(
    chain: &Chain<N>,
    plane: Option<(Task, f64)>,
    uncertainty: f64,
) -> Result<(), String> {
    let mut data = ChainData::<N>::default();
    let mut q = home_configuration(chain);
    forward_kinematics(chain, &mut data, &q);
    let c = condition(&jacobian(&data));
    if c < RANK_MARGIN {
        let l = reach(chain).max(1e-9);
        let full = tip_jacobian(&data);
        for (i, j) in chain.joints.iter().enumerate() {
            if full.column(i).norm() < 1e-9 * l {
                return Err(format!(
                    "the task Jacobian is singular at the home pose (sigma_min/sigma_max = \
                     {c:.1e}): joint '{}' does not move the tip link '{}' (the tip lies on its \
                     axis); choose a tip beyond it (--tip LINK or --tip-offset x,y,z) or leave \
                     the joint out of --joints",
                    j.name, chain.tip_link
                ));
            }
        }
        if let Some((best, bc)) = plane {
            if best != chain.task && bc >= RANK_MARGIN {
                return Err(format!(
                    "the task Jacobian of task '{}' is singular at the home pose \
                     (sigma_min/sigma_max = {c:.1e}): the chain moves the tip in the {} plane; \
                     use --task {best}",
                    chain.task,
                    plane_name(best)
                ));
            }
        }
        return Err(format!(
            "the task Jacobian is singular at the home pose (sigma_min/sigma_max = {c:.1e}, \
             margin {RANK_MARGIN}): the joints {} cannot move the tip in the task's {} \
             coordinates independently; choose other --joints, another --tip or --task",
            chain
                .joints
                .iter()
                .map(|j| format!("'{}'", j.name))
                .collect::<Vec<_>>()
                .join(", "),
            chain.task
        ));
    }
    // The generated controller's own default circle (issue 22), around the home pose's tip.
    let circle = crate::chain::defaults::default_circle(chain, uncertainty);
    let period = std::f64::consts::TAU / circle.rate.abs().max(1e-9);
    let l = reach(chain).max(1e-9);
    const SAMPLES: usize = 128;
    // From the home pose (the circle's centre) onto the circle at t = 0 first (the smooth
    // start's path, no jump check), then along one period.
    for k in 0..=SAMPLES {
        let t = period * k as f64 / SAMPLES as f64;
        let xd = circle.sample(t).x;
        let before = q;
        for _ in 0..8 {
            forward_kinematics(chain, &mut data, &q);
            let j = jacobian(&data);
            let Some(inv) = j.try_inverse() else { break };
            q += inv * (xd - task_position(&data));
        }
        forward_kinematics(chain, &mut data, &q);
        let c = condition(&jacobian(&data));
        let residual = (xd - task_position(&data)).norm();
        // The circle moves the tip by 2 pi r / 128 between samples, about 0.0025 L: a joint
        // step of 0.2 rad (or 0.2 L) means the path went through a singularity (a branch
        // flip) or out of reach.
        let jump = if k == 0 { 0.0 } else { (q - before).amax() };
        if !residual.is_finite() || residual > 1e-6 * l || jump > 0.2 * l.max(1.0) {
            return Err(format!(
                "the default circle (radius {:.3} m around the home pose's tip, centre {:?}) \
                 leaves the chain's reach or passes its boundary singularity at t = {t:.2} s \
                 (the joints cannot follow it continuously): the FMUs' defaults would not \
                 track; choose other --joints or --lock values, or another --tip",
                circle.radius,
                circle.center.as_slice()
            ));
        }
        if !c.is_finite() || c < RANK_MARGIN {
            return Err(format!(
                "the task Jacobian becomes singular on the default circle (radius {:.3} m \
                 around the home pose's tip; sigma_min/sigma_max = {c:.1e} at t = {t:.2} s): \
                 the chain loses a direction of motion there; choose other --joints, --lock \
                 values or another --tip",
                circle.radius
            ));
        }
    }
    Ok(())
}

/// "x-z" for `xz`.
fn plane_name(task: Task) -> String {
    let names: Vec<String> = task.to_string().chars().map(String::from).collect();
    names.join("-")
}

/// An HTML paragraph saying which chain of the URDF an FMU is.
fn chain_html(path: &Path, d: &ChainDescription, tip_point: &[f64; 3]) -> String {
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let list = |v: &mut dyn Iterator<Item = String>| {
        let v: Vec<String> = v.collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    format!(
        "<h2>The chain</h2>\n<p>From <code>{}</code> (robot <code>{}</code>, copied to \
         resources/robot.urdf; the choices below are in resources/robot.json): base link \
         <code>{}</code>, tip link <code>{}</code> with the task point at {:?} m in its frame \
         (offset {:?} m in the last body's frame), task <code>{}</code>. Controlled joints: \
         {}. Locked joints (rad or m): {}. Moving joints off the path, merged into the body \
         they hang from at their default values: {}.</p>\n",
        esc(&path
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned())),
        esc(&d.name),
        esc(&d.root_link),
        esc(&d.tip_link),
        tip_point,
        d.tip_offset.as_slice(),
        d.task,
        list(
            &mut d
                .joints
                .iter()
                .map(|j| format!("<code>{}</code>", esc(&j.name)))
        ),
        list(
            &mut d
                .locked
                .iter()
                .map(|(n, v)| format!("<code>{}</code> = {v}", esc(n)))
        ),
        list(
            &mut d
                .off_path
                .iter()
                .map(|n| format!("<code>{}</code>", esc(n)))
        ),
    )
}

/// Reads and checks everything `request` names and returns the FMUs to write, and notes
/// for the user (the choices the packer made); nothing is written, so a bad description
/// writes no FMU. The errors name the file and the element, and what to do.
pub fn plan(request: &RobotRequest) -> Result<(Vec<PlannedFmu>, Vec<String>), String> {
    check_name(&request.name)?;
    let mut notes = Vec::new();
    let task: Option<Task> = if request.task.is_empty() {
        None
    } else {
        Some(request.task.parse().map_err(|e| format!("--task: {e}"))?)
    };
    let mut options = ChainOptions {
        tip: request.tip.clone(),
        task,
        sub: request.sub_chain.clone(),
    };
    let (nominal_text, mut nominal) = read_robot(&request.robot, &options)?;
    let plane = (nominal.joints.len() == 2).then(|| best_plane(&nominal));
    if task.is_none() {
        let chosen = match plane {
            Some((best, _)) => best,
            None => nominal.task,
        };
        nominal.task = chosen;
        notes.push(format!(
            "--task not given: {chosen} (the coordinates the chain's {} joints move the tip in)",
            nominal.joints.len()
        ));
    }
    let task = nominal.task;
    // The FMUs rebuild exactly this chain: the locked values written out.
    options.task = Some(task);
    options.sub = nominal.resolved(&request.sub_chain);
    if !nominal.locked.is_empty() {
        notes.push(format!(
            "locked: {}",
            nominal
                .locked
                .iter()
                .map(|(n, v)| format!("{n}={v}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let (true_text, truth) = match &request.plant_robot {
        Some(path) => {
            let (text, truth) = read_robot(path, &options)?;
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
        sub_chain: options.sub.clone(),
    };
    let controller = RobotResources {
        identifier: format!("{}Controller", request.name),
        tip: request.tip.clone(),
        task,
        urdf: nominal_text,
        phi_k_uncertainty: request.phi_k_uncertainty,
        sub_chain: options.sub.clone(),
    };
    let checked = |e: String| format!("{}: {e}; no FMU written", request.robot.display());
    let (controller_info, plant_info) = match n {
        2 => {
            check_rank(&controller.chain::<2>()?, plane, request.phi_k_uncertainty)
                .map_err(checked)?;
            (
                robot_controller::model_info::<2>(&controller)?,
                robot_plant::model_info::<2>(&plant)?,
            )
        }
        3 => {
            check_rank(&controller.chain::<3>()?, None, request.phi_k_uncertainty)
                .map_err(checked)?;
            (
                robot_controller::model_info::<3>(&controller)?,
                robot_plant::model_info::<3>(&plant)?,
            )
        }
        _ => {
            return Err(format!(
                "{}: {n} moving joints; the FMU binaries are built for arms of 2 (task xy, xz, \
                 yz) and 3 (task xyz) joints: name them with --joints",
                request.robot.display()
            ))
        }
    };
    let chosen = match n {
        2 => default_notes::<2>(&controller, &plant, request.phi_k_uncertainty)?,
        _ => default_notes::<3>(&controller, &plant, request.phi_k_uncertainty)?,
    };
    notes.extend(chosen.into_iter().map(|note| format!("default: {note}")));
    for (resources, info) in [(&controller, &controller_info), (&plant, &plant_info)] {
        check_table(&info.variables, &info.enumerations)
            .map_err(|e| format!("{}: the variable table: {e}", resources.identifier))?;
    }
    let plant_path = request.plant_robot.as_deref().unwrap_or(&request.robot);
    Ok((
        vec![
            PlannedFmu {
                info: controller_info,
                crate_name: format!("robot{n}_controller"),
                resources: controller.files(),
                prose: "RobotController",
                chain_html: chain_html(&request.robot, &nominal, &options.sub.tip_offset),
            },
            PlannedFmu {
                info: plant_info,
                crate_name: format!("robot{n}_plant"),
                resources: plant.files(),
                prose: "RobotPlant",
                chain_html: chain_html(plant_path, &truth, &options.sub.tip_offset),
            },
        ],
        notes,
    ))
}

/// What the packer tells the user about the defaults it chose from the descriptions (part
/// of [`plan`]'s notes): the limits taken from the URDFs and, where a URDF gives none,
/// which default it used; the built-in circle and the step-size bound.
fn default_notes<const N: usize>(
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
                "{c}: joint '{}' has no <limit effort>: u_max[{}] = 0 (no current limit); \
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
                "{p}: joint '{}' has no position limits: theta_min[{1}] = theta_max[{1}] = 0 \
                 (no hard stop)",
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
        let notes = plan(&request).unwrap().1.join("\n");
        for needle in [
            "joint 'waist' has no <limit effort>: u_max[1] = 0 (no current limit)",
            "u_max[2] = 186.4 A",
            "joint 'shoulder' has no position limits: theta_min[2] = theta_max[2] = 0",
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
