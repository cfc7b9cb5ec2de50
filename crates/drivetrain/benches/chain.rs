//! Scaling: a chain of N inertias joined by shafts, a backlash mesh every tenth link
//! ([`drivetrain::examples::chain`]), 200 fixed steps of 1e-4 s, output off. Throughput is in
//! DOF-steps: criterion's "elements/s" is N times the steps per second. From N = 64 the
//! stepper takes the sparse path. Set-up (assembly, ordering, symbolic factorization) is
//! outside the measurement.

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use drivetrain::Drivetrain;
use drivetrain::examples::chain;
use integrator::TimeGrid;

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    for n in [10usize, 100, 1_000, 10_000, 100_000] {
        // The same 200 steps (20 ms) at every size: the same dynamics near the driven end,
        // where the meshes start to rattle.
        let dt = 1e-4;
        let model = chain(n, dt, 200.0 * dt);
        let system = Drivetrain::new(&model).expect("a valid chain");
        let grid = TimeGrid::new(0.0, model.solver.t_end, dt).expect("grid");
        group.throughput(Throughput::Elements((n as u64) * grid.steps()));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || system.stepper(&model).expect("start"),
                |mut stepper| {
                    stepper.run(&grid, ()).expect("run");
                    stepper.state().u[0]
                },
                BatchSize::PerIteration,
            );
        });
    }
    group.finish();
}

criterion_group!(benches, scaling);
criterion_main!(benches);
