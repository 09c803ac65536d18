//! What a model generated from a robot description finds in its FMU's `resources/`
//! folder: `robot.json` (which model, which link is the tip, which task coordinates) and
//! the URDF it was built from, `robot.urdf`. The packer writes both ([`RobotResources::files`]);
//! `fmi2Instantiate` reads them back ([`RobotResources::read`]) and rebuilds the chain, so
//! the FMU carries its robot as readable text.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::chain::urdf::{self, ChainOptions, SubChain};
use crate::chain::{Chain, Task};
use crate::fmi2::package::ArchiveFile;

/// `format` of `robot.json`.
pub const ROBOT_FORMAT: &str = "adaptive-jacobian-fmu/robot";
/// Bumped when `robot.json` changes incompatibly; other versions are refused. Version 2
/// added the sub-chain (`base`, `joints`, `lock`, `tip_offset`); a version-1 file (without
/// them: the whole path from the root) is still read.
pub const ROBOT_FORMAT_VERSION: u32 = 2;
/// The file names inside `resources/`.
pub const ROBOT_JSON: &str = "robot.json";
pub const ROBOT_URDF: &str = "robot.urdf";

/// The robot description of one generated FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotResources {
    /// The FMU's modelIdentifier (e.g. `Puma3Controller`).
    pub identifier: String,
    /// The URDF link whose origin is the task point.
    pub tip: String,
    /// The task coordinates.
    pub task: Task,
    /// The URDF text.
    pub urdf: String,
    /// The part of the URDF that is the chain, every locked joint's value written out (the
    /// packer's resolved choice, so that the FMU rebuilds exactly the chain it checked).
    pub sub_chain: SubChain,
    /// The relative uncertainty of the joint offsets the controller is built for
    /// (`package-fmus --phi-k-uncertainty`, default
    /// [`crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY`]): the default box of the ϕ̂k
    /// projection and the arms the default circle is checked on.
    pub phi_k_uncertainty: f64,
}

#[derive(Serialize, Deserialize)]
struct RobotJson {
    format: String,
    version: u32,
    identifier: String,
    urdf: String,
    tip: String,
    task: String,
    #[serde(flatten)]
    sub_chain: SubChain,
    /// Absent in files written before issue 22: the default.
    #[serde(default = "default_uncertainty")]
    phi_k_uncertainty: f64,
}

fn default_uncertainty() -> f64 {
    crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY
}

impl RobotResources {
    /// Reads `robot.json` and the URDF it names from the folder `resources`.
    pub fn read(resources: &Path) -> Result<Self, String> {
        let json_path = resources.join(ROBOT_JSON);
        let text = std::fs::read_to_string(&json_path)
            .map_err(|e| format!("cannot read {}: {e}", json_path.display()))?;
        let json: RobotJson = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a robot description: {e}", json_path.display()))?;
        if json.format != ROBOT_FORMAT || !(1..=ROBOT_FORMAT_VERSION).contains(&json.version) {
            return Err(format!(
                "{}: format {:?} version {}, expected {ROBOT_FORMAT:?} version 1 to \
                 {ROBOT_FORMAT_VERSION}",
                json_path.display(),
                json.format,
                json.version
            ));
        }
        if json.urdf.contains(['/', '\\']) || json.urdf.starts_with('.') {
            return Err(format!(
                "{}: urdf {:?} must be a file name inside resources/",
                json_path.display(),
                json.urdf
            ));
        }
        let urdf_path = resources.join(&json.urdf);
        let urdf = std::fs::read_to_string(&urdf_path)
            .map_err(|e| format!("cannot read {}: {e}", urdf_path.display()))?;
        let task = json
            .task
            .parse::<Task>()
            .map_err(|e| format!("{}: {e}", json_path.display()))?;
        let u = json.phi_k_uncertainty;
        if !(u.is_finite() && (0.0..1.0).contains(&u)) {
            return Err(format!(
                "{}: phi_k_uncertainty = {u} must be finite, >= 0 and < 1",
                json_path.display()
            ));
        }
        Ok(RobotResources {
            identifier: json.identifier,
            tip: json.tip,
            task,
            urdf,
            sub_chain: json.sub_chain,
            phi_k_uncertainty: u,
        })
    }

    /// The files to put under the FMU's `resources/`.
    pub fn files(&self) -> Vec<ArchiveFile> {
        let json = RobotJson {
            format: ROBOT_FORMAT.into(),
            version: ROBOT_FORMAT_VERSION,
            identifier: self.identifier.clone(),
            urdf: ROBOT_URDF.into(),
            tip: self.tip.clone(),
            task: self.task.to_string(),
            sub_chain: self.sub_chain.clone(),
            phi_k_uncertainty: self.phi_k_uncertainty,
        };
        let mut text = serde_json::to_string_pretty(&json).expect("plain data");
        text.push('\n');
        vec![
            ArchiveFile {
                path: format!("resources/{ROBOT_JSON}"),
                contents: text.into_bytes(),
            },
            ArchiveFile {
                path: format!("resources/{ROBOT_URDF}"),
                contents: self.urdf.clone().into_bytes(),
            },
        ]
    }

    /// How the chain is read from the URDF.
    pub fn options(&self) -> ChainOptions {
        ChainOptions {
            tip: self.tip.clone(),
            task: Some(self.task),
            sub: self.sub_chain.clone(),
        }
    }

    /// The chain of N moving joints the URDF describes (errors name the element).
    pub fn chain<const N: usize>(&self) -> Result<Chain<N>, String> {
        urdf::chain_from_str_with::<N>(&self.urdf, &self.options()).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> RobotResources {
        RobotResources {
            identifier: "Planar2RController".into(),
            tip: "tool".into(),
            task: Task::Xy,
            urdf: std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/robots/planar_2r_paper.urdf"
            ))
            .unwrap(),
            sub_chain: SubChain::default(),
            phi_k_uncertainty: 0.3,
        }
    }

    #[test]
    fn files_read_back_to_the_same_description() {
        let robot = paper();
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("resources")).unwrap();
        for f in robot.files() {
            std::fs::write(dir.path().join(&f.path), &f.contents).unwrap();
        }
        let back = RobotResources::read(&dir.path().join("resources")).unwrap();
        assert_eq!(back, robot);
        let chain = back.chain::<2>().unwrap();
        assert_eq!(chain.kinematic_parameters.len(), 3);
        assert!(back.chain::<3>().unwrap_err().contains('3'));
    }

    #[test]
    fn missing_or_foreign_files_are_refused_with_the_reason() {
        let dir = tempfile::tempdir().unwrap();
        let e = RobotResources::read(dir.path()).unwrap_err();
        assert!(e.contains("robot.json"), "{e}");
        std::fs::write(dir.path().join(ROBOT_JSON), "{\"format\": \"x\"}").unwrap();
        let e = RobotResources::read(dir.path()).unwrap_err();
        assert!(e.contains("not a robot description"), "{e}");
        let mut files = paper().files();
        let json = String::from_utf8(files.remove(0).contents).unwrap();
        let escape = json.replace("\"robot.urdf\"", "\"../robot.urdf\"");
        std::fs::write(dir.path().join(ROBOT_JSON), escape).unwrap();
        let e = RobotResources::read(dir.path()).unwrap_err();
        assert!(e.contains("inside resources"), "{e}");
        std::fs::write(dir.path().join(ROBOT_JSON), json).unwrap();
        let e = RobotResources::read(dir.path()).unwrap_err();
        assert!(e.contains("robot.urdf"), "{e}");
    }
}
