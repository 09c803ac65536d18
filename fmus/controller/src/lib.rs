//! The `AdaptiveJacobianController` FMU's shared library.
use adaptive_jacobian_fmu::models::controller::Controller;
adaptive_jacobian_fmu::export_fmi2!(Controller);
