//! The defaults of the FMUs generated from a description (issue 22): a home pose inside the
//! joint limits, a built-in circle the arm can follow under the kinematic uncertainty the
//! controller is built for, and the init-time step-size bound of the sampled joint loop.
//! Everything here runs at packing and at `fmi2Instantiate`/`fmi2ExitInitializationMode`,
//! never on the step path (it allocates).

use nalgebra::{DMatrix, SMatrix, SVector};

use super::dynamics::crba;
use super::kinematics::{forward_kinematics, jacobian, task_position};
use super::law::{determinant, reach, with_offsets, GainRule, Offsets, RobotGains, TaskCircle};
use super::{Chain, ChainData, JointKind};
use crate::control::Law;

/// The relative uncertainty of every joint offset that the generated controller is built
/// for (`package-fmus --phi-k-uncertainty`): the default box of the ϕ̂k projection is
/// ϕk ± 30 % |ϕk| of the nominal description, and the default circle is checked on arms
/// whose offsets are 70 % and 130 % of the nominal ones.
pub const DEFAULT_PHI_K_UNCERTAINTY: f64 = 0.3;

/// The share of a joint's range [lower, upper] kept clear at each end by the home pose.
pub const HOME_LIMIT_MARGIN: f64 = 0.1;

/// The share of a joint's range kept clear at each end along the default circle.
pub const PATH_LIMIT_MARGIN: f64 = 0.02;

/// The default circle's radius as a fraction of the reach (halved until the path check of
/// [`default_circle`] passes), and its angular rate, rad/s.
pub const CIRCLE_RADIUS_FRACTION: f64 = 0.1;
pub const CIRCLE_RATE: f64 = 2.0;

/// The gain rule of a generated controller: [`GainRule::DEFAULT`] with a kinematic
/// adaptation ten times faster (γk = 0.3 1/s instead of 0.03). The default rule's γk is
/// slow so that (24) cannot drive ϕ̂k to a singular Ĵ while the dynamics are wrong
/// (docs/robot-controller.md, "Choosing the gains"); the generated controller keeps ϕ̂k in
/// the box of ±30 % by default, which excludes that collapse, and with γk = 0.03 the
/// robots of robots/ took minutes to come within 1 % of the circle's radius
/// (docs/robot-loops.md).
pub const GAIN_RULE: GainRule = GainRule {
    gamma_k: 0.3,
    ..GainRule::DEFAULT
};

/// The default smooth start (s): the built-in circle is entered from the measured start
/// position at rest over this time.
pub const DEFAULT_BLEND_TIME: f64 = 1.0;

/// Joint i's position limits shrunk by `margin` of the range at each end; `None` where the
/// description gives none.
pub fn inner_limits<const N: usize>(chain: &Chain<N>, i: usize, margin: f64) -> Option<(f64, f64)> {
    chain.joints[i]
        .limits
        .position
        .map(|(lo, hi)| (lo + margin * (hi - lo), hi - margin * (hi - lo)))
}

/// Whether every joint of `q` lies in its limits shrunk by `margin`.
pub fn within_limits<const N: usize>(chain: &Chain<N>, q: &SVector<f64, N>, margin: f64) -> bool {
    (0..N).all(|i| match inner_limits(chain, i, margin) {
        Some((lo, hi)) => q[i] >= lo && q[i] <= hi,
        None => true,
    })
}

/// The candidate home poses: per revolute joint {-1.5, -1, -0.5, 0, 0.5, 1, 1.5} rad, per
/// prismatic joint {-0.1, 0, 0.1} m, each kept only inside the joint's limits less
/// [`HOME_LIMIT_MARGIN`], and the middle of the limits added where it is not among them
/// (so a joint whose range misses every grid value still has one).
fn home_grid<const N: usize>(chain: &Chain<N>) -> Vec<SVector<f64, N>> {
    let values = |i: usize| -> Vec<f64> {
        let base: &[f64] = match chain.joints[i].kind {
            JointKind::Revolute => &[-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5],
            JointKind::Prismatic => &[-0.1, 0.0, 0.1],
        };
        match inner_limits(chain, i, HOME_LIMIT_MARGIN) {
            None => base.to_vec(),
            Some((lo, hi)) => {
                let mut v: Vec<f64> = base
                    .iter()
                    .copied()
                    .filter(|&x| x >= lo && x <= hi)
                    .collect();
                let mid = 0.5 * (lo + hi);
                if !v.iter().any(|&x| (x - mid).abs() < 1e-12) {
                    v.push(mid);
                }
                v
            }
        }
    };
    let mut out = vec![SVector::<f64, N>::zeros()];
    for i in 0..N {
        let vals = values(i);
        out = out
            .into_iter()
            .flat_map(|q| {
                vals.iter().map(move |&v| {
                    let mut q = q;
                    q[i] = v;
                    q
                })
            })
            .collect();
    }
    out
}

