//! `SystemStructure.ssd`, the `.ssv` parameter sets and the `.ssp` archive, written from a
//! [`SystemSpec`] whose connectors and parameters are looked up in the models' variable
//! tables: a name that is not in a table, a connection between different units or from
//! anything but an output to an input, or a parameter that no component (or both) has, is
//! an `Err` naming it, and nothing is written.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use zip::write::SimpleFileOptions;

use super::{connector_kind, unit_of, ComponentSpec, ParameterSet, SystemSpec, Value, SSD_FILE};
pub(crate) use crate::fmi2::description::{escape, real};
use crate::fmi2::variables::{unit_def, BaseType, Causality, UnitDef};

pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// libcosim reads `<ssc:Annotation type="com.opensimulationplatform">` with an
/// `osp:Algorithm/osp:FixedStepAlgorithm baseStepSize=...` child inside
/// `ssd:DefaultExperiment` (its `ssp_parser.cpp` matches the prefix `osp:` literally).
pub const OSP_ANNOTATION_TYPE: &str = "com.opensimulationplatform";
pub const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

fn unit_xml(x: &mut String, indent: &str, prefix: &str, u: &UnitDef) {
    let mut base = String::new();
    for (name, e) in [
        ("kg", u.kg),
        ("m", u.m),
        ("s", u.s),
        ("A", u.a),
        ("rad", u.rad),
    ] {
        if e != 0 {
            let _ = write!(base, r#" {name}="{e}""#);
        }
    }
    let _ = writeln!(
        x,
        r#"{indent}<{prefix}:Unit name="{}"><ssc:BaseUnit{base}/></{prefix}:Unit>"#,
        escape(u.name)
    );
}

fn units_xml(x: &mut String, indent: &str, element: &str, units: &BTreeSet<&'static str>) {
    if units.is_empty() {
        return;
    }
    let _ = writeln!(x, "{indent}<{element}>");
    for name in units {
        let u = unit_def(name).expect("units come from checked tables");
        unit_xml(x, &format!("{indent}  "), "ssc", u);
    }
    let _ = writeln!(x, "{indent}</{element}>");
}

/// A connector of `component` for the scalar `name`: (kind, unit).
fn connector(component: &ComponentSpec, name: &str) -> Result<(Causality, &'static str), String> {
    let (v, _) = component.scalar(name).ok_or_else(|| {
        format!(
            "{}: no variable {name:?} in the table of {}",
            component.name, component.model_identifier
        )
    })?;
    let unit = unit_of(v).ok_or_else(|| {
        format!(
            "{}.{name}: only Real variables are coupled in this system",
            component.name
        )
    })?;
    Ok((v.causality, unit))
}

/// The text of `SystemStructure.ssd`.
pub fn ssd(spec: &SystemSpec) -> Result<String, String> {
    // Every connector the connections use, per component, in table order of first use.
    let mut connectors: Vec<Vec<(String, Causality, &'static str)>> =
        vec![Vec::new(); spec.components.len()];
    let mut units = BTreeSet::new();
    let mut inputs_fed = BTreeSet::new();
    let index = |name: &str| {
        spec.components
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| format!("connection names an unknown component {name:?}"))
    };
    for c in &spec.connections {
        let (si, ei) = (index(c.start_element)?, index(c.end_element)?);
        let (start_kind, start_unit) = connector(&spec.components[si], &c.start_connector)?;
        let (end_kind, end_unit) = connector(&spec.components[ei], &c.end_connector)?;
        let what = format!(
            "connection {}.{} -> {}.{}",
            c.start_element, c.start_connector, c.end_element, c.end_connector
        );
        if start_kind != Causality::Output || end_kind != Causality::Input {
            return Err(format!(
                "{what}: must go from an output to an input, not from {} to {}",
                connector_kind(start_kind),
                connector_kind(end_kind)
            ));
        }
        if start_unit != end_unit {
            return Err(format!("{what}: unit mismatch, {start_unit} -> {end_unit}"));
        }
        if !inputs_fed.insert((c.end_element, c.end_connector.clone())) {
            return Err(format!("{what}: the input is already connected"));
        }
        for (i, name, kind, unit) in [
            (si, &c.start_connector, start_kind, start_unit),
            (ei, &c.end_connector, end_kind, end_unit),
        ] {
            if !connectors[i].iter().any(|(n, _, _)| n == name) {
                connectors[i].push((name.clone(), kind, unit));
            }
            units.insert(unit);
        }
    }
    let default_set = spec
        .parameter_sets
        .first()
        .ok_or("the system needs a default parameter set")?;

    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<ssd:SystemStructureDescription xmlns:ssc="{NS_SSC}" xmlns:ssd="{NS_SSD}" xmlns:ssv="{NS_SSV}" xmlns:osp="{NS_OSP}" version="1.0" name="{}" generationTool="adaptive-jacobian-fmu {}">"#,
        escape(spec.name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <ssd:System name="{}" description="{}">"#,
        escape(spec.name),
        escape(spec.description)
    );
    let _ = writeln!(x, "    <ssd:Elements>");
    for (component, connectors) in spec.components.iter().zip(&connectors) {
        let _ = writeln!(
            x,
            r#"      <ssd:Component name="{}" type="application/x-fmu-sharedlibrary" source="{}">"#,
            escape(component.name),
            escape(&component.source())
        );
        if !connectors.is_empty() {
            let _ = writeln!(x, "        <ssd:Connectors>");
            for (name, kind, unit) in connectors {
                let _ = writeln!(
                    x,
                    r#"          <ssd:Connector name="{}" kind="{}"><ssc:Real unit="{}"/></ssd:Connector>"#,
                    escape(name),
                    connector_kind(*kind),
                    escape(unit)
                );
            }
            let _ = writeln!(x, "        </ssd:Connectors>");
        }
        // The default set is bound to every component; SSP 1.0 ignores the names a
        // component does not have (ParameterBinding in SystemStructureDescription.xsd).
        let _ = writeln!(x, "        <ssd:ParameterBindings>");
        let _ = writeln!(
            x,
            r#"          <ssd:ParameterBinding type="application/x-ssp-parameter-set" source="{}"/>"#,
            escape(&default_set.resource())
        );
        let _ = writeln!(x, "        </ssd:ParameterBindings>");
        let _ = writeln!(x, "      </ssd:Component>");
    }
    let _ = writeln!(x, "    </ssd:Elements>");
    let _ = writeln!(x, "    <ssd:Connections>");
    for c in &spec.connections {
        let _ = writeln!(
            x,
            r#"      <ssd:Connection startElement="{}" startConnector="{}" endElement="{}" endConnector="{}"/>"#,
            escape(c.start_element),
            escape(&c.start_connector),
            escape(c.end_element),
            escape(&c.end_connector)
        );
    }
    let _ = writeln!(x, "    </ssd:Connections>");
    let _ = writeln!(x, "  </ssd:System>");
    units_xml(&mut x, "  ", "ssd:Units", &units);
    let _ = writeln!(
        x,
        r#"  <ssd:DefaultExperiment startTime="{}" stopTime="{}">"#,
        real(spec.start_time),
        real(spec.stop_time)
    );
    let _ = writeln!(x, "    <ssd:Annotations>");
    let _ = writeln!(
        x,
        r#"      <ssc:Annotation type="{OSP_ANNOTATION_TYPE}"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{}"/></osp:Algorithm></ssc:Annotation>"#,
        real(spec.step_size)
    );
    let _ = writeln!(x, "    </ssd:Annotations>");
    let _ = writeln!(x, "  </ssd:DefaultExperiment>");
    let _ = writeln!(x, "</ssd:SystemStructureDescription>");
    Ok(x)
}

/// The text of a parameter set's `.ssv`. Each name must be a parameter of exactly one
/// component, with a value of its type.
pub fn ssv(set: &ParameterSet, components: &[ComponentSpec]) -> Result<String, String> {
    let mut units = BTreeSet::new();
    let mut body = String::new();
    let mut seen = BTreeSet::new();
    for (name, value) in &set.parameters {
        if !seen.insert(name.as_str()) {
            return Err(format!("parameter set {}: {name} is set twice", set.name));
        }
        let owners: Vec<_> = components
            .iter()
            .filter_map(|c| c.scalar(name).map(|(v, _)| (c, v)))
            .collect();
        let (component, v) = match owners.as_slice() {
            [one] => *one,
            [] => {
                return Err(format!(
                    "parameter set {}: unknown parameter {name:?} (not a variable of {})",
                    set.name,
                    components
                        .iter()
                        .map(|c| format!("{} ({})", c.name, c.model_identifier))
                        .collect::<Vec<_>>()
                        .join(" or ")
                ))
            }
            _ => {
                return Err(format!(
                    "parameter set {}: {name:?} is a variable of more than one component",
                    set.name
                ))
            }
        };
        if v.causality != Causality::Parameter {
            return Err(format!(
                "parameter set {}: {}.{name} is not a parameter",
                set.name, component.name
            ));
        }
        let _ = write!(body, r#"    <ssv:Parameter name="{}">"#, escape(name));
        match (value, v.kind.base_type()) {
            (Value::Real(r), BaseType::Real) => {
                let unit = unit_of(v).expect("a Real has a unit");
                units.insert(unit);
                let _ = write!(
                    body,
                    r#"<ssv:Real value="{}" unit="{}"/>"#,
                    real(*r),
                    escape(unit)
                );
            }
            (Value::Integer(i), BaseType::Integer) => {
                let _ = write!(body, r#"<ssv:Integer value="{i}"/>"#);
            }
            (value, base) => {
                return Err(format!(
                    "parameter set {}: {}.{name} is a {base:?}, the set gives {value:?}",
                    set.name, component.name
                ))
            }
        }
        let _ = writeln!(body, "</ssv:Parameter>");
    }
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<ssv:ParameterSet xmlns:ssc="{NS_SSC}" xmlns:ssv="{NS_SSV}" version="1.0" name="{}" description="{}" generationTool="adaptive-jacobian-fmu {}">"#,
        escape(&set.name),
        escape(&set.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(x, "  <ssv:Parameters>");
    x.push_str(&body);
    let _ = writeln!(x, "  </ssv:Parameters>");
    units_xml(&mut x, "  ", "ssv:Units", &units);
    let _ = writeln!(x, "</ssv:ParameterSet>");
    Ok(x)
}

/// Every file of the archive except the FMUs: (path in the archive, text).
pub fn texts(spec: &SystemSpec) -> Result<Vec<(String, String)>, String> {
    let mut files = vec![(SSD_FILE.to_string(), ssd(spec)?)];
    for set in &spec.parameter_sets {
        files.push((set.resource(), ssv(set, &spec.components)?));
    }
    Ok(files)
}

/// Writes the `.ssp` archive: the SSD, the parameter sets and each component's FMU from
/// `fmu_dir/<modelIdentifier>.fmu` (the files just built), copied unchanged.
pub fn write_ssp(spec: &SystemSpec, fmu_dir: &Path, ssp_path: &Path) -> Result<(), String> {
    let texts = texts(spec)?;
    let io = |e: std::io::Error, what: &Path| format!("{}: {e}", what.display());
    let mut fmus = Vec::new();
    let mut sources = BTreeSet::new();
    for c in &spec.components {
        if sources.insert(c.source()) {
            let path = fmu_dir.join(format!("{}.fmu", c.model_identifier));
            fmus.push((c.source(), std::fs::read(&path).map_err(|e| io(e, &path))?));
        }
    }
    if let Some(dir) = ssp_path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| io(e, dir))?;
    }
    let file = std::fs::File::create(ssp_path).map_err(|e| io(e, ssp_path))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflated =
        SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // The FMUs are zip archives already.
    let stored = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let zip_err = |e: zip::result::ZipError| format!("{}: {e}", ssp_path.display());
    for (name, text) in &texts[..1] {
        zip.start_file(name.as_str(), deflated).map_err(zip_err)?;
        zip.write_all(text.as_bytes())
            .map_err(|e| io(e, ssp_path))?;
    }
    zip.add_directory("resources/", deflated).map_err(zip_err)?;
    for (name, bytes) in &fmus {
        zip.start_file(name.as_str(), stored).map_err(zip_err)?;
        zip.write_all(bytes).map_err(|e| io(e, ssp_path))?;
    }
    for (name, text) in &texts[1..] {
        zip.start_file(name.as_str(), deflated).map_err(zip_err)?;
        zip.write_all(text.as_bytes())
            .map_err(|e| io(e, ssp_path))?;
    }
    zip.finish().map_err(zip_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ssp::{planar_arm_tracking, ConnectionSpec};

    #[test]
    fn the_system_has_the_10_connections_of_the_loop() {
        let spec = planar_arm_tracking().unwrap();
        // θ, θ̇, x, ẋ (2 each) from the plant, u (2) back
        assert_eq!(spec.connections.len(), 10);
        let to_controller = spec
            .connections
            .iter()
            .filter(|c| c.start_element == "plant" && c.end_element == "controller")
            .count();
        assert_eq!(to_controller, 8);
        let text = ssd(&spec).unwrap();
        assert_eq!(text.matches("<ssd:Connection ").count(), 10);
        assert_eq!(text.matches("<ssd:Connector ").count(), 20); // 10 per side
        assert!(text.contains(r#"<osp:FixedStepAlgorithm baseStepSize="0.0001"/>"#));
        assert!(text.contains(r#"source="resources/case1.ssv""#));
        assert!(!text.contains("case2.ssv"), "only the default set is bound");
    }

    fn with_connection(start: &str, end: &str) -> Result<String, String> {
        let mut spec = planar_arm_tracking().unwrap();
        spec.connections[0] = ConnectionSpec {
            start_element: "plant",
            start_connector: start.into(),
            end_element: "controller",
            end_connector: end.into(),
        };
        ssd(&spec)
    }

    #[test]
    fn a_connector_that_is_not_in_the_table_is_an_error() {
        let e = with_connection("theta[3]", "theta[1]").unwrap_err();
        assert!(
            e.contains(r#"no variable "theta[3]" in the table of PlanarArmPlant"#),
            "{e}"
        );
        let e = with_connection("theta[1]", "angle").unwrap_err();
        assert!(
            e.contains(r#""angle""#) && e.contains("AdaptiveJacobianController"),
            "{e}"
        );
    }

    #[test]
    fn a_unit_mismatch_across_a_connection_is_an_error() {
        let e = with_connection("x[1]", "theta[1]").unwrap_err();
        assert!(
            e.contains("plant.x[1] -> controller.theta[1]: unit mismatch, m -> rad"),
            "{e}"
        );
    }

    #[test]
    fn a_connection_into_an_output_or_a_second_time_into_an_input_is_an_error() {
        let e = with_connection("theta[1]", "u[1]").unwrap_err();
        assert!(
            e.contains("from an output to an input, not from output to output"),
            "{e}"
        );
        let e = with_connection("theta[2]", "theta[2]").unwrap_err();
        assert!(e.contains("already connected"), "{e}");
    }

    #[test]
    fn a_parameter_no_component_has_is_an_error() {
        let spec = planar_arm_tracking().unwrap();
        let mut set = spec.parameter_sets[1].clone();
        set.parameters.push(("alpha_typo".into(), Value::Real(1.0)));
        let e = ssv(&set, &spec.components).unwrap_err();
        assert!(
            e.contains(r#"parameter set case2: unknown parameter "alpha_typo""#),
            "{e}"
        );
        let mut set = spec.parameter_sets[0].clone();
        set.parameters.push(("theta[1]".into(), Value::Real(1.0)));
        let e = ssv(&set, &spec.components).unwrap_err();
        assert!(e.contains("more than one component"), "{e}");
        let mut set = spec.parameter_sets[0].clone();
        set.parameters.push(("e[1]".into(), Value::Real(1.0)));
        let e = ssv(&set, &spec.components).unwrap_err();
        assert!(e.contains("controller.e[1] is not a parameter"), "{e}");
        let mut set = spec.parameter_sets[0].clone();
        set.parameters[0].1 = Value::Real(1.0); // law is an Integer
        let e = ssv(&set, &spec.components).unwrap_err();
        assert!(e.contains("controller.law is a Integer"), "{e}");
    }
}
