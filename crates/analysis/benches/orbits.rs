//! The whole branch of `fixtures/ip_frf.json` from 4 to 34 Hz (`clunk orbits --freq
//! 4:34:16`: shooting, continuation through both folds, the 16 grid frequencies landed on,
//! every point measured) against the 16-frequency two-way stepped sine (`clunk frf --freq
//! 4:34:16`), both on the machine's cores (docs/performance.md, "Periodic orbits").

use std::hint::black_box;
use std::path::PathBuf;

use analysis::{frf, orbits};
use criterion::{Criterion, criterion_group, criterion_main};
use drivetrain::{Model, Valid};

fn branch_against_stepped_sine(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_frf.json");
    let source = path.display().to_string();
    let model = Valid::new(Model::from_path(&path).expect("fixture"), &source).expect("valid");
    let grid = frf::frequencies(4.0, 34.0, 16, false).expect("grid");
    let branch = orbits::Spec {
        load: 0,
        range: (4.0, 34.0),
        grid: grid.clone(),
        starts: vec![4.0],
        periods: 1,
        min_steps: 64,
        tol: 1e-10,
        max_points: 400,
        settle_periods: 1000,
    };
    let sine = frf::Spec {
        load: 0,
        frequencies: grid,
        directions: vec![frf::Direction::Up, frf::Direction::Down],
        tol: 1e-4,
        max_periods: 1000,
        min_steps: 64,
    };
    let mut group = c.benchmark_group("orbits");
    group.sample_size(10);
    group.bench_function("ip_frf branch 4-34 Hz", |b| {
        b.iter(|| black_box(orbits::run(&model, &source, &branch, &|| {}).expect("branch")));
    });
    group.bench_function("ip_frf stepped sine 4:34:16 both ways", |b| {
        b.iter(|| black_box(frf::run(&model, &source, &sine, &|| {}).expect("sine")));
    });
    group.finish();
}

criterion_group!(benches, branch_against_stepped_sine);
criterion_main!(benches);
