//! `documentation/index.html` of an FMU (FMI 2.0.5 §2.3), generated from the model's
//! variable table and a hand-written HTML fragment (docs/fmu/<modelIdentifier>.html: what it
//! is, the paper, the laws and options, the communication step, coupling, limits), so the
//! interface in it can never disagree with modelDescription.xml.

use std::fmt::Write;

use super::description::escape;
use super::model::ModelInfo;
use super::variables::{Causality, EnumerationType, Kind, Start, Variability};

/// The copyright statement of every FMU (modelDescription.xml `copyright`, index.html).
pub const COPYRIGHT: &str = "Copyright (c) 2026 The adaptive-jacobian-fmu developers";
/// The licence of every FMU (modelDescription.xml `license`); the texts are in
/// documentation/licenses/.
pub const LICENSE: &str = "MIT OR Apache-2.0 (at your option); texts in documentation/licenses/";

/// The licence files shipped in documentation/licenses/, in order.
pub const LICENSE_FILES: &[&str] = &["LICENSE-MIT", "LICENSE-APACHE", "THIRD-PARTY.txt"];

fn start_text(start: &Start) -> String {
    match start {
        Start::None => String::new(),
        Start::Real(s) => s
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", "),
        Start::Integer(s) => s
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        Start::Boolean(s) => s
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Which archive a page is for: the interface table gives that version's variables,
/// types and value references, the platform list its `binaries/` folders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Api {
    /// FMI 2.0: scalars `theta[1]` .., Real/Integer/Boolean, value references per base type.
    Fmi2,
    /// FMI 3.0 (docs/fmi3.md): one array per vector, Float64/Int32/Boolean, value
    /// reference `k + 1` of table entry `k`, 0 for `time`.
    Fmi3,
}

/// The complete index.html of model `M` in its FMI 2.0 archive; `prose` is the HTML
/// fragment of its docs, and `platforms` the `binaries/` folders the archive holds.
pub fn index_html(info: &ModelInfo, prose: &str, platforms: &[&str]) -> String {
    index_html_for(Api::Fmi2, info, prose, platforms)
}

