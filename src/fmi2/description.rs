//! `modelDescription.xml`, generated from a model's variable table (FMI 2.0.5 §2.2).

use std::fmt::Write;

use super::guid;
use super::model::{ModelInfo, LOG_CATEGORIES};
use super::variables::{
    unit_def, Causality, Dependence, EnumerationType, Initial, Kind, VarSpec, Variability,
};

pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// A Real in xs:double form that parses back to the same value.
pub(crate) fn real(value: f64) -> String {
    if value.is_infinite() {
        // xs:double spells infinities INF and -INF.
        return if value > 0.0 { "INF" } else { "-INF" }.into();
    }
    format!("{value:?}")
}

/// Every scalar of the table in model-description order, with its 1-based index.
pub fn scalars(variables: &[VarSpec]) -> Vec<(usize, &VarSpec, usize)> {
    let mut out = Vec::new();
    for spec in variables {
        for element in 0..spec.len {
            out.push((out.len() + 1, spec, element));
        }
    }
    out
}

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

/// The complete `modelDescription.xml` of model `M`.
pub fn model_description(info: &ModelInfo) -> String {
    let mut x = String::new();
    let id = &info.identifier;
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{}" description="{}" author="adaptive-jacobian-fmu" version="{}" copyright="{}" license="{}" generationTool="adaptive-jacobian-fmu {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        guid(info),
        escape(&info.description),
        env!("CARGO_PKG_VERSION"),
        escape(super::documentation::COPYRIGHT),
        escape(super::documentation::LICENSE),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
    );

    // Units in order of first use.
    let mut units: Vec<&str> = Vec::new();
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
        if base.is_empty() {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, escape(name));
        } else {
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
                escape(name)
            );
        }
    }
    let _ = writeln!(x, "  </UnitDefinitions>");

    // Enumerations are declared as Integers with min and max, their items named in the
    // description: libcosim (DNV Open Simulation Platform) ignores Enumeration variables,
    // which would leave `law` unsettable there; every master handles Integers.

    let _ = writeln!(x, "  <LogCategories>");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(description)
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

    let all = scalars(&info.variables);
    let _ = writeln!(x, "  <ModelVariables>");
    for &(index, spec, element) in &all {
        let _ = writeln!(x, "    <!-- {index} -->");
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
            escape(&spec.element_name(element)),
            spec.vr as usize + element,
            escape(&description),
            causality(spec.causality),
            variability(spec.variability),
        );
        match spec.initial() {
            Some(Initial::Exact) => attrs.push_str(r#" initial="exact""#),
            Some(Initial::Calculated) => attrs.push_str(r#" initial="calculated""#),
            None => {}
        }
        let typed = match spec.kind {
            Kind::Real { unit } => match spec.real_start(element) {
                Some(s) => format!(r#"<Real unit="{}" start="{}"/>"#, escape(unit), real(s)),
                None => format!(r#"<Real unit="{}"/>"#, escape(unit)),
            },
            Kind::Enumeration { type_name } => {
                let max = EnumerationType::find(&info.enumerations, type_name)
                    .map_or(0, |e| e.items.len());
                match spec.integer_start(element) {
                    Some(s) => format!(r#"<Integer start="{s}" min="1" max="{max}"/>"#),
                    None => format!(r#"<Integer min="1" max="{max}"/>"#),
                }
            }
            Kind::Boolean => match spec.boolean_start(element) {
                Some(s) => format!(r#"<Boolean start="{s}"/>"#),
                None => "<Boolean/>".to_string(),
            },
        };
        let _ = writeln!(x, "    <ScalarVariable {attrs}>{typed}</ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");

    x.push_str(&model_structure(&info.variables));
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// One output's entry in `<ModelStructure>`: its index, the indices it depends on at a
/// communication point (`<Outputs>`) and in initialization mode (`<InitialUnknowns>`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputStructure {
    pub index: usize,
    pub outputs: Vec<usize>,
    pub initial: Vec<usize>,
}

/// The dependencies of every output, from its [`Dependence`] (FMI 2.0.5 §2.2.8):
/// - at a communication point the knowns are the inputs: an output computed from the
///   inputs the step samples lists every input, a state output none;
/// - in initialization mode the knowns are the inputs and every variable with
///   `initial="exact"` (all parameters): every output lists every parameter (a superset:
///   which parameters an output uses depends on the options) and, if it depends on the
///   inputs, every input.
///
/// Indices ascending, as §2.2.8 asks.
pub fn output_structure(variables: &[VarSpec]) -> Vec<OutputStructure> {
    let all = scalars(variables);
    let of = |c: Causality| -> Vec<usize> {
        all.iter()
            .filter(|(_, s, _)| s.causality == c)
            .map(|(i, _, _)| *i)
            .collect()
    };
    let inputs = of(Causality::Input);
    let parameters = of(Causality::Parameter);
    let mut inputs_and_parameters: Vec<usize> = inputs.iter().chain(&parameters).copied().collect();
    inputs_and_parameters.sort_unstable();
    all.iter()
        .filter(|(_, s, _)| s.causality == Causality::Output)
        .map(|&(index, spec, _)| match spec.dependence {
            Dependence::Inputs => OutputStructure {
                index,
                outputs: inputs.clone(),
                initial: inputs_and_parameters.clone(),
            },
            Dependence::State => OutputStructure {
                index,
                outputs: Vec::new(),
                initial: parameters.clone(),
            },
        })
        .collect()
}

fn index_list(indices: &[usize]) -> String {
    indices
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

/// `<ModelStructure>`: every output (all are `initial="calculated"`, so every one is an
/// InitialUnknown too) with its dependencies ([`output_structure`]).
fn model_structure(variables: &[VarSpec]) -> String {
    let structure = output_structure(variables);
    let mut x = String::new();
    let _ = writeln!(x, "  <ModelStructure>");
    if !structure.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for o in &structure {
            let _ = writeln!(
                x,
                r#"      <Unknown index="{}" dependencies="{}"/>"#,
                o.index,
                index_list(&o.outputs)
            );
        }
        let _ = writeln!(x, "    </Outputs>");
        let _ = writeln!(x, "    <InitialUnknowns>");
        for o in &structure {
            let _ = writeln!(
                x,
                r#"      <Unknown index="{}" dependencies="{}"/>"#,
                o.index,
                index_list(&o.initial)
            );
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    x
}

/// The interface of model `M` as a Markdown table (docs/interface.md embeds it; a test checks
/// that the copy there is current).
pub fn interface_table(info: &ModelInfo) -> String {
    let mut x = String::new();
    let _ = writeln!(
        x,
        "| variable | causality | type, unit | start | description |"
    );
    let _ = writeln!(x, "|---|---|---|---|---|");
    for spec in info.variables.iter() {
        let name = if spec.len == 1 {
            format!("`{}`", spec.name)
        } else {
            format!("`{}[1..{}]`", spec.name, spec.len)
        };
        let ty = match spec.kind {
            Kind::Real { unit } => format!("Real, {unit}"),
            Kind::Enumeration { type_name } => {
                let items = EnumerationType::find(&info.enumerations, type_name)
                    .map(EnumerationType::item_list)
                    .unwrap_or_default();
                format!("Integer ({items})")
            }
            Kind::Boolean => "Boolean".into(),
        };
        let start = match &spec.start {
            super::variables::Start::None => String::new(),
            super::variables::Start::Real(s) => s
                .iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join(", "),
            super::variables::Start::Integer(s) => s
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            super::variables::Start::Boolean(s) => s
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        };
        let causality = match (spec.causality, spec.variability) {
            (Causality::Parameter, Variability::Fixed) => "parameter (fixed)",
            (Causality::Parameter, _) => "parameter (tunable)",
            (Causality::Input, _) => "input",
            (Causality::Output, _) => "output",
            (Causality::Local, _) => "local",
        };
        let _ = writeln!(
            x,
            "| {name} | {causality} | {ty} | {start} | {} |",
            spec.description.replace('|', "\\|")
        );
    }
    x
}

/// Checks a model description's `<ModelStructure>` against its own `<ModelVariables>`,
/// read independently of the code that wrote it: every output is listed once in
/// `<Outputs>` and `<InitialUnknowns>` in index order; the outputs named in
/// `state_outputs` (array names, e.g. "theta") depend on no input at a communication
/// point and on exactly the parameters in initialization mode; every other output on
/// exactly the inputs, and in initialization mode on the inputs and the parameters. No
/// start value is an infinity or NaN.
#[cfg(test)]
pub(crate) fn check_model_structure(xml: &str, state_outputs: &[&str]) {
    let doc = roxmltree::Document::parse(xml).expect("well-formed XML");
    let variables: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
        .collect();
    let indices = |causality: &str| -> Vec<usize> {
        (1..=variables.len())
            .filter(|&i| variables[i - 1].attribute("causality") == Some(causality))
            .collect()
    };
    let (inputs, outputs, parameters) = (indices("input"), indices("output"), indices("parameter"));
    for v in &variables {
        let typed = v.first_element_child().expect("a type element");
        if let Some(start) = typed.attribute("start") {
            let value: f64 = start.parse().unwrap_or(f64::NAN);
            assert!(
                value.is_finite() && !start.to_ascii_lowercase().contains("inf"),
                "{}: start={start:?}",
                v.attribute("name").unwrap_or("")
            );
        }
    }
    let base = |i: usize| {
        let name = variables[i - 1].attribute("name").unwrap();
        name.split('[').next().unwrap().to_string()
    };
    let list = |parent: &str| -> Vec<(usize, Vec<usize>)> {
        let node = doc
            .descendants()
            .find(|n| n.has_tag_name(parent))
            .unwrap_or_else(|| panic!("no <{parent}>"));
        node.children()
            .filter(|n| n.has_tag_name("Unknown"))
            .map(|u| {
                let index = u.attribute("index").unwrap().parse().unwrap();
                let deps = u
                    .attribute("dependencies")
                    .unwrap_or_else(|| panic!("<{parent}> {index}: no dependencies"))
                    .split_whitespace()
                    .map(|d| d.parse().unwrap())
                    .collect();
                (index, deps)
            })
            .collect()
    };
    for (parent, initial) in [("Outputs", false), ("InitialUnknowns", true)] {
        let listed = list(parent);
        assert_eq!(
            listed.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
            outputs,
            "<{parent}> lists every output once, in index order"
        );
        for (index, deps) in listed {
            let state = state_outputs.contains(&base(index).as_str());
            let mut expected: Vec<usize> = if state { Vec::new() } else { inputs.clone() };
            if initial {
                expected.extend(&parameters);
                expected.sort_unstable();
            }
            assert_eq!(deps, expected, "<{parent}> {index} ({})", base(index));
        }
    }
}
