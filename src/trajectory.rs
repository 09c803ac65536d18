//! Desired task-space trajectory xd(t) with its first two time derivatives, as needed by
//! (6) and (7) of Zhou et al. (Complexity 2020), and the paper's circle (Sec. 4.1).

use crate::math;
use nalgebra::{SVector, Vector2};

/// Desired task state at one instant: xd, ẋd, ẍd (used in (6), (7)), for m task
/// coordinates (one type for every arm, crate::adaptive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired<const M: usize> {
    /// Desired position xd, m.
    pub x: SVector<f64, M>,
    /// Desired velocity ẋd, m/s.
    pub x_dot: SVector<f64, M>,
    /// Desired acceleration ẍd, m/s².
    pub x_ddot: SVector<f64, M>,
}

/// The desired state of the paper's planar task (m = 2).
pub type DesiredState = Desired<2>;

/// Circular reference xd(t) = center + radius [sin(phase + rate t), cos(phase + rate t)].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Circle {
    /// Centre of the circle, m.
    pub center: Vector2<f64>,
    /// Radius, m.
    pub radius: f64,
    /// Angular rate, rad/s.
    pub rate: f64,
    /// Phase at t = 0, rad.
    pub phase: f64,
}

impl Circle {
    /// The paper's trajectory (Sec. 4.1):
    /// xd(t) = [0.33 + 0.1 sin(0.54 + 3t), 0.41 + 0.1 cos(0.54 + 3t)] m.
    #[inline]
    pub fn paper() -> Self {
        Self {
            center: Vector2::new(0.33, 0.41),
            radius: 0.1,
            rate: 3.0,
            phase: 0.54,
        }
    }

    /// Desired position, velocity and acceleration at time `t` (s), analytically.
    #[inline]
    pub fn sample(&self, t: f64) -> DesiredState {
        let (s, c) = math::sin_cos(self.phase + self.rate * t);
        let rw = self.radius * self.rate;
        let rw2 = rw * self.rate;
        DesiredState {
            x: self.center + Vector2::new(self.radius * s, self.radius * c),
            x_dot: Vector2::new(rw * c, -rw * s),
            x_ddot: Vector2::new(-rw2 * s, -rw2 * c),
        }
    }
}

/// Smooth start (issue 9): the desired trajectory leaves the initial position `start`
/// at rest and blends into a target trajectory over [t0, t0 + duration] with the quintic
/// σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵, τ = (t - t0)/duration:
///     xd = x0 + σ (c - x0),  ẋd = σ̇ (c - x0) + σ ċ,  ẍd = σ̈ (c - x0) + 2 σ̇ ċ + σ c̈,
/// where c(t) is the target. σ(0) = σ̇(0) = σ̈(0) = 0 and σ(1) = 1, σ̇(1) = σ̈(1) = 0, so
/// xd starts at x0 with zero velocity and acceleration and joins c(t) with continuous
/// position, velocity and acceleration. `duration` ≤ 0 means no blend. For m task
/// coordinates (one type for every arm).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaskSmoothStart<const M: usize> {
    /// x0: the measured position at the start time, m.
    pub start: SVector<f64, M>,
    /// t0, s.
    pub start_time: f64,
    /// Blend duration, s.
    pub duration: f64,
}

/// The smooth start of the paper's planar task (m = 2).
pub type SmoothStart = TaskSmoothStart<2>;

