//! `analysis::runup` against closed forms: the order cut of a linear driveline is its
//! frequency response at every speed, steady or along a slow ramp; a torque order on a nearly
//! free crank ripples its speed as its inertia says; the loose gear of the rattle rig leaves
//! its flank where its drag no longer carries the irregularity's inertia torque; and every bad
//! input is refused by name.

use std::f64::consts::PI;

use analysis::Failure;
use analysis::runup::{Mode, Runup, Spec, run};
use drivetrain::{Model, Valid};
use serde_json::{Value, json};

fn valid(json: &Value) -> Valid {
    let model = Model::from_json(&json.to_string(), "test").expect("a model");
    Valid::new(model, "test").expect("valid")
}

fn fixture(name: &str) -> Valid {
    let path = format!("{}/../../fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    Valid::read(std::path::Path::new(&path)).expect("the fixture")
}

/// A fixture's JSON, to edit.
fn fixture_json(name: &str) -> Value {
    let path = format!("{}/../../fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).expect("the fixture")).expect("JSON")
}

fn spec(mode: Mode, orders: &[f64]) -> Spec {
    Spec {
        mode,
        drive: None,
        reference: None,
        orders: orders.to_vec(),
        settle_tol: 1e-8,
        settle_max: 30.0,
        measure_cycles: 10,
        measure_min: 0.5,
    }
}

/// The value of column `name` in row `row`.
fn cell(r: &Runup, row: usize, name: &str) -> f64 {
    let k = r
        .columns
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("{name} in {:?}", r.columns));
    r.rows[row].values[k]
}

/// A crank turned at a mean speed with an order-2 irregularity `a` (rad), and a flywheel on
/// a shaft of stiffness `K` and damping `C` from it: `J theta_f'' = K (theta_c - theta_f) +
/// C (theta_c' - theta_f')`.
const J: f64 = 0.05;
const K: f64 = 2000.0;
const C: f64 = 2.0;
const A: f64 = 1e-3;
const DT: f64 = 1e-4;

fn linear(speed: &Value) -> Value {
    json!({
        "name": "linear",
        "dofs": [{"name": "crank", "inertia": 0.3}, {"name": "flywheel", "inertia": J}],
        "springs": [{"name": "shaft", "from": "crank", "to": "flywheel", "stiffness": K, "damping": C}],
        "drives": [{"name": "engine", "dof": "crank", "speed": speed,
                    "irregularity": [{"order": 2.0, "amplitude": A, "phase": 0.4}]}],
        "solver": {"t_end": 1.0, "dt": DT, "scheme": "average_acceleration", "tol": 1e-12, "max_iter": 30}
    })
}

/// The shaft of [`linear`] made softening, its force peaking at 0.01 rad, under an
/// irregularity of 20 mrad.
fn soften(json: &mut Value) {
    json["springs"][0]["cubic"] = json!(-K / (3.0 * 0.01f64.powi(2)));
    json["drives"][0]["irregularity"][0]["amplitude"] = json!(0.02);
}

/// The flywheel's ripple at the crank's frequency `w` (rad/s): `X / a = (K + i C w) /
/// (K - J w^2 + i C w)`; the shaft carries `J w^2 |X|`.
fn ripple(w: f64) -> f64 {
    let num = K.hypot(C * w);
    let den = (K - J * w * w).hypot(C * w);
    A * num / den
}

/// The average-acceleration rule's error on a forced response at `w` with natural frequency
/// `wn`: each frequency is shortened by `(w dt)^2 / 12` (its period elongation, Hughes, The
/// Finite Element Method, 2000, sec. 9.3), and the response moves with `wn` by its
/// sensitivity `2 r^2 / |1 - r^2|`, `r = w / wn`.
fn newmark_error(w: f64, wn: f64) -> f64 {
    let r = w / wn;
    let shift = |x: f64| (x * DT).powi(2) / 12.0;
    shift(w) + shift(wn) * 2.0 * r * r / (1.0 - r * r).abs()
}

#[test]
fn the_order_cut_of_a_linear_driveline_is_its_frequency_response() {
    let wn = (K / J).sqrt();
    // Order 2 at half and one and a half times the flywheel's natural frequency.
    let rpm: Vec<f64> = [0.5, 1.5]
        .iter()
        .map(|r| r * wn / 2.0 * 30.0 / PI)
        .collect();
    let r = run(
        &valid(&linear(&json!({"kind": "constant", "rpm": 1000.0}))),
        "linear",
        &spec(Mode::Steps(rpm.clone()), &[2.0]),
        &|| {},
    )
    .unwrap();
    for (i, &n) in rpm.iter().enumerate() {
        assert!(r.rows[i].settled, "{n} rpm settled");
        let w = 2.0 * n * PI / 30.0;
        let x = ripple(w);
        let tol = 4.0 * newmark_error(w, wn) + 1e-6;
        for (name, expected) in [
            ("flywheel.v_order2", w * x),
            ("flywheel.a_order2", w * w * x),
            ("shaft.torque_order2", J * w * w * x),
            ("crank.v_order2", w * A),
        ] {
            let got = cell(&r, i, name);
            assert!(
                (got / expected - 1.0).abs() <= tol,
                "{name} at {n} rpm: {got} against {expected}, tol {tol}"
            );
        }
    }
}

#[test]
fn a_slow_ramp_cuts_the_steady_response_at_each_speed() {
    let wn = (K / J).sqrt();
    let (from, to, duration) = (300.0, 1800.0, 15.0);
    let model = valid(&linear(
        &json!({"kind": "ramp", "from_rpm": from, "to_rpm": to, "duration": duration}),
    ));
    let r = run(&model, "linear", &spec(Mode::Ramp(15), &[2.0]), &|| {}).unwrap();
    // The response lags the speed by a few time constants 1 / (zeta wn) = 2 J / C: the bin's
    // value lies within the steady response over the bin widened by three of them.
    let rate = (to - from) / duration;
    let lag = 3.0 * 2.0 * J / C * rate;
    let width = (to - from) / 15.0;
    let mut checked = 0;
    for (i, row) in r.rows.iter().enumerate() {
        let (lo, hi) = (row.rpm - width / 2.0 - lag, row.rpm + width / 2.0 + lag);
        let near = |n: f64| (2.0 * n * PI / 30.0 - wn).abs() < 0.3 * wn;
        if row.failure.is_some()
            || near(lo)
            || near(hi)
            || (lo..hi).contains(&(wn / 2.0 * 30.0 / PI))
        {
            continue;
        }
        let torque = |n: f64| {
            let w = 2.0 * n * PI / 30.0;
            J * w * w * ripple(w)
        };
        let grid: Vec<f64> = (0..=100)
            .map(|k| torque(lo + (hi - lo) * f64::from(k) / 100.0))
            .collect();
        let (min, max) = grid
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let got = cell(&r, i, "shaft.torque_order2");
        assert!(
            got >= min * (1.0 - 1e-3) && got <= max * (1.0 + 1e-3),
            "bin {} rpm: {got} outside [{min}, {max}]",
            row.rpm
        );
        checked += 1;
    }
    assert!(checked >= 8, "{checked} bins checked");
}

#[test]
fn a_torque_order_on_a_nearly_free_crank_ripples_its_speed_as_its_inertia_says() {
    // A crank of inertia 0.2 kg m^2 carries 5 N m at order 2 of its own angle and turns a
    // dyno held at a constant speed through a soft shaft: J x'' + c x' + k x = A cos(w t), so
    // the speed ripples by w A / |k - J w^2 + i c w|, A / (J w) for a free crank.
    let (j, k, c, amp): (f64, f64, f64, f64) = (0.2, 20.0, 0.5, 5.0);
    let model = json!({
        "name": "crank",
        "dofs": [{"name": "crank", "inertia": j}, {"name": "dyno", "inertia": 1.0}],
        "springs": [{"name": "shaft", "from": "crank", "to": "dyno", "stiffness": k, "damping": c}],
        "loads": [{"dof": "crank", "signal": {"kind": "orders", "harmonics": [{"order": 2.0, "amplitude": amp, "phase": 0.0}]}}],
        "drives": [{"name": "brake", "dof": "dyno", "speed": {"kind": "constant", "rpm": 1000.0}}],
        "solver": {"t_end": 1.0, "dt": DT, "scheme": "average_acceleration", "tol": 1e-12, "max_iter": 30}
    });
    let mut s = spec(Mode::Steps(vec![900.0, 1500.0]), &[2.0]);
    s.reference = Some("crank".into());
    s.settle_max = 60.0;
    let r = run(&valid(&model), "crank", &s, &|| {}).unwrap();
    let wn = (k / j).sqrt();
    for (i, n) in [900.0, 1500.0].into_iter().enumerate() {
        let w = 2.0 * n * PI / 30.0;
        let expected = w * amp / (k - j * w * w).hypot(c * w);
        // The load follows the crank's own angle: its ripple x, about A / (J w^2), moves the
        // order-2 term by (2 x)^2 relative, beside the rule's error.
        let x = amp / (j * w * w);
        let tol = 4.0 * newmark_error(w, wn) + 4.0 * (2.0 * x).powi(2) + 1e-6;
        let got = cell(&r, i, "crank.v_order2");
        assert!(
            (got / expected - 1.0).abs() <= tol,
            "{n} rpm: {got} against {expected}, tol {tol}"
        );
        assert!(r.rows[i].settled, "{n} rpm settled");
    }
}

#[test]
fn the_loose_gear_rattles_above_the_speed_where_its_drag_no_longer_holds_it_on_its_flank() {
    // On its flank the loose gear follows the pinion, theta = Omega t + a cos(2 Omega t),
    // and the flank pushes with rho (J theta'' + c theta'), which stays >= 0 while
    // c Omega >= 2 a Omega sqrt(4 Omega^2 J^2 + c^2): up to Omega* = c sqrt(1 - 4 a^2) / (4 a J).
    // The mesh's compliance moves that by (2 Omega / w_mesh)^2, below 1e-3 here.
    let (c, a, j): (f64, f64, f64) = (2.5e-4, 2e-3, 2e-4);
    let threshold = c * (1.0 - 4.0 * a * a).sqrt() / (4.0 * a * j) * 30.0 / PI;
    let model = fixture("rattle_bench");
    let mut s = spec(
        Mode::Steps(vec![0.97 * threshold, 1.03 * threshold]),
        &[2.0],
    );
    s.settle_tol = 1e-4;
    s.settle_max = 5.0;
    let r = run(&model, "rattle_bench", &s, &|| {}).unwrap();
    assert_eq!(cell(&r, 0, "mesh.impacts_per_s"), 0.0);
    assert!(cell(&r, 0, "mesh.contact_fraction") > 1.0 - 1e-9);
    assert!(r.rows[0].settled);
    assert!(cell(&r, 1, "mesh.impacts_per_s") > 0.0, "rattles above");
    assert!(cell(&r, 1, "mesh.contact_fraction") < 1.0);
    // The loose gear's rattle index is its acceleration RMS.
    assert_eq!(
        cell(&r, 1, "mesh.rattle_index"),
        cell(&r, 1, "loose_gear.a_rms")
    );
}

#[test]
fn a_speed_whose_run_fails_is_a_row_that_says_why_and_the_others_go_on() {
    // A softening shaft (its force peaks at 0.01 rad) on the linear driveline with an
    // irregularity of 20 mrad: at a quarter of the flywheel's frequency the shaft twists by
    // about a r^2 / (1 - r^2) = 1.3 mrad, at three times it by a r^2 / (r^2 - 1) = 22 mrad, past
    // its peak, and the flywheel runs away.
    let mut json = linear(&json!({"kind": "constant", "rpm": 1000.0}));
    soften(&mut json);
    let wn = (K / J).sqrt();
    let rpm: Vec<f64> = [0.25, 3.0]
        .iter()
        .map(|r| r * wn / 2.0 * 30.0 / PI)
        .collect();
    let mut s = spec(Mode::Steps(rpm), &[2.0]);
    s.settle_max = 5.0;
    let r = run(&valid(&json), "softening", &s, &|| {}).unwrap();
    assert!(r.rows[0].failure.is_none(), "{:?}", r.rows[0].failure);
    assert_eq!(r.rows[0].values.len(), r.columns.len());
    let why = r.rows[1]
        .failure
        .as_deref()
        .expect("the run at resonance fails");
    assert!(why.starts_with("at 2864.7"), "{why}");
    assert!(r.rows[1].values.is_empty());
    assert_eq!(r.failures(), 1);
    let csv = r.rows();
    assert_eq!(csv[1].last().map(String::as_str), Some(why));
    assert!(csv[1][4..csv[1].len() - 1].iter().all(String::is_empty));
}

#[test]
fn a_ramp_that_fails_part_way_keeps_the_bins_it_reached_and_says_where_it_stopped() {
    // The softening shaft of the test above, ramped from a quarter of the flywheel's
    // frequency to three times it over 4 s: it runs away on the way up.
    let wn = (K / J).sqrt();
    let rpm = |r: f64| r * wn / 2.0 * 30.0 / PI;
    let mut json = linear(
        &json!({"kind": "ramp", "from_rpm": rpm(0.25), "to_rpm": rpm(3.0),
                                  "duration": 4.0}),
    );
    soften(&mut json);
    let mut s = spec(Mode::Ramp(11), &[2.0]);
    s.settle_max = 5.0;
    let r = run(&valid(&json), "softening", &s, &|| {}).unwrap();
    let stopped = r
        .rows
        .iter()
        .position(|row| row.failure.is_some())
        .expect("it stops");
    assert!(stopped >= 1, "the first bins are reached");
    for row in &r.rows[..stopped] {
        assert_eq!(row.values.len(), r.columns.len(), "{} rpm", row.rpm);
    }
    for row in &r.rows[stopped..] {
        let why = row.failure.as_deref().unwrap();
        assert!(why.starts_with("the ramp stopped at t = "), "{why}");
    }
}

#[test]
fn a_ramp_moves_the_rattle_threshold_by_the_flank_force_its_acceleration_takes() {
    // Ramped at alpha, the pinion's mean acceleration adds J alpha to what the flank must
    // push: the loose gear stays on it while c Omega + J alpha >= 2 a Omega
    // sqrt(4 Omega^2 J^2 + c^2), up to 174.3 rad/s (1664 rpm) for 2400 rpm in 10 s, where
    // the steady threshold is 1492 rpm.
    let (c, a, j): (f64, f64, f64) = (2.5e-4, 2e-3, 2e-4);
    let (from, to, duration) = (600.0, 3000.0, 10.0);
    let alpha = (to - from) / duration * PI / 30.0;
    let holds = |w: f64| c * w + j * alpha - 2.0 * a * w * (4.0 * w * w * j * j + c * c).sqrt();
    let (mut lo, mut hi) = (100.0, 400.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if holds(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let threshold = lo * 30.0 / PI;
    let mut json = fixture_json("rattle_bench");
    json["drives"][0]["speed"] =
        json!({"kind": "ramp", "from_rpm": from, "to_rpm": to, "duration": duration});
    let mut s = spec(Mode::Ramp(24), &[2.0]);
    s.settle_tol = 1e-4;
    let r = run(&valid(&json), "ramp", &s, &|| {}).unwrap();
    let width = (to - from) / 24.0;
    for (i, row) in r.rows.iter().enumerate() {
        let impacts = cell(&r, i, "mesh.impacts_per_s");
        if row.rpm + width / 2.0 <= threshold - 20.0 {
            assert_eq!(impacts, 0.0, "{} rpm", row.rpm);
        } else if row.rpm - width / 2.0 >= threshold + 20.0 {
            assert!(impacts > 0.0, "{} rpm", row.rpm);
        }
    }
}

fn refused(model: &Valid, s: &Spec) -> String {
    match run(model, "test", s, &|| {}) {
        Err(e @ (Failure::Flag { .. } | Failure::Field { .. })) => e.to_string(),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn bad_input_is_refused_naming_the_field_or_flag() {
    let bench = fixture("rattle_bench");
    let steps = || spec(Mode::Steps(vec![1000.0]), &[2.0]);
    assert!(refused(&fixture("ip_b1mm"), &steps()).contains("drives: expected a drive"));
    let mut s = steps();
    s.drive = Some("crank".into());
    assert!(refused(&bench, &s).starts_with("--drive crank"));
    let mut s = steps();
    s.reference = Some("nowhere".into());
    assert!(refused(&bench, &s).starts_with("--reference nowhere"));
    assert!(refused(&bench, &spec(Mode::Steps(vec![1000.0]), &[0.0])).starts_with("--orders"));
    assert!(refused(&bench, &spec(Mode::Steps(vec![-5.0]), &[2.0])).starts_with("--rpm"));
    assert!(
        refused(&bench, &spec(Mode::Ramp(10), &[2.0])).contains("drives[0].speed: expected a ramp")
    );
    let mut s = steps();
    s.settle_tol = 2.0;
    assert!(refused(&bench, &s).starts_with("--settle-tol"));
    let mut s = steps();
    s.measure_cycles = 0;
    assert!(refused(&bench, &s).starts_with("--measure-cycles"));
    let ramp = valid(&linear(
        &json!({"kind": "ramp", "from_rpm": 300.0, "to_rpm": 600.0, "duration": 1.0}),
    ));
    assert!(refused(&ramp, &spec(Mode::Ramp(0), &[2.0])).starts_with("--bins"));
    // A DOF the drive does not turn is no reference.
    let mut json = fixture_json("rattle_bench");
    json["dofs"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "idler", "inertia": 0.01}));
    let mut s = steps();
    s.reference = Some("idler".into());
    assert!(refused(&valid(&json), &s).contains("a DOF that drive motor turns"));
    for text in ["1000", "0:1000:5", "1000:500:3", "a:b:c", "500:1000:0"] {
        assert!(analysis::runup::parse_speeds(text).is_err(), "{text}");
    }
    assert_eq!(
        analysis::runup::parse_speeds("600:3000:5").unwrap(),
        vec![600.0, 1200.0, 1800.0, 2400.0, 3000.0]
    );
}
