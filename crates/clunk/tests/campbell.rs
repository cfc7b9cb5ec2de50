//! The Campbell diagram of `clunk modes --campbell`: its crossings are the order lines
//! `f = k rpm / 60` met by every oscillating mode of every regime, against a closed form and
//! against the modes the same report lists.

use std::f64::consts::TAU;

use serde_json::{Value, json};

mod common;

use common::{clunk, scratch, stderr};

/// `clunk plot REPORT --kind campbell --out FIG`.
fn draw(report: &str, out: &str) -> std::process::Output {
    clunk(&["plot", report, "--kind", "campbell", "--out", out])
}

/// `clunk modes MODEL --campbell --orders ORDERS --rpm RANGE`, as JSON or as the table.
fn campbell(model: &str, orders: &str, rpm: &str, json: bool) -> std::process::Output {
    let mut args = vec![
        "modes",
        model,
        "--campbell",
        "--orders",
        orders,
        "--rpm",
        rpm,
    ];
    if json {
        args.push("--json");
    }
    clunk(&args)
}

fn json_of(out: &std::process::Output) -> Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// An inertia on a shaft to ground has one mode, `sqrt(k / J) / 2 pi`: order `k` meets it at
/// `60 f / k` rpm, and no order whose crossing falls outside the range is listed.
#[test]
fn a_single_mode_is_crossed_where_its_closed_form_says() {
    let path = scratch("campbell", "single").join("flywheel.json");
    let (j, k): (f64, f64) = (0.1, 1e4);
    let model = json!({
        "name": "flywheel",
        "dofs": [{"name": "flywheel", "inertia": j}],
        "springs": [{"name": "shaft", "from": "flywheel", "to": "ground", "stiffness": k}],
        "solver": {"t_end": 1.0, "dt": 1e-4}
    });
    std::fs::write(&path, model.to_string()).unwrap();
    let f = (k / j).sqrt() / TAU;
    // Order 2 at 1510 rpm and order 6 at 503 rpm fall inside 500:2000; order 1 (3020) does not.
    let out = campbell(path.to_str().unwrap(), "1,2,6", "500:2000", true);
    let report = json_of(&out);
    let crossings = report["campbell"]["crossings"].as_array().unwrap();
    let found: Vec<(f64, f64)> = crossings
        .iter()
        .map(|c| (c["order"].as_f64().unwrap(), c["rpm"].as_f64().unwrap()))
        .collect();
    let expected = [(6.0, 60.0 * f / 6.0), (2.0, 60.0 * f / 2.0)];
    assert_eq!(found.len(), 2, "{found:?}");
    for ((k, rpm), (ek, erpm)) in found.iter().zip(expected) {
        assert_eq!(*k, ek);
        // The eigen-solver's frequency, good to about 1e-12.
        assert!((rpm - erpm).abs() <= 1e-9 * erpm, "{rpm} against {erpm}");
    }
    // The table says the same.
    let text = campbell(path.to_str().unwrap(), "1,2,6", "500:2000", false);
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("2 crossings"), "{text}");
}

/// On the driveline every regime's every oscillating mode meets every order once, at
/// `60 f / k`: the diagram lists exactly those inside the range, by speed, each naming the
/// frequency its regime's mode has in the same report.
#[test]
fn the_crossings_are_every_regimes_modes_met_by_every_order_in_the_range() {
    let out = campbell(
        "fixtures/driveline_tip_in.json",
        "0.5,2,4",
        "600:6000",
        true,
    );
    let report = json_of(&out);
    let mut expected = Vec::new();
    for (r, regime) in report["regimes"].as_array().unwrap().iter().enumerate() {
        for (m, mode) in regime["modes"].as_array().unwrap().iter().enumerate() {
            let f = mode["frequency_hz"].as_f64().unwrap();
            for k in [0.5, 2.0, 4.0] {
                let rpm = 60.0 * f / k;
                if f > 0.0 && (600.0..=6000.0).contains(&rpm) {
                    expected.push((r, m + 1, k, f, rpm));
                }
            }
        }
    }
    let crossings = report["campbell"]["crossings"].as_array().unwrap();
    let mut found: Vec<(usize, usize, f64, f64, f64)> = crossings
        .iter()
        .map(|c| {
            (
                c["regime"].as_u64().unwrap() as usize,
                c["mode"].as_u64().unwrap() as usize,
                c["order"].as_f64().unwrap(),
                c["frequency_hz"].as_f64().unwrap(),
                c["rpm"].as_f64().unwrap(),
            )
        })
        .collect();
    assert!(found.windows(2).all(|w| w[0].4 <= w[1].4), "by speed");
    assert!(found.len() > 5, "{found:?}");
    let key = |c: &(usize, usize, f64, f64, f64)| (c.0, c.1, c.2.to_bits());
    found.sort_by_key(key);
    expected.sort_by_key(key);
    assert_eq!(found, expected);
}

