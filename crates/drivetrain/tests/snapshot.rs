//! Runs saved and resumed: a run restored from a snapshot or a checkpoint and run on gives the
//! uninterrupted run's numbers to the bit (states, rows, impact report, energy account,
//! counters), whatever the point; foreign snapshots are refused with what is wrong; a snapshot's
//! size does not grow with the run.

use std::cell::RefCell;

use drivetrain::{
    Checkpoint, Checkpoints, Columns, Model, Outputs, SNAPSHOT_FORMAT, Simulation, Snapshot,
    SnapshotError,
};
use serde_json::{Value, json};

fn fixture(name: &str) -> Model {
    let path = format!("{}/../../fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Model::read(std::path::Path::new(&path)).unwrap()
}

fn model(v: Value) -> Model {
    Model::from_json(&v.to_string(), "test").unwrap()
}

/// Every element kind in one model: a staged clutch with hysteresis, Coulomb friction, a
/// cubic spring, a no-tension mesh with stiffness variation and transmission error, and a
/// restitution mesh, under a harmonic and a stepped load.
fn every_kind(solver: Value) -> Model {
    model(json!({
        "name": "every_kind",
        "dofs": [{"name": "engine", "inertia": 0.05}, {"name": "pinion", "inertia": 2e-3},
                 {"name": "wheel", "inertia": 5e-3}, {"name": "out", "inertia": 4e-3}],
        "clutches": [{"name": "damper", "from": "engine", "to": "pinion",
                      "stages": [{"stiffness": 40.0, "until": 0.02}, {"stiffness": 400.0}],
                      "hysteresis": 0.3, "damping": 0.05}],
        "frictions": [{"name": "drag", "from": "out", "to": "ground", "torque": 0.05,
                       "viscous": 1e-3}],
        "meshes": [{"name": "mesh", "driver": "pinion", "driven": "wheel",
                    "driver_radius": 0.03, "driven_radius": 0.05, "stiffness": 1e6,
                    "damping": 40.0, "backlash": 2e-4, "contact_law": "no_tension",
                    "stiffness_variation": {"teeth": 20, "harmonics": [
                        {"order": 1, "amplitude": 0.2}]},
                    "transmission_error": {"harmonics": [
                        {"frequency": 35.0, "amplitude": 2e-5, "phase": 0.3}]}},
                   {"name": "final", "driver": "wheel", "driven": "out",
                    "driver_radius": 0.04, "driven_radius": 0.04, "stiffness": 5e5,
                    "backlash": 1e-4, "contact_law": "restitution", "restitution": 0.6}],
        "springs": [{"name": "axle", "from": "out", "to": "ground", "stiffness": 200.0,
                     "damping": 0.2, "cubic": 5e3}],
        "loads": [{"dof": "engine", "signal": {"kind": "harmonic", "amplitude": 3.0,
                                               "omega": 60.0, "offset": 0.5}},
                  {"dof": "out", "signal": {"kind": "steps", "times": [0.1],
                                            "values": [-0.4]}}],
        "solver": solver,
        "output": {"every": 1}
    }))
}

/// The solvers every case runs under: fixed and adaptive, located and not, a scheme with
/// numerical damping.
fn solvers() -> Vec<Value> {
    vec![
        json!({"t_end": 0.2, "dt": 1e-4}),
        json!({"t_end": 0.2, "dt": 1e-4, "locate_events": false}),
        json!({"t_end": 0.2, "dt": 1e-4, "scheme": "generalized_alpha", "rho_inf": 0.8}),
        json!({"t_end": 0.2, "dt": 1e-4, "adaptive": {"tol": 1e-5, "dt_min": 1e-9,
                                                      "dt_max": 1e-3}}),
    ]
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The whole run: its history columns and the simulation at its end.
fn whole(m: &Model) -> (Columns, Simulation) {
    let mut sim = Simulation::new(m.clone()).unwrap();
    let mut cols = Columns::new();
    let out = sim.run(
        Outputs {
            history: Some(&mut cols),
            ..Outputs::default()
        },
        (),
    );
    out.result.unwrap();
    (cols, sim)
}

/// Every checkpoint of a run with checkpoints every `every` s, as bytes, and its history.
fn checkpointed(m: &Model, every: f64) -> (Columns, Vec<Vec<u8>>) {
    let mut sim = Simulation::new(m.clone()).unwrap();
    let mut cols = Columns::new();
    let saved = RefCell::new(Vec::new());
    let mut save = |c: &Checkpoint| {
        saved.borrow_mut().push(c.to_bytes());
        Ok(())
    };
    let out = sim.run_with(
        Outputs {
            history: Some(&mut cols),
            ..Outputs::default()
        },
        (),
        Some(Checkpoints {
            every,
            save: &mut save,
        }),
    );
    out.result.unwrap();
    (cols, saved.into_inner())
}

/// The same end as the uninterrupted run, to the bit.
fn assert_same_end(a: &Simulation, b: &Simulation, what: &str) {
    let (sa, sb) = (a.state(), b.state());
    assert_eq!(sa.t.to_bits(), sb.t.to_bits(), "{what}: t");
    assert_eq!(bits(sa.u), bits(sb.u), "{what}: u");
    assert_eq!(bits(sa.v), bits(sb.v), "{what}: v");
    assert_eq!(bits(sa.a), bits(sb.a), "{what}: a");
    assert_eq!(sa.regime, sb.regime, "{what}: regime");
    assert_eq!(bits(sa.history), bits(sb.history), "{what}: history");
    assert_eq!(a.stats(), b.stats(), "{what}: counters");
    assert_eq!(a.report(), b.report(), "{what}: impact report");
    assert_eq!(a.energy(), b.energy(), "{what}: energy account");
}

/// Rows `from..` of `a` against all of `b`, to the bit.
fn assert_rows_from(a: &Columns, b: &Columns, from: usize, what: &str) {
    assert_eq!(a.names(), b.names(), "{what}");
    for name in a.names() {
        let (x, y) = (a.column(name).unwrap(), b.column(name).unwrap());
        assert_eq!(bits(&x[from..]), bits(y), "{what}: column {name}");
    }
}

/// A fresh simulation of `m` restored from `c` and run to the end writes the rows of the
/// uninterrupted run `whole` (its history and its end) after the checkpoint's, and ends as it.
fn assert_resumes_as(m: &Model, c: &Checkpoint, whole: (&Columns, &Simulation), what: &str) {
    let mut sim = Simulation::new(m.clone()).unwrap();
    sim.restore_checkpoint(c).unwrap();
    let mut rest = Columns::new();
    let outputs = Outputs {
        history: Some(&mut rest),
        ..Outputs::default()
    };
    sim.run(outputs, ()).result.unwrap();
    let from = usize::try_from(c.snapshot.written.history).unwrap();
    assert_rows_from(whole.0, &rest, from, what);
    assert_same_end(whole.1, &sim, what);
}

/// A run killed at any of its checkpoints and resumed from the file's bytes ends as the
/// uninterrupted run does, its new rows the uninterrupted run's after the checkpoint; the
/// checkpoints change no step of the run that writes them.
#[test]
fn a_resumed_run_ends_as_the_uninterrupted_one_to_the_bit() {
    let mut cases: Vec<(String, Model)> = solvers()
        .into_iter()
        .enumerate()
        .map(|(i, s)| (format!("every_kind/solver {i}"), every_kind(s)))
        .collect();
    for name in ["ip_b1mm", "ip_tip", "driveline_tip_in", "sdof_force2_neg"] {
        let mut m = fixture(name);
        m.solver.t_end = m.solver.t_end.min(1.2);
        cases.push((name.to_owned(), m));
    }
    for (name, m) in &cases {
        let (cols, end) = whole(m);
        let (with_checkpoints, saved) = checkpointed(m, m.solver.t_end / 7.3);
        assert_rows_from(
            &cols,
            &with_checkpoints,
            0,
            &format!("{name}: checkpointed run"),
        );
        assert!(saved.len() >= 6, "{name}: {} checkpoints", saved.len());
        for (k, bytes) in saved.iter().enumerate().step_by(2) {
            let what = format!("{name}: resumed from checkpoint {k}");
            let c = Checkpoint::from_bytes(bytes).unwrap();
            let t = c.snapshot.time();
            assert!(
                t >= (k + 1) as f64 * m.solver.t_end / 7.3,
                "{what}: at {t} s"
            );
            assert_resumes_as(m, &c, (&cols, &end), &what);
        }
    }
}

/// A co-simulation's saved states: advanced to a point, saved, advanced on, set back and
/// advanced again (the master's retry), or loaded into a fresh instance from bytes: each
/// ends where stepping on without a stop ends.
#[test]
fn a_state_set_back_or_moved_to_a_fresh_instance_steps_on_to_the_bit() {
    let mut models = vec![fixture("driveline_tip_in"), fixture("ip_b1mm")];
    models.extend(solvers().into_iter().take(3).map(every_kind));
    for m in models {
        let t_end = m.solver.t_end.min(1.5);
        let points: Vec<f64> = (1..=20)
            .map(|i| t_end * f64::from(i) / 20.0 * 0.999)
            .collect();
        let mut straight = Simulation::new(m.clone()).unwrap();
        for &t in &points {
            straight.advance_to(t).unwrap();
        }
        let mut sim = Simulation::new(m.clone()).unwrap();
        for &t in &points[..6] {
            sim.advance_to(t).unwrap();
        }
        let saved = sim.snapshot();
        for &t in &points[6..12] {
            sim.advance_to(t).unwrap();
        }
        sim.restore(&saved).unwrap();
        for &t in &points[6..] {
            sim.advance_to(t).unwrap();
        }
        assert_same_end(&straight, &sim, &format!("{}: set back", m.name));
        let mut fresh = Simulation::new(m.clone()).unwrap();
        fresh
            .restore(&Snapshot::from_bytes(&saved.to_bytes()).unwrap())
            .unwrap();
        for &t in &points[6..] {
            fresh.advance_to(t).unwrap();
        }
        let (a, b) = (straight.state(), fresh.state());
        assert_eq!(bits(a.u), bits(b.u), "{}: moved", m.name);
        assert_eq!(bits(a.v), bits(b.v), "{}: moved", m.name);
        assert_eq!(bits(a.history), bits(b.history), "{}: moved", m.name);
        assert_eq!(straight.energy(), fresh.energy(), "{}: moved", m.name);
        // The totals go on from the snapshot's; the fresh instance never saw the episodes
        // completed before it.
        for (x, y) in straight.report().iter().zip(fresh.report()) {
            assert_eq!(x.impacts, y.impacts, "{}: moved", m.name);
            assert_eq!(x.impact_energy.to_bits(), y.impact_energy.to_bits());
        }
    }
}

/// Inputs set between steps are part of the state: a set-back undoes the ones set after it.
#[test]
fn inputs_set_after_a_snapshot_are_undone_by_restoring_it() {
    let m = fixture("ip_b1mm");
    let mut straight = Simulation::new(m.clone()).unwrap();
    straight.advance_to(0.2).unwrap();
    straight.set_input(0, 0.1).unwrap();
    straight.advance_to(0.5).unwrap();
    let mut sim = Simulation::new(m).unwrap();
    sim.advance_to(0.2).unwrap();
    sim.set_input(0, 0.1).unwrap();
    let saved = sim.snapshot();
    sim.set_input(0, -3.0).unwrap();
    sim.advance_to(0.4).unwrap();
    sim.restore(&saved).unwrap();
    sim.advance_to(0.5).unwrap();
    assert_same_end(&straight, &sim, "inputs");
}

/// Another model, the same file with another number, another format version, the other kind
/// of record and bytes that are no snapshot: each refused, saying which.
#[test]
fn foreign_snapshots_are_refused_with_what_is_wrong() {
    let mut sim = Simulation::new(fixture("ip_b1mm")).unwrap();
    sim.advance_to(0.1).unwrap();
    let saved = sim.snapshot();
    let mut other = Simulation::new(fixture("ip_b0")).unwrap();
    let e = other.restore(&saved).unwrap_err();
    assert!(matches!(e, SnapshotError::Model { .. }), "{e}");
    assert!(e.to_string().contains("ip_b1mm"), "{e}");
    let mut tweaked = fixture("ip_b1mm");
    tweaked.meshes[0].backlash *= 1.01;
    let e = Simulation::new(tweaked)
        .unwrap()
        .restore(&saved)
        .unwrap_err();
    assert!(
        e.to_string().contains("the same name with other numbers"),
        "{e}"
    );
    // The format version follows the magic, one byte while it is below 128.
    let mut bytes = saved.to_bytes();
    assert_eq!(&bytes[..4], b"clnk");
    assert_eq!(bytes[4], u8::try_from(SNAPSHOT_FORMAT).unwrap());
    bytes[4] += 1;
    let e = Snapshot::from_bytes(&bytes).unwrap_err();
    assert!(
        matches!(e, SnapshotError::Format { found, .. } if found == SNAPSHOT_FORMAT + 1),
        "{e}"
    );
    let e = Snapshot::from_bytes(&sim.checkpoint().to_bytes()).unwrap_err();
    assert!(matches!(e, SnapshotError::Kind { .. }), "{e}");
    let e = Checkpoint::from_bytes(b"t,gear_in.u\n0,0\n").unwrap_err();
    assert!(matches!(e, SnapshotError::Decode { .. }), "{e}");
    let cut = saved.to_bytes();
    let e = Snapshot::from_bytes(&cut[..cut.len() / 2]).unwrap_err();
    assert!(matches!(e, SnapshotError::Decode { .. }), "{e}");
    // A fixed-step snapshot into the same model run adaptively is another model.
    let mut adaptive = fixture("ip_b1mm");
    adaptive.solver.adaptive =
        Some(serde_json::from_value(json!({"tol": 1e-6, "dt_min": 1e-9, "dt_max": 1e-3})).unwrap());
    assert!(Simulation::new(adaptive).unwrap().restore(&saved).is_err());
}

/// A master may save a state at every step: its size depends on the model, not on how far
/// the run has gone (the impact report's completed episodes are the checkpoint's).
#[test]
fn a_snapshot_does_not_grow_with_the_run() {
    let mut sim = Simulation::new(fixture("ip_b1mm")).unwrap();
    sim.advance_to(0.5).unwrap();
    let early = sim.snapshot().to_bytes().len();
    sim.advance_to(4.9).unwrap();
    assert!(sim.report()[0].impacts >= 10);
    let late = sim.snapshot().to_bytes().len();
    // Between the two only the counters' variable-length integers may grow (a byte or two
    // each), and the factorization cache may fill up: at most 8 keys of 2 flags and 6 numbers.
    assert!(
        late <= early + 32 + 8 * 52,
        "{early} bytes at 0.5 s, {late} at 4.9 s"
    );
    assert!(late < 1500, "{late} bytes for 2 DOFs and 2 event functions");
    assert!(sim.checkpoint().to_bytes().len() > late + 10 * 40);
}

/// The sparse path's cached factorizations are made again on restore as the dense path's
/// are: a rattling chain of 80 DOFs resumes to the bit.
#[test]
fn a_sparse_system_resumes_to_the_bit() {
    let m = drivetrain::examples::rattling_chain(80, 1e-4, 0.05, 1e-4);
    let (cols, end) = whole(&m);
    assert!(end.stepper().is_sparse());
    let (_, saved) = checkpointed(&m, 0.017);
    assert!(saved.len() >= 2);
    let c = Checkpoint::from_bytes(&saved[1]).unwrap();
    assert_resumes_as(&m, &c, (&cols, &end), "rattling chain");
}

/// A simulation advanced to its end and restored there has nothing left to run: `run` ends at
/// once with what the advances recorded.
#[test]
fn a_snapshot_at_the_end_runs_no_further() {
    let mut m = fixture("ip_b1mm");
    m.solver.t_end = 0.05;
    let mut sim = Simulation::new(m.clone()).unwrap();
    sim.advance_to(0.05).unwrap();
    let saved = sim.snapshot();
    let mut again = Simulation::new(m).unwrap();
    again.restore(&saved).unwrap();
    again.run(Outputs::default(), ()).result.unwrap();
    assert_eq!(again.state().t, 0.05);
    assert_eq!(again.stats(), sim.stats());
}
