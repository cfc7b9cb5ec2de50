//! `clunk simulate` end to end: files written, exit codes, messages.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::{clunk, read_json, root, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch("simulate", name)
}

#[test]
fn the_impact_pair_writes_a_complete_history_and_summary() {
    let dir = scratch("complete");
    let (csv, json) = (dir.join("ip_b1mm.csv"), dir.join("ip_b1mm.json"));
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b1mm.json",
        "--out",
        csv.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.join("ip_b1mm.csv.partial").exists());
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,gear_in.u,gear_in.v,gear_in.a,gear_out.u,gear_out.v,gear_out.a,shaft_out.torque,mesh.delta,\
         mesh.contact,mesh.force"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows.last().unwrap()[0], 5.0);
    assert!(
        rows.iter()
            .all(|r| r.len() == 11 && r.iter().all(|x| x.is_finite()))
    );
    // The output shaft (10 N m/rad to ground, undamped) transmits k u_out.
    assert!(rows.iter().all(|r| r[7] == 10.0 * r[4]), "shaft_out.torque");
    assert!(
        rows.windows(2).all(|w| w[1][0] >= w[0][0]),
        "rows in time order"
    );
    // Initial acceleration T / I1 = 0.45 / 0.5.
    assert!((rows[0][3] - 0.9).abs() < 1e-15);

    // The summary agrees with the history it summarizes: one extra row at each located
    // contact change, the contact column changing exactly there.
    let s = read_json(&json);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["model"], "ip_b1mm");
    assert_eq!(s["steps"], 50_000);
    assert_eq!(s["scheme"], "average_acceleration");
    let mesh = &s["meshes"][0];
    let changes: Vec<f64> = mesh["contact_changes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["t"].as_f64().unwrap())
        .collect();
    assert!(!changes.is_empty());
    let event_rows = rows.iter().filter(|r| changes.contains(&r[0])).count();
    assert_eq!(event_rows, changes.len());
    assert_eq!(rows.len(), 50_001 + changes.len());
    for w in rows.windows(2) {
        if w[0][9] != w[1][9] {
            assert!(
                changes.contains(&w[1][0]),
                "contact changes at t = {} off an event",
                w[1][0]
            );
        }
    }
    let contact: Vec<i64> = rows.iter().map(|r| r[9] as i64).collect();
    let impacts = contact
        .windows(2)
        .filter(|w| w[1] != 0 && w[0] != w[1])
        .count();
    assert_eq!(mesh["impacts"], impacts as u64);
    // The first contact is the located crossing at sqrt(2 I1 b / (R1 T)) = 1/3 s, to the event
    // bracket (1e-10 of the 1e-4 s step) and an ulp of round-off per step of free flight.
    let first = mesh["first_contact_time"].as_f64().unwrap();
    let bound = 1e-10 * 1e-4 + (1.0 / 3.0 / 1e-4) * f64::EPSILON / 3.0;
    assert!((first - 1.0 / 3.0).abs() <= bound, "first contact {first}");
    let max_force = rows.iter().map(|r| r[10].abs()).fold(0.0, f64::max);
    assert_eq!(mesh["max_force"].as_f64().unwrap(), max_force);
    assert!(s["newton_iterations"]["total"].as_u64().unwrap() >= 50_000);
}

