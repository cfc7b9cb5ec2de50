//! A run-up's scaling with the cores: the 31 speeds of `fixtures/rattle_bench.json` from 600
//! to 3600 rpm (settling at most 2 s, measured over at least 0.5 s each) on a pool of one
//! thread and on a pool of two (docs/performance.md, "Run-ups": the ratio of the two).

use std::hint::black_box;
use std::path::PathBuf;

use analysis::runup::{Mode, Spec, run, speeds};
use criterion::{Criterion, criterion_group, criterion_main};
use drivetrain::Valid;

fn runups(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/rattle_bench.json");
    let model = Valid::read(&path).expect("fixture");
    let spec = Spec {
        mode: Mode::Steps(speeds(600.0, 3600.0, 31).expect("speeds")),
        drive: None,
        reference: None,
        orders: vec![2.0, 4.0],
        settle_tol: 1e-4,
        settle_max: 2.0,
        measure_cycles: 10,
        measure_min: 0.5,
    };
    let mut group = c.benchmark_group("runup");
    group.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        group.bench_function(format!("rattle_bench 31 speeds/{threads} threads"), |b| {
            b.iter(|| {
                pool.install(|| black_box(run(&model, "rattle_bench", &spec, &|| {}).expect("run")))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, runups);
criterion_main!(benches);
