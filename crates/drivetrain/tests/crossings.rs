//! Flank crossings inside one step: a free flight that touches a flank and leaves it between two
//! step ends on the same side is found from the step's cubic interpolant, located and landed
//! on, at fixed and at adaptive steps; a start on the flank at rest terminates and balances.
//!
//! The motion: two gears of inertia `J = 0.5 kg m^2` on base radii `r = 0.01 m`, the driven one
//! free, the driver started at `w0` against a constant torque `-T`. In the clearance the mesh
//! deflection `delta = r (theta_in - theta_out)` is the parabola
//! `delta(t) = r (w0 t - T t^2 / (2 J))`, at most `delta_p = r w0 t_p / 2` at `t_p = J w0 / T`,
//! so it first reaches the half clearance `b` at `t_c = t_p (1 - sqrt(1 - b / delta_p))` with
//! `delta' = r w0 sqrt(1 - b / delta_p)`. Every Newmark scheme integrates a constant
//! acceleration exactly, so the located contact differs from `t_c` only by the bracket of the
//! event search, `Events::tol` times the step it was found in.

use drivetrain::{Model, Outputs, Simulation};
use integrator::Stats;
use serde_json::json;

const J: f64 = 0.5;
const R: f64 = 0.01;
const B: f64 = 5e-4;
/// The time of the parabola's peak (s).
const T_PEAK: f64 = 1.0;

/// The two gears with a mesh of `damping` (N s/m), the driven one free unless `sections`
/// adds a shaft; `sections` gives the loads, initial state, solver and anything else.
fn pair(name: &str, damping: f64, sections: serde_json::Value) -> Model {
    let mut doc = json!({
        "name": name,
        "dofs": [{"name": "gear_in", "inertia": J}, {"name": "gear_out", "inertia": J}],
        "meshes": [{"name": "mesh", "driver": "gear_in", "driven": "gear_out",
                    "driver_radius": R, "driven_radius": R, "stiffness": 1e8,
                    "damping": damping, "backlash": 2.0 * B, "alpha": 0.0}],
        "output": {"every": 0}
    });
    for (key, value) in sections.as_object().expect("model sections") {
        doc[key] = value.clone();
    }
    Model::from_json(&doc.to_string(), &format!("{name}.json")).unwrap()
}

/// The closed form of the first contact: time (s), `delta'` there (m/s) and `|delta''|` (m/s^2).
struct Contact {
    t: f64,
    speed: f64,
    decel: f64,
}

/// The pair with its peak deflection at `(1 + depth) b` and the given solver settings.
fn touching(depth: f64, solver: serde_json::Value) -> (Model, Contact) {
    let delta_p = (1.0 + depth) * B;
    let w0 = 2.0 * delta_p / (R * T_PEAK);
    let torque = J * w0 / T_PEAK;
    let model = pair(
        "touching",
        0.0,
        json!({
            "loads": [{"dof": "gear_in", "signal": {"kind": "constant", "value": -torque}}],
            "initial": [{"dof": "gear_in", "u": 0.0, "v": w0}],
            "solver": solver
        }),
    );
    let root = (1.0 - 1.0 / (1.0 + depth)).sqrt();
    let contact = Contact {
        t: T_PEAK * (1.0 - root),
        speed: R * w0 * root,
        decel: R * torque / J,
    };
    (model, contact)
}

/// Runs `model` and checks its first impact against the closed form: the time to the event
/// bracket `tol h_max` (h_max the longest step the run may take), the impact velocity to what
/// the deflection's acceleration `r T / J` changes over that bracket.
/// Returns the run's work counters.
fn assert_first_impact(model: Model, closed: &Contact, h_max: f64) -> Stats {
    let tol = model.solver.events().tol;
    let mut sim = Simulation::new(model).unwrap();
    // Steps far longer than the contact mode allows are the point here (a touch found
    // between two free step ends): the scheme is let past its limit, which matters only once
    // the gears are in contact.
    sim.allow_unstable(true);
    sim.run(Outputs::default(), ()).result.unwrap();
    let stats = sim.stats();
    let mesh = &sim.report()[0];
    let t = mesh.first_contact_time.expect("the touch is found");
    let bracket = tol * h_max + 1e-15;
    assert!(
        t >= closed.t - 1e-15 && t - closed.t <= bracket,
        "contact at {t}, closed form {}, bracket {bracket}",
        closed.t
    );
    let first = &mesh.episodes[0];
    assert!(first.impact);
    assert!(
        (first.impact_velocity - closed.speed).abs()
            <= closed.decel * bracket + 1e-12 * closed.speed,
        "impact velocity {} against {}",
        first.impact_velocity,
        closed.speed
    );
    stats
}

/// Steps of 2/3 s put a shallow excursion past the flank, from a barely touching one (1e-6 b
/// deep, in contact for 2e-3 s) to one a tenth of b deep, inside the second step; a single step
/// of 2 s holds a deep one (half of b). Both ends of that step lie in the clearance, so only
/// its interpolant shows the contact.
#[test]
fn a_touch_between_two_free_step_ends_is_located() {
    let third = 2.0 * T_PEAK / 3.0;
    for scheme in ["average_acceleration", "linear_acceleration"] {
        for (depth, dt) in [
            (1e-6, third),
            (1e-2, third),
            (0.1, third),
            (0.5, 2.0 * T_PEAK),
        ] {
            let (model, closed) = touching(
                depth,
                json!({"t_end": 2.0 * T_PEAK, "dt": dt, "scheme": scheme}),
            );
            let delta =
                |t: f64| 2.0 * (1.0 + depth) * B * (t / T_PEAK - 0.5 * (t / T_PEAK).powi(2));
            let holder = (closed.t / dt).floor() * dt;
            assert!(delta(holder) < B && delta(holder + dt) < B, "depth {depth}");
            let stats = assert_first_impact(model, &closed, dt);
            assert!(stats.probes >= 1, "{scheme}, depth {depth}: {stats:?}");
        }
    }
}

