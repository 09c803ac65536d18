//! Checks an SSP archive's `SystemStructure.ssd` and `resources/*.ssv` against the
//! `modelDescription.xml` of the FMUs inside it, independently of how the files were
//! written (the packer runs it on the archive it just wrote; `package-fmus --check-ssp`
//! runs it on any archive). Engines are lenient here: libcosim only logs a warning for a
//! parameter it cannot find, and SSP 1.0 itself says such names are ignored, so a typo in
//! a parameter set would silently run the FMU's default. This check refuses:
//!
//! - a component whose FMU is missing, or a binding whose parameter set is missing;
//! - a connector that is not a variable of the component's FMU, or whose kind, type or
//!   unit differs from the variable's causality, type or unit;
//! - a connection naming an unknown element or connector, not from an output to an input,
//!   feeding an input twice, or joining different types or units;
//! - a parameter in a parameter set bound to a component that is not a parameter of that
//!   component (OMSimulator logs an error for each such name), a parameter set bound to no
//!   component whose names are not all variables of one component, or a parameter whose
//!   causality, type or unit differs from the FMU's;
//! - a unit used by a connector or parameter that its file does not declare.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;
use std::path::Path;

use roxmltree::{Document, Node};

use super::write::{NS_SSC, NS_SSD, NS_SSV};
use super::SSD_FILE;

/// One scalar variable of a model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub causality: String,
    /// "Real", "Integer", "Boolean", "String" or "Enumeration".
    pub type_name: String,
    pub unit: Option<String>,
}

