//! Packs the built shared libraries into `.fmu` archives.
//!
//! Usage: `package-fmus [--profile NAME] [--out DIR] [--platforms linux64,win64] [--host]
//! [--write-descriptions]`, or `package-fmus --interface-tables` (the Markdown tables of
//! docs/interface.md) (run by `scripts/build-fmus` after the cross builds). `--write-descriptions`
//! also regenerates `modelDescription/*.xml` and the FMI 3.0 `modelDescription/fmi3/*.xml`,
//! which a test compares with the variable tables.
//!
//! Each FMU gets `binaries/linux64/<id>.so` (from the glibc-2.17 build in
//! `target/x86_64-unknown-linux-gnu/<profile>/`) and `binaries/win64/<id>.dll` (from
//! `target/win64/x86_64-win7-windows-gnu/<profile>/`), stripped; their debug info is kept
//! beside the FMUs in `target/fmu-debug/<platform>/` (linked by `.gnu_debuglink`).
//! `--host` takes the linux64 binaries from a host build without `--target`
//! (`target/<profile>/`, e.g. the `fmu-dev` profile of `scripts/build-fmus --dev`): linked
//! against this machine's glibc, for development and `scripts/reproduce`, not for shipping.
//! `documentation/index.html` is generated from the variable table and
//! `docs/fmu/<id>.html`; `documentation/licenses/` gets LICENSE-MIT, LICENSE-APACHE and
//! THIRD-PARTY.txt (the crates linked into the binaries, from `cargo tree`).
//!
//! Every FMU is written twice from one binary (issue 21, docs/fmi3.md): the FMI 2.0
//! archive to `--out` (default `target/fmu`) and the FMI 3.0 one, with its own
//! `modelDescription.xml` and the binaries under `binaries/x86_64-linux/` and
//! `binaries/x86_64-windows/`, to `--fmi3-out` (default `target/fmu3`, or `fmi3/` inside
//! a `--out` folder given).
//!
//! `package-fmus --robot ROBOT.urdf --tip LINK [--task xy|xz|yz|xyz] --name NAME
//! [--plant-robot TRUE.urdf] [--base LINK] [--joints A,B,C] [--lock NAME=VALUE,..]
//! [--tip-offset x,y,z] [--phi-k-uncertainty U] [--ssp]` writes instead the two FMUs of one
//! robot (issues 12, 19, 22; the sub-chain options: docs/robots-from-urdf.md),
//! `<NAME>Controller.fmu` (from ROBOT.urdf, the nominal arm) and `<NAME>Plant.fmu` (from
//! TRUE.urdf, default ROBOT.urdf), each with the per-N binary (`robot<N>_controller`,
//! `robot<N>_plant`) renamed to its modelIdentifier, `resources/robot.urdf` and
//! `resources/robot.json`, documentation and licences, and the model description from the
//! robot's interface. A description that cannot be read or does not describe an arm the
//! law can control (and a structural mismatch of TRUE.urdf) is an error naming the element,
//! and no FMU is written.
//!
//! Installed (issue 19, docs/robots-from-urdf.md): `package-fmus --stage DIR` writes the
//! stripped binaries of every FMU crate and THIRD-PARTY.txt to DIR; a packer built with
//! `AJFMU_EMBED=DIR` (build.rs) carries them, writes to the working directory by default and
//! needs neither the source tree nor cargo nor objcopy. The documentation prose and the
//! licences are compiled into every build.
//!
//! `package-fmus --check-ssp FILE.ssp` checks an SSP archive's SSD and parameter sets
//! against its FMUs (exit status 1 and one line per problem if any). After the FMUs the
//! packer writes the closed loop as an SSP (default `target/ssp/PlanarArmTracking.ssp`,
//! `--ssp-out FILE`) from the FMUs just written, and checks it; with `--robot ... --ssp`
//! the generated pair's `<NAME>Tracking.ssp` (default `target/ssp/`, `--ssp-out FILE`).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use adaptive_jacobian_fmu::fmi2::description::model_description;
use adaptive_jacobian_fmu::fmi2::documentation::{index_html, index_html_for, Api, LICENSE_FILES};
use adaptive_jacobian_fmu::fmi2::model::ModelInfo;
use adaptive_jacobian_fmu::fmi2::package::{write_fmu, ArchiveFile};
use adaptive_jacobian_fmu::fmi3;
use adaptive_jacobian_fmu::models::robot_package::{self, PlannedFmu, RobotRequest};
use adaptive_jacobian_fmu::models::{controller::Controller, null::NullController, plant::Plant};
use adaptive_jacobian_fmu::ssp;

