//! `clunk simulate`: one model, one run, a time history and a summary.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use drivetrain::{
    Checkpoint, Checkpoints, Csv, Model, Outcome, Outputs, RunError, Scheme, Simulation, Sink,
    Written,
};
use serde::Serialize;

use crate::files::{check_output, partial_path};
use analysis::settings::Overrides;
use analysis::summary::{Status, Summary};

use crate::progress::Progress;
use crate::{Error, SchemeArg, SimulateArgs};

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
fn load(args: &SimulateArgs) -> Result<Simulation, Error> {
    let source = args.model.display().to_string();
    let mut model = Model::read(&args.model)?;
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
        .map_err(|i| analysis::Failure::Flag {
            flag: i.path,
            value: i.found,
            expected: i.expected,
        })?;
    Ok(Simulation::with_source(model, &source)?)
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), Error> {
    let tmp = partial_path(path);
    let write = || -> std::io::Result<()> {
        let mut f = BufWriter::new(File::create(&tmp)?);
        serde_json::to_writer_pretty(&mut f, value)?;
        f.write_all(b"\n")?;
        f.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(Error::io("write", path))
}

/// Opens the file `out` (named by the option `flag` in messages) for a run's output: a regular
/// file is written as `FILE.partial`, renamed when the run completes; a device or a pipe
/// (`/dev/null`, a FIFO) is written to as it is, there being no earlier file to protect.
fn open_output(out: &Path, flag: &'static str) -> Result<(Box<dyn Write>, Option<PathBuf>), Error> {
    check_output(flag, out)?;
    if std::fs::metadata(out).is_ok_and(|m| !m.is_file()) {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(out)
            .map_err(Error::io("open", out))?;
        return Ok((Box::new(file), None));
    }
    let partial = partial_path(out);
    let file = File::create(&partial).map_err(Error::io("create", &partial))?;
    Ok((Box::new(file), Some(partial)))
}

/// One CSV output of a run: the writer, the `.partial` file it fills (renamed to the file
/// named when the run completes), and whether it goes on from rows already in the file.
struct Output {
    csv: Option<Csv<BufWriter<Box<dyn Write>>>>,
    partial: Option<PathBuf>,
    append: bool,
}

impl Output {
    fn none() -> Self {
        Self {
            csv: None,
            partial: None,
            append: false,
        }
    }

    fn new(w: Box<dyn Write>, partial: Option<PathBuf>, append: bool) -> Self {
        Self {
            csv: Some(Csv::new(BufWriter::with_capacity(1 << 16, w))),
            partial,
            append,
        }
    }

    /// The output to `out` (`flag` names it): a new file, or, for a run resumed with `rows`
    /// rows already written (the last at `last_t`), the interrupted run's file (`OUT.partial`,
    /// else `OUT`) cut back to those rows and appended to.
    fn open(
        out: &Path,
        flag: &'static str,
        resumed: Option<(u64, Option<f64>)>,
    ) -> Result<Self, Error> {
        let Some((rows, last_t)) = resumed else {
            let (w, partial) = open_output(out, flag)?;
            return Ok(Self::new(w, partial, false));
        };
        check_output(flag, out)?;
        let partial = partial_path(out);
        let found = [&partial, out].into_iter().find(|p| p.is_file());
        let Some(found) = found else {
            let (w, partial) = open_output(out, flag)?;
            return Ok(Self::new(w, partial, false));
        };
        // Checked before anything moves: a file that is not the checkpointed run's output is
        // left as it was.
        let kept = kept_bytes(found, flag, rows, last_t)?;
        if found == out {
            std::fs::rename(out, &partial).map_err(Error::moving(out, &partial))?;
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&partial)
            .map_err(Error::io("open", &partial))?;
        file.set_len(kept)
            .map_err(Error::io("cut back", &partial))?;
        Ok(Self::new(Box::new(file), Some(partial), true))
    }

    fn sink(&mut self) -> Option<&mut dyn Sink> {
        self.csv.as_mut().map(|w| w as &mut dyn Sink)
    }
}

/// The length in bytes of the CSV file `path`'s header and first `rows` rows, checking that it
/// has them and that the last is at `last_t` (s) when that is known: the rows a checkpoint
/// counts, which the resumed run keeps.
fn kept_bytes(
    path: &Path,
    flag: &'static str,
    rows: u64,
    last_t: Option<f64>,
) -> Result<u64, Error> {
    let unreadable = |e| Error::io("read", path)(e);
    let mismatch = |why: String| Error::Content {
        flag: Some(flag),
        path: path.to_path_buf(),
        why,
    };
    let mut reader = BufReader::new(File::open(path).map_err(unreadable)?);
    let mut line = Vec::new();
    let mut kept = 0u64;
    for i in 0..=rows {
        line.clear();
        let n = reader.read_until(b'\n', &mut line).map_err(unreadable)?;
        if n == 0 || line.last() != Some(&b'\n') {
            return Err(mismatch(format!(
                "holds {} complete rows, fewer than the {rows} the checkpoint counts: it is not \
                 the output of the run checkpointed (name a new file, or remove it)",
                i.saturating_sub(1)
            )));
        }
        kept += n as u64;
    }
    if let (Some(t), true) = (last_t, rows > 0) {
        let text = String::from_utf8_lossy(&line);
        let found = text
            .split(',')
            .next()
            .and_then(|x| x.trim().parse::<f64>().ok());
        if found != Some(t) {
            return Err(mismatch(format!(
                "row {rows} is at t = {} s where the checkpoint's last row is at t = {t} s: it \
                 is not the output of the run checkpointed (name a new file, or remove it)",
                found.map_or_else(|| "?".to_owned(), |x| x.to_string())
            )));
        }
    }
    Ok(kept)
}

/// Writes a checkpoint atomically: to `FILE.partial`, synced, then renamed over `FILE`, so that
/// a process killed at any moment leaves the last complete checkpoint.
fn write_checkpoint(path: &Path, checkpoint: &Checkpoint) -> std::io::Result<()> {
    let tmp = partial_path(path);
    let mut file = File::create(&tmp)?;
    file.write_all(&checkpoint.to_bytes())?;
    file.sync_all()?;
    std::fs::rename(&tmp, path)
}

/// The checkpoint file and the model time between two checkpoints (s), checked.
fn checkpoint_plan(args: &SimulateArgs) -> Result<Option<(&Path, f64)>, Error> {
    let (Some(path), Some(every)) = (args.checkpoint.as_deref(), args.checkpoint_every) else {
        return Ok(None);
    };
    if !(every.is_finite() && every > 0.0) {
        return Err(analysis::Failure::Flag {
            flag: "--checkpoint-every".to_owned(),
            value: every.to_string(),
            expected: "a positive, finite time in s".into(),
        }
        .into());
    }
    check_output("--checkpoint", path)?;
    Ok(Some((path, every)))
}

/// Restores `sim` from the checkpoint file `path`.
fn resume(sim: &mut Simulation, path: &Path) -> Result<Checkpoint, Error> {
    let refused = |source| Error::Resume {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::read(path).map_err(|source| Error::Unreadable {
        flag: "--resume",
        path: path.to_path_buf(),
        source,
    })?;
    let checkpoint = Checkpoint::from_bytes(&bytes).map_err(refused)?;
    sim.restore_checkpoint(&checkpoint).map_err(refused)?;
    if sim.ended() {
        return Err(Error::Ended {
            path: path.to_path_buf(),
        });
    }
    Ok(checkpoint)
}

/// Warns of what the model looks like it will do wrong; a step past the scheme's limit only
/// when the run is let go ahead (otherwise the refusal says it).
fn warn(sim: &mut Simulation, args: &SimulateArgs) {
    for w in drivetrain::plausibility::warnings(sim) {
        if w.code != "unstable_scheme" || args.allow_unstable {
            eprintln!("warning: {}: {w}", args.model.display());
        }
    }
}

/// The time history's and the energy account's outputs, resumed from `written` if given.
fn open_outputs(
    args: &SimulateArgs,
    sim: &Simulation,
    written: Option<Written>,
) -> Result<(Output, Output), Error> {
    let history = if sim.model().output.every == 0 {
        Output::none()
    } else {
        match &args.out {
            Some(out) => Output::open(out, "--out", written.map(|w| (w.history, w.last_t)))?,
            None => Output::new(Box::new(std::io::stdout().lock()), None, false),
        }
    };
    let energy = match &args.energy {
        Some(path) => Output::open(path, "--energy", written.map(|w| (w.energy, None)))?,
        None => Output::none(),
    };
    Ok((history, energy))
}

pub fn run(args: &SimulateArgs) -> Result<(), Error> {
    let mut sim = load(args)?;
    let plan = checkpoint_plan(args)?;
    warn(&mut sim, args);
    sim.allow_unstable(args.allow_unstable);
    if args.resume.is_none() && !args.allow_unstable && sim.instability_warning().is_some() {
        // Refused before any output is opened: the run says why and writes the summary.
        let outcome = sim.run(Outputs::default(), ());
        return conclude(args, &mut sim, &outcome, &[None, None], 0.0);
    }
    let written = match &args.resume {
        Some(path) => Some(resume(&mut sim, path)?.snapshot.written),
        None => None,
    };
    let (mut history, mut energy) = open_outputs(args, &sim, written)?;
    let mut progress = Progress::new(sim.model().solver.t_end);
    let started = Instant::now();
    let (append_history, append_energy) = (history.append, energy.append);
    let outputs = Outputs {
        history: history.sink(),
        energy: energy.sink(),
        append_history,
        append_energy,
    };
    let mut save = |c: &Checkpoint| plan.map_or(Ok(()), |(path, _)| write_checkpoint(path, c));
    let checkpoints = plan.map(|(_, every)| Checkpoints {
        every,
        save: &mut save,
    });
    let outcome = sim.run_with(outputs, &mut progress, checkpoints);
    let wall = started.elapsed().as_secs_f64();
    progress.finish();
    let partials = [history.partial.take(), energy.partial.take()];
    drop((history, energy));
    conclude(args, &mut sim, &outcome, &partials, wall)
}

/// What the run that ended in `outcome` leaves: the summary, the files renamed to their
/// names, the summary line and the report, or the failure with where its rows are kept.
fn conclude(
    args: &SimulateArgs,
    sim: &mut Simulation,
    outcome: &Outcome,
    partials: &[Option<PathBuf>; 2],
    wall: f64,
) -> Result<(), Error> {
    let rows = outcome.rows;
    // The highest frequency is worth an eigenproblem only for the summary.
    let omega_max = args
        .summary
        .is_some()
        .then(|| sim.stability().map(|s| s.omega_max))
        .flatten();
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
        .map(|e| failure_message(sim, e, outcome, partials[0].as_deref()));
    let status = if failure.is_some() {
        Status::Failed
    } else if reader_left {
        Status::Stopped
    } else {
        Status::Completed
    };
    let summary = Summary::of(sim, status, failure.clone(), wall, rows, omega_max);
    if let Some(path) = &args.summary {
        write_json(path, &summary)?;
    }
    if let Some(msg) = failure {
        return Err(Error::Stopped(msg));
    }
    if reader_left {
        return Ok(());
    }
    // Only now do the complete files replace any earlier ones of the same names.
    for (partial, out) in partials.iter().zip([&args.out, &args.energy]) {
        if let (Some(partial), Some(out)) = (partial, out) {
            std::fs::rename(partial, out).map_err(Error::moving(partial, out))?;
        }
    }
    eprintln!("{}", summary_line(sim, wall));
    match args.report.as_deref() {
        None => {}
        Some(path) if path == Path::new("-") => {
            eprint!("{}", analysis::report::table(sim.report()))
        }
        Some(path) => std::fs::write(path, analysis::report::table(sim.report()))
            .map_err(Error::io("write the report to", path))?,
    }
    Ok(())
}

/// What a failed run says: the error, with where the time history up to it is kept.
fn failure_message(
    sim: &Simulation,
    e: &RunError,
    outcome: &Outcome,
    partial: Option<&Path>,
) -> String {
    let name = &sim.model().name;
    let (rows, last_row_t) = (outcome.rows, outcome.last_row_t);
    let kept = match (partial, last_row_t) {
        (Some(p), Some(t)) => format!(
            "; the time history up to t = {t} s ({rows} rows) is kept in {}",
            p.display()
        ),
        (Some(p), None) => format!("; no row was written ({} is empty)", p.display()),
        (None, Some(t)) => format!("; the time history up to t = {t} s ({rows} rows) was written"),
        (None, None) => String::new(),
    };
    match e {
        RunError::Write { .. } => format!("{name}: {e} at t = {} s{kept}", sim.state().t),
        RunError::Stopped { .. } => format!("{name}: {e}"),
        RunError::UnstableScheme { .. } => format!("{name}: {e}; --allow-unstable runs it anyway"),
        _ => format!("{name}: {e}{kept}"),
    }
}

/// The line a completed run prints: its steps, time, Newton iterations and each mesh's first
/// contact, impacts and largest force.
fn summary_line(sim: &Simulation, wall: f64) -> String {
    let model = sim.model();
    let stats = sim.stats();
    // The iterations count every solve: the steps that land on events and breakpoints, and
    // the trial steps of the event searches, besides the grid's.
    let mut line = format!(
        "{}: {} to t = {} s in {wall:.3} s, {} Newton iterations, event searches included (at \
         most {} in a step)",
        model.name,
        match sim.grid() {
            None => format!(
                "{} adaptive steps ({} rejected)",
                stats.steps, stats.rejected
            ),
            Some(grid) if stats.steps > grid.steps() => format!(
                "{} steps of {} s and {} landings on events",
                grid.steps(),
                model.solver.dt,
                stats.steps - grid.steps()
            ),
            Some(grid) => format!("{} steps of {} s", grid.steps(), model.solver.dt),
        },
        sim.state().t,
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
    line
}