/// The home pose: the candidate of [`home_grid`] (inside the joint limits) where the task
/// Jacobian is best conditioned (largest |det J|; the first one on ties). The plant's
/// default θ0 and the controller's start θ.
pub fn home_configuration<const N: usize>(chain: &Chain<N>) -> SVector<f64, N> {
    let mut data = ChainData::<N>::default();
    let mut best = (SVector::<f64, N>::zeros(), -1.0);
    for q in home_grid(chain) {
        forward_kinematics(chain, &mut data, &q);
        let det = determinant(&jacobian(&data)).abs();
        if det > best.1 + 1e-12 {
            best = (q, det);
        }
    }
    best.0
}

/// The plane of the default circle: for m = 2 the task plane (a = e1, b = e2); for m = 3 the
/// two task directions the arm moves in most easily at `q`, the left singular vectors of the
/// two largest singular values of J(q) W, with W = diag(1 per revolute joint, L per
/// prismatic joint) (L the reach: a prismatic travel of L counts as one radian, so that the
/// columns compare), each signed so that its largest component is positive.
pub fn circle_plane<const N: usize>(
    chain: &Chain<N>,
    q: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let unit = |k: usize| SVector::<f64, N>::from_fn(|r, _| if r == k { 1.0 } else { 0.0 });
    if N < 3 {
        return (unit(0), unit(1));
    }
    let mut data = ChainData::<N>::default();
    forward_kinematics(chain, &mut data, q);
    let l = reach(chain).max(1e-3);
    let j = jacobian(&data);
    let w = DMatrix::<f64>::from_fn(N, N, |r, c| {
        let scale = match chain.joints[c].kind {
            JointKind::Revolute => 1.0,
            JointKind::Prismatic => l,
        };
        j[(r, c)] * scale
    });
    let svd = w.svd(true, false);
    let u = svd.u.expect("u requested");
    let mut order: Vec<usize> = (0..N).collect();
    order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
    let column = |k: usize| {
        let mut v = SVector::<f64, N>::from_fn(|r, _| u[(r, k)]);
        let imax = v.iamax();
        if v[imax] < 0.0 {
            v = -v;
        }
        v
    };
    (column(order[0]), column(order[1]))
}

/// Follows the task path `targets` from `q` by Newton steps on the task position of `chain`;
/// `false` if a point is not reached (to 1e-9 of the reach), J becomes ill-conditioned
/// (|det J| below `min_det`) or a joint leaves its limits less [`PATH_LIMIT_MARGIN`].
fn follow<const N: usize>(
    chain: &Chain<N>,
    mut q: SVector<f64, N>,
    targets: &[SVector<f64, N>],
    min_det: f64,
) -> bool {
    let mut data = ChainData::<N>::default();
    let tol = 1e-9 * reach(chain).max(1e-3);
    for target in targets {
        let mut reached = false;
        for _ in 0..30 {
            forward_kinematics(chain, &mut data, &q);
            let err = target - task_position(&data);
            let j = jacobian(&data);
            if determinant(&j).abs() < min_det {
                return false;
            }
            if err.norm() < tol {
                reached = true;
                break;
            }
            match j.try_inverse() {
                Some(inv) => q += inv * err,
                None => return false,
            }
        }
        if !reached || !within_limits(chain, &q, PATH_LIMIT_MARGIN) {
            return false;
        }
    }
    true
}

/// Whether `chain`, starting at `q` where the measured task position is `x_start`, follows
/// the reference `circle` entered from x_start (the straight segment from x_start to xd(0),
/// what the smooth start follows, then one period every 1/64 of it), each point shifted by
/// the chain's own tip at `q` minus x_start (the controller tracks measured positions),
/// within its joint limits (less [`PATH_LIMIT_MARGIN`]) and with |det J| above
/// `det_share` of its value at `q`.
pub fn reference_is_followed<const N: usize>(
    chain: &Chain<N>,
    q: &SVector<f64, N>,
    x_start: &SVector<f64, N>,
    circle: &TaskCircle<N>,
    det_share: f64,
) -> bool {
    let mut data = ChainData::<N>::default();
    forward_kinematics(chain, &mut data, q);
    let shift = task_position(&data) - x_start;
    let det0 = determinant(&jacobian(&data)).abs();
    let first = circle.sample(0.0).x;
    let mut targets: Vec<SVector<f64, N>> = (1..=8)
        .map(|k| x_start + (first - x_start) * (k as f64 / 8.0) + shift)
        .collect();
    let period = if circle.rate != 0.0 {
        2.0 * std::f64::consts::PI / circle.rate.abs()
    } else {
        0.0
    };
    targets.extend((1..=64).map(|k| circle.sample(period * k as f64 / 64.0).x + shift));
    follow(chain, *q, &targets, det_share * det0)
}

