//! Integrates a model with no observers attached (no output, no energy account, no impact
//! monitor): the engine's own cost, for profiling.
//!
//! `integrate MODEL [DT] [T_END]`, with MODEL a model file, or one of the benches' generated
//! models: `chain:N` (`examples::chain`, 200 steps of 1e-4 s) or `rattle:N:BACKLASH`
//! (`examples::rattling_chain`, backlash in m, 2,000 steps of 1e-4 s). `integrate MODEL --json`
//! prints the model file instead (for `clunk simulate`).

use std::path::PathBuf;

use drivetrain::{Model, Simulation, examples};

fn model(spec: &str) -> Model {
    let parts: Vec<&str> = spec.split(':').collect();
    let number = |s: &str| -> f64 { s.parse().unwrap_or_else(|_| panic!("{s}: not a number")) };
    match parts.as_slice() {
        ["chain", n] => examples::chain(number(n) as usize, 1e-4, 0.02),
        ["rattle", n, b] => examples::rattling_chain(number(n) as usize, 1e-4, 0.2, number(b)),
        _ => Model::from_path(&PathBuf::from(spec)).unwrap_or_else(|e| panic!("{e}")),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let spec = args.next().expect("usage: integrate MODEL [DT] [T_END]");
    let mut model = model(&spec);
    let mut args = args.peekable();
    if args.peek().is_some_and(|a| a == "--json") {
        println!(
            "{}",
            serde_json::to_string_pretty(&model).expect("a model serializes")
        );
        return;
    }
    if let Some(dt) = args.next() {
        model.solver.dt = dt.parse().expect("DT (s)");
    }
    if let Some(t_end) = args.next() {
        model.solver.t_end = t_end.parse().expect("T_END (s)");
    }
    let mut sim = Simulation::new(model).unwrap_or_else(|e| panic!("{e}"));
    sim.integrate(()).unwrap_or_else(|e| panic!("{e}"));
    let stats = sim.stepper().stats();
    let u = sim.state().u;
    println!(
        "t = {} s, u[0] = {}, u[last] = {}, {} steps, {} Newton iterations, {} factorizations",
        sim.state().t,
        u[0],
        u[u.len() - 1],
        stats.steps,
        stats.iterations,
        stats.factorizations
    );
}
