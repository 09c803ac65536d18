//! Reading a URDF (with `urdf-rs`) into a [`Chain`]: the path from the root link to the last
//! link, fixed joints composed into the next moving joint's origin (or the tip offset) and
//! their child links' inertias merged into the moving link before them (parallel-axis
//! theorem about the merged centre of mass), the same as Pinocchio's URDF parser does.

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use super::{
    BodyInertia, Chain, ChainError, Joint, JointKind, JointLimits, KinematicParameter, Task,
};

/// Which part of a description becomes the chain (`package-fmus --base/--joints/--lock/
/// --tip-offset`): the path from `base` to the tip link, the moving joints on it that are
/// controlled, and the values at which the others are locked. `Default`: the whole path from
/// the root, every moving joint on it controlled, the tip at the tip link's origin.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SubChain {
    /// The link the chain starts from (its frame is the root frame); `None`: the root link.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// The controlled joints, base to tip; `None`: every moving joint on the path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<String>>,
    /// Values (rad or m) of moving joints on the path that are not controlled; a joint not
    /// named here is locked at its default (0, or the middle of its position limits where 0
    /// lies outside them).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub lock: BTreeMap<String, f64>,
    /// The task point in the tip link's frame, m.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tip_offset: [f64; 3],
}

fn is_zero(v: &[f64; 3]) -> bool {
    v.iter().all(|&x| x == 0.0)
}

/// Everything [`read_description_with`] needs: the tip link, the task (`None`: chosen from
/// the number of controlled joints, 2 → xy, 3 → xyz) and the sub-chain.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainOptions {
    /// The link whose origin (plus `sub.tip_offset`) is the task point.
    pub tip: String,
    /// The task coordinates.
    pub task: Option<Task>,
    /// Base, controlled joints, locks, tip offset.
    pub sub: SubChain,
}

impl ChainOptions {
    /// The whole path from the root to `tip`, every moving joint controlled.
    pub fn new(tip: &str, task: Task) -> Self {
        Self {
            tip: tip.into(),
            task: Some(task),
            sub: SubChain::default(),
        }
    }
}

/// Offset components below this fraction of the arm's size (Σ |d_k|) are read as 0: they
/// are rounding (xacro writes rpy 1.570796325, which turns a 0.1 m offset into a 7.8e-10 m
/// component), not geometry to adapt.
pub const OFFSET_TOLERANCE: f64 = 1e-6;

/// A chain of any length, before it is fixed into a `Chain<N>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainDescription {
    /// URDF robot name.
    pub name: String,
    /// Root link (the base of the sub-chain).
    pub root_link: String,
    /// Moving joints, root to tip.
    pub joints: Vec<Joint>,
    /// Merged body of each moving joint's child link.
    pub bodies: Vec<BodyInertia>,
    /// Tip link.
    pub tip_link: String,
    /// Tip offset in the last body frame.
    pub tip_offset: Vector3<f64>,
    /// Task.
    pub task: Task,
    /// The moving joints on the path that are locked, with their values (rad or m), base to
    /// tip.
    pub locked: Vec<(String, f64)>,
    /// The moving joints off the path (grippers, fingers, the arm beyond the tip), whose
    /// links are merged into the body they hang from at the joints' default values.
    pub off_path: Vec<String>,
}

impl ChainDescription {
    /// The sub-chain that reproduces this description from the same URDF: `sub` with every
    /// locked joint's value written out.
    pub fn resolved(&self, sub: &SubChain) -> SubChain {
        SubChain {
            base: sub.base.clone(),
            joints: sub.joints.clone(),
            lock: self.locked.iter().cloned().collect(),
            tip_offset: sub.tip_offset,
        }
    }
}

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// Reads the URDF at `path`; see [`read_description`].
pub fn read_description_file(
    path: &std::path::Path,
    tip_link: &str,
    task: Task,
) -> Result<ChainDescription, ChainError> {
    read_description_file_with(path, &ChainOptions::new(tip_link, task))
}

/// Reads the URDF at `path`; see [`read_description_with`].
pub fn read_description_file_with(
    path: &std::path::Path,
    options: &ChainOptions,
) -> Result<ChainDescription, ChainError> {
    read_description_with(&read_file(path)?, options)
}

