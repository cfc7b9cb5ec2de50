//! A sweep's scaling with the cores: 32 runs of `fixtures/ip_b1mm.json` over its 5 s (50,000
//! located steps each) over a grid of the input torque, on one job and on two
//! (docs/performance.md, "Scaling with the cores": the ratio of the two).

use std::hint::black_box;
use std::path::PathBuf;

use analysis::study::Base;
use analysis::sweep::{Axis, Points, Sweep, run};
use criterion::{Criterion, criterion_group, criterion_main};
use drivetrain::Model;

fn sweeps(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let model = Model::from_path(&path).expect("fixture");
    let source = path.display().to_string();
    let base = Base::new(&model, &source);
    let axis: Axis = "loads[0].signal.value=0.3:0.6:32".parse().expect("axis");
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    for jobs in [1, 2] {
        let sweep = Sweep {
            points: Points::Grid(vec![axis.clone()]),
            jobs: Some(jobs),
            shard: None,
            mesh: None,
        };
        group.bench_function(format!("ip_b1mm 32 runs/{jobs} jobs"), |b| {
            b.iter(|| black_box(run(&base, &sweep, &|| {}).expect("sweep")));
        });
    }
    group.finish();
}

criterion_group!(benches, sweeps);
criterion_main!(benches);
