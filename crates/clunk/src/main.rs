//! `clunk`: simulate the torsional dynamics of geared drivetrains with backlash.
//!
//! Exit codes: 0 success, 1 the simulation (or writing its output) failed, 2 bad input or usage.

mod error;
mod files;
mod frequency;
mod orbits;
mod package;
mod plot;
mod progress;
mod runup;
mod simulate;
mod tables;

use std::path::PathBuf;
use std::process::ExitCode;

use analysis::{study, sweep, threshold};

use clap::{Parser, Subcommand, ValueEnum};
pub use error::Error;

/// Simulate geared drivetrains with backlash: clunk and rattle.
#[derive(Parser, Debug)]
#[command(name = "clunk", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Integrate a model and write its time history (CSV) and a summary (JSON).
    Simulate(SimulateArgs),
    /// Find the value of one model number at which a criterion on the impact report changes,
    /// by bisection.
    Threshold(ThresholdArgs),
    /// Run a grid of parameter values in parallel; one CSV row of impact-report totals per run.
    Sweep(SweepArgs),
    /// Draw a design of experiments over tolerances (Latin hypercube, Sobol, Monte Carlo or
    /// Saltelli's design for Sobol indices) into a samples CSV for `sweep --samples`.
    Sample(SampleArgs),
    /// Join the shards of a sweep, checking that no run is missing or duplicated.
    Merge(MergeArgs),
    /// Draw a figure (SVG or PNG) from a time history, energy or sweep CSV.
    Plot(PlotArgs),
    /// Natural frequencies, damping ratios and mode shapes in each contact regime.
    Modes(frequency::ModesArgs),
    /// The steady-state response to a harmonic load stepped through frequency (up, down or
    /// both), with its rattle regimes and the jumps between branches.
    Frf(frequency::FrfArgs),
    /// The branches of periodic orbits under a harmonic load over a frequency range, stable
    /// and unstable, by shooting and pseudo-arclength continuation, with their Floquet
    /// multipliers and bifurcations (folds, period doublings, Neimark-Sacker, grazing).
    Orbits(orbits::OrbitsArgs),
    /// A driveline across its speed range: the amplitudes of engine orders and the rattle
    /// metrics at each of a set of constant speeds, or along a ramp of its drive.
    Runup(runup::RunupArgs),
    /// Package a model as an FMI co-simulation unit (FMU) for Simulink, Modelica tools and
    /// Python.
    Fmu(FmuArgs),
    /// Print the JSON Schema of the model file, for an editor to check and complete models
    /// as they are written.
    Schema(SchemaArgs),
}

