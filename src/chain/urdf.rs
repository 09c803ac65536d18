//! Reading a URDF (with `urdf-rs`) into a [`Chain`]: the path from the root link to the last
//! link, fixed joints composed into the next moving joint's origin (or the tip offset) and
//! their child links' inertias merged into the moving link before them (parallel-axis
//! theorem about the merged centre of mass), the same as Pinocchio's URDF parser does.

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{
    BodyInertia, Chain, ChainError, Joint, JointKind, JointLimits, KinematicParameter, Task,
};

/// A chain of any length, before it is fixed into a `Chain<N>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainDescription {
    /// URDF robot name.
    pub name: String,
    /// Root link.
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
}

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// Reads the URDF at `path`; see [`read_description`].
pub fn read_description_file(
    path: &std::path::Path,
    tip_link: &str,
    task: Task,
) -> Result<ChainDescription, ChainError> {
    let text = std::fs::read_to_string(path).map_err(|e| ChainError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    read_description(&text, tip_link, task)
}

/// Reads a URDF text into a chain description with tip `tip_link` and task `task`;
/// checks the structure (serial, supported joints, tip present and beyond every moving
/// joint, n = m) and the inertias (every moving link with mass, every massive link with a
/// positive definite inertia about its centre of mass).
pub fn read_description(
    xml: &str,
    tip_link: &str,
    task: Task,
) -> Result<ChainDescription, ChainError> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| ChainError::MalformedXml {
        message: e.to_string(),
    })?;
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    for link in &robot.links {
        check_link(link)?;
    }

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
    for link in &robot.links {
        if let Some(js) = child_joints.get(link.name.as_str()) {
            if js.len() > 1 {
                return Err(ChainError::Branch {
                    link: link.name.clone(),
                    joints: js.iter().map(|j| j.name.clone()).collect(),
                });
            }
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] => {
            return Err(ChainError::Loop {
                link: robot
                    .links
                    .first()
                    .map(|l| l.name.clone())
                    .unwrap_or_default(),
            })
        }
        _ => {
            return Err(ChainError::MultipleRoots {
                links: roots.iter().map(|s| s.to_string()).collect(),
            })
        }
    };
    if !links.contains_key(tip_link) {
        return Err(ChainError::MissingTip {
            link: tip_link.into(),
        });
    }

    // Walk root to leaf; with one root, one parent per link and no branch, the walk visits
    // every link unless some links form a cycle apart from it.
    let mut walk = Vec::new();
    let mut link = root;
    while let Some(js) = child_joints.get(link) {
        let joint = js[0];
        walk.push(joint);
        link = &joint.child.link;
        if walk.len() > robot.joints.len() {
            return Err(ChainError::Loop { link: link.into() });
        }
    }
    if walk.len() + 1 != robot.links.len() {
        let visited: Vec<&str> = std::iter::once(root)
            .chain(walk.iter().map(|j| j.child.link.as_str()))
            .collect();
        let stray = robot
            .links
            .iter()
            .find(|l| !visited.contains(&l.name.as_str()))
            .map(|l| l.name.clone())
            .unwrap_or_default();
        return Err(ChainError::Loop { link: stray });
    }

    // Fixed transform from the current body frame (or the root frame) to the current link.
    let mut acc_rotation = Matrix3::identity();
    let mut acc_translation = Vector3::zeros();
    let mut joints: Vec<Joint> = Vec::new();
    let mut bodies: Vec<BodyInertia> = Vec::new();
    let mut tip_offset = (root == tip_link).then(Vector3::zeros);
    for joint in walk {
        let (r, p) = pose(&joint.origin, &format!("origin of joint '{}'", joint.name))?;
        let child = links[joint.child.link.as_str()];
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {
                acc_translation += acc_rotation * p;
                acc_rotation *= r;
                if let Some(body) = bodies.last_mut() {
                    let inertia = link_inertia(child)?;
                    *body = body.merged(&inertia.transformed(&acc_rotation, &acc_translation));
                }
            }
            urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic => {
                if tip_offset.is_some() {
                    return Err(ChainError::JointBeyondTip {
                        joint: joint.name.clone(),
                        tip: tip_link.into(),
                    });
                }
                let axis = vector(
                    &joint.axis.xyz.0,
                    &format!("axis of joint '{}'", joint.name),
                )?;
                if axis.norm() == 0.0 {
                    return Err(ChainError::ZeroAxis {
                        joint: joint.name.clone(),
                    });
                }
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
                    axis: axis.normalize(),
                    origin_rotation: acc_rotation * r,
                    origin_translation: acc_translation + acc_rotation * p,
                    damping,
                    limits,
                });
                bodies.push(link_inertia(child)?);
                acc_rotation = Matrix3::identity();
                acc_translation = Vector3::zeros();
            }
            ref other => {
                return Err(ChainError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
        if child.name == tip_link {
            tip_offset = Some(acc_translation);
        }
    }
    for (joint, body) in joints.iter().zip(&bodies) {
        if body.mass.is_nan() || body.mass <= 0.0 {
            return Err(ChainError::ZeroMass {
                link: joint.child_link.clone(),
            });
        }
        if body.inertia_com().cholesky().is_none() {
            return Err(ChainError::InertiaNotPositiveDefinite {
                link: joint.child_link.clone(),
            });
        }
    }
    if joints.len() != task.dimension() {
        return Err(ChainError::DofMismatch {
            task,
            joints: joints.iter().map(|j| j.name.clone()).collect(),
        });
    }
    Ok(ChainDescription {
        name: robot.name.clone(),
        root_link: root.into(),
        joints,
        bodies,
        tip_link: tip_link.into(),
        tip_offset: tip_offset.expect("the walk reaches every link, so the tip"),
        task,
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
        let mut joints = d.joints.into_iter();
        let mut bodies = d.bodies.into_iter();
        Ok(Chain {
            name: d.name,
            root_link: d.root_link,
            joints: std::array::from_fn(|_| joints.next().expect("length checked")),
            bodies: std::array::from_fn(|_| bodies.next().expect("length checked")),
            tip_link: d.tip_link,
            tip_offset: d.tip_offset,
            task: d.task,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            kinematic_parameters,
        })
    }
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
    if inertia.mass > 0.0 && inertia.inertia_com().cholesky().is_none() {
        return Err(ChainError::InertiaNotPositiveDefinite {
            link: link.name.clone(),
        });
    }
    Ok(())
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