/// The index.html of the archive of `api`: the same page, the interface and platforms as
/// that version's model description names them (`platforms`: its `binaries/` folders).
pub fn index_html_for(api: Api, info: &ModelInfo, prose: &str, platforms: &[&str]) -> String {
    let id = &info.identifier;
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">"
    );
    let _ = writeln!(x, "<title>{id}</title>");
    let _ = writeln!(
        x,
        "<style>body{{font-family:sans-serif;max-width:60em;margin:auto;padding:1em}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:0.2em 0.4em;\
         text-align:left;vertical-align:top}}code{{white-space:nowrap}}</style>\n</head>\n<body>"
    );
    let _ = writeln!(x, "<h1>{id}</h1>");
    let _ = writeln!(
        x,
        "<p>{}. FMI {} Co-Simulation FMU, version {}, made by adaptive-jacobian-fmu.</p>",
        escape(&info.description),
        match api {
            Api::Fmi2 => "2.0",
            Api::Fmi3 => "3.0",
        },
        env!("CARGO_PKG_VERSION")
    );
    x.push_str(prose.trim());
    x.push('\n');

    let _ = writeln!(x, "<h2>Interface</h2>");
    let _ = writeln!(
        x,
        "<p>Generated from the same variable table as modelDescription.xml. {}</p>",
        match api {
            Api::Fmi2 => {
                "Arrays are structured names: <code>theta[1]</code>, <code>theta[2]</code>, ..."
            }
            Api::Fmi3 => {
                "Vectors are arrays (<code>&lt;Dimension&gt;</code>), each with one value \
                 reference: <code>theta[2]</code> is the array <code>theta</code> of 2 \
                 elements, got and set whole. Value reference 0 is <code>time</code>."
            }
        }
    );
    let _ = writeln!(
        x,
        "<table>\n<tr><th>variable</th><th>causality</th><th>type</th><th>unit</th>\
         <th>start</th><th>value reference</th><th>description</th></tr>"
    );
    if api == Api::Fmi3 {
        let _ = writeln!(
            x,
            "<tr><td><code>time</code></td><td>independent</td><td>Float64</td><td>s</td>\
             <td></td><td>{}</td><td>Simulation time</td></tr>",
            super::variables::FMI3_TIME_VR
        );
    }
    for (index, spec) in info.variables.iter().enumerate() {
        let name = match (api, spec.len) {
            (_, 1) => spec.name.to_string(),
            (Api::Fmi2, n) => format!("{}[1..{n}]", spec.name),
            (Api::Fmi3, n) => format!("{}[{n}]", spec.name),
        };
        let (real, integer) = match api {
            Api::Fmi2 => ("Real", "Integer"),
            Api::Fmi3 => ("Float64", "Int32"),
        };
        let (ty, unit) = match spec.kind {
            Kind::Real { unit } => (real.to_string(), unit.to_string()),
            Kind::Enumeration { type_name } => {
                let items = EnumerationType::find(&info.enumerations, type_name)
                    .map(EnumerationType::item_list)
                    .unwrap_or_default();
                (format!("{integer} ({items})"), String::new())
            }
            Kind::Boolean => ("Boolean".to_string(), String::new()),
        };
        let causality = match (spec.causality, spec.variability) {
            (Causality::Parameter, Variability::Fixed) => "parameter (fixed)",
            (Causality::Parameter, _) => "parameter (tunable)",
            (Causality::Input, _) => "input",
            (Causality::Output, _) => "output",
            (Causality::Local, _) => "local",
        };
        let vr = match (api, spec.len) {
            (Api::Fmi3, _) => super::variables::fmi3_value_reference(index).to_string(),
            (Api::Fmi2, 1) => spec.vr.to_string(),
            (Api::Fmi2, n) => format!("{}..{}", spec.vr, spec.vr as usize + n - 1),
        };
        let _ = writeln!(
            x,
            "<tr><td><code>{}</code></td><td>{causality}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{vr}</td><td>{}</td></tr>",
            escape(&name),
            escape(&ty),
            escape(&unit),
            escape(&start_text(&spec.start)),
            escape(&spec.description)
        );
    }
    let _ = writeln!(x, "</table>");

    let e = info.default_experiment;
    let _ = writeln!(
        x,
        "<h2>Default experiment</h2>\n<p>start {} s, stop {} s, communication step {} s.</p>",
        e.start_time, e.stop_time, e.step_size
    );
    let _ = writeln!(x, "<h2>Platforms</h2>\n<ul>");
    for p in platforms {
        // FMI 2's win64, FMI 3's x86_64-windows.
        let file = if p.starts_with("win") || p.ends_with("-windows") {
            format!("binaries/{p}/{id}.dll")
        } else {
            format!("binaries/{p}/{id}.so")
        };
        let _ = writeln!(x, "<li><code>{file}</code></li>");
    }
    let _ = writeln!(
        x,
        "</ul>\n<p>Both binaries compute the same outputs bit for bit from the same inputs \
         (pure-Rust math library, no platform libm). There is no darwin64 binary: it cannot \
         be built without Apple's SDK.</p>"
    );
    let _ = writeln!(
        x,
        "<h2>Licence</h2>\n<p>{}. Licensed under the MIT licence or the Apache License, \
         Version 2.0, at your option: <a href=\"licenses/LICENSE-MIT\">LICENSE-MIT</a>, \
         <a href=\"licenses/LICENSE-APACHE\">LICENSE-APACHE</a>. The binaries contain code of \
         the Rust standard library and of the crates listed in \
         <a href=\"licenses/THIRD-PARTY.txt\">THIRD-PARTY.txt</a>, each under the licence \
         named there.</p>",
        escape(COPYRIGHT)
    );
    let _ = writeln!(x, "</body>\n</html>");
    x
}
