//! The static operating point with sliders (a friction, a clutch's hysteresis): a slider holds
//! at its anchor while its force stays below the breakaway level, and slides to its sliding
//! level beyond it; the modes about the point have every slider's bond in place.

use drivetrain::{Drivetrain, Model};

/// A 2 kg m^2 body on a 1000 N m/rad spring to ground, loaded by `load` N m, with `element`.
fn body(load: f64, element: &str) -> Drivetrain {
    let text = format!(
        r#"{{"name": "body",
            "dofs": [{{"name": "a", "inertia": 2.0}}],
            "springs": [{{"name": "s", "from": "a", "to": "ground", "stiffness": 1000.0}}],
            {element},
            "loads": [{{"dof": "a", "signal": {{"kind": "constant", "value": {load}}}}}],
            "solver": {{"t_end": 1.0, "dt": 1e-4}}}}"#
    );
    Drivetrain::new(&Model::from_json(&text, "test").unwrap()).unwrap()
}

const FRICTION: &str = r#""frictions": [{"name": "f", "from": "a", "to": "ground", "torque": 40.0,
    "breakaway": 55.0, "stick_stiffness": 1e7}]"#;
const CLUTCH: &str = r#""clutches": [{"name": "c", "from": "a", "to": "ground",
    "stages": [{"stiffness": 500.0}], "hysteresis": 30.0}]"#;

fn point(system: &Drivetrain) -> (f64, Vec<(String, bool)>) {
    let eq = system.static_point(0.0, &[0.0]).unwrap();
    let lin = system.linearise(0.0, &eq.u, &eq.regime);
    (eq.u[0], lin.sliders)
}

#[test]
fn a_friction_holds_below_breakaway_and_slides_to_its_level_beyond() {
    // Stuck, the bond (1e7 N m/rad) and the spring share 20 N m.
    let (u, sliders) = point(&body(20.0, FRICTION));
    assert!((u - 20.0 / (1e7 + 1000.0)).abs() < 1e-12, "{u}");
    assert_eq!(sliders, [("f".to_owned(), true)]);
    // Past the 55 N m breakaway it slides at its 40 N m level, the spring carrying the rest.
    let (u, sliders) = point(&body(100.0, FRICTION));
    assert!((u - 60.0 / 1000.0).abs() < 1e-12, "{u}");
    assert_eq!(sliders, [("f".to_owned(), false)]);
    // The other way round too.
    let (u, _) = point(&body(-100.0, FRICTION));
    assert!((u + 60.0 / 1000.0).abs() < 1e-12, "{u}");
}

#[test]
fn a_clutch_hysteresis_holds_below_its_level_and_slides_beyond() {
    // Stuck on its bond (the default: 30 N m over a pre-slip of DEFAULT_PRESLIP).
    let (u, sliders) = point(&body(20.0, CLUTCH));
    assert!(
        u.abs() < 20.0 * drivetrain::DEFAULT_PRESLIP / 30.0 * 1.001,
        "{u}"
    );
    assert_eq!(sliders, [("c".to_owned(), true)]);
    // Past 30 N m: the stage (500) and the spring (1000) carry the 50 N m beyond it.
    let (u, sliders) = point(&body(80.0, CLUTCH));
    assert!((u - 50.0 / 1500.0).abs() < 1e-12, "{u}");
    assert_eq!(sliders, [("c".to_owned(), false)]);
}

#[test]
fn the_modes_about_a_point_where_a_slider_slid_hold_its_bond() {
    let system = body(100.0, FRICTION);
    let eq = system.static_point(0.0, &[0.0]).unwrap();
    let held = system.held(&eq.regime);
    let lin = system.linearise(0.0, &eq.u, &held);
    assert_eq!(lin.sliders, [("f".to_owned(), true)]);
    assert!((lin.k[(0, 0)] - (1e7 + 1000.0)).abs() < 1e-6, "{:?}", lin.k);
    let sliding = system.linearise(0.0, &eq.u, &eq.regime);
    assert!((sliding.k[(0, 0)] - 1000.0).abs() < 1e-9, "{:?}", sliding.k);
}
