//! Work-precision of clunk's located adaptive step and diffsol's methods on ip_b1mm over the
//! tolerances 1e-4 to 1e-8: the largest |delta - delta_ref| on each run's own points, its
//! steps, and the median time of a run without recording, every run timed in the same rounds
//! (interleaved, so that the machine's drift reaches all alike). Times are given as ratios to
//! clunk's cheapest run that reaches 5e-7 m, and the cheapest run of each solver at that
//! accuracy is compared.
//!
//! `cargo run --release --bin work_precision -- [CSV] [FIGURE]` from `crates/diffsol-bench`
//! (FIGURE an `.svg` or `.png` file).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use diffsol_bench::{Method, Pair, TARGET, clunk_run, diffsol_run, max_delta_error};
use drivetrain::Model;
use plot::{Curve, PALETTE, Panel};

/// Tolerances swept, each solver's own (clunk's `tol`, diffsol's `rtol`).
const TOLS: [f64; 9] = [1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8];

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
    /// A solver's run at `tol`: `recorded` measured against the reference, `run` to be timed.
    fn new(
        model: &Model,
        solver: &'static str,
        tol: f64,
        recorded: &diffsol_bench::Run,
        run: Box<dyn Fn()>,
    ) -> Self {
        Self {
            solver,
            tol,
            error: max_delta_error(model, recorded),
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
            black_box(clunk_run(&m, tol, false));
        });
        rows.push(Row::new(
            model,
            "clunk",
            tol,
            &clunk_run(model, tol, true),
            timed,
        ));
        for method in Method::ALL {
            let p = *pair;
            let timed = Box::new(move || {
                black_box(diffsol_run(&p, method, tol, false));
            });
            let recorded = diffsol_run(pair, method, tol, true);
            rows.push(Row::new(model, method.name(), tol, &recorded, timed));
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

/// The cheapest run of `solver` within [`TARGET`].
fn cheapest<'a>(rows: &'a [Row], solver: &str) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.solver == solver && r.error <= TARGET)
        .min_by(|a, b| a.median().total_cmp(&b.median()))
}

fn figure(rows: &[Row], path: &std::path::Path) {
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
                .filter(|r| r.solver == s)
                .map(|r| (r.error, r.median() * 1e3))
                .collect(),
        })
        .collect();
    let panel = Panel {
        title: "ip_b1mm over 5 s: time against accuracy, tolerances 1e-4 to 1e-8".into(),
        x_desc: "max |delta - delta_ref| on the run's own points (m)".into(),
        y_desc: "median time of a run (ms)".into(),
        curves,
        marks: vec![(TARGET, "5e-7 m".into())],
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
    let mut args = std::env::args().skip(1);
    let (csv, svg) = (args.next(), args.next());
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let model = Model::from_path(&path).expect("the model file");
    let pair = Pair::from_path(&path);
    let mut rows = rows(&model, &pair);
    time(&mut rows);
    let base = cheapest(&rows, "clunk").map_or(f64::NAN, Row::median);
    println!("| solver | tol | max error (m) | steps | roots | median (us) | / clunk at 5e-7 |");
    println!("|---|---|---|---|---|---|---|");
    let mut out = String::from("solver,tol,max_delta_error_m,steps,roots,median_s\n");
    for r in &rows {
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
    println!("\nthe cheapest run of each within {TARGET:e} m:");
    for s in ["clunk", "tsit45", "tr_bdf2", "esdirk34", "bdf"] {
        if let Some(r) = cheapest(&rows, s) {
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
        std::fs::write(&csv, out).expect("the CSV");
    }
    if let Some(svg) = svg {
        figure(&rows, std::path::Path::new(&svg));
    }
}
