//! The canonical fixtures against closed forms, symmetry, and failure reporting.

use std::path::PathBuf;

use drivetrain::{Drivetrain, MeshSummary, Model, Outputs, RunError, Signal, Simulation};
use integrator::{Error, History, Stepper};
use nonlin::Contact;
use reference::closed_form::Oscillator;

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a model on its own grid, recording every grid point and the meshes' events.
fn simulate(model: &Model) -> Result<(History, Vec<MeshSummary>), Error> {
    let mut sim = Simulation::new(model.clone()).expect("valid model");
    let mut history = History::new();
    match sim.run(Outputs::default(), &mut history).result {
        Ok(()) => Ok((history, sim.report().to_vec())),
        Err(RunError::Integrator(e)) => Err(e),
        Err(e) => panic!("{e}"),
    }
}

/// The closed-form response of the linear SDOF fixtures (m = 1 kg, c = 1 N s/m, k = 20 N/m).
fn sdof_closed_form(signal: &Signal, t: f64) -> f64 {
    let osc = Oscillator {
        m: 1.0,
        c: 1.0,
        k: 20.0,
    };
    match signal {
        Signal::Constant { value } => value * osc.unit_step(t),
        Signal::Steps { times, values } => osc.steps(times, values, t),
        other => panic!("no closed form here for {other:?}"),
    }
}

