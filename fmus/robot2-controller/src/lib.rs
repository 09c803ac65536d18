//! The shared library of the controller FMUs of 2-joint arms (`package-fmus --robot`
//! renames it to each robot's modelIdentifier; the arm is read from the FMU's resources).
use adaptive_jacobian_fmu::models::robot_controller::RobotController2;
adaptive_jacobian_fmu::export_fmi2!(RobotController2);
adaptive_jacobian_fmu::export_fmi3!(RobotController2);
