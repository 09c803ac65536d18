//! The packaged FMUs the tests load (`target/fmu/*.fmu`) are never stale: the first call
//! of a process to [`crate::fmus`] (or to [`ensure_fmus_built`]) runs
//! `scripts/build-fmus --dev` (cargo's incremental build
//! of the FMU crates and the packer for the host, linux64; it repacks only what changed),
//! so that an edit to src/ is always picked up and `cargo test` works on a fresh clone.
//! The same build writes the FMI 3.0 archives (`target/fmu3/*.fmu`, the same binaries),
//! which [`crate::fmi3::fmus`] loads after the same call.
//! Cargo holds no lock while tests run, so the nested cargo build does not wait.
//!
//! `AJFMU_FMUS_FRESH=1` skips the build: scripts/test sets it after building the FMUs
//! itself (the shipped ones of `scripts/build-fmus`, profile fmu-release, zig, both platforms, which
//! the tests must then test, not rebuilt others over them), and scripts/test-win64 does
//! (under wine the tests cannot run the build), and scripts/leak-check does (it checks
//! the FMUs that are there, the shipped ones if scripts/build-fmus built them).

use std::process::Command;
use std::sync::OnceLock;

/// Builds the FMUs once per test process (see the module's documentation); panics with
/// the build's output, naming the command, if it fails.
pub fn ensure_fmus_built() {
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        if std::env::var_os("AJFMU_FMUS_FRESH").is_some_and(|v| !v.is_empty() && v != "0") {
            return;
        }
        let root = crate::repo_root();
        let root = root.as_path();
        let how = "scripts/build-fmus --dev (or scripts/build-fmus, then AJFMU_FMUS_FRESH=1)";
        if cfg!(windows) {
            panic!("the FMUs cannot be built from a Windows test process: build them with {how}");
        }
        let output = Command::new(root.join("scripts/build-fmus"))
            .arg("--dev")
            .current_dir(root)
            .output()
            .unwrap_or_else(|e| panic!("running {how}: {e}"));
        if !output.status.success() {
            panic!(
                "{how} failed ({}):\n{}\n{}",
                output.status,
                String::from_utf8_lossy(&output.stdout),
                String::from_utf8_lossy(&output.stderr)
            );
        }
    });
}