fn max_error_against_closed_form(model: &Model) -> f64 {
    let (history, _) = simulate(model).unwrap();
    let signal = &model.loads[0].signal;
    history
        .t
        .iter()
        .zip(history.displacement(0))
        .map(|(&t, u)| (u - sdof_closed_form(signal, t)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn linear_sdof_converges_at_second_order_to_its_closed_form() {
    // Average acceleration is second order (Geradin & Rixen, sec. 7.3.3). force3's jump at
    // t = 10 s lies on every grid, where the stepper balances the force before the jump and
    // restarts the acceleration after it, so it keeps second order too.
    for name in ["sdof_force1_lin", "sdof_force3_lin"] {
        let mut model = fixture(name);
        let errors: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
            .iter()
            .map(|&dt| {
                model.solver.dt = dt;
                max_error_against_closed_form(&model)
            })
            .collect();
        for w in errors.windows(2) {
            let p = (w[0] / w[1]).log2();
            assert!(
                (p - 2.0).abs() <= 0.2,
                "{name}: max errors {errors:?}, observed order {p}"
            );
        }
        // The fixture's own dt = 1e-3 is accurate to a few 1e-6 of the static deflection 4 m.
        model.solver.dt = 1e-3;
        assert!(max_error_against_closed_form(&model) < 1e-4);
    }
}

#[test]
fn a_jump_off_the_grid_is_landed_on() {
    // force3 with its jump moved to t = 10.0137 s, off a 1e-2 s grid: the stepper splits the
    // step there. The error stays second order, as if the jump were on the grid.
    let mut model = fixture("sdof_force3_lin");
    model.loads[0].signal = Signal::Steps {
        times: vec![0.0, 10.0137],
        values: vec![80.0, 0.0],
    };
    let errors: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
        .iter()
        .map(|&dt| {
            model.solver.dt = dt;
            max_error_against_closed_form(&model)
        })
        .collect();
    for w in errors.windows(2) {
        let p = (w[0] / w[1]).log2();
        assert!(
            (p - 2.0).abs() <= 0.2,
            "max errors {errors:?}, observed order {p}"
        );
    }
}

#[test]
fn cubic_sdof_settles_on_its_static_equilibrium() {
    // With damping 1 N s/m the transient decays like e^{-t/2}: by t = 40 s it is e^-20 ~ 2e-9 of
    // the initial amplitude, so u(40) is the root of 20 u + alpha u^3 = 80 to about 1e-8.
    for (name, alpha) in [("sdof_force1_neg", -0.1), ("sdof_force1_pos", 0.1)] {
        let model = fixture(name);
        let (history, _) = simulate(&model).unwrap();
        let u_end = history.displacement(0).last().unwrap();
        // Newton on the static equation, from the linear solution.
        let mut u = 4.0f64;
        for _ in 0..50 {
            u -= (20.0 * u + alpha * u.powi(3) - 80.0) / (20.0 + 3.0 * alpha * u * u);
        }
        assert!(
            (u_end - u).abs() < 1e-6,
            "{name}: u(40) = {u_end}, static root {u}"
        );
    }
}

#[test]
fn impact_pair_first_contact_matches_free_flight() {
    // Until contact, gear_in accelerates freely under T: R1 u1 = R1 T t^2 / (2 I1) reaches the
    // half-clearance b at t = sqrt(2 I1 b / (R1 T)) = 1/3 s. Switching contact at step ends,
    // the grid sees it within one step after.
    let mut model = fixture("ip_b1mm");
    model.solver.locate_events = false;
    let (i1, b, r1, torque): (f64, f64, f64, f64) = (0.5, 0.5e-3, 0.01, 0.45);
    let expected = (2.0 * i1 * b / (r1 * torque)).sqrt();
    assert!((expected - 1.0 / 3.0).abs() < 1e-12);
    let (_, monitor) = simulate(&model).unwrap();
    let mesh = &monitor[0];
    let t = mesh.first_contact_time.expect("the gears meet");
    assert!(
        t >= expected && t - expected <= model.solver.dt,
        "first contact {t}, expected {expected}"
    );
    assert_eq!(mesh.contact_changes[0].from, Contact::Free);
    assert_eq!(mesh.contact_changes[0].to, Contact::Positive);
    assert!(mesh.impacts >= 1);
}

fn mirrored(mut model: Model) -> Model {
    for load in &mut model.loads {
        match &mut load.signal {
            Signal::Constant { value } => *value = -*value,
            Signal::Steps { values, .. } => values.iter_mut().for_each(|v| *v = -*v),
            other => panic!("mirror not written for {other:?}"),
        }
    }
    model
}

#[test]
fn a_mirrored_torque_gives_a_mirrored_response() {
    // Every element law is odd (eq. 9 and the linear springs), so negating the load negates
    // u, v, a and every contact state, and the mesh events come in mirrored pairs.
    for name in ["ip_b1mm", "ip_tip"] {
        let model = fixture(name);
        let (h, mon) = simulate(&model).unwrap();
        let (hm, monm) = simulate(&mirrored(model)).unwrap();
        assert_eq!(h.len(), hm.len());
        let scale = h.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (x, y) in h.u.iter().zip(&hm.u).chain(h.v.iter().zip(&hm.v)) {
            assert!(
                (x + y).abs() <= 1e-12 * scale.max(1.0),
                "{name}: {x} vs {y}"
            );
        }
        let (a, b) = (&mon[0], &monm[0]);
        assert_eq!(a.impacts, b.impacts);
        assert_eq!(a.contact_changes.len(), b.contact_changes.len());
        for (c, d) in a.contact_changes.iter().zip(&b.contact_changes) {
            assert_eq!(
                (c.t, c.from, c.to),
                (d.t, d.from.mirrored(), d.to.mirrored())
            );
        }
    }
}

#[test]
fn tip_out_reverses_the_contact() {
    // After the torque reverses at 2.5 s the gears cross the lash and engage the back flank.
    let (_, mon) = simulate(&fixture("ip_tip")).unwrap();
    let changes = &mon[0].contact_changes;
    assert!(
        changes
            .iter()
            .any(|c| c.t > 2.5 && c.to == Contact::Negative),
        "{changes:?}"
    );
    assert!(
        changes
            .iter()
            .filter(|c| c.t < 2.5)
            .all(|c| c.to != Contact::Negative)
    );
}

#[test]
fn one_newton_iteration_is_reported_as_non_convergence() {
    // A step of the cubic spring needs two iterations (one to solve, one to confirm), at any
    // step size: halving cannot help, and the deepest attempt, dt / 2^8 from the start, is the
    // failure reported.
    let mut model = fixture("sdof_force1_neg");
    model.solver.max_iter = 1;
    let dt = model.solver.dt;
    match simulate(&model) {
        Err(Error::NotConverged { t, step, iter, .. }) => {
            assert_eq!((step, iter), (1, 1));
            assert!((t - dt / 256.0).abs() < 1e-18, "t = {t}");
        }
        other => panic!("expected NotConverged, got {:?}", other.map(|_| ())),
    }
    // The impact pair is linear in each contact state: one iteration solves each step.
    let mut model = fixture("ip_b1mm");
    model.solver.max_iter = 1;
    assert!(simulate(&model).is_ok());
}

#[test]
fn generalized_alpha_with_rho_one_reproduces_average_acceleration_through_impacts() {
    // Within each contact regime the system is linear and the rho_inf = 1 residual is the mean
    // of the trapezoidal rule's at n and n+1; at every located event both restart from the
    // equation of motion. The two runs agree to the Newton tolerance (1e-10), events included.
    let aa = fixture("ip_b1mm");
    let mut ga = aa.clone();
    ga.solver.scheme = drivetrain::Scheme::GeneralizedAlpha;
    ga.solver.rho_inf = Some(1.0);
    let (h1, m1) = simulate(&aa).unwrap();
    let (h2, m2) = simulate(&ga).unwrap();
    let scale = h1.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (x, y) in h1.u.iter().zip(&h2.u) {
        assert!((x - y).abs() <= 1e-10 * scale, "{x} vs {y}");
    }
    let (c1, c2) = (&m1[0].contact_changes, &m2[0].contact_changes);
    assert_eq!(c1.len(), c2.len());
    for (a, b) in c1.iter().zip(c2) {
        assert!((a.t - b.t).abs() < 1e-12, "{} vs {}", a.t, b.t);
    }
}

#[test]
fn located_first_contact_matches_free_flight_at_every_step() {
    // With location on, the first contact is the crossing of delta = b itself: it matches
    // sqrt(2 I1 b / (R1 T)) = 1/3 s to the event tolerance (a bracket of 1e-10 of a step)
    // plus the integration error of free flight, which is exact for Newmark under a constant
    // load (the motion is a parabola) but for round-off: at most an ulp of u per step over
    // the t / dt steps, which moves the crossing by as much relative to t (delta grows like
    // t^2, so a relative error r of delta is r / 2 of t).
    for dt in [1e-2, 1e-3, 1e-4, 1e-5] {
        let mut model = fixture("ip_b1mm");
        model.solver.t_end = 0.4;
        model.solver.dt = dt;
        let (_, monitor) = simulate(&model).unwrap();
        let t = monitor[0].first_contact_time.unwrap();
        let exact = 1.0 / 3.0;
        let bound = 1e-10 * dt + (exact / dt) * f64::EPSILON * exact;
        assert!(
            (t - exact).abs() <= bound,
            "dt = {dt}: first contact {t}, off by {:e} > {bound:e}",
            t - exact
        );
    }
}

#[test]
fn adaptive_located_steps_reach_the_accuracy_target_ten_times_cheaper() {
    // ip_b1mm to max |delta - delta_ref| <= 5e-7 m (1e-3 of b). Plain fixed steps need
    // dt = 2e-5 s, 250,000 steps, for every finer step to meet it too (docs/convergence.md);
    // located adaptive steps must do it in a tenth of that.
    let mut model = fixture("ip_b1mm");
    model.solver.adaptive = Some(drivetrain::AdaptiveOptions {
        tol: 1e-8,
        dt_min: 1e-9,
        dt_max: 1e-2,
    });
    let mut sim = Simulation::new(model).unwrap();
    let mut history = History::new();
    sim.run(Outputs::default(), &mut history).result.unwrap();
    assert!(sim.stats().steps <= 25_000, "{} steps", sim.stats().steps);
    let system = sim.system();
    assert_eq!(*history.t.last().unwrap(), 5.0);
    let opts = reference::Options {
        h_max: 1e-4,
        ..reference::Options::default()
    };
    let eq = reference::Equations::new(sim.model()).unwrap();
    let sol = reference::solve(&eq, 0.0, &[0.0, 0.0], &[0.0, 0.0], &history.t, &opts).unwrap();
    let worst = (0..history.len())
        .map(|k| {
            let (a, b) = (history.state(k), sol.history.state(k));
            (system.delta(0, a.u) - eq.delta(0, b.u)).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst <= 5e-7, "max delta error {worst:e}");
}

#[test]
fn adaptive_steps_refuse_linear_acceleration() {
    // The Zienkiewicz-Xie estimate is (beta - 1/6) dt^2 (a_{n+1} - a_n): nothing for beta = 1/6.
    let mut model = fixture("ip_b1mm");
    model.solver.scheme = drivetrain::Scheme::LinearAcceleration;
    model.solver.adaptive = Some(drivetrain::AdaptiveOptions {
        tol: 1e-6,
        dt_min: 1e-9,
        dt_max: 1e-2,
    });
    let issues = model.validate().unwrap_err();
    assert!(
        issues
            .iter()
            .any(|i| i.path == "solver.adaptive" && i.expected.contains("beta other than 1/6")),
        "{issues:?}"
    );
    let system = Drivetrain::new(&fixture("ip_b1mm")).unwrap();
    let solver = &model.solver;
    let mut stepper = Stepper::new(
        system,
        solver.newmark(),
        solver.newton(),
        0.0,
        &[0.0; 2],
        &[0.0; 2],
    )
    .unwrap();
    let adaptive = model.solver.adaptive.unwrap().into();
    assert!(matches!(
        stepper.run_adaptive(5.0, 1e-4, &adaptive, ()),
        Err(Error::Adaptive { .. })
    ));
}

#[test]
fn events_are_observed_at_their_located_times() {
    // Every contact change the monitor reports comes from an event of the integrator, between
    // grid points, with the state there already on the new regime.
    struct Times(Vec<(f64, bool)>);
    impl integrator::Observer<Drivetrain> for Times {
        fn event(
            &mut self,
            system: &Drivetrain,
            event: &integrator::Event,
            state: &integrator::State<'_>,
        ) -> std::ops::ControlFlow<()> {
            let r = system.mesh(0, state);
            let (_, flank) = system.event_owner(event.index).unwrap();
            assert_eq!(r.contact == flank, event.rising);
            // On the flank to round-off: |delta| - b within 1e-12 of b.
            assert!(
                (r.delta.abs() - system.half_clearance(0)).abs()
                    <= 1e-12 * system.half_clearance(0) + 1e-18
            );
            self.0.push((state.t, event.rising));
            std::ops::ControlFlow::Continue(())
        }
    }
    let model = fixture("ip_tip");
    assert_eq!((model.solver.t_end, model.solver.dt), (5.0, 1e-4));
    let mut sim = Simulation::new(model).unwrap();
    let mut times = Times(Vec::new());
    sim.run(Outputs::default(), &mut times).result.unwrap();
    let changes = &sim.report()[0].contact_changes;
    assert_eq!(changes.len(), times.0.len());
    for (c, (t, _)) in changes.iter().zip(&times.0) {
        assert_eq!(c.t, *t);
    }
    assert_eq!(sim.stats().events, times.0.len() as u64);
}

#[test]
fn the_tangent_cache_changes_nothing_but_the_work() {
    // The impact pair is linear in each contact state: with the cache, each state's effective
    // matrix is factorized once per step size; without it, at every iterate. Results agree to
    // 1e-12 relative (the cache shares a factorization between steps equal to 1e-12).
    use integrator::Residual;
    let model = fixture("ip_tip");
    let mut cached = Simulation::new(model.clone()).unwrap();
    assert!(cached.system().linear_in_regime());
    let mut plain = Simulation::new(model).unwrap();
    plain.stepper_mut().set_tangent_cache(false);
    let (mut h1, mut h2) = (History::new(), History::new());
    cached.run(Outputs::default(), &mut h1).result.unwrap();
    plain.run(Outputs::default(), &mut h2).result.unwrap();
    let scale = h1.u.iter().chain(&h1.v).fold(0.0f64, |m, x| m.max(x.abs()));
    for (x, y) in h1.u.iter().zip(&h2.u).chain(h1.v.iter().zip(&h2.v)) {
        assert!((x - y).abs() <= 1e-12 * scale, "{x} vs {y}");
    }
    assert_eq!(cached.stats().events, plain.stats().events);
    // Without the cache, one factorization per iteration (and M's). With it, one per contact
    // state and step length: the regular steps share theirs, and only the event searches (a
    // new trial length each) and the steps that end or start at an event factorize anew.
    assert_eq!(plain.stats().factorizations, plain.stats().iterations + 1);
    let (with, without) = (cached.stats().factorizations, plain.stats().factorizations);
    assert!(
        20 * with < without,
        "{with} factorizations with the cache, {without} without"
    );
}
