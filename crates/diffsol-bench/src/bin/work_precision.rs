//! Work-precision of clunk's located adaptive step and diffsol's methods: the largest
//! |delta - delta_ref| on each run's own points, its steps, and the median time of a run
//! without recording, every run timed in the same rounds (interleaved, so that the machine's
//! drift reaches all alike). Times are given as ratios to clunk's cheapest run that reaches
//! the case's accuracy, and the cheapest run of each solver at that accuracy is compared.
//!
//! - `ip_b1mm` (the default): tolerances 1e-4 to 1e-8, accuracy 5e-7 m, the reference crate's
//!   DOP853 as the reference.
//! - `driveline`: `fixtures/driveline_tip_in.json` over its 3 s, clunk's tolerances 1e-8 to
//!   1e-12 and diffsol's 1e-4 to 1e-9, accuracy 5e-8 m (1e-3 of the second gear's
//!   half-clearance) on either mesh, diffsol's tsit45 at rtol 1e-11 as the reference
//!   ([`diffsol_bench::driveline`]).
//!
//! `cargo run --release --bin work_precision -- [ip_b1mm|driveline] [CSV] [FIGURE]` from
//! `crates/diffsol-bench` (FIGURE an `.svg` or `.png` file).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use diffsol_bench::driveline::{self, Driveline};
use diffsol_bench::{Method, Pair, Stepping, TARGET, clunk_run, diffsol_run, max_delta_error};
use drivetrain::Model;
use plot::{Curve, PALETTE, Panel};

/// Tolerances swept on ip_b1mm, each solver's own (clunk's `tol`, diffsol's `rtol`).
const TOLS: [f64; 9] = [1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8];

/// The driveline's: clunk's, then diffsol's.
const DRIVELINE_TOLS: ([f64; 9], [f64; 11]) = (
    [1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11, 3e-12, 1e-12],
    [
        1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9,
    ],
);

/// Timing rounds; in each, every run is timed once (repeated to at least [`BATCH`]).
const ROUNDS: usize = 15;
const BATCH: Duration = Duration::from_millis(2);

/// One solver at one tolerance.
struct Row {
    solver: &'static str,
    tol: f64,
    error: f64,
    steps: u64,
    roots: u64,
    times: Vec<f64>,
    repeat: u32,
    run: Box<dyn Fn()>,
}

impl Row {
    fn median(&self) -> f64 {
        let mut t = self.times.clone();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    }
}

impl Row {
    /// A solver's run at `tol`: `recorded` and its `error` against the reference, `run` to be
    /// timed.
    fn new(
        solver: &'static str,
        tol: f64,
        error: f64,
        recorded: &diffsol_bench::Run,
        run: Box<dyn Fn()>,
    ) -> Self {
        Self {
            solver,
            tol,
            error,
            steps: recorded.steps,
            roots: recorded.roots,
            times: Vec::new(),
            repeat: 1,
            run,
        }
    }
}

fn rows(model: &Model, pair: &Pair) -> Vec<Row> {
    let mut rows = Vec::new();
    for &tol in &TOLS {
        let m = model.clone();
        let timed = Box::new(move || {
            black_box(clunk_run(&m, Stepping::Adaptive(tol), false));
        });
        let recorded = clunk_run(model, Stepping::Adaptive(tol), true);
        let error = max_delta_error(model, &recorded);
        rows.push(Row::new("clunk", tol, error, &recorded, timed));
        for method in Method::ALL {
            let p = *pair;
            let timed = Box::new(move || {
                black_box(diffsol_run(&p, method, tol, false));
            });
            let recorded = diffsol_run(pair, method, tol, true);
            let error = max_delta_error(model, &recorded);
            rows.push(Row::new(method.name(), tol, error, &recorded, timed));
        }
    }
    rows
}

/// The driveline's rows; diffsol's runs that stop early are reported, not timed.
fn driveline_rows(model: &Model, line: &Driveline) -> Vec<Row> {
    let mut rows = Vec::new();
    for &tol in &DRIVELINE_TOLS.0 {
        let m = model.clone();
        let timed = Box::new(move || {
            black_box(clunk_run(&m, Stepping::Adaptive(tol), false));
        });
        let recorded = clunk_run(model, Stepping::Adaptive(tol), true);
        let error = driveline::max_delta_error(line, &recorded);
        rows.push(Row::new("clunk", tol, error, &recorded, timed));
    }
    for &tol in &DRIVELINE_TOLS.1 {
        for method in Method::ALL {
            let recorded = driveline::driveline_run(line, method, tol, true);
            if let Some(why) = &recorded.failed {
                println!("{} at rtol {tol:e} stopped {why}", method.name());
                continue;
            }
            let l = line.clone();
            let timed = Box::new(move || {
                black_box(driveline::driveline_run(&l, method, tol, false));
            });
            let error = driveline::max_delta_error(line, &recorded);
            rows.push(Row::new(method.name(), tol, error, &recorded, timed));
        }
    }
    rows
}

