//! The paper's adaptive inverse-Jacobian law (22)-(26) and the comparison laws (41), (42)
//! for any [`Chain`] with n = m moving joints (task xy or xyz): the general form of
//! `crate::control` (which writes the 2-DOF regressors out by hand). See docs/robots.md.
//!
//! Parametrisation (docs/chain.md):
//! - the kinematic estimate ϕ̂k is held in the full offset matrix d̂ = [d̂_1 .. d̂_N]
//!   (3 x N, column k-1 = offset d_k in body k-1's frame, d_N the tip offset) with an
//!   *active* mask: the entries that are non-zero in the nominal description are ϕk, the
//!   others stay at 0 and are never adapted. Ĵ is the Jacobian of the chain whose offsets
//!   are d̂ (= J0 + Σ ϕ̂k,i Ji, affine in ϕ̂k); Ykᵀ and the ϕ̂k-part of dĴ/dt come from the
//!   offset regressor blocks [ω_{k-1}(ζ)×] W_{k-1};
//! - the dynamic estimate ϕ̂d is the 11 x N matrix [`DynamicParameters`]: rows 0-9 of
//!   column b the inertial parameters of body b (Pinocchio order), row 10
//!   ([`FRICTION_ROW`]) the viscous friction coefficient d_b of joint b (URDF
//!   `<dynamics damping>`), with an active mask: the inertial entries whose regressor
//!   column is not identically zero (checked numerically, [`dynamic_structure`]) and the
//!   friction of every joint whose description declares a damping > 0. The regressor Yd
//!   uses the nominal geometry (the description's offsets) and the controller's gravity, as
//!   the paper's Yd uses the known l1 in a3 = l1 (m cx)2: the kinematic uncertainty enters
//!   the law through Ĵ only. Its friction column of joint b is θ̇r_b in row b (the term
//!   D̂ θ̇r of Yd ϕ̂d; docs/robot-controller.md, "Joint friction");
//! - the actuator estimate ϕ̂a, one per joint, through diag(δo) ϕ̂a as in (22), (26).
//!
//! Fixed sizes: N is a const generic and every quantity on the step path is a fixed-size
//! nalgebra matrix or [`ChainData`] on the stack; [`evaluate`] does not allocate.

#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, Matrix2, Matrix3, SMatrix, SVector, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::dynamics::{bilinear_coefficients, crba, dynamic_regressor};
use super::kinematics::{
    forward_kinematics, jacobian, jacobian_time_derivative, offset_regressor_blocks,
};
use super::spatial::{cross_motion, join, motion_to_child};
use super::{Chain, ChainData, JointKind};
use crate::control::{DesignRuleViolation, Law};
use crate::math;

/// Offsets d_1..d_N as the columns of a 3 x N matrix (the full kinematic parameter vector).
pub type Offsets<const N: usize> = SMatrix<f64, 3, N>;
/// Inertial parameters of the N bodies as the columns of a 10 x N matrix.
pub type Inertials<const N: usize> = SMatrix<f64, 10, N>;
/// The rows of ϕd per body: its 10 inertial parameters and its joint's viscous friction.
pub const DYNAMIC_ROWS: usize = 11;
/// The row of ϕd that holds joint b's viscous friction coefficient d_b (N m s/rad, or
/// N s/m for a prismatic joint): the plant's friction torque is d_b θ̇_b
/// ([`super::dynamics::forward_dynamics`]).
pub const FRICTION_ROW: usize = 10;
/// The dynamic parameters ϕd of the general law: column b holds body b's inertial
/// parameters (rows 0-9, [`Inertials`]) and joint b's viscous friction ([`FRICTION_ROW`]).
pub type DynamicParameters<const N: usize> = SMatrix<f64, DYNAMIC_ROWS, N>;

/// The estimates of the general law ([`crate::adaptive::Estimates`]): ϕ̂k in the full
/// offset matrix d̂ (3 x N, column k-1 the offset d_k, inactive entries 0), ϕ̂d the 11 x N
/// [`DynamicParameters`] (column b body b's inertial parameters and joint b's friction),
/// ϕ̂a one per joint. The same type carries their rates in [`RobotOutput::rates`].
pub type RobotEstimates<const N: usize> = crate::adaptive::Estimates<N, 3, N, DYNAMIC_ROWS, N>;

impl<const N: usize> RobotEstimates<N> {
    /// The nominal model of a description: its offsets, its inertial parameters and joint
    /// damping, and ϕ̂a = 0 (K = KT assumed).
    pub fn nominal(chain: &Chain<N>) -> Self {
        Self {
            phi_k: nominal_offsets(chain),
            phi_d: nominal_dynamic_parameters(chain),
            phi_a: SVector::zeros(),
        }
    }
}

/// The offsets d_1..d_N of a chain.
pub fn nominal_offsets<const N: usize>(chain: &Chain<N>) -> Offsets<N> {
    let mut d = Offsets::<N>::zeros();
    for k in 1..=N {
        d.set_column(k - 1, &chain.offset(k));
    }
    d
}

/// The inertial parameters of a chain's bodies.
pub fn nominal_inertials<const N: usize>(chain: &Chain<N>) -> Inertials<N> {
    Inertials::<N>::from_fn(|r, b| chain.bodies[b].parameters()[r])
}

/// The dynamic parameters of a description: its bodies' inertial parameters and its
/// joints' damping (row [`FRICTION_ROW`]).
pub fn nominal_dynamic_parameters<const N: usize>(chain: &Chain<N>) -> DynamicParameters<N> {
    let inertials = nominal_inertials(chain);
    DynamicParameters::<N>::from_fn(|r, b| {
        if r == FRICTION_ROW {
            chain.joints[b].damping
        } else {
            inertials[(r, b)]
        }
    })
}

