//! The modes' static operating point under a load of the angle: the load turns with its
//! shaft, and the point is where its mean holds it.

use analysis::modes::analyse;
use drivetrain::{Model, Valid};
use serde_json::json;

/// An inertia on a shaft of stiffness `k` to ground under `T0 + A cos(2 u)`: the static point
/// is `u = T0 / k` = 0.1 rad, to the static solve's tolerance, whatever `A` (the load taken
/// at the shaft's angle, `k u = T0 + A cos(2 u)` with `A = 60 N m`, would put it at 0.271 rad).
#[test]
fn a_load_of_the_angle_holds_the_static_point_at_its_mean() {
    let (k, t0) = (300.0, 30.0);
    let model = json!({
        "name": "crank",
        "dofs": [{"name": "crank", "inertia": 0.2}],
        "springs": [{"name": "shaft", "from": "crank", "to": "ground", "stiffness": k}],
        "loads": [{"dof": "crank", "signal": {"kind": "orders", "offset": t0,
                   "harmonics": [{"order": 2.0, "amplitude": 60.0, "phase": 0.0}]}}],
        "solver": {"t_end": 1.0, "dt": 1e-4}
    });
    let model = Model::from_json(&model.to_string(), "crank").unwrap();
    let report = analyse(&Valid::new(model, "crank").unwrap(), "crank", &[]).unwrap();
    let doc = serde_json::to_value(&report).unwrap();
    let regime = &doc["regimes"][0];
    assert_eq!(regime["kind"], "static", "{doc}");
    let u = regime["at"]["crank"].as_f64().unwrap();
    assert!((u - t0 / k).abs() <= 1e-10 * (t0 / k), "{u}");
    // The mode is the shaft's alone: the load's tangent is left out.
    let f = regime["modes"][0]["frequency_hz"].as_f64().unwrap();
    assert!(
        (f - (k / 0.2f64).sqrt() / std::f64::consts::TAU).abs() < 1e-9 * f,
        "{f}"
    );
}
