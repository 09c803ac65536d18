//! The suites that load the packaged FMUs' binaries (`target/fmu/*.fmu`), as ONE test
//! binary: what scripts/test-win64 runs under wine against the win64 DLLs. Each suite
//! stays its own file (tests/<suite>.rs, its own binary on linux64 with `cargo test`);
//! here they are modules, so that the win64 build links one test binary with the FMUs'
//! profile (fat LTO, one codegen unit: std is built once for the DLLs and the tests)
//! instead of one per suite. A suite added under tests/ that loads the FMUs
//! (`use harness::...`, `mod common;`, `mod fresh;`, or it names target/fmu*) gets a line here;
//! scripts/test-win64 fails, naming it, if one is missing.
//!
//! Not built by `cargo test` (`test = false` in Cargo.toml: on linux64 the suites run
//! as their own binaries); `cargo test --release --test win64` runs it on linux64 too.
//! The no-allocation tests (tests/no_alloc*.rs) are not here: they link the models into
//! the test binary and load no FMU binary (and each has its own global allocator).

// A suite may include a shared file as its own module: the same file several times here.
#![allow(clippy::duplicate_mod)]

#[path = "../conformance_arguments.rs"]
mod conformance_arguments;
#[path = "../conformance_concurrency.rs"]
mod conformance_concurrency;
#[path = "../conformance_fmu_state.rs"]
mod conformance_fmu_state;
#[path = "../conformance_state_machine.rs"]
mod conformance_state_machine;
#[path = "../fmi3_conformance.rs"]
mod fmi3_conformance;
#[path = "../fuzz_call_sequences.rs"]
mod fuzz_call_sequences;
#[path = "../masters_fmi_crate.rs"]
mod masters_fmi_crate;
