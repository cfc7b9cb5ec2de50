//! The impact report (`MeshMonitor`) against the reference solver, momentum and the tip-in
//! oracle.

use std::ops::ControlFlow;
use std::path::PathBuf;

use drivetrain::{Drivetrain, MeshSummary, Model, Outputs, Simulation};
use integrator::{Event, Observer, Residual, State};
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
        assert_eq!(e.duration, end - e.start);
    }
    // Time in the three states covers the run.
    let s = mesh.time_in_state;
    assert!((s.back_flank + s.free + s.drive_flank - model.solver.t_end).abs() < 1e-9);
    assert_eq!(mesh.separations + 1, mesh.impacts, "it ends in contact");
}

/// The gears' speeds at every located event.
#[derive(Default)]
struct EventSpeeds(Vec<(f64, [f64; 2])>);

impl Observer<Drivetrain> for EventSpeeds {
    fn event(&mut self, _: &Drivetrain, _: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.0.push((state.t, [state.v[0], state.v[1]]));
        ControlFlow::Continue(())
    }
}

/// The kinetic energy a perfectly plastic collision of two gears takes away (J): the mesh
/// impulse `P` changes `J1 w1` by `-r1 P` and `J2 w2` by `+r2 P`, so
/// `J1 w1 / r1 + J2 w2 / r2` is conserved, and after a plastic impact the flanks move together,
/// `r1 w1' = r2 w2'`; the loss is the kinetic energy before less the kinetic energy after.
fn plastic_collision_loss(j: [f64; 2], r: [f64; 2], w: [f64; 2]) -> f64 {
    let momentum = j[0] * w[0] / r[0] + j[1] * w[1] / r[1];
    // w1' = s / r1, w2' = s / r2 with J1 s / r1^2 + J2 s / r2^2 = momentum.
    let s = momentum / (j[0] / (r[0] * r[0]) + j[1] / (r[1] * r[1]));
    let after = [s / r[0], s / r[1]];
    let kinetic = |w: [f64; 2]| 0.5 * (j[0] * w[0] * w[0] + j[1] * w[1] * w[1]);
    kinetic(w) - kinetic(after)
}

/// From rest against the back flank under a constant torque: the first impact comes at
/// `sqrt(4 T b / J)`; the report's impact energy is what a perfectly plastic collision of the
/// two gears at their speeds at each impact takes away (the two-body collision, computed from
/// the gear speeds and inertias, not from the report's `m_eff` and `delta'`).
#[test]
fn tip_in_impact_velocity_and_energy() {
    let mut model = fixture("ip_b1mm");
    let (b, r) = (0.5e-3, 0.01);
    model.initial[0].u = -b / r;
    let mut sim = Simulation::new(model.clone()).unwrap();
    let mut speeds = EventSpeeds::default();
    sim.run(Outputs::default(), &mut speeds).result.unwrap();
    let mesh = sim.report()[0].clone();
    let first = mesh.episodes[0];
    assert!(first.impact);
    let expected = r * tip_in_impact_velocity(0.45, b / r, 0.5);
    assert!((first.impact_velocity - expected).abs() <= 1e-9 * expected);
    let j = [model.dofs[0].inertia, model.dofs[1].inertia];
    let radii = [model.meshes[0].driver_radius, model.meshes[0].driven_radius];
    let impacts: Vec<f64> = mesh
        .episodes
        .iter()
        .filter(|e| e.impact)
        .map(|e| e.start)
        .collect();
    assert!(impacts.len() >= 10);
    let (mut energy, mut kinetic) = (0.0, 0.0);
    for t in &impacts {
        let w = speeds
            .0
            .iter()
            .find(|p| p.0 == *t)
            .expect("a located impact")
            .1;
        energy += plastic_collision_loss(j, radii, w);
        kinetic += 0.5 * (j[0] * w[0] * w[0] + j[1] * w[1] * w[1]);
    }
    // The same energy by two routes: the loss is a difference of kinetic energies before and
    // after, exact to a few ulps of the kinetic energy at each impact.
    let slack = 16.0 * f64::EPSILON * kinetic;
    assert!(
        (mesh.impact_energy - energy).abs() <= 1e-12 * energy + slack,
        "{} against {energy}",
        mesh.impact_energy
    );
    let hardest = mesh
        .episodes
        .iter()
        .map(|e| e.impact_velocity.abs())
        .fold(0.0, f64::max);
    assert_eq!(mesh.max_impact_velocity, hardest);
}

