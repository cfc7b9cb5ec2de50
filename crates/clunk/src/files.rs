//! The files a command writes: checked before any work is spent, written as `FILE.partial`
//! and renamed when complete, so that an earlier file of the same name survives a failure.

use std::path::{Path, PathBuf};

use crate::Failure;

/// `FILE` -> `FILE.partial`: where a file is written until it is complete.
#[must_use]
pub fn partial_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// Checks that `out` (given by the option `flag`) can name an output file: its folder exists
/// and it is not itself a folder.
///
/// # Errors
/// [`Failure::Input`] naming the option, the path and what was found.
pub fn check_output(flag: &str, out: &Path) -> Result<(), Failure> {
    if let Some(folder) = out.parent().filter(|p| !p.as_os_str().is_empty())
        && !folder.is_dir()
    {
        return Err(Failure::Input(format!(
            "{flag} {}: expected a file in an existing folder, found no folder {}",
            out.display(),
            folder.display()
        )));
    }
    if out.is_dir() {
        return Err(Failure::Input(format!(
            "{flag} {}: expected the path of a CSV file, found a directory",
            out.display()
        )));
    }
    Ok(())
}

/// Writes `bytes` to `out` through `out.partial`, renamed when complete.
///
/// # Errors
/// [`Failure::Run`] naming the file that could not be written or moved.
pub fn write_atomic(out: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let partial = partial_path(out);
    std::fs::write(&partial, bytes)
        .map_err(|e| Failure::Run(format!("cannot write {}: {e}", partial.display())))?;
    std::fs::rename(&partial, out).map_err(|e| {
        Failure::Run(format!(
            "cannot move {} to {}: {e}",
            partial.display(),
            out.display()
        ))
    })
}
