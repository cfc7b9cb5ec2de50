//! `clunk runup`: the table, its JSON and its figures from the rattle rig, and every bad flag
//! refused with exit code 2, naming it.

mod common;

use common::{clunk, read_json, scratch, stderr};

const BENCH: &str = "fixtures/rattle_bench.json";

#[test]
fn a_run_up_writes_its_table_its_spectra_and_its_figures() {
    let dir = scratch("runup", "bench");
    let (csv, json) = (dir.join("runup.csv"), dir.join("runup.json"));
    let (csv, json) = (csv.to_str().unwrap(), json.to_str().unwrap());
    let out = clunk(&[
        "runup",
        BENCH,
        "--rpm",
        "1000:2000:3",
        "--orders",
        "2,4",
        "--settle-max",
        "2",
        "--out",
        csv,
        "--json",
        json,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for name in [
        "rpm",
        "settled",
        "mesh.force_order2",
        "mesh.force_order4",
        "motor.torque_order2",
        "loose_gear.v_order2",
        "mesh.impacts_per_s",
        "mesh.impact_energy_per_s",
        "mesh.contact_fraction",
        "mesh.force_rms",
        "mesh.force_std",
        "mesh.rattle_index",
        "loose_gear.a_rms",
        "failure",
    ] {
        assert!(header.contains(&name), "{name} in {header:?}");
    }
    assert_eq!(lines.count(), 3);
    let doc = read_json(std::path::Path::new(json));
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let signals = doc["signals"].as_array().unwrap().len();
    assert_eq!(rows[0]["spectra"].as_array().unwrap().len(), signals);
    for (kind, input) in [("order-cut", csv), ("rattle", csv), ("waterfall", json)] {
        let fig = dir.join(format!("{kind}.svg"));
        let out = clunk(&[
            "plot",
            input,
            "--kind",
            kind,
            "--out",
            fig.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{kind}: {}", stderr(&out));
        assert!(
            std::fs::metadata(&fig).unwrap().len() > 1000,
            "{kind} drawn"
        );
    }
}

#[test]
fn every_bad_flag_exits_2_naming_it() {
    let cases: [(&[&str], &str); 8] = [
        (
            &[
                "fixtures/ip_b1mm.json",
                "--rpm",
                "600:900:2",
                "--orders",
                "2",
            ],
            "drives: expected a drive",
        ),
        (
            &[BENCH, "--rpm", "0:900:2", "--orders", "2"],
            "--rpm 0:900:2",
        ),
        (
            &[BENCH, "--rpm", "600:900", "--orders", "2"],
            "--rpm 600:900",
        ),
        (
            &[BENCH, "--rpm", "600:900:2", "--orders", "0"],
            "--orders 0",
        ),
        (
            &[
                BENCH,
                "--rpm",
                "600:900:2",
                "--orders",
                "2",
                "--drive",
                "crank",
            ],
            "--drive crank",
        ),
        (
            &[
                BENCH,
                "--rpm",
                "600:900:2",
                "--orders",
                "2",
                "--reference",
                "hub",
            ],
            "--reference hub",
        ),
        (
            &[BENCH, "--mode", "ramp", "--orders", "2"],
            "drives[0].speed: expected a ramp",
        ),
        (
            &[
                BENCH,
                "--rpm",
                "600:900:2",
                "--orders",
                "2",
                "--settle-tol",
                "0",
            ],
            "--settle-tol 0",
        ),
    ];
    for (args, said) in cases {
        let mut all = vec!["runup"];
        all.extend_from_slice(args);
        let out = clunk(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(said), "{args:?}: {}", stderr(&out));
    }
    // Steps need their speeds.
    let out = clunk(&["runup", BENCH, "--orders", "2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--rpm"), "{}", stderr(&out));
}