/// An FMI platform: its binaries/ folder, where cargo puts its build under target/, the
/// library extension, and the objcopy that reads its object format.
struct Platform {
    name: &'static str,
    target_dir: &'static str,
    extension: &'static str,
    objcopy: &'static str,
}

const PLATFORMS: &[Platform] = &[
    Platform {
        name: "linux64",
        target_dir: "x86_64-unknown-linux-gnu",
        extension: "so",
        objcopy: "objcopy",
    },
    Platform {
        name: "win64",
        target_dir: "win64/x86_64-win7-windows-gnu",
        extension: "dll",
        objcopy: "x86_64-w64-mingw32-objcopy",
    },
];

/// linux64 from a host build (`--host`): cargo without `--target` puts it in target/<profile>/.
const HOST_LINUX64: Platform = Platform {
    name: "linux64",
    target_dir: "",
    extension: "so",
    objcopy: "objcopy",
};

/// The binaries embedded at build time (`AJFMU_EMBED=DIR cargo install --path .`, build.rs):
/// `EMBEDDED_BINARIES` (platform, crate, stripped bytes), `EMBEDDED_THIRD_PARTY`.
mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// The prose of each FMU's documentation (docs/fmu/<name>.html), compiled in.
fn prose(name: &str) -> std::io::Result<&'static str> {
    Ok(match name {
        "AdaptiveJacobianController" => {
            include_str!("../../docs/fmu/AdaptiveJacobianController.html")
        }
        "PlanarArmPlant" => include_str!("../../docs/fmu/PlanarArmPlant.html"),
        "NullController" => include_str!("../../docs/fmu/NullController.html"),
        "RobotController" => include_str!("../../docs/fmu/RobotController.html"),
        "RobotPlant" => include_str!("../../docs/fmu/RobotPlant.html"),
        other => {
            return Err(io_error(format!(
                "docs/fmu/{other}.html: no such documentation (every FMU needs its documentation)"
            )))
        }
    })
}

/// The FMU binary of `crate_name` for `platform`: the embedded one (already stripped), or
/// the build in target/ stripped now.
fn binary(
    target: &Path,
    profile: &str,
    platform: &Platform,
    crate_name: &str,
    id: &str,
) -> std::io::Result<Vec<u8>> {
    if let Some((_, _, bytes)) = embedded::EMBEDDED_BINARIES
        .iter()
        .find(|(p, c, _)| *p == platform.name && *c == crate_name)
    {
        return Ok(bytes.to_vec());
    }
    if !embedded::EMBEDDED_BINARIES.is_empty() {
        return Err(io_error(format!(
            "this package-fmus carries no {} binary of {crate_name} (it was built with \
             AJFMU_EMBED from a folder without it): choose --platforms among those it carries",
            platform.name
        )));
    }
    stripped_binary(target, profile, platform, crate_name, id)
}

/// Every cdylib crate (the paper's FMUs and the robot binaries), for `--stage`.
const ALL_CRATES: &[&str] = &[
    "adaptive_jacobian_controller",
    "planar_arm_plant",
    "null_fmu",
    "robot2_controller",
    "robot3_controller",
    "robot2_plant",
    "robot3_plant",
];