/// The joints whose friction the law adapts: those whose description declares a viscous
/// friction `<dynamics damping>` > 0. A URDF without `<dynamics>` (or with damping 0, the
/// URDF default) declares a frictionless joint, and its law is the paper's, bit for bit.
pub fn friction_mask<const N: usize>(chain: &Chain<N>) -> SVector<bool, N> {
    SVector::from_fn(|b, _| chain.joints[b].damping > 0.0)
}

/// The active entries of d̂: those that are ϕk ([`Chain::kinematic_parameters`]).
pub fn kinematic_mask<const N: usize>(chain: &Chain<N>) -> SMatrix<bool, 3, N> {
    let mut mask = SMatrix::<bool, 3, N>::from_element(false);
    for p in &chain.kinematic_parameters {
        mask[(p.component, p.offset - 1)] = true;
    }
    mask
}

/// What the numerical analysis of the dynamic regressor found ([`dynamic_structure`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicStructure<const N: usize> {
    /// Entries of ϕd that are adapted: the inertial entries whose regressor column is not
    /// identically zero and the friction of the joints of [`friction_mask`].
    pub active: SMatrix<bool, DYNAMIC_ROWS, N>,
    /// The number of base parameters: the rank of the regressor stacked over random
    /// states (Gautier-Khalil), ≤ the number of active entries.
    pub base_parameters: usize,
}

/// Stacks Yd(θ, θ̇, θ̇r, θ̈r) of the nominal chain over `samples` pseudo-random states
/// (deterministic) and returns the non-zero columns and the numerical rank (singular values
/// above 1e-9 of the largest). The inertial columns alone decide which inertial entries
/// are active; the friction columns of [`friction_mask`] (θ̇r_b in row b) are active by
/// declaration and enter the rank. The rank is the number of base parameters; the remaining
/// linear dependencies among the active columns are harmless to the adaptation law (their
/// null-space combination does not enter Yd ϕ̂d, hence not u, and the Lyapunov argument of
/// the paper needs no identifiability), so the law adapts the active entries themselves,
/// which keep their physical names, rather than the base combinations.
pub fn dynamic_structure<const N: usize>(chain: &Chain<N>, samples: usize) -> DynamicStructure<N> {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut uniform = |r: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        r * (2.0 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
    };
    let rows = samples * N;
    let friction = friction_mask(chain);
    let frictional: Vec<usize> = (0..N).filter(|&b| friction[b]).collect();
    let mut stacked = DMatrix::<f64>::zeros(rows, 10 * N);
    let mut friction_columns = DMatrix::<f64>::zeros(rows, frictional.len());
    let mut data = ChainData::<N>::default();
    for s in 0..samples {
        let q = SVector::<f64, N>::from_fn(|_, _| uniform(3.0));
        let qd = SVector::<f64, N>::from_fn(|_, _| uniform(2.0));
        let qd_r = SVector::<f64, N>::from_fn(|_, _| uniform(2.0));
        let qdd_r = SVector::<f64, N>::from_fn(|_, _| uniform(5.0));
        forward_kinematics(chain, &mut data, &q);
        let y = dynamic_regressor(chain, &data, &qd, &qd_r, &qdd_r);
        for b in 0..N {
            for c in 0..10 {
                for r in 0..N {
                    stacked[(s * N + r, b * 10 + c)] = y[b][(r, c)];
                }
            }
        }
        for (k, &b) in frictional.iter().enumerate() {
            friction_columns[(s * N + b, k)] = qd_r[b];
        }
    }
    let scale = stacked.amax().max(f64::MIN_POSITIVE);
    let active = SMatrix::<bool, DYNAMIC_ROWS, N>::from_fn(|c, b| {
        if c == FRICTION_ROW {
            friction[b]
        } else {
            (0..rows).any(|r| stacked[(r, b * 10 + c)].abs() > 1e-12 * scale)
        }
    });
    let stacked = if frictional.is_empty() {
        stacked
    } else {
        let mut all = DMatrix::<f64>::zeros(rows, 10 * N + frictional.len());
        all.columns_mut(0, 10 * N).copy_from(&stacked);
        all.columns_mut(10 * N, frictional.len())
            .copy_from(&friction_columns);
        all
    };
    let sv = stacked.singular_values();
    let smax = sv.max();
    let base_parameters = sv.iter().filter(|&&v| v > 1e-9 * smax).count();
    DynamicStructure {
        active,
        base_parameters,
    }
}

/// Gains of the general law (Sec. 3.3, [`crate::adaptive::Gains`]), diagonal matrices by
/// their diagonals; Γk in the layout of d̂, Γd in that of ϕ̂d ([`DynamicParameters`]).
/// Entries of Γk, Γd for inactive parameters are 0 (they are never adapted).
pub type RobotGains<const N: usize> = crate::adaptive::Gains<N, 3, N, DYNAMIC_ROWS, N>;

/// Scalars from which [`RobotGains::for_chain`] derives the default gains of a robot
/// (docs/robots.md, "Choosing the gains").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainRule {
    /// α, 1/s: the task-space error decays like exp(-α t) once s ≈ 0.
    pub alpha: f64,
    /// φ, s (α φ ≤ 1).
    pub phi: f64,
    /// κ, 1/s: the joint loop's bandwidth, Kr_i = κ max_θ M_ii(θ).
    pub kappa: f64,
    /// γk, 1/s: the rate of the kinematic adaptation, Γk = γk α (L / v)² on every active
    /// offset (L the reach, v the task speed of the trajectory): (24) with
    /// |Yk(θ, θ̇r)| ≈ v / L and Δx ≈ -Yk Δϕk / α gives dΔϕk/dt ≈ -γk Δϕk.
    pub gamma_k: f64,
    /// γd (dimensionless): Γd_j = γd p_j² / M_ref (s²/rad²), p_j the parameter's scale.
    pub gamma_d: f64,
    /// γa (dimensionless): Γa_i = γa / M_ref (s²/rad).
    pub gamma_a: f64,
}

