//! The FMI 3.0 `modelDescription.xml` (FMI 3.0 §2.4), generated from the same variable
//! table as the FMI 2 one ([`crate::fmi2::description`]): one `<Float64>` or `<Int32>`
//! per table entry, with a `<Dimension>` where the entry is a vector (the FMI 2 scalars
//! `theta[1]`, `theta[2]` are the FMI 3 array `theta`), the value references of
//! [`super::variables`], and `<ModelStructure>` from the same dependencies.

use std::fmt::Write;

use super::names::to_fmi3;
use super::variables::{value_reference, TIME_VR};
use crate::fmi2::description::{escape, output_structure, real, scalars};
use crate::fmi2::guid;
use crate::fmi2::model::{ModelInfo, LOG_CATEGORIES};
use crate::fmi2::variables::{
    unit_def, Causality, EnumerationType, Initial, Kind, Start, VarSpec, Variability,
};

/// Display units offered beside a unit: angles in degrees (FMI 3.0 §2.4.3).
const DISPLAY_UNITS: &[(&str, &str, f64)] = &[
    ("rad", "deg", 57.295_779_513_082_32),
    ("rad/s", "deg/s", 57.295_779_513_082_32),
    ("rad/s2", "deg/s2", 57.295_779_513_082_32),
];

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// The start attribute of `spec`: one value per element, as FMI 3 wants for an array.
fn start_attribute(spec: &VarSpec) -> Option<String> {
    let values: Vec<String> = match &spec.start {
        Start::None => return None,
        Start::Real(_) => (0..spec.len)
            .map(|i| real(spec.real_start(i).unwrap_or(0.0)))
            .collect(),
        Start::Integer(_) => (0..spec.len)
            .map(|i| spec.integer_start(i).unwrap_or(0).to_string())
            .collect(),
        Start::Boolean(_) => (0..spec.len)
            .map(|i| spec.boolean_start(i).unwrap_or(false).to_string())
            .collect(),
    };
    Some(values.join(" "))
}

/// The value references of the variables that the FMI 2 scalar indices (1-based, as in
/// `<ModelStructure>`) belong to, each once, ascending.
fn variables_of(indices: &[usize], variables: &[VarSpec]) -> Vec<u32> {
    let all = scalars(variables);
    let mut vrs: Vec<u32> = indices
        .iter()
        .map(|&i| {
            let spec = all[i - 1].1;
            let k = variables
                .iter()
                .position(|v| std::ptr::eq(v, spec))
                .expect("a scalar of the table");
            value_reference(k)
        })
        .collect();
    vrs.sort_unstable();
    vrs.dedup();
    vrs
}

