//! The driveline elements against closed forms: Coulomb friction, clutch stages, transmission
//! error, the restitution contact law, and their energy account.

use std::ops::ControlFlow;

use drivetrain::{Drivetrain, Model, Outputs, Simulation};
use integrator::{Event, History, Observer, State};
use serde_json::json;

fn model(value: serde_json::Value) -> Model {
    let model: Model = serde_json::from_value(value).expect("a model");
    model.validate().unwrap_or_else(|e| panic!("{e:?}"));
    model
}

/// The states at every located event, with the event.
#[derive(Default)]
struct Events(Vec<(Event, f64, Vec<f64>, Vec<f64>)>);

impl Observer<Drivetrain> for Events {
    fn event(&mut self, _: &Drivetrain, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.0
            .push((*event, state.t, state.u.to_vec(), state.v.to_vec()));
        ControlFlow::Continue(())
    }
}

fn run(model: &Model) -> (Simulation, History, Events) {
    let mut sim = Simulation::new(model.clone()).unwrap_or_else(|e| panic!("{e}"));
    let (mut history, mut events) = (History::new(), Events::default());
    sim.run(Outputs::default(), (&mut history, &mut events))
        .result
        .unwrap_or_else(|e| panic!("{e}"));
    (sim, history, events)
}

/// A 1 kg mass on a 1 N/m spring to ground with Coulomb friction of `f` N to ground, released
/// at rest from `x0`.
fn coulomb_oscillator(x0: f64, f: f64) -> Model {
    model(json!({
        "name": "coulomb",
        "dofs": [{"name": "mass", "inertia": 1.0}],
        "springs": [{"name": "spring", "from": "mass", "to": "ground", "stiffness": 1.0}],
        "frictions": [{"name": "rub", "from": "mass", "to": "ground", "torque": f}],
        "initial": [{"dof": "mass", "u": x0}],
        "solver": {"t_end": 30.0, "dt": 1e-3}
    }))
}

/// Released from rest outside the band `|x| <= F / k`, the mass swings about `+-F / k` by half
/// cycles of the undamped oscillator: each turning point is `2 F / k` closer to the origin than
/// the one before, and it sticks at the first one inside the band (Den Hartog, Mechanical
/// Vibrations, 4th ed., sec. 8.1). The turning points are located events (the velocity's
/// reversal), where average acceleration keeps the linear oscillator's amplitude exactly; the
/// remaining error is the bond's pre-slip `F / k_s = 1e-6 m` per reversal, so 1e-5 m bounds
/// five of them with a margin.
#[test]
fn coulomb_friction_turning_points_fall_by_two_f_over_k_and_the_mass_sticks_in_the_band() {
    let (x0, f) = (1.05, 0.1);
    let (_, history, events) = run(&coulomb_oscillator(x0, f));
    // Slides end where the velocity reverses: the forward flag (event 0) or the backward one
    // (event 1) switching off.
    let turns: Vec<f64> = events
        .0
        .iter()
        .filter(|(e, ..)| !e.rising)
        .map(|(_, _, u, _)| u[0])
        .collect();
    let expected = [-0.85, 0.65, -0.45, 0.25, -0.05];
    assert!(turns.len() >= expected.len(), "turns {turns:?}");
    for (k, want) in expected.iter().enumerate() {
        assert!(
            (turns[k] - want).abs() < 1e-5,
            "turn {k}: {} vs {want}",
            turns[k]
        );
    }
    // Stuck at the last one inside the band from then on: no slide begins after it.
    let last_stop = events
        .0
        .iter()
        .filter(|(e, ..)| !e.rising)
        .nth(4)
        .unwrap()
        .1;
    assert!(
        events
            .0
            .iter()
            .all(|(e, t, ..)| !(e.rising && *t > last_stop))
    );
    let end = history.state(history.len() - 1);
    assert!((end.u[0] + 0.05).abs() < 1e-5, "rests at {}", end.u[0]);
    assert!(end.v[0].abs() < 1e-3, "still moving at {}", end.v[0]);
}

