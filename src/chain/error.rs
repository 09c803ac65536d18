//! Errors of reading a robot description: each names the URDF element at fault.

use std::fmt;

use super::Task;

/// Why a URDF does not describe a chain this crate can control.
#[derive(Clone, Debug, PartialEq)]
pub enum ChainError {
    /// The file could not be read.
    Io { path: String, message: String },
    /// The text is not a well-formed URDF (urdf-rs' message).
    MalformedXml { message: String },
    /// A joint names a link that the description does not declare.
    UnknownLink { joint: String, link: String },
    /// A link is the child of more than one joint, or the joints form a cycle. (A link with
    /// several child joints is fine: the links off the path are merged, issue 19.)
    Loop { link: String },
    /// A joint type other than revolute, continuous, prismatic or fixed.
    UnsupportedJoint { joint: String, kind: String },
    /// A moving joint with a zero axis.
    ZeroAxis { joint: String },
    /// The tip link is not in the description.
    MissingTip { link: String },
    /// The number of moving joints n differs from the task dimension m (the law inverts Ĵ);
    /// `task: None`: no task given and n is neither 2 nor 3.
    DofMismatch {
        task: Option<Task>,
        joints: Vec<String>,
    },
    /// The chain was loaded into a `Chain<N>` of another size.
    SizeMismatch { expected: usize, found: usize },
    /// A moving link (with the links fixed to it) has no positive mass.
    ZeroMass { link: String },
    /// A link's inertia about its centre of mass is not positive definite (`detail`: which
    /// element, or the principal moments).
    InertiaNotPositiveDefinite { link: String, detail: String },
    /// The description is xacro, not URDF.
    Xacro,
    /// `--base` names no link of the description.
    MissingBase { link: String },
    /// The tip link does not hang below the base link.
    TipNotBelowBase { tip: String, base: String },
    /// `--joints` or `--lock` names a joint that is not a moving joint of the path (or, for
    /// `--lock`, one that is controlled); `path`: the joints it could name.
    NotOnPath {
        joint: String,
        role: &'static str,
        path: Vec<String>,
    },
    /// `--joints` lists the joints in another order than the path's (base to tip).
    JointsOutOfOrder {
        joints: Vec<String>,
        path: Vec<String>,
    },
    /// A mimic joint on the path is, or follows, a controlled joint.
    Mimic { joint: String, leader: String },
    /// A locked joint's value lies outside its position limits.
    LockOutsideLimits {
        joint: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    /// A number in the description is not finite.
    NotFinite { element: String },
    /// A task name other than `xy` or `xyz`.
    UnknownTask { task: String },
}

impl fmt::Display for ChainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, message } => write!(f, "cannot read {path}: {message}"),
            Self::MalformedXml { message } => write!(f, "malformed URDF: {message}"),
            Self::UnknownLink { joint, link } => {
                write!(
                    f,
                    "joint '{joint}' refers to link '{link}', which is not declared"
                )
            }
            Self::Loop { link } => write!(
                f,
                "link '{link}' closes a loop (it is the child of more than one joint, or a \
                 joint cycle passes through it); a URDF must be a tree"
            ),
            Self::UnsupportedJoint { joint, kind } => write!(
                f,
                "joint '{joint}' has type '{kind}'; supported: revolute, continuous, prismatic, \
                 fixed"
            ),
            Self::ZeroAxis { joint } => write!(f, "joint '{joint}' has a zero axis"),
            Self::MissingTip { link } => {
                write!(f, "tip link '{link}' is not in the description")
            }
            Self::DofMismatch {
                task: Some(task),
                joints,
            } => write!(
                f,
                "task '{task}' has m = {} coordinates but the chain has n = {} moving joints \
                 ({}); the controller inverts Ĵ, so n must equal m: name the controlled joints \
                 with --joints (the others are locked), or choose another --tip",
                task.dimension(),
                joints.len(),
                quoted(joints)
            ),
            Self::DofMismatch { task: None, joints } => write!(
                f,
                "the chain has n = {} moving joints ({}); the controller needs 2 (task xy, xz \
                 or yz) or 3 (task xyz): name them with --joints (the others are locked), or \
                 choose another --tip",
                joints.len(),
                quoted(joints)
            ),
            Self::SizeMismatch { expected, found } => write!(
                f,
                "the chain has {found} moving joints, the model type expects {expected}"
            ),
            Self::ZeroMass { link } => write!(
                f,
                "moving link '{link}' (with the links fixed to it) has no positive mass"
            ),
            Self::InertiaNotPositiveDefinite { link, detail } => write!(
                f,
                "link '{link}' has an inertia about its centre of mass that is not positive \
                 definite: {detail}"
            ),
            Self::Xacro => write!(
                f,
                "this is a xacro file, not a URDF: expand it first (`xacro robot.urdf.xacro > \
                 robot.urdf`, ROS' xacro) and pack the URDF it writes"
            ),
            Self::MissingBase { link } => {
                write!(f, "base link '{link}' (--base) is not in the description")
            }
            Self::TipNotBelowBase { tip, base } => write!(
                f,
                "tip link '{tip}' does not hang below the base link '{base}': choose a --base \
                 on the path from the root to the tip"
            ),
            Self::NotOnPath { joint, role, path } => write!(
                f,
                "{role} names joint '{joint}', which is not one of the moving joints it can name \
                 on the path from the base to the tip ({})",
                if path.is_empty() {
                    "none".to_string()
                } else {
                    quoted(path)
                }
            ),
            Self::JointsOutOfOrder { joints, path } => write!(
                f,
                "--joints {} : list them from the base to the tip ({})",
                quoted(joints),
                quoted(path)
            ),
            Self::Mimic { joint, leader } => write!(
                f,
                "joint '{joint}' mimics joint '{leader}' and one of them is controlled; the \
                 controller drives every joint independently: lock both (leave them out of \
                 --joints, --lock them consistently), or choose another --tip"
            ),
            Self::LockOutsideLimits {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "joint '{joint}' locked at {value}, outside its limits [{lower}, {upper}]: give \
                 --lock {joint}=VALUE inside them"
            ),
            Self::NotFinite { element } => write!(f, "{element} holds a non-finite number"),
            Self::UnknownTask { task } => {
                write!(
                    f,
                    "unknown task '{task}'; expected 'xy', 'xz', 'yz' or 'xyz'"
                )
            }
        }
    }
}

impl std::error::Error for ChainError {}

fn quoted(names: &[String]) -> String {
    let list: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    list.join(", ")
}
