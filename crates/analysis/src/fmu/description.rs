//! The model description (`modelDescription.xml`) of an FMU, for FMI 2.0 or 3.0.

use std::fmt::Write as _;

use drivetrain::Model;

use super::{Causality, Variable, Version};

/// Every unit a variable may name, for the model description's unit definitions: the name
/// and its SI base-unit exponents (kg, m, s, rad), with the factor to them.
const UNITS: [(&str, [i32; 4], f64); 18] = [
    ("s", [0, 0, 1, 0], 1.0),
    ("rad", [0, 0, 0, 1], 1.0),
    ("rad/s", [0, 0, -1, 1], 1.0),
    ("rad/s2", [0, 0, -2, 1], 1.0),
    ("m", [0, 1, 0, 0], 1.0),
    ("N", [1, 1, -2, 0], 1.0),
    ("N.m", [1, 2, -2, 0], 1.0),
    ("kg.m2", [1, 2, 0, 0], 1.0),
    ("N.m/rad", [1, 2, -2, -1], 1.0),
    ("N.m.s/rad", [1, 2, -1, -1], 1.0),
    ("N.m/rad3", [1, 2, -2, -3], 1.0),
    ("N/m", [1, 0, -2, 0], 1.0),
    ("N.s/m", [1, 0, -1, 0], 1.0),
    ("m/s", [0, 1, -1, 0], 1.0),
    ("J", [1, 2, -2, 0], 1.0),
    ("Hz", [0, 0, -1, 0], 1.0),
    ("1", [0, 0, 0, 0], 1.0),
    // A drive's speed: pi / 30 rad/s.
    ("rpm", [0, 0, -1, 1], std::f64::consts::PI / 30.0),
];

/// `text` with XML's special characters escaped, for an attribute.
fn escape(text: &str) -> String {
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

/// A variable's causality, variability and `initial` attribute, the same in FMI 2 and 3.
fn roles(v: &Variable) -> (&'static str, &'static str, &'static str) {
    match v.causality {
        Causality::Output if v.integer => ("output", "discrete", ""),
        Causality::Output => ("output", "continuous", ""),
        Causality::Input => ("input", "continuous", ""),
        Causality::Parameter if v.tunable => ("parameter", "tunable", " initial=\"exact\""),
        Causality::Parameter => ("parameter", "fixed", " initial=\"exact\""),
    }
}

fn number(x: f64) -> String {
    ryu::Buffer::new().format(x).to_owned()
}

/// A variable's ` unit="..."` and ` start="..."` attributes, where it has them.
fn unit_and_start(v: &Variable) -> (String, String) {
    let unit = v
        .unit
        .filter(|_| !v.integer)
        .map_or_else(String::new, |u| format!(" unit=\"{}\"", escape(u)));
    let start = v
        .start
        .map_or_else(String::new, |s| format!(" start=\"{}\"", number(s)));
    (unit, start)
}

/// The unit definitions of every unit a variable names (and `s`, FMI 3's `time`).
fn unit_definitions(x: &mut String, vars: &[Variable], version: Version) {
    x.push_str("  <UnitDefinitions>\n");
    for (u, [kg, m, s, rad], factor) in &UNITS {
        let used =
            vars.iter().any(|v| v.unit == Some(u)) || (*u == "s" && version == Version::Fmi3);
        if !used {
            continue;
        }
        let mut base = String::new();
        for (name, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
            if *e != 0 {
                let _ = write!(base, " {name}=\"{e}\"");
            }
        }
        if *factor != 1.0 {
            let _ = write!(base, " factor=\"{}\"", number(*factor));
        }
        let _ = writeln!(
            x,
            "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>",
            escape(u)
        );
    }
    x.push_str("  </UnitDefinitions>\n");
}

/// The model description of an FMU of `model` with `vars`, for FMI `version`.
#[must_use]
pub fn description(
    model: &Model,
    vars: &[Variable],
    version: Version,
    token: &str,
    identifier: &str,
) -> String {
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let (fmi, token_attribute, header_extra, cosimulation_extra) = match version {
        Version::Fmi2 => (
            "2.0",
            "guid",
            " numberOfEventIndicators=\"0\"",
            " canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" \
             canSerializeFMUstate=\"true\"",
        ),
        Version::Fmi3 => (
            "3.0",
            "instantiationToken",
            "",
            " canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" \
             providesIntermediateUpdate=\"false\" hasEventMode=\"false\"",
        ),
    };
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"{fmi}\" modelName=\"{}\" {token_attribute}=\"{token}\" \
         description=\"{}\" generationTool=\"clunk {}\" variableNamingConvention=\"flat\"{header_extra}>",
        escape(&model.name),
        escape(&model.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{identifier}\" canHandleVariableCommunicationStepSize=\"true\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\"{cosimulation_extra}/>"
    );
    unit_definitions(&mut x, vars, version);
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        number(model.solver.t_end),
        number(model.solver.dt)
    );
    x.push_str("  <ModelVariables>\n");
    if version == Version::Fmi3 {
        // FMI 3 requires the independent variable.
        let _ = writeln!(
            x,
            "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" \
             variability=\"continuous\" description=\"simulation time\" unit=\"s\"/>"
        );
    }
    for v in vars {
        variable(&mut x, v, version);
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    model_structure(&mut x, vars, version);
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// One variable's element of `ModelVariables`.
fn variable(x: &mut String, v: &Variable, version: Version) {
    let (causality, variability, initial) = roles(v);
    let (unit, start) = unit_and_start(v);
    let common = format!(
        "name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" \
         variability=\"{variability}\"{initial}",
        escape(&v.name),
        v.reference,
        escape(&v.description)
    );
    match (version, v.integer) {
        (Version::Fmi2, integer) => {
            let _ = writeln!(x, "    <ScalarVariable {common}>");
            if integer {
                x.push_str("      <Integer/>\n");
            } else {
                let _ = writeln!(x, "      <Real{unit}{start}/>");
            }
            x.push_str("    </ScalarVariable>\n");
        }
        (Version::Fmi3, integer) => {
            let element = if integer { "Int32" } else { "Float64" };
            let _ = writeln!(x, "    <{element} {common}{unit}{start}/>");
        }
    }
}

/// The outputs in `ModelStructure`, calculated at initialisation as well: FMI 2 names them by
/// their index in ModelVariables (from 1), FMI 3 by value reference.
fn model_structure(x: &mut String, vars: &[Variable], version: Version) {
    let outputs = || {
        vars.iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
    };
    match version {
        Version::Fmi2 => {
            for list in ["Outputs", "InitialUnknowns"] {
                let _ = writeln!(x, "    <{list}>");
                for (k, _) in outputs() {
                    let _ = writeln!(x, "      <Unknown index=\"{}\"/>", k + 1);
                }
                let _ = writeln!(x, "    </{list}>");
            }
        }
        Version::Fmi3 => {
            for element in ["Output", "InitialUnknown"] {
                for (_, v) in outputs() {
                    let _ = writeln!(x, "    <{element} valueReference=\"{}\"/>", v.reference);
                }
            }
        }
    }
}
