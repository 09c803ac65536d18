//! A controller and a plant FMU in a closed loop as one SSP 1.0 system (System Structure
//! and Parameterization, Modelica Association): `<Name>Tracking.ssp` holds
//! `SystemStructure.ssd` (the two FMUs as components, a connector per coupled variable with
//! its unit, a connection from every output of one to the input of the same name of the
//! other, the default experiment and the communication step), the two FMUs under
//! `resources/`, and one parameter set per component per case,
//! `resources/<case>_<component>.ssv` (the first case bound in the SSD, the others
//! selectable). The paper's pair is `PlanarArmTracking.ssp` with the paper's two cases
//! ([`planar_arm_tracking`]); a pair generated from a robot description is
//! `<Name>Tracking.ssp` with one case `default`, every parameter at its start value
//! ([`generated_tracking`]).
//!
//! The communication step is declared for each engine the way it reads it: libcosim's
//! `osp:FixedStepAlgorithm` in the default experiment, OMSimulator's `org.openmodelica`
//! `oms:SimulationInformation` (a fixed-step master `oms_ma` on the system, named by every
//! component). fmpy's `simulate_ssp` reads neither (its step defaults to 1/100 of its stop
//! time): `python/ajfmu/ssp.py` reads them for it.
//!
//! - [`cases`]: the canonical cases of control-law.md as parameter sets, declared once;
//! - [`write`]: the SSD and SSV text and the archive, generated from the variable tables
//!   (a connector, unit or parameter that is not in a model's table is an error);
//! - [`check`]: reads an `.ssp` (ours or edited by hand) and checks its SSD and SSVs
//!   against the `modelDescription.xml` of the FMUs inside it.
//!
//! Nothing here knows the FMI call sequence; the engines (libcosim, fmpy, OMSimulator) run
//! the archive.

pub mod cases;
pub mod check;
pub mod write;

use crate::fmi2::model::{DefaultExperiment, ModelInfo};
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

/// A named case: the parameter values of each component, written as one `.ssv` per
/// component ([`ParameterSet::resource`]), each name a parameter of its component
/// (checked). One set per component, not one shared by both, because OMSimulator applies
/// every name of a bound set to the component and logs an error for each name it lacks
/// (SSP 1.0 §5.2.3 says to ignore them; libcosim and ecos warn), and because the two FMUs
/// may share names (the generated controller and plant both have `gravity`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSet {
    pub name: String,
    pub description: String,
    /// (component instance name, scalar variable name, value).
    pub parameters: Vec<(&'static str, String, Value)>,
}

impl ParameterSet {
    /// Where the set's part for `component` lives in the archive.
    pub fn resource(&self, component: &str) -> String {
        format!("resources/{}_{component}.ssv", self.name)
    }
}

/// A component of the system: an FMU built from a model's variable table.
#[derive(Clone, Debug)]
pub struct ComponentSpec {
    /// Instance name in the SSD.
    pub name: &'static str,
    pub model_identifier: String,
    pub variables: Vec<VarSpec>,
}

impl ComponentSpec {
    /// The component `name` of the FMU whose interface is `info`.
    pub fn new(name: &'static str, info: &ModelInfo) -> Self {
        ComponentSpec {
            name,
            model_identifier: info.identifier.to_string(),
            variables: info.variables.to_vec(),
        }
    }

    /// The FMU inside the archive.
    pub fn source(&self) -> String {
        format!("resources/{}.fmu", self.model_identifier)
    }