/// [`reference_is_followed`] for the circle centred on the tip of `chain` at `q` (the
/// start position, as `circle_center_source = start` puts it).
pub fn circle_is_followed<const N: usize>(
    chain: &Chain<N>,
    q: &SVector<f64, N>,
    circle: &TaskCircle<N>,
    det_share: f64,
) -> bool {
    let mut data = ChainData::<N>::default();
    forward_kinematics(chain, &mut data, q);
    let center = task_position(&data);
    let c = TaskCircle { center, ..*circle };
    reference_is_followed(chain, q, &center, &c, det_share)
}

/// The default built-in reference: a circle at [`CIRCLE_RATE`] in the plane of
/// [`circle_plane`] at the home pose, centred on the home tip, of radius
/// [`CIRCLE_RADIUS_FRACTION`] times the reach, halved (at most 6 times) until every arm
/// whose offsets are the nominal ones scaled by 1 - `uncertainty`, 1 and 1 + `uncertainty`
/// follows it from its own home tip ([`circle_is_followed`]: inside the joint limits,
/// |det J| above half its home value). The radius and plane are those of the nominal arm;
/// the centre is where `circle_center_source = start` puts it on the arm that is there.
pub fn default_circle<const N: usize>(chain: &Chain<N>, uncertainty: f64) -> TaskCircle<N> {
    let home = home_configuration(chain);
    let mut data = ChainData::<N>::default();
    forward_kinematics(chain, &mut data, &home);
    let (a, b) = circle_plane(chain, &home);
    let phi_k = chain.phi_k();
    let arms: Vec<Chain<N>> = [1.0, 1.0 - uncertainty, 1.0 + uncertainty]
        .iter()
        .map(|s| chain.with_phi_k(&phi_k.iter().map(|v| v * s).collect::<Vec<_>>()))
        .collect();
    let mut circle = TaskCircle {
        center: task_position(&data),
        radius: CIRCLE_RADIUS_FRACTION * reach(chain),
        rate: CIRCLE_RATE,
        phase: 0.0,
        axis_a: a,
        axis_b: b,
    };
    for _ in 0..6 {
        if arms
            .iter()
            .all(|arm| circle_is_followed(arm, &home, &circle, 0.5))
        {
            break;
        }
        circle.radius *= 0.5;
    }
    circle
}

/// The init-time step-size bound h* (s) of the sampled joint loop for any arm (the paper
/// controller's check of docs/design.md, "Step-size check", over the home grid instead of
/// θ2): u ≈ -K⁻¹ G s with G = diag(1 - ϕ̂a(0)) Kr for (22), Ĵᵀ Kv Ĵ - diag(ϕ̂a(0)) Kr for
/// (41) (Ĵ from ϕ̂k(0)), Kr for (42); the plant gives M(θ) θ̈ = KT u, so one step of h maps
/// s to (I - h A) s, A = M(θ)⁻¹ diag(KT) K⁻¹ G, stable iff h < 2 Re λ / |λ|² for every
/// eigenvalue λ of A with Re λ > 0. M is the nominal arm's; KT is `kt` (the largest
/// actuator gain expected). +∞ when no mode decays.
pub fn step_bound<const N: usize>(
    chain: &Chain<N>,
    law: Law,
    gains: &RobotGains<N>,
    phi_k0: &Offsets<N>,
    phi_a0: &SVector<f64, N>,
    kt: &SVector<f64, N>,
) -> f64 {
    let mut data = ChainData::<N>::default();
    let mut bound = f64::INFINITY;
    for q in home_grid(chain) {
        forward_kinematics(chain, &mut data, &q);
        let m = crba(chain, &data);
        let kr = SMatrix::<f64, N, N>::from_diagonal(&gains.kr);
        let g = match law {
            Law::Proposed => SMatrix::<f64, N, N>::from_diagonal(&phi_a0.map(|a| 1.0 - a)) * kr,
            Law::NoActuatorAdaptation => kr,
            Law::TransposeJacobian => {
                let j_hat = jacobian(&with_offsets(chain, &data, phi_k0));
                j_hat.transpose() * SMatrix::<f64, N, N>::from_diagonal(&gains.kv) * j_hat
                    - SMatrix::<f64, N, N>::from_diagonal(phi_a0) * kr
            }
        };
        let Some(m_inv) = m.try_inverse() else {
            continue;
        };
        let gain = SMatrix::<f64, N, N>::from_diagonal(&kt.component_div(&gains.k));
        let a = m_inv * gain * g;
        // Parameters a master may set (gains, KT, estimates of any finite size) can make A
        // overflow; the Schur iteration then never converges (nalgebra's unbounded
        // `complex_eigenvalues` looped for ever at fmi2ExitInitializationMode in a fuzzed
        // sequence). Non-finite A, or no convergence within a bounded number of sweeps, is
        // "no step is known to be stable": 0, as the paper controller's check returns for a
        // non-finite or non-decaying mode.
        if a.iter().any(|v| !v.is_finite()) {
            return 0.0;
        }
        let a = DMatrix::<f64>::from_fn(N, N, |r, c| a[(r, c)]);
        let Some(schur) = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, SCHUR_MAX_SWEEPS)
        else {
            return 0.0;
        };
        for l in schur.complex_eigenvalues().iter() {
            if l.re.is_nan() {
                return 0.0;
            }
            if l.re > 0.0 {
                bound = bound.min(2.0 * l.re / l.norm_sqr());
            }
        }
    }
    bound
}