impl GainRule {
    /// The defaults: α = 3, φ = 0.1, κ = 10, γk = 0.5, γd = 1, γa = 0.1.
    pub const DEFAULT: GainRule = GainRule {
        alpha: 3.0,
        phi: 0.1,
        kappa: 10.0,
        gamma_k: 0.03,
        gamma_d: 30.0,
        gamma_a: 0.1,
    };
}

/// Joint configurations the gain rule and [`home_configuration`] look at: every
/// combination of {-1, -0.5, 0, 0.5, 1} rad per revolute joint and {-0.1, 0, 0.1} m per
/// prismatic joint (5^N · 3^P points, at most 125 for N = 3).
fn configuration_grid<const N: usize>(chain: &Chain<N>) -> Vec<SVector<f64, N>> {
    let values = |i: usize| -> &'static [f64] {
        match chain.joints[i].kind {
            JointKind::Revolute => &[-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5],
            JointKind::Prismatic => &[-0.1, 0.0, 0.1],
        }
    };
    let mut out = vec![SVector::<f64, N>::zeros()];
    for i in 0..N {
        out = out
            .into_iter()
            .flat_map(|q| {
                values(i).iter().map(move |&v| {
                    let mut q = q;
                    q[i] = v;
                    q
                })
            })
            .collect();
    }
    out
}

/// The largest M_ii over the configuration grid (kg m² or kg), per joint.
fn inertia_scale<const N: usize>(chain: &Chain<N>) -> SVector<f64, N> {
    let mut data = ChainData::<N>::default();
    let mut scale = SVector::<f64, N>::zeros();
    for q in configuration_grid(chain) {
        forward_kinematics(chain, &mut data, &q);
        let m = crba(chain, &data);
        for i in 0..N {
            scale[i] = scale[i].max(m[(i, i)]);
        }
    }
    scale
}

/// The reach of the arm: the sum of the offsets' lengths |d_1| + .. + |d_N|, m.
pub fn reach<const N: usize>(chain: &Chain<N>) -> f64 {
    (1..=N).map(|k| chain.offset(k).norm()).sum()
}

/// A circle of radius 0.05 L (L the reach) at 2 rad/s in the plane of the first two task
/// axes (xy), through the tip of the
/// [`home_configuration`] at t = 0 (xd(0) = x(home): the arm starts on the reference, so
/// the kinematic adaptation (24) does not start by explaining an initial offset): the law's
/// tests and benches use it; the generated controller's default reference is
/// [`super::defaults::default_circle`].
pub fn default_circle<const N: usize>(chain: &Chain<N>) -> TaskCircle<N> {
    circle_through_home(
        chain,
        SVector::from_fn(|r, _| if r == 0 { 1.0 } else { 0.0 }),
        SVector::from_fn(|r, _| if r == 1 { 1.0 } else { 0.0 }),
    )
}

/// [`default_circle`] in the plane of the axes `a`, `b` (orthonormal for a circle): centre
/// c = x(home) - r b, phase 0, so that xd(0) = c + r b = x(home).
pub fn circle_through_home<const N: usize>(
    chain: &Chain<N>,
    a: SVector<f64, N>,
    b: SVector<f64, N>,
) -> TaskCircle<N> {
    let home = home_configuration(chain);
    let mut data = ChainData::<N>::default();
    forward_kinematics(chain, &mut data, &home);
    let radius = 0.05 * reach(chain);
    TaskCircle {
        center: SVector::from_fn(|r, _| data.tip[r]) - radius * b,
        radius,
        rate: 2.0,
        phase: 0.0,
        axis_a: a,
        axis_b: b,
    }
}

/// The home pose of [`super::defaults::home_configuration`]: the best-conditioned pose of
/// the grid inside the joint limits (one definition for the law, the controller and the
/// plant).
pub fn home_configuration<const N: usize>(chain: &Chain<N>) -> SVector<f64, N> {
    super::defaults::home_configuration(chain)
}