    /// The table entry and element index of the scalar variable `scalar_name`
    /// (`"theta[2]"`, `"alpha"`), if the table has it.
    pub fn scalar(&self, scalar_name: &str) -> Option<(&VarSpec, usize)> {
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

    /// The scalar names of the variables of causality `c`, in table order.
    fn scalars_of(&self, c: Causality) -> Vec<String> {
        self.variables
            .iter()
            .filter(|v| v.causality == c)
            .flat_map(|v| (0..v.len).map(|i| v.element_name(i)))
            .collect()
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
    pub name: String,
    pub description: String,
    pub components: Vec<ComponentSpec>,
    pub connections: Vec<ConnectionSpec>,
    /// The cases; the first is bound in the SSD (the default), the others are selectable.
    pub parameter_sets: Vec<ParameterSet>,
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

impl SystemSpec {
    pub fn component(&self, name: &str) -> Option<&ComponentSpec> {
        self.components.iter().find(|c| c.name == name)
    }

    /// The archive's file name, `<name>.ssp`.
    pub fn file_name(&self) -> String {
        format!("{}.ssp", self.name)
    }
}

/// What the plant measures and the controller reads (same names on both sides):
/// θ, θ̇, x, ẋ from the plant to the controller; u back (control-law.md, "Discretisation").
pub const MEASURED: [&str; 4] = ["theta", "theta_dot", "x", "x_dot"];
pub const ACTUATED: [&str; 1] = ["u"];

/// The components' instance names in the SSD.
pub const CONTROLLER: &str = "controller";
pub const PLANT: &str = "plant";

/// Every output of `from` that is an input of `to` by the same scalar name, in `from`'s
/// table order.
fn connect_by_name(from: &ComponentSpec, to: &ComponentSpec) -> Vec<ConnectionSpec> {
    let inputs = to.scalars_of(Causality::Input);
    from.scalars_of(Causality::Output)
        .into_iter()
        .filter(|name| inputs.contains(name))
        .map(|name| ConnectionSpec {
            start_element: from.name,
            start_connector: name.clone(),
            end_element: to.name,
            end_connector: name,
        })
        .collect()
}

/// The closed loop of a controller and a plant: the plant's outputs into the controller's
/// inputs of the same names, the controller's outputs into the plant's inputs of the same
/// names. Refused when the controller gets no measurement or the plant no current.
pub fn tracking_system(
    name: String,
    description: String,
    controller: &ModelInfo,
    plant: &ModelInfo,
    parameter_sets: Vec<ParameterSet>,
    experiment: DefaultExperiment,
) -> Result<SystemSpec, String> {
    let controller = ComponentSpec::new(CONTROLLER, controller);
    let plant = ComponentSpec::new(PLANT, plant);
    let mut connections = connect_by_name(&plant, &controller);
    if connections.is_empty() {
        return Err(format!(
            "no output of {} is an input of {} by name: nothing to connect",
            plant.model_identifier, controller.model_identifier
        ));
    }
    let back = connect_by_name(&controller, &plant);
    if back.is_empty() {
        return Err(format!(
            "no output of {} is an input of {} by name: nothing to connect",
            controller.model_identifier, plant.model_identifier
        ));
    }
    connections.extend(back);
    Ok(SystemSpec {
        name,
        description,
        components: vec![controller, plant],
        connections,
        parameter_sets,
        start_time: experiment.start_time,
        stop_time: experiment.stop_time,
        step_size: experiment.step_size,
    })
}

/// The closed loop of the paper: controller and plant, 10 connections, both cases.
pub fn planar_arm_tracking() -> Result<SystemSpec, String> {
    tracking_system(
        SYSTEM_NAME.into(),
        "Adaptive inverse-Jacobian tracking control of the 2-DOF planar arm \
         (Zhou et al., Complexity 2020, 5070354): controller and plant FMUs in a closed loop"
            .into(),
        Controller::interface(),
        Plant::interface(),
        cases::CASES.iter().map(cases::parameter_set).collect(),
        DefaultExperiment {
            start_time: START_TIME,
            stop_time: STOP_TIME,
            step_size: COMMUNICATION_STEP,
        },
    )
}

/// The closed loop of a controller and a plant generated from a robot description
/// (`package-fmus --robot ... --ssp`): `<Name>Tracking` for `<Name>Controller`, the
/// controller's default experiment, and one case `default` that sets every parameter of
/// both FMUs to its start value (a template to edit; a run does not depend on the FMUs'
/// start values).
pub fn generated_tracking(controller: &ModelInfo, plant: &ModelInfo) -> Result<SystemSpec, String> {
    let id = &*controller.identifier;
    let name = id.strip_suffix("Controller").unwrap_or(id);
    let mut parameters = Vec::new();
    for (component, info) in [(CONTROLLER, controller), (PLANT, plant)] {
        for v in info
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
        {
            for i in 0..v.len {
                let value = match v.kind {
                    Kind::Real { .. } => v.real_start(i).map(Value::Real),
                    Kind::Enumeration { .. } => v.integer_start(i).map(Value::Integer),
                    Kind::Boolean => None,
                };
                if let Some(value) = value {
                    parameters.push((component, v.element_name(i), value));
                }
            }
        }
    }
    tracking_system(
        format!("{name}Tracking"),
        format!(
            "{} and {} (generated by package-fmus --robot) in a closed loop",
            controller.identifier, plant.identifier
        ),
        controller,
        plant,
        vec![ParameterSet {
            name: "default".into(),
            description: format!(
                "Every parameter of {} and {} at its start value",
                controller.identifier, plant.identifier
            ),
            parameters,
        }],
        controller.default_experiment,
    )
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
