//! Shooting against closed forms: a linear oscillator's orbit and multipliers, and the
//! monodromy against central differences of the run on a Duffing oscillator.

use std::f64::consts::TAU;

use drivetrain::{Model, Valid};
use serde_json::json;

use super::*;

const J: f64 = 0.05; // kg m^2
const K: f64 = 2000.0; // N m/rad
const C: f64 = 0.4; // N m s/rad
const A: f64 = 3.0; // N m

fn oscillator(cubic: f64) -> Valid {
    let json = json!({
        "name": "oscillator",
        "dofs": [{"name": "flywheel", "inertia": J}],
        "springs": [{"name": "shaft", "from": "flywheel", "to": "ground", "stiffness": K,
                     "damping": C, "cubic": cubic}],
        "loads": [{"dof": "flywheel", "signal": {"kind": "harmonic", "amplitude": A,
                   "omega": 100.0}}],
        "solver": {"t_end": 1.0, "dt": 1e-4, "tol": 1e-12}
    });
    let model = Model::from_json(&json.to_string(), "oscillator").unwrap();
    Valid::new(model, "oscillator").unwrap()
}

fn spec(f: f64, steps: u32) -> Shooting {
    Shooting {
        load: 0,
        frequency_hz: f,
        min_steps: steps,
        periods: 1,
        tol: 1e-12,
        max_iter: 20,
    }
}

/// On a linear system the average-acceleration rule is the trapezoidal rule of the first-order
/// form, so each step multiplies a mode by `z = (1 + lambda h / 2) / (1 - lambda h / 2)` and the
/// period's multipliers are `z^N`, to round-off; they tend to `exp(lambda T)`, the continuous
/// orbit's, as `h^2`. The orbit is the steady response, `A / |K - J w^2 + i C w|` in
/// amplitude, within the rule's period error `(w h)^2 / 12` at the load's frequency and the
/// mode's.
#[test]
fn a_linear_oscillators_multipliers_are_its_steps_amplification_over_the_period() {
    let (f, steps) = (25.0, 400);
    let orbit = shoot(&oscillator(0.0), "oscillator", &spec(f, steps), None).unwrap();
    assert!(
        orbit.iterations <= 2,
        "{} iterations on a linear map",
        orbit.iterations
    );
    assert!(orbit.stable);
    let h = 1.0 / f / f64::from(steps);
    let wn = (K / J).sqrt();
    let zeta = C / (2.0 * (K * J).sqrt());
    let lambda = faer::c64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
    let half = lambda * (h / 2.0);
    let one = faer::c64::new(1.0, 0.0);
    let z = (one + half) / (one - half);
    let zn = (0..steps).fold(one, |p, _| p * z);
    for [re, im] in &orbit.multipliers {
        let (dr, di) = (re - zn.re, im.abs() - zn.im.abs());
        assert!(dr.hypot(di) <= 1e-10, "{re} {im} against {zn}");
    }
    // Against the continuous exp(lambda T), within the phase error (|lambda| h)^2 / 12 per
    // radian over the period's |lambda| T radians.
    let t = 1.0 / f;
    let exact = (lambda * t).exp();
    let phase = lambda.norm().powi(3) * h * h / 12.0 * t;
    assert!(
        (zn - exact).norm() <= 2.0 * phase * exact.norm() + 1e-12,
        "{zn} {exact}"
    );
    // The orbit: u(t) = X sin(w t - phi), so u(0) = -X sin(phi), v(0) = w X cos(phi).
    let w = TAU * f;
    let x = A / (K - J * w * w).hypot(C * w);
    let phi = (C * w).atan2(K - J * w * w);
    let tol =
        4.0 * ((w * h).powi(2) + (wn * h).powi(2)) / 12.0 * x / (1.0 - (w / wn).powi(2)).abs();
    assert!(
        (orbit.u[0] + x * phi.sin()).abs() <= tol,
        "{} {}",
        orbit.u[0],
        -x * phi.sin()
    );
    assert!(
        (orbit.v[0] - w * x * phi.cos()).abs() <= w * tol,
        "{}",
        orbit.v[0]
    );
}

