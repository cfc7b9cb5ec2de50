//! Cost per step of the fixed-step integration, output off: the impact pair at three steps,
//! the softening cubic spring (full Newton), each beside its hand-written yardstick
//! (`crates/baseline`, the same steps to the bit; tests/baseline.rs) in the same group, so that
//! the ratio of the two is measured in one run. Throughput is in steps: criterion's
//! "elements/s" is steps per second. Set-up (validation, assembly) is outside the measurement.
//! The `no_locate` groups put steps that switch the contact at their ends beside located ones.

use std::path::PathBuf;

use std::hint::black_box;

use baseline::{CubicOscillator, ImpactPair};
use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use drivetrain::{Model, Simulation};

fn fixture(name: &str) -> Model {
    Model::from_path(&path(name)).expect("fixture")
}

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/{name}.json"))
}

fn json(name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path(name)).expect("fixture")).expect("JSON")
}

/// The integration alone ([`Simulation::integrate`]), from a simulation set up outside the
/// measurement.
fn bench(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    model: &Model,
) {
    let steps = Simulation::new(model.clone())
        .expect("valid")
        .grid()
        .expect("a grid")
        .steps();
    group.throughput(Throughput::Elements(steps));
    group.bench_function(id, |b| {
        b.iter_batched(
            || Simulation::new(model.clone()).expect("valid"),
            |mut sim| {
                sim.integrate(()).expect("run");
                sim.state().u[0]
            },
            BatchSize::PerIteration,
        );
    });
}

fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("step/ip_b1mm");
    group.sample_size(10);
    let pair = ImpactPair::from_model(&json("ip_b1mm"));
    for dt in [1e-3, 1e-4, 1e-5] {
        let mut model = fixture("ip_b1mm");
        model.solver.dt = dt;
        bench(&mut group, BenchmarkId::new("clunk", dt), &model);
        let steps = (5.0 / dt).round() as u64;
        group.bench_function(BenchmarkId::new("baseline", dt), |b| {
            b.iter(|| pair.run_from_rest(black_box(dt), steps));
        });
    }
    // The yardstick of the whole-program run (benches/process.rs of the clunk crate).
    group.throughput(Throughput::Elements(5_000_000));
    group.bench_function(BenchmarkId::new("baseline", 1e-6), |b| {
        b.iter(|| pair.run_from_rest(black_box(1e-6), 5_000_000));
    });
    group.finish();

    let mut group = c.benchmark_group("step/sdof_force1_neg");
    group.sample_size(10);
    let model = fixture("sdof_force1_neg");
    bench(&mut group, BenchmarkId::new("clunk", "dt1e-3"), &model);
    let oscillator = CubicOscillator::from_model(&json("sdof_force1_neg"));
    group.bench_function(BenchmarkId::new("baseline", "dt1e-3"), |b| {
        b.iter(|| oscillator.run(0.0, 0.0, black_box(1e-3), 40_000));
    });
    group.finish();
}

/// Steps that switch the contact at their ends (`solver.locate_events = false`) beside located
/// ones on the same grid: one Newton iteration a step where the regime holds, as located steps
/// take (docs/performance.md, `--no-locate` at one iteration a step).
fn unlocated(c: &mut Criterion) {
    // ip_b1mm at 1e-5 s (500,000 steps), the driveline at its own 1.5e-5 s (200,000 steps).
    for (name, dt) in [("ip_b1mm", Some(1e-5)), ("driveline_tip_in", None)] {
        let mut group = c.benchmark_group(format!("no_locate/{name}"));
        group.sample_size(10);
        let mut model = fixture(name);
        if let Some(dt) = dt {
            model.solver.dt = dt;
        }
        let dt = model.solver.dt;
        bench(&mut group, BenchmarkId::new("located", dt), &model);
        model.solver.locate_events = false;
        bench(&mut group, BenchmarkId::new("unlocated", dt), &model);
        group.finish();
    }
}

criterion_group!(benches, steps, unlocated);
criterion_main!(benches);
