//! Time-history CSV throughput: ip_b1mm's 50,000 steps written every step to a sink, less the
//! same run without output, gives the writer's cost; criterion's "bytes/s" is the CSV's size
//! over the whole run's time (a lower bound on the writer's own rate).

use std::io::{self, Write};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use drivetrain::{CsvWriter, Model, Simulation};

/// Counts what is written and throws it away.
#[derive(Debug)]
struct Counting(u64);

impl Write for Counting {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn run(model: &Model) -> u64 {
    let mut sim = Simulation::new(model.clone()).expect("valid");
    let mut csv = CsvWriter::csv(io::BufWriter::with_capacity(1 << 16, Counting(0)), 1);
    sim.integrate(&mut csv).expect("run");
    csv.finish()
        .expect("written")
        .into_inner()
        .expect("flushed")
        .into_inner()
        .expect("flushed")
        .0
}

fn output(c: &mut Criterion) {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    let model = Model::from_path(&path).expect("fixture");
    let bytes = run(&model);
    let mut group = c.benchmark_group("output");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes));
    group.bench_function("csv", |b| b.iter(|| run(&model)));
    group.finish();
}

criterion_group!(benches, output);
criterion_main!(benches);