impl<const M: usize> TaskSmoothStart<M> {
    /// The blended desired state at `t`, given the target's state `target` at `t`.
    #[inline]
    pub fn apply(&self, t: f64, target: Desired<M>) -> Desired<M> {
        if self.duration.is_nan() || self.duration <= 0.0 || t >= self.start_time + self.duration {
            return target;
        }
        let tau = ((t - self.start_time) / self.duration).max(0.0);
        let one = 1.0 - tau;
        let sigma = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let sigma_dot = 30.0 * tau * tau * one * one / self.duration;
        let sigma_ddot = 60.0 * tau * one * (1.0 - 2.0 * tau) / (self.duration * self.duration);
        let offset = target.x - self.start;
        Desired {
            x: self.start + sigma * offset,
            x_dot: sigma_dot * offset + sigma * target.x_dot,
            x_ddot: sigma_ddot * offset + 2.0 * sigma_dot * target.x_dot + sigma * target.x_ddot,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Vector2<f64>, b: &Vector2<f64>, tol: f64) -> bool {
        (a - b).amax() <= tol
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let circle = Circle::paper();
        let eps = 1e-6;
        for i in 0..200 {
            let t = 0.1 * i as f64;
            let d = circle.sample(t);
            let p = circle.sample(t + eps);
            let m = circle.sample(t - eps);
            let fd_v = (p.x - m.x) / (2.0 * eps);
            let fd_a = (p.x_dot - m.x_dot) / (2.0 * eps);
            assert!(close(&d.x_dot, &fd_v, 1e-7), "x_dot at t = {t}");
            assert!(close(&d.x_ddot, &fd_a, 1e-7), "x_ddot at t = {t}");
        }
    }

    #[test]
    fn paper_circle_start_point_and_radius() {
        let circle = Circle::paper();
        let d0 = circle.sample(0.0);
        let expected = Vector2::new(0.33 + 0.1 * 0.54_f64.sin(), 0.41 + 0.1 * 0.54_f64.cos());
        assert!(close(&d0.x, &expected, 1e-15));
        for i in 0..100 {
            let d = circle.sample(0.07 * i as f64);
            assert!(((d.x - circle.center).norm() - 0.1).abs() < 1e-15);
            assert!((d.x_dot.norm() - 0.3).abs() < 1e-14);
            assert!((d.x_ddot.norm() - 0.9).abs() < 1e-14);
            // Uniform circular motion: velocity tangent, acceleration centripetal.
            assert!(d.x_dot.dot(&(d.x - circle.center)).abs() < 1e-15);
            assert!(close(&d.x_ddot, &(-9.0 * (d.x - circle.center)), 1e-14));
        }
    }

    #[test]
    fn period_is_two_pi_over_rate() {
        let circle = Circle::paper();
        let period = 2.0 * std::f64::consts::PI / circle.rate;
        let a = circle.sample(0.3);
        let b = circle.sample(0.3 + period);
        assert!(close(&a.x, &b.x, 1e-14));
        assert!(close(&a.x_dot, &b.x_dot, 1e-13));
    }
    #[test]
    fn smooth_start_is_continuous_and_differentiable() {
        let circle = Circle::paper();
        let blend = SmoothStart {
            start: Vector2::new(0.05, 0.62),
            start_time: 0.5,
            duration: 2.0,
        };
        let at = |t: f64| blend.apply(t, circle.sample(t));
        // starts at x0, at rest
        let d0 = at(0.5);
        assert!(close(&d0.x, &blend.start, 1e-15));
        assert!(close(&d0.x_dot, &Vector2::zeros(), 1e-15));
        assert!(close(&d0.x_ddot, &Vector2::zeros(), 1e-15));
        // derivatives match central differences inside and across the end of the blend
        let eps = 1e-6;
        for i in 1..400 {
            let t = 0.5 + 0.006 * i as f64;
            let (d, p, m) = (at(t), at(t + eps), at(t - eps));
            assert!(
                close(&d.x_dot, &((p.x - m.x) / (2.0 * eps)), 1e-7),
                "v at {t}"
            );
            assert!(
                close(&d.x_ddot, &((p.x_dot - m.x_dot) / (2.0 * eps)), 1e-6),
                "a at {t}"
            );
        }
        // position, velocity and acceleration continuous at t0 + duration
        let end = 2.5;
        let (l, r) = (at(end - 1e-9), at(end + 1e-9));
        assert!(close(&l.x, &r.x, 1e-9));
        assert!(close(&l.x_dot, &r.x_dot, 1e-8));
        assert!(close(&l.x_ddot, &r.x_ddot, 1e-6));
        // the circle itself from then on
        assert_eq!(at(3.0), circle.sample(3.0));
        // no blend: the target, bit for bit
        let off = SmoothStart {
            duration: 0.0,
            ..blend
        };
        assert_eq!(off.apply(0.7, circle.sample(0.7)), circle.sample(0.7));
    }
}
