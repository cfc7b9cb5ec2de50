//! A stepped sine is a continuation: each frequency starts from the whole state the last one
//! ended on, every element's history included. On a friction oscillator whose bond is soft
//! enough to hold a measurable stretch, the sweep equals one long run through the same load
//! history, and differs from a sweep that resets the history at each frequency (carrying only
//! the angles and speeds, as a restart from a model file does).

use analysis::frf::{self, Direction, Spec};
use drivetrain::{Initial, Model, Signal, Simulation};
use serde_json::json;

/// A flywheel on a shaft to ground, with Coulomb friction to ground through a soft bond
/// (stick stiffness the shaft's), under a mean torque and a harmonic one.
fn oscillator() -> Model {
    let m = json!({
        "name": "stick_slip",
        "dofs": [{"name": "wheel", "inertia": 0.01}],
        "springs": [{"name": "shaft", "from": "wheel", "to": "ground", "stiffness": 100.0,
                     "damping": 0.02}],
        "frictions": [{"name": "drag", "from": "wheel", "to": "ground", "torque": 1.0,
                       "breakaway": 1.0, "stick_stiffness": 100.0}],
        "loads": [{"dof": "wheel", "signal": {"kind": "harmonic", "offset": 0.5,
                                              "amplitude": 3.0, "omega": 60.0}}],
        "solver": {"t_end": 1.0, "dt": 2e-5}
    });
    Model::from_json(&m.to_string(), "stick_slip").unwrap()
}

fn spec(frequencies: Vec<f64>) -> Spec {
    Spec {
        load: 0,
        frequencies,
        directions: vec![Direction::Up],
        tol: 1e-6,
        max_periods: 400,
        min_steps: 500,
    }
}

/// Where the sweep starts: the equilibrium under the mean load.
fn sweep_start(model: &Model) -> f64 {
    let mut mean = model.clone();
    mean.loads[0].signal = Signal::Constant { value: 0.5 };
    let system = drivetrain::Drivetrain::new(&mean).unwrap();
    system.static_point(0.0, &[0.0]).unwrap().u[0]
}

#[test]
fn a_stepped_sine_carries_the_frictions_history_as_one_long_run_does() {
    let model = oscillator();
    let frequencies = vec![8.0, 14.0, 20.0, 30.0, 45.0];
    let sweep = frf::run(
        &valid(model.clone()),
        "stick_slip",
        &spec(frequencies.clone()),
        &|| {},
    )
    .unwrap();
    assert!(sweep.failure.is_none(), "{:?}", sweep.failure);
    let u_sweep: Vec<f64> = sweep.points.iter().map(|p| p.poincare[0].u[0]).collect();

    // The same sweep with the history reset at each frequency: each one a sweep of its own
    // from the last one's angle and speed.
    let mut start: Option<(f64, f64)> = None;
    let mut u_reset = Vec::new();
    for &f in &frequencies {
        let mut m = model.clone();
        if let Some((u, v)) = start {
            m.initial = vec![Initial {
                dof: "wheel".into(),
                u,
                v,
            }];
        }
        let one = frf::run(&valid(m), "stick_slip", &spec(vec![f]), &|| {}).unwrap();
        let p = &one.points[0];
        start = Some((p.poincare[0].u[0], p.poincare[0].v[0]));
        u_reset.push(p.poincare[0].u[0]);
    }

    // One long run through the load the sweep applied: each frequency for the periods it
    // took to settle, its phase continuous, sampled 200 times a period.
    let (mut times, mut values, mut t0) = (Vec::new(), Vec::new(), 0.0);
    let mut ends = Vec::new();
    for p in &sweep.points {
        let f = p.frequency_hz;
        let periods = p.periods_to_settle;
        let samples = 200 * periods;
        for k in 0..samples {
            let tau = f64::from(k) / (200.0 * f);
            times.push(t0 + tau);
            values.push(0.5 + 3.0 * (std::f64::consts::TAU * f * tau).sin());
        }
        t0 += f64::from(periods) / f;
        ends.push(t0);
    }
    times.push(t0);
    values.push(0.5);
    let mut long = model.clone();
    long.loads[0].signal = Signal::Table { times, values };
    long.solver.t_end = t0;
    long.solver.dt = 2e-6;
    long.output.every = 0;
    // The sweep's first frequency starts from the mean load's equilibrium, at rest.
    long.initial = vec![Initial {
        dof: "wheel".into(),
        u: sweep_start(&model),
        v: 0.0,
    }];
    let mut sim = Simulation::new(long).unwrap();
    let mut u_long = Vec::new();
    for &t in &ends {
        sim.advance_to(t.min(t0)).unwrap();
        u_long.push(sim.state().u[0]);
    }
    // The long run's load is the sine interpolated linearly between samples, off by
    // `(omega h)^2 / 8` = 1.2e-4 of its 3 N m amplitude: 3.7e-4 N m, which moves the stuck
    // wheel (200 N m/rad in all) by 1.9e-6 rad; the two step sizes' own errors are smaller
    // ((omega dt)^2 / 12 of the motion, 3e-6 relative at the sweep's coarsest step). A
    // tolerance of 1e-5 rad is five times that; the history reset moves the stuck wheel by
    // up to the bond's share of the breakaway, 1 N m / 200 N m/rad = 5e-3 rad.
    for (k, f) in frequencies.iter().enumerate() {
        assert!(
            (u_sweep[k] - u_long[k]).abs() <= 1e-5,
            "{f} Hz: the sweep at {} rad, the long run at {} rad",
            u_sweep[k],
            u_long[k]
        );
    }
    assert_eq!(u_sweep[0], u_reset[0], "the first frequency starts alike");
    // Where the wheel sticks through the period (30 and 45 Hz), where it stuck depends on
    // the bond's stretch, which only the continuation keeps.
    for k in [3, 4] {
        assert!(
            (u_sweep[k] - u_reset[k]).abs() >= 1e-4,
            "{} Hz: the sweep at {} rad, the reset one at {} rad",
            frequencies[k],
            u_sweep[k],
            u_reset[k]
        );
    }
}

/// A model validated, as the analyses take it.
fn valid(model: drivetrain::Model) -> drivetrain::Valid {
    drivetrain::Valid::new(model, "test").unwrap_or_else(|e| panic!("{e}"))
}
