//! `clunk modes` and `clunk frf`: arguments and printing over `analysis::modes` and `analysis::frf`.

use std::path::PathBuf;

use analysis::{Failure, campbell, frf, modes, sweep};

use crate::Error;
use clap::ValueEnum;

use crate::files;
use drivetrain::Valid;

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
    /// Also the Campbell diagram: where the order lines `f = k rpm / 60` of `--orders` cross
    /// each regime's natural frequencies over `--rpm` (`campbell.crossings` in the JSON).
    #[arg(long, requires_all = ["orders", "rpm"])]
    campbell: bool,
    /// The Campbell diagram's orders, per revolution of the reference shaft, as 2,4,0.5.
    #[arg(long, requires = "campbell")]
    orders: Option<String>,
    /// The Campbell diagram's speed range LO:HI (rpm).
    #[arg(long, requires = "campbell")]
    rpm: Option<String>,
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
pub fn run_modes(args: &ModesArgs) -> Result<(), Error> {
    let model = Valid::read(&args.model)?;
    let source = args.model.display().to_string();
    let meshes: Vec<String> = model.meshes.iter().map(|m| m.name.clone()).collect();
    let given = args
        .regimes
        .iter()
        .map(|r| modes::parse_regime(r, &meshes))
        .collect::<Result<Vec<_>, _>>()?;
    let diagram = match (&args.orders, &args.rpm) {
        (Some(orders), Some(rpm)) if args.campbell => {
            Some((campbell::parse_orders(orders)?, campbell::parse_range(rpm)?))
        }
        _ => None,
    };
    let report = modes::analyse(&model, &source, &given)?;
    let diagram = diagram.map(|(orders, rpm)| campbell::campbell(&report, &orders, rpm));
    if args.json {
        let mut json = serde_json::to_value(&report).expect("a modal report is plain JSON");
        if let Some(d) = &diagram {
            json["campbell"] = serde_json::to_value(d).expect("a Campbell diagram is plain JSON");
        }
        let text = serde_json::to_string_pretty(&json).expect("plain JSON");
        print_out(&format!("{text}\n"))
    } else {
        let mut text = report.table();
        if let Some(d) = &diagram {
            text.push_str(&d.table(&report));
        }
        print_out(&text)
    }
}

/// The frequency responses of a run of `clunk frf`, each labelled by its parameter value
/// where there is one, with their table and their JSON.
struct Responses {
    labelled: Vec<(Option<String>, frf::Frf)>,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    json: String,
}

/// `clunk frf`: the sweeps with a progress bar, the CSV (and JSON), and a summary of the
/// hysteresis bands on standard error. A sweep that failed keeps its points and fails the
/// command after writing them.
pub fn run_frf(args: &FrfArgs) -> Result<(), Error> {
    let model = Valid::read(&args.model)?;
    let source = args.model.display().to_string();
    let spec = spec(args)?;
    for (flag, path) in [("--out", &args.out), ("--json", &args.json)] {
        if let Some(p) = path {
            files::check_output(flag, p)?;
        }
    }
    frf::check(&model, &source, &spec)?;
    let total = spec.frequencies.len()
        * spec.directions.len()
        * args.param.as_ref().map_or(1, |a| a.values.len());
    let progress = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frequencies, {elapsed} elapsed, ETA {eta}",
        )
        .expect("a valid template"),
    );
    let started = std::time::Instant::now();
    let tick = || progress.inc(1);
    let responses = match &args.param {
        None => {
            let result = frf::run(&model, &source, &spec, &tick)?;
            Responses {
                json: serde_json::to_string_pretty(&result).expect("a response is plain JSON"),
                header: result.header(),
                rows: result.rows(),
                labelled: vec![(None, result)],
            }
        }
        Some(axis) => {
            let map = frf::map(&model, &source, &spec, axis, &tick)?;
            Responses {
                json: serde_json::to_string_pretty(&map).expect("a map is plain JSON"),
                header: map.header(),
                rows: map.rows(),
                labelled: map
                    .values
                    .iter()
                    .map(|x| Some(format!("{} = {x}", map.param)))
                    .zip(map.responses)
                    .collect(),
            }
        }
    };
    progress.finish_and_clear();
    write_responses(args, &responses)?;
    let Responses { labelled, .. } = responses;
    let points: usize = labelled.iter().map(|(_, r)| r.points.len()).sum();
    let aperiodic: usize = labelled
        .iter()
        .map(|(_, r)| r.points.iter().filter(|p| p.period.is_none()).count())
        .sum();
    eprintln!(
        "{source}: {points} points in {:.2} s, {aperiodic} aperiodic (limit {} periods)",
        started.elapsed().as_secs_f64(),
        spec.max_periods
    );
    hysteresis(&labelled)
}

/// The sweep's settings from the command line.
fn spec(args: &FrfArgs) -> Result<frf::Spec, Error> {
    let parts: Vec<&str> = args.freq.split(':').collect();
    let bad = || Failure::Flag {
        flag: "--freq".into(),
        value: args.freq.clone(),
        expected: "LO:HI:N, frequencies in Hz and a count".into(),
    };
    let [lo, hi, n] = parts[..] else {
        return Err(bad().into());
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
    Ok(frf::Spec {
        load: args.load,
        frequencies: frf::frequencies(lo, hi, n, args.log)?,
        directions,
        tol: args.tol,
        max_periods: args.max_periods,
        min_steps: args.min_steps,
    })
}

/// The table to `--out` (or standard output) and the JSON to `--json`.
fn write_responses(args: &FrfArgs, r: &Responses) -> Result<(), Error> {
    crate::tables::write_table(args.out.as_deref(), &r.header, &r.rows)?;
    if let Some(path) = &args.json {
        files::write_atomic(path, format!("{}\n", r.json).as_bytes())?;
    }
    Ok(())
}

/// Each hysteresis band on standard error; the first sweep that stopped fails the command.
fn hysteresis(labelled: &[(Option<String>, frf::Frf)]) -> Result<(), Error> {
    let mut failure = None;
    for (label, result) in labelled {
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
        failure = failure.or_else(|| {
            result.failure.as_ref().map(|why| Error::Sweep {
                why: why.clone(),
                at: label.clone(),
            })
        });
    }
    failure.map_or(Ok(()), Err)
}