/// Two free gears, the driver pushed from the back flank by a constant torque `T` into an
/// undamped mesh: in the mesh coordinate the pair is a mass `m_eff` under the constant force
/// `F = m_eff r1 T / J1`, arriving at `v = sqrt(2 F (2 b) / m_eff)`, so the contact is the
/// linear spring `k` with that force, whose peak is `F + sqrt(F^2 + k m_eff v^2)`
/// (energy: `m v^2 / 2 + F x = k x^2 / 2`). Average acceleration keeps the energy of a linear
/// regime, so the sampled peak lies below the true one by at most the sampling of a cosine at
/// `omega dt`: a relative `(omega dt)^2 / 8`.
#[test]
fn the_peak_contact_force_of_an_undamped_impact_is_the_closed_form() {
    let (j, r, k, b, torque, dt): (f64, f64, f64, f64, f64, f64) =
        (0.5, 0.01, 1e8, 5e-4, 0.45, 1e-5);
    let doc = serde_json::json!({
        "name": "free_pair",
        "dofs": [{"name": "gear_in", "inertia": j}, {"name": "gear_out", "inertia": j}],
        "meshes": [{"name": "mesh", "driver": "gear_in", "driven": "gear_out",
                    "driver_radius": r, "driven_radius": r, "stiffness": k,
                    "damping": 0.0, "backlash": 2.0 * b, "alpha": 0.0}],
        "loads": [{"dof": "gear_in", "signal": {"kind": "constant", "value": torque}}],
        "initial": [{"dof": "gear_in", "u": -b / r, "v": 0.0}],
        "solver": {"t_end": 0.6, "dt": dt},
        "output": {"every": 0}
    });
    let model = Model::from_json(&doc.to_string(), "free_pair.json").unwrap();
    let mut sim = Simulation::new(model).unwrap();
    sim.run(Outputs::default(), ()).result.unwrap();
    let mesh = &sim.report()[0];
    let m_eff = 1.0 / (r * r / j + r * r / j);
    let force = m_eff * r * torque / j;
    let v = (2.0 * force * 2.0 * b / m_eff).sqrt();
    let first = mesh.episodes[0];
    assert!((first.impact_velocity - v).abs() <= 1e-9 * v);
    let peak = force + (force * force + k * m_eff * v * v).sqrt();
    let omega_dt = (k / m_eff).sqrt() * dt;
    let sampling = peak * omega_dt * omega_dt / 8.0;
    assert!(
        first.peak_force <= peak * (1.0 + 1e-9) && first.peak_force >= peak - sampling,
        "peak {} against {peak} (sampling {sampling})",
        first.peak_force
    );
}

/// At every grid point and located event, for each mesh: whether the system calls it quiet,
/// and whether its reading there transmits nothing from free flight.
#[derive(Default)]
struct Quiet {
    seen: usize,
    quiet: usize,
    wrong: Vec<(f64, usize)>,
}

impl Quiet {
    fn check(&mut self, system: &Drivetrain, state: &State<'_>) {
        for m in 0..system.mesh_names().len() {
            self.seen += 1;
            if system.mesh_quiet(m, state) {
                self.quiet += 1;
                let r = system.mesh(m, state);
                if r.force != 0.0 || r.contact != nonlin::Contact::Free {
                    self.wrong.push((state.t, m));
                }
            }
        }
    }
}

impl Observer<Drivetrain> for Quiet {
    fn step(&mut self, system: &Drivetrain, _: u64, state: &State<'_>) -> ControlFlow<()> {
        self.check(system, state);
        ControlFlow::Continue(())
    }
    fn event(&mut self, system: &Drivetrain, _: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.check(system, state);
        ControlFlow::Continue(())
    }
}

fn quiet(model: &Model) -> Quiet {
    let mut sim = Simulation::new(model.clone()).unwrap();
    let mut quiet = Quiet::default();
    sim.run(Outputs::default(), &mut quiet).result.unwrap();
    quiet
}

/// A mesh the monitor skips as quiet (in its clearance, `alpha = 0`) reads as free with no
/// force wherever it is skipped, located or not, so that skipping it books nothing less; a
/// mesh with a clearance stiffness is never skipped, nor a state without a regime.
#[test]
fn a_quiet_mesh_reads_free_and_without_force() {
    for (name, locate) in [
        ("ip_b1mm", true),
        ("ip_b1mm", false),
        ("driveline_tip_in", true),
    ] {
        let mut model = fixture(name);
        model.solver.locate_events = locate;
        let q = quiet(&model);
        assert!(q.wrong.is_empty(), "{name}: {:?}", q.wrong);
        assert!(
            q.quiet > 0 && q.quiet < q.seen,
            "{name}: {} of {}",
            q.quiet,
            q.seen
        );
    }
    let mut model = fixture("ip_b1mm");
    model.meshes[0].alpha = 0.05;
    assert_eq!(quiet(&model).quiet, 0);
    let system = Simulation::new(fixture("ip_b1mm")).unwrap();
    let system = system.system();
    let zeros = vec![0.0; system.dim()];
    let no_regime = State {
        t: 0.0,
        u: &zeros,
        v: &zeros,
        a: &zeros,
        regime: &[],
        history: &[],
    };
    assert!(!system.mesh_quiet(0, &no_regime));
}
