//! Project tasks that are not part of the library: `cargo xtask <task>`.
//!
//! Tasks call the workspace crates as libraries and write under the workspace root, found from
//! this crate's manifest directory.

mod figures;
mod plot;
mod report;
mod study;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

const USAGE: &str = "usage: cargo xtask <task>\n\ntasks:\n  convergence  the convergence study: docs/convergence.md, docs/figures/, target/convergence.json\n  fixtures     check that every model in fixtures/ loads and validates";

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    match task.as_deref() {
        Some("fixtures") => check_fixtures(),
        Some("convergence") => match convergence() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("convergence: {e}");
                ExitCode::FAILURE
            }
        },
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

/// Runs the study over every fixture and writes its report, figures and data.
fn convergence() -> Result<(), String> {
    let root = root();
    let started = Instant::now();
    let plan = study::full_plan(&root)?;
    let total: usize = plan
        .iter()
        .map(|c| c.dts.len() * study::SCHEMES.len())
        .sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} runs {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut results = Vec::new();
    for case in &plan {
        bar.set_message(case.name.clone());
        results.push(study::run_case(case, || bar.inc(1))?);
    }
    bar.finish_and_clear();
    let json_path = root.join("target").join("convergence.json");
    std::fs::create_dir_all(root.join("target")).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(&results).map_err(|e| e.to_string())?;
    std::fs::write(&json_path, json).map_err(|e| format!("{}: {e}", json_path.display()))?;
    let figures = figures::write_all(&root, &root.join("docs").join("figures"), &results)?;
    let md_path = root.join("docs").join("convergence.md");
    std::fs::write(&md_path, report::markdown(&results, &figures))
        .map_err(|e| format!("{}: {e}", md_path.display()))?;
    eprintln!(
        "convergence: {total} runs in {:.1} s; wrote {}, {} figures in docs/figures and {}",
        started.elapsed().as_secs_f64(),
        md_path.display(),
        figures.len(),
        json_path.display()
    );
    Ok(())
}