impl<const N: usize> RobotGains<N> {
    /// The default gains of a robot by `rule` for a trajectory of task speed `task_speed`
    /// (m/s) (docs/robots.md): Kr_i = κ max M_ii, K = 1 N m/A, Kv = κ M_ref / L² (task),
    /// Kp = α Kv, Γk = γk α (L / v)² on the active offsets,
    /// Γd_j = γd p_j² / M_ref with p_j = max(|ϕd,j|, 0.1 max |ϕd| of its kind (mass, first
    /// moment, inertia)) on the active inertial entries and p_j = the declared damping d_b
    /// on an active friction entry, Γa = γa / M_ref; M_ref = max_i max M_ii.
    pub fn for_chain(
        chain: &Chain<N>,
        structure: &DynamicStructure<N>,
        rule: &GainRule,
        task_speed: f64,
    ) -> Self {
        let m_scale = inertia_scale(chain);
        let m_ref = m_scale.max().max(f64::MIN_POSITIVE);
        let reach = reach(chain).max(1e-3);
        let gamma_k = rule.gamma_k * rule.alpha * (reach / task_speed.max(1e-6)).powi(2);
        let kv = SVector::<f64, N>::repeat(rule.kappa * m_ref / (reach * reach));
        let kmask = kinematic_mask(chain);
        let phi_d = nominal_inertials(chain);
        // Scale of each kind of parameter among the active entries.
        let kind = |c: usize| match c {
            0 => 0,
            1..=3 => 1,
            _ => 2,
        };
        let mut kind_max = [0.0f64; 3];
        for b in 0..N {
            for c in 0..10 {
                if structure.active[(c, b)] {
                    kind_max[kind(c)] = kind_max[kind(c)].max(phi_d[(c, b)].abs());
                }
            }
        }
        // A kind whose every nominal entry is 0 (ROS-Industrial descriptions put each
        // link's mass at its origin: every first moment 0) gets the scale of a uniform
        // rod of the body's mass along its link, m_b l_b / 2 (first moments) and
        // m_b l_b^2 / 12 (inertias), l_b = |d_(b+1)| (the reach / N where that is 0): the
        // size the estimates must be able to reach, from the URDF alone.
        let fallback = |k: usize| -> f64 {
            (0..N)
                .map(|b| {
                    let l = chain.offset(b + 1).norm();
                    let l = if l > 0.0 { l } else { reach / N as f64 };
                    let m = chain.bodies[b].mass.max(0.0);
                    match k {
                        1 => m * l / 2.0,
                        _ => m * l * l / 12.0,
                    }
                })
                .fold(0.0, f64::max)
        };
        for k in 1..3 {
            if kind_max[k] == 0.0 {
                kind_max[k] = fallback(k);
            }
        }
        let gamma_d = DynamicParameters::<N>::from_fn(|c, b| {
            if !structure.active[(c, b)] {
                return 0.0;
            }
            if c == FRICTION_ROW {
                // Each friction coefficient relative to its own size, as the inertial
                // entries: (25) moves d̂_b / d_b at the rate of the others' ϕ̂d,j / p_j.
                let d = chain.joints[b].damping;
                return rule.gamma_d * d * d / m_ref;
            }
            let p = phi_d[(c, b)].abs().max(0.1 * kind_max[kind(c)]);
            let p = if p > 0.0 { p } else { 1.0 };
            rule.gamma_d * p * p / m_ref
        });
        Self {
            alpha: rule.alpha,
            phi: rule.phi,
            kr: m_scale.map(|m| rule.kappa * m.max(f64::MIN_POSITIVE)),
            k: SVector::repeat(1.0),
            kv,
            kp: rule.alpha * kv,
            gamma_k: Offsets::<N>::from_fn(|r, c| if kmask[(r, c)] { gamma_k } else { 0.0 }),
            gamma_d,
            gamma_a: SVector::repeat(rule.gamma_a / m_ref),
        }
    }

    /// The design rules of Sec. 3.3 (as [`crate::control::Gains::validate`]) on the active
    /// entries: α > 0, φ ≥ 0, αφ ≤ 1, Kr, K, Kv, Kp > 0, Γk, Γd > 0 where active, Γa ≥ 0,
    /// everything finite. Indices are 1-based positions among the active entries.
    pub fn validate(
        &self,
        kinematic: &SMatrix<bool, 3, N>,
        dynamic: &SMatrix<bool, DYNAMIC_ROWS, N>,
    ) -> Result<(), DesignRuleViolation> {
        let fail = |parameter, index, rule, value| {
            Err(DesignRuleViolation {
                parameter,
                index,
                rule,
                value,
            })
        };
        let scalar = |name, v: f64, ok: bool, rule| {
            if !v.is_finite() {
                fail(name, None, "must be finite", v)
            } else if !ok {
                fail(name, None, rule, v)
            } else {
                Ok(())
            }
        };
        scalar(
            "alpha",
            self.alpha,
            self.alpha > 0.0,
            "must be > 0 (Sec. 3.3)",
        )?;
        scalar("phi", self.phi, self.phi >= 0.0, "must be >= 0 (Sec. 3.3)")?;
        scalar(
            "phi",
            self.phi,
            self.alpha * self.phi <= 1.0,
            "must satisfy alpha*phi <= 1 (Sec. 3.3)",
        )?;
        let all = |name, values: &mut dyn Iterator<Item = f64>, positive: bool, rule| {
            for (i, v) in values.enumerate() {
                if !v.is_finite() {
                    return fail(name, Some(i + 1), "must be finite", v);
                }
                if (positive && v <= 0.0) || v < 0.0 {
                    return fail(name, Some(i + 1), rule, v);
                }
            }
            Ok(())
        };
        const POS: &str = "must be > 0 (positive definite, Sec. 3.3)";
        all("Kr", &mut self.kr.iter().copied(), true, POS)?;
        all("K", &mut self.k.iter().copied(), true, POS)?;
        all("Kv", &mut self.kv.iter().copied(), true, POS)?;
        all("Kp", &mut self.kp.iter().copied(), true, POS)?;
        all(
            "Gamma_k",
            &mut self
                .gamma_k
                .iter()
                .zip(kinematic.iter())
                .filter(|(_, &a)| a)
                .map(|(&v, _)| v),
            true,
            POS,
        )?;
        all(
            "Gamma_d",
            &mut self
                .gamma_d
                .iter()
                .zip(dynamic.iter())
                .filter(|(_, &a)| a)
                .map(|(&v, _)| v),
            true,
            POS,
        )?;
        all(
            "Gamma_a",
            &mut self.gamma_a.iter().copied(),
            false,
            "must be >= 0 (0 disables actuator adaptation)",
        )
    }
}

pub use crate::adaptive::matrix_bits;

/// The robust options of `crate::robust` for any arm ([`crate::adaptive::Limits`]):
/// current limit (anti-windup by conditional integration) and a box for the kinematic
/// estimate d̂ (inactive entries ±∞). ±∞ switch them off.
pub type RobotRobustness<const N: usize> = crate::adaptive::Limits<N, 3, N>;

/// Sampled measurements θ, θ̇, x, ẋ (the task coordinates of the tip).
pub type RobotMeasurement<const N: usize> = crate::adaptive::Measurement<N>;

/// The desired task state xd, ẋd, ẍd.
pub type TaskDesired<const N: usize> = crate::trajectory::Desired<N>;

