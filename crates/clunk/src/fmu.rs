//! A model as a Functional Mock-up Unit for co-simulation (FMI 2.0 and 3.0): its variables
//! (one table that the packager writes into `modelDescription.xml` and the FMU's library reads
//! back from the model at instantiation, so that both agree on every value reference) and its
//! model description.
//!
//! Variables, in value-reference order from 1:
//! - outputs: every DOF's `<dof>.u`, `<dof>.v`, `<dof>.a`, every element's time-history
//!   columns (`<mesh>.delta`, `<mesh>.contact`, `<mesh>.force`) and every mesh's impact count
//!   `<mesh>.impacts`, or those named by `--output`;
//! - inputs: `<dof>.load` (N m) for each DOF given by `--input`, added to the DOF's loads from
//!   the file;
//! - parameters: the model's numbers by their model-file path (`meshes[0].backlash`), fixed
//!   (set before or during initialisation).

use std::fmt::Write as _;

use drivetrain::columns::{self, Quantity};
use drivetrain::{Drivetrain, Model};
use serde::{Deserialize, Serialize};

use crate::analysis::ParamPath;

/// The FMI version of an FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Version {
    /// FMI 2.0 co-simulation.
    #[serde(rename = "2.0")]
    Fmi2,
    /// FMI 3.0 co-simulation.
    #[serde(rename = "3.0")]
    Fmi3,
}

impl Version {
    /// The platform folder of the binary under `binaries/`.
    #[must_use]
    pub fn platform(self) -> &'static str {
        match self {
            Self::Fmi2 => "linux64",
            Self::Fmi3 => "x86_64-linux",
        }
    }
}

/// What an FMU of a model exposes beyond its outputs: written by the packager into
/// `resources/fmu.json` beside the model.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interface {
    /// DOFs with an input load `<dof>.load`.
    pub inputs: Vec<String>,
    /// The outputs exposed, by name; empty exposes them all.
    pub outputs: Vec<String>,
}

/// Who a variable is to the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Computed by the FMU.
    Output,
    /// Set by the importer, held over each communication step.
    Input,
    /// A model number, set before or during initialisation.
    Parameter,
}

/// Where a variable's value lives.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Quantity `q` (0 u, 1 v, 2 a) of DOF `dof`.
    Dof {
        /// The DOF's index.
        dof: usize,
        /// 0 displacement, 1 velocity, 2 acceleration.
        q: usize,
    },
    /// Element column `column` of [`Drivetrain::element_values`].
    Element(usize),
    /// The impact count of mesh `mesh`.
    Impacts(usize),
    /// The input load on DOF `dof`.
    Input(usize),
    /// The model number at this path.
    Parameter(ParamPath),
}

/// One variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name: the CSV's column name, `<dof>.load`, or the model-file path.
    pub name: String,
    /// Its value reference.
    pub reference: u32,
    /// Who sets it.
    pub causality: Causality,
    /// Whether it is an integer (a contact state, a count).
    pub integer: bool,
    /// Its unit (FMI unit name), if it has one.
    pub unit: Option<&'static str>,
    /// What it is.
    pub description: String,
    /// Its value in the model file (parameters) or at rest (inputs).
    pub start: Option<f64>,
    /// Where its value lives.
    pub source: Source,
}

/// The FMI unit of a time-history quantity. DOFs are rotational (a translational DOF's
/// numbers are in m, m/s, m/s^2 under the same names).
fn unit_of(q: &Quantity) -> Option<&'static str> {
    Some(match q.name {
        "u" => "rad",
        "v" => "rad/s",
        "a" => "rad/s2",
        "delta" => "m",
        "force" => "N",
        _ => return None,
    })
}

