//! Serial chains read from URDF, and their kinematics and dynamics, in the Pinocchio style:
//! a constant model ([`Chain`]) and preallocated workspace ([`ChainData`]), with free
//! functions named after what they compute. See docs/chain.md.
//!
//! - [`urdf`]: reading a URDF into a [`Chain`] (fixed joints merged, inertias combined);
//! - [`kinematics`]: tip position, Jacobian J(θ), dJ/dt, kinematic regressor Yk(θ, ζ);
//! - [`dynamics`]: M (CRBA), C (Christoffel), g, RNEA, Slotine-Li regressor Yd, forward
//!   dynamics.
//!
//! Conventions (those of Featherstone's and Pinocchio's spatial algebra): spatial motion
//! vectors are [ω; v] (angular first), force vectors [n; f]; world-frame quantities are
//! expressed in the root link's frame; the model is generic over the number of moving joints
//! N with fixed-size nalgebra types, so nothing on the evaluation path allocates.

pub mod defaults;
pub mod dynamics;
mod error;
pub mod kinematics;
pub mod law;
mod spatial;
pub mod urdf;

#[cfg(test)]
mod sub_chain_tests;
#[cfg(test)]
mod tests;

use std::fmt;

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};

pub use error::ChainError;

/// The task coordinates: components of the position of the task point (the tip link's
/// origin, or a point of the tip link) in the base link's frame: two of them (planar arms)
/// or all three.
///
/// The chain computes in the *task frame*: the base frame turned so that its first m axes
/// are the task's ([`Task::frame_rotation`]; the identity for `xy` and `xyz`), so that the
/// task coordinates are always the first m components of the tip position and the rows of
/// the Jacobian. For `xz` the task frame's axes are (x, z, -y) of the base frame, for `yz`
/// (y, z, x); the chain's gravity is expressed in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// x = [px, py], m = 2.
    Xy,
    /// x = [px, pz], m = 2 (an arm moving in a vertical plane).
    Xz,
    /// x = [py, pz], m = 2.
    Yz,
    /// x = [px, py, pz], m = 3.
    Xyz,
}

impl Task {
    /// Every task, in the order the packer suggests planes.
    pub const ALL: [Task; 4] = [Task::Xy, Task::Xz, Task::Yz, Task::Xyz];

    /// The number m of task coordinates.
    pub fn dimension(self) -> usize {
        match self {
            Task::Xy | Task::Xz | Task::Yz => 2,
            Task::Xyz => 3,
        }
    }

    /// The base-frame components of the task coordinates (0 = x, 1 = y, 2 = z).
    pub fn components(self) -> &'static [usize] {
        match self {
            Task::Xy => &[0, 1],
            Task::Xz => &[0, 2],
            Task::Yz => &[1, 2],
            Task::Xyz => &[0, 1, 2],
        }
    }

    /// R with (task frame) = R (base frame): its rows are the base-frame unit vectors of
    /// the task frame's axes, the task's axes first (a proper rotation).
    pub fn frame_rotation(self) -> Matrix3<f64> {
        match self {
            Task::Xy | Task::Xyz => Matrix3::identity(),
            Task::Xz => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0),
            Task::Yz => Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
        }
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Task::Xy => "xy",
            Task::Xz => "xz",
            Task::Yz => "yz",
            Task::Xyz => "xyz",
        })
    }
}

impl std::str::FromStr for Task {
    type Err = ChainError;
    fn from_str(s: &str) -> Result<Self, ChainError> {
        match s {
            "xy" => Ok(Task::Xy),
            "xz" => Ok(Task::Xz),
            "yz" => Ok(Task::Yz),
            "xyz" => Ok(Task::Xyz),
            _ => Err(ChainError::UnknownTask { task: s.into() }),
        }
    }
}

/// How a moving joint moves its child link.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation by θ about the axis (URDF `revolute` or `continuous`).
    Revolute,
    /// Translation by θ along the axis (URDF `prismatic`).
    Prismatic,
}

/// A moving joint, with the fixed joints between it and the previous moving joint composed
/// into its origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The URDF name of the joint.
    pub name: String,
    /// The URDF name of the link it moves (the link whose frame is the body frame).
    pub child_link: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint (= body) frame.
    pub axis: Vector3<f64>,
    /// Rotation of the joint frame at θ = 0 relative to the previous body frame (the root
    /// frame for the first joint).
    pub origin_rotation: Matrix3<f64>,
    /// Position of the joint frame's origin in the previous body frame: the joint-origin
    /// offset d_i of the kinematic parametrization (for i ≥ 1).
    pub origin_translation: Vector3<f64>,
    /// Viscous friction coefficient (URDF `<dynamics damping>`), N m s/rad or N s/m.
    pub damping: f64,
    /// The URDF's `<limit>` of the joint, where it gives one.
    pub limits: JointLimits,
}

