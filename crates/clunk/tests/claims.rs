//! What the README and docs/analysis.md claim of the program, each checked end to end: the
//! minimum clunk torque of ip_tip, the impact report of `simulate --report`, rebound velocities
//! against the closed-form Kelvin-Voigt impact, the `--scheme` override, write errors, and the
//! sweeps the docs show completing every run.

mod common;

use std::path::PathBuf;

use common::{clunk, read_json, root, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch("claims", name)
}

/// README and docs/analysis.md: on ip_tip "any drop of the input torque below 0.134 N m
/// clunks", found by `threshold --criterion 'back_impacts>=1'`. The bisection's bracket (width
/// at most `--tol`) must hold 0.134 N m to the three digits the docs give, with the criterion
/// holding below and not above.
#[test]
fn the_minimum_clunk_torque_of_ip_tip_is_the_documented_one() {
    let tol = 1e-4;
    let o = clunk(&[
        "threshold",
        "fixtures/ip_tip.json",
        "--param",
        "loads[0].signal.values[1]",
        "--range",
        "0",
        "0.45",
        "--criterion",
        "back_impacts>=1",
        "--tol",
        &tol.to_string(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let found: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let [a, b] = [
        found["bracket"][0].as_f64().unwrap(),
        found["bracket"][1].as_f64().unwrap(),
    ];
    assert!(b - a <= tol);
    assert_eq!(found["holds_above"], false);
    // 0.134 to three digits: the bracket lies in [0.1335, 0.1345).
    assert!(
        (0.1335..0.1345).contains(&a) && (0.1335..0.1345).contains(&b),
        "[{a}, {b}]"
    );
}

/// `simulate --report` prints every contact episode of the summary, one row each, after the
/// mesh's totals, on standard error.
#[test]
fn the_report_lists_every_episode_of_the_summary() {
    let dir = scratch("report");
    let summary = dir.join("s.json");
    let o = clunk(&[
        "simulate",
        "fixtures/ip_tip.json",
        "--out",
        dir.join("h.csv").to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
        "--report",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let text = &err[err.find("mesh mesh:").expect("the report")..];
    let mesh = &read_json(&summary)["meshes"][0];
    let episodes = mesh["episodes"].as_array().unwrap();
    assert!(!episodes.is_empty());
    let impacts = mesh["impacts"].as_u64().unwrap();
    let (drive, back) = (
        mesh["drive_impacts"].as_u64().unwrap(),
        mesh["back_impacts"].as_u64().unwrap(),
    );
    assert_eq!(drive + back, impacts);
    assert!(
        text.starts_with(&format!(
            "mesh mesh: {impacts} impacts ({drive} on the drive flank, {back} on the back flank),"
        )),
        "{text}"
    );
    // One row per episode, numbered from 1, its flank and start time as in the summary.
    let rows: Vec<Vec<&str>> = text
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|w| w.len() >= 3 && w[0].parse::<usize>().is_ok())
        .collect();
    assert_eq!(rows.len(), episodes.len());
    for (k, (row, ep)) in rows.iter().zip(episodes).enumerate() {
        assert_eq!(row[0], (k + 1).to_string());
        assert_eq!(row[1], if ep["flank"] == 1 { "+1" } else { "-1" });
        let start: f64 = row[2].parse().unwrap();
        assert!(
            (start - ep["start"].as_f64().unwrap()).abs() <= 5e-7,
            "{row:?}"
        );
    }
}

/// A free gear pair closing its clearance at `v0` with no load: the contact is a Kelvin-Voigt
/// spring-damper on the effective mass, so the rebound velocity is `-e v0` with
/// `e = exp(-zeta pi / sqrt(1 - zeta^2))`, `zeta = c / (2 sqrt(k m_eff))`, the contact lasting
/// half a damped period (the force turns tensile just before the flank is reached again: the
/// gated law keeps pulling, so the exit is where delta returns to b).
///
/// Average acceleration is the trapezoidal rule, which maps the oscillator's eigenvalue `s` to
/// `s' = (2 / dt) atanh(s dt / 2) = s + s^3 dt^2 / 12 + O(dt^4)`: with
/// `s = omega (-zeta + i sqrt(1 - zeta^2))` and `Omega = omega dt`, its real part shrinks by
/// `zeta omega Omega^2 / 4` and its imaginary part by `omega Omega^2 / 12`, so the decay over
/// half a period, `ln e = pi Re(s) / Im(s)`, becomes `-zeta pi (1 - Omega^2 / 6)`: the computed
/// restitution exceeds `e` by `e zeta pi Omega^2 / 6` to leading order. The located entry and
/// exit steps, shorter than `dt` and with their own local error, change that by a relative
/// `O(Omega)`.
#[test]
fn rebound_velocities_match_the_kelvin_voigt_impact() {
    let dir = scratch("rebound");
    let (j1, j2, r1, r2, k, c, b, v0) = (
        0.5f64, 1.5f64, 0.01f64, 0.02f64, 1e7f64, 300.0f64, 5e-4f64, 0.02f64,
    );
    let m_eff = 1.0 / (r1 * r1 / j1 + r2 * r2 / j2);
    let omega = (k / m_eff).sqrt();
    let zeta = c / (2.0 * (k * m_eff).sqrt());
    let e = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    let dt = 2.0 * std::f64::consts::PI / omega / 400.0;
    let model = serde_json::json!({
        "name": "rebound",
        "dofs": [{"name": "g1", "inertia": j1}, {"name": "g2", "inertia": j2}],
        "meshes": [{"name": "mesh", "driver": "g1", "driven": "g2", "driver_radius": r1,
            "driven_radius": r2, "stiffness": k, "damping": c, "backlash": 2.0 * b}],
        "initial": [{"dof": "g1", "v": v0 / r1}],
        // The impact at b / v0, the contact for half a damped period, then free flight back
        // across the clearance, which takes 2 b / (e v0): the run ends before the back flank.
        "solver": {"t_end": 2.0 * b / v0 + std::f64::consts::PI / omega, "dt": dt},
        "output": {"every": 0}
    });
    let path = dir.join("rebound.json");
    std::fs::write(&path, model.to_string()).unwrap();
    let summary = dir.join("s.json");
    let o = clunk(&[
        "simulate",
        path.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ep = &read_json(&summary)["meshes"][0]["episodes"][0];
    let (vin, vout) = (
        ep["impact_velocity"].as_f64().unwrap(),
        ep["rebound_velocity"].as_f64().unwrap(),
    );
    // Free flight is exact: the impact is at v0.
    assert!((vin - v0).abs() <= 1e-12 * v0, "impact {vin}");
    let measured = -vout / vin;
    let w_dt = omega * dt;
    let excess = e * zeta * std::f64::consts::PI * w_dt * w_dt / 6.0;
    assert!(
        ((measured - e) - excess).abs() <= w_dt * excess,
        "restitution {measured} against {e}: excess {:e}, predicted {excess:e}",
        measured - e
    );
}

/// `--scheme` overrides the file's scheme: the summary names it, with its beta, and the result
/// differs from the file's own scheme by the schemes' difference, not by nothing.
#[test]
fn the_scheme_override_changes_the_run() {
    let dir = scratch("scheme");
    let run = |extra: &[&str], name: &str| {
        let summary = dir.join(format!("{name}.json"));
        let out = dir.join(format!("{name}.csv"));
        let mut args = vec![
            "simulate",
            "fixtures/ip_b1mm.json",
            "--out",
            out.to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = clunk(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        (read_json(&summary), std::fs::read_to_string(&out).unwrap())
    };
    let (own, own_csv) = run(&[], "own");
    let (la, la_csv) = run(&["--scheme", "linear-acceleration"], "la");
    assert_eq!(own["scheme"], "average_acceleration");
    assert_eq!(la["scheme"], "linear_acceleration");
    assert_eq!(la["beta"].as_f64().unwrap(), 1.0 / 6.0);
    assert_ne!(own_csv, la_csv);
    // Both hit the flank at the same located time (free flight is exact for both schemes).
    let first = |s: &serde_json::Value| s["meshes"][0]["first_contact_time"].as_f64().unwrap();
    assert!((first(&own) - first(&la)).abs() < 1e-12);
}

/// A write error ends the run with exit 1, naming the file's failure and how far it got; the
/// summary still says what happened.
#[test]
fn a_full_device_fails_the_run_with_exit_1() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let dir = scratch("full");
    let summary = dir.join("s.json");
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b1mm.json",
        "--out",
        "/dev/full",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("cannot write the time history") && err.contains("No space left"),
        "{err}"
    );
    let s = read_json(&summary);
    assert_eq!(s["status"], "failed");
    assert!(s["t_reached"].as_f64().unwrap() < 5.0);
    let _ = root();
}

/// The words of a shell command line, single-quoted words kept whole.
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '\'' => quoted = !quoted,
            c if c.is_whitespace() && !quoted => {
                if !word.is_empty() {
                    out.push(std::mem::take(&mut word));
                }
            }
            c => word.push(c),
        }
    }
    if !word.is_empty() {
        out.push(word);
    }
    out
}

/// The `clunk` commands of a page, each continued over its `\` lines, whose first word after
/// the subcommand is a fixture and whose subcommand is one of `subcommands`.
fn commands(text: &str, subcommands: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        let mut command = line.trim_end().to_owned();
        while command.ends_with('\\') {
            command.pop();
            command.push(' ');
            command.push_str(lines.next().unwrap_or_default().trim());
        }
        if subcommands
            .iter()
            .any(|s| command.starts_with(&format!("clunk {s} fixtures/")))
        {
            out.push(command);
        }
    }
    out
}

/// Every `clunk sweep` on a fixture that the README and docs/ show completes every run: no
/// run stops as unstable (docs/model-format.md, Unstable runs) or fails otherwise. The
/// commands are read from the pages, so that a sweep added there is checked too; a page's
/// `clunk sample` commands run first, in its order, for the sweeps of its samples.
#[test]
fn every_sweep_the_docs_show_completes_every_run() {
    let mut pages = vec![root().join("README.md")];
    for entry in std::fs::read_dir(root().join("docs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            pages.push(path);
        }
    }
    pages.sort();
    let mut sweeps = 0;
    for (p, page) in pages.iter().enumerate() {
        let text = std::fs::read_to_string(page).unwrap();
        let dir = scratch(&format!("docs_sweeps_{p}"));
        for line in commands(&text, &["sample", "sweep"]) {
            let mut args = words(&line);
            // The files a page writes and reads, in a scratch folder of its own.
            for k in 1..args.len() {
                if args[k - 1] == "--out" || args[k - 1] == "--samples" {
                    args[k] = dir.join(&args[k]).display().to_string();
                }
            }
            let out = args[args.iter().position(|a| a == "--out").expect("--out") + 1].clone();
            let argv: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
            let o = clunk(&argv);
            assert!(o.status.success(), "{line}: {}", stderr(&o));
            if argv[0] == "sample" {
                continue;
            }
            let text = std::fs::read_to_string(&out).unwrap();
            let mut rows = csv::Reader::from_reader(text.as_bytes());
            let status = rows
                .headers()
                .unwrap()
                .iter()
                .position(|h| h == "status")
                .unwrap();
            let records: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
            assert!(!records.is_empty(), "{line}: no runs");
            for r in &records {
                assert_eq!(&r[status], "completed", "{line}: {r:?}");
            }
            sweeps += 1;
        }
    }
    // docs/analysis.md's torque sweep, docs/driveline.md's two hysteresis sweeps and
    // docs/ensembles.md's tolerance study at least.
    assert!(sweeps >= 4, "{sweeps} sweeps found in the docs");
}