/// The chained monodromy is the derivative of the period's end state by its start: against
/// central differences of the run itself, on a hardening Duffing orbit where the tangent
/// changes along the period. Differences of step `e` err by `e^2` times the map's third
/// derivative; at `e = 1e-6` of the state the two agree to about 1e-7.
#[test]
fn the_monodromy_is_the_derivative_of_the_period_map() {
    let model = oscillator(4e6);
    let s = spec(30.0, 300);
    let orbit = shoot(&model, "duffing", &s, None).unwrap();
    let free = orbit.dofs.clone();
    let y: Vec<f64> = orbit.u.iter().chain(&orbit.v).copied().collect();
    let mono = shoot_once(&model, "duffing", &s, &free, &y)
        .unwrap()
        .monodromy;
    for c in 0..y.len() {
        let e = 1e-6 * y[c].abs().max(1e-3);
        let (mut up, mut down) = (y.clone(), y.clone());
        up[c] += e;
        down[c] -= e;
        let yu = shoot_once(&model, "duffing", &s, &free, &up).unwrap().end;
        let yd = shoot_once(&model, "duffing", &s, &free, &down).unwrap().end;
        for r in 0..y.len() {
            let fd = (yu[r] - yd[r]) / (2.0 * e);
            let scale = mono[(r, c)].abs().max(1.0);
            assert!(
                (fd - mono[(r, c)]).abs() <= 1e-6 * scale,
                "({r}, {c}): {fd} against {}",
                mono[(r, c)]
            );
        }
    }
    assert!(orbit.residual <= 1e-12);
}

/// The period map's derivative by the period, for continuation in frequency: against central
/// differences of the run over the load's frequency on the same grid of steps (the load at each
/// step the same), on the Duffing orbit.
#[test]
fn the_period_column_is_the_derivative_of_the_period_map_by_its_period() {
    let model = oscillator(4e6);
    let (f, steps) = (30.0, 1000);
    let s = spec(f, steps);
    let orbit = shoot(&model, "duffing", &s, None).unwrap();
    let y: Vec<f64> = orbit.u.iter().chain(&orbit.v).copied().collect();
    let period = shoot_once(&model, "duffing", &s, &orbit.dofs, &y).unwrap();
    let by_period = period.by_period.expect("no drive");
    let e = 1e-6 * f;
    let at = |g: f64| {
        shoot_once(&model, "duffing", &spec(g, steps), &orbit.dofs, &y)
            .unwrap()
            .end
    };
    let (up, down) = (at(f + e), at(f - e));
    for r in 0..y.len() {
        // dT/df = -1 / f^2.
        let fd = (up[r] - down[r]) / (2.0 * e);
        let chained = -by_period[r] / (f * f);
        let scale = chained.abs().max(1e-3);
        assert!(
            (fd - chained).abs() <= 1e-5 * scale,
            "{r}: {fd} against {chained}"
        );
    }
}

/// The orbit's slope in frequency against central differences of the orbits themselves at
/// `f +- e` (each shot on the same grid of steps): the branch tangent a continuation follows.
#[test]
fn the_orbits_slope_is_its_start_moving_with_the_frequency() {
    let model = oscillator(4e6);
    let (f, steps) = (30.0, 1000);
    let orbit = shoot(&model, "duffing", &spec(f, steps), None).unwrap();
    let slope = orbit.slope.clone().expect("no drive");
    let e = 1e-5 * f;
    let at = |g: f64| {
        let o = shoot(
            &model,
            "duffing",
            &spec(g, steps),
            Some((&orbit.u, &orbit.v)),
        )
        .unwrap();
        [o.u[0], o.v[0]]
    };
    let (up, down) = (at(f + e), at(f - e));
    for r in 0..2 {
        let fd = (up[r] - down[r]) / (2.0 * e);
        assert!(
            (fd - slope[r]).abs() <= 1e-4 * slope[r].abs().max(1e-6),
            "{r}: {fd} against {}",
            slope[r]
        );
    }
}

