//! The `PlanarArmPlant` FMU's shared library.
use adaptive_jacobian_fmu::models::plant::Plant;
adaptive_jacobian_fmu::export_fmi2!(Plant);
adaptive_jacobian_fmu::export_fmi3!(Plant);
