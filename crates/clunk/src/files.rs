//! The files a command writes: checked before any work is spent, written as `FILE.partial`
//! and renamed when complete, so that an earlier file of the same name survives a failure.

use std::path::{Path, PathBuf};

use crate::Error;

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
/// [`Error::Output`] naming the option, the path and what was found.
pub fn check_output(flag: &'static str, out: &Path) -> Result<(), Error> {
    if let Some(folder) = out.parent().filter(|p| !p.as_os_str().is_empty())
        && !folder.is_dir()
    {
        return Err(Error::Output {
            flag,
            path: out.to_path_buf(),
            expected: format!(
                "a file in an existing folder, found no folder {}",
                folder.display()
            ),
        });
    }
    if out.is_dir() {
        return Err(Error::Output {
            flag,
            path: out.to_path_buf(),
            expected: "the path of a file, found a directory".into(),
        });
    }
    Ok(())
}

/// Writes `bytes` to `out` through `out.partial`, renamed when complete.
///
/// # Errors
/// [`Error::Io`] or [`Error::Move`] naming the file that could not be written or moved.
pub fn write_atomic(out: &Path, bytes: &[u8]) -> Result<(), Error> {
    let partial = partial_path(out);
    std::fs::write(&partial, bytes).map_err(Error::io("write", &partial))?;
    std::fs::rename(&partial, out).map_err(Error::moving(&partial, out))
}