/// A joint's limits as its URDF `<limit>` states them; `None` where the URDF gives none
/// (a `continuous` joint has no position limits; urdf-rs reads an absent attribute as 0,
/// so a zero effort or velocity, or `lower >= upper`, counts as not given).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointLimits {
    /// `(lower, upper)`, rad or m, with lower < upper.
    pub position: Option<(f64, f64)>,
    /// Largest joint torque or force, N m or N.
    pub effort: Option<f64>,
    /// Largest joint rate, rad/s or m/s.
    pub velocity: Option<f64>,
}

/// The 10 inertial parameters of a body in its own frame, in Pinocchio's order
/// (`Inertia::toDynamicParameters`): [m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz], the
/// inertia taken about the body frame's origin (not the centre of mass).
pub type InertialParameters = [f64; 10];

/// Names of the 10 inertial parameters, in the order of [`InertialParameters`].
pub const INERTIAL_PARAMETER_NAMES: [&str; 10] = [
    "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
];

/// Rigid-body inertia in a body frame: mass, first moment h = m c and the rotational inertia
/// about the frame's origin. This representation is additive for bodies in the same frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment of mass m c about the origin, kg m.
    pub first_moment: Vector3<f64>,
    /// Inertia about the origin, kg m².
    pub inertia_origin: Matrix3<f64>,
}

impl BodyInertia {
    /// No mass.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            inertia_origin: Matrix3::zeros(),
        }
    }

    /// A body of mass `mass` with centre of mass `com` and inertia `inertia_com` about the
    /// centre of mass (axes of this frame).
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        let parallel_axis =
            mass * (com.norm_squared() * Matrix3::identity() - com * com.transpose());
        Self {
            mass,
            first_moment: mass * com,
            inertia_origin: inertia_com + parallel_axis,
        }
    }

    /// Centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.first_moment / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// Inertia about the centre of mass (parallel-axis theorem).
    pub fn inertia_com(&self) -> Matrix3<f64> {
        let c = self.com();
        self.inertia_origin
            - self.mass * (c.norm_squared() * Matrix3::identity() - c * c.transpose())
    }

    /// This body seen from a frame in which this body's frame has rotation `rotation` and
    /// origin `translation`.
    pub fn transformed(&self, rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Self {
        Self::from_com(
            self.mass,
            rotation * self.com() + translation,
            rotation * self.inertia_com() * rotation.transpose(),
        )
    }

    /// The sum of two bodies expressed in the same frame.
    pub fn merged(&self, other: &Self) -> Self {
        Self {
            mass: self.mass + other.mass,
            first_moment: self.first_moment + other.first_moment,
            inertia_origin: self.inertia_origin + other.inertia_origin,
        }
    }

    /// The 10 parameters in the order of [`InertialParameters`].
    pub fn parameters(&self) -> InertialParameters {
        let h = self.first_moment;
        let i = self.inertia_origin;
        [
            self.mass,
            h.x,
            h.y,
            h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }

    /// The body with the given 10 parameters (no physical-consistency check).
    pub fn from_parameters(p: &InertialParameters) -> Self {
        Self {
            mass: p[0],
            first_moment: Vector3::new(p[1], p[2], p[3]),
            inertia_origin: Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]),
        }
    }

    /// The 6x6 spatial inertia about the frame origin, acting on [ω; v]:
    /// [n; f] = [[Ī, h×], [-h×, m 1]] [ω; v].
    pub fn spatial(&self) -> Matrix6<f64> {
        let hx = self.first_moment.cross_matrix();
        let mut s = Matrix6::zeros();
        s.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&self.inertia_origin);
        s.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        s.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-hx));
        s.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.mass * Matrix3::identity()));
        s
    }
}

/// One named entry of the kinematic parameter vector ϕk: component `component` (0 = x,
/// 1 = y, 2 = z) of offset d_`offset` (1 ≤ offset ≤ N; d_N is the tip offset).
#[derive(Clone, Debug, PartialEq)]
pub struct KinematicParameter {
    /// Which offset: i in 1..N-1 for the origin of joint i (0-based, in body i-1's frame),
    /// N for the tip offset (in the last body's frame).
    pub offset: usize,
    /// Which component of the offset (0 = x, 1 = y, 2 = z).
    pub component: usize,
    /// A name for the variable description, e.g. `joint2.x` or `tip.y`.
    pub name: String,
    /// The value in the description the chain was read from, m.
    pub nominal: f64,
}