/// Iterations of the Schur decomposition in [`step_bound`] before it gives up (an N ≤ 3
/// matrix converges in a few tens).
const SCHUR_MAX_SWEEPS: usize = 10_000;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Task;

    use crate::chain::urdf::robots_chain as robot;

    /// The home pose of every robot lies inside its URDF limits with the margin, and a
    /// joint whose range misses the grid (a quill [-0.2, 0] m) sits in its middle.
    #[test]
    fn home_lies_inside_the_limits() {
        let puma = robot::<3>("puma560_3dof.urdf", "wrist", Task::Xyz);
        let scara = robot::<3>("scara_3dof.urdf", "tool", Task::Xyz);
        let paper = robot::<2>("planar_2r_paper.urdf", "tool", Task::Xy);
        assert!(within_limits(
            &puma,
            &home_configuration(&puma),
            HOME_LIMIT_MARGIN
        ));
        assert!(within_limits(
            &scara,
            &home_configuration(&scara),
            HOME_LIMIT_MARGIN
        ));
        assert!(within_limits(
            &paper,
            &home_configuration(&paper),
            HOME_LIMIT_MARGIN
        ));
        let mut narrow = scara.clone();
        narrow.joints[2].limits.position = Some((-0.3, -0.25));
        let q = home_configuration(&narrow);
        assert!((q[2] + 0.275).abs() < 1e-12, "{q}");
    }

    /// The plane of the circle is orthonormal; a, b are singular directions of J W (J W Wᵀ
    /// Jᵀ a = σ² a), checked against the Gram matrix, not against the SVD it came from.
    #[test]
    fn circle_plane_is_the_most_manipulable() {
        let puma = robot::<3>("puma560_3dof.urdf", "wrist", Task::Xyz);
        let q = home_configuration(&puma);
        let (a, b) = circle_plane(&puma, &q);
        assert!((a.norm() - 1.0).abs() < 1e-12 && (b.norm() - 1.0).abs() < 1e-12);
        assert!(a.dot(&b).abs() < 1e-12);
        let mut data = ChainData::<3>::default();
        forward_kinematics(&puma, &mut data, &q);
        let j = jacobian(&data);
        let gram = j * j.transpose();
        let (sa, sb) = (a.dot(&(gram * a)), b.dot(&(gram * b)));
        assert!((gram * a - sa * a).norm() < 1e-9 * sa.max(1.0));
        assert!((gram * b - sb * b).norm() < 1e-9 * sb.max(1.0));
        // The normal n = a x b is the least manipulable direction.
        let n = a.cross(&b);
        assert!(n.dot(&(gram * n)) <= sb + 1e-12 && sb <= sa + 1e-12);
    }

    /// A circle far larger than the arm is refused by the path check; the default circle
    /// of every robot passes it for the nominal arm and for offsets 20 % shorter (the true
    /// arms of robots/true).
    #[test]
    fn default_circle_is_followed_within_the_limits() {
        fn check<const N: usize>(chain: Chain<N>) {
            let circle = default_circle(&chain, DEFAULT_PHI_K_UNCERTAINTY);
            let home = home_configuration(&chain);
            assert!(circle.radius > 0.0);
            assert!(
                circle_is_followed(&chain, &home, &circle, 0.5),
                "{}",
                chain.name
            );
            let short =
                chain.with_phi_k(&chain.phi_k().iter().map(|v| v / 1.2).collect::<Vec<_>>());
            assert!(
                circle_is_followed(&short, &home, &circle, 0.5),
                "{}",
                chain.name
            );
            let huge = TaskCircle {
                radius: 3.0 * reach(&chain),
                ..circle
            };
            assert!(
                !circle_is_followed(&chain, &home, &huge, 0.5),
                "{}",
                chain.name
            );
        }
        check(robot::<2>("planar_2r_paper.urdf", "tool", Task::Xy));
        check(robot::<3>("puma560_3dof.urdf", "wrist", Task::Xyz));
        check(robot::<3>("scara_3dof.urdf", "tool", Task::Xyz));
    }

    /// The gains of the default rule (the packer's) for a chain of robots/.
    fn default_gains<const N: usize>(chain: &Chain<N>) -> RobotGains<N> {
        let structure = crate::chain::law::dynamic_structure(chain, 8);
        RobotGains::for_chain(
            chain,
            &structure,
            &crate::chain::law::GainRule::DEFAULT,
            0.1,
        )
    }

    /// Parameters that overflow A (a fuzzed sequence set them) give the bound 0 at once,
    /// not an endless Schur iteration.
    #[test]
    fn step_bound_of_overflowing_parameters_is_zero_not_a_hang() {
        let chain = robot::<3>("puma560_3dof.urdf", "wrist", Task::Xyz);
        let gains = default_gains(&chain);
        let phi_k0 = crate::chain::law::nominal_offsets(&chain);
        let zero = SVector::<f64, 3>::zeros();
        // KT / K overflows A to ±∞ (and ∞ - ∞ = NaN): the bound is 0, at once.
        let kt = SVector::<f64, 3>::repeat(1e300);
        let mut tiny = gains;
        tiny.k = SVector::repeat(1e-300);
        for law in [
            Law::Proposed,
            Law::TransposeJacobian,
            Law::NoActuatorAdaptation,
        ] {
            assert_eq!(step_bound(&chain, law, &tiny, &phi_k0, &zero, &kt), 0.0);
        }
        // Huge but finite: a number (or 0), never a hang.
        let big = SVector::<f64, 3>::repeat(1e150);
        let h = step_bound(&chain, Law::Proposed, &gains, &phi_k0, &zero, &big);
        assert!(h >= 0.0);
    }

    /// For (42) and (22) with ϕ̂a(0) = 0, A = M⁻¹ diag(KT/K) Kr has real positive
    /// eigenvalues (similar to the symmetric S M⁻¹ S, S = (diag(KT/K) Kr)^½), so the bound is
    /// 2 / λmax over the home grid: computed here by the symmetric eigen-decomposition, an
    /// independent route from the general complex eigenvalues of `step_bound`.
    #[test]
    fn step_bound_is_two_over_the_largest_eigenvalue() {
        let chain = robot::<2>("planar_2r_paper.urdf", "tool", Task::Xy);
        let gains = default_gains(&chain);
        let kt = SVector::<f64, 2>::new(2.0, 2.0);
        let zero = SVector::<f64, 2>::zeros();
        let phi_k0 = crate::chain::law::nominal_offsets(&chain);
        let h = step_bound(
            &chain,
            Law::NoActuatorAdaptation,
            &gains,
            &phi_k0,
            &zero,
            &kt,
        );
        let mut lmax: f64 = 0.0;
        let mut data = ChainData::<2>::default();
        for q in home_grid(&chain) {
            forward_kinematics(&chain, &mut data, &q);
            let m = crba(&chain, &data);
            let s = SMatrix::<f64, 2, 2>::from_diagonal(&gains.kr.map(|k| (2.0 * k).sqrt()));
            let sym = s * m.try_inverse().unwrap() * s;
            lmax = lmax.max(sym.symmetric_eigenvalues().max());
        }
        assert!((h - 2.0 / lmax).abs() < 1e-9 * h, "{h} vs {}", 2.0 / lmax);
        // (22) with ϕ̂a(0) = 0 is (42)'s G.
        let h22 = step_bound(&chain, Law::Proposed, &gains, &phi_k0, &zero, &kt);
        assert_eq!(h22, h);
    }
}
