//! Desired task-space trajectory xd(t) with its first two time derivatives, as needed by
//! (6) and (7) of Zhou et al. (Complexity 2020), and the paper's circle (Sec. 4.1).

use crate::math;
use nalgebra::Vector2;

/// Desired end-effector state at one instant: xd, ẋd, ẍd (used in (6), (7)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesiredState {
    /// Desired position xd, m.
    pub x: Vector2<f64>,
    /// Desired velocity ẋd, m/s.
    pub x_dot: Vector2<f64>,
    /// Desired acceleration ẍd, m/s².
    pub x_ddot: Vector2<f64>,
}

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
}
