//! Time to a given accuracy on ip_b1mm: max |delta - delta_ref| <= 5e-7 m (1e-3 of the
//! half-clearance), reached by plain fixed steps at dt = 2e-5 s, by located fixed steps at
//! dt = 1e-4 s and by located adaptive steps at tol = 1e-8 (docs/convergence.md, "Accuracy for
//! cost"), beside the hand-written yardstick's located fixed steps at dt = 1e-4 s (`crates/baseline`,
//! the engine's steps to the bit, 2.6e-7 m). No output: the integration alone.

use std::hint::black_box;
use std::path::PathBuf;

use baseline::ImpactPair;
use criterion::{Criterion, criterion_group, criterion_main};
use drivetrain::{AdaptiveOptions, Model, Simulation};

fn ip_b1mm() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    Model::from_path(&path).expect("fixture")
}

fn run(model: &Model) -> f64 {
    let mut sim = Simulation::new(model.clone()).expect("valid");
    sim.integrate(()).expect("run");
    sim.state().u[0]
}

fn time_to_accuracy(c: &mut Criterion) {
    let mut plain = ip_b1mm();
    plain.solver.dt = 2e-5;
    plain.solver.locate_events = false;
    let located = ip_b1mm();
    let mut adaptive = ip_b1mm();
    adaptive.solver.adaptive = Some(AdaptiveOptions {
        tol: 1e-8,
        dt_min: 1e-9,
        dt_max: 1e-2,
    });
    let mut group = c.benchmark_group("accuracy/ip_b1mm_delta_5e-7");
    group.sample_size(10);
    for (name, model) in [
        ("plain_dt2e-5", &plain),
        ("located_dt1e-4", &located),
        ("adaptive_tol1e-8", &adaptive),
    ] {
        group.bench_function(name, |b| b.iter(|| run(black_box(model))));
    }
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let json =
        serde_json::from_str(&std::fs::read_to_string(path).expect("fixture")).expect("JSON");
    let pair = ImpactPair::from_model(&json);
    group.bench_function("baseline_located_dt1e-4", |b| {
        b.iter(|| pair.run_from_rest(black_box(1e-4), 50_000));
    });
    group.finish();
}

criterion_group!(benches, time_to_accuracy);
criterion_main!(benches);
