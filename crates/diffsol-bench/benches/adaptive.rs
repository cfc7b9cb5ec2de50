//! Time to max |delta - delta_ref| <= 5e-7 m on ip_b1mm (1e-3 of the half-clearance): clunk's
//! located adaptive step beside diffsol's methods with root finding, each at the loosest
//! tolerance of the work-precision sweep that reaches the accuracy (`work_precision`,
//! docs/performance.md): clunk at tol 3e-8 (4.1e-7 m), tsit45 at rtol 3e-5 (1.5e-7 m), bdf at
//! 1e-6 (2.0e-7 m), tr_bdf2 at 1e-5 (3.5e-7 m), esdirk34 at 1e-6 (3.9e-7 m). The test
//! `each_setting_reaches_the_accuracy` checks those errors. No output: the integration alone,
//! set-up included for all.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use diffsol_bench::driveline::{self, Driveline};
use diffsol_bench::{Method, Pair, SETTINGS, Stepping, clunk_run, diffsol_run};
use drivetrain::Model;

fn time_to_accuracy(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let model = Model::from_path(&path).expect("fixture");
    let pair = Pair::from_path(&path);
    let mut group = c.benchmark_group("adaptive/ip_b1mm_delta_5e-7");
    group.sample_size(20);
    for &(solver, tol) in &SETTINGS {
        let name = format!("{}_tol{tol:e}", solver.map_or("clunk", Method::name));
        group.bench_function(name, |b| match solver {
            None => b.iter(|| clunk_run(black_box(&model), Stepping::Adaptive(tol), false)),
            Some(m) => b.iter(|| diffsol_run(black_box(&pair), m, tol, false)),
        });
    }
    group.finish();
}

/// The same on `fixtures/driveline_tip_in.json` over its 3 s, to max |delta - delta_ref|
/// <= 5e-8 m on either mesh (1e-3 of the second gear's half-clearance), against diffsol's
/// tsit45 at rtol 1e-11 on the same equations: clunk at tol 3e-12 (3.1e-8 m), tsit45 at rtol
/// 3e-8 (3.6e-8 m), the settings of `driveline::SETTINGS`.
fn driveline_to_accuracy(c: &mut Criterion) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/driveline_tip_in.json");
    let model = Model::from_path(&path).expect("fixture");
    let line = Driveline::new(&model);
    let mut group = c.benchmark_group("adaptive/driveline_tip_in_delta_5e-8");
    group.sample_size(20);
    for &(solver, tol) in &driveline::SETTINGS {
        let name = format!("{}_tol{tol:e}", solver.map_or("clunk", Method::name));
        group.bench_function(name, |b| match solver {
            None => b.iter(|| clunk_run(black_box(&model), Stepping::Adaptive(tol), false)),
            Some(m) => b.iter(|| driveline::driveline_run(black_box(&line), m, tol, false)),
        });
    }
    group.finish();
}

criterion_group!(benches, time_to_accuracy, driveline_to_accuracy);
criterion_main!(benches);
