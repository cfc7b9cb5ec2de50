//! Scaling: a chain of N inertias joined by shafts, a backlash mesh every tenth link
//! ([`drivetrain::examples::chain`]).
//!
//! - `chain/N`: 200 fixed steps of 1e-4 s, output off. Throughput is in DOF-steps: criterion's
//!   "elements/s" is N times the steps per second. From N = 64 the stepper takes the sparse
//!   path. Set-up (validation, assembly, ordering, symbolic factorization) is outside the
//!   measurement.
//! - `setup/N`: the set-up itself, from a parsed model to the first step taken: validation,
//!   name resolution, assembly, the stepper (ordering, symbolic factorization, the initial
//!   acceleration) and one step. Throughput is in DOFs: per-DOF cost flat in N means linear
//!   set-up.

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use drivetrain::Simulation;
use drivetrain::examples::{chain, rattling_chain};

/// Times the integration alone of a simulation of `model` set up outside the measurement.
fn integrate(b: &mut criterion::Bencher<'_>, model: &drivetrain::Model) {
    b.iter_batched(
        || Simulation::new(model.clone()).expect("a valid chain"),
        |mut sim| {
            sim.integrate(()).expect("run");
            sim.state().u[0]
        },
        BatchSize::PerIteration,
    );
}

fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    for n in [10usize, 100, 1_000, 10_000, 100_000] {
        // The same 200 steps (20 ms) at every size: the same dynamics near the driven end,
        // where the meshes start to rattle.
        let dt = 1e-4;
        let model = chain(n, dt, 200.0 * dt);
        group.throughput(Throughput::Elements((n as u64) * 200));
        group.bench_function(BenchmarkId::from_parameter(n), |b| integrate(b, &model));
    }
    group.finish();
}

fn setup(c: &mut Criterion) {
    let mut group = c.benchmark_group("setup");
    group.sample_size(10);
    for n in [1_000usize, 10_000, 100_000] {
        let dt = 1e-4;
        let model = chain(n, dt, 200.0 * dt);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || model.clone(),
                |model| {
                    let mut sim = Simulation::new(model).expect("a valid chain");
                    sim.advance_to(dt).expect("one step");
                    sim.state().u[0]
                },
                BatchSize::PerIteration,
            );
        });
    }
    group.finish();
}

/// The 1,000-DOF chain under a constant torque, its 99 meshes rattling (`rattle`) or locked
/// (`locked`, backlash 0), 2,000 steps of 1e-4 s, output off. Throughput in DOF-steps.
fn rattle(c: &mut Criterion) {
    let mut group = c.benchmark_group("rattle/1000");
    group.sample_size(10);
    let (n, dt, steps) = (1_000usize, 1e-4, 2_000u64);
    group.throughput(Throughput::Elements(n as u64 * steps));
    for (name, backlash) in [("rattle", 1e-4), ("locked", 0.0)] {
        let model = rattling_chain(n, dt, steps as f64 * dt, backlash);
        group.bench_function(name, |b| integrate(b, &model));
    }
    group.finish();
}

criterion_group!(benches, scaling, setup, rattle);
criterion_main!(benches);
