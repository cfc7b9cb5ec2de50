//! Drives: a prescribed motion against the base-excited model it stands for, its reaction
//! torque, the energy it puts in, and the rules of the `drives` section.

use drivetrain::{Model, Outputs, Simulation};
use serde_json::{Value, json};

const J: f64 = 0.05; // kg m^2, the load
const K: f64 = 2.0e4; // N m/rad, the shaft
const C: f64 = 3.0; // N m s/rad
const RPM: f64 = 1500.0;
const OMEGA: f64 = RPM * std::f64::consts::PI / 30.0; // rad/s
const ORDER: f64 = 2.0;
const RIPPLE: f64 = 0.01; // rad
const T_END: f64 = 0.4; // s
const DT: f64 = 2e-5; // s

fn model(json: Value) -> Model {
    Model::from_json(&json.to_string(), "drive.json").unwrap()
}

/// A shaft turned at `OMEGA` with a ripple `RIPPLE cos(ORDER phi)` of its angle, driving a
/// load through a spring-damper.
fn driven(ripple: f64) -> Model {
    model(json!({
        "name": "driven",
        "dofs": [{"name": "base", "inertia": 0.3}, {"name": "load", "inertia": J}],
        "springs": [{"name": "shaft", "from": "base", "to": "load", "stiffness": K, "damping": C}],
        "drives": [{"name": "dyno", "dof": "base", "speed": {"kind": "constant", "rpm": RPM},
                    "irregularity": [{"order": ORDER, "amplitude": ripple}]}],
        "solver": {"t_end": T_END, "dt": DT, "tol": 1e-12}
    }))
}

/// The same load on a spring to ground, loaded by what the moving base puts through it:
/// `J x'' + C x' + K x = K theta(t) + C theta'(t)` with `theta = OMEGA t + a cos(k OMEGA t)`,
/// written as loads that add up: the linear part as a table, the ripple as two harmonics.
fn base_excited(ripple: f64) -> Model {
    let w = ORDER * OMEGA;
    model(json!({
        "name": "base_excited",
        "dofs": [{"name": "load", "inertia": J}],
        "springs": [{"name": "shaft", "from": "load", "to": "ground", "stiffness": K, "damping": C}],
        "loads": [
            {"dof": "load", "signal": {"kind": "table", "times": [0.0, T_END],
             "values": [C * OMEGA, C * OMEGA + K * OMEGA * T_END]}},
            {"dof": "load", "signal": {"kind": "harmonic", "amplitude": K * ripple, "omega": w,
             "phase": std::f64::consts::FRAC_PI_2}},
            {"dof": "load", "signal": {"kind": "harmonic", "amplitude": -C * ripple * w, "omega": w}}
        ],
        "initial": [{"dof": "load", "u": ripple, "v": 0.0}],
        "solver": {"t_end": T_END, "dt": DT, "tol": 1e-12}
    }))
}

/// The driven load starts where the base starts (`u = a`, at rest), as the base-excited one
/// does, so that the two are one equation stepped alike: they agree to the Newton tolerance
/// and round-off, and the drive's reaction is the base's inertia times its acceleration plus
/// the shaft's torque.
#[test]
fn a_drive_through_a_shaft_is_the_base_excited_model_it_stands_for() {
    let mut a = driven(RIPPLE);
    a.initial = vec![drivetrain::Initial {
        dof: "load".into(),
        u: RIPPLE,
        v: 0.0,
    }];
    let (mut sa, mut sb) = (
        Simulation::new(a).unwrap(),
        Simulation::new(base_excited(RIPPLE)).unwrap(),
    );
    let steps = (T_END / DT).round() as usize;
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    let mut p = vec![0.0; 2];
    let mut r = vec![0.0; 1];
    for k in (50..=steps).step_by(50) {
        let t = k as f64 * DT;
        sa.advance_to(t).unwrap();
        sb.advance_to(t).unwrap();
        let (x, y) = (sa.state(), sb.state());
        // The load's angle relative to the base's mean, where the two differ by OMEGA t.
        worst = worst.max((x.u[1] - y.u[0]).abs());
        scale = scale.max((y.u[0] - OMEGA * t).abs());
        // The base is where its drive puts it.
        let phi = OMEGA * t;
        assert!((x.u[0] - (phi + RIPPLE * (ORDER * phi).cos())).abs() <= 1e-12 * phi);
        sa.system().drive_torques(&x, &mut p, &mut r);
        let a_base = -RIPPLE * (ORDER * OMEGA).powi(2) * (ORDER * phi).cos();
        let twist = (x.u[0] - x.u[1], x.v[0] - x.v[1]);
        let torque = 0.3 * a_base + K * twist.0 + C * twist.1;
        assert!(
            (r[0] - torque).abs() <= 1e-9 * torque.abs().max(1.0),
            "{} against {torque}",
            r[0]
        );
    }
    assert!(scale > 1e-3, "the load moves: {scale}");
    assert!(worst <= 1e-9 * scale.max(OMEGA * T_END), "{worst}");
}

/// Turned at a constant speed the drive does exactly the trapezoidal work the steps balance:
/// the ledger, booking it with the loads', closes to round-off under average acceleration.
#[test]
fn the_energy_ledger_closes_with_the_drives_work() {
    let mut sim = Simulation::new(driven(0.0)).unwrap();
    sim.run(Outputs::default(), ()).result.unwrap();
    let b = sim.energy().balance();
    assert!(b.relative < 1e-9, "{b:?}");
    // The drive put in energy: the load spun up and the damper dissipated.
    let e = sim.energy().energy();
    assert!(e.external_work > 0.5 * J * OMEGA * OMEGA, "{e:?}");
}

