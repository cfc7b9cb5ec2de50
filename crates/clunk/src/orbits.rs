//! `clunk orbits`: arguments and files over `analysis::orbits`.

use std::path::PathBuf;

use analysis::{Failure, frf, orbits};
use drivetrain::Valid;

use crate::{Error, files};

/// Arguments of `clunk orbits`.
#[derive(clap::Args, Debug)]
pub struct OrbitsArgs {
    /// The model file.
    model: PathBuf,
    /// The harmonic load whose frequency is followed: its index in `loads`.
    #[arg(long)]
    load: usize,
    /// The range LO:HI (Hz), or LO:HI:N to also land on N evenly spaced frequencies, the
    /// points a stepped sine `clunk frf --freq LO:HI:N` computes.
    #[arg(long)]
    freq: String,
    /// A start frequency (Hz), one branch each (repeatable; default: LO): the stepped sine
    /// settles there, and the branch is followed both ways from that orbit.
    #[arg(long)]
    start: Vec<f64>,
    /// The orbit's period in load periods (2 to follow a period-doubled branch).
    #[arg(long = "period-multiple", default_value_t = 1)]
    period_multiple: u32,
    /// The fewest steps per load period (the step is also at most solver.dt), as for
    /// `clunk frf`.
    #[arg(long = "min-steps", default_value_t = 64)]
    min_steps: u32,
    /// Periodic when one period's return differs from its start by less than this, relative
    /// to the state.
    #[arg(long, default_value_t = 1e-10)]
    tol: f64,
    /// The most points of each branch's continuation.
    #[arg(long = "max-points", default_value_t = 400)]
    max_points: usize,
    /// The load periods the stepped sine may take to settle at a start frequency.
    #[arg(long = "settle-periods", default_value_t = 1000)]
    settle_periods: u32,
    /// The CSV written, one row per point; standard output if omitted.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the branches with each point's multipliers and state, as JSON.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// `--freq LO:HI[:N]`: the range and the grid.
fn range(text: &str) -> Result<((f64, f64), Vec<f64>), Failure> {
    let bad = || Failure::Flag {
        flag: "--freq".into(),
        value: text.to_owned(),
        expected: "LO:HI or LO:HI:N, frequencies in Hz and a count".into(),
    };
    let parts: Vec<&str> = text.split(':').collect();
    let number = |s: &str| s.parse::<f64>().map_err(|_| bad());
    match parts[..] {
        [lo, hi] => Ok(((number(lo)?, number(hi)?), Vec::new())),
        [lo, hi, n] => {
            let (lo, hi) = (number(lo)?, number(hi)?);
            let n = n.parse::<usize>().map_err(|_| bad())?;
            Ok(((lo, hi), frf::frequencies(lo, hi, n, false)?))
        }
        _ => Err(bad()),
    }
}

/// `clunk orbits`: the branches with a progress spinner, the CSV (and JSON), and a line per
/// branch on standard error with its folds and where it stopped short.
pub fn run(args: &OrbitsArgs) -> Result<(), Error> {
    let model = Valid::read(&args.model)?;
    let source = args.model.display().to_string();
    for (flag, path) in [("--out", &args.out), ("--json", &args.json)] {
        if let Some(p) = path {
            files::check_output(flag, p)?;
        }
    }
    let (range, grid) = range(&args.freq)?;
    let spec = orbits::Spec {
        load: args.load,
        range,
        grid,
        starts: if args.start.is_empty() {
            vec![range.0]
        } else {
            args.start.clone()
        },
        periods: args.period_multiple,
        min_steps: args.min_steps,
        tol: args.tol,
        max_points: args.max_points,
        settle_periods: args.settle_periods,
    };
    orbits::check_spec(&model, &source, &spec)?;
    let progress = indicatif::ProgressBar::new_spinner().with_style(
        indicatif::ProgressStyle::with_template("{spinner} {pos} points, {elapsed} elapsed")
            .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let result = orbits::run(&model, &source, &spec, &|| progress.inc(1))?;
    progress.finish_and_clear();
    let (header, rows) = (result.header(), result.rows());
    crate::tables::write_table(args.out.as_deref(), &header, &rows)?;
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&result.json()).expect("orbits are plain JSON");
        files::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    report(&source, &result, started.elapsed().as_secs_f64());
    Ok(())
}

/// A line per branch on standard error: its points, folds and other bifurcations, and where
/// it stopped short.
fn report(source: &str, result: &orbits::Orbits, seconds: f64) {
    let rows: usize = result.branches.iter().map(|b| b.points.len()).sum();
    eprintln!(
        "{source}: {} branches, {} points in {:.2} s",
        result.branches.len(),
        rows,
        seconds
    );
    for b in &result.branches {
        let marks: Vec<String> = b
            .points
            .iter()
            .filter_map(|p| {
                Some(format!(
                    "{} at {:.4} Hz",
                    p.bifurcation?.name(),
                    p.bifurcation_hz?
                ))
            })
            .collect();
        let unstable = b.points.iter().filter(|p| !p.orbit.stable).count();
        eprintln!(
            "  from {} Hz: {} points, {unstable} unstable; {}",
            b.start_hz,
            b.points.len(),
            if marks.is_empty() {
                "no bifurcation".to_owned()
            } else {
                marks.join(", ")
            }
        );
        for why in &b.ended {
            eprintln!("  {why}");
        }
    }
}