#[test]
fn a_campbell_diagram_needs_its_orders_and_range() {
    for (args, says) in [
        (vec!["--campbell", "--orders", "2"], "--rpm"),
        (vec!["--orders", "2", "--rpm", "1:2"], "--campbell"),
        (
            vec!["--campbell", "--orders", "0", "--rpm", "1:2"],
            "--orders",
        ),
        (vec!["--campbell", "--orders", "2", "--rpm", "5:1"], "--rpm"),
    ] {
        let mut all = vec!["modes", "fixtures/ip_b1mm.json"];
        all.extend(args);
        let out = clunk(&all);
        assert_eq!(out.status.code(), Some(2), "{all:?}");
        assert!(stderr(&out).contains(says), "{all:?}: {}", stderr(&out));
    }
}

#[test]
fn the_diagram_is_drawn_from_the_report_and_a_report_without_one_is_refused() {
    let dir = scratch("campbell", "plot");
    let run = |extra: &[&str], name: &str| {
        let mut args = vec!["modes", "fixtures/driveline_tip_in.json", "--json"];
        args.extend(extra);
        let out = clunk(&args);
        assert!(out.status.success(), "{}", stderr(&out));
        let path = dir.join(name);
        std::fs::write(&path, &out.stdout).unwrap();
        path
    };
    let report = run(
        &["--campbell", "--orders", "2,4", "--rpm", "600:6000"],
        "m.json",
    );
    let svg = dir.join("campbell.svg");
    let out = draw(report.to_str().unwrap(), svg.to_str().unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    let drawn = std::fs::read_to_string(&svg).unwrap();
    for text in [
        "Campbell diagram",
        "order 2",
        "order 4",
        "engaged mode 3",
        "rpm",
    ] {
        assert!(drawn.contains(text), "{text} missing from the figure");
    }
    let plain = run(&[], "plain.json");
    let out = draw(plain.to_str().unwrap(), svg.to_str().unwrap());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--campbell"), "{}", stderr(&out));
}

/// A driven DOF is held in the modes: a load on a shaft from a driven base has the one mode
/// `sqrt(k / J) / 2 pi` of a load on a shaft to ground, no rigid-body mode, and the base
/// still in its shape, at rest.
#[test]
fn a_driven_dof_is_held_in_the_modes_and_the_diagram() {
    let path = scratch("campbell", "driven").join("driven.json");
    let (j, k): (f64, f64) = (0.05, 2e4);
    let model = json!({
        "name": "driven",
        "dofs": [{"name": "base", "inertia": 0.3}, {"name": "load", "inertia": j}],
        "springs": [{"name": "shaft", "from": "base", "to": "load", "stiffness": k}],
        "drives": [{"name": "dyno", "dof": "base", "speed": {"kind": "constant", "rpm": 1500.0}}],
        "solver": {"t_end": 1.0, "dt": 1e-4}
    });
    std::fs::write(&path, model.to_string()).unwrap();
    let f = (k / j).sqrt() / TAU;
    let out = campbell(path.to_str().unwrap(), "2", "100:6000", true);
    let report = json_of(&out);
    for regime in report["regimes"].as_array().unwrap() {
        let modes = regime["modes"].as_array().unwrap();
        assert_eq!(modes.len(), 1, "{regime}");
        let found = modes[0]["frequency_hz"].as_f64().unwrap();
        assert!((found - f).abs() <= 1e-9 * f, "{found} against {f}");
        assert_eq!(modes[0]["shape"]["base"].as_f64(), Some(0.0));
    }
    let rpm = report["campbell"]["crossings"][0]["rpm"].as_f64().unwrap();
    assert!((rpm - 30.0 * f).abs() <= 1e-9 * rpm);
}