/// A ramp is quadratic in time, so Newmark's relations hold for the driven angle exactly, and
/// the balance stays at round-off across the ramp's end, where the acceleration jumps: the
/// step that lands there sees the ramp's, the next one starts on none.
#[test]
fn a_ramped_drive_keeps_the_balance_at_round_off_across_the_ramps_end() {
    let mut model = driven(0.0);
    model.drives[0].speed = drivetrain::Speed::Ramp {
        from_rpm: 800.0,
        to_rpm: 2000.0,
        duration: 0.25,
    };
    let mut sim = Simulation::new(model).unwrap();
    sim.run(Outputs::default(), ()).result.unwrap();
    let b = sim.energy().balance();
    assert!(b.relative < 1e-9, "{b:?}");
}

#[track_caller]
fn refused(edit: impl FnOnce(&mut Value), path: &str, expected: &str) {
    let mut v = serde_json::to_value(driven(RIPPLE)).unwrap();
    edit(&mut v);
    let model = model(v);
    let issues = model.validate().expect_err("invalid");
    assert!(
        issues
            .iter()
            .any(|i| i.path == path && i.expected.contains(expected)),
        "wanted {path}: {expected}; got {issues:?}"
    );
}

#[test]
fn drives_refuse_what_they_cannot_turn() {
    let speed = |s: Value| move |v: &mut Value| v["drives"][0]["speed"] = s;
    refused(
        speed(json!({"kind": "constant", "rpm": -1.0})),
        "drives[0].speed.rpm",
        ">= 0",
    );
    refused(
        speed(json!({"kind": "ramp", "from_rpm": 800.0, "to_rpm": 3000.0, "duration": 0.0})),
        "drives[0].speed.duration",
        "> 0",
    );
    refused(
        |v| v["drives"][0]["irregularity"][0]["order"] = json!(0.0),
        "drives[0].irregularity[0].order",
        "> 0",
    );
    refused(
        |v| v["drives"][0]["irregularity"][0]["amplitude"] = json!(-0.1),
        "drives[0].irregularity[0].amplitude",
        ">= 0",
    );
    refused(
        |v| v["drives"][0]["dof"] = json!("crank"),
        "drives[0].dof",
        "one of the DOFs",
    );
    refused(
        |v| {
            let mut second = v["drives"][0].clone();
            second["name"] = json!("second");
            v["drives"].as_array_mut().unwrap().push(second);
        },
        "drives[1].dof",
        "no other drive",
    );
    refused(
        |v| v["loads"] = json!([{"dof": "base", "signal": {"kind": "constant", "value": 1.0}}]),
        "loads[0].dof",
        "a DOF no drive turns",
    );
    refused(
        |v| v["initial"] = json!([{"dof": "base", "v": 3.0}]),
        "initial[0].dof",
        "a DOF no drive turns",
    );
    refused(
        |v| v["drives"][0]["name"] = json!("shaft"),
        "drives[0].name",
        "unique",
    );
    refused(
        |v| {
            v["dofs"][0]["motion"] = json!("translation");
            v["dofs"][1]["motion"] = json!("translation");
        },
        "drives[0].dof",
        "a turning DOF",
    );
}

/// The independent reference writes out the equations of free DOFs alone: it refuses a
/// drive, naming it.
#[test]
fn the_reference_refuses_a_drive_by_name() {
    match reference::Equations::new(&driven(RIPPLE)) {
        Err(e @ reference::ReferenceError::Unsupported { .. }) => {
            let text = e.to_string();
            assert!(text.contains("dyno") && text.contains("drive"), "{text}");
        }
        other => panic!("expected the drive refused, got {:?}", other.map(|_| ())),
    }
}

/// Adaptive steps follow the integrated DOFs alone: an oscillator beside a drive that turns a
/// DOF joined to nothing, with a large ripple (whose acceleration changes by 1e4 rad/s^2 in a
/// step), takes exactly the steps of the oscillator alone, to the bit. Counting the drive's
/// acceleration (or its ever-growing angle in the displacement scale) would change them.
#[test]
fn adaptive_steps_leave_a_prescribed_motion_out_of_their_error_estimate() {
    let solver = json!({"t_end": 0.5, "dt": 1e-4, "tol": 1e-12,
                        "adaptive": {"tol": 1e-6, "dt_min": 1e-8, "dt_max": 1e-2}});
    let alone = model(json!({
        "name": "alone",
        "dofs": [{"name": "mass", "inertia": J}],
        "springs": [{"name": "spring", "from": "mass", "to": "ground", "stiffness": K, "damping": C}],
        "initial": [{"dof": "mass", "u": 0.01, "v": 0.0}],
        "solver": solver
    }));
    let mut beside = alone.clone();
    let extra = model(json!({
        "name": "beside",
        "dofs": [{"name": "mass", "inertia": J}, {"name": "shaft", "inertia": 0.1}],
        "drives": [{"name": "dyno", "dof": "shaft", "speed": {"kind": "constant", "rpm": RPM},
                    "irregularity": [{"order": 6.0, "amplitude": 0.05}]}],
        "solver": {"t_end": 1.0, "dt": 1e-4}
    }));
    beside.dofs = extra.dofs;
    beside.drives = extra.drives;
    let history = |m: Model| {
        let mut record = integrator::History::new();
        let mut sim = Simulation::new(m).unwrap();
        sim.integrate(&mut record).unwrap();
        (0..record.len())
            .map(|k| {
                let s = record.state(k);
                (s.t, s.u[0], s.v[0])
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (history(alone), history(beside));
    assert!(a.len() > 50, "{} steps", a.len());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0.to_bits(), y.0.to_bits());
        assert_eq!(x.1.to_bits(), y.1.to_bits());
        assert_eq!(x.2.to_bits(), y.2.to_bits());
    }
}
