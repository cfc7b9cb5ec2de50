//! The step loop allocates nothing once set up: every buffer the stepper, the tangent cache
//! and the energy ledger need is sized at construction or at the first step. Counted with an
//! instrumented global allocator, in a test binary of its own so that no other test allocates
//! meanwhile.

use std::alloc::System;
use std::path::PathBuf;

use drivetrain::{EnergyLedger, Model, Simulation};
use integrator::TimeGrid;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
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
