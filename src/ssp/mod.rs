//! The closed loop as one SSP 1.0 system (System Structure and Parameterization, Modelica
//! Association): `PlanarArmTracking.ssp` holds `SystemStructure.ssd` (the controller and
//! plant FMUs as components, a connector per coupled variable with its unit, the 10
//! connections, the default experiment and the communication step), the two FMUs under
//! `resources/`, and the paper's cases as parameter sets `resources/case1.ssv` (bound in
//! the SSD) and `resources/case2.ssv` (selectable).
//!
//! - [`cases`]: the canonical cases of control-law.md as parameter sets, declared once;
//! - [`write`]: the SSD and SSV text and the archive, generated from the variable tables
//!   (a connector, unit or parameter that is not in a model's table is an error);
//! - [`check`]: reads an `.ssp` (ours or edited by hand) and checks its SSD and SSVs
//!   against the `modelDescription.xml` of the FMUs inside it.
//!
//! Nothing here knows the FMI call sequence; the engines (libcosim, fmpy) run the archive.

pub mod cases;
pub mod check;
pub mod write;

use crate::fmi2::variables::{Causality, Kind, VarSpec};
use crate::models::{controller::Controller, plant::Plant};

/// Name of the system (the archive is `<SYSTEM_NAME>.ssp`).
pub const SYSTEM_NAME: &str = "PlanarArmTracking";
/// The SSD at the archive's root: the name SSP 1.0 gives the archive's default system
/// structure, and the one libcosim and fmpy open.
pub const SSD_FILE: &str = "SystemStructure.ssd";
/// Communication step of the closed loop: control-law.md, "Discretisation" (h = 0.1 ms).
pub const COMMUNICATION_STEP: f64 = 1e-4;
/// The paper's horizon, 0 to 20 s.
pub const START_TIME: f64 = 0.0;
pub const STOP_TIME: f64 = 20.0;

/// A parameter value in a parameter set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
}

/// A named parameter set (`resources/<name>.ssv`): scalar FMU variable names and values.
/// One set parameterizes both components: the names of the two FMUs' parameters are
/// disjoint (checked), and SSP 1.0 ignores names a component does not have.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSet {
    pub name: String,
    pub description: String,
    pub parameters: Vec<(String, Value)>,
}

impl ParameterSet {
    /// Where the set lives in the archive.
    pub fn resource(&self) -> String {
        format!("resources/{}.ssv", self.name)
    }
}

/// A component of the system: an FMU built from a model's variable table.
#[derive(Clone, Copy, Debug)]
pub struct ComponentSpec {
    /// Instance name in the SSD.
    pub name: &'static str,
    pub model_identifier: &'static str,
    pub variables: &'static [VarSpec],
}

impl ComponentSpec {
    pub fn new(
        name: &'static str,
        model_identifier: &'static str,
        variables: &'static [VarSpec],
    ) -> Self {
        ComponentSpec {
            name,
            model_identifier,
            variables,
        }
    }

    /// The FMU inside the archive.
    pub fn source(&self) -> String {
        format!("resources/{}.fmu", self.model_identifier)
    }

    /// The table entry and element index of the scalar variable `scalar_name`
    /// (`"theta[2]"`, `"alpha"`), if the table has it.
    pub fn scalar(&self, scalar_name: &str) -> Option<(&'static VarSpec, usize)> {
        self.variables.iter().find_map(|v| {
            (0..v.len)
                .find(|&i| v.element_name(i) == scalar_name)
                .map(|i| (v, i))
        })
    }

    /// The scalar names of the table entry `name` (`"theta"` -> `theta[1]`, `theta[2]`).
    pub fn scalar_names(&self, name: &str) -> Result<Vec<String>, String> {
        let v = self
            .variables
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| {
                format!(
                    "{} ({}) has no variable {name:?}",
                    self.name, self.model_identifier
                )
            })?;
        Ok((0..v.len).map(|i| v.element_name(i)).collect())
    }
}

/// A connection from an output of one component to an input of another (scalar names).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConnectionSpec {
    pub start_element: &'static str,
    pub start_connector: String,
    pub end_element: &'static str,
    pub end_connector: String,
}

/// Everything the SSD and the SSVs are written from.
#[derive(Clone, Debug)]
pub struct SystemSpec {
    pub name: &'static str,
    pub description: &'static str,
    pub components: Vec<ComponentSpec>,
    pub connections: Vec<ConnectionSpec>,
    /// The first set is bound in the SSD (the default); the others are selectable.
    pub parameter_sets: Vec<ParameterSet>,
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

impl SystemSpec {
    pub fn component(&self, name: &str) -> Option<&ComponentSpec> {
        self.components.iter().find(|c| c.name == name)
    }
}

/// What the plant measures and the controller reads (same names on both sides):
/// θ, θ̇, x, ẋ from the plant to the controller; u back (control-law.md, "Discretisation").
pub const MEASURED: [&str; 4] = ["theta", "theta_dot", "x", "x_dot"];
pub const ACTUATED: [&str; 1] = ["u"];

/// The closed loop of the paper: controller and plant, 10 connections, both cases.
pub fn planar_arm_tracking() -> Result<SystemSpec, String> {
    let controller = ComponentSpec::new(
        "controller",
        Controller::MODEL_IDENTIFIER,
        Controller::VARIABLES,
    );
    let plant = ComponentSpec::new("plant", Plant::MODEL_IDENTIFIER, Plant::VARIABLES);
    let mut connections = Vec::new();
    let mut connect = |from: &ComponentSpec, to: &ComponentSpec, name: &str| {
        let out = from.scalar_names(name)?;
        let inp = to.scalar_names(name)?;
        if out.len() != inp.len() {
            return Err(format!(
                "{}.{name} has {} elements, {}.{name} {}",
                from.name,
                out.len(),
                to.name,
                inp.len()
            ));
        }
        for (a, b) in out.into_iter().zip(inp) {
            connections.push(ConnectionSpec {
                start_element: from.name,
                start_connector: a,
                end_element: to.name,
                end_connector: b,
            });
        }
        Ok(())
    };
    for name in MEASURED {
        connect(&plant, &controller, name)?;
    }
    for name in ACTUATED {
        connect(&controller, &plant, name)?;
    }
    Ok(SystemSpec {
        name: SYSTEM_NAME,
        description: "Adaptive inverse-Jacobian tracking control of the 2-DOF planar arm \
            (Zhou et al., Complexity 2020, 5070354): controller and plant FMUs in a closed loop",
        components: vec![controller, plant],
        connections,
        parameter_sets: cases::CASES.iter().map(cases::parameter_set).collect(),
        start_time: START_TIME,
        stop_time: STOP_TIME,
        step_size: COMMUNICATION_STEP,
    })
}

/// The unit of a Real table entry, `None` for other kinds.
pub(crate) fn unit_of(v: &VarSpec) -> Option<&'static str> {
    match v.kind {
        Kind::Real { unit } => Some(unit),
        _ => None,
    }
}

/// SSD connector kind of a causality.
pub(crate) fn connector_kind(c: Causality) -> &'static str {
    match c {
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Parameter => "parameter",
        // not coupled in this system; observable like an output
        Causality::Local => "output",
    }
}