/// With a breakaway above the sliding level, a mass at rest in the band `|x| <= F_s / k` holds,
/// and one just outside it slides off.
#[test]
fn a_stuck_mass_holds_below_the_breakaway_level() {
    let mut m = coulomb_oscillator(0.15, 0.1);
    m.frictions[0].breakaway = Some(0.2);
    let (_, history, events) = run(&m);
    assert!(events.0.is_empty(), "{} events", events.0.len());
    let end = history.state(history.len() - 1);
    assert!((end.u[0] - 0.15).abs() < 1e-6, "crept to {}", end.u[0]);
    let mut m = coulomb_oscillator(0.25, 0.1);
    m.frictions[0].breakaway = Some(0.2);
    let (_, _, events) = run(&m);
    assert!(!events.0.is_empty());
}

/// A clutch from a 0.1 kg m^2 inertia to ground, with damping so that it settles, under a
/// constant torque.
fn clutch_under(torque: f64, stages: serde_json::Value) -> Model {
    model(json!({
        "name": "clutch",
        "dofs": [{"name": "hub", "inertia": 0.1}],
        "clutches": [{"name": "damper", "from": "hub", "to": "ground", "stages": stages,
                      "damping": 2.0}],
        "loads": [{"dof": "hub", "signal": {"kind": "constant", "value": torque}}],
        "solver": {"t_end": 5.0, "dt": 1e-3}
    }))
}

/// A two-stage curve (100 N m/rad to 0.1 rad, then 1000 N m/rad): 5 N m settles at 0.05 rad on
/// the first stage, 60 N m at 0.1 + 50 / 1000 = 0.15 rad on the second, and -60 N m (the coast
/// mirror) at -0.15 rad. The damping ratio is at least 0.1, so 5 s is over 30 decay times of
/// the softest stage and the settling error is below 1e-12 of the angle.
#[test]
fn a_two_stage_clutch_settles_on_its_piecewise_linear_curve() {
    let stages = json!([{"stiffness": 100.0, "until": 0.1}, {"stiffness": 1000.0}]);
    for (torque, angle) in [(5.0, 0.05), (60.0, 0.15), (-60.0, -0.15)] {
        let (_, history, events) = run(&clutch_under(torque, stages.clone()));
        let end = history.state(history.len() - 1);
        assert!(
            (end.u[0] - angle).abs() < 1e-9,
            "{torque} N m: {} rad, not {angle}",
            end.u[0]
        );
        // The knee is crossed (overshoot may cross it back and forth) only above it.
        assert_eq!(events.0.is_empty(), torque.abs() < 10.0);
    }
}

/// A clutch of one stage is the linear spring-damper: the same equations, the same steps, the
/// same numbers to round-off.
#[test]
fn a_single_stage_clutch_is_a_linear_spring() {
    let base = |extra: serde_json::Value| {
        let mut v = json!({
            "name": "pair",
            "dofs": [{"name": "a", "inertia": 0.2}, {"name": "b", "inertia": 0.05}],
            "springs": [{"name": "mount", "from": "b", "to": "ground", "stiffness": 50.0}],
            "loads": [{"dof": "a", "signal": {"kind": "harmonic", "amplitude": 10.0,
                                              "omega": 40.0}}],
            "solver": {"t_end": 1.0, "dt": 1e-3}
        });
        for (k, x) in extra.as_object().unwrap() {
            if k == "springs" {
                v["springs"].as_array_mut().unwrap().push(x[0].clone());
            } else {
                v[k] = x.clone();
            }
        }
        model(v)
    };
    let spring = base(json!({"springs": [{"name": "shaft", "from": "a", "to": "b",
                                         "stiffness": 800.0, "damping": 0.3}]}));
    let clutch = base(
        json!({"clutches": [{"name": "shaft", "from": "a", "to": "b",
                                          "stages": [{"stiffness": 800.0}], "damping": 0.3}]}),
    );
    let (_, h1, _) = run(&spring);
    let (_, h2, _) = run(&clutch);
    assert_eq!(h1.len(), h2.len());
    let scale = h1.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (x, y) in h1.u.iter().zip(&h2.u) {
        assert!((x - y).abs() <= 1e-12 * scale, "{x} vs {y}");
    }
}

