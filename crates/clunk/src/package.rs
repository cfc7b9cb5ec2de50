//! The FMU file: the model description, the library and the model's resources in one zip.

use std::io::Write;
use std::path::Path;

use drivetrain::Model;

use analysis::Failure;
use analysis::fmu::{Interface, Unit, Variable, Version, description, identifier};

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
    library: &Path,
    out: &Path,
) -> Result<Packaged, Failure> {
    let unit = Unit::new(model, interface).map_err(Failure::Input)?;
    let id = identifier(&model.name);
    let xml = description(model, &unit.variables, version, &unit.token, &id);
    let binary = std::fs::read(library).map_err(|e| {
        Failure::Input(format!(
            "cannot read the FMU library {}: {e} (build it with `cargo build --release -p \
             clunk-fmi`, or give --library)",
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
        variables: unit.variables,
    })
}
