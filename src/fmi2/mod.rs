//! The FMI 2.0 Co-Simulation layer shared by every FMU of this project.
//!
//! - [`variables`]: the variable table types (one source of truth per variable);
//! - [`model`]: the [`Model`](model::Model) trait a model implements, and its value store;
//! - [`instance`]: the per-instance state machine, argument checks and FMU state (safe Rust);
//! - [`abi`]: the `extern "C"` functions, emitted into each FMU's cdylib by
//!   [`export_fmi2!`](crate::export_fmi2) (the only `unsafe` code of the project);
//! - [`description`]: `modelDescription.xml`, generated from the table;
//! - [`package`]: the `.fmu` archive;
//! - [`resources`]: `fmuResourceLocation` as a local path.

#[allow(unsafe_code)]
pub mod abi;
pub mod description;
pub mod documentation;
pub mod instance;
pub mod model;
pub mod package;
pub mod resources;
pub mod variables;

use model::ModelInfo;
use variables::{Causality, Kind, Start};

/// The GUID of an interface: a hash of everything in its interface (identifier, every
/// variable's name, value reference, type, unit, causality, variability and start).
/// A model description and a binary built from different tables therefore never match.
pub fn guid(info: &ModelInfo) -> String {
    // Two independent 64-bit FNV-1a hashes make 128 bits.
    let mut a: u64 = 0xcbf2_9ce4_8422_2325;
    let mut b: u64 = 0x6c62_272e_07bb_0142;
    let mut feed = |bytes: &[u8]| {
        for &byte in bytes {
            a = (a ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
            b = (b ^ byte as u64)
                .wrapping_mul(0x0000_0100_0000_01b3)
                .rotate_left(5);
        }
        a = (a ^ 0xff).wrapping_mul(0x0000_0100_0000_01b3);
        b = (b ^ 0xff)
            .wrapping_mul(0x0000_0100_0000_01b3)
            .rotate_left(5);
    };
    feed(info.identifier.as_bytes());
    feed(&instance::STATE_FORMAT_VERSION.to_le_bytes());
    for v in info.variables.iter() {
        feed(v.name.as_bytes());
        feed(&(v.len as u64).to_le_bytes());
        feed(&v.vr.to_le_bytes());
        feed(format!("{:?}{:?}", v.causality, v.variability).as_bytes());
        match v.kind {
            Kind::Real { unit } => feed(unit.as_bytes()),
            Kind::Enumeration { type_name } => {
                feed(b"Integer");
                feed(type_name.as_bytes())
            }
            Kind::Boolean => feed(b"Boolean"),
        }
        match &v.start {
            Start::None => feed(b"-"),
            Start::Real(s) => s.iter().for_each(|x| feed(&x.to_bits().to_le_bytes())),
            Start::Integer(s) => s.iter().for_each(|x| feed(&x.to_le_bytes())),
            Start::Boolean(s) => s.iter().for_each(|x| feed(&[*x as u8])),
        }
        // What an output depends on is part of the description (`<ModelStructure>`).
        if v.causality == Causality::Output {
            feed(format!("{:?}", v.dependence).as_bytes());
        }
    }
    for e in info.enumerations.iter() {
        feed(e.name.as_bytes());
        e.items.iter().for_each(|i| feed(i.name.as_bytes()));
    }
    let hex = format!("{a:016x}{b:016x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}
