//! Cost per step of the fixed-step integration, output off: the impact pair at three steps,
//! the softening cubic spring (full Newton). Throughput is in steps: criterion's
//! "elements/s" is steps per second.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use drivetrain::{Drivetrain, Model};
use integrator::TimeGrid;

fn fixture(name: &str) -> Model {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/{name}.json"));
    Model::from_path(&path).expect("fixture")
}

fn run(model: &Model, system: &Drivetrain, grid: &TimeGrid) -> f64 {
    let mut stepper = system.stepper(model).expect("start");
    stepper.run(grid, ()).expect("run");
    stepper.state().u[0]
}

fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("step/ip_b1mm");
    group.sample_size(10);
    for dt in [1e-3, 1e-4, 1e-5] {
        let mut model = fixture("ip_b1mm");
        model.solver.dt = dt;
        let system = Drivetrain::new(&model).expect("valid");
        let grid = TimeGrid::new(0.0, model.solver.t_end, dt).expect("grid");
        group.throughput(Throughput::Elements(grid.steps()));
        group.bench_with_input(BenchmarkId::from_parameter(dt), &dt, |b, _| {
            b.iter(|| run(black_box(&model), &system, &grid));
        });
    }
    group.finish();

    let mut group = c.benchmark_group("step/sdof_force1_neg");
    group.sample_size(10);
    let model = fixture("sdof_force1_neg");
    let system = Drivetrain::new(&model).expect("valid");
    let grid = TimeGrid::new(0.0, model.solver.t_end, model.solver.dt).expect("grid");
    group.throughput(Throughput::Elements(grid.steps()));
    group.bench_function("dt1e-3", |b| {
        b.iter(|| run(black_box(&model), &system, &grid))
    });
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
