//! Adaptive inverse-Jacobian tracking control of robot manipulators with uncertain
//! kinematics, dynamics and actuator gains (Zhou, Yang, Wang, Chen, Chen, *Complexity*
//! 2020, 5070354), packaged as FMI 2.0 Co-Simulation FMUs.
//!
//! - [`robot`], [`trajectory`], [`control`]: the pure math core, no FMI;
//! - [`adaptive`]: the one law (22), (41), (42) with (24)-(26) for every arm, generic over
//!   [`adaptive::AdaptiveArm`] (the paper's closed forms and `chain::law::RobotLaw`);
//! - [`fmi2`]: the FMI 2.0 layer shared by every FMU;
//! - [`math`]: the step path's transcendental functions, pure Rust (bit-identical on every platform);
//! - [`models`]: the FMUs' models (controller, plant, and the no-math floor);
//! - [`pose`]: the pose (6-D) task's orientation error and the redundant arm's reference (issue 20);
//! - [`paper`]: the numbers of the paper's simulation (arm, gains, cases), in one place;
//! - [`ssp`]: the closed loop as an SSP 1.0 system (SSD, parameter sets, checks).
//!
//! No `unsafe` code outside the C ABI ([`fmi2::abi`]).

#![deny(unsafe_code)]

pub mod adaptive;
pub mod chain;
pub mod control;
pub mod fmi2;
pub mod fmi3;
pub mod math;
pub mod models;
pub mod online_step;
pub mod paper;
pub mod pose;
pub mod robot;
pub mod robust;
pub mod ssp;
pub mod trajectory;

/// A tiny deterministic xorshift64 generator for the unit tests' random samples.
#[cfg(test)]
pub(crate) mod test_rng {
    use nalgebra::{Matrix2, Vector2, Vector3, Vector4};

    pub struct Rng(pub u64);

    impl Rng {
        pub fn next_u64(&mut self) -> u64 {
            let mut x = self.0;
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            self.0 = x;
            x
        }
        /// Uniform in [lo, hi).
        pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * u
        }
        pub fn vec2(&mut self, r: f64) -> Vector2<f64> {
            Vector2::new(self.uniform(-r, r), self.uniform(-r, r))
        }
        pub fn vec3(&mut self, r: f64) -> Vector3<f64> {
            Vector3::new(
                self.uniform(-r, r),
                self.uniform(-r, r),
                self.uniform(-r, r),
            )
        }
        pub fn vec4(&mut self, r: f64) -> Vector4<f64> {
            Vector4::new(
                self.uniform(-r, r),
                self.uniform(-r, r),
                self.uniform(-r, r),
                self.uniform(-r, r),
            )
        }
        pub fn mat2(&mut self, r: f64) -> Matrix2<f64> {
            Matrix2::new(
                self.uniform(-r, r),
                self.uniform(-r, r),
                self.uniform(-r, r),
                self.uniform(-r, r),
            )
        }
    }
}