/// The built-in reference for m = 2 or 3: xd(t) = c + r (sin(ϕ0 + ω t) a + cos(ϕ0 + ω t) b).
/// With a = e1, b = e2 and m = 2 it is the paper's circle; orthonormal a, b give a circle of
/// radius r in the plane they span (a tilted plane for m = 3), other a, b an ellipse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskCircle<const N: usize> {
    pub center: SVector<f64, N>,
    pub radius: f64,
    pub rate: f64,
    pub phase: f64,
    pub axis_a: SVector<f64, N>,
    pub axis_b: SVector<f64, N>,
}

impl<const N: usize> TaskCircle<N> {
    /// xd, ẋd, ẍd at `t`, analytically.
    #[inline]
    pub fn sample(&self, t: f64) -> TaskDesired<N> {
        let (s, c) = math::sin_cos(self.phase + self.rate * t);
        let r = self.radius;
        let w = self.rate;
        TaskDesired {
            x: self.center + r * (s * self.axis_a + c * self.axis_b),
            x_dot: (r * w) * (c * self.axis_a - s * self.axis_b),
            x_ddot: (-r * w * w) * (s * self.axis_a + c * self.axis_b),
        }
    }
}

pub use crate::trajectory::TaskSmoothStart;

/// Everything [`RobotLaw::evaluate`] computes at one sample ([`crate::adaptive::Output`],
/// as `crate::control::ControlOutput`); [`sigma_min`] of `j_hat` is the diagnostic the
/// generated controller reports.
pub type RobotOutput<const N: usize> =
    crate::adaptive::Output<N, 3, N, DYNAMIC_ROWS, N, ChainSample<N>>;

/// det Ĵ and ∂det Ĵ/∂d̂ (3 x N, as the offsets d̂) for a generated chain at the placements
/// `placed` (with the estimated offsets): Ĵ is affine in d̂ and ∂(Ĵ ζ)/∂d̂_k is the block
/// k of `offset_regressor_blocks(placed, ζ)` (its first N rows), so ∂det/∂d̂_k =
/// Σ_j block_k(e_j)ᵀ adj(Ĵ)_j,: as for the paper's arm.
pub fn chain_det_gradient<const N: usize>(
    placed: &ChainData<N>,
    j_hat: &SMatrix<f64, N, N>,
) -> (f64, Offsets<N>) {
    let adj = crate::adaptive::adjugate(j_hat);
    let mut grad = Offsets::<N>::zeros();
    for j in 0..N {
        let blocks = offset_regressor_blocks(placed, &SVector::from_fn(|r, _| f64::from(r == j)));
        let a = Vector3::from_fn(|r, _| if r < N { adj[(j, r)] } else { 0.0 });
        for (k, block) in blocks.iter().enumerate() {
            let col = block.transpose() * a;
            for c in 0..3 {
                grad[(c, k)] += col[c];
            }
        }
    }
    (determinant(j_hat), grad)
}

/// The determinant of a small square matrix (closed forms for N ≤ 3, no allocation).
pub fn determinant<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    match N {
        0 => 1.0,
        1 => m[(0, 0)],
        2 => m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)],
        3 => {
            m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
                - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
                + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
        }
        _ => DMatrix::from_fn(N, N, |r, c| m[(r, c)]).determinant(),
    }
}