/// The variables of one `modelDescription.xml`, by name.
pub fn model_variables(xml: &str) -> Result<BTreeMap<String, Variable>, String> {
    let doc = Document::parse(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
    let mut out = BTreeMap::new();
    for sv in doc
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
    {
        let name = sv
            .attribute("name")
            .ok_or("modelDescription.xml: a ScalarVariable without a name")?;
        let typed = sv
            .children()
            .find(|n| n.is_element())
            .ok_or_else(|| format!("modelDescription.xml: {name} has no type element"))?;
        out.insert(
            name.to_string(),
            Variable {
                causality: sv.attribute("causality").unwrap_or("local").to_string(),
                type_name: typed.tag_name().name().to_string(),
                unit: typed.attribute("unit").map(str::to_string),
            },
        );
    }
    Ok(out)
}

fn ssd_children<'a, 'i>(node: Node<'a, 'i>, name: &'a str) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children()
        .filter(move |n| n.has_tag_name((NS_SSD, name)))
}

fn ssd_child<'a, 'i>(node: Node<'a, 'i>, name: &'a str) -> Option<Node<'a, 'i>> {
    ssd_children(node, name).next()
}

/// The units declared in a `<ssd:Units>` / `<ssv:Units>` element.
fn declared_units(parent: Node, ns: &str) -> BTreeSet<String> {
    parent
        .children()
        .filter(|n| n.has_tag_name((ns, "Units")))
        .flat_map(|u| u.children().filter(|n| n.has_tag_name((NS_SSC, "Unit"))))
        .filter_map(|u| u.attribute("name").map(str::to_string))
        .collect()
}

/// The type element of a connector (`ssc:Real`, ...) or parameter (`ssv:Real`, ...).
fn typed_child<'a, 'i>(node: Node<'a, 'i>, ns: &str) -> Option<Node<'a, 'i>> {
    node.children()
        .find(|n| n.is_element() && n.tag_name().namespace() == Some(ns))
}

/// FMI type names a connector/parameter type may stand for.
fn type_matches(ssp_type: &str, fmi_type: &str) -> bool {
    ssp_type == fmi_type || (ssp_type == "Integer" && fmi_type == "Enumeration")
}

struct Connector {
    kind: String,
    type_name: String,
    unit: Option<String>,
}

/// Checks the SSD text and the parameter sets (`path in the archive -> text`) against the
/// model descriptions of the FMUs (`source in the SSD -> modelDescription.xml`). Returns
/// every problem found, each naming the file and the element.
pub fn check(
    ssd_text: &str,
    parameter_sets: &BTreeMap<String, String>,
    model_descriptions: &BTreeMap<String, String>,
) -> Vec<String> {
    let mut errors = Vec::new();
    let doc = match Document::parse(ssd_text) {
        Ok(d) => d,
        Err(e) => return vec![format!("{SSD_FILE}: {e}")],
    };
    let root = doc.root_element();
    if !root.has_tag_name((NS_SSD, "SystemStructureDescription")) {
        return vec![format!(
            "{SSD_FILE}: the root element is not ssd:SystemStructureDescription"
        )];
    }
    let ssd_units = declared_units(root, NS_SSD);
    let Some(system) = ssd_child(root, "System") else {
        return vec![format!("{SSD_FILE}: no ssd:System")];
    };

    // component name -> (FMU variables, connectors)
    let mut components: Components = BTreeMap::new();
    // parameter set -> the components that bind it
    let mut bound_by: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let elements = ssd_child(system, "Elements");
    for comp in elements.iter().flat_map(|e| ssd_children(*e, "Component")) {
        let name = comp.attribute("name").unwrap_or("").to_string();
        let source = comp.attribute("source").unwrap_or("");
        let variables = match model_descriptions.get(source) {
            Some(xml) => match model_variables(xml) {
                Ok(v) => v,
                Err(e) => {
                    errors.push(format!("{SSD_FILE}: component {name}: {source}: {e}"));
                    continue;
                }
            },
            None => {
                errors.push(format!(
                    "{SSD_FILE}: component {name}: its FMU {source:?} is not in the archive"
                ));
                continue;
            }
        };
        let mut connectors = BTreeMap::new();
        for c in ssd_child(comp, "Connectors")
            .iter()
            .flat_map(|c| ssd_children(*c, "Connector"))
        {
            let cname = c.attribute("name").unwrap_or("");
            let kind = c.attribute("kind").unwrap_or("").to_string();
            let typed = typed_child(c, NS_SSC);
            let type_name = typed.map_or(String::new(), |t| t.tag_name().name().to_string());
            let unit = typed.and_then(|t| t.attribute("unit")).map(str::to_string);
            let what = format!("{SSD_FILE}: connector {name}.{cname}");
            match variables.get(cname) {
                None => errors.push(format!("{what}: {source} has no variable {cname:?}")),
                Some(v) => {
                    if v.causality != kind {
                        errors.push(format!(
                            "{what}: kind {kind:?}, but the FMU's variable has causality {:?}",
                            v.causality
                        ));
                    }
                    if !type_name.is_empty() && !type_matches(&type_name, &v.type_name) {
                        errors.push(format!(
                            "{what}: type {type_name}, but the FMU's variable is a {}",
                            v.type_name
                        ));
                    }
                    if unit.is_some() && unit != v.unit {
                        errors.push(format!(
                            "{what}: unit {}, but the FMU's variable has unit {}",
                            unit.as_deref().unwrap_or("-"),
                            v.unit.as_deref().unwrap_or("(none)")
                        ));
                    }
                }
            }
            if let Some(u) = &unit {
                if !ssd_units.contains(u) {
                    errors.push(format!("{what}: unit {u:?} is not declared in ssd:Units"));
                }
            }
            connectors.insert(
                cname.to_string(),
                Connector {
                    kind,
                    type_name,
                    unit,
                },
            );
        }
        for binding in ssd_child(comp, "ParameterBindings")
            .iter()
            .flat_map(|b| ssd_children(*b, "ParameterBinding"))
        {
            if let Some(src) = binding.attribute("source") {
                bound_by
                    .entry(src.to_string())
                    .or_default()
                    .push(name.clone());
                if !parameter_sets.contains_key(src) {
                    errors.push(format!(
                        "{SSD_FILE}: component {name}: the bound parameter set {src:?} is not in the archive"
                    ));
                }
            }
        }
        components.insert(name, (variables, connectors));
    }

    let mut fed = BTreeSet::new();
    for conn in ssd_child(system, "Connections")
        .iter()
        .flat_map(|c| ssd_children(*c, "Connection"))
    {
        let end = |e: &str, c: &str| {
            (
                conn.attribute(e).unwrap_or("").to_string(),
                conn.attribute(c).unwrap_or("").to_string(),
            )
        };
        let (se, sc) = end("startElement", "startConnector");
        let (ee, ec) = end("endElement", "endConnector");
        let what = format!("{SSD_FILE}: connection {se}.{sc} -> {ee}.{ec}");
        let lookup = |element: &str, connector: &str| -> Result<&Connector, String> {
            let (_, connectors) = components
                .get(element)
                .ok_or_else(|| format!("{what}: unknown element {element:?}"))?;
            connectors
                .get(connector)
                .ok_or_else(|| format!("{what}: unknown connector {connector:?} of {element}"))
        };
        let (start, stop) = match (lookup(&se, &sc), lookup(&ee, &ec)) {
            (Ok(a), Ok(b)) => (a, b),
            (a, b) => {
                errors.extend(a.err());
                errors.extend(b.err());
                continue;
            }
        };
        if start.kind != "output" || stop.kind != "input" {
            errors.push(format!(
                "{what}: must go from an output to an input, not from {} to {}",
                start.kind, stop.kind
            ));
        }
        if start.type_name != stop.type_name {
            errors.push(format!(
                "{what}: type mismatch, {} -> {}",
                start.type_name, stop.type_name
            ));
        }
        if start.unit != stop.unit {
            errors.push(format!(
                "{what}: unit mismatch, {} -> {}",
                start.unit.as_deref().unwrap_or("(none)"),
                stop.unit.as_deref().unwrap_or("(none)")
            ));
        }
        if !fed.insert((ee.clone(), ec.clone())) {
            errors.push(format!("{what}: the input is already connected"));
        }
    }

    for (path, text) in parameter_sets {
        let binders = bound_by.get(path).cloned().unwrap_or_default();
        errors.extend(check_parameter_set(path, text, &components, &binders));
    }
    errors
}

type Components = BTreeMap<String, (BTreeMap<String, Variable>, BTreeMap<String, Connector>)>;

/// Checks one `.ssv`: against each component that binds it, or, if none does, against
/// the one component that has all of its names.
fn check_parameter_set(
    path: &str,
    text: &str,
    components: &Components,
    binders: &[String],
) -> Vec<String> {
    let mut errors = Vec::new();
    let doc = match Document::parse(text) {
        Ok(d) => d,
        Err(e) => return vec![format!("{path}: {e}")],
    };
    let root = doc.root_element();
    if !root.has_tag_name((NS_SSV, "ParameterSet")) {
        return vec![format!("{path}: the root element is not ssv:ParameterSet")];
    }
    let units = declared_units(root, NS_SSV);
    let parameters: Vec<Node> = root
        .children()
        .filter(|n| n.has_tag_name((NS_SSV, "Parameters")))
        .flat_map(|n| {
            n.children()
                .filter(|n| n.has_tag_name((NS_SSV, "Parameter")))
        })
        .collect();
    let names: Vec<&str> = parameters
        .iter()
        .map(|p| p.attribute("name").unwrap_or(""))
        .collect();
    let targets: Vec<String> = if binders.is_empty() {
        // an unbound set (a case to select): the component that has every name
        let owner = components
            .iter()
            .find(|(_, (vars, _))| names.iter().all(|n| vars.contains_key(*n)));
        match owner {
            Some((c, _)) => vec![c.clone()],
            None => {
                for name in &names {
                    if !components
                        .values()
                        .any(|(vars, _)| vars.contains_key(*name))
                    {
                        errors.push(format!(
                            "{path}: parameter {name:?}: unknown parameter, not a variable of {}",
                            components.keys().cloned().collect::<Vec<_>>().join(" or ")
                        ));
                    }
                }
                if errors.is_empty() {
                    errors.push(format!(
                        "{path}: bound to no component, and no component has all of its \
                         names (one parameter set per component: OMSimulator applies every \
                         name of a bound set to the component)"
                    ));
                }
                return errors;
            }
        }
    } else {
        binders.to_vec()
    };
    let mut seen = BTreeSet::new();
    for (name, p) in names.iter().zip(&parameters) {
        let what = format!("{path}: parameter {name:?}");
        if !seen.insert(*name) {
            errors.push(format!("{what} is set twice"));
        }
        for component in &targets {
            let Some((vars, _)) = components.get(component) else {
                continue;
            };
            let Some(v) = vars.get(*name) else {
                errors.push(format!(
                    "{what}: unknown parameter, not a variable of {component}, which binds \
                     the set"
                ));
                continue;
            };
            if v.causality != "parameter" {
                errors.push(format!(
                    "{what}: {component}.{name} has causality {:?}, not parameter",
                    v.causality
                ));
            }
            let Some(typed) = typed_child(*p, NS_SSV) else {
                errors.push(format!("{what}: no value"));
                continue;
            };
            let type_name = typed.tag_name().name();
            if !type_matches(type_name, &v.type_name) {
                errors.push(format!(
                    "{what}: a {type_name} value, but {component}.{name} is a {}",
                    v.type_name
                ));
            }
            let value = typed.attribute("value").unwrap_or("");
            let parses = match type_name {
                "Real" => value.parse::<f64>().is_ok_and(f64::is_finite),
                "Integer" => value.parse::<i32>().is_ok(),
                "Boolean" => matches!(value, "true" | "false" | "0" | "1"),
                _ => true,
            };
            if !parses {
                errors.push(format!("{what}: {value:?} is not a finite {type_name}"));
            }
            if let Some(unit) = typed.attribute("unit") {
                if Some(unit) != v.unit.as_deref() {
                    errors.push(format!(
                        "{what}: unit {unit}, but {component}.{name} has unit {}",
                        v.unit.as_deref().unwrap_or("(none)")
                    ));
                }
                if !units.contains(unit) {
                    errors.push(format!(
                        "{what}: unit {unit:?} is not declared in ssv:Units"
                    ));
                }
            }
        }
    }
    errors
}

/// The files of a zip archive held in memory.
fn zip_files(bytes: &[u8], what: &str) -> Result<BTreeMap<String, Vec<u8>>, String> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| format!("{what}: not a zip archive: {e}"))?;
    let mut out = BTreeMap::new();
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| format!("{what}: {e}"))?;
        if f.is_dir() {
            continue;
        }
        let mut data = Vec::new();
        f.read_to_end(&mut data)
            .map_err(|e| format!("{what}: {e}"))?;
        out.insert(f.name().to_string(), data);
    }
    Ok(out)
}