/// Adaptive steps grow fivefold at a time in free flight, where the error estimate vanishes:
/// from 1 ms they leap over the whole excursion unless the interpolant is checked.
#[test]
fn adaptive_steps_do_not_leap_over_a_touch() {
    for depth in [1e-6, 1e-2, 0.5] {
        let (model, closed) = touching(
            depth,
            json!({"t_end": 2.0, "dt": 1e-3, "adaptive": {"tol": 1e-6, "dt_min": 1e-9, "dt_max": 1.5}}),
        );
        assert_first_impact(model, &closed, 1.5);
    }
}

/// A start on the drive flank at rest with the torque into it: the deflection leaves the flank
/// at zero speed and returns to it at zero speed every contact period, a graze at each return.
/// The run terminates with a bounded number of extra steps, and under average acceleration the
/// energy balances as for any located piecewise-linear run: the contact force vanishes at the flank, so where in its
/// bracket an event is landed costs no work.
#[test]
fn a_start_on_the_flank_at_rest_terminates_and_balances() {
    for scheme in ["average_acceleration", "linear_acceleration"] {
        let model = pair(
            "on_the_flank",
            0.0,
            json!({
                "loads": [{"dof": "gear_in", "signal": {"kind": "constant", "value": 0.45}}],
                "initial": [{"dof": "gear_in", "u": B / R, "v": 0.0}],
                "solver": {"t_end": 0.2, "dt": 1e-3, "scheme": scheme}
            }),
        );
        let mut sim = Simulation::new(model).unwrap();
        sim.run(Outputs::default(), ()).result.unwrap();
        let stats = sim.stats();
        // The contact period is 2 pi / 200 s = 31 ms: about 6 grazes in 200 grid steps, each
        // with at most a few landings and probes.
        assert!(stats.steps <= 200 + 6 * 8, "{scheme}: {stats:?}");
        // Linear acceleration's residual holds its own algorithmic energy (see `EnergyLedger`).
        if scheme == "average_acceleration" {
            let balance = sim.energy().balance();
            assert!(balance.relative <= 1e-10, "{balance:?}");
        }
        let mesh = &sim.report()[0];
        // The start is on the flank to round-off, `|delta - b| <= eps b`: the contact begins
        // once the deflection's acceleration `r T / J` has crossed that gap.
        let gap_time = (2.0 * f64::EPSILON * B / (R * 0.45 / J)).sqrt();
        assert!(
            mesh.first_contact_time.unwrap() <= gap_time + 1e-13,
            "{mesh:?}"
        );
    }
}

/// A run whose error estimate keeps the step at `dt_min`: `t + dt_min - t` rounds to a step an
/// ulp longer than `dt_min` at most times `t`, which must not count as a step that may still
/// shrink (it was rejected and retried at the same length forever). From rest under a harmonic
/// torque the first steps sit at `dt_min`; the run ends, with few steps, and follows the
/// reference to a small part of the clearance.
#[test]
fn adaptive_steps_held_at_dt_min_go_on() {
    let model = pair(
        "harmonic_from_rest",
        5e4,
        json!({
            "springs": [{"name": "shaft", "from": "gear_out", "to": "ground", "stiffness": 10.0}],
            "loads": [{"dof": "gear_in", "signal": {"kind": "harmonic", "amplitude": 0.45, "omega": 20.0}}],
            "solver": {"t_end": 1.0, "dt": 1e-3,
                       "adaptive": {"tol": 1e-6, "dt_min": 1e-6, "dt_max": 1e-2}}
        }),
    );
    let mut sim = Simulation::new(model.clone()).unwrap();
    let mut history = integrator::History::new();
    sim.run(Outputs::default(), &mut history).result.unwrap();
    let steps = sim.stats().steps;
    // At most every step at dt_min: 1e6; the estimate lets them grow to a few thousand.
    assert!(steps < 100_000, "{steps} steps");
    let eq = reference::Equations::new(&model).unwrap();
    let (u0, v0) = eq.initial();
    let sol =
        reference::solve(&eq, 0.0, u0, v0, &history.t, &reference::Options::default()).unwrap();
    let worst = (0..history.len())
        .map(|k| {
            (sim.system().delta(0, history.state(k).u) - eq.delta(0, sol.history.state(k).u)).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-2 * B,
        "delta off the reference by {worst} m over {steps} steps"
    );
}

/// The adaptive run counts the rejections of the first step tried after a located event among
/// its rejections: no more of them than events or rejections, and none without location.
#[test]
fn rejections_after_events_are_counted_among_the_rejections() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/ip_b1mm.json");
    for locate in [true, false] {
        let mut model = Model::from_path(&path).unwrap();
        model.solver.locate_events = locate;
        model.solver.adaptive = Some(drivetrain::AdaptiveOptions {
            tol: 1e-8,
            dt_min: 1e-9,
            dt_max: 1e-2,
        });
        let mut sim = Simulation::new(model).unwrap();
        sim.integrate(()).unwrap();
        let stats = sim.stats();
        assert!(
            stats.rejected_after_event <= stats.rejected.min(stats.events),
            "{stats:?}"
        );
        if locate {
            assert!(stats.events > 0, "{stats:?}");
        } else {
            assert_eq!(stats.rejected_after_event, 0, "{stats:?}");
        }
    }
}
