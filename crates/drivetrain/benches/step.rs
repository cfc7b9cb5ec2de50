//! Cost per step of the fixed-step integration, output off: the impact pair at three steps,
//! the softening cubic spring (full Newton). Throughput is in steps: criterion's
//! "elements/s" is steps per second. Set-up (validation, assembly) is outside the measurement.

use std::path::PathBuf;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use drivetrain::{Model, Simulation};

fn fixture(name: &str) -> Model {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/{name}.json"));
    Model::from_path(&path).expect("fixture")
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
    for dt in [1e-3, 1e-4, 1e-5] {
        let mut model = fixture("ip_b1mm");
        model.solver.dt = dt;
        bench(&mut group, BenchmarkId::from_parameter(dt), &model);
    }
    group.finish();

    let mut group = c.benchmark_group("step/sdof_force1_neg");
    group.sample_size(10);
    bench(
        &mut group,
        BenchmarkId::from_parameter("dt1e-3"),
        &fixture("sdof_force1_neg"),
    );
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
