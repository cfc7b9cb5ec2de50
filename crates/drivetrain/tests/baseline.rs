//! The benches' hand-written yardsticks (`crates/baseline`) do the general engine's work: the
//! same steps, the same crossings, the same states to round-off. A yardstick that drifted from
//! the engine would time other work.

use std::path::PathBuf;

use baseline::{CubicOscillator, ImpactPair};
use drivetrain::{Model, Simulation};

fn fixture(name: &str) -> (Model, serde_json::Value) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../fixtures/{name}.json"));
    let text = std::fs::read_to_string(&path).expect("fixture");
    (
        Model::from_path(&path).expect("a valid fixture"),
        serde_json::from_str(&text).expect("JSON"),
    )
}

/// The impact pair over its whole 5 s (18 impacts at dt = 1e-5 and 1e-4) ends where clunk ends,
/// to 1e-12 of the state's scale, having located as many switches.
#[test]
fn the_impact_pair_yardstick_steps_as_clunk_does() {
    for dt in [1e-4, 1e-5] {
        let (mut model, json) = fixture("ip_b1mm");
        model.solver.dt = dt;
        model.output.every = 0;
        let mut sim = Simulation::new(model).expect("valid");
        sim.integrate(()).expect("run");
        let steps = sim.grid().expect("a grid").steps();
        let pair = ImpactPair::from_model(&json);
        let (end, switches) = pair.run_from_rest(dt, steps);
        let state = sim.state();
        assert_eq!(switches, sim.stats().events, "dt = {dt}");
        assert_eq!(end.regime, [state.regime[0], state.regime[1]]);
        assert_eq!(end.t, state.t);
        for (name, ours, theirs) in [
            ("u", end.u, state.u),
            ("v", end.v, state.v),
            ("a", end.a, state.a),
        ] {
            let scale = ours.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..2 {
                let gap = (ours[i] - theirs[i]).abs();
                assert!(
                    gap <= 1e-12 * scale,
                    "dt = {dt}: {name}[{i}] {} against {}",
                    ours[i],
                    theirs[i]
                );
            }
        }
    }
}

/// The cubic oscillator's 40,000 full-Newton steps end where clunk's do, to 1e-12, with the
/// same Newton iterations.
#[test]
fn the_cubic_yardstick_iterates_as_clunk_does() {
    let (model, json) = fixture("sdof_force1_neg");
    let dt = model.solver.dt;
    let mut sim = Simulation::new(model).expect("valid");
    sim.integrate(()).expect("run");
    let steps = sim.grid().expect("a grid").steps();
    let osc = CubicOscillator::from_model(&json);
    let ([u, v, a], iterations) = osc.run(0.0, 0.0, dt, steps).expect("converges");
    let state = sim.state();
    assert_eq!(iterations, sim.stats().iterations);
    for (ours, theirs) in [(u, state.u[0]), (v, state.v[0]), (a, state.a[0])] {
        assert!(
            (ours - theirs).abs() <= 1e-12 * u.abs().max(1.0),
            "{ours} against {theirs}"
        );
    }
}