/// Arguments of `clunk schema`.
#[derive(clap::Args, Debug)]
struct SchemaArgs {
    /// The schema file written (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Arguments of `clunk fmu`.
#[derive(clap::Args, Debug)]
struct FmuArgs {
    /// The model file.
    model: PathBuf,
    /// The FMU file written.
    #[arg(long)]
    out: PathBuf,
    /// The FMI version: 2 (2.0, read by every importing tool) or 3 (3.0).
    #[arg(long, default_value = "2", value_parser = ["2", "3"])]
    fmi: String,
    /// A DOF that gets an input load `<dof>.load` (N m or N), added to its loads from the
    /// file; repeat for more.
    #[arg(long = "input")]
    inputs: Vec<String>,
    /// An output exposed (`mesh.delta`, `gear_in.v`, `mesh.impacts`); repeat for more
    /// (default: all).
    #[arg(long = "output")]
    outputs: Vec<String>,
    /// The FMU's shared library (default: libclunk_fmi.so next to this program).
    #[arg(long)]
    library: Option<PathBuf>,
}

/// Arguments of `clunk simulate`.
#[derive(clap::Args, Debug)]
struct SimulateArgs {
    /// The model file (JSON, see docs/model-format.md).
    model: PathBuf,
    /// Time history CSV; standard output if omitted.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Summary JSON: run statistics, contact events per mesh and the energy balance.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Energy account CSV (J): kinetic, elastic, dissipated, external work and the balance
    /// residual, at the time history's points.
    #[arg(long)]
    energy: Option<PathBuf>,
    /// Override solver.dt (s).
    #[arg(long, allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Override solver.t_end (s).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    t_end: Option<f64>,
    /// Override solver.scheme (either spelling: `linear-acceleration` or `linear_acceleration`).
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    /// gamma, with `--scheme newmark`.
    #[arg(long, allow_hyphen_values = true)]
    gamma: Option<f64>,
    /// beta, with `--scheme newmark`.
    #[arg(long, allow_hyphen_values = true)]
    beta: Option<f64>,
    /// The high-frequency spectral radius in [0, 1], with `--scheme generalized-alpha`.
    #[arg(long = "rho-inf", allow_hyphen_values = true)]
    rho_inf: Option<f64>,
    /// alpha in [-1/3, 0], with `--scheme hht`.
    #[arg(long = "hht-alpha", allow_hyphen_values = true)]
    hht_alpha: Option<f64>,
    /// Switch contact states at step ends only (solver.locate_events = false).
    #[arg(long)]
    no_locate: bool,
    /// Run even when the scheme is unstable at the step (linear acceleration past
    /// omega_max dt = 2 sqrt(3)), which is otherwise refused with exit 1 before the first step;
    /// the run still stops as unstable once its stored energy runs away.
    #[arg(long)]
    allow_unstable: bool,
    /// Write grid points only, no rows at located contact events (output.events = false): a
    /// uniformly sampled time history, for an FFT.
    #[arg(long)]
    grid_only: bool,
    /// Print the impact report (per mesh totals and every contact episode) to standard error,
    /// or to FILE: never into the time history on standard output.
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    report: Option<PathBuf>,
    /// Save the run's state to FILE as it goes (atomically: a killed run leaves the last whole
    /// checkpoint), every `--checkpoint-every` seconds of model time.
    #[arg(long, value_name = "FILE", requires = "checkpoint_every")]
    checkpoint: Option<PathBuf>,
    /// Model time between two checkpoints (s): one at the first step end at or after each
    /// multiple.
    #[arg(
        long = "checkpoint-every",
        value_name = "S",
        requires = "checkpoint",
        allow_hyphen_values = true
    )]
    checkpoint_every: Option<f64>,
    /// Continue the run saved in the checkpoint FILE (the same model file and options): the
    /// killed run's `--out` file is cut back to the checkpoint's rows and appended to, a new
    /// one receives the rows after it; `--summary` covers the whole run.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
}

/// Arguments of `clunk threshold`.
#[derive(clap::Args, Debug)]
struct ThresholdArgs {
    /// The model file.
    model: PathBuf,
    /// The number varied, by its path in the model file (e.g. `loads[0].signal.values[1]`).
    #[arg(long)]
    param: study::ParamPath,
    /// The interval searched: the criterion must differ at its ends.
    #[arg(long, required = true, num_args = 2, value_names = ["LO", "HI"], allow_hyphen_values = true)]
    range: Vec<f64>,
    /// What changes: METRIC OP VALUE with METRIC one of impacts, drive_impacts, back_impacts,
    /// separations, max_impact_velocity (m/s), max_force (N), impact_energy (J), e.g.
    /// `back_impacts>=1`.
    #[arg(long)]
    criterion: study::Criterion,
    /// The mesh looked at (default: all, counts summed and maxima over meshes).
    #[arg(long)]
    mesh: Option<String>,
    /// Width of the final bracket, in the parameter's unit (default: 1e-3 of the range).
    #[arg(long)]
    tol: Option<f64>,
    /// Print the result as JSON, with every run.
    #[arg(long)]
    json: bool,
}

/// Arguments of `clunk sweep`.
#[derive(clap::Args, Debug)]
struct SweepArgs {
    /// The model file.
    model: PathBuf,
    /// A number varied: PATH=LO:HI:N, N evenly spaced values; repeat for a grid (the first
    /// varies slowest).
    #[arg(
        long = "param",
        allow_hyphen_values = true,
        required_unless_present = "samples",
        conflicts_with = "samples"
    )]
    params: Vec<sweep::Axis>,
    /// Run the samples of a design (clunk sample) instead of a grid: one run per row, run k
    /// being sample k.
    #[arg(long)]
    samples: Option<PathBuf>,
    /// The results CSV.
    #[arg(long)]
    out: PathBuf,
    /// Runs in parallel (default: the cores available).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only the runs whose index is I modulo N (0 <= I < N), for job arrays.
    #[arg(long)]
    shard: Option<sweep::Shard>,
    /// The mesh reported (default: all, counts summed and maxima over meshes).
    #[arg(long)]
    mesh: Option<String>,
}