/// Two gears joined by the mesh alone (b = 0) with a time-periodic transmission error
/// `e = a cos(w t)`: the relative coordinate obeys `m_eff d'' + c (d' - e') + k (d - e) = 0`,
/// whose steady state is `delta = (k + i c w) e / (k - m_eff w^2 + i c w)`. Measured over the
/// last of 100 periods, after the transient (damping ratio 0.05) has decayed by
/// `exp(-zeta w_n t) < 1e-8`; with
/// `w dt <= 0.05` average acceleration's phase error is `(w dt)^2 / 12 <= 2e-4` per radian, and
/// at 0.05 (nearly rigid: delta follows e), 0.4 and 1.6 times resonance (away from the peak) it moves `|H|` by under 1e-3: 5e-3 is
/// the tolerance.
#[test]
fn a_transmission_error_drives_delta_with_the_linear_steady_state() {
    let (j1, j2, r1, r2, k): (f64, f64, f64, f64, f64) = (2e-3, 5e-3, 0.03, 0.05, 1e7);
    let m_eff = 1.0 / (r1 * r1 / j1 + r2 * r2 / j2);
    let wn = (k / m_eff).sqrt();
    let c = 2.0 * 0.05 * (k * m_eff).sqrt();
    let a = 5e-6;
    for ratio in [0.05, 0.4, 1.6] {
        let w = ratio * wn;
        let period = std::f64::consts::TAU / w;
        let dt = (0.05 / w).min(period / 64.0).min(0.05 / wn);
        let m = model(json!({
            "name": "te",
            "dofs": [{"name": "pinion", "inertia": j1}, {"name": "wheel", "inertia": j2}],
            "meshes": [{"name": "mesh", "driver": "pinion", "driven": "wheel",
                        "driver_radius": r1, "driven_radius": r2, "stiffness": k,
                        "damping": c, "backlash": 0.0,
                        "transmission_error": {"harmonics": [
                            {"frequency": w / std::f64::consts::TAU, "amplitude": a}]}}],
            "solver": {"t_end": 100.0 * period, "dt": dt, "max_steps": 1e8},
            "output": {"every": 0}
        }));
        let (sim, history, _) = run(&m);
        let system = sim.system();
        let last = history.t.iter().position(|t| *t >= 99.0 * period).unwrap();
        let amplitude = (last..history.len())
            .map(|i| system.delta(0, history.state(i).u).abs())
            .fold(0.0f64, f64::max);
        let (re, im) = (k - m_eff * w * w, c * w);
        let h = (k * k + (c * w).powi(2)).sqrt() / (re * re + im * im).sqrt();
        assert!(
            (amplitude / (h * a) - 1.0).abs() < 5e-3,
            "w = {ratio} w_n: {amplitude:e} m against {:e} m",
            h * a
        );
    }
}

/// Two gears meeting across their clearance at `v0`, nothing else acting: with the
/// `restitution` law they part at `e v0` (the law of `nonlin::restitution`, Schwager &
/// Poeschel's). Steps of 1/400 of the contact's period resolve it to well under the 5 %
/// asked.
#[test]
fn the_restitution_law_rebounds_at_e_times_the_impact_velocity() {
    let (j1, j2, r1, r2, k): (f64, f64, f64, f64, f64) = (2e-3, 5e-3, 0.03, 0.05, 1e7);
    let m_eff = 1.0 / (r1 * r1 / j1 + r2 * r2 / j2);
    let period = std::f64::consts::TAU * (m_eff / k).sqrt();
    let (b, v0) = (1e-4, 0.2);
    for e in [0.3, 0.6, 0.9] {
        // The pinion turns at v0 / r1 relative to the wheel, starting in the middle of the
        // clearance: contact at b / v0 = 0.5 ms, over by about half a period later.
        let m = model(json!({
            "name": "bounce",
            "dofs": [{"name": "pinion", "inertia": j1}, {"name": "wheel", "inertia": j2}],
            "meshes": [{"name": "mesh", "driver": "pinion", "driven": "wheel",
                        "driver_radius": r1, "driven_radius": r2, "stiffness": k,
                        "backlash": 2.0 * b, "contact_law": "restitution",
                        "restitution": e}],
            "initial": [{"dof": "pinion", "v": v0 / r1}],
            "solver": {"t_end": b / v0 + 0.75 * period, "dt": period / 400.0}
        }));
        let (sim, history, events) = run(&m);
        let system = sim.system();
        // Touch and release: the drive flank's flag on, then off.
        let flags: Vec<bool> = events.0.iter().map(|(ev, ..)| ev.rising).collect();
        assert_eq!(flags, [true, false], "e = {e}");
        let end = history.state(history.len() - 1);
        let rebound = -system.delta(0, end.v);
        assert!(
            (rebound / (e * v0) - 1.0).abs() < 0.05,
            "e = {e}: {rebound} m/s against {}",
            e * v0
        );
    }
}

