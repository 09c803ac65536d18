//! `modelDescription.xml`, generated from a model's variable table (FMI 2.0.5 §2.2).

use std::fmt::Write;

use super::guid;
use super::model::{ModelInfo, LOG_CATEGORIES};
use super::variables::{unit_def, Causality, EnumerationType, Initial, Kind, VarSpec, Variability};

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

    // Outputs depend on every input and parameter: dependencies are left out (§2.2.8).
    let outputs: Vec<usize> = all
        .iter()
        .filter(|(_, s, _)| s.causality == Causality::Output)
        .map(|(i, _, _)| *i)
        .collect();
    let _ = writeln!(x, "  <ModelStructure>");
    if !outputs.is_empty() {
        let _ = writeln!(x, "    <Outputs>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(x, "    </Outputs>");
        let _ = writeln!(x, "    <InitialUnknowns>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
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