/// Checks the `.ssp` archive at `path`: `Ok` or every problem found.
pub fn check_archive(path: &Path) -> Result<(), Vec<String>> {
    let what = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| vec![format!("{what}: {e}")])?;
    let files = zip_files(&bytes, &what).map_err(|e| vec![e])?;
    let text = |name: &str, data: &[u8]| {
        String::from_utf8(data.to_vec()).map_err(|_| vec![format!("{what}: {name} is not UTF-8")])
    };
    let ssd = files
        .get(SSD_FILE)
        .ok_or_else(|| vec![format!("{what}: no {SSD_FILE} at the root")])?;
    let ssd = text(SSD_FILE, ssd)?;
    let mut sets = BTreeMap::new();
    let mut descriptions = BTreeMap::new();
    for (name, data) in &files {
        if name.ends_with(".ssv") {
            sets.insert(name.clone(), text(name, data)?);
        } else if name.ends_with(".fmu") {
            let inner = zip_files(data, &format!("{what}: {name}")).map_err(|e| vec![e])?;
            let md = inner
                .get("modelDescription.xml")
                .ok_or_else(|| vec![format!("{what}: {name} has no modelDescription.xml")])?;
            descriptions.insert(name.clone(), text(name, md)?);
        }
    }
    let errors = check(&ssd, &sets, &descriptions);
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::description::model_description;
    use crate::models::{controller::Controller, plant::Plant};
    use crate::ssp::{planar_arm_tracking, write};

    /// The generated SSD, parameter sets and model descriptions, as in the archive.
    fn generated() -> (String, BTreeMap<String, String>, BTreeMap<String, String>) {
        let spec = planar_arm_tracking().unwrap();
        let mut texts = write::texts(&spec).unwrap().into_iter();
        let (_, ssd) = texts.next().unwrap();
        let sets = texts.collect();
        let mds = [
            (
                "resources/AdaptiveJacobianController.fmu".to_string(),
                model_description(Controller::interface()),
            ),
            (
                "resources/PlanarArmPlant.fmu".to_string(),
                model_description(Plant::interface()),
            ),
        ]
        .into_iter()
        .collect();
        (ssd, sets, mds)
    }

    fn replace_once(text: &str, from: &str, to: &str) -> String {
        assert_eq!(text.matches(from).count(), 1, "{from:?} must occur once");
        text.replacen(from, to, 1)
    }

    #[test]
    fn the_generated_system_passes() {
        let (ssd, sets, mds) = generated();
        assert_eq!(sets.len(), 4);
        assert_eq!(check(&ssd, &sets, &mds), Vec::<String>::new());
    }

    #[test]
    fn a_connection_to_an_unknown_connector_is_refused() {
        let (ssd, sets, mds) = generated();
        let bad = replace_once(
            &ssd,
            r#"startConnector="theta_dot[2]" endElement="controller" endConnector="theta_dot[2]""#,
            r#"startConnector="theta_dot[2]" endElement="controller" endConnector="theta_dot[3]""#,
        );
        let errors = check(&bad, &sets, &mds);
        assert_eq!(
            errors,
            [
                r#"SystemStructure.ssd: connection plant.theta_dot[2] -> controller.theta_dot[3]: unknown connector "theta_dot[3]" of controller"#
            ]
        );
    }

    #[test]
    fn a_connector_the_fmu_does_not_have_is_refused() {
        let (ssd, sets, mds) = generated();
        let bad = ssd.replace(r#"name="theta_dot[2]""#, r#"name="omega[2]""#);
        let bad = bad.replace(r#"Connector="theta_dot[2]""#, r#"Connector="omega[2]""#);
        let errors = check(&bad, &sets, &mds);
        assert!(
            errors.contains(&r#"SystemStructure.ssd: connector controller.omega[2]: resources/AdaptiveJacobianController.fmu has no variable "omega[2]""#.to_string()),
            "{errors:#?}"
        );
    }

    #[test]
    fn a_unit_mismatch_across_a_connection_is_refused() {
        let (ssd, sets, mds) = generated();
        // x[1] (m) of the plant into theta[1] (rad) of the controller
        let bad = replace_once(
            &ssd,
            r#"startConnector="theta[1]" endElement="controller""#,
            r#"startConnector="x[1]" endElement="controller""#,
        );
        let errors = check(&bad, &sets, &mds);
        assert_eq!(
            errors,
            ["SystemStructure.ssd: connection plant.x[1] -> controller.theta[1]: unit mismatch, m -> rad"]
        );
    }

    #[test]
    fn a_connector_unit_that_differs_from_the_fmu_is_refused() {
        let (ssd, sets, mds) = generated();
        let bad = replace_once(
            &ssd,
            r#"<ssd:Connector name="u[1]" kind="output"><ssc:Real unit="A"/>"#,
            r#"<ssd:Connector name="u[1]" kind="output"><ssc:Real unit="N.m"/>"#,
        );
        let errors = check(&bad, &sets, &mds);
        assert!(errors.contains(&"SystemStructure.ssd: connector controller.u[1]: unit N.m, but the FMU's variable has unit A".to_string()), "{errors:#?}");
        assert!(errors.contains(&"SystemStructure.ssd: connection controller.u[1] -> plant.u[1]: unit mismatch, N.m -> A".to_string()), "{errors:#?}");
    }

    #[test]
    fn a_parameter_set_naming_an_unknown_parameter_is_refused() {
        let (ssd, mut sets, mds) = generated();
        let case2 = sets.get_mut("resources/case2_controller.ssv").unwrap();
        *case2 = replace_once(case2, r#"name="alpha""#, r#"name="alfa""#);
        let errors = check(&ssd, &sets, &mds);
        assert_eq!(
            errors,
            [
                r#"resources/case2_controller.ssv: parameter "alfa": unknown parameter, not a variable of controller or plant"#
            ]
        );
    }

    #[test]
    fn a_bound_set_naming_another_components_parameter_is_refused() {
        // what made OMSimulator log an error per name with one set shared by both
        let (ssd, mut sets, mds) = generated();
        let plant = sets.get_mut("resources/case1_plant.ssv").unwrap();
        *plant = replace_once(
            plant,
            "  </ssv:Parameters>",
            r#"    <ssv:Parameter name="alpha"><ssv:Real value="3.2" unit="1/s"/></ssv:Parameter>
  </ssv:Parameters>"#,
        );
        let errors = check(&ssd, &sets, &mds);
        assert_eq!(
            errors,
            [
                r#"resources/case1_plant.ssv: parameter "alpha": unknown parameter, not a variable of plant, which binds the set"#
            ]
        );
        // an unbound set mixing both components' names is refused too
        let (ssd, mut sets, mds) = generated();
        let case2 = sets.get_mut("resources/case2_plant.ssv").unwrap();
        *case2 = replace_once(
            case2,
            "  </ssv:Parameters>",
            r#"    <ssv:Parameter name="alpha"><ssv:Real value="3.2" unit="1/s"/></ssv:Parameter>
  </ssv:Parameters>"#,
        );
        let errors = check(&ssd, &sets, &mds);
        assert_eq!(errors.len(), 1, "{errors:#?}");
        assert!(
            errors[0].starts_with("resources/case2_plant.ssv: bound to no component, and no component has all of its names"),
            "{errors:#?}"
        );
    }

    #[test]
    fn a_parameter_of_the_wrong_type_unit_or_causality_is_refused() {
        let (ssd, mut sets, mds) = generated();
        let case1 = sets.get_mut("resources/case1_controller.ssv").unwrap();
        *case1 = replace_once(
            case1,
            r#"<ssv:Integer value="1"/></ssv:Parameter>
    <ssv:Parameter name="reference">"#,
            r#"<ssv:Real value="1.0"/></ssv:Parameter>
    <ssv:Parameter name="reference">"#,
        );
        *case1 = replace_once(case1, r#"name="circle_radius""#, r#"name="e[1]""#);
        let plant1 = sets.get_mut("resources/case1_plant.ssv").unwrap();
        *plant1 = replace_once(
            plant1,
            r#"name="t_KT1"><ssv:Real value="5.0" unit="s"/>"#,
            r#"name="t_KT1"><ssv:Real value="5.0" unit="m"/>"#,
        );
        let errors = check(&ssd, &sets, &mds);
        assert_eq!(
            errors,
            [
                r#"resources/case1_controller.ssv: parameter "law": a Real value, but controller.law is a Integer"#,
                r#"resources/case1_controller.ssv: parameter "e[1]": controller.e[1] has causality "output", not parameter"#,
                r#"resources/case1_plant.ssv: parameter "t_KT1": unit m, but plant.t_KT1 has unit s"#,
            ]
        );
    }

    #[test]
    fn a_missing_fmu_or_parameter_set_is_refused() {
        let (ssd, mut sets, mut mds) = generated();
        sets.remove("resources/case1_controller.ssv");
        mds.remove("resources/PlanarArmPlant.fmu");
        let errors = check(&ssd, &sets, &mds);
        assert!(
            errors.iter().any(|e| e.contains(
                r#"component plant: its FMU "resources/PlanarArmPlant.fmu" is not in the archive"#
            )),
            "{errors:#?}"
        );
        assert!(errors.iter().any(|e| e.contains(r#"component controller: the bound parameter set "resources/case1_controller.ssv" is not in the archive"#)), "{errors:#?}");
    }
}