fn read_file(path: &std::path::Path) -> Result<String, ChainError> {
    std::fs::read_to_string(path).map_err(|e| ChainError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Reads a URDF text into a chain description with tip `tip_link` and task `task`: the
/// whole path from the root; see [`read_description_with`].
pub fn read_description(
    xml: &str,
    tip_link: &str,
    task: Task,
) -> Result<ChainDescription, ChainError> {
    read_description_with(xml, &ChainOptions::new(tip_link, task))
}

/// The default value of a locked joint: 0, or the middle of its position limits where 0
/// lies outside them.
pub fn default_lock(limits: &JointLimits) -> f64 {
    match limits.position {
        Some((lo, hi)) if !(lo..=hi).contains(&0.0) => 0.5 * (lo + hi),
        _ => 0.0,
    }
}

/// A xacro file (macros, properties, `${..}` expressions) rather than its expansion: an
/// expanded URDF may keep the `xmlns:xacro` declaration and commented-out xacro, so only
/// what lies outside comments counts.
fn is_xacro(xml: &str) -> bool {
    let mut rest = xml;
    let mut text = String::with_capacity(xml.len());
    while let Some(start) = rest.find("<!--") {
        text.push_str(&rest[..start]);
        rest = rest[start..]
            .find("-->")
            .map_or("", |end| &rest[start + end + 3..]);
    }
    text.push_str(rest);
    text.contains("<xacro:") || text.contains("${") || text.contains("$(")
}

fn is_moving(joint: &urdf_rs::Joint) -> bool {
    matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

/// The transform of a joint at value `q` (its origin, then its motion), in its parent
/// link's frame; other joint types than the moving ones count as rigid.
fn joint_transform(
    joint: &urdf_rs::Joint,
    q: f64,
) -> Result<(Matrix3<f64>, Vector3<f64>), ChainError> {
    let (r, p) = pose(&joint.origin, &format!("origin of joint '{}'", joint.name))?;
    if q == 0.0 || !is_moving(joint) {
        return Ok((r, p));
    }
    let axis = joint_axis(joint)?;
    Ok(if joint.joint_type == urdf_rs::JointType::Prismatic {
        (r, p + r * axis * q)
    } else {
        (
            r * Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(axis), q).into_inner(),
            p,
        )
    })
}

fn joint_axis(joint: &urdf_rs::Joint) -> Result<Vector3<f64>, ChainError> {
    let axis = vector(
        &joint.axis.xyz.0,
        &format!("axis of joint '{}'", joint.name),
    )?;
    if axis.norm() == 0.0 {
        return Err(ChainError::ZeroAxis {
            joint: joint.name.clone(),
        });
    }
    Ok(axis.normalize())
}

/// Reads a URDF text into a chain description: the path from `options.sub.base` (default:
/// the root link) to the tip link. Fixed joints on the path, and moving ones that are not
/// controlled (locked at their values), are composed into the next controlled joint's origin
/// (or the tip offset); every link off the path (grippers, fingers, sensor frames, the arm
/// beyond the tip) is merged into the body it hangs from, its moving joints at their default
/// values (parallel-axis theorem about the merged centre of mass, as Pinocchio's URDF parser
/// and `buildReducedModel` do); links above the base are the ground. Checks the structure
/// (one parent per link, supported joints on the path, tip below the base, no mimic joint
/// driven by or driving a controlled joint, n = m) and the inertias (every controlled body
/// with mass, every massive link on the path and every body with a positive definite
/// inertia about its centre of mass); offset components below [`OFFSET_TOLERANCE`] of the
/// arm's size are read as 0.
pub fn read_description_with(
    xml: &str,
    options: &ChainOptions,
) -> Result<ChainDescription, ChainError> {
    read(xml, options, true)
}

/// Reads the URDF at `path` as [`read_description_with`] does, but for any number of
/// controlled joints (no n = m check; without a task, xyz): the 6- and 7-joint chains that
/// `chain-eval --any-dof` checks against Pinocchio (issue 20), for which no controller
/// exists yet.
pub fn read_description_file_any_dof(
    path: &std::path::Path,
    options: &ChainOptions,
) -> Result<ChainDescription, ChainError> {
    read(&read_file(path)?, options, false)
}

/// The description of the whole path from the root to `tip`, of any length (no n = m
/// check; the task is xyz): for tests that compare a sub-chain with the whole chain.
#[cfg(test)]
pub(crate) fn read_description_unchecked(
    xml: &str,
    tip: &str,
) -> Result<ChainDescription, ChainError> {
    read(xml, &ChainOptions::new(tip, Task::Xyz), false)
}

fn read(
    xml: &str,
    options: &ChainOptions,
    check_dof: bool,
) -> Result<ChainDescription, ChainError> {
    if is_xacro(xml) {
        return Err(ChainError::Xacro);
    }
    let robot = urdf_rs::read_from_string(xml).map_err(|e| ChainError::MalformedXml {
        message: e.to_string(),
    })?;
    let tip_link = options.tip.as_str();
    let sub = &options.sub;
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();

    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut child_joints: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for joint in &robot.joints {
        for link in [&joint.parent.link, &joint.child.link] {
            if !links.contains_key(link.as_str()) {
                return Err(ChainError::UnknownLink {
                    joint: joint.name.clone(),
                    link: link.clone(),
                });
            }
        }
        if parent_joint.insert(&joint.child.link, joint).is_some() {
            return Err(ChainError::Loop {
                link: joint.child.link.clone(),
            });
        }
        child_joints
            .entry(joint.parent.link.as_str())
            .or_default()
            .push(joint);
    }
    if !links.contains_key(tip_link) {
        return Err(ChainError::MissingTip {
            link: tip_link.into(),
        });
    }
    if let Some(base) = &sub.base {
        if !links.contains_key(base.as_str()) {
            return Err(ChainError::MissingBase { link: base.clone() });
        }
    }

    // The path, found from the tip up to the base (or the root).
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut link = tip_link;
    let root = loop {
        if sub.base.as_deref() == Some(link) {
            break link;
        }
        match parent_joint.get(link) {
            Some(j) => {
                path.push(j);
                link = &j.parent.link;
                if path.len() > robot.joints.len() {
                    return Err(ChainError::Loop { link: link.into() });
                }
            }
            None => match &sub.base {
                Some(base) => {
                    return Err(ChainError::TipNotBelowBase {
                        tip: tip_link.into(),
                        base: base.clone(),
                    })
                }
                None => break link,
            },
        }
    };
    path.reverse();
    let on_path: Vec<&str> = path.iter().map(|j| j.name.as_str()).collect();
    for joint in &path {
        if !is_moving(joint) && joint.joint_type != urdf_rs::JointType::Fixed {
            return Err(ChainError::UnsupportedJoint {
                joint: joint.name.clone(),
                kind: format!("{:?}", joint.joint_type).to_lowercase(),
            });
        }
    }
    let path_moving: Vec<String> = path
        .iter()
        .filter(|j| is_moving(j))
        .map(|j| j.name.clone())
        .collect();

    // The controlled joints (in path order) and the locked ones.
    let controlled: Vec<String> = match &sub.joints {
        None => path_moving.clone(),
        Some(names) => {
            for name in names {
                if !path_moving.contains(name) {
                    return Err(ChainError::NotOnPath {
                        joint: name.clone(),
                        role: "--joints",
                        path: path_moving.clone(),
                    });
                }
            }
            let in_order: Vec<String> = path_moving
                .iter()
                .filter(|j| names.contains(j))
                .cloned()
                .collect();
            if &in_order != names {
                return Err(ChainError::JointsOutOfOrder {
                    joints: names.clone(),
                    path: in_order,
                });
            }
            in_order
        }
    };
    for (name, value) in &sub.lock {
        if !path_moving.contains(name) || controlled.contains(name) {
            return Err(ChainError::NotOnPath {
                joint: name.clone(),
                role: "--lock",
                path: path_moving
                    .iter()
                    .filter(|j| !controlled.contains(j))
                    .cloned()
                    .collect(),
            });
        }
        if !value.is_finite() {
            return Err(ChainError::NotFinite {
                element: format!("--lock {name}"),
            });
        }
    }
    // Mimic joints: never ignored where they touch a controlled joint.
    for joint in &path {
        if let Some(m) = &joint.mimic {
            let leader_controlled = controlled.contains(&m.joint);
            if controlled.contains(&joint.name) || leader_controlled {
                return Err(ChainError::Mimic {
                    joint: joint.name.clone(),
                    leader: m.joint.clone(),
                });
            }
        }
    }

    let mut locked: Vec<(String, f64)> = Vec::new();
    let mut off_path: Vec<String> = Vec::new();
    // Fixed transform from the current body frame (or the root frame) to the current link.
    let mut acc_rotation = Matrix3::identity();
    let mut acc_translation = Vector3::zeros();
    let mut joints: Vec<Joint> = Vec::new();
    let mut bodies: Vec<BodyInertia> = Vec::new();
    // The links off the path hanging from `link` (placed at `rotation`, `translation` in the
    // current body's frame), merged into the current body (none: the ground).
    let merge_off_path = |link: &str,
                          rotation: Matrix3<f64>,
                          translation: Vector3<f64>,
                          body: Option<&mut BodyInertia>,
                          off_path: &mut Vec<String>|
     -> Result<(), ChainError> {
        let mut stack = vec![(link, rotation, translation)];
        let mut total = BodyInertia::zero();
        while let Some((l, r, t)) = stack.pop() {
            for j in child_joints.get(l).into_iter().flatten() {
                if on_path.contains(&j.name.as_str()) {
                    continue;
                }
                let q = if is_moving(j) {
                    off_path.push(j.name.clone());
                    default_lock(&joint_limits(j)?)
                } else {
                    0.0
                };
                let (jr, jp) = joint_transform(j, q)?;
                let (cr, ct) = (r * jr, t + r * jp);
                let child = links[j.child.link.as_str()];
                let inertia = link_inertia(child)?;
                if inertia.mass < 0.0 {
                    return Err(ChainError::ZeroMass {
                        link: child.name.clone(),
                    });
                }
                total = total.merged(&inertia.transformed(&cr, &ct));
                stack.push((j.child.link.as_str(), cr, ct));
            }
        }
        if let Some(body) = body {
            *body = body.merged(&total);
        }
        Ok(())
    };
    merge_off_path(root, acc_rotation, acc_translation, None, &mut off_path)?;
    for joint in &path {
        let child = links[joint.child.link.as_str()];
        check_link(child)?;
        if is_moving(joint) && controlled.contains(&joint.name) {
            let (r, p) = pose(&joint.origin, &format!("origin of joint '{}'", joint.name))?;
            let axis = joint_axis(joint)?;
            let damping = joint.dynamics.as_ref().map_or(0.0, |d| d.damping);
            if !damping.is_finite() {
                return Err(ChainError::NotFinite {
                    element: format!("dynamics of joint '{}'", joint.name),
                });
            }
            let limits = joint_limits(joint)?;
            joints.push(Joint {
                name: joint.name.clone(),
                child_link: child.name.clone(),
                kind: if joint.joint_type == urdf_rs::JointType::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                axis,
                origin_rotation: acc_rotation * r,
                origin_translation: acc_translation + acc_rotation * p,
                damping,
                limits,
            });
            bodies.push(link_inertia(child)?);
            acc_rotation = Matrix3::identity();
            acc_translation = Vector3::zeros();
        } else {
            let q = if is_moving(joint) {
                let limits = joint_limits(joint)?;
                let q = sub
                    .lock
                    .get(&joint.name)
                    .copied()
                    .unwrap_or_else(|| default_lock(&limits));
                if let Some((lo, hi)) = limits.position {
                    if !(lo..=hi).contains(&q) {
                        return Err(ChainError::LockOutsideLimits {
                            joint: joint.name.clone(),
                            value: q,
                            lower: lo,
                            upper: hi,
                        });
                    }
                }
                locked.push((joint.name.clone(), q));
                q
            } else {
                0.0
            };
            let (r, p) = joint_transform(joint, q)?;
            acc_translation += acc_rotation * p;
            acc_rotation *= r;
            if let Some(body) = bodies.last_mut() {
                let inertia = link_inertia(child)?;
                *body = body.merged(&inertia.transformed(&acc_rotation, &acc_translation));
            }
        }
        merge_off_path(
            &child.name,
            acc_rotation,
            acc_translation,
            bodies.last_mut(),
            &mut off_path,
        )?;
    }
    let tip_point = vector(&sub.tip_offset, "--tip-offset")?;
    let mut tip_offset = acc_translation + acc_rotation * tip_point;
    for (joint, body) in joints.iter().zip(&bodies) {
        if body.mass.is_nan() || body.mass <= 0.0 {
            return Err(ChainError::ZeroMass {
                link: joint.child_link.clone(),
            });
        }
        if let Some(detail) = not_positive_definite(&body.inertia_com()) {
            return Err(ChainError::InertiaNotPositiveDefinite {
                link: joint.child_link.clone(),
                detail: format!("{detail} (with the links merged into it)"),
            });
        }
    }
    let task = match options.task {
        Some(task) => task,
        None if !check_dof => Task::Xyz,
        None => match joints.len() {
            2 => Task::Xy,
            3 => Task::Xyz,
            _ => {
                return Err(ChainError::DofMismatch {
                    task: None,
                    joints: joints.iter().map(|j| j.name.clone()).collect(),
                })
            }
        },
    };
    if check_dof && joints.len() != task.dimension() {
        return Err(ChainError::DofMismatch {
            task: Some(task),
            joints: joints.iter().map(|j| j.name.clone()).collect(),
        });
    }
    // Rounding is not geometry: components far below the arm's size are 0.
    let size: f64 = joints
        .iter()
        .skip(1)
        .map(|j| j.origin_translation.norm())
        .sum::<f64>()
        + tip_offset.norm();
    let round = |v: &mut Vector3<f64>| {
        for c in v.iter_mut() {
            if c.abs() < OFFSET_TOLERANCE * size {
                *c = 0.0;
            }
        }
    };
    for j in joints.iter_mut().skip(1) {
        round(&mut j.origin_translation);
    }
    round(&mut tip_offset);
    Ok(ChainDescription {
        name: robot.name.clone(),
        root_link: root.into(),
        joints,
        bodies,
        tip_link: tip_link.into(),
        tip_offset,
        task,
        locked,
        off_path,
    })
}

impl<const N: usize> TryFrom<ChainDescription> for Chain<N> {
    type Error = ChainError;

    fn try_from(d: ChainDescription) -> Result<Self, ChainError> {
        if d.joints.len() != N {
            return Err(ChainError::SizeMismatch {
                expected: N,
                found: d.joints.len(),
            });
        }
        let mut kinematic_parameters = Vec::new();
        for offset in 1..=N {
            let (vector, frame) = if offset == N {
                (d.tip_offset, d.tip_link.as_str())
            } else {
                (
                    d.joints[offset].origin_translation,
                    d.joints[offset].name.as_str(),
                )
            };
            for (component, axis) in AXIS_NAMES.iter().enumerate() {
                if vector[component] != 0.0 {
                    kinematic_parameters.push(KinematicParameter {
                        offset,
                        component,
                        name: format!("{frame}.{axis}"),
                        nominal: vector[component],
                    });
                }
            }
        }
        // The task frame: the root frame turned so that its first axes are the task's.
        let turn = d.task.frame_rotation();
        let mut joints = d.joints.into_iter();
        let mut bodies = d.bodies.into_iter();
        let mut joints: [Joint; N] =
            std::array::from_fn(|_| joints.next().expect("length checked"));
        joints[0].origin_rotation = turn * joints[0].origin_rotation;
        joints[0].origin_translation = turn * joints[0].origin_translation;
        Ok(Chain {
            name: d.name,
            root_link: d.root_link,
            joints,
            bodies: std::array::from_fn(|_| bodies.next().expect("length checked")),
            tip_link: d.tip_link,
            tip_offset: d.tip_offset,
            task: d.task,
            gravity: turn * Vector3::new(0.0, 0.0, -9.81),
            kinematic_parameters,
        })
    }
}

/// Reads a URDF text into a `Chain<N>` with a sub-chain.
pub fn chain_from_str_with<const N: usize>(
    xml: &str,
    options: &ChainOptions,
) -> Result<Chain<N>, ChainError> {
    read_description_with(xml, options)?.try_into()
}

/// Reads a URDF text into a `Chain<N>`.
pub fn chain_from_str<const N: usize>(
    xml: &str,
    tip_link: &str,
    task: Task,
) -> Result<Chain<N>, ChainError> {
    read_description(xml, tip_link, task)?.try_into()
}

/// Reads the URDF at `path` into a `Chain<N>`.
pub fn chain_from_file<const N: usize>(
    path: &std::path::Path,
    tip_link: &str,
    task: Task,
) -> Result<Chain<N>, ChainError> {
    read_description_file(path, tip_link, task)?.try_into()
}

fn vector(v: &[f64; 3], element: &str) -> Result<Vector3<f64>, ChainError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v[0], v[1], v[2]))
    } else {
        Err(ChainError::NotFinite {
            element: element.into(),
        })
    }
}