/// Times every row in interleaved rounds.
fn time(rows: &mut [Row]) {
    for row in rows.iter_mut() {
        let start = Instant::now();
        (row.run)();
        let once = start.elapsed().as_secs_f64().max(1e-9);
        row.repeat = (BATCH.as_secs_f64() / once).ceil().max(1.0) as u32;
    }
    for _ in 0..ROUNDS {
        for row in rows.iter_mut() {
            let start = Instant::now();
            for _ in 0..row.repeat {
                (row.run)();
            }
            row.times
                .push(start.elapsed().as_secs_f64() / f64::from(row.repeat));
        }
    }
}

/// The cheapest run of `solver` within `target`.
fn cheapest<'a>(rows: &'a [Row], solver: &str, target: f64) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.solver == solver && r.error <= target)
        .min_by(|a, b| a.median().total_cmp(&b.median()))
}

/// What the figure says of its case: its title and accuracy mark.
struct Case {
    title: &'static str,
    target: f64,
    mark: &'static str,
}

fn figure(rows: &[Row], case: &Case, path: &std::path::Path) {
    let solvers = ["clunk", "tsit45", "tr_bdf2", "esdirk34", "bdf"];
    let black = {
        let mut c = PALETTE[0];
        (c.0, c.1, c.2) = (0, 0, 0);
        c
    };
    let colors = [black, PALETTE[0], PALETTE[1], PALETTE[2], PALETTE[3]];
    let curves = solvers
        .iter()
        .zip(colors)
        .map(|(&s, color)| Curve {
            label: if s == "clunk" {
                "clunk (Newmark, average acceleration, located)".into()
            } else {
                format!("diffsol {s}, roots")
            },
            color,
            dashed: s != "clunk",
            dots: false,
            points: rows
                .iter()
                .filter(|r| r.solver == s && r.error.is_finite())
                .map(|r| (r.error, r.median() * 1e3))
                .collect(),
        })
        .collect();
    let panel = Panel {
        title: case.title.into(),
        x_desc: "max |delta - delta_ref| on the run's own points (m)".into(),
        y_desc: "median time of a run (ms)".into(),
        curves,
        marks: vec![(case.target, case.mark.into())],
        markers: true,
        log_x: true,
        log_y: true,
        ..Panel::default()
    };
    let written = if path.extension().is_some_and(|e| e == "png") {
        plot::write_png(path, 900, 560, &[panel])
    } else {
        plot::write_svg(path, 900, 560, &[panel])
    };
    written.expect("the figure");
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let driveline = args.first().is_some_and(|a| a == "driveline");
    if args
        .first()
        .is_some_and(|a| a == "driveline" || a == "ip_b1mm")
    {
        args.remove(0);
    }
    let (csv, svg) = (args.first(), args.get(1));
    let fixture = if driveline {
        "driveline_tip_in"
    } else {
        "ip_b1mm"
    };
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/{fixture}.json"));
    let model = Model::from_path(&path).expect("the model file");
    let (mut rows, case) = if driveline {
        let case = Case {
            title: "driveline_tip_in over 3 s: time against accuracy",
            target: driveline::TARGET,
            mark: "5e-8 m",
        };
        (driveline_rows(&model, &Driveline::new(&model)), case)
    } else {
        let case = Case {
            title: "ip_b1mm over 5 s: time against accuracy, tolerances 1e-4 to 1e-8",
            target: TARGET,
            mark: "5e-7 m",
        };
        (rows(&model, &Pair::from_path(&path)), case)
    };
    time(&mut rows);
    report(&rows, case.target, csv);
    if let Some(svg) = svg {
        figure(&rows, &case, std::path::Path::new(svg));
    }
}

/// The table on standard output and in `csv`.
fn report(rows: &[Row], target: f64, csv: Option<&String>) {
    let base = cheapest(rows, "clunk", target).map_or(f64::NAN, Row::median);
    println!(
        "| solver | tol | max error (m) | steps | roots | median (us) | / clunk at {target:e} |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut out = String::from("solver,tol,max_delta_error_m,steps,roots,median_s\n");
    for r in rows {
        let t = r.median();
        println!(
            "| {} | {:.0e} | {:.2e} | {} | {} | {:.1} | {:.2} |",
            r.solver,
            r.tol,
            r.error,
            r.steps,
            r.roots,
            t * 1e6,
            t / base
        );
        out.push_str(&format!(
            "{},{:e},{:e},{},{},{:e}\n",
            r.solver, r.tol, r.error, r.steps, r.roots, t
        ));
    }
    println!("\nthe cheapest run of each within {target:e} m:");
    for s in ["clunk", "tsit45", "tr_bdf2", "esdirk34", "bdf"] {
        if let Some(r) = cheapest(rows, s, target) {
            let t = r.median();
            println!(
                "  {s}: tol {:.0e}, {:.2e} m, {} steps, {:.1} us, {:.2}x clunk's",
                r.tol,
                r.error,
                r.steps,
                t * 1e6,
                t / base
            );
        }
    }
    if let Some(csv) = csv {
        std::fs::write(csv, out).expect("the CSV");
    }
}