/// `--stage DIR`: the stripped binaries (`DIR/<platform>/<crate>.<ext>`, debug info in
/// target/fmu-debug/) and THIRD-PARTY.txt that `AJFMU_EMBED=DIR` compiles into the packer.
fn stage(
    dir: &Path,
    root: &Path,
    target: &Path,
    profile: &str,
    platforms: &[&Platform],
) -> std::io::Result<()> {
    for p in platforms {
        let out = dir.join(p.name);
        std::fs::create_dir_all(&out)?;
        for name in ALL_CRATES {
            let bytes = stripped_binary(target, profile, p, name, name)?;
            std::fs::write(out.join(format!("{name}.{}", p.extension)), bytes)?;
        }
    }
    std::fs::write(dir.join("THIRD-PARTY.txt"), third_party(root)?)?;
    Ok(())
}

/// The cdylib crates of the controller, plant and null FMUs.
const CRATES: &[&str] = &[
    "adaptive_jacobian_controller",
    "planar_arm_plant",
    "null_fmu",
];

/// The cdylib crates of the robot FMUs (one binary per number of joints).
const ROBOT_CRATES: &[&str] = &["robot2_plant", "robot3_plant"];

fn io_error(message: String) -> std::io::Error {
    std::io::Error::other(message)
}

fn run(command: &mut Command) -> std::io::Result<()> {
    let status = command.status()?;
    if status.success() {
        Ok(())
    } else {
        Err(io_error(format!("{command:?} failed: {status}")))
    }
}

/// The stripped binary of `crate_name` for `platform`; its debug info goes to
/// target/fmu-debug/<platform>/<id>.<ext>.debug.
fn stripped_binary(
    target: &Path,
    profile: &str,
    platform: &Platform,
    crate_name: &str,
    id: &str,
) -> std::io::Result<Vec<u8>> {
    let built = match platform.extension {
        "dll" => format!("{crate_name}.dll"),
        _ => format!("lib{crate_name}.so"),
    };
    let built = target.join(platform.target_dir).join(profile).join(built);
    if !built.is_file() {
        return Err(io_error(format!(
            "{} is missing: build it with scripts/build-fmus",
            built.display()
        )));
    }
    let debug_dir = target.join("fmu-debug").join(platform.name);
    std::fs::create_dir_all(&debug_dir)?;
    let file = format!("{id}.{}", platform.extension);
    let debug = debug_dir.join(format!("{file}.debug"));
    // The stripped copy under a name of this process's own: packers running side by side
    // (the tests do) never read each other's half-written file.
    let own = format!("{file}.{}.tmp", std::process::id());
    let stripped = debug_dir.join(&own);
    run(Command::new(platform.objcopy)
        .arg("--only-keep-debug")
        .arg(&built)
        .arg(&debug))?;
    // The debug link is resolved relative to the binary's directory: run from there.
    run(Command::new(platform.objcopy)
        .current_dir(&debug_dir)
        .arg("--strip-all")
        .arg(format!("--add-gnu-debuglink={file}.debug"))
        .arg(&built)
        .arg(&own))?;
    let bytes = std::fs::read(&stripped);
    let _ = std::fs::remove_file(&stripped);
    bytes
}

/// THIRD-PARTY.txt: the crates the FMU libraries are built from, with their licences.
fn third_party(root: &Path) -> std::io::Result<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut crates = BTreeSet::new();
    for name in CRATES.iter().chain(ROBOT_CRATES) {
        let out = Command::new(&cargo)
            .current_dir(root)
            .args([
                "tree",
                "--quiet",
                "--offline",
                "-e",
                "normal",
                "--prefix",
                "none",
            ])
            .args(["--format", "{p}\t{l}", "-p", name])
            .output()?;
        if !out.status.success() {
            return Err(io_error(format!(
                "cargo tree -p {name} failed: {}",
                String::from_utf8_lossy(&out.stderr)
            )));
        }
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            let line = line.trim_end_matches(" (*)");
            let Some((package, licence)) = line.split_once('\t') else {
                continue;
            };
            if package.contains("(/") || package.contains("(proc-macro)") {
                continue; // our own crates; proc macros run at build time only
            }
            crates.insert(format!(
                "{package:<28} {}",
                licence.trim_end_matches(" (*)")
            ));
        }
    }
    let mut x = String::from(
        "Third-party code in the binaries of this FMU\n\
         ============================================\n\n\
         The binaries are built from the crates below (from `cargo tree -e normal`; not every\n\
         one of them ends up in the linked code), each under the licence named beside it, and\n\
         contain parts of the Rust standard library (MIT OR Apache-2.0). fmi-sys carries the\n\
         FMI 2.0 and 3.0 headers of the Modelica Association (BSD 2-Clause). The win64 DLL also\n\
         contains start-up code of the mingw-w64 runtime (ZPL 2.1 / public domain) and\n\
         parts of libgcc (GPL-3.0 with the GCC Runtime Library Exception). The licence texts\n\
         of MIT and Apache-2.0 are beside this file; the others are those of the named\n\
         projects.\n\n",
    );
    for c in crates {
        x.push_str(&c);
        x.push('\n');
    }
    Ok(x)
}

