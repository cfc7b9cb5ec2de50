//! The whole program against the hand-written yardstick, in one run: `clunk simulate` on
//! ip_b1mm at dt = 1e-6 s (5 million steps) with no time history (`output.every = 0`) and a
//! summary (`--summary`), process start to exit, beside the yardstick's same 5 million steps
//! (`crates/baseline`, the same steps to the bit; drivetrain's tests/baseline.rs).

use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;

use baseline::ImpactPair;
use criterion::{Criterion, criterion_group, criterion_main};

fn process(c: &mut Criterion) {
    let fixture = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let mut model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fixture).expect("fixture")).expect("JSON");
    let pair = ImpactPair::from_model(&model);
    model["solver"]["dt"] = 1e-6.into();
    model["output"]["every"] = 0.into();
    let dir = std::env::temp_dir().join(format!("clunk-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let path = dir.join("ip_b1mm_dt1e-6.json");
    std::fs::write(&path, model.to_string()).expect("the model written");
    let summary = dir.join("summary.json");

    let mut group = c.benchmark_group("process/ip_b1mm_dt1e-6");
    group.sample_size(10);
    group.bench_function("clunk_simulate", |b| {
        b.iter(|| {
            let status = Command::new(env!("CARGO_BIN_EXE_clunk"))
                .arg("simulate")
                .arg(&path)
                .arg("--summary")
                .arg(&summary)
                .output()
                .expect("clunk runs");
            assert!(status.status.success(), "{status:?}");
        });
    });
    group.bench_function("baseline", |b| {
        b.iter(|| pair.run_from_rest(black_box(1e-6), 5_000_000));
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, process);
criterion_main!(benches);
