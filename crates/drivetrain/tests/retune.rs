//! A run whose tunable numbers change between two steps (`Simulation::retune`): the energy
//! balance stays closed, the slider's force is continuous, and fixed numbers are refused.

use std::path::PathBuf;

use drivetrain::{Model, Simulation, SnapshotError, Valid};

fn driveline() -> Model {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/driveline_tip_in.json");
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn with(model: &Model, change: impl FnOnce(&mut Model)) -> Valid {
    let mut m = model.clone();
    change(&mut m);
    Valid::new(m, "tuned").unwrap_or_else(|e| panic!("{e}"))
}

/// The rolling resistance raised from 55 to 70 N m at 0.5 s, and the clutch's hysteresis
/// halved at 1.2 s: the state is carried as it was, the energy residual does not move at the
/// change (the change's energy booked as work) and at the end is of the size the untuned
/// run's is.
#[test]
fn a_tuned_run_keeps_its_energy_balance_and_its_state() {
    let model = driveline();
    let mut plain = Simulation::new(model.clone()).unwrap();
    plain.advance_to(2.0).unwrap();
    let mut tuned = Simulation::new(model.clone()).unwrap();
    tuned.advance_to(0.5).unwrap();
    let v_before = tuned.state().v.to_vec();
    let before = tuned.energy().energy();
    tuned
        .retune(with(&model, |m| m.frictions[0].torque = 70.0))
        .unwrap();
    assert_eq!(
        tuned.state().v,
        &v_before[..],
        "the state is carried as it was"
    );
    // The bond's stored energy follows its level (its default stiffness does): the change is
    // booked as work, so the residual does not move, to the round-off of the sums.
    let after = tuned.energy().energy();
    let scale = tuned.energy().balance().scale;
    assert_eq!(
        (before.t, after.t),
        (0.5, 0.5),
        "the balance is taken at the change"
    );
    assert_ne!(after.elastic, before.elastic, "the bond's energy changed");
    assert!(
        (after.residual - before.residual).abs() <= 1e-12 * scale,
        "residual {} -> {} (scale {scale})",
        before.residual,
        after.residual
    );
    tuned.advance_to(1.2).unwrap();
    tuned
        .retune(with(&model, |m| {
            m.frictions[0].torque = 70.0;
            m.clutches[0].hysteresis *= 0.5;
        }))
        .unwrap();
    tuned.advance_to(2.0).unwrap();
    let (p, t) = (plain.energy().balance(), tuned.energy().balance());
    // The change's stored energy (a bond's, at most (F^2 / 2k)) is booked, not lost: the
    // residual stays within a few times the untuned run's own (its method's error).
    assert!(
        t.relative <= 4.0 * p.relative + 1e-12,
        "tuned {} against plain {}",
        t.relative,
        p.relative
    );
    assert!(tuned.state().t == 2.0 && tuned.model().frictions[0].torque == 70.0);
    assert_ne!(
        tuned.state().u,
        plain.state().u,
        "the change changed the run"
    );
}

/// A fixed number (a mesh's backlash), other solver settings or another contact law are
/// refused, the number by name, and the simulation goes on as it was.
#[test]
fn fixed_numbers_are_refused_and_the_run_goes_on() {
    let model = driveline();
    let mut sim = Simulation::new(model.clone()).unwrap();
    sim.advance_to(0.1).unwrap();
    let Err(SnapshotError::Mismatch { why }) =
        sim.retune(with(&model, |m| m.meshes[0].backlash *= 2.0))
    else {
        panic!("a backlash is fixed")
    };
    assert!(why.contains("meshes[0].backlash is fixed"), "{why}");
    let Err(SnapshotError::Mismatch { why }) = sim.retune(with(&model, |m| m.solver.dt *= 0.5))
    else {
        panic!("the step is fixed")
    };
    assert!(why.contains("solver"), "{why}");
    // Not a number: the mesh's contact law.
    let Err(SnapshotError::Mismatch { why }) = sim.retune(with(&model, |m| {
        m.meshes[0].contact_law = drivetrain::ContactLaw::NoTension;
    })) else {
        panic!("the contact law is fixed")
    };
    assert!(why.contains("only tunable numbers"), "{why}");
    let mut plain = Simulation::new(model).unwrap();
    plain.advance_to(0.1).unwrap();
    sim.advance_to(0.3).unwrap();
    plain.advance_to(0.3).unwrap();
    assert_eq!(sim.state().u, plain.state().u, "refusals change nothing");
}
