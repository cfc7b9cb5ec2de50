//! Project tasks that are not part of the library: `cargo xtask <task>`.
//!
//! Tasks call the workspace crates as libraries and write under the workspace root, found from
//! this crate's manifest directory.

mod figures;
mod report;
mod study;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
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
        .map(|c| c.dts.len() * study::variants(&c.model).len())
        .sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} runs {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    // The cases are independent: run them on every core, the costliest (the impact pair, last
    // in the plan) first; the results keep the plan's order.
    let next = AtomicUsize::new(0);
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut slots: Vec<Option<Result<study::CaseResult, String>>> =
        (0..plan.len()).map(|_| None).collect();
    let done: Vec<(usize, Result<study::CaseResult, String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= plan.len() {
                            return mine;
                        }
                        let i = plan.len() - 1 - k;
                        mine.push((i, study::run_case(&plan[i], || bar.inc(1))));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    for (i, r) in done {
        slots[i] = Some(r);
    }
    bar.finish_and_clear();
    let results = slots
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.unwrap_or_else(|| Err(format!("{}: not run", plan[i].name))))
        .collect::<Result<Vec<_>, _>>()?;
    let ip = plan
        .iter()
        .find(|c| c.name == "ip_b1mm")
        .ok_or("fixture ip_b1mm is missing")?;
    let effort = study::effort(&ip.model)?;
    let json_path = root.join("target").join("convergence.json");
    std::fs::create_dir_all(root.join("target")).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(
        &serde_json::json!({ "cases": results, "effort_ip_b1mm": effort }),
    )
    .map_err(|e| e.to_string())?;
    std::fs::write(&json_path, json).map_err(|e| format!("{}: {e}", json_path.display()))?;
    let figures = figures::write_all(&root, &root.join("docs").join("figures"), &results)?;
    let md_path = root.join("docs").join("convergence.md");
    std::fs::write(&md_path, report::markdown(&results, &effort, &figures))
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
