//! Loads of the loaded DOF's own angle (`orders`, `angle_table`): a torque order on a free
//! inertia against the closed form its energy gives, a measured cycle against its own
//! integral, and the energy ledger closed by their work.

use drivetrain::{Model, Outputs, Simulation};
use serde_json::{Value, json};

const J: f64 = 0.2; // kg m^2
const OMEGA: f64 = 100.0; // rad/s
const DT: f64 = 1e-4; // s

/// One free inertia turning at `OMEGA`, loaded by `signal`.
fn crank(signal: Value, dt: f64) -> Model {
    let text = json!({
        "name": "crank",
        "dofs": [{"name": "crank", "inertia": J}],
        "loads": [{"dof": "crank", "signal": signal}],
        "initial": [{"dof": "crank", "v": OMEGA}],
        "solver": {"t_end": 0.2, "dt": dt, "tol": 1e-12}
    })
    .to_string();
    Model::from_json(&text, "crank.json").unwrap()
}

/// The largest `|v - v_exact(u)|` over every step of a run, with `work(u)` the exact work
/// of the load from the start: on a free inertia `J (v^2 - OMEGA^2) / 2 = work(u)`.
fn largest_error(model: Model, work: impl Fn(f64) -> f64) -> (f64, f64) {
    let dt = model.solver.dt;
    let mut sim = Simulation::new(model).unwrap();
    let (mut worst, mut ripple) = (0.0f64, (f64::INFINITY, 0.0f64));
    let steps = (0.2 / dt).round() as usize;
    for k in 1..=steps {
        sim.advance_to(k as f64 * dt).unwrap();
        let s = sim.state();
        let exact = (OMEGA * OMEGA + 2.0 * work(s.u[0]) / J).sqrt();
        worst = worst.max((s.v[0] - exact).abs());
        ripple = (ripple.0.min(s.v[0]), ripple.1.max(s.v[0]));
    }
    // The ledger books the load's work by the trapezoidal rule as the steps balanced it,
    // which is the discrete energy identity of average acceleration: only the Newton
    // tolerance (1e-12 of the forces) and round-off are left.
    sim.run(Outputs::default(), ()).result.unwrap();
    let b = sim.energy().balance();
    assert!(b.relative < 1e-10, "{b:?}");
    (worst, ripple.1 - ripple.0)
}

/// `T(u) = A cos(k u)` on a free inertia: `J (v^2 - OMEGA^2) / 2 = (A / k) sin(k u)`, a speed
/// ripple of order `k` between `sqrt(OMEGA^2 -+ 2 A / (J k))`.
///
/// Average acceleration books the load's work over each step by the trapezoidal rule exactly
/// (see `EnergyLedger`), so the kinetic energy errs only by the trapezoidal rule's error,
/// `-(du)^3 T''(xi) / 12` a step: over a half-cycle where `T''` keeps its sign at most
/// `du^2 / 12` times the change of `T'` there, `2 A k`. With `du <= v_max dt`, the speed errs
/// by at most `(v_max dt)^2 A k / (6 J v_min)`, a bound of second order in `dt`.
#[test]
fn a_torque_order_on_a_free_inertia_ripples_the_speed_as_its_energy_says() {
    let (a, k) = (50.0, 2.0);
    let signal = json!({"kind": "orders", "harmonics": [{"order": k, "amplitude": a}]});
    let work = |u: f64| a / k * (k * u).sin();
    let half = 2.0 * a / (J * k);
    let (v_max, v_min) = ((OMEGA * OMEGA + half).sqrt(), (OMEGA * OMEGA - half).sqrt());
    let bound = |dt: f64| (v_max * dt).powi(2) * a * k / (6.0 * J * v_min);
    let (coarse, ripple) = largest_error(crank(signal.clone(), DT), work);
    assert!(coarse <= bound(DT), "{coarse} > {}", bound(DT));
    // The ripple is the closed form's, to that error.
    assert!(
        (ripple - (v_max - v_min)).abs() <= 2.0 * bound(DT),
        "{ripple}"
    );
    // Second order: halving the step quarters the error (3 to 5 allows for where the largest
    // falls).
    let (fine, _) = largest_error(crank(signal, DT / 2.0), work);
    let ratio = coarse / fine;
    assert!((3.0..=5.0).contains(&ratio), "{coarse} / {fine} = {ratio}");
}

