//! `clunk modes` and `clunk frf`: arguments and printing over `analysis::modes` and `analysis::frf`.

use std::path::PathBuf;

use analysis::{Failure, frf, modes, sweep};
use clap::ValueEnum;

use crate::files;
use drivetrain::Model;

use crate::print_out;

/// Arguments of `clunk modes`.
#[derive(clap::Args, Debug)]
pub struct ModesArgs {
    /// The model file.
    model: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// A contact regime to analyse instead of the default ones, as `mesh=+1,mesh2=0` (+1 drive
    /// flank, 0 in the clearance, -1 back flank; meshes not named are on the drive flank);
    /// repeat for more.
    #[arg(long = "regime", allow_hyphen_values = true)]
    regimes: Vec<String>,
}

/// Arguments of `clunk frf`.
#[derive(clap::Args, Debug)]
pub struct FrfArgs {
    /// The model file.
    model: PathBuf,
    /// The harmonic load whose frequency is stepped: its index in `loads`.
    #[arg(long)]
    load: usize,
    /// The frequencies LO:HI:N (Hz): N values from LO to HI.
    #[arg(long)]
    freq: String,
    /// Space the frequencies logarithmically.
    #[arg(long)]
    log: bool,
    /// The sweeps: up, down, or both (run in parallel).
    #[arg(long, value_enum, default_value = "both")]
    direction: DirectionArg,
    /// The CSV written, one row per frequency and sweep; standard output if omitted.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write every point with its Poincaré states, and the hysteresis bands, as JSON.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Periodic when the Poincaré map changes by less than this, relative to each
    /// quantity's peak-to-peak.
    #[arg(long, default_value_t = 1e-4)]
    tol: f64,
    /// Excitation periods integrated at most per frequency before a response is called
    /// aperiodic.
    #[arg(long = "max-periods", default_value_t = 1000)]
    max_periods: u32,
    /// The fewest steps per excitation period (the step is also at most solver.dt).
    #[arg(long = "min-steps", default_value_t = 64)]
    min_steps: u32,
    /// A model number varied, PATH=LO:HI:N (the load's amplitude, say): one response per
    /// value, in parallel, for a regime map; its values lead each CSV row.
    #[arg(long = "param", allow_hyphen_values = true)]
    param: Option<sweep::Axis>,
}

/// The sweep directions on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum DirectionArg {
    /// Increasing frequency.
    Up,
    /// Decreasing frequency.
    Down,
    /// Both, in parallel.
    Both,
}

/// `clunk modes`: the modal report as a table or JSON.
pub fn run_modes(args: &ModesArgs) -> Result<(), Failure> {
    let model = Model::from_path(&args.model).map_err(|e| Failure::Input(e.to_string()))?;
    let source = args.model.display().to_string();
    let meshes: Vec<String> = model.meshes.iter().map(|m| m.name.clone()).collect();
    let given = args
        .regimes
        .iter()
        .map(|r| modes::parse_regime(r, &meshes))
        .collect::<Result<Vec<_>, _>>()?;
    let report = modes::analyse(&model, &source, &given)?;
    if args.json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| Failure::Run(e.to_string()))?;
        print_out(&format!("{text}\n"))
    } else {
        print_out(&report.table())
    }
}

/// `clunk frf`: the sweeps with a progress bar, the CSV (and JSON), and a summary of the
/// hysteresis bands on standard error. A sweep that failed keeps its points and fails the
/// command after writing them.
pub fn run_frf(args: &FrfArgs) -> Result<(), Failure> {
    let model = Model::from_path(&args.model).map_err(|e| Failure::Input(e.to_string()))?;
    let source = args.model.display().to_string();
    let parts: Vec<&str> = args.freq.split(':').collect();
    let bad = || {
        Failure::Input(format!(
            "--freq {}: expected LO:HI:N, frequencies in Hz and a count",
            args.freq
        ))
    };
    let [lo, hi, n] = parts[..] else {
        return Err(bad());
    };
    let (lo, hi, n) = (
        lo.parse::<f64>().map_err(|_| bad())?,
        hi.parse::<f64>().map_err(|_| bad())?,
        n.parse::<usize>().map_err(|_| bad())?,
    );
    let directions = match args.direction {
        DirectionArg::Up => vec![frf::Direction::Up],
        DirectionArg::Down => vec![frf::Direction::Down],
        DirectionArg::Both => vec![frf::Direction::Up, frf::Direction::Down],
    };
    let spec = frf::Spec {
        load: args.load,
        frequencies: frf::frequencies(lo, hi, n, args.log)?,
        directions,
        tol: args.tol,
        max_periods: args.max_periods,
        min_steps: args.min_steps,
    };
    for (flag, path) in [("--out", &args.out), ("--json", &args.json)] {
        if let Some(p) = path {
            files::check_output(flag, p)?;
        }
    }
    frf::check(&model, &source, &spec)?;
    let total = spec.frequencies.len() * spec.directions.len();
    let progress = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frequencies, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let total = total * args.param.as_ref().map_or(1, |a| a.values.len());
    progress.set_length(total as u64);
    let (responses, header, rows, json) = match &args.param {
        None => {
            let result = frf::run(&model, &source, &spec, &|| progress.inc(1))?;
            let json = serde_json::to_string_pretty(&result);
            let (header, rows) = (result.header(), result.rows());
            (vec![(None, result)], header, rows, json)
        }
        Some(axis) => {
            let map = frf::map(&model, &source, &spec, axis, &|| progress.inc(1))?;
            let json = serde_json::to_string_pretty(&map);
            let (header, rows) = (map.header(), map.rows());
            let labelled = map
                .values
                .iter()
                .map(|x| Some(format!("{} = {x}", map.param)))
                .zip(map.responses)
                .collect();
            (labelled, header, rows, json)
        }
    };
    progress.finish_and_clear();
    match &args.out {
        Some(out) => crate::tables::write_csv(out, &header, &rows)?,
        None => {
            let mut w = csv::Writer::from_writer(Vec::new());
            for r in std::iter::once(&header).chain(&rows) {
                w.write_record(r).map_err(|e| Failure::Run(e.to_string()))?;
            }
            let bytes = w.into_inner().map_err(|e| Failure::Run(e.to_string()))?;
            print_out(&String::from_utf8_lossy(&bytes))?;
        }
    }
    if let Some(path) = &args.json {
        let text = json.map_err(|e| Failure::Run(e.to_string()))?;
        files::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    let points: usize = responses.iter().map(|(_, r)| r.points.len()).sum();
    let aperiodic: usize = responses
        .iter()
        .map(|(_, r)| r.points.iter().filter(|p| p.period.is_none()).count())
        .sum();
    eprintln!(
        "{source}: {points} points in {:.2} s, {aperiodic} aperiodic (limit {} periods)",
        started.elapsed().as_secs_f64(),
        spec.max_periods
    );
    let mut failure = None;
    for (label, result) in &responses {
        let at = label.as_ref().map_or(String::new(), |l| format!(" at {l}"));
        for b in &result.hysteresis {
            eprintln!(
                "  up and down branches differ from {} to {} Hz{at}: the up sweep jumps between \
                 {} and {} Hz, the down sweep between {} and {} Hz",
                b.from_hz,
                b.to_hz,
                b.up_jump_hz[0],
                b.up_jump_hz[1],
                b.down_jump_hz[0],
                b.down_jump_hz[1]
            );
        }
        failure = failure.or(result.failure.as_ref().map(|f| format!("{f}{at}")));
    }
    match failure {
        Some(why) => Err(Failure::Run(why)),
        None => Ok(()),
    }
}
