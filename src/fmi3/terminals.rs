//! `terminalsAndIcons/terminalsAndIcons.xml` of an FMI 3 archive (FMI 3.0.2 §2.4.9,
//! schema `fmi3TerminalsAndIcons.xsd`): one terminal per connector of the closed loop,
//! so that a tool can connect a controller and a plant terminal to terminal instead of
//! variable by variable.
//!
//! - `measurement`: θ, θ̇, x, ẋ (the plant's outputs, the controller's inputs);
//! - `command`: u (the controller's output, the plant's input).
//!
//! Both sides name their terminals and members alike (the member name is the variable's
//! name, the same on both sides: [`crate::ssp::MEASURED`], [`crate::ssp::ACTUATED`]),
//! with `matchingRule="plug"` ("an importer should connect terminals only if all member
//! variables are present and match", §2.4.9) and `variableKind="signal"` ("the values in
//! connected terminals are intended to be equal"). The members are taken from the
//! variable table, as the model description is (one source of truth): every input or
//! output whose name, without an element index, is one of the connector's variables.
//! (A vector whose elements differ in unit, e.g. a SCARA's θ in rad, rad and m, is one
//! table entry per element, `theta[1]` ..; each is then a member.) No icon.

use std::fmt::Write;

use crate::fmi2::description::escape;
use crate::fmi2::model::ModelInfo;
use crate::fmi2::variables::{Causality, VarSpec};
use crate::ssp::{ACTUATED, MEASURED};

/// Where the file is in the archive (FMI 3.0.2 §2.5.1).
pub const PATH: &str = "terminalsAndIcons/terminalsAndIcons.xml";

/// One terminal: its name, `terminalKind`, description and member variables.
pub struct Terminal<'a> {
    pub name: &'static str,
    pub kind: &'static str,
    pub description: &'static str,
    pub members: Vec<&'a VarSpec>,
}

/// The connectors: name, `terminalKind` (vendor-specific kinds start with `_vendorName`,
/// §2.4.9), the variables it groups, and what it carries.
const CONNECTORS: [(&str, &str, &[&str], &str); 2] = [
    (
        "measurement",
        "_adaptive-jacobian-fmu_measurement",
        &MEASURED,
        "The measured state of the arm: joint angles theta, joint rates theta_dot, end-effector \
         position x and velocity x_dot (outputs of the plant, inputs of the controller)",
    ),
    (
        "command",
        "_adaptive-jacobian-fmu_command",
        &ACTUATED,
        "The motor currents u (output of the controller, input of the plant)",
    ),
];

/// The name of a table entry without its element index (`theta[1]` -> `theta`).
fn base_name(spec: &VarSpec) -> &str {
    spec.name.split('[').next().unwrap_or(&spec.name)
}

/// The terminals of a model: each connector with the inputs and outputs of the table it
/// groups, in the connector's order of variables, then table order; a connector none of
/// whose variables the model has is left out.
pub fn terminals(info: &ModelInfo) -> Vec<Terminal<'_>> {
    CONNECTORS
        .iter()
        .map(|&(name, kind, variables, description)| Terminal {
            name,
            kind,
            description,
            members: variables
                .iter()
                .flat_map(|&v| {
                    info.variables.iter().filter(move |spec| {
                        matches!(spec.causality, Causality::Input | Causality::Output)
                            && base_name(spec) == v
                    })
                })
                .collect(),
        })
        .filter(|t| !t.members.is_empty())
        .collect()
}

/// The complete `terminalsAndIcons.xml`; its `fmiVersion` is the model description's
/// (§2.4.9: "must match").
pub fn terminals_and_icons(info: &ModelInfo) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(x, r#"<fmiTerminalsAndIcons fmiVersion="3.0">"#);
    let _ = writeln!(x, "  <Terminals>");
    for t in terminals(info) {
        let _ = writeln!(
            x,
            r#"    <Terminal name="{}" matchingRule="plug" terminalKind="{}" description="{}">"#,
            t.name,
            t.kind,
            escape(t.description)
        );
        for m in t.members {
            let name = escape(&m.name);
            let _ = writeln!(
                x,
                r#"      <TerminalMemberVariable variableName="{name}" memberName="{name}" variableKind="signal"/>"#
            );
        }
        let _ = writeln!(x, "    </Terminal>");
    }
    let _ = writeln!(x, "  </Terminals>");
    let _ = writeln!(x, "</fmiTerminalsAndIcons>");
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::controller::Controller;
    use crate::models::plant::Plant;

    fn summary(info: &ModelInfo) -> Vec<(&'static str, Vec<(String, Causality)>)> {
        terminals(info)
            .into_iter()
            .map(|t| {
                let members = t
                    .members
                    .iter()
                    .map(|m| (m.name.to_string(), m.causality))
                    .collect();
                (t.name, members)
            })
            .collect()
    }

    #[test]
    fn the_paper_pair_has_matching_terminals_of_opposite_causality() {
        use Causality::{Input as I, Output as O};
        let names = ["theta", "theta_dot", "x", "x_dot"];
        let side = |measured, commanded| {
            vec![
                (
                    "measurement",
                    names.iter().map(|n| (n.to_string(), measured)).collect(),
                ),
                ("command", vec![("u".to_string(), commanded)]),
            ]
        };
        assert_eq!(summary(Controller::interface()), side(I, O));
        assert_eq!(summary(Plant::interface()), side(O, I));
        let xml = terminals_and_icons(Plant::interface());
        assert!(xml.contains(
            r#"<TerminalMemberVariable variableName="theta_dot" memberName="theta_dot" variableKind="signal"/>"#
        ));
        assert_eq!(xml.matches("<Terminal ").count(), 2);
        assert_eq!(xml.matches("</Terminal>").count(), 2);
    }
}
