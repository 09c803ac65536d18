//! The `AdaptiveJacobianController` FMU's shared library (FMI 2.0 and FMI 3.0).
use adaptive_jacobian_fmu::models::controller::Controller;
adaptive_jacobian_fmu::export_fmi2!(Controller);
adaptive_jacobian_fmu::export_fmi3!(Controller);
