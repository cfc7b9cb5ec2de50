//! What saving a run costs: a snapshot taken and encoded, decoded and restored (its cached
//! factorizations made again), and a whole run with checkpoints every 0.1 s of model time
//! beside the same run without (the checkpoint handed to an in-memory store, so that the file
//! system's cost is not in it).

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use drivetrain::{Checkpoint, Checkpoints, Model, Outputs, Simulation, Snapshot};

fn fixture(name: &str) -> Model {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/{name}.json"));
    Model::from_path(&path).expect("fixture")
}

/// A simulation of `name` advanced to `t` (s).
fn at(name: &str, t: f64) -> Simulation {
    let mut sim = Simulation::new(fixture(name)).expect("valid");
    sim.advance_to(t).expect("run");
    sim
}

fn snapshots(c: &mut Criterion) {
    let mut group = c.benchmark_group("snapshot");
    for (name, t) in [("ip_b1mm", 2.0), ("driveline_tip_in", 1.5)] {
        let sim = at(name, t);
        group.bench_function(format!("take/{name}"), |b| {
            b.iter(|| black_box(sim.snapshot().to_bytes()));
        });
        let bytes = sim.snapshot().to_bytes();
        group.bench_function(format!("restore/{name}"), |b| {
            b.iter_batched(
                || Simulation::new(fixture(name)).expect("valid"),
                |mut fresh| {
                    let s = Snapshot::from_bytes(black_box(&bytes)).expect("snapshot");
                    fresh.restore(&s).expect("restore");
                    fresh.state().t
                },
                BatchSize::PerIteration,
            );
        });
    }
    group.finish();
}

fn run(model: &Model, every: Option<f64>) -> usize {
    let mut sim = Simulation::new(model.clone()).expect("valid");
    let mut saved = 0;
    let mut save = |c: &Checkpoint| {
        saved += black_box(c.to_bytes()).len();
        Ok(())
    };
    let checkpoints = every.map(|every| Checkpoints {
        every,
        save: &mut save,
    });
    sim.run_with(Outputs::default(), (), checkpoints)
        .result
        .expect("run");
    saved
}

fn checkpointed(c: &mut Criterion) {
    let mut group = c.benchmark_group("checkpoints/driveline_tip_in");
    group.sample_size(10);
    let mut model = fixture("driveline_tip_in");
    model.output.every = 0;
    group.bench_function("none", |b| b.iter(|| run(&model, None)));
    group.bench_function("every_0.1s", |b| b.iter(|| run(&model, Some(0.1))));
    group.finish();
}

criterion_group!(benches, snapshots, checkpointed);
criterion_main!(benches);
