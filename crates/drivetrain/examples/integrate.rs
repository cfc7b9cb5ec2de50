//! Integrates a model with no observers attached (no output, no energy account, no impact
//! monitor): the engine's own cost, for profiling. `integrate MODEL [DT] [T_END]`.

use std::path::PathBuf;

use drivetrain::{Model, Simulation};

fn main() {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().expect("usage: integrate MODEL [DT] [T_END]"));
    let mut model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    if let Some(dt) = args.next() {
        model.solver.dt = dt.parse().expect("DT (s)");
    }
    if let Some(t_end) = args.next() {
        model.solver.t_end = t_end.parse().expect("T_END (s)");
    }
    let mut sim = Simulation::new(model).unwrap_or_else(|e| panic!("{e}"));
    sim.integrate(()).unwrap_or_else(|e| panic!("{e}"));
    let stats = sim.stepper().stats();
    println!(
        "t = {} s, u = {:?}, {} Newton iterations",
        sim.state().t,
        sim.state().u,
        stats.iterations
    );
}
