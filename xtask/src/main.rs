//! Project tasks that are not part of the library: `cargo xtask <task>`.
//!
//! Tasks call the workspace crates as libraries and write under the workspace root, found from
//! this crate's manifest directory.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

const USAGE: &str = "usage: cargo xtask <task>\n\ntasks:\n  fixtures   check that every model in fixtures/ loads and validates";

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    match task.as_deref() {
        Some("fixtures") => check_fixtures(),
        Some(other) => {
            eprintln!("unknown task {other:?}\n{USAGE}");
            ExitCode::from(2)
        }
        None => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
    }
}

/// Loads and validates every `fixtures/*.json`.
fn check_fixtures() -> ExitCode {
    let dir = root().join("fixtures");
    let mut paths: Vec<PathBuf> = match std::fs::read_dir(&dir) {
        Ok(entries) => entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect(),
        Err(e) => {
            eprintln!("cannot list {}: {e}", dir.display());
            return ExitCode::FAILURE;
        }
    };
    paths.sort();
    let mut failed = 0;
    for path in &paths {
        match drivetrain::Model::from_path(path) {
            Ok(m) => println!("ok   {} ({})", path.display(), m.name),
            Err(e) => {
                failed += 1;
                println!("FAIL {e}");
            }
        }
    }
    println!("{} fixtures, {failed} failed", paths.len());
    if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
