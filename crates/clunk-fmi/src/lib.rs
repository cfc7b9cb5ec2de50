//! clunk models as Functional Mock-up Units for co-simulation: the shared library that
//! `clunk fmu` packages under `binaries/` of each FMU, exporting the FMI 2.0 ([`fmi2`]) and
//! FMI 3.0 ([`fmi3`]) functions over one version-independent [`Instance`] that runs a
//! [`drivetrain::Simulation`]. The model and the FMU's interface travel in `resources/`;
//! the variables are [`analysis::fmu::variables`] of them, the same table the packager wrote into
//! the model description.

mod error;
mod ffi;
pub mod fmi2;
pub mod fmi3;
mod instance;
mod state;

pub use error::Error;
pub use instance::Instance;

use std::path::PathBuf;

/// The folder of an FMU's resources from the location an importer gives: a `file:` URI
/// (FMI 2: `file:///tmp/fmu/resources`, `file:/tmp/...`, `file://localhost/...`, with
/// percent-escapes) or a plain path (FMI 3).
///
/// # Errors
/// A location that is empty or not a local file URI.
pub fn resource_path(location: &str) -> Result<PathBuf, Error> {
    if location.is_empty() {
        return Err(Error::NoLocation);
    }
    let Some(rest) = location.strip_prefix("file:") else {
        return Ok(PathBuf::from(location));
    };
    let path = match rest.strip_prefix("//") {
        // file://host/path: only the local host.
        Some(after) => match after.find('/') {
            Some(0) => after,
            Some(i) if &after[..i] == "localhost" => &after[i..],
            _ => {
                return Err(Error::Location {
                    location: location.to_owned(),
                    expected: "a local file URI",
                });
            }
        },
        None => rest,
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%'
            && let Some(hex) = path.get(i + 1..i + 3)
            && let Ok(b) = u8::from_str_radix(hex, 16)
        {
            out.push(b);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out)
        .map(PathBuf::from)
        .map_err(|_| Error::Location {
            location: location.to_owned(),
            expected: "a UTF-8 path",
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_locations_become_paths() {
        for (uri, path) in [
            ("file:///tmp/a%20b/resources", "/tmp/a b/resources"),
            ("file:/tmp/x/resources/", "/tmp/x/resources/"),
            ("file://localhost/tmp/x", "/tmp/x"),
            ("/tmp/plain/", "/tmp/plain/"),
        ] {
            assert_eq!(resource_path(uri).unwrap(), PathBuf::from(path), "{uri}");
        }
        assert!(resource_path("file://server/share").is_err());
        assert!(resource_path("").is_err());
    }
}
