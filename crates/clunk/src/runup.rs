//! `clunk runup`: arguments and files over `analysis::runup`.

use std::path::PathBuf;

use analysis::{campbell, runup};
use clap::ValueEnum;
use drivetrain::Valid;

use crate::{Error, files};

/// Arguments of `clunk runup`.
#[derive(clap::Args, Debug)]
pub struct RunupArgs {
    /// The model file (with at least one entry in `drives`).
    model: PathBuf,
    /// `steps`: one run at each constant speed of `--rpm`; `ramp`: one run along the drive's
    /// ramp, order-tracked in `--bins` speed bins.
    #[arg(long, value_enum, default_value = "steps")]
    mode: ModeArg,
    /// The speeds LO:HI:N (rpm of the reference) of `--mode steps`.
    #[arg(long, required_if_eq("mode", "steps"))]
    rpm: Option<String>,
    /// The speed bins of `--mode ramp`.
    #[arg(long, default_value_t = 40)]
    bins: usize,
    /// The orders cut, per revolution of the reference, as 2,4,0.5.
    #[arg(long)]
    orders: String,
    /// The drive whose speed is set (default: the first).
    #[arg(long)]
    drive: Option<String>,
    /// The DOF whose revolutions the orders count and whose speed is the rpm axis (default:
    /// the drive's).
    #[arg(long)]
    reference: Option<String>,
    /// Settled when the state changes from one excitation cycle to the next by less than
    /// this, relative to its range over the cycle.
    #[arg(long = "settle-tol", default_value_t = 1e-4)]
    settle_tol: f64,
    /// The longest settling per speed (s), after which it is measured anyway.
    #[arg(long = "settle-max", default_value_t = 30.0)]
    settle_max: f64,
    /// Excitation cycles measured per speed.
    #[arg(long = "measure-cycles", default_value_t = 10)]
    measure_cycles: u32,
    /// The shortest measured window per speed (s).
    #[arg(long = "measure-min", default_value_t = 1.0)]
    measure_min: f64,
    /// The CSV written, one row per speed or bin; standard output if omitted.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the run-up with every signal's order spectrum per row, as JSON (for
    /// `clunk plot --kind waterfall`).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// The run-up's modes on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ModeArg {
    /// Constant speeds, each settled and measured.
    Steps,
    /// The drive's ramp.
    Ramp,
}

/// `clunk runup`: the speeds with a progress bar, the CSV (and JSON), and a line on standard
/// error. A speed whose run failed is a row that says why; the others are written.
pub fn run(args: &RunupArgs) -> Result<(), Error> {
    let model = Valid::read(&args.model)?;
    let source = args.model.display().to_string();
    for (flag, path) in [("--out", &args.out), ("--json", &args.json)] {
        if let Some(p) = path {
            files::check_output(flag, p)?;
        }
    }
    let mode = match args.mode {
        ModeArg::Steps => {
            runup::Mode::Steps(runup::parse_speeds(args.rpm.as_deref().unwrap_or(""))?)
        }
        ModeArg::Ramp => runup::Mode::Ramp(args.bins),
    };
    let speeds = match &mode {
        runup::Mode::Steps(rpm) => rpm.len(),
        runup::Mode::Ramp(_) => 1,
    };
    let spec = runup::Spec {
        mode,
        drive: args.drive.clone(),
        reference: args.reference.clone(),
        orders: campbell::parse_orders(&args.orders)?,
        settle_tol: args.settle_tol,
        settle_max: args.settle_max,
        measure_cycles: args.measure_cycles,
        measure_min: args.measure_min,
    };
    let progress = indicatif::ProgressBar::new(speeds as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} speeds, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let result = runup::run(&model, &source, &spec, &|| progress.inc(1))?;
    progress.finish_and_clear();
    let (header, rows) = (result.header(), result.rows());
    crate::tables::write_table(args.out.as_deref(), &header, &rows)?;
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&result).expect("a run-up is plain JSON");
        files::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    let unsettled = result
        .rows
        .iter()
        .filter(|r| !r.settled && r.failure.is_none())
        .count();
    eprintln!(
        "{source}: {} rows in {:.2} s, {unsettled} not settled within --settle-max {} s, {} failed",
        result.rows.len(),
        started.elapsed().as_secs_f64(),
        spec.settle_max,
        result.failures(),
    );
    for r in result.rows.iter().filter(|r| r.failure.is_some()) {
        eprintln!(
            "  {} rpm: {}",
            r.rpm,
            r.failure.as_deref().unwrap_or_default()
        );
    }
    Ok(())
}