#[test]
fn overrides_and_decimation_shape_the_output() {
    let dir = scratch("overrides");
    let model = dir.join("m.json");
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fixtures/ip_tip.json")).unwrap(),
    )
    .unwrap();
    v["output"]["every"] = serde_json::json!(7);
    std::fs::write(&model, v.to_string()).unwrap();
    let csv = dir.join("out.csv");
    let o = clunk(&[
        "simulate",
        model.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
        "--dt",
        "1e-3",
        "--t-end",
        "1.0",
        "--scheme",
        "linear-acceleration",
        // Contact changes at step ends only: no event rows between the grid rows.
        "--no-locate",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let times: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    // Grid points 0, 7, ..., 994 and the last, 1000.
    assert_eq!(times.len(), 143 + 1);
    assert!((times[1] - 7e-3).abs() < 1e-15);
    assert_eq!(*times.last().unwrap(), 1.0);
}

#[test]
fn every_zero_writes_no_history_to_standard_output() {
    let dir = scratch("quiet");
    let model = dir.join("m.json");
    let mut v: serde_json::Value = read_json(&root().join("fixtures/ip_b0.json"));
    v["output"]["every"] = serde_json::json!(0);
    std::fs::write(&model, v.to_string()).unwrap();
    let o = clunk(&["simulate", model.to_str().unwrap(), "--t-end", "0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
}

#[test]
fn bad_input_exits_2_naming_file_field_and_expectation() {
    let dir = scratch("bad");
    let model = dir.join("bad.json");
    let text = std::fs::read_to_string(root().join("fixtures/ip_b1mm.json"))
        .unwrap()
        .replace("\"backlash\": 0.001", "\"backlash\": -0.001");
    std::fs::write(&model, text).unwrap();
    let o = clunk(&["simulate", model.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(err.contains("bad.json"), "{err}");
    assert!(
        err.contains("meshes[0].backlash: expected a finite number >= 0, found -0.001"),
        "{err}"
    );

    let o = clunk(&["simulate", "fixtures/no_such_model.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no_such_model.json: cannot read the model"),
        "{}",
        stderr(&o)
    );

    // A bad flag is named as the flag, not as the file's field it would replace.
    let o = clunk(&["simulate", "fixtures/ip_b1mm.json", "--dt", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--dt -1: expected a finite time > 0 (s)"),
        "{}",
        stderr(&o)
    );

    let o = clunk(&["simulate", "fixtures/ip_b0.json", "--out", "fixtures"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--out fixtures: expected the path of a file, found a directory"),
        "{}",
        stderr(&o)
    );

    let o = clunk(&["simulate"]);
    assert_eq!(o.status.code(), Some(2));
    let o = clunk(&["simulate", "fixtures/ip_b1mm.json", "--scheme", "euler"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_failed_run_exits_1_and_keeps_what_it_wrote() {
    let dir = scratch("failed");
    let model = dir.join("stiff.json");
    // A softening cubic spring that runs away under 80 N: k u + cubic u^3 with cubic = -10
    // loses stiffness at |u| = sqrt(20 / 30), short of the static deflection, so the mass
    // runs off and Newton fails once the tangent is no longer positive.
    let text = std::fs::read_to_string(root().join("fixtures/sdof_force1_neg.json"))
        .unwrap()
        .replace("\"cubic\": -0.1", "\"cubic\": -10.0");
    std::fs::write(&model, text).unwrap();
    let (csv, json) = (dir.join("out.csv"), dir.join("out.json"));
    std::fs::write(&csv, "an earlier result\n").unwrap();
    let o = clunk(&[
        "simulate",
        model.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("simulation failed"), "{err}");
    assert!(err.contains("out.csv.partial"), "{err}");
    // The earlier file of the same name is untouched; the partial history is complete rows.
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        "an earlier result\n"
    );
    let partial = std::fs::read_to_string(dir.join("out.csv.partial")).unwrap();
    assert!(partial.ends_with('\n'));
    let rows = partial.lines().count() - 1;
    assert!(rows >= 1);
    let s = read_json(&json);
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap().contains("t = "));
    assert_eq!(s["rows_written"], rows as u64);
}

#[test]
fn a_device_is_written_to_directly() {
    // /dev/null is no file to replace: nothing may appear beside it.
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b0.json",
        "--t-end",
        "0.01",
        "--out",
        "/dev/null",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!Path::new("/dev/null.partial").exists());
}

#[test]
fn the_energy_account_balances_and_matches_the_work_of_a_constant_torque() {
    let dir = scratch("energy");
    let (csv, energy, json) = (dir.join("h.csv"), dir.join("e.csv"), dir.join("s.json"));
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b1mm.json",
        "--out",
        csv.to_str().unwrap(),
        "--energy",
        energy.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |p: &Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (history, account) = (read(&csv), read(&energy));
    assert_eq!(
        std::fs::read_to_string(&energy).unwrap().lines().next(),
        Some("t,kinetic,elastic,dissipated,external_work,residual")
    );
    // One row per time-history row, at the same times.
    assert_eq!(account.len(), history.len());
    for (e, h) in account.iter().zip(&history) {
        assert_eq!(e[0], h[0]);
        // The constant 0.45 N m on gear_in from u = 0 does work 0.45 u_in exactly: the
        // trapezoidal rule is exact on a constant force.
        let work = 0.45 * h[1];
        assert!((e[4] - work).abs() <= 1e-12 * work.abs().max(1e-3), "{e:?}");
        // Kinetic energy from the history's velocities: J = 0.5 kg m^2 each.
        let kinetic = 0.25 * (h[2] * h[2] + h[5] * h[5]);
        assert!((e[1] - kinetic).abs() <= 1e-12 * kinetic.max(1e-9));
    }
    // Dissipation never decreases and balance holds to round-off (the mesh is linear in each
    // contact state and the impacts are located).
    assert!(account.windows(2).all(|w| w[1][3] >= w[0][3]));
    let s = read_json(&json);
    let balance = &s["energy"];
    let max = account.iter().map(|e| e[5].abs()).fold(0.0, f64::max);
    assert!(balance["max_abs_residual"].as_f64().unwrap() >= max);
    assert!(balance["relative"].as_f64().unwrap() < 1e-10, "{balance}");
}

#[test]
fn linear_acceleration_beyond_its_limit_is_refused_or_let_run_and_stopped() {
    // ip_b0's stiffest mode: two 0.5 kg m^2 gears on a 1e8 N/m mesh at 0.01 m radii,
    // omega = sqrt(2 * 1e4 / 0.5) = 200 rad/s, so linear acceleration needs dt < 2 sqrt(3) / 200
    // = 0.01732 s.
    let dir = scratch("unstable");
    let json = dir.join("s.json");
    let (h, j) = (dir.join("h.csv"), json.to_str().unwrap());
    let base = [
        "simulate",
        "fixtures/ip_b0.json",
        "--scheme",
        "linear-acceleration",
        "--dt",
        "0.0175",
        "--out",
        h.to_str().unwrap(),
        "--summary",
        j,
    ];
    let refused = clunk(&base);
    assert_eq!(refused.status.code(), Some(1), "{}", stderr(&refused));
    let err = stderr(&refused);
    assert!(
        err.contains("error: ip_b0: run refused before its first step: the scheme is unstable"),
        "{err}"
    );
    assert!(
        err.contains("dt below 1.732e-2 s; --allow-unstable"),
        "{err}"
    );
    assert!(!dir.join("h.csv.partial").exists() && !dir.join("h.csv").exists());
    let s = read_json(&json);
    assert_eq!(s["status"], "failed");
    assert_eq!(s["integrator_steps"], 0);
    assert_eq!(
        s["warnings"][1]["code"], "unstable_scheme",
        "{}",
        s["warnings"]
    );

    let o = clunk(&[&base[..], &["--allow-unstable"]].concat());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("solver.scheme: linear_acceleration: the scheme is unstable"),
        "{err}"
    );
    assert!(
        err.contains("the state grows without bound at t = "),
        "{err}"
    );
    assert!(err.contains("dt below 1.732e-2 s"), "{err}");
    let s = read_json(&json);
    assert_eq!(s["status"], "failed");
    let w = s["omega_max"].as_f64().unwrap();
    assert!((w - 200.0).abs() < 0.1, "omega_max {w}");
    assert!(dir.join("h.csv.partial").exists());

    // Just below the limit: bounded, no warning of instability (only that the step is too
    // coarse for accuracy).
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b0.json",
        "--scheme",
        "linear-acceleration",
        "--dt",
        "0.0170",
        "--out",
        dir.join("h.csv").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("unstable"), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: fixtures/ip_b0.json: solver.dt: 0.017 s"));
}

#[test]
fn killing_a_run_never_touches_an_earlier_result() {
    let dir = scratch("killed");
    let (csv, json, energy) = (dir.join("h.csv"), dir.join("s.json"), dir.join("e.csv"));
    for p in [&csv, &json, &energy] {
        std::fs::write(p, "an earlier result\n").unwrap();
    }
    // 5 million steps: long enough to be killed in the middle.
    let mut child = Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args(["simulate", "fixtures/ip_b1mm.json", "--dt", "1e-6", "--out"])
        .arg(&csv)
        .arg("--summary")
        .arg(&json)
        .arg("--energy")
        .arg(&energy)
        .current_dir(root())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let partial = dir.join("h.csv.partial");
    let started = std::time::Instant::now();
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 1 << 20 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(started.elapsed().as_secs() < 120, "no output after 120 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SIGKILL: no destructor, no flush, no rename.
    child.kill().unwrap();
    child.wait().unwrap();
    for p in [&csv, &json, &energy] {
        assert_eq!(
            std::fs::read_to_string(p).unwrap(),
            "an earlier result\n",
            "{}",
            p.display()
        );
    }
    // What was written so far is there, up to the last buffer flushed.
    let text = std::fs::read_to_string(&partial).unwrap();
    assert!(text.starts_with("t,gear_in.u,"));
    assert!(text.lines().count() > 1000);
}

/// The line a run prints counts what its summary counts: the grid's steps and the landings on
/// events make the integrator's steps, and no step took more iterations than the line says,
/// so that the iterations over the steps cannot read as a contradiction.
#[test]
fn the_summary_line_counts_the_landings_and_the_iterations_as_the_summary_does() {
    let dir = scratch("summary-line");
    let summary = dir.join("s.json");
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b1mm.json",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = stderr(&o);
    let s = read_json(&summary);
    let (grid, steps) = (
        s["steps"].as_u64().unwrap(),
        s["integrator_steps"].as_u64().unwrap(),
    );
    assert!(steps > grid, "ip_b1mm lands on its impacts");
    assert!(
        line.contains(&format!(
            "{grid} steps of 0.0001 s and {} landings on events",
            steps - grid
        )),
        "{line}"
    );
    let total = s["newton_iterations"]["total"].as_u64().unwrap();
    let most = s["newton_iterations"]["max_per_step"].as_u64().unwrap();
    assert!(
        line.contains(&format!(
            "{total} Newton iterations, event searches included (at most {most} in a step)"
        )),
        "{line}"
    );
    assert!(total >= steps, "every step takes an iteration: {line}");
}