/// A serial chain of N moving joints (the constant model): joints, bodies (each with the
/// links fixed to it merged), tip offset, task, gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain<const N: usize> {
    /// The URDF robot name.
    pub name: String,
    /// The URDF name of the root (fixed) link.
    pub root_link: String,
    /// The moving joints, root to tip.
    pub joints: [Joint; N],
    /// Inertia of body i (the child link of joint i with its fixed children) in its frame.
    pub bodies: [BodyInertia; N],
    /// The URDF name of the tip link.
    pub tip_link: String,
    /// Position of the tip link's origin in the last body frame: offset d_N.
    pub tip_offset: Vector3<f64>,
    /// Which components of the tip position are the task coordinates.
    pub task: Task,
    /// Gravitational acceleration in the root frame, m/s² (default [0, 0, -9.81], as
    /// Pinocchio's `Model.gravity`; a horizontal arm with vertical axes feels none).
    pub gravity: Vector3<f64>,
    /// The kinematic parameters ϕk: the offset components d_i (i = 1..N) that are non-zero in
    /// the description, ordered by offset, then x, y, z.
    pub kinematic_parameters: Vec<KinematicParameter>,
}

impl<const N: usize> Chain<N> {
    /// d_i for i in 1..=N (d_N = tip offset).
    pub fn offset(&self, i: usize) -> Vector3<f64> {
        if i == N {
            self.tip_offset
        } else {
            self.joints[i].origin_translation
        }
    }

    /// The nominal kinematic parameter vector ϕk (length [`Self::kinematic_parameters`]).
    pub fn phi_k(&self) -> Vec<f64> {
        self.kinematic_parameters
            .iter()
            .map(|p| p.nominal)
            .collect()
    }

    /// A copy of this chain with the offsets given by `phi_k` (same order as
    /// [`Self::kinematic_parameters`]); the other offset components stay zero.
    pub fn with_phi_k(&self, phi_k: &[f64]) -> Self {
        let mut c = self.clone();
        for (p, &v) in self.kinematic_parameters.iter().zip(phi_k) {
            if p.offset == N {
                c.tip_offset[p.component] = v;
            } else {
                c.joints[p.offset].origin_translation[p.component] = v;
            }
        }
        c
    }

    /// The dynamic parameter vector ϕd: the 10 [`InertialParameters`] of each body in turn.
    pub fn phi_d(&self) -> [InertialParameters; N] {
        std::array::from_fn(|i| self.bodies[i].parameters())
    }

    /// Names of the entries of ϕd, `link.param` in the order of [`Self::phi_d`].
    pub fn phi_d_names(&self) -> Vec<String> {
        self.joints
            .iter()
            .flat_map(|j| {
                INERTIAL_PARAMETER_NAMES
                    .iter()
                    .map(move |p| format!("{}.{p}", j.child_link))
            })
            .collect()
    }

    /// A copy of this chain with the bodies' inertial parameters `phi_d`.
    pub fn with_phi_d(&self, phi_d: &[InertialParameters; N]) -> Self {
        let mut c = self.clone();
        for (b, p) in c.bodies.iter_mut().zip(phi_d) {
            *b = BodyInertia::from_parameters(p);
        }
        c
    }

    /// The viscous friction coefficients of the joints.
    pub fn damping(&self) -> SVector<f64, N> {
        SVector::from_fn(|i, _| self.joints[i].damping)
    }
}

/// Preallocated workspace of the algorithms for a configuration θ (the Pinocchio `Data`):
/// filled by [`kinematics::forward_kinematics`], read by the others.
#[derive(Clone, Copy, Debug)]
pub struct ChainData<const N: usize> {
    /// The configuration these placements are for.
    pub q: SVector<f64, N>,
    /// Rotation of body i in the root frame.
    pub rotation: [Matrix3<f64>; N],
    /// Origin of body i in the root frame.
    pub position: [Vector3<f64>; N],
    /// Joint i's motion subspace S_i in the root frame (spatial [ω; v] about the root origin).
    pub motion_subspace: [Vector6<f64>; N],
    /// Tip position in the root frame.
    pub tip: Vector3<f64>,
}

impl<const N: usize> Default for ChainData<N> {
    fn default() -> Self {
        Self {
            q: SVector::zeros(),
            rotation: [Matrix3::identity(); N],
            position: [Vector3::zeros(); N],
            motion_subspace: [Vector6::zeros(); N],
            tip: Vector3::zeros(),
        }
    }
}
