//! What an ensemble adds to the runs it makes: the run of each sample of a Latin-hypercube
//! design (ip_b1mm to 1 s, 10,000 steps, as in the ensemble study of docs/performance.md)
//! through `ensemble::run` with its outputs named, beside the same runs of models edited
//! beforehand and run directly; and the design drawn. One thread, so that the ratio is the
//! per-sample overhead (docs/performance.md, "Ensembles").

use std::hint::black_box;
use std::path::PathBuf;

use analysis::design::{Design, Method, Param};
use analysis::ensemble;
use analysis::study::{Base, ParamPath, evaluate};
use criterion::{Criterion, criterion_group, criterion_main};
use drivetrain::{Model, Simulation};

const SAMPLES: usize = 16;

fn fixture() -> (Model, String) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let mut model = Model::from_path(&path).expect("fixture");
    model.solver.t_end = 1.0;
    (model, path.display().to_string())
}

fn design(d: usize, n: usize) -> Design {
    let params: Vec<Param> = [
        "meshes[0].backlash=uniform(0.8e-3,1.2e-3)",
        "loads[0].signal.value=normal(0.45,0.02)",
    ]
    .iter()
    .take(d)
    .map(|p| p.parse().expect("param"))
    .collect();
    Design::new(params, Method::Lhs, n, 1, &[]).expect("design")
}

fn ensembles(c: &mut Criterion) {
    let (model, source) = fixture();
    let base = Base::new(&model, &source);
    let params: Vec<ParamPath> = ["meshes[0].backlash", "loads[0].signal.value"]
        .iter()
        .map(|p| p.parse().expect("path"))
        .collect();
    let values = design(2, SAMPLES).draw();
    // The same samples as models edited beforehand: what the runs alone cost.
    let models: Vec<Model> = values
        .iter()
        .map(|v| {
            let json = base.with(&params, v).expect("paths");
            serde_json::from_value(json).expect("model")
        })
        .collect();
    let mut group = c.benchmark_group("ensemble");
    group.sample_size(10);
    group.bench_function(format!("runs alone/{SAMPLES}"), |b| {
        b.iter(|| {
            models
                .iter()
                .map(|m| evaluate(Simulation::new(m.clone()).expect("valid")).expect("run"))
                .map(|r| r.len())
                .sum::<usize>()
        });
    });
    group.bench_function(format!("ensemble::run/{SAMPLES}"), |b| {
        b.iter(|| {
            let outcomes = ensemble::run(&base, &params, &values, Some(1), &|| {}).expect("run");
            outcomes
                .iter()
                .map(|o| ensemble::outputs(o.as_ref().expect("completed")).len())
                .sum::<usize>()
        });
    });
    group.bench_function("design/lhs 10000 x 2", |b| {
        let d = design(2, 10_000);
        b.iter(|| black_box(d.draw()).len());
    });
    group.finish();
}

criterion_group!(benches, ensembles);
criterion_main!(benches);
