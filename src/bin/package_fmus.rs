//! Packs the built shared libraries into `.fmu` archives.
//!
//! Usage: `package-fmus [--profile release|debug] [--out DIR] [--ssp-out FILE]
//! [--write-descriptions]`, or `package-fmus --interface-tables` (the Markdown tables of
//! README.md), or `package-fmus --check-ssp FILE.ssp` (check an SSP archive's SSD and
//! parameter sets against its FMUs; exit status 1 and one line per problem if any)
//! (run by `scripts/build-fmus` after `cargo build`). `--write-descriptions` also
//! regenerates `modelDescription/*.xml`, which a test compares with the variable tables.
//! After the FMUs it writes the closed loop as an SSP (default
//! `target/ssp/PlanarArmTracking.ssp`) from the FMUs just written, and checks it.

use std::path::{Path, PathBuf};

use adaptive_jacobian_fmu::fmi2::description::model_description;
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::fmi2::package::write_fmu;
use adaptive_jacobian_fmu::models::{controller::Controller, null::NullController, plant::Plant};
use adaptive_jacobian_fmu::ssp;

fn pack<M: Model>(
    root: &Path,
    profile: &str,
    out: &Path,
    crate_name: &str,
    write_descriptions: bool,
) -> std::io::Result<PathBuf> {
    let xml = model_description::<M>();
    if write_descriptions {
        std::fs::write(
            root.join("modelDescription")
                .join(format!("{}.xml", M::MODEL_IDENTIFIER)),
            &xml,
        )?;
    }
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    let library = target.join(profile).join(format!("lib{crate_name}.so"));
    let fmu = out.join(format!("{}.fmu", M::MODEL_IDENTIFIER));
    write_fmu(&fmu, M::MODEL_IDENTIFIER, &xml, &library)
        .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", library.display())))?;
    Ok(fmu)
}

/// Writes the SSP from the FMUs in `fmu_dir`, then checks the archive as written; a bad
/// archive is removed.
fn write_ssp(fmu_dir: &Path, ssp: &Path) -> Result<(), Vec<String>> {
    let spec = ssp::planar_arm_tracking().map_err(|e| vec![e])?;
    ssp::write::write_ssp(&spec, fmu_dir, ssp).map_err(|e| vec![e])?;
    ssp::check::check_archive(ssp).inspect_err(|_| {
        let _ = std::fs::remove_file(ssp);
    })
}

fn check_ssp(path: &Path) -> ! {
    match ssp::check::check_archive(path) {
        Ok(()) => {
            println!("{}: SSD and parameter sets match the FMUs", path.display());
            std::process::exit(0)
        }
        Err(errors) => {
            for e in &errors {
                eprintln!("package-fmus: {e}");
            }
            eprintln!(
                "package-fmus: {} refused ({} problem(s))",
                path.display(),
                errors.len()
            );
            std::process::exit(1)
        }
    }
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut profile = "release".to_string();
    let mut out = root.join("target").join("fmu");
    let mut ssp_out = root
        .join("target")
        .join("ssp")
        .join(format!("{}.ssp", ssp::SYSTEM_NAME));
    let mut write_descriptions = false;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--profile" => profile = args.next().expect("--profile needs a value"),
            "--out" => out = PathBuf::from(args.next().expect("--out needs a value")),
            "--ssp-out" => ssp_out = PathBuf::from(args.next().expect("--ssp-out needs a value")),
            "--check-ssp" => check_ssp(Path::new(&args.next().expect("--check-ssp needs a file"))),
            "--write-descriptions" => write_descriptions = true,
            "--interface-tables" => {
                use adaptive_jacobian_fmu::fmi2::description::interface_table;
                println!("{}", interface_table::<Controller>());
                println!("{}", interface_table::<Plant>());
                return;
            }
            other => {
                eprintln!("package-fmus: unknown argument {other:?}");
                std::process::exit(2);
            }
        }
    }
    let results = [
        pack::<Controller>(
            &root,
            &profile,
            &out,
            "adaptive_jacobian_controller",
            write_descriptions,
        ),
        pack::<Plant>(
            &root,
            &profile,
            &out,
            "planar_arm_plant",
            write_descriptions,
        ),
        pack::<NullController>(&root, &profile, &out, "null_fmu", write_descriptions),
    ];
    let mut failed = false;
    for r in results {
        match r {
            Ok(path) => println!("wrote {}", path.display()),
            Err(e) => {
                eprintln!("package-fmus: {e}");
                failed = true;
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
    match write_ssp(&out, &ssp_out) {
        Ok(()) => println!("wrote {}", ssp_out.display()),
        Err(errors) => {
            for e in errors {
                eprintln!("package-fmus: {e}");
            }
            std::process::exit(1);
        }
    }
}