/// Arguments of `clunk sample`.
#[derive(clap::Args, Debug)]
struct SampleArgs {
    /// The model file, whose numbers the paths must lead to.
    model: PathBuf,
    /// A tolerance: PATH=DIST, DIST one of uniform(lo,hi), loguniform(lo,hi),
    /// normal(mean,sd), truncnormal(mean,sd,lo,hi), in the unit of the number; repeat for more.
    #[arg(long = "param", required = true, allow_hyphen_values = true)]
    params: Vec<analysis::design::Param>,
    /// Rows (lhs, sobol, random), or the base size N of saltelli (N (D + 2) rows).
    #[arg(long)]
    n: usize,
    /// How the points are placed.
    #[arg(long, default_value = "lhs", value_parser = ["lhs", "sobol", "random", "saltelli"])]
    method: String,
    /// The seed: the same seed, method and parameters give the same file on every machine.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// PATH1,PATH2=RHO: the correlation of two tolerances' normal scores (a Gaussian copula;
    /// rank reordering for lhs, which keeps its strata); repeat for more.
    #[arg(long, allow_hyphen_values = true)]
    correlate: Vec<String>,
    /// The samples CSV: a sample column (0-based) and one column per path.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `clunk merge`.
#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// The shards' CSV files.
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// The merged CSV.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `clunk plot`.
#[derive(clap::Args, Debug)]
struct PlotArgs {
    /// A CSV written by clunk: a time history (simulate --out), an energy account
    /// (simulate --energy), a sweep (sweep --out), a frequency response (frf --out), a
    /// run-up (runup --out) or branches of orbits (orbits --out); the JSON of
    /// `modes --campbell`, `runup --json` or `orbits --json`.
    result: PathBuf,
    /// The figure: `.svg` or `.png`.
    #[arg(long)]
    out: PathBuf,
    /// What to draw (default: sweep for a sweep file, frf for a frequency response, else
    /// history).
    #[arg(long, value_enum)]
    kind: Option<PlotKind>,
    /// The columns drawn, one panel each (phase: the DOFs).
    #[arg(long, num_args = 1.., value_delimiter = ',')]
    columns: Vec<String>,
    /// Vertical lines at these parameter values (sweep), e.g. a threshold.
    #[arg(long, allow_hyphen_values = true)]
    mark: Vec<f64>,
    /// History: the mesh whose contact state shades the DOFs' panels (default: the first);
    /// only its delta and force panels are drawn by default. Each mesh's own panels are
    /// shaded with its own contact state.
    #[arg(long)]
    mesh: Option<String>,
    /// Spectrum: mark the natural frequencies of this `clunk modes --json` file, every
    /// regime's, labelled by regime and numbered as `clunk modes` numbers them.
    #[arg(long)]
    modes: Option<PathBuf>,
    /// A logarithmic x axis (the points at x <= 0 left out).
    #[arg(long)]
    log_x: bool,
    /// A logarithmic y axis (the points at y <= 0 left out).
    #[arg(long)]
    log_y: bool,
    /// Spectrum and frf: amplitudes in dB re 1 unit of the quantity, 20 log10(|y| / 1 unit).
    #[arg(long)]
    db: bool,
    /// The model file that wrote a time history: its columns are then labelled in its own
    /// units, m, m/s and N on a DOF that slides (default: every DOF taken to turn, rad and
    /// N m).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Order-cut and rattle: a second run-up CSV drawn dashed over the first, each curve
    /// labelled with its file's name (a design against its baseline). Orbits: a clunk frf
    /// CSV whose stepped-sine points are drawn over the branches.
    #[arg(long = "with", value_name = "CSV")]
    with: Option<PathBuf>,
    /// History, phase, contact and spectrum: only the rows with T0 <= t <= T1 (s).
    #[arg(long, value_name = "T0:T1", allow_hyphen_values = true)]
    window: Option<String>,
}

/// The kinds of figure.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum PlotKind {
    /// Columns against time, shaded with the contact state of each column's mesh.
    History,
    /// Velocity against displacement per DOF.
    Phase,
    /// Contact state (-1, 0, +1) against time per mesh.
    Contact,
    /// Impact-report totals against the first swept parameter.
    Sweep,
    /// Impact-report totals of a sweep of samples (sweep --samples) against each parameter,
    /// as points.
    Scatter,
    /// A frequency response (clunk frf): amplitudes against frequency, both sweeps, the rattle
    /// regimes shaded.
    Frf,
    /// A frequency response's Poincaré points of delta against frequency.
    Bifurcation,
    /// The rattle regime over frequency and the number varied (clunk frf --param).
    RegimeMap,
    /// Amplitude spectra of time-history columns (grid rows only, Hann window).
    Spectrum,
    /// The Campbell diagram of a modal report (clunk modes --json --campbell): natural
    /// frequencies and order lines against rpm.
    Campbell,
    /// A run-up's order amplitudes against rpm (clunk runup), one panel per signal.
    OrderCut,
    /// A run-up's rattle metrics against rpm, a curve per mesh.
    Rattle,
    /// One signal's order spectrum over rpm as a colour map, with the order lines (clunk
    /// runup --json).
    Waterfall,
    /// The branches of clunk orbits against frequency: stable parts solid, unstable dashed,
    /// the bifurcations marked, a clunk frf CSV's points over them with --with.
    Orbits,
    /// The Floquet multipliers of clunk orbits --json in the complex plane, with the unit
    /// circle.
    Multipliers,
}