/// The files of an FMI 3.0 archive from those of the FMI 2.0 one: the same binaries
/// under the FMI 3 platform tuples (`binaries/x86_64-linux/`, `binaries/x86_64-windows/`),
/// the same licences and resources (issue 21: one binary serves both versions), and
/// `documentation/index.html` generated for FMI 3 (its variables, value references and
/// platform folders) from the same table and prose, and the terminals of the closed
/// loop's connectors (`terminalsAndIcons/terminalsAndIcons.xml`, src/fmi3/terminals.rs).
fn fmi3_files(files: &[ArchiveFile], info: &ModelInfo, prose: &str) -> Vec<ArchiveFile> {
    let tuples: Vec<&str> = files
        .iter()
        .filter_map(|f| f.path.strip_prefix("binaries/")?.split_once('/'))
        .filter_map(|(platform, _)| fmi3::platform_tuple(platform))
        .collect();
    let terminals = ArchiveFile {
        path: fmi3::terminals::PATH.to_string(),
        contents: fmi3::terminals::terminals_and_icons(info).into_bytes(),
    };
    files
        .iter()
        .map(|f| {
            if f.path == "documentation/index.html" {
                return ArchiveFile {
                    path: f.path.clone(),
                    contents: index_html_for(Api::Fmi3, info, prose, &tuples).into_bytes(),
                };
            }
            let mut path = f.path.clone();
            if let Some(rest) = f.path.strip_prefix("binaries/") {
                if let Some((platform, file)) = rest.split_once('/') {
                    if let Some(tuple) = fmi3::platform_tuple(platform) {
                        path = format!("binaries/{tuple}/{file}");
                    }
                }
            }
            ArchiveFile {
                path,
                contents: f.contents.clone(),
            }
        })
        .chain(std::iter::once(terminals))
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn pack(
    info: &ModelInfo,
    root: &Path,
    target: &Path,
    profile: &str,
    out: &Path,
    out3: &Path,
    crate_name: &str,
    platforms: &[&Platform],
    licenses: &[ArchiveFile],
    write_descriptions: bool,
) -> std::io::Result<[PathBuf; 2]> {
    let id = &*info.identifier;
    let xml = model_description(info);
    if write_descriptions {
        std::fs::write(
            root.join("modelDescription").join(format!("{id}.xml")),
            &xml,
        )?;
        // The FMI 3.0 description beside it (docs/fmi3.md).
        let fmi3_dir = root.join("modelDescription").join("fmi3");
        std::fs::create_dir_all(&fmi3_dir)?;
        std::fs::write(
            fmi3_dir.join(format!("{id}.xml")),
            fmi3::description::model_description(info),
        )?;
    }
    let prose = prose(id)?;
    let mut files = Vec::new();
    for p in platforms {
        files.push(ArchiveFile {
            path: format!("binaries/{}/{id}.{}", p.name, p.extension),
            contents: binary(target, profile, p, crate_name, id)?,
        });
    }
    let names: Vec<&str> = platforms.iter().map(|p| p.name).collect();
    files.push(ArchiveFile {
        path: "documentation/index.html".into(),
        contents: index_html(info, prose, &names).into_bytes(),
    });
    for l in licenses {
        files.push(ArchiveFile {
            path: l.path.clone(),
            contents: l.contents.clone(),
        });
    }
    let fmu = out.join(format!("{id}.fmu"));
    write_fmu(&fmu, &xml, &files)?;
    let fmu3 = out3.join(format!("{id}.fmu"));
    write_fmu(
        &fmu3,
        &fmi3::description::model_description(info),
        &fmi3_files(&files, info, prose),
    )?;
    Ok([fmu, fmu3])
}

/// Writes the FMUs of `plans` (`package-fmus --robot`): every file of every FMU is
/// gathered first, so a missing binary writes nothing.
#[allow(clippy::too_many_arguments)]
fn pack_robot(
    plans: &[PlannedFmu],
    target: &Path,
    profile: &str,
    out: &Path,
    out3: &Path,
    platforms: &[&Platform],
    licenses: &[ArchiveFile],
) -> std::io::Result<Vec<PathBuf>> {
    let mut archives = Vec::new();
    for plan in plans {
        let id = &*plan.info.identifier;
        let mut prose = prose(plan.prose)?.to_string();
        prose.push_str(&plan.chain_html);
        let mut files = Vec::new();
        for p in platforms {
            files.push(ArchiveFile {
                path: format!("binaries/{}/{id}.{}", p.name, p.extension),
                contents: binary(target, profile, p, &plan.crate_name, id)?,
            });
        }
        let names: Vec<&str> = platforms.iter().map(|p| p.name).collect();
        files.push(ArchiveFile {
            path: "documentation/index.html".into(),
            contents: index_html(&plan.info, &prose, &names).into_bytes(),
        });
        for f in licenses.iter().chain(&plan.resources) {
            files.push(ArchiveFile {
                path: f.path.clone(),
                contents: f.contents.clone(),
            });
        }
        archives.push((
            out3.join(format!("{id}.fmu")),
            fmi3::description::model_description(&plan.info),
            fmi3_files(&files, &plan.info, &prose),
        ));
        archives.push((
            out.join(format!("{id}.fmu")),
            model_description(&plan.info),
            files,
        ));
    }
    let mut written = Vec::new();
    for (fmu, xml, files) in archives {
        write_fmu(&fmu, &xml, &files)?;
        written.push(fmu);
    }
    Ok(written)
}

/// Writes the SSP of `spec` from the FMUs in `fmu_dir`, then checks the archive as
/// written; a bad archive is removed.
fn write_ssp(
    spec: Result<ssp::SystemSpec, String>,
    fmu_dir: &Path,
    ssp: &Path,
) -> Result<(), Vec<String>> {
    let spec = spec.map_err(|e| vec![e])?;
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
    let mut profile = "fmu-release".to_string();
    // An installed packer (binaries embedded) writes to the working directory; the one of
    // the source tree to its target/fmu (scripts/build-fmus).
    let installed = !embedded::EMBEDDED_BINARIES.is_empty();
    let mut out = if installed {
        PathBuf::from(".")
    } else {
        root.join("target").join("fmu")
    };
    let mut platform_names = if installed {
        let mut names: Vec<&str> = embedded::EMBEDDED_BINARIES.iter().map(|b| b.0).collect();
        names.dedup();
        names.join(",")
    } else {
        "linux64,win64".to_string()
    };
    let ssp_dir = if installed {
        PathBuf::from(".")
    } else {
        root.join("target").join("ssp")
    };
    let mut out3: Option<PathBuf> = None;
    let mut ssp_out: Option<PathBuf> = None;
    let mut robot_ssp = false;
    let mut stage_dir: Option<PathBuf> = None;
    let mut write_descriptions = false;
    let mut host = false;
    let mut robot: Option<RobotRequest> = None;
    fn robot_request(robot: &mut Option<RobotRequest>) -> &mut RobotRequest {
        robot.get_or_insert_with(RobotRequest::default)
    }
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--profile" => profile = args.next().expect("--profile needs a value"),
            "--out" => out = PathBuf::from(args.next().expect("--out needs a value")),
            "--fmi3-out" => {
                out3 = Some(PathBuf::from(
                    args.next().expect("--fmi3-out needs a value"),
                ))
            }
            "--platforms" => platform_names = args.next().expect("--platforms needs a value"),
            "--ssp-out" => {
                ssp_out = Some(PathBuf::from(args.next().expect("--ssp-out needs a value")))
            }
            "--ssp" => robot_ssp = true,
            "--check-ssp" => check_ssp(Path::new(&args.next().expect("--check-ssp needs a file"))),
            "--write-descriptions" => write_descriptions = true,
            "--host" => host = true,
            "--stage" => {
                stage_dir = Some(PathBuf::from(args.next().expect("--stage needs a folder")))
            }
            "--robot" => {
                robot_request(&mut robot).robot =
                    PathBuf::from(args.next().expect("--robot needs a URDF file"))
            }
            "--plant-robot" => {
                robot_request(&mut robot).plant_robot = Some(PathBuf::from(
                    args.next().expect("--plant-robot needs a URDF file"),
                ))
            }
            "--tip" => robot_request(&mut robot).tip = args.next().expect("--tip needs a link"),
            "--task" => {
                robot_request(&mut robot).task = args.next().expect("--task needs xy|xz|yz|xyz")
            }
            "--base" => {
                robot_request(&mut robot).sub_chain.base =
                    Some(args.next().expect("--base needs a link"))
            }
            "--joints" | "--lock" | "--tip-offset" => {
                let value = args.next().unwrap_or_else(|| panic!("{arg} needs a value"));
                let r = robot_request(&mut robot);
                let parsed = match arg.as_str() {
                    "--joints" => r.set_joints(&value),
                    "--lock" => r.add_locks(&value),
                    _ => r.set_tip_offset(&value),
                };
                if let Err(e) = parsed {
                    eprintln!("package-fmus: {e}");
                    std::process::exit(2);
                }
            }
            "--name" => robot_request(&mut robot).name = args.next().expect("--name needs a name"),
            "--phi-k-uncertainty" => {
                let value = args.next().expect("--phi-k-uncertainty needs a number");
                match value.parse::<f64>() {
                    Ok(u) if u.is_finite() && (0.0..1.0).contains(&u) => {
                        robot_request(&mut robot).phi_k_uncertainty = u
                    }
                    _ => {
                        eprintln!(
                            "package-fmus: --phi-k-uncertainty {value:?}: need a number in \
                             [0, 1) (the relative uncertainty of the joint offsets, e.g. 0.3)"
                        );
                        std::process::exit(2);
                    }
                }
            }
            "--interface-tables" => {
                use adaptive_jacobian_fmu::fmi2::description::interface_table;
                println!("{}", interface_table(Controller::interface()));
                println!("{}", interface_table(Plant::interface()));
                return;
            }
            other => {
                eprintln!("package-fmus: unknown argument {other:?}");
                std::process::exit(2);
            }
        }
    }
    let mut platforms = Vec::new();
    for name in platform_names.split(',') {
        match PLATFORMS.iter().find(|p| p.name == name) {
            Some(p) if host && p.name == "linux64" => platforms.push(&HOST_LINUX64),
            Some(p) => platforms.push(p),
            None => {
                eprintln!("package-fmus: unknown platform {name:?} (linux64, win64)");
                std::process::exit(2);
            }
        }
    }
    // --robot: read and check the descriptions before anything is written.
    let robot_plans = robot.map(|request| {
        if request.robot.as_os_str().is_empty() {
            eprintln!(
                "package-fmus: --plant-robot, --tip, --task, --name and --ssp go with --robot"
            );
            std::process::exit(2);
        }
        let (plans, notes) = robot_package::plan(&request).unwrap_or_else(|e| {
            let e = e.trim_end_matches("; no FMU written");
            eprintln!("package-fmus: {e}; no FMU written");
            std::process::exit(1);
        });
        for note in notes {
            println!("package-fmus: {note}");
        }
        plans
    });
    let target =
        std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    if let Some(dir) = stage_dir {
        match stage(&dir, &root, &target, &profile, &platforms) {
            Ok(()) => println!("staged {}", dir.display()),
            Err(e) => {
                eprintln!("package-fmus: --stage: {e}");
                std::process::exit(1);
            }
        }
        return;
    }
    let licenses = (|| -> std::io::Result<Vec<ArchiveFile>> {
        let mut files = Vec::new();
        for name in LICENSE_FILES {
            let contents = match *name {
                "THIRD-PARTY.txt" => match embedded::EMBEDDED_THIRD_PARTY {
                    Some(text) => text.as_bytes().to_vec(),
                    None => third_party(&root)?.into_bytes(),
                },
                "LICENSE-MIT" => include_bytes!("../../LICENSE-MIT").to_vec(),
                "LICENSE-APACHE" => include_bytes!("../../LICENSE-APACHE").to_vec(),
                other => std::fs::read(root.join(other))?,
            };
            files.push(ArchiveFile {
                path: format!("documentation/licenses/{name}"),
                contents,
            });
        }
        Ok(files)
    })();
    let licenses = licenses.unwrap_or_else(|e| {
        eprintln!("package-fmus: licences: {e}");
        std::process::exit(1);
    });
    // The FMI 3.0 archives: target/fmu3 beside target/fmu, or fmi3/ inside any other
    // --out folder (so that a packer writing elsewhere never touches target/).
    let out3 = out3.unwrap_or_else(|| {
        if out == root.join("target").join("fmu") {
            root.join("target").join("fmu3")
        } else {
            out.join("fmi3")
        }
    });
    if let Some(plans) = robot_plans {
        match pack_robot(
            &plans, &target, &profile, &out, &out3, &platforms, &licenses,
        ) {
            Ok(written) => written
                .iter()
                .for_each(|f| println!("wrote {}", f.display())),
            Err(e) => {
                eprintln!("package-fmus: {e}");
                std::process::exit(1);
            }
        }
        if robot_ssp {
            let [controller, plant] = &plans[..] else {
                unreachable!("a robot is a controller and a plant")
            };
            let spec = ssp::generated_tracking(&controller.info, &plant.info);
            let path = ssp_out.unwrap_or_else(|| {
                ssp_dir.join(spec.as_ref().map_or(String::new(), |s| s.file_name()))
            });
            finish_ssp(spec, &out, &path);
        }
        return;
    }
    if robot_ssp {
        eprintln!("package-fmus: --ssp goes with --robot (the paper's SSP is always written)");
        std::process::exit(2);
    }
    let [controller, plant, null] = CRATES else {
        unreachable!()
    };
    let results = [
        pack(
            Controller::interface(),
            &root,
            &target,
            &profile,
            &out,
            &out3,
            controller,
            &platforms,
            &licenses,
            write_descriptions,
        ),
        pack(
            Plant::interface(),
            &root,
            &target,
            &profile,
            &out,
            &out3,
            plant,
            &platforms,
            &licenses,
            write_descriptions,
        ),
        pack(
            NullController::interface(),
            &root,
            &target,
            &profile,
            &out,
            &out3,
            null,
            &platforms,
            &licenses,
            write_descriptions,
        ),
    ];
    let mut failed = false;
    for r in results {
        match r {
            Ok(paths) => paths
                .iter()
                .for_each(|path| println!("wrote {}", path.display())),
            Err(e) => {
                eprintln!("package-fmus: {e}");
                failed = true;
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
    let path = ssp_out.unwrap_or_else(|| ssp_dir.join(format!("{}.ssp", ssp::SYSTEM_NAME)));
    finish_ssp(ssp::planar_arm_tracking(), &out, &path);
}

/// Writes and checks the SSP, or exits with status 1 and the problems.
fn finish_ssp(spec: Result<ssp::SystemSpec, String>, fmu_dir: &Path, path: &Path) {
    match write_ssp(spec, fmu_dir, path) {
        Ok(()) => println!("wrote {}", path.display()),
        Err(errors) => {
            for e in errors {
                eprintln!("package-fmus: {e}");
            }
            std::process::exit(1);
        }
    }
}
