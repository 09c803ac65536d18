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
/// OMSimulator (3.0) reads `<ssc:Annotation type="org.openmodelica">` with an
/// `oms:Annotations/oms:SimulationInformation` child: on the system a named solver with
/// its method and fixed step, on each component the name of the solver that runs it
/// (OMSimulatorPython `utils.parseSimulationInformation`, `System.processElements`).
/// Without it OMSimulator runs at its default 1e-3 s (docs/compatibility.md).
pub const OMS_ANNOTATION_TYPE: &str = "org.openmodelica";
pub const NS_OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// The name of OMSimulator's solver in the SSD, and its fixed-step master for
/// co-simulation FMUs (the Jacobi-type master "ma").
pub const OMS_SOLVER_NAME: &str = "wc";
pub const OMS_SOLVER_METHOD: &str = "oms_ma";

/// `<ssd:Annotations>` with OMSimulator's `oms:SimulationInformation` of `attributes`.
fn oms_annotation(x: &mut String, indent: &str, attributes: &str) {
    let _ = writeln!(x, "{indent}<ssd:Annotations>");
    let _ = writeln!(
        x,
        r#"{indent}  <ssc:Annotation type="{OMS_ANNOTATION_TYPE}"><oms:Annotations><oms:SimulationInformation {attributes}/></oms:Annotations></ssc:Annotation>"#
    );
    let _ = writeln!(x, "{indent}</ssd:Annotations>");
}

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
        r#"<ssd:SystemStructureDescription xmlns:ssc="{NS_SSC}" xmlns:ssd="{NS_SSD}" xmlns:ssv="{NS_SSV}" xmlns:osp="{NS_OSP}" xmlns:oms="{NS_OMS}" version="1.0" name="{}" generationTool="adaptive-jacobian-fmu {}">"#,
        escape(&spec.name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <ssd:System name="{}" description="{}">"#,
        escape(&spec.name),
        escape(&spec.description)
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
        // The default case's set of this component is bound to it.
        let _ = writeln!(x, "        <ssd:ParameterBindings>");
        let _ = writeln!(
            x,
            r#"          <ssd:ParameterBinding type="application/x-ssp-parameter-set" source="{}"/>"#,
            escape(&default_set.resource(component.name))
        );
        let _ = writeln!(x, "        </ssd:ParameterBindings>");
        oms_annotation(&mut x, "        ", &format!(r#"name="{OMS_SOLVER_NAME}""#));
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
    oms_annotation(
        &mut x,
        "    ",
        &format!(
            r#"name="{OMS_SOLVER_NAME}" method="{OMS_SOLVER_METHOD}" fixedStepSize="{}""#,
            real(spec.step_size)
        ),
    );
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

/// The text of the `.ssv` of `component` in the parameter set `set`: the set's parameters
/// of that component, each a parameter of its FMU with a value of its type. Every
/// parameter of the set must belong to one of `components`.
pub fn ssv(
    set: &ParameterSet,
    component: &ComponentSpec,
    components: &[ComponentSpec],
) -> Result<String, String> {
    let mut units = BTreeSet::new();
    let mut body = String::new();
    let mut seen = BTreeSet::new();
    for (owner, _, _) in &set.parameters {
        if !components.iter().any(|c| c.name == *owner) {
            return Err(format!(
                "parameter set {}: no component {owner:?} in the system",
                set.name
            ));
        }
    }
    for (_, name, value) in set.parameters.iter().filter(|p| p.0 == component.name) {
        if !seen.insert(name.as_str()) {
            return Err(format!(
                "parameter set {}: {}.{name} is set twice",
                set.name, component.name
            ));
        }
        let Some((v, _)) = component.scalar(name) else {
            return Err(format!(
                "parameter set {}: unknown parameter {name:?} (not a variable of {} ({}))",
                set.name, component.name, component.model_identifier
            ));
        };
        if v.causality != Causality::Parameter {
            return Err(format!(
                "parameter set {}: {}.{name} is not a parameter",
                set.name, component.name
            ));
        }
        let _ = write!(body, r#"    <ssv:Parameter name="{}">"#, escape(name));
        match (value, v.kind.base_type()) {
            (Value::Real(r), BaseType::Real) if !r.is_finite() => {
                return Err(format!(
                    "parameter set {}: {}.{name} = {r} is not finite",
                    set.name, component.name
                ))
            }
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
        escape(&format!(
            "{} (the parameters of {}, {})",
            set.description, component.name, component.model_identifier
        )),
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
        for component in &spec.components {
            files.push((
                set.resource(component.name),
                ssv(set, component, &spec.components)?,
            ));
        }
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
        assert!(text.contains(
            r#"<oms:SimulationInformation name="wc" method="oms_ma" fixedStepSize="0.0001"/>"#
        ));
        assert_eq!(
            text.matches(r#"<oms:SimulationInformation name="wc"/>"#)
                .count(),
            2,
            "every component names the solver"
        );
        assert!(text.contains(r#"source="resources/case1_controller.ssv""#));
        assert!(text.contains(r#"source="resources/case1_plant.ssv""#));
        assert!(!text.contains("case2_"), "only the default set is bound");
    }

    #[test]
    fn each_component_gets_its_own_parameter_set_per_case() {
        let spec = planar_arm_tracking().unwrap();
        let files = texts(&spec).unwrap();
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "SystemStructure.ssd",
                "resources/case1_controller.ssv",
                "resources/case1_plant.ssv",
                "resources/case2_controller.ssv",
                "resources/case2_plant.ssv"
            ]
        );
        // a set names only its component's parameters
        let (_, controller) = &files[1];
        assert!(controller.contains(r#"name="alpha""#) && !controller.contains(r#"name="l1""#));
        let (_, plant) = &files[2];
        assert!(plant.contains(r#"name="l1""#) && !plant.contains(r#"name="alpha""#));
    }

    /// The SSP of a pair generated from a robot description: connections by name, one
    /// case `default` with every parameter of each FMU in its own set (names shared by the
    /// two, like `gravity`, in both), the controller's default experiment and step; the
    /// archive's check passes on it.
    #[test]
    fn a_generated_pair_gets_its_tracking_system() {
        use crate::chain::Task;
        use crate::fmi2::description::model_description;
        use crate::models::{robot_controller, robot_plant, robot_resources::RobotResources};
        use crate::ssp::{check, generated_tracking};
        let urdf = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/robots/puma560_3dof.urdf"
        ))
        .unwrap();
        let resources = |identifier: &str| RobotResources {
            identifier: identifier.into(),
            tip: "wrist".into(),
            task: Task::Xyz,
            urdf: urdf.clone(),
            phi_k_uncertainty: crate::chain::defaults::DEFAULT_PHI_K_UNCERTAINTY,
            sub_chain: Default::default(),
        };
        let c = robot_controller::model_info::<3>(&resources("Puma3Controller")).unwrap();
        let p = robot_plant::model_info::<3>(&resources("Puma3Plant")).unwrap();
        let spec = generated_tracking(&c, &p).unwrap();
        assert_eq!(spec.file_name(), "Puma3Tracking.ssp");
        // θ, θ̇, x, ẋ (3 each) from the plant, u (3) back
        assert_eq!(spec.connections.len(), 15);
        assert!(spec
            .connections
            .iter()
            .all(|c| c.start_connector == c.end_connector));
        let e = c.default_experiment;
        assert_eq!(
            (spec.start_time, spec.stop_time, spec.step_size),
            (e.start_time, e.stop_time, e.step_size)
        );
        let files = texts(&spec).unwrap();
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "SystemStructure.ssd",
                "resources/default_controller.ssv",
                "resources/default_plant.ssv"
            ]
        );
        for (_, text) in &files[1..] {
            assert!(text.contains(r#"name="gravity[3]""#), "both have gravity");
        }
        let ssd = &files[0].1;
        assert!(ssd.contains(&format!(
            r#"<osp:FixedStepAlgorithm baseStepSize="{}"/>"#,
            real(e.step_size)
        )));
        assert!(ssd.contains(&format!(r#"fixedStepSize="{}""#, real(e.step_size))));
        let sets = files[1..].iter().cloned().collect();
        let mds = [
            (
                "resources/Puma3Controller.fmu".to_string(),
                model_description(&c),
            ),
            (
                "resources/Puma3Plant.fmu".to_string(),
                model_description(&p),
            ),
        ]
        .into_iter()
        .collect();
        assert_eq!(check::check(ssd, &sets, &mds), Vec::<String>::new());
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
        let [controller, plant] = [&spec.components[0], &spec.components[1]];
        let mut set = spec.parameter_sets[1].clone();
        set.parameters
            .push(("controller", "alpha_typo".into(), Value::Real(1.0)));
        let e = ssv(&set, controller, &spec.components).unwrap_err();
        assert!(
            e.contains(r#"parameter set case2: unknown parameter "alpha_typo""#),
            "{e}"
        );
        // the plant's part is not concerned
        ssv(&set, plant, &spec.components).unwrap();
        let mut set = spec.parameter_sets[0].clone();
        set.parameters
            .push(("plant", "alpha".into(), Value::Real(1.0)));
        let e = ssv(&set, plant, &spec.components).unwrap_err();
        assert!(e.contains(r#"unknown parameter "alpha""#), "{e}");
        let mut set = spec.parameter_sets[0].clone();
        set.parameters
            .push(("observer", "alpha".into(), Value::Real(1.0)));
        let e = ssv(&set, plant, &spec.components).unwrap_err();
        assert!(e.contains(r#"no component "observer""#), "{e}");
        let mut set = spec.parameter_sets[0].clone();
        set.parameters
            .push(("controller", "e[1]".into(), Value::Real(1.0)));
        let e = ssv(&set, controller, &spec.components).unwrap_err();
        assert!(e.contains("controller.e[1] is not a parameter"), "{e}");
        let mut set = spec.parameter_sets[0].clone();
        set.parameters[0].2 = Value::Real(1.0); // law is an Integer
        let e = ssv(&set, controller, &spec.components).unwrap_err();
        assert!(e.contains("controller.law is a Integer"), "{e}");
        let mut set = spec.parameter_sets[0].clone();
        set.parameters
            .push(("controller", "u_max[1]".into(), Value::Real(f64::INFINITY)));
        let e = ssv(&set, controller, &spec.components).unwrap_err();
        assert!(e.contains("controller.u_max[1] = inf is not finite"), "{e}");
    }
}
