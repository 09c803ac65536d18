//! The FMI 3.0 Co-Simulation layer, beside the FMI 2.0 one and over the same
//! [`Model`](crate::fmi2::model::Model) trait and variable tables (issue 21).
//!
//! Nothing of a model changes: an FMU's one binary exports both APIs (`export_fmi2!` and
//! [`export_fmi3!`](crate::export_fmi3)), and every FMI 3 call goes to the same
//! [`Instance`](crate::fmi2::instance::Instance): its state machine, argument checks, FMU
//! state and logging. What FMI 3 adds is a mapping:
//!
//! - [`variables`]: one FMI 3 variable per table entry (an array with `<Dimension>` for a
//!   vector), its value reference, and the table's scalars it stands for;
//! - [`names`]: the FMI 2 names in the shared layer's messages, said in FMI 3 words;
//! - [`abi`]: the `extern "C"` functions, emitted by [`export_fmi3!`](crate::export_fmi3);
//! - [`description`]: the FMI 3 `modelDescription.xml`, generated from the same table;
//! - [`terminals`]: `terminalsAndIcons/terminalsAndIcons.xml`, a terminal per connector
//!   of the closed loop, from the same table.

#[allow(unsafe_code)]
pub mod abi;
pub mod description;
mod export;
pub mod names;
pub mod terminals;
pub mod variables;

/// The FMI 3 platform tuple of an FMI 2 platform folder (FMI 3.0 §2.5.1.1).
pub fn platform_tuple(fmi2_platform: &str) -> Option<&'static str> {
    match fmi2_platform {
        "linux64" => Some("x86_64-linux"),
        "win64" => Some("x86_64-windows"),
        _ => None,
    }
}