/// The schemes of `solver.scheme`, in the command line's spelling or the file's.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum SchemeArg {
    /// gamma = 1/2, beta = 1/4.
    #[value(alias = "average_acceleration")]
    AverageAcceleration,
    /// gamma = 1/2, beta = 1/6.
    #[value(alias = "linear_acceleration")]
    LinearAcceleration,
    /// gamma and beta given (`--gamma`, `--beta`).
    Newmark,
    /// Chung-Hulbert generalized-alpha (`--rho-inf`).
    #[value(alias = "generalized_alpha")]
    GeneralizedAlpha,
    /// Hilber-Hughes-Taylor (`--hht-alpha`).
    Hht,
}

/// Writes `text` to standard output; a reader that closed the pipe (`| head`) ends the
/// command quietly instead of failing it.
fn print_out(text: &str) -> Result<(), Error> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Error::Stdout(e)),
        _ => Ok(()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Threshold(args) => run_threshold(&args),
        Command::Sweep(args) => run_sweep(&args),
        Command::Sample(args) => run_sample(&args),
        Command::Merge(args) => run_merge(&args),
        Command::Plot(args) => plot::run(&args),
        Command::Fmu(args) => run_fmu(&args),
        Command::Modes(args) => frequency::run_modes(&args),
        Command::Frf(args) => frequency::run_frf(&args),
        Command::Runup(args) => runup::run(&args),
        Command::Orbits(args) => orbits::run(&args),
        Command::Schema(args) => run_schema(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {failure}");
            ExitCode::from(failure.exit_code())
        }
    }
}

/// `clunk threshold`: the search, printed as a sentence or as JSON.
fn run_threshold(args: &ThresholdArgs) -> Result<(), Error> {
    let base = study::Base::read(&args.model)?;
    let search = threshold::Search {
        param: args.param.clone(),
        range: (args.range[0], args.range[1]),
        criterion: args.criterion,
        mesh: args.mesh.clone(),
        tol: args.tol,
    };
    let found = threshold::search(&base, &search)?;
    if args.json {
        let text = serde_json::to_string_pretty(&found).expect("a search is plain JSON");
        print_out(&format!("{text}\n"))
    } else {
        let side = |holds: bool| if holds { "holds" } else { "does not hold" };
        let [a, b] = found.bracket;
        print_out(&format!(
            "{}: {} {} above and {} below {} = {} (bracket [{a}, {b}], {} runs)\n",
            found.model,
            found.criterion,
            side(found.holds_above),
            side(!found.holds_above),
            found.param,
            found.threshold,
            found.runs
        ))
    }
}