/// The ledger books the slider's work as dissipation: the Coulomb oscillator and a clutch
/// with hysteresis under a harmonic torque balance as the piecewise-linear fixtures do, to the
/// Newton tolerance and round-off (located events, average acceleration: the scheme's
/// discrete energy identity, see `EnergyLedger`).
#[test]
fn friction_and_hysteresis_work_is_accounted_for() {
    let clutch = model(json!({
        "name": "hysteresis",
        "dofs": [{"name": "flywheel", "inertia": 0.2}, {"name": "hub", "inertia": 0.02}],
        "clutches": [{"name": "damper", "from": "flywheel", "to": "hub",
                      "stages": [{"stiffness": 300.0, "until": 0.05}, {"stiffness": 3000.0}],
                      "coast_stages": [{"stiffness": 500.0, "until": 0.02},
                                       {"stiffness": 3000.0}],
                      "hysteresis": 3.0, "damping": 0.05}],
        "springs": [{"name": "shaft", "from": "hub", "to": "ground", "stiffness": 2000.0}],
        "loads": [{"dof": "flywheel", "signal": {"kind": "harmonic", "amplitude": 60.0,
                                                 "omega": 60.0}}],
        "solver": {"t_end": 2.0, "dt": 1e-4}
    }));
    for m in [coulomb_oscillator(1.05, 0.1), clutch] {
        let mut sim = Simulation::new(m.clone()).unwrap();
        let mut events = Events::default();
        sim.run(Outputs::default(), &mut events).result.unwrap();
        let b = sim.energy().balance();
        let e = sim.energy().energy();
        assert!(e.dissipated > 0.1 * b.scale, "{}: {e:?}", m.name);
        assert!(b.relative <= 1e-9, "{}: {b:?}", m.name);
        assert!(events.0.len() > 4, "{}: {} events", m.name, events.0.len());
    }
}

/// The driveline fixture's tip-in: both meshes leave their back flanks after the torque
/// reverses at 1 s and impact their drive flanks (clunk at the gearbox and the final drive),
/// and the account of the clutch's hysteresis and the rolling resistance balances.
#[test]
fn the_driveline_tip_in_clunks_at_the_gearbox_and_the_final_drive() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/driveline_tip_in.json");
    let mut model = Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
    model.output.every = 0;
    let (sim, _, _) = run(&model);
    for (name, mesh) in ["gear2", "final_drive"].iter().zip(sim.report()) {
        assert_eq!(&mesh.name, name);
        assert!(mesh.drive_impacts >= 3, "{name}: {mesh:?}");
        let first = mesh.episodes.iter().find(|e| e.impact).expect("an impact");
        assert!(first.start > 1.0 && first.start < 1.06, "{name}: {first:?}");
        assert!(first.impact_velocity > 0.01, "{name}: {first:?}");
    }
    let b = sim.energy().balance();
    assert!(b.relative <= 1e-9, "{b:?}");
}

