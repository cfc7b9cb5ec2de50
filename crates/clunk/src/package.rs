//! The FMU file: the model description, the library and the model's resources in one zip.

use std::io::Write;
use std::path::Path;

use drivetrain::Valid;

use crate::Error;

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
/// The analysis's failure for an interface the model does not have or adaptive steps (an FMU
/// steps on the model's grid), [`Error::Library`] for a library that cannot be read,
/// [`Error::Zip`] or [`Error::Io`] when writing fails.
pub fn package(
    model: &Valid,
    interface: &Interface,
    version: Version,
    library: &Path,
    out: &Path,
) -> Result<Packaged, Error> {
    let unit = Unit::new(model, interface)?;
    let id = identifier(&model.name);
    let xml = description(model, &unit.variables, version, &unit.token, &id);
    let binary = std::fs::read(library).map_err(|source| Error::Library {
        path: library.to_path_buf(),
        source,
    })?;
    crate::files::check_output("--out", out)?;
    let partial = crate::files::partial_path(out);
    let fail = |source| Error::Zip {
        path: partial.clone(),
        source,
    };
    let file = std::fs::File::create(&partial).map_err(Error::io("create", &partial))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let model_text = serde_json::to_string_pretty(model.model()).expect("a model is always JSON");
    let interface_text =
        serde_json::to_string_pretty(interface).expect("an interface is always JSON");
    let entries: [(String, &[u8]); 4] = [
        ("modelDescription.xml".to_owned(), xml.as_bytes()),
        (format!("binaries/{}/{id}.so", version.platform()), &binary),
        ("resources/model.json".to_owned(), model_text.as_bytes()),
        ("resources/fmu.json".to_owned(), interface_text.as_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name, options).map_err(fail)?;
        zip.write_all(bytes).map_err(Error::io("write", &partial))?;
    }
    zip.finish().map_err(fail)?;
    std::fs::rename(&partial, out).map_err(Error::moving(&partial, out))?;
    Ok(Packaged {
        identifier: id,
        variables: unit.variables,
    })
}
