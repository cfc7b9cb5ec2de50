//! `clunk simulate`: one model, one run, a time history and a summary.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use drivetrain::{Csv, Model, Outputs, RunError, Scheme, Simulation, Sink};
use serde::Serialize;

use clunk::files::{check_output, partial_path};
use clunk::settings::Overrides;
use clunk::summary::{Status, Summary};

use crate::progress::Progress;
use crate::{Failure, SchemeArg, SimulateArgs};

/// The command line's scheme as the file names it.
impl From<SchemeArg> for Scheme {
    fn from(s: SchemeArg) -> Self {
        match s {
            SchemeArg::AverageAcceleration => Scheme::AverageAcceleration,
            SchemeArg::LinearAcceleration => Scheme::LinearAcceleration,
            SchemeArg::Newmark => Scheme::Newmark,
            SchemeArg::GeneralizedAlpha => Scheme::GeneralizedAlpha,
            SchemeArg::Hht => Scheme::Hht,
        }
    }
}

/// The model file with the command line's overrides, validated and assembled once.
fn load(args: &SimulateArgs) -> Result<Simulation, Failure> {
    let source = args.model.display().to_string();
    let mut model = Model::read(&args.model).map_err(|e| Failure::Input(e.to_string()))?;
    let overrides = Overrides {
        dt: args.dt,
        t_end: args.t_end,
        scheme: args.scheme.map(Scheme::from),
        gamma: args.gamma,
        beta: args.beta,
        rho_inf: args.rho_inf,
        hht_alpha: args.hht_alpha,
        locate: args.no_locate.then_some(false),
        every: None,
        grid_only: args.grid_only,
    };
    // A flag is checked as a flag: its error names it, not the file's field it replaces.
    overrides
        .apply(&mut model, |key| format!("--{}", key.replace('_', "-")))
        .map_err(|i| Failure::Input(format!("{} {}: expected {}", i.path, i.found, i.expected)))?;
    Ok(Simulation::with_source(model, &source)?)
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), String> {
    let tmp = partial_path(path);
    let write = || -> std::io::Result<()> {
        let mut f = BufWriter::new(File::create(&tmp)?);
        serde_json::to_writer_pretty(&mut f, value)?;
        f.write_all(b"\n")?;
        f.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Opens the file `out` (named by the option `flag` in messages) for a run's output: a regular
/// file is written as `FILE.partial`, renamed when the run completes; a device or a pipe
/// (`/dev/null`, a FIFO) is written to as it is, there being no earlier file to protect.
fn open_output(out: &Path, flag: &str) -> Result<(Box<dyn Write>, Option<PathBuf>), Failure> {
    check_output(flag, out)?;
    if std::fs::metadata(out).is_ok_and(|m| !m.is_file()) {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(out)
            .map_err(|e| Failure::Run(format!("cannot open {}: {e}", out.display())))?;
        return Ok((Box::new(file), None));
    }
    let partial = partial_path(out);
    let file = File::create(&partial)
        .map_err(|e| Failure::Run(format!("cannot create {}: {e}", partial.display())))?;
    Ok((Box::new(file), Some(partial)))
}

pub fn run(args: &SimulateArgs) -> Result<(), Failure> {
    let mut sim = load(args)?;
    let model = sim.model().clone();
    let solver = &model.solver;
    for why in drivetrain::plausibility::warnings(&mut sim) {
        eprintln!("warning: {}: {why}", args.model.display());
    }
    if let Some(why) = sim.instability_warning() {
        eprintln!(
            "warning: {}: {}: {why}; the run will likely grow without bound",
            model.name,
            solver.scheme.name()
        );
    }
    let (sink, partial) = if model.output.every == 0 {
        (None, None)
    } else {
        match &args.out {
            Some(out) => {
                let (w, p) = open_output(out, "--out")?;
                (Some(w), p)
            }
            None => (
                Some(Box::new(std::io::stdout().lock()) as Box<dyn Write>),
                None,
            ),
        }
    };
    let mut history = sink.map(|w| Csv::new(BufWriter::with_capacity(1 << 16, w)));
    let (energy_sink, energy_partial) = match &args.energy {
        Some(path) => {
            let (sink, partial) = open_output(path, "--energy")?;
            (
                Some(Csv::new(BufWriter::with_capacity(1 << 16, sink))),
                partial,
            )
        }
        None => (None, None),
    };
    let mut energy = energy_sink;
    let mut progress = Progress::new();

    let started = Instant::now();
    let outputs = Outputs {
        history: history.as_mut().map(|w| w as &mut dyn Sink),
        energy: energy.as_mut().map(|w| w as &mut dyn Sink),
    };
    let outcome = sim.run(outputs, &mut progress);
    let wall = started.elapsed().as_secs_f64();
    progress.finish();
    drop((history, energy));

    let (rows, last_row_t) = (outcome.rows, outcome.last_row_t);
    // The highest frequency is worth an eigenproblem only for the summary.
    let omega_max = args
        .summary
        .is_some()
        .then(|| sim.stability().map(|s| s.omega_max))
        .flatten();
    let state = sim.state();
    let stats = sim.stats();
    let where_kept = |partial: &Option<PathBuf>| match (partial, last_row_t) {
        (Some(p), Some(t)) => format!(
            "; the time history up to t = {t} s ({rows} rows) is kept in {}",
            p.display()
        ),
        (Some(p), None) => format!("; no row was written ({} is empty)", p.display()),
        (None, Some(t)) => format!("; the time history up to t = {t} s ({rows} rows) was written"),
        (None, None) => String::new(),
    };
    // The time history on standard output whose reader closed the pipe (`| head`): the
    // reader has what it asked for, and the command ends quietly.
    let reader_left = args.out.is_none()
        && matches!(&outcome.result, Err(RunError::Write { source, .. })
            if source.kind() == std::io::ErrorKind::BrokenPipe);
    let failure = outcome
        .result
        .as_ref()
        .err()
        .filter(|_| !reader_left)
        .map(|e| match e {
            RunError::Write { .. } => format!(
                "{}: {e} at t = {} s{}",
                model.name,
                state.t,
                where_kept(&partial)
            ),
            RunError::Stopped { .. } => format!("{}: {e}", model.name),
            _ => format!("{}: {e}{}", model.name, where_kept(&partial)),
        });
    let status = if failure.is_some() {
        Status::Failed
    } else if reader_left {
        Status::Stopped
    } else {
        Status::Completed
    };
    let summary = Summary::of(&sim, status, failure.clone(), wall, rows, omega_max);
    if let Some(path) = &args.summary {
        write_json(path, &summary).map_err(Failure::Run)?;
    }
    if let Some(msg) = failure {
        return Err(Failure::Run(msg));
    }
    if reader_left {
        return Ok(());
    }
    // Only now do the complete files replace any earlier ones of the same names.
    for (partial, out) in [(&partial, &args.out), (&energy_partial, &args.energy)] {
        if let (Some(partial), Some(out)) = (partial, out) {
            std::fs::rename(partial, out).map_err(|e| {
                Failure::Run(format!(
                    "cannot move {} to {}: {e}",
                    partial.display(),
                    out.display()
                ))
            })?;
        }
    }
    let mut line = format!(
        "{}: {} to t = {} s in {wall:.3} s, {} Newton iterations (at most {} in a step)",
        model.name,
        match sim.grid() {
            None => format!(
                "{} adaptive steps ({} rejected)",
                stats.steps, stats.rejected
            ),
            Some(grid) => format!("{} steps of {} s", grid.steps(), solver.dt),
        },
        state.t,
        stats.iterations,
        stats.max_iterations
    );
    for m in sim.report() {
        let first = m
            .first_contact_time
            .map_or_else(|| "never".to_owned(), |t| format!("at {t} s"));
        line.push_str(&format!(
            "; {}: first contact {first}, {} impacts, max force {:.4e} N",
            m.name, m.impacts, m.max_force
        ));
    }
    eprintln!("{line}");
    match args.report.as_deref() {
        None => {}
        Some(path) if path == Path::new("-") => eprint!("{}", clunk::report::table(sim.report())),
        Some(path) => std::fs::write(path, clunk::report::table(sim.report())).map_err(|e| {
            Failure::Input(format!(
                "--report {}: cannot write the report: {e}",
                path.display()
            ))
        })?,
    }
    Ok(())
}
