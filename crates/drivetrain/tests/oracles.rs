//! The drivetrain integration against analytic oracles: the free period of a backlash
//! oscillator and the tip-in impact velocity.

use drivetrain::{Drivetrain, MeshSummary, Model, Outputs, Simulation};
use nonlin::Contact;
use reference::closed_form::{backlash_free_period, tip_in_impact_velocity};
use serde_json::json;

fn model(value: serde_json::Value) -> Model {
    Model::from_json(&value.to_string(), "test").unwrap_or_else(|e| panic!("{e}"))
}

fn run(model: &Model) -> Vec<MeshSummary> {
    let mut sim = Simulation::new(model.clone()).expect("valid model");
    sim.run(Outputs::default(), ()).result.unwrap();
    sim.report().to_vec()
}

/// Two equal free inertias `J` on one mesh of stiffness `k` and unit radii, released at rest
/// with `delta = A`: the relative coordinate `delta = u1 - u2` obeys
/// `delta'' = -(2 k / J) f(delta)`, a backlash oscillator with `omega_n = sqrt(2 k / J)`.
/// The periods between successive located entries into drive-flank contact converge to
/// [`backlash_free_period`] at the rate of average acceleration's period error: each harmonic
/// arc lengthens by at most `Omega^2 / 12` with `Omega = omega_n dt` (free flight is exact).
#[test]
fn backlash_oscillator_period_converges_to_the_closed_form() {
    let (inertia, k, b, amplitude) = (0.5f64, 1e4, 1e-3, 3e-3);
    let omega_n = (2.0 * k / inertia).sqrt();
    for alpha in [0.0, 0.3] {
        let exact = backlash_free_period(omega_n, b, alpha, amplitude);
        let mut errors = Vec::new();
        for steps_per_period in [500.0, 1000.0, 2000.0] {
            let dt = exact / steps_per_period;
            let m = model(json!({
                "name": "backlash_oscillator",
                "dofs": [{"name": "a", "inertia": inertia}, {"name": "b", "inertia": inertia}],
                "meshes": [{"name": "mesh", "driver": "a", "driven": "b",
                    "driver_radius": 1.0, "driven_radius": 1.0,
                    "stiffness": k, "backlash": 2.0 * b, "alpha": alpha}],
                "initial": [{"dof": "a", "u": 0.5 * amplitude}, {"dof": "b", "u": -0.5 * amplitude}],
                "solver": {"t_end": 4.2 * exact, "dt": dt, "tol": 1e-12},
                "output": {"every": 0}
            }));
            let monitor = run(&m);
            let entries: Vec<f64> = monitor[0]
                .contact_changes
                .iter()
                .filter(|c| c.to == Contact::Positive)
                .map(|c| c.t)
                .collect();
            assert!(entries.len() >= 4, "{entries:?}");
            let omega_dt = omega_n * dt;
            for p in entries.windows(2).map(|w| w[1] - w[0]) {
                let rel = p / exact - 1.0;
                assert!(
                    rel.abs() <= omega_dt * omega_dt / 12.0,
                    "alpha {alpha}, {steps_per_period} steps: period {p} against {exact}"
                );
            }
            errors.push((entries[1] - entries[0] - exact).abs());
        }
        // Second order: halving dt quarters the error.
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - 2.0).abs() < 0.3,
                "alpha {alpha}: order {order} ({errors:?})"
            );
        }
    }
}

/// A gear at rest against its back flank, pushed across the whole lash `2 b` by a constant
/// torque `T`, meets the drive flank at `sqrt(4 T (b / r) / J)` rad/s, `r` times that along
/// the line of action; average acceleration integrates the constant acceleration of free
/// flight exactly, so only the event tolerance (1e-10 of a step) remains.
#[test]
fn tip_in_impact_velocity_matches_the_work_of_the_torque() {
    let (torque, inertia, b) = (0.45f64, 0.5, 5e-4);
    for r in [1.0, 0.01] {
        let m = model(json!({
            "name": "tip_in",
            "dofs": [{"name": "gear_in", "inertia": inertia}, {"name": "gear_out", "inertia": 0.5}],
            "springs": [{"name": "shaft", "from": "gear_out", "to": "ground", "stiffness": 10.0}],
            "meshes": [{"name": "mesh", "driver": "gear_in", "driven": "gear_out",
                "driver_radius": r, "driven_radius": r,
                "stiffness": 1e8, "damping": 5e4, "backlash": 2.0 * b}],
            "loads": [{"dof": "gear_in", "signal": {"kind": "constant", "value": torque}}],
            "initial": [{"dof": "gear_in", "u": -b / r}],
            "solver": {"t_end": 1.0, "dt": 1e-3},
            "output": {"every": 0}
        }));
        let monitor = run(&m);
        let first = monitor[0].contact_changes[0];
        assert_eq!((first.from, first.to), (Contact::Free, Contact::Positive));
        let expected = r * tip_in_impact_velocity(torque, b / r, inertia);
        assert!(
            (first.delta_dot - expected).abs() <= 1e-9 * expected,
            "r {r}: {} against {expected}",
            first.delta_dot
        );
        // And when: 2 b / r = T t^2 / (2 J).
        let t = (4.0 * (b / r) * inertia / torque).sqrt();
        assert!((first.t - t).abs() <= 1e-9 * t);
    }
}

/// Above `EXACT_FREQUENCY_DOFS` the highest frequency is Gershgorin's bound: never below the
/// eigenvalue, and for a uniform chain within a factor 2 of it.
#[test]
fn the_frequency_bound_of_large_models_is_safe() {
    use drivetrain::EXACT_FREQUENCY_DOFS;
    use integrator::{At, Residual, dense, dense_tangent};
    // A chain just above the threshold gets Gershgorin's bound; its eigenvalue, every mesh on
    // its drive flank, from the same chain's dense matrices.
    let big = drivetrain::examples::chain(EXACT_FREQUENCY_DOFS + 10, 1e-4, 0.01);
    let system = Drivetrain::new(&big).unwrap();
    let (bound, exact) = system.max_frequency().unwrap();
    assert!(!exact);
    let n = system.dim();
    let regime: Vec<bool> = (0..system.event_count())
        .map(|e| matches!(system.event_owner(e), Some((_, nonlin::Contact::Positive))))
        .collect();
    let at = At {
        t: 0.0,
        regime: &regime,
        history: &[],
    };
    let zero = vec![0.0; n];
    let k = dense_tangent(&system, &at, &zero, &zero, 1.0, 0.0);
    let w =
        integrator::max_frequency(dense(n, system.mass_entries()).as_ref(), k.as_ref()).unwrap();
    // Safe: at least the eigenvalue. And not far above it: with M diagonal, the Rayleigh
    // quotient of a unit vector gives omega_max^2 >= K_ii / M_ii, and this chain's stiffness
    // (shafts, meshes of equal radii, a spring to ground: a weighted graph Laplacian plus a
    // diagonal) has off-diagonal row sums at most its diagonal, so Gershgorin's
    // max_i sum_j |K_ij| / M_ii is at most 2 omega_max^2: the bound is at most sqrt(2) w.
    assert!(bound >= w, "bound {bound} below the eigenvalue {w}");
    assert!(
        bound <= std::f64::consts::SQRT_2 * w * (1.0 + 1e-12),
        "bound {bound} against {w}"
    );
}
