//! The step loop allocates nothing once set up: every buffer the stepper, the tangent cache
//! and the energy ledger need is sized at construction or at the first step, and a whole run
//! with its writers allocates per impact, not per step. Counted with an instrumented global
//! allocator, in a test binary of its own with a single test, so that nothing else allocates
//! meanwhile: the binary runs without libtest's harness (`harness = false`), whose main
//! thread, waiting on the test's thread, could allocate while the counts were taken.

use std::alloc::System;
use std::path::PathBuf;

use drivetrain::{EnergyLedger, Model, Simulation};
use integrator::TimeGrid;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The checks, on the main thread, with no other thread in the process.
fn main() {
    the_step_loop_allocates_nothing();
    a_whole_run_allocates_per_impact_not_per_step();
    println!("allocations: the step loop allocates nothing; a run allocates per impact");
}

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn the_step_loop_allocates_nothing() {
    // ip_tip: contact events located, load breakpoints landed on, the tangent cache filled and
    // replaced; the cubic spring: full Newton, a factorization per iteration; the chain: the
    // sparse path.
    for (name, model) in [
        ("ip_tip", fixture("ip_tip")),
        ("sdof_force3_neg", fixture("sdof_force3_neg")),
        ("chain", drivetrain::examples::chain(200, 1e-4, 0.02)),
    ] {
        let grid = TimeGrid::new(0.0, model.solver.t_end, model.solver.dt).unwrap();
        let mut sim = Simulation::new(model.clone()).unwrap();
        let stepper = sim.stepper_mut();
        let mut ledger = EnergyLedger::new();
        // Set-up: the first steps size what is sized lazily.
        let warm = TimeGrid::new(0.0, model.solver.dt, model.solver.dt).unwrap();
        stepper.run(&warm, &mut ledger).unwrap();
        let rest = TimeGrid::new(model.solver.dt, model.solver.t_end, model.solver.dt).unwrap();
        let region = Region::new(GLOBAL);
        stepper.run(&rest, &mut ledger).unwrap();
        let change = region.change();
        assert!(stepper.stats().steps as f64 >= 0.99 * grid.steps() as f64);
        assert_eq!(
            (change.allocations, change.reallocations),
            (0, 0),
            "{name}: {change:?} over {} steps",
            stepper.stats().steps
        );
    }
}

/// A whole run with every standard observer (the energy ledger and its CSV, the impact
/// monitor, the time-history CSV writer, all writing every step) allocates only for what it
/// records, never per step: ip_tip at dt and at dt / 2 (twice the steps and rows, the same 19
/// impacts and contact changes) allocates exactly as often. The writers' buffers are sized
/// once; the monitor's episode lists grow with the impacts alone.
fn a_whole_run_allocates_per_impact_not_per_step() {
    let counts: Vec<(u64, usize, usize)> = [1e-4, 5e-5]
        .into_iter()
        .map(|dt| {
            let mut model = fixture("ip_tip");
            model.solver.dt = dt;
            model.output.every = 1;
            let (mut history, mut energy) = (
                drivetrain::Csv::new(std::io::sink()),
                drivetrain::Csv::new(std::io::sink()),
            );
            let region = Region::new(GLOBAL);
            let mut sim = Simulation::new(model).unwrap();
            let outcome = sim.run(
                drivetrain::Outputs {
                    history: Some(&mut history),
                    energy: Some(&mut energy),
                    ..drivetrain::Outputs::default()
                },
                (),
            );
            let change = region.change();
            outcome.result.unwrap();
            let mesh = &sim.report()[0];
            assert!(outcome.rows as f64 >= 0.5 / dt);
            (
                mesh.impacts,
                mesh.contact_changes.len(),
                change.allocations + change.reallocations,
            )
        })
        .collect();
    assert_eq!(counts[0].0, 19, "{counts:?}");
    assert_eq!(
        counts[0], counts[1],
        "(impacts, contact changes, allocations)"
    );
}
