//! The impact report (`MeshMonitor`) against the reference solver, momentum and the tip-in
//! oracle.

use std::ops::ControlFlow;
use std::path::PathBuf;

use drivetrain::{Drivetrain, MeshSummary, Model, Outputs, Simulation};
use integrator::{Event, Observer, State};
use reference::closed_form::tip_in_impact_velocity;

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The driver's angular velocity at every grid point and located event.
#[derive(Default)]
struct DriverSpeed(Vec<(f64, f64)>);

impl Observer<Drivetrain> for DriverSpeed {
    fn step(&mut self, _: &Drivetrain, _: u64, state: &State<'_>) -> ControlFlow<()> {
        self.0.push((state.t, state.v[0]));
        ControlFlow::Continue(())
    }
    fn event(&mut self, _: &Drivetrain, _: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.0.push((state.t, state.v[0]));
        ControlFlow::Continue(())
    }
}

fn report(model: &Model) -> (MeshSummary, DriverSpeed) {
    let mut sim = Simulation::new(model.clone()).unwrap();
    let mut speed = DriverSpeed::default();
    sim.run(Outputs::default(), &mut speed).result.unwrap();
    (sim.report()[0].clone(), speed)
}

/// ip_b1mm's impacts, one by one, against the DOP853 reference's located flank crossings:
/// the same count, and impact times converging at second order (located events keep the
/// scheme's order), so a step ten times smaller gives errors about a hundred times smaller.
#[test]
fn impact_pair_impacts_match_the_reference() {
    let mut model = fixture("ip_b1mm");
    let eq = reference::Equations::new(&model).unwrap();
    let (u0, v0) = eq.initial();
    let sol = reference::solve(
        &eq,
        0.0,
        u0,
        v0,
        &[model.solver.t_end],
        &reference::Options::default(),
    )
    .unwrap();
    let entries: Vec<f64> = sol
        .crossings
        .iter()
        .filter(|c| c.rising)
        .map(|c| c.t)
        .collect();
    let mut worst = Vec::new();
    for dt in [1e-4, 1e-5] {
        model.solver.dt = dt;
        let (mesh, _) = report(&model);
        assert_eq!(mesh.impacts as usize, entries.len(), "dt {dt}");
        let impacts = mesh.episodes.iter().filter(|e| e.impact).map(|e| e.start);
        worst.push(
            impacts
                .zip(&entries)
                .map(|(t, t_ref)| (t - t_ref).abs())
                .fold(0.0, f64::max),
        );
    }
    // Second order: a tenth of the step divides the error by 100; an observed order above
    // log10(50) = 1.7 leaves room for the pre-asymptotic first impacts.
    assert!(worst[1] < worst[0] / 50.0, "{worst:?}");
}

/// Over each closed episode the driver's momentum balance `J dw = integral (T - r F) dt`
/// holds exactly for average acceleration (trapezoidal in time, like the impulse), so the
/// impulse is `(T duration - J (w_exit - w_entry)) / r`, to the Newton tolerance.
#[test]
fn episode_impulses_balance_the_driver_momentum() {
    let model = fixture("ip_b1mm");
    let (mesh, speed) = report(&model);
    let (torque, inertia, r) = (0.45, 0.5, 0.01);
    let w_in = |t: f64| {
        speed
            .0
            .iter()
            .find(|p| p.0 == t)
            .expect("an observed point")
            .1
    };
    let closed: Vec<_> = mesh.episodes.iter().filter(|e| e.end.is_some()).collect();
    assert!(closed.len() >= 10);
    for e in closed {
        let end = e.end.unwrap();
        let expected = (torque * e.duration - inertia * (w_in(end) - w_in(e.start))) / r;
        assert!(
            (e.impulse - expected).abs() <= 1e-8 * expected.abs().max(1e-6),
            "episode at {}: impulse {} against {expected}",
            e.start,
            e.impulse
        );
        assert!(e.peak_force >= (e.impulse / e.duration).abs());
        assert_eq!(e.duration, end - e.start);
    }
    // Time in the three states covers the run.
    let s = mesh.time_in_state;
    assert!((s.negative + s.free + s.positive - model.solver.t_end).abs() < 1e-9);
    assert_eq!(mesh.separations + 1, mesh.impacts, "it ends in contact");
}

/// From rest against the back flank under a constant torque: the first impact comes at
/// `sqrt(4 T b / J)` and brings `m_eff v^2 / 2` into contact.
#[test]
fn tip_in_impact_velocity_and_energy() {
    let mut model = fixture("ip_b1mm");
    let (b, r) = (0.5e-3, 0.01);
    model.initial[0].u = -b / r;
    let (mesh, _) = report(&model);
    let first = mesh.episodes[0];
    assert!(first.impact);
    let expected = r * tip_in_impact_velocity(0.45, b / r, 0.5);
    assert!((first.impact_velocity - expected).abs() <= 1e-9 * expected);
    // m_eff = 1 / (r^2 / J + r^2 / J) = J / (2 r^2) = 2500 kg.
    assert!((mesh.effective_mass - 2500.0).abs() < 1e-9);
    let energy: f64 = mesh
        .episodes
        .iter()
        .filter(|e| e.impact)
        .map(|e| 0.5 * 2500.0 * e.impact_velocity * e.impact_velocity)
        .sum();
    assert!((mesh.impact_energy - energy).abs() <= 1e-12 * energy);
    let hardest = mesh
        .episodes
        .iter()
        .map(|e| e.impact_velocity.abs())
        .fold(0.0, f64::max);
    assert_eq!(mesh.max_impact_velocity, hardest);
}