/// Every unit a variable may name, for the model description's unit definitions: the name
/// and its SI base-unit exponents (kg, m, s, rad).
const UNITS: [(&str, [i32; 4]); 14] = [
    ("s", [0, 0, 1, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("m", [0, 1, 0, 0]),
    ("N", [1, 1, -2, 0]),
    ("N.m", [1, 2, -2, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.m/rad3", [1, 2, -2, -3]),
    ("N/m", [1, 0, -2, 0]),
    ("N.s/m", [1, 0, -1, 0]),
    ("1", [0, 0, 0, 0]),
];

/// The FMU's variables for `model` (validated and assembled as `system`) and `interface`.
///
/// # Errors
/// A message naming an input DOF or an output that the model does not have.
pub fn variables(
    model: &Model,
    system: &Drivetrain,
    interface: &Interface,
) -> Result<Vec<Variable>, String> {
    let mut outputs = Vec::new();
    for (i, dof) in system.dof_names().iter().enumerate() {
        for (q, quantity) in columns::DOF.iter().enumerate() {
            outputs.push(Variable {
                name: columns::header(dof, quantity),
                reference: 0,
                causality: Causality::Output,
                integer: false,
                unit: unit_of(quantity),
                description: format!("{} of {dof}", ["angle", "speed", "acceleration"][q]),
                start: None,
                source: Source::Dof { dof: i, q },
            });
        }
    }
    for (column, (name, quantity)) in system.element_columns().into_iter().enumerate() {
        outputs.push(Variable {
            description: format!("{} ({})", quantity.name, quantity.unit),
            name,
            reference: 0,
            causality: Causality::Output,
            integer: quantity.integer,
            unit: unit_of(&quantity),
            start: None,
            source: Source::Element(column),
        });
    }
    for (m, mesh) in model.meshes.iter().enumerate() {
        outputs.push(Variable {
            name: format!("{}.impacts", mesh.name),
            reference: 0,
            causality: Causality::Output,
            integer: true,
            unit: None,
            description: "entries into contact so far".to_owned(),
            start: None,
            source: Source::Impacts(m),
        });
    }
    if !interface.outputs.is_empty() {
        for name in &interface.outputs {
            if !outputs.iter().any(|v| &v.name == name) {
                let names: Vec<&str> = outputs.iter().map(|v| v.name.as_str()).collect();
                return Err(format!(
                    "--output {name}: expected one of the model's outputs ({})",
                    names.join(", ")
                ));
            }
        }
        outputs.retain(|v| interface.outputs.contains(&v.name));
    }
    let mut all = outputs;
    for dof in &interface.inputs {
        let Some(i) = system.dof_names().iter().position(|d| d == dof) else {
            return Err(format!(
                "--input {dof}: expected one of the model's DOFs ({})",
                system.dof_names().join(", ")
            ));
        };
        if all.iter().any(|v| v.source == Source::Input(i)) {
            return Err(format!("--input {dof}: given twice"));
        }
        all.push(Variable {
            name: format!("{dof}.load"),
            reference: 0,
            causality: Causality::Input,
            integer: false,
            unit: Some("N.m"),
            description: format!("external load on {dof}, added to the file's"),
            start: Some(0.0),
            source: Source::Input(i),
        });
    }
    let mut parameter = |path: String, value: f64, unit: &'static str, what: &str| {
        let parsed: ParamPath = path.parse().expect("the parameter paths are well formed");
        all.push(Variable {
            name: path,
            reference: 0,
            causality: Causality::Parameter,
            integer: false,
            unit: Some(unit),
            description: what.to_owned(),
            start: Some(value),
            source: Source::Parameter(parsed),
        });
    };
    for (i, d) in model.dofs.iter().enumerate() {
        parameter(format!("dofs[{i}].inertia"), d.inertia, "kg.m2", "inertia");
    }
    for (i, s) in model.springs.iter().enumerate() {
        parameter(
            format!("springs[{i}].stiffness"),
            s.stiffness,
            "N.m/rad",
            "stiffness",
        );
        parameter(
            format!("springs[{i}].damping"),
            s.damping,
            "N.m.s/rad",
            "viscous damping",
        );
        parameter(
            format!("springs[{i}].cubic"),
            s.cubic,
            "N.m/rad3",
            "cubic stiffness",
        );
    }
    for (i, m) in model.meshes.iter().enumerate() {
        parameter(
            format!("meshes[{i}].driver_radius"),
            m.driver_radius,
            "m",
            "driver's base radius",
        );
        parameter(
            format!("meshes[{i}].driven_radius"),
            m.driven_radius,
            "m",
            "driven gear's base radius",
        );
        parameter(
            format!("meshes[{i}].stiffness"),
            m.stiffness,
            "N/m",
            "mesh stiffness",
        );
        parameter(
            format!("meshes[{i}].damping"),
            m.damping,
            "N.s/m",
            "mesh damping",
        );
        parameter(
            format!("meshes[{i}].backlash"),
            m.backlash,
            "m",
            "backlash (full clearance 2b)",
        );
        parameter(
            format!("meshes[{i}].alpha"),
            m.alpha,
            "1",
            "stiffness ratio inside the clearance",
        );
    }
    for (k, v) in all.iter_mut().enumerate() {
        v.reference = u32::try_from(k + 1).map_err(|_| "too many variables".to_owned())?;
    }
    Ok(all)
}

/// A token that ties a model description to its model: a hash of the model's JSON and the
/// interface, shaped as a GUID (FNV-1a, 128 bits from two 64-bit lanes).
#[must_use]
pub fn token(model_json: &str, interface: &Interface) -> String {
    let text = format!(
        "{model_json}\n{}",
        serde_json::to_string(interface).unwrap_or_default()
    );
    let fnv = |seed: u64| {
        text.bytes().fold(seed, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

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

/// A C identifier from a model's name, for the model identifier (the binary's file name).
#[must_use]
pub fn identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !id.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        id.insert(0, '_');
    }
    id
}

/// A variable's causality, variability and `initial` attribute, the same in FMI 2 and 3.
fn roles(v: &Variable) -> (&'static str, &'static str, &'static str) {
    match v.causality {
        Causality::Output if v.integer => ("output", "discrete", ""),
        Causality::Output => ("output", "continuous", ""),
        Causality::Input => ("input", "continuous", ""),
        Causality::Parameter => ("parameter", "fixed", " initial=\"exact\""),
    }
}

fn number(x: f64) -> String {
    ryu::Buffer::new().format(x).to_owned()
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
    let mut x = String::new();
    let desc = escape(&model.description);
    let name = escape(&model.name);
    let stop = number(model.solver.t_end);
    let step = number(model.solver.dt);
    let used: Vec<&str> = UNITS
        .iter()
        .map(|(u, _)| *u)
        // FMI 3's independent variable `time` is in s.
        .filter(|u| {
            vars.iter().any(|v| v.unit == Some(u)) || (*u == "s" && version == Version::Fmi3)
        })
        .collect();
    let units = |x: &mut String| {
        x.push_str("  <UnitDefinitions>\n");
        for u in &used {
            let (_, [kg, m, s, rad]) = UNITS.iter().find(|(n, _)| n == u).expect("listed");
            let mut base = String::new();
            for (name, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
                if *e != 0 {
                    let _ = write!(base, " {name}=\"{e}\"");
                }
            }
            let _ = writeln!(
                x,
                "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>",
                escape(u)
            );
        }
        x.push_str("  </UnitDefinitions>\n");
    };
    match version {
        Version::Fmi2 => {
            let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
            let _ = writeln!(
                x,
                "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{name}\" guid=\"{token}\" \
                 description=\"{desc}\" generationTool=\"clunk {}\" \
                 variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">",
                env!("CARGO_PKG_VERSION")
            );
            let _ = writeln!(
                x,
                "  <CoSimulation modelIdentifier=\"{identifier}\" canHandleVariableCommunicationStepSize=\"true\" \
                 canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
                 canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\"/>"
            );
            units(&mut x);
            let _ = writeln!(
                x,
                "  <DefaultExperiment startTime=\"0\" stopTime=\"{stop}\" stepSize=\"{step}\"/>"
            );
            x.push_str("  <ModelVariables>\n");
            for v in vars {
                let (causality, variability, initial) = roles(v);
                let _ = writeln!(
                    x,
                    "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" \
                     causality=\"{causality}\" variability=\"{variability}\"{initial}>",
                    escape(&v.name),
                    v.reference,
                    escape(&v.description)
                );
                let unit = v
                    .unit
                    .map_or_else(String::new, |u| format!(" unit=\"{}\"", escape(u)));
                let start = v
                    .start
                    .map_or_else(String::new, |s| format!(" start=\"{}\"", number(s)));
                if v.integer {
                    let _ = writeln!(x, "      <Integer/>");
                } else {
                    let _ = writeln!(x, "      <Real{unit}{start}/>");
                }
                x.push_str("    </ScalarVariable>\n");
            }
            x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
            for (k, v) in vars.iter().enumerate() {
                if v.causality == Causality::Output {
                    // The index of the variable in ModelVariables, from 1.
                    let _ = writeln!(x, "      <Unknown index=\"{}\"/>", k + 1);
                }
            }
            // Outputs are calculated at initialisation as well.
            x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
            for (k, v) in vars.iter().enumerate() {
                if v.causality == Causality::Output {
                    let _ = writeln!(x, "      <Unknown index=\"{}\"/>", k + 1);
                }
            }
            x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
        }
        Version::Fmi3 => {
            let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
            let _ = writeln!(
                x,
                "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{name}\" instantiationToken=\"{token}\" \
                 description=\"{desc}\" generationTool=\"clunk {}\" variableNamingConvention=\"flat\">",
                env!("CARGO_PKG_VERSION")
            );
            let _ = writeln!(
                x,
                "  <CoSimulation modelIdentifier=\"{identifier}\" canHandleVariableCommunicationStepSize=\"true\" \
                 canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"false\" \
                 canSerializeFMUState=\"false\" providesIntermediateUpdate=\"false\" \
                 hasEventMode=\"false\"/>"
            );
            units(&mut x);
            let _ = writeln!(
                x,
                "  <DefaultExperiment startTime=\"0\" stopTime=\"{stop}\" stepSize=\"{step}\"/>"
            );
            x.push_str("  <ModelVariables>\n");
            // FMI 3 requires the independent variable.
            let _ = writeln!(
                x,
                "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" \
                 variability=\"continuous\" description=\"simulation time\" unit=\"s\"/>"
            );
            for v in vars {
                let (causality, variability, initial) = roles(v);
                let element = if v.integer { "Int32" } else { "Float64" };
                let unit = v
                    .unit
                    .filter(|_| !v.integer)
                    .map_or_else(String::new, |u| format!(" unit=\"{}\"", escape(u)));
                let start = v
                    .start
                    .map_or_else(String::new, |s| format!(" start=\"{}\"", number(s)));
                let _ = writeln!(
                    x,
                    "    <{element} name=\"{}\" valueReference=\"{}\" description=\"{}\" \
                     causality=\"{causality}\" variability=\"{variability}\"{initial}{unit}{start}/>",
                    escape(&v.name),
                    v.reference,
                    escape(&v.description)
                );
            }
            x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
            for v in vars {
                if v.causality == Causality::Output {
                    let _ = writeln!(x, "    <Output valueReference=\"{}\"/>", v.reference);
                }
            }
            // Outputs are calculated at initialisation as well.
            for v in vars {
                if v.causality == Causality::Output {
                    let _ = writeln!(
                        x,
                        "    <InitialUnknown valueReference=\"{}\"/>",
                        v.reference
                    );
                }
            }
            x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
        }
    }
    x
}

/// What [`package`] wrote.
#[derive(Clone, Debug)]
pub struct Packaged {
    /// The model identifier (the binary's name).
    pub identifier: String,
    /// The variables, in value-reference order.
    pub variables: Vec<Variable>,
}

/// Writes the FMU of `model` (validated) with `interface` for FMI `version` to `out`: the
/// model description, the shared library `library` as `binaries/<platform>/<id>.so`, and the
/// model and interface under `resources/`. The file is written as `out.partial` and renamed
/// when complete.
///
/// # Errors
/// [`Failure::Input`] for an interface the model does not have, adaptive steps (an FMU steps
/// on the model's grid) or a library that cannot be read, [`Failure::Run`] when writing fails.
pub fn package(
    model: &Model,
    interface: &Interface,
    version: Version,
    library: &std::path::Path,
    out: &std::path::Path,
) -> Result<Packaged, crate::Failure> {
    use crate::Failure;
    use std::io::Write;

    let system = Drivetrain::new(model).map_err(|issues| {
        Failure::Input(
            issues
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; "),
        )
    })?;
    if model.solver.adaptive.is_some() {
        return Err(Failure::Input(format!(
            "{}: solver.adaptive: expected none in an FMU (its communication steps are taken \
             on the grid of solver.dt); remove it to package the model",
            model.name
        )));
    }
    let vars = variables(model, &system, interface).map_err(Failure::Input)?;
    let json = serde_json::to_value(model).map_err(|e| Failure::Run(e.to_string()))?;
    let token = token(&json.to_string(), interface);
    let id = identifier(&model.name);
    let xml = description(model, &vars, version, &token, &id);
    let binary = std::fs::read(library).map_err(|e| {
        Failure::Input(format!(
            "cannot read the FMU library {}: {e} (build it with `cargo build --release -p              clunk-fmi`, or give --library)",
            library.display()
        ))
    })?;
    crate::files::check_output("--out", out)?;
    let partial = crate::files::partial_path(out);
    let fail = |e: &dyn std::fmt::Display| {
        Failure::Run(format!("cannot write {}: {e}", partial.display()))
    };
    let file = std::fs::File::create(&partial).map_err(|e| fail(&e))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let model_text = serde_json::to_string_pretty(model).map_err(|e| fail(&e))?;
    let interface_text = serde_json::to_string_pretty(interface).map_err(|e| fail(&e))?;
    let entries: [(String, &[u8]); 4] = [
        ("modelDescription.xml".to_owned(), xml.as_bytes()),
        (format!("binaries/{}/{id}.so", version.platform()), &binary),
        ("resources/model.json".to_owned(), model_text.as_bytes()),
        ("resources/fmu.json".to_owned(), interface_text.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(|e| fail(&e))?;
        zip.write_all(bytes).map_err(|e| fail(&e))?;
    }
    zip.finish().map_err(|e| fail(&e))?;
    std::fs::rename(&partial, out).map_err(|e| {
        Failure::Run(format!(
            "cannot move {} to {}: {e}",
            partial.display(),
            out.display()
        ))
    })?;
    Ok(Packaged {
        identifier: id,
        variables: vars,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> (Model, Drivetrain) {
        let model = drivetrain::examples::chain(2, 1e-4, 1e-2);
        let system = Drivetrain::new(&model).expect("valid");
        (model, system)
    }

    #[test]
    fn references_are_unique_and_every_output_is_a_column() {
        let (model, system) = pair();
        let interface = Interface {
            inputs: vec!["d0".into()],
            outputs: vec![],
        };
        let vars = variables(&model, &system, &interface).unwrap();
        let mut refs: Vec<u32> = vars.iter().map(|v| v.reference).collect();
        refs.dedup();
        assert_eq!(refs.len(), vars.len());
        assert!(vars.iter().any(|v| v.name == "d0.load"));
        let outputs = vars
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .count();
        // u, v, a per DOF, the element columns and an impact count per mesh
        let expected = 3 * 2 + system.element_columns().len() + model.meshes.len();
        assert_eq!(outputs, expected);
        let bad = Interface {
            inputs: vec!["flywheel".into()],
            outputs: vec![],
        };
        let e = variables(&model, &system, &bad).unwrap_err();
        assert!(e.starts_with("--input flywheel: expected one of"), "{e}");
    }

    #[test]
    fn the_token_changes_with_the_model_and_the_interface() {
        let i = Interface::default();
        let a = token("{\"a\":1}", &i);
        assert_eq!(a.len(), 38);
        assert_ne!(a, token("{\"a\":2}", &i));
        let j = Interface {
            inputs: vec!["d0".into()],
            outputs: vec![],
        };
        assert_ne!(a, token("{\"a\":1}", &j));
        assert_eq!(identifier("ip b1mm"), "ip_b1mm");
        assert_eq!(identifier("2gear"), "_2gear");
    }
}