/// URDF pose: R = Rz(yaw) Ry(pitch) Rx(roll), translation xyz.
fn pose(p: &urdf_rs::Pose, element: &str) -> Result<(Matrix3<f64>, Vector3<f64>), ChainError> {
    let rpy = vector(&p.rpy.0, element)?;
    let xyz = vector(&p.xyz.0, element)?;
    let r = Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z).into_inner();
    Ok((r, xyz))
}

fn check_link(link: &urdf_rs::Link) -> Result<(), ChainError> {
    let inertia = link_inertia(link)?;
    if inertia.mass < 0.0 {
        return Err(ChainError::ZeroMass {
            link: link.name.clone(),
        });
    }
    if inertia.mass > 0.0 {
        let i = &link.inertial.inertia;
        for (name, v) in [("ixx", i.ixx), ("iyy", i.iyy), ("izz", i.izz)] {
            if v <= 0.0 {
                return Err(ChainError::InertiaNotPositiveDefinite {
                    link: link.name.clone(),
                    detail: format!(
                        "{name} = {v} with mass {}: a link with mass needs positive moments \
                         of inertia (a massless frame may have mass 0 and inertia 0)",
                        inertia.mass
                    ),
                });
            }
        }
        if let Some(detail) = not_positive_definite(&inertia.inertia_com()) {
            return Err(ChainError::InertiaNotPositiveDefinite {
                link: link.name.clone(),
                detail,
            });
        }
    }
    Ok(())
}

