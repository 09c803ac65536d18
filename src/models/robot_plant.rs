//! `RobotPlant<N>`: the plant FMU of any serial arm read from a URDF (issue 12), the general
//! form of [`PlanarArmPlant`](super::plant): the true arm's forward dynamics
//! M(θ) θ̈ + C(θ, θ̇) θ̇ + g(θ) + D θ̇ = τ, τ = KT(t) u (the paper's (1)-(3) with gravity and
//! viscous friction), DC-motor currents u as inputs, KT(t) piecewise constant (a schedule,
//! as in the paper plant) or an input. Across each communication step u and KT are held and
//! the state is integrated by RK4 with equal sub-steps of at most `max_substep`, as in the
//! paper plant; M by the composite-rigid-body algorithm and a Cholesky solve, C θ̇ + g by
//! recursive Newton-Euler ([`crate::chain::dynamics::forward_dynamics`]).
//!
//! The arm is the one in the FMU's `resources/robot.urdf` (with its tip link and task in
//! `resources/robot.json`), read at `fmi2Instantiate`; its size N is fixed per binary
//! ([`RobotPlant2`], [`RobotPlant3`]).

use nalgebra::SVector;

use crate::chain::dynamics::forward_dynamics;
use crate::chain::kinematics::{forward_kinematics, jacobian, task_position};
use crate::chain::{Chain, ChainData};

/// θ̈ = M⁻¹ (τ - C θ̇ - g - D θ̇) of `chain` at (q, qd); `None` where M is not positive
/// definite or the result is not finite. `data` is the workspace (left placed at q).
#[inline]
pub fn acceleration<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    torque: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    forward_kinematics(chain, data, q);
    forward_dynamics(chain, data, qd, torque)
}

/// One classical RK4 step of (θ, θ̇) over `h` with the torque held (the scheme of the
/// paper plant, [`super::plant`]).
pub fn rk4<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &mut SVector<f64, N>,
    theta_dot: &mut SVector<f64, N>,
    torque: &SVector<f64, N>,
    h: f64,
) -> Option<()> {
    let (q, v) = (*theta, *theta_dot);
    let a1 = acceleration(chain, data, &q, &v, torque)?;
    let (q2, v2) = (q + v * (h / 2.0), v + a1 * (h / 2.0));
    let a2 = acceleration(chain, data, &q2, &v2, torque)?;
    let (q3, v3) = (q + v2 * (h / 2.0), v + a2 * (h / 2.0));
    let a3 = acceleration(chain, data, &q3, &v3, torque)?;
    let (q4, v4) = (q + v3 * h, v + a3 * h);
    let a4 = acceleration(chain, data, &q4, &v4, torque)?;
    *theta = q + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
    *theta_dot = v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
    Some(())
}

/// The number of equal RK4 sub-steps of at most `max_substep` in a step of `step`: the
/// fewest; the factor keeps a ratio that rounding lifts just above an integer
/// (1e-4 / 2.5e-5) from costing a sub-step more (the paper plant's rule).
pub fn substeps(step: f64, max_substep: f64) -> f64 {
    (step / max_substep * (1.0 - 1e-12)).ceil().max(1.0)
}

/// Integrates (θ, θ̇) over `substeps` RK4 steps of `h`; `false` (state undefined) if the
/// arm diverges: M singular, a value not finite, or a joint rate beyond `max_rate`.
#[allow(clippy::too_many_arguments)]
pub fn integrate<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &mut SVector<f64, N>,
    theta_dot: &mut SVector<f64, N>,
    torque: &SVector<f64, N>,
    h: f64,
    substeps: u64,
    max_rate: f64,
) -> bool {
    for _ in 0..substeps {
        let ok = rk4(chain, data, theta, theta_dot, torque, h).is_some()
            && theta.iter().chain(theta_dot.iter()).all(|v| v.is_finite())
            && theta_dot.amax() <= max_rate;
        if !ok {
            return false;
        }
    }
    true
}

/// The plant's outputs x (task position of the tip, true kinematics) and ẋ = J(θ) θ̇ at
/// (θ, θ̇).
pub fn task_motion<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &SVector<f64, N>,
    theta_dot: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    forward_kinematics(chain, data, theta);
    (task_position(data), jacobian(data) * theta_dot)
}

