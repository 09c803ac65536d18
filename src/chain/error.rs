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
    /// A link is the child of more than one joint, or the joints form a cycle.
    Loop { link: String },
    /// A link is the parent of more than one joint: a tree, not a serial chain.
    Branch { link: String, joints: Vec<String> },
    /// More than one link has no parent joint (the description is not connected).
    MultipleRoots { links: Vec<String> },
    /// A joint type other than revolute, continuous, prismatic or fixed.
    UnsupportedJoint { joint: String, kind: String },
    /// A moving joint with a zero axis.
    ZeroAxis { joint: String },
    /// The tip link is not in the description.
    MissingTip { link: String },
    /// A moving joint lies beyond the tip link: it would not move the tip.
    JointBeyondTip { joint: String, tip: String },
    /// The number of moving joints n differs from the task dimension m (the law inverts Ĵ).
    DofMismatch { task: Task, joints: Vec<String> },
    /// The chain was loaded into a `Chain<N>` of another size.
    SizeMismatch { expected: usize, found: usize },
    /// A moving link (with the links fixed to it) has no positive mass.
    ZeroMass { link: String },
    /// A link's inertia about its centre of mass is not positive definite.
    InertiaNotPositiveDefinite { link: String },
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
                 joint cycle passes through it); only serial chains are supported"
            ),
            Self::Branch { link, joints } => write!(
                f,
                "link '{link}' branches into joints {}; only serial chains are supported",
                quoted(joints)
            ),
            Self::MultipleRoots { links } => write!(
                f,
                "links {} have no parent joint; the description must be one connected chain",
                quoted(links)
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
            Self::JointBeyondTip { joint, tip } => write!(
                f,
                "moving joint '{joint}' lies beyond the tip link '{tip}' and would not move it"
            ),
            Self::DofMismatch { task, joints } => write!(
                f,
                "task '{task}' has m = {} coordinates but the chain has n = {} moving joints \
                 ({}); the controller inverts Ĵ, so n must equal m",
                task.dimension(),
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
            Self::InertiaNotPositiveDefinite { link } => write!(
                f,
                "link '{link}' has an inertia about its centre of mass that is not positive \
                 definite"
            ),
            Self::NotFinite { element } => write!(f, "{element} holds a non-finite number"),
            Self::UnknownTask { task } => {
                write!(f, "unknown task '{task}'; expected 'xy' or 'xyz'")
            }
        }
    }
}

impl std::error::Error for ChainError {}

fn quoted(names: &[String]) -> String {
    let list: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    list.join(", ")
}
