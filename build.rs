//! Embeds prepared FMU binaries into the packer (issue 19: a packer that installs and runs
//! without the source tree). With `AJFMU_EMBED=DIR` (written by `package-fmus --stage DIR`
//! after scripts/build-fmus: `DIR/<platform>/<crate>.<so|dll>`, already stripped, and
//! `DIR/THIRD-PARTY.txt`), `$OUT_DIR/embedded.rs` includes them with `include_bytes!`;
//! without it the tables are empty and the packer reads the binaries from target/ as before.

use std::fmt::Write;
use std::path::Path;

const CRATES: &[&str] = &[
    "adaptive_jacobian_controller",
    "planar_arm_plant",
    "null_fmu",
    "robot2_controller",
    "robot3_controller",
    "robot2_plant",
    "robot3_plant",
];
const PLATFORMS: &[(&str, &str)] = &[("linux64", "so"), ("win64", "dll")];

fn main() {
    println!("cargo:rerun-if-env-changed=AJFMU_EMBED");
    println!("cargo:rerun-if-changed=build.rs");
    let mut out = String::from("pub static EMBEDDED_BINARIES: &[(&str, &str, &[u8])] = &[\n");
    let mut third_party = "None".to_string();
    if let Some(dir) = std::env::var_os("AJFMU_EMBED") {
        let dir = Path::new(&dir);
        for (platform, ext) in PLATFORMS {
            for name in CRATES {
                let file = dir.join(platform).join(format!("{name}.{ext}"));
                if file.is_file() {
                    println!("cargo:rerun-if-changed={}", file.display());
                    writeln!(
                        out,
                        "    ({platform:?}, {name:?}, include_bytes!({:?})),",
                        file.canonicalize().expect("an existing file").display()
                    )
                    .unwrap();
                }
            }
        }
        let file = dir.join("THIRD-PARTY.txt");
        assert!(
            file.is_file(),
            "AJFMU_EMBED={}: no THIRD-PARTY.txt (write the folder with package-fmus --stage)",
            dir.display()
        );
        println!("cargo:rerun-if-changed={}", file.display());
        third_party = format!(
            "Some(include_str!({:?}))",
            file.canonicalize().unwrap().display()
        );
    }
    out.push_str("];\n");
    writeln!(
        out,
        "pub static EMBEDDED_THIRD_PARTY: Option<&str> = {third_party};"
    )
    .unwrap();
    let path = Path::new(&std::env::var_os("OUT_DIR").unwrap()).join("embedded.rs");
    std::fs::write(path, out).unwrap();
}