/// Kinetic plus potential energy ½ θ̇ᵀ M θ̇ - Σ_b m_b gravityᵀ c_b (c_b body b's centre of
/// mass in the root frame): constant along the motion when τ = 0 and D = 0.
pub fn energy<const N: usize>(
    chain: &Chain<N>,
    data: &mut ChainData<N>,
    theta: &SVector<f64, N>,
    theta_dot: &SVector<f64, N>,
) -> f64 {
    forward_kinematics(chain, data, theta);
    let m = crate::chain::dynamics::crba(chain, data);
    let kinetic = 0.5 * theta_dot.dot(&(m * theta_dot));
    let potential: f64 = (0..N)
        .map(|b| {
            let body = &chain.bodies[b];
            let c = data.position[b] + data.rotation[b] * body.com();
            -body.mass * chain.gravity.dot(&c)
        })
        .sum();
    kinetic + potential
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::urdf::chain_from_file;
    use crate::chain::Task;
    use nalgebra::{Vector2, Vector4};

    fn robot<const N: usize>(file: &str, tip: &str, task: Task) -> Chain<N> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file);
        chain_from_file(&path, tip, task).unwrap()
    }

    /// The general plant's θ̈ of the paper's arm equals the paper plant's closed form
    /// (src/robot.rs) with ϕd = [0.6278, 0.2875, 0.1162, 0.2013]: the URDF is that arm
    /// (docs/chain.md), so only rounding separates them.
    #[test]
    fn paper_arm_acceleration_is_the_closed_form() {
        let chain: Chain<2> = robot("planar_2r_paper.urdf", "tool", Task::Xy);
        let phi_d = Vector4::new(0.6278, 0.2875, 0.1162, 0.2013);
        let mut data = ChainData::default();
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let t = k as f64;
            let q = Vector2::new((1.3 * t).sin() * 3.0, (0.7 * t).cos() * 3.0);
            let qd = Vector2::new((2.1 * t).sin() * 4.0, (1.9 * t).cos() * 4.0);
            let tau = Vector2::new((0.9 * t).cos() * 5.0, (3.1 * t).sin() * 5.0);
            let ours = acceleration(&chain, &mut data, &q, &qd, &tau).unwrap();
            let paper = crate::robot::forward_dynamics(&q, &qd, &phi_d, &tau).unwrap();
            worst = worst.max((ours - paper).amax() / paper.amax().max(1.0));
        }
        assert!(worst < 1e-12, "relative difference {worst:e}");
    }

    /// With τ = 0 and no friction the RK4 plant keeps the energy (kinetic + potential,
    /// gravity on) to the integrator's error: O(h⁴) per unit time, here < 1e-9 relative
    /// over 2 s at h = 1e-4 s (drift measured 1e-12-ish; the bound is loose but would
    /// catch a wrong sign in C or g, which gives a drift of order 1).
    #[test]
    fn energy_is_conserved_without_input_and_friction() {
        fn check<const N: usize>(mut chain: Chain<N>) {
            for j in chain.joints.iter_mut() {
                j.damping = 0.0;
            }
            let mut data = ChainData::default();
            let mut q = SVector::<f64, N>::from_fn(|i, _| 0.3 + 0.2 * i as f64);
            let mut qd = SVector::<f64, N>::from_fn(|i, _| 1.5 - 0.9 * i as f64);
            if chain.joints[N - 1].kind == crate::chain::JointKind::Prismatic {
                q[N - 1] = -0.1;
                qd[N - 1] = 0.2;
            }
            let zero = SVector::<f64, N>::zeros();
            let e0 = energy(&chain, &mut data, &q, &qd);
            let mut drift: f64 = 0.0;
            let (q0, qd0) = (q, qd);
            for _ in 0..200 {
                assert!(integrate(
                    &chain, &mut data, &mut q, &mut qd, &zero, 1e-4, 100, 1e4
                ));
                let e = energy(&chain, &mut data, &q, &qd);
                drift = drift.max((e - e0).abs() / e0.abs().max(1.0));
            }
            assert!(drift < 1e-9, "{}: energy drift {drift:e}", chain.name);
            assert!((q - q0).amax() > 0.1 && (qd - qd0).amax() > 0.1, "it moved");
        }
        check(robot::<2>("planar_2r_paper.urdf", "tool", Task::Xy));
        check(robot::<3>("puma560_3dof.urdf", "wrist", Task::Xyz));
        check(robot::<3>("scara_3dof.urdf", "tool", Task::Xyz));
    }

    #[test]
    fn substeps_of_the_canonical_step() {
        assert_eq!(substeps(1e-4, 2.5e-5), 4.0);
        assert_eq!(substeps(1e-4, 1e-4), 1.0);
        assert_eq!(substeps(1e-5, 1e-4), 1.0);
        assert_eq!(substeps(1.1e-4, 1e-4), 2.0);
    }
}