/// The largest eigenvalue of a symmetric 3x3 matrix (the trigonometric closed form,
/// accurate relative to itself; no allocation).
fn largest_eigenvalue_sym3(b: &Matrix3<f64>) -> f64 {
    let p1 = b[(0, 1)].powi(2) + b[(0, 2)].powi(2) + b[(1, 2)].powi(2);
    let q = b.trace() / 3.0;
    let p2 = (b[(0, 0)] - q).powi(2) + (b[(1, 1)] - q).powi(2) + (b[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p == 0.0 {
        return q;
    }
    let c = (b - Matrix3::identity() * q) / p;
    let r = (determinant(&c) / 2.0).clamp(-1.0, 1.0);
    q + 2.0 * p * math::sin_cos(math::acos(r) / 3.0).1
}

/// The smallest singular value of a square Ĵ (N ≤ 3, no allocation): σmin = |det Ĵ| /
/// (the product of the other singular values), which for N = 3 is σmax(adj Ĵ) (the
/// singular values of adj Ĵ are the products of two of Ĵ's), for N = 2 σmax(Ĵ); each
/// σmax from the largest eigenvalue of MᵀM, so that σmin keeps its relative accuracy near
/// a singularity. For N = 2, σmax + σmin = √(S + 2D) and σmax - σmin = √(S - 2D) with
/// S = |Ĵ|²_F, D = |det Ĵ|: σmin = 2D / (√(S + 2D) + √(S - 2D)). NaN for other N.
pub fn sigma_min<const N: usize>(j: &SMatrix<f64, N, N>) -> f64 {
    let d = determinant(j).abs();
    match N {
        1 => d,
        2 => {
            let s = j.norm_squared();
            let sum = (s + 2.0 * d).sqrt() + (s - 2.0 * d).max(0.0).sqrt();
            if sum > 0.0 {
                2.0 * d / sum
            } else {
                0.0
            }
        }
        3 => {
            let m = Matrix3::from_fn(|r, c| j[(r, c)]);
            // adj(J) = cofactor matrixᵀ; its singular values are σ1σ2, σ1σ3, σ2σ3.
            let cof = Matrix3::from_fn(|r, c| {
                let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
                let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
                m[(r1, c1)] * m[(r2, c2)] - m[(r1, c2)] * m[(r2, c1)]
            });
            let top = largest_eigenvalue_sym3(&(cof.transpose() * cof))
                .max(0.0)
                .sqrt();
            if top > 0.0 {
                d / top
            } else {
                0.0
            }
        }
        _ => f64::NAN,
    }
}

/// Inverse of Ĵ or a damped least-squares inverse near a singularity: for N = 2 exactly
/// `crate::control::inverse_or_damped`; otherwise the exact inverse if |det Ĵ| ≥ threshold
/// (threshold > 0; ≤ 0: whenever det ≠ 0) and finite, else Ĵᵀ(Ĵ Ĵᵀ + λ² I)⁻¹ with
/// λ² = threshold (1e-12 if ≤ 0) computed on Ĵ scaled to unit max-norm (finite for any
/// finite Ĵ; the zero matrix for a non-finite one).
pub fn inverse_or_damped<const N: usize>(
    j: &SMatrix<f64, N, N>,
    singularity_threshold: f64,
) -> (SMatrix<f64, N, N>, bool) {
    if N == 2 {
        let j2 = Matrix2::from_fn(|r, c| j[(r, c)]);
        let (inv, damped) = crate::control::inverse_or_damped(&j2, singularity_threshold);
        return (SMatrix::from_fn(|r, c| inv[(r, c)]), damped);
    }
    if !j.iter().all(|v| v.is_finite()) {
        return (SMatrix::zeros(), true);
    }
    let positive = singularity_threshold > 0.0;
    let det = determinant(j);
    let use_exact = if positive {
        det.abs() >= singularity_threshold
    } else {
        det != 0.0
    };
    if use_exact {
        if let Some(inv) = j.try_inverse() {
            if inv.iter().all(|v| v.is_finite()) {
                return (inv, false);
            }
        }
    }
    let lambda_sq = if positive {
        singularity_threshold
    } else {
        1e-12
    };
    let scale = j.amax();
    if scale == 0.0 {
        return (SMatrix::zeros(), true);
    }
    // J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ = (1/σ) Jsᵀ (Js Jsᵀ + (λ/σ)² I)⁻¹ with Js = J/σ, σ = max |J_ij|.
    let js = j / scale;
    let a = js * js.transpose() + SMatrix::<f64, N, N>::identity() * (lambda_sq / (scale * scale));
    let inv = match a.cholesky() {
        Some(ch) => js.transpose() * ch.inverse() / scale,
        None => SMatrix::zeros(),
    };
    if inv.iter().all(|v| v.is_finite()) {
        (inv, true)
    } else {
        (SMatrix::zeros(), true)
    }
}

/// The placements of a chain whose offsets d_1..d_N are `offsets` instead of the
/// description's, from the nominal placements `nominal` (the rotations do not depend on
/// the offsets): o_i = o_{i-1} + W_{i-1} d_i (+ z_i θ_i for a prismatic joint), d_0 the
/// constant first origin, tip = o_{N-1} + W_{N-1} d_N.
pub fn with_offsets<const N: usize>(
    chain: &Chain<N>,
    nominal: &ChainData<N>,
    offsets: &Offsets<N>,
) -> ChainData<N> {
    let mut out = *nominal;
    let mut o_prev = Vector3::zeros();
    for i in 0..N {
        let j = &chain.joints[i];
        let d: Vector3<f64> = if i == 0 {
            j.origin_translation
        } else {
            offsets.column(i - 1).into()
        };
        let w_prev = if i == 0 {
            Matrix3::identity()
        } else {
            nominal.rotation[i - 1]
        };
        let z = nominal.rotation[i] * j.axis;
        let o = match j.kind {
            JointKind::Revolute => o_prev + w_prev * d,
            JointKind::Prismatic => o_prev + w_prev * d + z * nominal.q[i],
        };
        out.position[i] = o;
        out.motion_subspace[i] = match j.kind {
            JointKind::Revolute => join(&z, &o.cross(&z)),
            JointKind::Prismatic => join(&Vector3::zeros(), &z),
        };
        o_prev = o;
    }
    let tip_offset: Vector3<f64> = offsets.column(N - 1).into();
    out.tip = o_prev + nominal.rotation[N - 1] * tip_offset;
    out
}

/// The Slotine-Li regressor of [`dynamic_regressor`] (the same blocks, to rounding; a test
/// compares them), restructured for the step path. With K symmetric (uᵀ I w = wᵀ I u) and
/// S_i × S_i = 0 the eight terms of a row combine into three,
///
///   row i ≤ b of block b = K(S_i, A_b + a0 - ½ (P_b + Q_b)) - ½ K(Vr_b × S_i, V_b)
///                          - ½ K(V_b × S_i, Vr_b),
///
/// (V_b, Vr_b, A_b the sums of S_k θ̇_k, S_k θ̇r_k, S_k θ̈r_k over k ≤ b), and P, Q follow
/// the recursions P_b = P_{b-1} + S_b θ̇_b × Vr_{b-1}, Q_b = Q_{b-1} + S_b θ̇r_b × V_{b-1}; every
/// motion vector is taken into body b's frame once (cross products commute with motion
/// transforms). O(N²) bilinear forms instead of O(N³) sums.
pub fn dynamic_regressor_fast<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    qd: &SVector<f64, N>,
    qd_r: &SVector<f64, N>,
    qdd_r: &SVector<f64, N>,
) -> [SMatrix<f64, N, 10>; N] {
    let s = &data.motion_subspace;
    let a0 = join(&Vector3::zeros(), &(-chain.gravity));
    let mut blocks = [SMatrix::<f64, N, 10>::zeros(); N];
    let (mut v, mut vr, mut acc) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
    let (mut p, mut q) = (Vector6::zeros(), Vector6::zeros());
    for b in 0..N {
        p += cross_motion(&(s[b] * qd[b]), &vr);
        q += cross_motion(&(s[b] * qd_r[b]), &v);
        v += s[b] * qd[b];
        vr += s[b] * qd_r[b];
        acc += s[b] * qdd_r[b];
        let (r, o) = (&data.rotation[b], &data.position[b]);
        let vb = motion_to_child(r, o, &v);
        let vrb = motion_to_child(r, o, &vr);
        let w = motion_to_child(r, o, &(acc + a0 - 0.5 * (p + q)));
        for i in 0..=b {
            let si = motion_to_child(r, o, &s[i]);
            let k1 = bilinear_coefficients(&si, &w);
            let k2 = bilinear_coefficients(&cross_motion(&vrb, &si), &vb);
            let k3 = bilinear_coefficients(&cross_motion(&vb, &si), &vrb);
            for c in 0..10 {
                blocks[b][(i, c)] = k1[c] - 0.5 * (k2[c] + k3[c]);
            }
        }
    }
    blocks
}

/// The general controller: the nominal chain (geometry for Yd, gravity) and the masks of
/// the adapted entries. Built once; [`RobotLaw::evaluate`] is the step.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotLaw<const N: usize> {
    /// The description the controller is built from, with the controller's gravity.
    pub nominal: Chain<N>,
    /// Active entries of d̂ (ϕk).
    pub kinematic: SMatrix<bool, 3, N>,
    /// Active entries of ϕ̂d (row [`FRICTION_ROW`]: the joints of [`friction_mask`]).
    pub dynamic: SMatrix<bool, DYNAMIC_ROWS, N>,
}