/// `clunk sweep`: the grid (or a shard) run with a progress bar, written as CSV.
fn run_sweep(args: &SweepArgs) -> Result<(), Error> {
    let base = study::Base::read(&args.model)?;
    let points = match &args.samples {
        Some(path) => {
            let (params, values) = tables::read_samples(path)?;
            sweep::Points::Samples { params, values }
        }
        None => sweep::Points::Grid(args.params.clone()),
    };
    let spec = sweep::Sweep {
        points,
        jobs: args.jobs,
        shard: args.shard,
        mesh: args.mesh.clone(),
    };
    let shard = spec.shard();
    let progress = indicatif::ProgressBar::new(spec.mine()?.len() as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let table = sweep::run(&base, &spec, &|| progress.inc(1))?;
    progress.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    tables::write_csv(&args.out, &table.header, &table.rows)?;
    eprintln!(
        "{}: {} of {} runs (shard {}/{}) in {wall:.2} s on {} threads, {} failed; wrote {}",
        base.source,
        table.rows.len(),
        table.runs,
        shard.index,
        shard.count,
        table.jobs,
        table.failed,
        args.out.display()
    );
    Ok(())
}

/// `clunk sample`: the design drawn and written, its values in shortest round-trip form.
fn run_sample(args: &SampleArgs) -> Result<(), Error> {
    use analysis::design::{Design, Method};
    let base = study::Base::read(&args.model)?;
    let method: Method = args.method.parse()?;
    let design = Design::new(
        args.params.clone(),
        method,
        args.n,
        args.seed,
        &args.correlate,
    )?;
    design.check_paths(&base)?;
    for warning in design.warnings() {
        eprintln!("warning: --n {}: {warning}", args.n);
    }
    let rows = design.table();
    tables::write_csv(&args.out, &design.header(), &rows)?;
    eprintln!(
        "{}: {} samples ({} over {} parameters, seed {}); wrote {}",
        base.source,
        rows.len(),
        method.name(),
        design.params.len(),
        args.seed,
        args.out.display()
    );
    Ok(())
}

/// `clunk merge`: the shards joined and written.
fn run_merge(args: &MergeArgs) -> Result<(), Error> {
    let (header, rows) = tables::merge(&args.shards)?;
    tables::write_csv(&args.out, &header, &rows)?;
    eprintln!(
        "merged {} shards, {} runs, into {}",
        args.shards.len(),
        rows.len(),
        args.out.display()
    );
    Ok(())
}

/// `clunk schema`: the model file's JSON Schema, to a file or standard output.
fn run_schema(args: &SchemaArgs) -> Result<(), Error> {
    let mut text = serde_json::to_string_pretty(&drivetrain::Model::schema())
        .expect("a schema is always JSON");
    text.push('\n');
    match &args.out {
        Some(out) => {
            files::check_output("--out", out)?;
            files::write_atomic(out, text.as_bytes())
        }
        None => print_out(&text),
    }
}

/// `clunk fmu`: the model packaged with the shared library found next to this program.
fn run_fmu(args: &FmuArgs) -> Result<(), Error> {
    use analysis::fmu;
    let model = drivetrain::Valid::read(&args.model)?;
    let library = match &args.library {
        Some(path) => path.clone(),
        None => std::env::current_exe()
            .map_err(Error::Locate)?
            .with_file_name("libclunk_fmi.so"),
    };
    let version = if args.fmi == "3" {
        fmu::Version::Fmi3
    } else {
        fmu::Version::Fmi2
    };
    let interface = fmu::Interface {
        inputs: args.inputs.clone(),
        outputs: args.outputs.clone(),
    };
    let packaged = package::package(&model, &interface, version, &library, &args.out)?;
    let count = |c: fmu::Causality| {
        packaged
            .variables
            .iter()
            .filter(|v| v.causality == c)
            .count()
    };
    eprintln!(
        "{}: FMI {} co-simulation unit {} ({} outputs, {} inputs, {} parameters), model \
         identifier {}",
        model.name,
        if version == fmu::Version::Fmi3 {
            "3.0"
        } else {
            "2.0"
        },
        args.out.display(),
        count(fmu::Causality::Output),
        count(fmu::Causality::Input),
        count(fmu::Causality::Parameter),
        packaged.identifier
    );
    Ok(())
}
