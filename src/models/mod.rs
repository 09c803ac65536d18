//! The models behind the FMUs, each a [`Model`](crate::fmi2::model::Model) on the shared
//! FMI layer: a variable table plus `exit_initialization` and `do_step`.

pub mod controller;
pub mod null;
pub mod plant;