/// A measured cycle over 4 pi (a four-stroke's), coarse enough that its kinks matter. Its
/// exact work is the integral of the periodic piecewise-linear table, computed here segment by
/// segment. A step whose ends lie on one segment books that work exactly (the trapezoidal
/// rule on a linear torque); one that crosses a kink errs by at most `du^2 |jump of slope| / 8`.
#[test]
fn a_measured_cycle_of_the_angle_does_the_work_of_its_own_integral() {
    use std::f64::consts::PI;
    let period = 4.0 * PI;
    let angles: Vec<f64> = (0..7).map(|i| f64::from(i) * 0.5 * PI).collect();
    let values = [120.0, -40.0, 10.0, 60.0, -30.0, 0.0, 20.0];
    let signal =
        json!({"kind": "angle_table", "period": period, "angles": angles, "values": values});
    // The table closed by its first point one period on.
    let mut a: Vec<f64> = angles.clone();
    a.push(period);
    let mut t: Vec<f64> = values.to_vec();
    t.push(values[0]);
    let cycle: f64 = (0..7)
        .map(|i| 0.5 * (t[i] + t[i + 1]) * (a[i + 1] - a[i]))
        .sum();
    let work = |u: f64| {
        let whole = (u / period).floor();
        let x = u - whole * period;
        let mut w = whole * cycle;
        for i in 0..7 {
            let (x0, x1) = (a[i], a[i + 1].min(x));
            if x1 <= x0 {
                break;
            }
            let slope = (t[i + 1] - t[i]) / (a[i + 1] - a[i]);
            w += (x1 - x0) * (t[i] + 0.5 * slope * (x1 - x0));
        }
        w
    };
    // The speed's range from the extremes of the work over a cycle.
    let works: Vec<f64> = (0..4000)
        .map(|i| work(f64::from(i) * period / 4000.0))
        .collect();
    let low = works.iter().copied().fold(f64::INFINITY, f64::min);
    let high = works.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let v_min = (OMEGA * OMEGA + 2.0 * low / J).sqrt();
    let v_max = (OMEGA * OMEGA + 2.0 * high / J).sqrt();
    let jump = (0..7)
        .map(|i| {
            let s = |j: usize| (t[j + 1] - t[j]) / (a[j + 1] - a[j]);
            (s((i + 1) % 7) - s(i)).abs()
        })
        .fold(0.0, f64::max);
    // Kinks crossed in 0.2 s: at most v_max 0.2 / (pi / 2) + 1.
    let kinks = (v_max * 0.2 / (0.5 * PI)).ceil() + 1.0;
    let bound = kinks * (v_max * DT).powi(2) * jump / 8.0 / (J * v_min);
    let (error, ripple) = largest_error(crank(signal, DT), work);
    assert!(error <= bound, "{error} > {bound}");
    // The ripple is large (tens of rad/s): the test sees a wrong cycle.
    assert!(ripple > 5.0, "{ripple}");
}

/// The modes are the driveline's: a torque of the angle turns with the shaft, and its tangent
/// (in each Newton iteration) is left out of the linearised stiffness.
#[test]
fn the_linearised_stiffness_leaves_the_torque_of_the_angle_out() {
    let model = |loads: Value| {
        let text = json!({
            "name": "crank_on_a_shaft",
            "dofs": [{"name": "crank", "inertia": J}, {"name": "flywheel", "inertia": 0.3}],
            "springs": [{"name": "shaft", "from": "crank", "to": "flywheel", "stiffness": 4e3}],
            "loads": loads,
            "solver": {"t_end": 0.1, "dt": DT}
        })
        .to_string();
        drivetrain::Drivetrain::new(&Model::from_json(&text, "m.json").unwrap()).unwrap()
    };
    let loaded = model(json!([{"dof": "crank", "signal": {"kind": "orders",
        "harmonics": [{"order": 2.0, "amplitude": 80.0, "phase": 0.5}]}}]));
    let bare = model(json!([]));
    let u = [0.3, -0.1];
    let (a, b) = (loaded.linearise(0.0, &u, &[]), bare.linearise(0.0, &u, &[]));
    assert_eq!(a.k, b.k);
    // While the Newton matrix has it: -ds/du = 80 * 2 sin(2 u + 0.5) at the crank.
    let mut k = 0.0;
    integrator::Residual::add_tangent(
        &loaded,
        &integrator::At {
            t: 0.0,
            regime: &[],
            history: &[],
        },
        &u,
        &[0.0, 0.0],
        1.0,
        0.0,
        &mut |i, j, x| {
            if (i, j) == (0, 0) {
                k += x;
            }
        },
    );
    assert!((k - 4e3 - 160.0 * (2.0f64 * 0.3 + 0.5).sin()).abs() < 1e-9);
}
