//! Packs the built shared libraries into `.fmu` archives.
//!
//! Usage: `package-fmus [--profile release|debug] [--out DIR] [--write-descriptions]`,
//! or `package-fmus --interface-tables` (the Markdown tables of README.md)
//! (run by `scripts/build-fmus` after `cargo build`). `--write-descriptions` also
//! regenerates `modelDescription/*.xml`, which a test compares with the variable tables.

use std::path::{Path, PathBuf};

use adaptive_jacobian_fmu::fmi2::description::model_description;
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::fmi2::package::write_fmu;
use adaptive_jacobian_fmu::models::{controller::Controller, null::NullController, plant::Plant};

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

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut profile = "release".to_string();
    let mut out = root.join("target").join("fmu");
    let mut write_descriptions = false;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--profile" => profile = args.next().expect("--profile needs a value"),
            "--out" => out = PathBuf::from(args.next().expect("--out needs a value")),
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
}