/// Why a 3 x 3 inertia about a centre of mass is not positive definite (its principal
/// moments), or `None` if it is.
fn not_positive_definite(i: &Matrix3<f64>) -> Option<String> {
    if i.cholesky().is_some() {
        return None;
    }
    let mut e: Vec<f64> = i.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(f64::total_cmp);
    Some(format!(
        "principal moments {:.6e}, {:.6e}, {:.6e}: all must be positive",
        e[0], e[1], e[2]
    ))
}

/// The link's inertia in its own frame (a link without `<inertial>` has none).
fn link_inertia(link: &urdf_rs::Link) -> Result<BodyInertia, ChainError> {
    let element = format!("inertial of link '{}'", link.name);
    let inertial = &link.inertial;
    let (r, c) = pose(&inertial.origin, &element)?;
    let i = &inertial.inertia;
    let values = [
        i.ixx,
        i.ixy,
        i.ixz,
        i.iyy,
        i.iyz,
        i.izz,
        inertial.mass.value,
    ];
    if !values.iter().all(|v| v.is_finite()) {
        return Err(ChainError::NotFinite { element });
    }
    let inertia_com = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    Ok(BodyInertia::from_com(
        inertial.mass.value,
        c,
        r * inertia_com * r.transpose(),
    ))
}

/// The `<limit>` of a moving joint: position limits for `revolute` and `prismatic` joints
/// (none for `continuous`), effort and velocity where positive; a non-finite value is an
/// error naming the joint.
fn joint_limits(joint: &urdf_rs::Joint) -> Result<JointLimits, ChainError> {
    let l = &joint.limit;
    for value in [l.lower, l.upper, l.effort, l.velocity] {
        if !value.is_finite() {
            return Err(ChainError::NotFinite {
                element: format!("limit of joint '{}'", joint.name),
            });
        }
    }
    let bounded = matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
    );
    let positive = |v: f64| (v > 0.0).then_some(v);
    Ok(JointLimits {
        position: (bounded && l.lower < l.upper).then_some((l.lower, l.upper)),
        effort: positive(l.effort),
        velocity: positive(l.velocity),
    })
}

/// The chain of `robots/<file>` of this repository (the unit tests' robots).
#[cfg(test)]
pub(crate) fn robots_chain<const N: usize>(file: &str, tip: &str, task: Task) -> Chain<N> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(file);
    chain_from_file(&path, tip, task).unwrap()
}
