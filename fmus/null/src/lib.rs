//! The `NullController` FMU's shared library (benchmark floor).
use adaptive_jacobian_fmu::models::null::NullController;
adaptive_jacobian_fmu::export_fmi2!(NullController);
adaptive_jacobian_fmu::export_fmi3!(NullController);