#[test]
fn what_the_shooting_cannot_take_is_refused_by_its_field() {
    let mut s = spec(25.0, 100);
    s.load = 1;
    let e = shoot(&oscillator(0.0), "oscillator", &s, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("loads[1].signal: expected a harmonic"), "{e}");
    let mut model = oscillator(0.0).into_model();
    model.solver.scheme = drivetrain::Scheme::Hht;
    model.solver.hht_alpha = Some(-0.1);
    let hht = Valid::new(model, "hht").unwrap();
    let e = shoot(&hht, "hht", &spec(25.0, 100), None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("solver.scheme: expected a scheme of the Newmark family"),
        "{e}"
    );
    let e = shoot(
        &oscillator(0.0),
        "oscillator",
        &spec(25.0, 100),
        Some((&[0.0, 1.0], &[0.0])),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("start: expected one displacement"), "{e}");
}

fn fixture(name: &str) -> Valid {
    let path = format!("{}/../../fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    Valid::new(Model::from_json(&text, name).unwrap(), name).unwrap()
}

/// The settled response of `model` at `f` from the stepped sine (`clunk frf`), on its grid.
fn settled(model: &Valid, f: f64, steps: u32) -> Vec<f64> {
    let spec = crate::frf::Spec {
        load: 0,
        frequencies: vec![f],
        directions: vec![crate::frf::Direction::Up],
        tol: 1e-9,
        max_periods: 2000,
        min_steps: steps,
    };
    let frf = crate::frf::run(model, "ip_frf", &spec, &|| {}).unwrap();
    let p = &frf.points[0].poincare[0];
    p.u.iter().chain(&p.v).copied().collect()
}

/// On an impacting orbit the chain crosses each contact switch: the event's time moves with
/// the start, and the force law changes there (the mesh's damping acts in contact only, so
/// the acceleration jumps). Against central differences of the located run, whose events are
/// located to 1e-10 of a step: the differences err by the map's curvature times `e^2` and by
/// the location's width over `e`, both far below the `1e-5` relative asked.
#[test]
fn the_monodromy_crosses_contact_switches_with_their_saltation() {
    let model = fixture("ip_frf");
    let s = spec(30.0, 100);
    let start = settled(&model, 30.0, 100);
    let orbit = shoot(&model, "ip_frf", &s, Some((&start[..2], &start[2..]))).unwrap();
    let free = orbit.dofs.clone();
    let y: Vec<f64> = orbit.u.iter().chain(&orbit.v).copied().collect();
    let once = shoot_once(&model, "ip_frf", &s, &free, &y).unwrap();
    assert!(
        once.events >= 2,
        "{} events: not an impacting orbit",
        once.events
    );
    let mono = once.monodromy;
    for c in 0..y.len() {
        let e = 1e-7 * y[c].abs().max(1e-3);
        let (mut up, mut down) = (y.clone(), y.clone());
        up[c] += e;
        down[c] -= e;
        let yu = shoot_once(&model, "ip_frf", &s, &free, &up).unwrap().end;
        let yd = shoot_once(&model, "ip_frf", &s, &free, &down).unwrap().end;
        for r in 0..y.len() {
            let fd = (yu[r] - yd[r]) / (2.0 * e);
            let scale = (0..y.len())
                .map(|k| mono[(r, k)].abs())
                .fold(1e-3, f64::max);
            assert!(
                (fd - mono[(r, c)]).abs() <= 1e-5 * scale,
                "({r}, {c}): {fd} against {}",
                mono[(r, c)]
            );
        }
    }
    // Without the switches' terms the chain would not be the map's derivative: the residual
    // would not fall quadratically, and the shooting from the settled state would take more
    // than a few iterations.
    assert!(orbit.iterations <= 4, "{} iterations", orbit.iterations);
}