impl<const N: usize> RobotLaw<N> {
    /// The law for a description: ϕk its non-zero offsets, ϕd the entries found active by
    /// [`dynamic_structure`] (with the description's gravity) and the friction of the
    /// joints with a declared damping.
    pub fn new(chain: &Chain<N>) -> Self {
        let structure = dynamic_structure(chain, 24);
        Self {
            nominal: chain.clone(),
            kinematic: kinematic_mask(chain),
            dynamic: structure.active,
        }
    }

    /// |Yk(θ, θ̇r)|² over the adapted entries of d̂, from the blocks of
    /// `offset_regressor_blocks` (their first N rows), for the normalised (24).
    fn adapted_regressor_norm_sq(&self, blocks: &[Matrix3<f64>; N]) -> f64 {
        let mut sum = 0.0;
        for (k, block) in blocks.iter().enumerate() {
            for c in 0..3 {
                if self.kinematic[(c, k)] {
                    for r in 0..N {
                        sum += block[(r, c)] * block[(r, c)];
                    }
                }
            }
        }
        sum
    }

    /// Evaluates the law at one sample (the general form of
    /// `crate::control::evaluate_robust`, same order of computation):
    /// Ĵ = J(θ; d̂); Δx, Δẋ (6); ẋr, ẍr (7); θ̇r = Ĵ⁻¹ ẋr (16);
    /// dd̂/dt = Γk Ykᵀ(θ, θ̇r)(φΔẋ + Δx) (24), projected onto the box; dĴ/dt = (∂Ĵ/∂θ)θ̇ +
    /// Σ_k Ji dd̂_i/dt (Ĵ is affine in d̂); θ̈r (17); s (9); Yd of the nominal chain; δo (23); u (22)/(41)/(42),
    /// saturated; dϕ̂d/dt = -Γd Ydᵀ s (25); dϕ̂a/dt = -Γa diag(δo) s (26); rates 0 while
    /// saturated. Inactive entries have zero gains, so zero rates.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        law: Law,
        gains: &RobotGains<N>,
        robust: &RobotRobustness<N>,
        est: &RobotEstimates<N>,
        meas: &RobotMeasurement<N>,
        desired: &TaskDesired<N>,
        singularity_threshold: f64,
    ) -> RobotOutput<N> {
        crate::adaptive::evaluate(
            self,
            law,
            gains,
            robust,
            est,
            meas,
            desired,
            singularity_threshold,
        )
    }
}

/// What [`RobotLaw`] computes once per sample: the placements of the nominal chain at θ
/// (for Yd, which uses the description's geometry) and those of the chain whose offsets
/// are d̂ (for Ĵ, Yk and dĴ/dt).
#[derive(Clone, Copy, Debug)]
pub struct ChainSample<const N: usize> {
    pub nominal: ChainData<N>,
    pub placed: ChainData<N>,
}

/// The dynamic regressor Yd of [`RobotLaw`] in the layout of ϕ̂d ([`DynamicParameters`]):
/// per body b the N x 10 Slotine-Li block of its inertial parameters, and the friction
/// column of joint b, θ̇r_b in row b (zero elsewhere), kept as θ̇r.
#[derive(Clone, Copy, Debug)]
pub struct ChainRegressor<const N: usize> {
    /// The Slotine-Li blocks of [`dynamic_regressor_fast`].
    pub inertial: [SMatrix<f64, N, 10>; N],
    /// θ̇r: the friction column of joint b is θ̇r_b e_b.
    pub theta_dot_r: SVector<f64, N>,
}

/// The general form for any chain: Ĵ is affine in d̂, Ykᵀ and the d̂-part of dĴ/dt come
/// from the offset regressor blocks [ω_{k-1}(ζ)×] W_{k-1} (docs/chain.md); Yd is the
/// Slotine-Li regressor of the nominal chain in blocks of 10 columns per body, with a
/// friction column per joint of [`friction_mask`].
impl<const N: usize> crate::adaptive::AdaptiveArm<N, 3, N, DYNAMIC_ROWS, N> for RobotLaw<N> {
    type Kinematics = ChainSample<N>;
    type KinematicRegressor = [Matrix3<f64>; N];
    type DynamicRegressor = ChainRegressor<N>;

