//! The paper's case 1 through the Rust `fmi` crate (0.8) as master, for
//! tests/python/test_masters.py and tests/python/test_win64.py:
//!
//!     cargo run --release --example fmi_crate_case1 -- \
//!         [--fmi 2|3] [--scheme gauss-seidel|jacobi] [--steps N] [--fmu-dir DIR] OUT.csv
//!
//! Loads the packaged AdaptiveJacobianController.fmu and PlanarArmPlant.fmu through the
//! crate's FMI 2.0 import (`--fmi 2`, the default; directory target/fmu) or its FMI 3.0
//! import (`--fmi 3`; directory target/fmu3), runs N communication steps (default
//! 20000 = 2 s at h = 1e-4 s) with the given coupling scheme (see case.rs) and writes the
//! controller's u after each step to OUT.csv as `k,u1,u2`. (One example for both
//! versions: each example is one more fat-LTO link of the win64 build.)

mod case;

use std::path::PathBuf;
use std::process::ExitCode;

fn usage() -> ExitCode {
    eprintln!(
        "usage: fmi_crate_case1 [--fmi 2|3] [--scheme gauss-seidel|jacobi] [--steps N] \
         [--fmu-dir DIR] OUT.csv"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let mut scheme = case::Scheme::GaussSeidel;
    let mut steps = case::DEFAULT_STEPS;
    let mut version = case::FmiVersion::Fmi2;
    let mut fmu_dir = None;
    let mut out = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--scheme" => match args.next().as_deref().and_then(case::Scheme::parse) {
                Some(s) => scheme = s,
                None => return usage(),
            },
            "--fmi" => match args.next().as_deref().and_then(case::FmiVersion::parse) {
                Some(v) => version = v,
                None => return usage(),
            },
            "--steps" => match args.next().and_then(|s| s.parse().ok()) {
                Some(n) => steps = n,
                None => return usage(),
            },
            "--fmu-dir" => match args.next() {
                Some(d) => fmu_dir = Some(PathBuf::from(d)),
                None => return usage(),
            },
            _ if out.is_none() && !arg.starts_with("--") => out = Some(PathBuf::from(arg)),
            _ => return usage(),
        }
    }
    let Some(out) = out else {
        return usage();
    };
    let fmu_dir = fmu_dir.unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(version.default_fmu_dir())
    });
    let trace = case::run_fmi_crate(version, &fmu_dir, scheme, steps);
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent).expect("cannot create the output directory");
    }
    std::fs::write(&out, case::to_csv(&trace)).expect("cannot write the output file");
    eprintln!(
        "fmi crate, {version:?}, {scheme:?}, {steps} steps: u written to {}",
        out.display()
    );
    ExitCode::SUCCESS
}
