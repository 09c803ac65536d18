//! Adaptive inverse-Jacobian tracking control of robot manipulators with uncertain
//! kinematics, dynamics and actuator gains (Zhou, Yang, Wang, Chen, Chen, *Complexity*
//! 2020, 5070354), packaged as FMI 2.0 Co-Simulation FMUs.
//!
//! - [`robot`], [`trajectory`], [`control`]: the pure math core, no FMI;
//! - [`fmi2`]: the FMI 2.0 layer shared by every FMU;
//! - [`models`]: the FMUs' models (controller, plant, and the no-math floor).

pub mod control;
pub mod fmi2;
pub mod models;
pub mod robot;
pub mod trajectory;