    #[inline]
    fn kinematics(&self, theta: &SVector<f64, N>, phi_k: &Offsets<N>) -> ChainSample<N> {
        let mut nominal = ChainData::<N>::default();
        forward_kinematics(&self.nominal, &mut nominal, theta);
        let placed = with_offsets(&self.nominal, &nominal, phi_k);
        ChainSample { nominal, placed }
    }
    #[inline]
    fn jacobian(&self, kin: &ChainSample<N>, _phi_k: &Offsets<N>) -> SMatrix<f64, N, N> {
        jacobian(&kin.placed)
    }
    #[inline]
    fn inverse_or_damped(
        &self,
        j: &SMatrix<f64, N, N>,
        threshold: f64,
    ) -> (SMatrix<f64, N, N>, bool) {
        inverse_or_damped(j, threshold)
    }
    #[inline]
    fn kinematic_regressor(
        &self,
        kin: &ChainSample<N>,
        zeta: &SVector<f64, N>,
    ) -> [Matrix3<f64>; N] {
        offset_regressor_blocks(&kin.placed, zeta)
    }
    /// Ykᵀ(θ, θ̇r) e per offset block: block_kᵀ e (e padded to 3 rows).
    #[inline]
    fn kinematic_regressor_transpose_times(
        &self,
        blocks: &[Matrix3<f64>; N],
        e: &SVector<f64, N>,
    ) -> Offsets<N> {
        let e3 = Vector3::from_fn(|r, _| if r < N { e[r] } else { 0.0 });
        let mut out = Offsets::<N>::zeros();
        for k in 0..N {
            out.set_column(k, &(blocks[k].transpose() * e3));
        }
        out
    }
    #[inline]
    fn kinematic_regressor_norm_sq(&self, blocks: &[Matrix3<f64>; N]) -> f64 {
        self.adapted_regressor_norm_sq(blocks)
    }
    #[inline]
    fn det_and_gradient(
        &self,
        kin: &ChainSample<N>,
        j_hat: &SMatrix<f64, N, N>,
    ) -> (f64, Offsets<N>) {
        chain_det_gradient(&kin.placed, j_hat)
    }
    #[inline]
    fn mask_kinematic_rate(&self, rate: &mut Offsets<N>) {
        for (r, active) in rate.iter_mut().zip(self.kinematic.iter()) {
            if !active {
                *r = 0.0;
            }
        }
    }
    /// dĴ/dt θ̇r = (∂Ĵ/∂θ)θ̇ θ̇r + Σ_k block_k(θ̇r) dd̂_k/dt.
    #[inline]
    fn jacobian_time_derivative_times(
        &self,
        kin: &ChainSample<N>,
        blocks: &[Matrix3<f64>; N],
        theta_dot: &SVector<f64, N>,
        _phi_k: &Offsets<N>,
        phi_k_rate: &Offsets<N>,
        theta_dot_r: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let mut out = jacobian_time_derivative(&kin.placed, theta_dot) * theta_dot_r;
        for k in 0..N {
            let col: Vector3<f64> = phi_k_rate.column(k).into();
            let v = blocks[k] * col;
            for r in 0..N {
                out[r] += v[r];
            }
        }
        out
    }
    #[inline]
    fn dynamic_regressor(
        &self,
        kin: &ChainSample<N>,
        theta_dot: &SVector<f64, N>,
        theta_dot_r: &SVector<f64, N>,
        theta_ddot_r: &SVector<f64, N>,
    ) -> ChainRegressor<N> {
        ChainRegressor {
            inertial: dynamic_regressor_fast(
                &self.nominal,
                &kin.nominal,
                theta_dot,
                theta_dot_r,
                theta_ddot_r,
            ),
            theta_dot_r: *theta_dot_r,
        }
    }
    /// Yd ϕ̂d = Σ_b Yd_b ϕ̂d_b + D̂ θ̇r (the friction term only for the joints of
    /// [`friction_mask`]: a frictionless description computes the paper's sum, bit for bit).
    #[inline]
    fn dynamic_regressor_times(
        &self,
        yd: &ChainRegressor<N>,
        phi_d: &DynamicParameters<N>,
    ) -> SVector<f64, N> {
        let mut out = SVector::<f64, N>::zeros();
        for b in 0..N {
            out += yd.inertial[b] * phi_d.fixed_view::<10, 1>(0, b);
        }
        for b in 0..N {
            if self.dynamic[(FRICTION_ROW, b)] {
                out[b] += phi_d[(FRICTION_ROW, b)] * yd.theta_dot_r[b];
            }
        }
        out
    }
    /// Ydᵀ s: per body the blocks' Yd_bᵀ s, and θ̇r_b s_b for an adapted friction (0 else).
    #[inline]
    fn dynamic_regressor_transpose_times(
        &self,
        yd: &ChainRegressor<N>,
        s: &SVector<f64, N>,
    ) -> DynamicParameters<N> {
        let mut out = DynamicParameters::<N>::zeros();
        for b in 0..N {
            out.fixed_view_mut::<10, 1>(0, b)
                .copy_from(&(yd.inertial[b].transpose() * s));
            if self.dynamic[(FRICTION_ROW, b)] {
                out[(FRICTION_ROW, b)] = yd.theta_dot_r[b] * s[b];
            }
        }
        out
    }
}

/// ϕ̂(t + h) = ϕ̂(t) + h ϕ̂̇(t) (explicit Euler, as `crate::control::advance_estimates`), then
/// d̂ clipped into the box (`crate::robust::clip_to_box`).
#[inline]
pub fn advance_estimates<const N: usize>(
    est: &mut RobotEstimates<N>,
    rates: &RobotEstimates<N>,
    h: f64,
    robust: &RobotRobustness<N>,
) {
    est.advance(rates, h);
    for (v, (lo, hi)) in est
        .phi_k
        .iter_mut()
        .zip(robust.phi_k_min.iter().zip(robust.phi_k_max.iter()))
    {
        if *v > *hi {
            *v = *hi;
        } else if *v < *lo {
            *v = *lo;
        }
    }
}

#[cfg(test)]
#[path = "law_tests.rs"]
mod tests;