/// The memoryless driveline laws against the independent reference (its own equations for a
/// staged clutch, a mesh's stiffness variation in the driver's angle, a time-periodic
/// transmission error and the no-tension release; DOP853 landing on every event): a rattling
/// pair behind an asymmetric two-stage clutch. Newmark's global error is `O(dt^2)`: halving
/// the step divides the largest deviation of `delta` by about 4 (between 3 and 5.5, the
/// constant shifting a little as contact times move), and at the finer step it is below 1e-3
/// of the half-clearance (`(w dt)^2 / 12` of the motion at the meshes' 3.6 kHz, ~2e-5 of it).
#[test]
fn the_memoryless_driveline_laws_converge_to_the_reference() {
    let model_at = |dt: f64| {
        model(json!({
            "name": "rattle",
            "dofs": [{"name": "engine", "inertia": 0.05}, {"name": "pinion", "inertia": 2e-3},
                     {"name": "wheel", "inertia": 5e-3}],
            "clutches": [{"name": "damper", "from": "engine", "to": "pinion",
                          "stages": [{"stiffness": 40.0, "until": 0.02}, {"stiffness": 400.0}],
                          "coast_stages": [{"stiffness": 80.0, "until": 0.01},
                                           {"stiffness": 300.0}],
                          "damping": 0.05}],
            "meshes": [{"name": "mesh", "driver": "pinion", "driven": "wheel",
                        "driver_radius": 0.03, "driven_radius": 0.05, "stiffness": 1e6,
                        "damping": 40.0, "backlash": 2e-4, "contact_law": "no_tension",
                        "stiffness_variation": {"teeth": 20, "harmonics": [
                            {"order": 1, "amplitude": 0.2}]},
                        "transmission_error": {"harmonics": [
                            {"frequency": 35.0, "amplitude": 2e-5, "phase": 0.3}]}}],
            "springs": [{"name": "axle", "from": "wheel", "to": "ground", "stiffness": 200.0,
                         "damping": 0.2}],
            "loads": [{"dof": "engine", "signal": {"kind": "harmonic", "amplitude": 3.0,
                                                   "omega": 60.0, "offset": 0.5}}],
            "solver": {"t_end": 0.4, "dt": dt},
            "output": {"every": 1, "events": false}
        }))
    };
    let deviation = |dt: f64| {
        let m = model_at(dt);
        let (sim, history, events) = run(&m);
        assert!(events.0.len() > 10, "{} events: no rattle", events.0.len());
        let eq = reference::Equations::new(&m).unwrap();
        let (u0, v0) = eq.initial();
        let options = reference::Options::default();
        let sol = reference::solve(&eq, 0.0, u0, v0, &history.t, &options).unwrap();
        (0..history.len())
            .map(|k| {
                let a = sim.system().delta(0, history.state(k).u);
                (a - eq.delta(0, sol.history.state(k).u)).abs()
            })
            .fold(0.0, f64::max)
    };
    let (coarse, fine) = (deviation(2e-5), deviation(1e-5));
    let ratio = coarse / fine;
    assert!(
        (3.0..5.5).contains(&ratio),
        "{coarse:e} -> {fine:e}: ratio {ratio}"
    );
    assert!(fine < 1e-3 * 1e-4, "{fine:e} m");
}

/// A mesh's stiffness variation and transmission error feed energy in; the ledger books their
/// power `dV/dt` at constant deflection with the loads' work, by the trapezoidal rule, so the
/// balance closes to `O(dt^2)`: halving the step divides the residual by about 4.
#[test]
fn the_excitations_work_closes_the_energy_balance() {
    let at = |dt: f64| {
        let m = model(json!({
            "name": "excited",
            "dofs": [{"name": "pinion", "inertia": 2e-3}, {"name": "wheel", "inertia": 5e-3}],
            "meshes": [{"name": "mesh", "driver": "pinion", "driven": "wheel",
                        "driver_radius": 0.03, "driven_radius": 0.05, "stiffness": 1e7,
                        "damping": 30.0, "backlash": 0.0,
                        "stiffness_variation": {"harmonics": [
                            {"frequency": 150.0, "amplitude": 0.3}]},
                        "transmission_error": {"harmonics": [
                            {"frequency": 400.0, "amplitude": 5e-6, "phase": 1.0}]}}],
            "solver": {"t_end": 0.05, "dt": dt}
        }));
        let mut sim = Simulation::new(m).unwrap();
        sim.run(Outputs::default(), ()).result.unwrap();
        sim.energy().balance()
    };
    let (coarse, fine) = (at(2e-6), at(1e-6));
    let ratio = coarse.max_abs_residual / fine.max_abs_residual;
    assert!((3.0..5.5).contains(&ratio), "{coarse:?} -> {fine:?}");
    assert!(fine.relative < 1e-5, "{fine:?}");
}
