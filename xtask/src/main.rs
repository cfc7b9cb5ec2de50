//! Project tasks that are not part of the library: `cargo xtask <task>`.
//!
//! Tasks call the workspace crates as libraries and write under the workspace root, found from
//! this crate's manifest directory.

mod error;
mod figures;
mod report;
mod study;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use error::{Error, io};

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

const USAGE: &str = "usage: cargo xtask <task>\n\ntasks:\n  convergence  the convergence study: docs/convergence.md, docs/figures/, target/convergence.json\n  fixtures     check that every model in fixtures/ loads and validates\n  scaling      the chain bench's cost per DOF-step against N (after cargo bench --bench chain): docs/perf/chain_scaling.svg";

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    match task.as_deref() {
        Some("fixtures") => check_fixtures(),
        Some("scaling") => match scaling() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("scaling: {e}");
                ExitCode::FAILURE
            }
        },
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
fn convergence() -> Result<(), Error> {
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
    let mut slots: Vec<Option<Result<study::CaseResult, Error>>> =
        (0..plan.len()).map(|_| None).collect();
    let done: Vec<(usize, Result<study::CaseResult, Error>)> = std::thread::scope(|scope| {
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
        .map(|(i, r)| {
            r.unwrap_or_else(|| {
                Err(Error::NotRun {
                    case: plan[i].name.clone(),
                })
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let ip = plan
        .iter()
        .find(|c| c.name == "ip_b1mm")
        .ok_or(Error::Missing { name: "ip_b1mm" })?;
    let effort = study::effort(&ip.model)?;
    let json_path = root.join("target").join("convergence.json");
    std::fs::create_dir_all(root.join("target")).map_err(io(root.join("target")))?;
    let json = serde_json::to_string_pretty(
        &serde_json::json!({ "cases": results, "effort_ip_b1mm": effort }),
    )
    .map_err(|source| Error::Json { path: None, source })?;
    std::fs::write(&json_path, json).map_err(io(&json_path))?;
    let figures = figures::write_all(&root, &root.join("docs").join("figures"), &results)?;
    let md_path = root.join("docs").join("convergence.md");
    std::fs::write(&md_path, report::markdown(&results, &effort, &figures))
        .map_err(io(&md_path))?;
    eprintln!(
        "convergence: {total} runs in {:.1} s; wrote {}, {} figures in docs/figures and {}",
        started.elapsed().as_secs_f64(),
        md_path.display(),
        figures.len(),
        json_path.display()
    );
    Ok(())
}

/// The chain bench's sizes and steps a run (crates/drivetrain/benches/chain.rs).
const CHAIN_SIZES: [usize; 5] = [10, 100, 1_000, 10_000, 100_000];
const CHAIN_STEPS: f64 = 200.0;

/// Reads criterion's medians for `chain/N` and plots the cost per DOF-step against N.
fn scaling() -> Result<(), Error> {
    let root = root();
    let mut points = Vec::new();
    for n in CHAIN_SIZES {
        let path = root
            .join("target/criterion/chain")
            .join(n.to_string())
            .join("new/estimates.json");
        let text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
            path: path.clone(),
            source,
            hint: " (run cargo bench -p drivetrain --bench chain first)",
        })?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|source| Error::Json {
            path: Some(path.clone()),
            source,
        })?;
        let median_ns = v["median"]["point_estimate"]
            .as_f64()
            .ok_or_else(|| Error::NoMedian { path: path.clone() })?;
        let per = median_ns / (n as f64 * CHAIN_STEPS);
        println!(
            "chain/{n}: {:.3} ms a run, {per:.1} ns per DOF-step",
            median_ns / 1e6
        );
        points.push(((n as f64).log10(), per));
    }
    let reference = points[2].1;
    let x = |k: f64| vec![(1.0, k), (5.0, k)];
    let curve = |label: &str, color: usize, dashed: bool, points: Vec<(f64, f64)>| plot::Curve {
        label: label.to_owned(),
        color: plot::PALETTE[color],
        dashed,
        dots: false,
        points,
    };
    let panel = plot::Panel {
        title: "chain of N inertias, a backlash mesh every tenth link: cost per DOF-step".into(),
        x_desc: "log10 N (DOFs)".into(),
        y_desc: "time per DOF-step (ns)".into(),
        curves: vec![
            curve("measured (criterion median)", 0, false, points),
            curve("target: 100 ns", 1, true, x(100.0)),
            curve("2 x the N = 1000 value", 2, true, x(2.0 * reference)),
        ],
        markers: true,
        ..plot::Panel::default()
    };
    let dir = root.join("docs/perf");
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let out = dir.join("chain_scaling.svg");
    plot::write_svg(&out, 900, 420, &[panel]).map_err(Error::Plot)?;
    println!("wrote {}", out.display());
    Ok(())
}