fn vr_list(vrs: &[u32]) -> String {
    vrs.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

/// The complete FMI 3.0 `modelDescription.xml` of a model.
pub fn model_description(info: &ModelInfo) -> String {
    let mut x = String::new();
    let id = &info.identifier;
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{id}" instantiationToken="{}" description="{}" author="adaptive-jacobian-fmu" version="{}" copyright="{}" license="{}" generationTool="adaptive-jacobian-fmu {}" variableNamingConvention="structured">"#,
        guid(info),
        escape(&info.description),
        env!("CARGO_PKG_VERSION"),
        escape(crate::fmi2::documentation::COPYRIGHT),
        escape(crate::fmi2::documentation::LICENSE),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#
    );

    // Units in order of first use, as in the FMI 2 description; `time` comes first.
    let mut units: Vec<&str> = vec!["s"];
    for v in info.variables.iter() {
        if let Kind::Real { unit } = v.kind {
            if !units.contains(&unit) {
                units.push(unit);
            }
        }
    }
    let _ = writeln!(x, "  <UnitDefinitions>");
    for name in units {
        let u = unit_def(name).unwrap_or_else(|| panic!("unit {name:?} is not in UNITS"));
        let mut inner = String::new();
        let mut base = String::new();
        for (attr, exp) in [
            ("kg", u.kg),
            ("m", u.m),
            ("s", u.s),
            ("A", u.a),
            ("rad", u.rad),
        ] {
            if exp != 0 {
                let _ = write!(base, r#" {attr}="{exp}""#);
            }
        }
        if !base.is_empty() {
            let _ = write!(inner, "<BaseUnit{base}/>");
        }
        for (unit, display, factor) in DISPLAY_UNITS {
            if *unit == name {
                let _ = write!(
                    inner,
                    r#"<DisplayUnit name="{}" factor="{}"/>"#,
                    escape(display),
                    real(*factor)
                );
            }
        }
        if inner.is_empty() {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, escape(name));
        } else {
            let _ = writeln!(x, r#"    <Unit name="{}">{inner}</Unit>"#, escape(name));
        }
    }
    let _ = writeln!(x, "  </UnitDefinitions>");

    // Enumerations are Int32 with min and max, their items named in the description, as
    // in the FMI 2 description (an FMI 3 <Enumeration> would be read and written with
    // fmi3GetInt64; Int32 keeps one access path for both versions).
    let _ = writeln!(x, "  <LogCategories>");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(&to_fmi3(description))
        );
    }
    let _ = writeln!(x, "  </LogCategories>");

    let e = info.default_experiment;
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
        real(e.start_time),
        real(e.stop_time),
        real(e.step_size)
    );

    let _ = writeln!(x, "  <ModelVariables>");
    let _ = writeln!(
        x,
        r#"    <Float64 name="time" valueReference="{TIME_VR}" causality="independent" variability="continuous" unit="s" description="Simulation time"/>"#
    );
    for (k, spec) in info.variables.iter().enumerate() {
        let description = match spec.kind {
            Kind::Enumeration { type_name } => format!(
                "{} ({})",
                spec.description,
                EnumerationType::find(&info.enumerations, type_name)
                    .map(EnumerationType::item_list)
                    .unwrap_or_default()
            ),
            _ => spec.description.to_string(),
        };
        let mut attrs = format!(
            r#"name="{}" valueReference="{}" description="{}" causality="{}" variability="{}""#,
            escape(&spec.name),
            value_reference(k),
            escape(&description),
            causality(spec.causality),
            variability(spec.variability),
        );
        match spec.initial() {
            Some(Initial::Exact) => attrs.push_str(r#" initial="exact""#),
            Some(Initial::Calculated) => attrs.push_str(r#" initial="calculated""#),
            None => {}
        }
        let element = match spec.kind {
            Kind::Real { unit } => {
                let _ = write!(attrs, r#" unit="{}""#, escape(unit));
                "Float64"
            }
            Kind::Enumeration { type_name } => {
                let max = EnumerationType::find(&info.enumerations, type_name)
                    .map_or(0, |e| e.items.len());
                let _ = write!(attrs, r#" min="1" max="{max}""#);
                "Int32"
            }
            Kind::Boolean => "Boolean",
        };
        if let Some(start) = start_attribute(spec) {
            let _ = write!(attrs, r#" start="{start}""#);
        }
        if spec.len == 1 {
            let _ = writeln!(x, "    <{element} {attrs}/>");
        } else {
            let _ = writeln!(
                x,
                r#"    <{element} {attrs}><Dimension start="{}"/></{element}>"#,
                spec.len
            );
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");

    // The same dependencies as the FMI 2 <ModelStructure> (output_structure), per
    // variable instead of per scalar: every output is an Output and, being
    // initial="calculated", an InitialUnknown (FMI 3.0 §2.4.8).
    let structure = output_structure(&info.variables);
    let _ = writeln!(x, "  <ModelStructure>");
    let mut seen = Vec::new();
    let mut initial = Vec::new();
    for o in &structure {
        let vr = variables_of(&[o.index], &info.variables)[0];
        if seen.contains(&vr) {
            continue;
        }
        seen.push(vr);
        let _ = writeln!(
            x,
            r#"    <Output valueReference="{vr}" dependencies="{}"/>"#,
            vr_list(&variables_of(&o.outputs, &info.variables))
        );
        initial.push((vr, variables_of(&o.initial, &info.variables)));
    }
    for (vr, deps) in initial {
        let _ = writeln!(
            x,
            r#"    <InitialUnknown valueReference="{vr}" dependencies="{}"/>"#,
            vr_list(&deps)
        );
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::model::Model;
    use crate::models::{controller::Controller, plant::Plant};

    /// Each FMI 3 variable stands for exactly the FMI 2 scalars of its name, with the same
    /// start values, read back from both descriptions independently of the table.
    fn same_variables(info: &ModelInfo) {
        let xml2 = crate::fmi2::description::model_description(info);
        let xml3 = model_description(info);
        let doc2 = roxmltree::Document::parse(&xml2).unwrap();
        let doc3 = roxmltree::Document::parse(&xml3).unwrap();
        let mut scalars2: Vec<(String, Option<String>)> = doc2
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
            .map(|v| {
                let start = v.first_element_child().unwrap().attribute("start");
                (
                    v.attribute("name").unwrap().to_string(),
                    start.map(String::from),
                )
            })
            .collect();
        let mut scalars3 = Vec::new();
        let mut vrs = std::collections::HashSet::new();
        for v in doc3.root_element().descendants().filter(|n| {
            matches!(n.tag_name().name(), "Float64" | "Int32" | "Boolean")
                && n.parent().is_some_and(|p| p.has_tag_name("ModelVariables"))
        }) {
            assert!(vrs.insert(v.attribute("valueReference").unwrap().to_string()));
            let name = v.attribute("name").unwrap();
            if name == "time" {
                continue;
            }
            let starts: Vec<Option<String>> = match v.attribute("start") {
                Some(s) => s.split(' ').map(|x| Some(x.to_string())).collect(),
                None => vec![None; 1],
            };
            match v.children().find(|c| c.has_tag_name("Dimension")) {
                None => scalars3.push((name.to_string(), starts[0].clone())),
                Some(d) => {
                    let n: usize = d.attribute("start").unwrap().parse().unwrap();
                    for i in 0..n {
                        let start = if starts.len() == 1 && starts[0].is_none() {
                            None
                        } else {
                            assert_eq!(starts.len(), n, "{name}: one start per element");
                            starts[i].clone()
                        };
                        scalars3.push((format!("{name}[{}]", i + 1), start));
                    }
                }
            }
        }
        scalars2.sort();
        scalars3.sort();
        assert_eq!(scalars2, scalars3);
    }

    #[test]
    fn the_fmi3_arrays_are_the_fmi2_scalars() {
        same_variables(&Controller::instantiate(None).unwrap().info());
        same_variables(&Plant::instantiate(None).unwrap().info());
    }
}
