//! `clunk orbits`: the branch of the impact pair, its JSON and its two figures, and every bad
//! flag or field refused with exit code 2, naming it.

mod common;

use common::{clunk, read_json, scratch, stderr};

const PAIR: &str = "fixtures/ip_frf.json";

#[test]
fn the_impact_pairs_branch_is_written_and_drawn() {
    let dir = scratch("orbits", "pair");
    let (csv, json) = (dir.join("orbits.csv"), dir.join("orbits.json"));
    let (csv, json) = (csv.to_str().unwrap(), json.to_str().unwrap());
    let out = clunk(&[
        "orbits", PAIR, "--load", "0", "--freq", "10:32:12", "--out", csv, "--json", json,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Two folds bound the band where the unstable middle of the branch lies.
    assert!(stderr(&out).contains("fold at 28.5"), "{}", stderr(&out));
    assert!(stderr(&out).contains("fold at 12.9"), "{}", stderr(&out));
    let text = std::fs::read_to_string(csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for name in [
        "branch",
        "point",
        "frequency_hz",
        "grid",
        "stable",
        "spectral_radius",
        "bifurcation",
        "bifurcation_hz",
        "regime",
        "gear_in.u_amplitude",
        "mesh.delta_min",
        "mesh.impacts_per_period",
    ] {
        assert!(header.contains(&name), "{name} in {header:?}");
    }
    let doc = read_json(std::path::Path::new(json));
    let points = doc["branches"][0]["points"].as_array().unwrap();
    assert_eq!(points.len(), text.lines().count() - 1);
    let grid = points.iter().filter(|p| p["grid"] == true).count();
    // 12 grid frequencies, of which 14, 16, ..., 28 Hz lie in the band three times.
    assert_eq!(grid, 12 + 2 * 8, "{grid} grid points");
    let p = &points[0];
    assert_eq!(p["multipliers"].as_array().unwrap().len(), 4);
    assert_eq!(p["state"]["u"].as_array().unwrap().len(), 2);
    assert!(p["mesh.delta_min"].is_number() && p["regime"].is_string());
    let frf = dir.join("frf.csv");
    let out = clunk(&[
        "frf",
        PAIR,
        "--load",
        "0",
        "--freq",
        "10:32:12",
        "--out",
        frf.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    for (kind, input) in [("orbits", csv), ("multipliers", json)] {
        let fig = dir.join(format!("{kind}.svg"));
        let mut args = vec![
            "plot",
            input,
            "--kind",
            kind,
            "--out",
            fig.to_str().unwrap(),
        ];
        if kind == "orbits" {
            args.extend(["--with", frf.to_str().unwrap()]);
        }
        let out = clunk(&args);
        assert!(out.status.success(), "{kind}: {}", stderr(&out));
        assert!(
            std::fs::metadata(&fig).unwrap().len() > 1000,
            "{kind} drawn"
        );
    }
}

#[test]
fn every_bad_flag_or_field_exits_2_naming_it() {
    let dir = scratch("orbits", "bad");
    let two = dir.join("two_loads.json");
    let mut model = read_json(&common::root().join(PAIR));
    model["loads"].as_array_mut().unwrap().push(
        serde_json::json!({"dof": "gear_out", "signal": {"kind": "harmonic",
            "amplitude": 0.1, "omega": 30.0}}),
    );
    std::fs::write(&two, model.to_string()).unwrap();
    let two = two.to_str().unwrap();
    let free = dir.join("free.json");
    let mut model = read_json(&common::root().join(PAIR));
    model["springs"] = serde_json::json!([]);
    std::fs::write(&free, model.to_string()).unwrap();
    let free = free.to_str().unwrap();
    let cases: [(&[&str], &str); 9] = [
        (
            &[free, "--load", "0", "--freq", "4:34"],
            "springs: expected a model held to ground",
        ),
        (&[PAIR, "--load", "3", "--freq", "4:34"], "--load 3"),
        (&[PAIR, "--load", "0", "--freq", "34:4"], "--freq 34:4"),
        (&[PAIR, "--load", "0", "--freq", "0:4:3"], "--freq 0:4:3"),
        (&[PAIR, "--load", "0", "--freq", "4:x"], "--freq 4:x"),
        (
            &[PAIR, "--load", "0", "--freq", "4:34", "--start", "40"],
            "--start 40",
        ),
        (
            &[
                PAIR,
                "--load",
                "0",
                "--freq",
                "4:34",
                "--period-multiple",
                "0",
            ],
            "--period-multiple 0",
        ),
        (
            &[two, "--load", "0", "--freq", "4:34"],
            "loads[1].signal: expected a constant",
        ),
        (
            &["fixtures/ip_b1mm.json", "--load", "0", "--freq", "4:34"],
            "loads[0].signal: expected a harmonic",
        ),
    ];
    for (args, says) in cases {
        let mut full = vec!["orbits"];
        full.extend_from_slice(args);
        let out = clunk(&full);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
    }
}
