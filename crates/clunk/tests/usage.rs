//! The command line as a user meets it: the data stream kept clean, closed pipes, scheme
//! spellings, flags named in their errors, exit codes (2 for bad input or usage, 1 for a run
//! that failed), integer counts.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};

use common::{clunk, read_json, root, scratch, stderr};

/// `--report` without `--out` keeps standard output a CSV: the report goes to standard
/// error, or to `--report FILE`.
#[test]
fn the_report_never_enters_the_csv_on_standard_output() {
    let o = clunk(&["simulate", "fixtures/ip_tip.json", "--report"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = String::from_utf8(o.stdout.clone()).unwrap();
    let mut lines = csv.lines();
    let width = lines.next().unwrap().split(',').count();
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), width, "{line}");
        assert!(fields.iter().all(|f| f.parse::<f64>().is_ok()), "{line}");
    }
    assert!(stderr(&o).contains("mesh mesh:"));
    let dir = scratch("usage", "report");
    let file = dir.join("report.txt");
    let o = clunk(&[
        "simulate",
        "fixtures/ip_tip.json",
        "--out",
        dir.join("h.csv").to_str().unwrap(),
        "--report",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&file)
            .unwrap()
            .starts_with("mesh mesh:")
    );
    assert!(!stderr(&o).contains("mesh mesh:"));
}

/// A reader that closes the pipe early (`| head`) ends the command quietly: exit 0, no panic.
#[test]
fn a_closed_pipe_is_no_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args([
            "threshold",
            "fixtures/tip_out_single_mode.json",
            "--param",
            "loads[0].signal.values[1]",
            "--range",
            "0",
            "0.45",
            "--criterion",
            "separations>=1",
            "--tol",
            "0.05",
            "--json",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
}

/// `simulate`'s time history on standard output, its reader gone after the first line: the
/// run ends quietly with exit 0, no error, and the summary says it stopped there.
#[test]
fn a_closed_pipe_ends_simulate_quietly() {
    let dir = scratch("usage", "pipe");
    let summary = dir.join("s.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args(["simulate", "fixtures/ip_tip.json", "--summary"])
        .arg(&summary)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    out.read_exact(&mut first).unwrap();
    drop(out);
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked") && !err.contains("error"), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
    let s = read_json(&summary);
    assert_eq!(s["status"], "stopped", "{s}");
    assert!(s["t_reached"].as_f64().unwrap() < 5.0, "{s}");
}

/// Every scheme of the file on the command line, in either spelling, with its parameters;
/// generalized-alpha at rho_inf = 1 is average acceleration (to the Newton tolerance).
#[test]
fn every_scheme_is_accepted_in_either_spelling() {
    let dir = scratch("usage", "schemes");
    let run = |extra: &[&str], name: &str| -> serde_json::Value {
        let summary = dir.join(format!("{name}.json"));
        let mut args = vec![
            "simulate",
            "fixtures/ip_b1mm.json",
            "--t-end",
            "1",
            "--out",
            "/dev/null",
            "--summary",
            summary.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = clunk(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        read_json(&summary)
    };
    for spelling in ["linear-acceleration", "linear_acceleration"] {
        assert_eq!(
            run(&["--scheme", spelling], "la")["scheme"],
            "linear_acceleration"
        );
    }
    let ga = run(&["--scheme", "generalized_alpha", "--rho-inf", "1"], "ga");
    let aa = run(&["--scheme", "average-acceleration"], "aa");
    assert_eq!(ga["scheme"], "generalized_alpha");
    let first = |s: &serde_json::Value| s["meshes"][0]["first_contact_time"].as_f64().unwrap();
    assert!((first(&ga) - first(&aa)).abs() < 1e-12);
    let hht = run(&["--scheme", "hht", "--hht-alpha", "-0.1"], "hht");
    assert_eq!(hht["scheme"], "hht");
    let nm = run(
        &["--scheme", "newmark", "--gamma", "0.5", "--beta", "0.25"],
        "nm",
    );
    assert_eq!(
        (nm["gamma"].as_f64(), nm["beta"].as_f64()),
        (Some(0.5), Some(0.25))
    );
    // A scheme without its parameter is bad input, named.
    let o = clunk(&["simulate", "fixtures/ip_b1mm.json", "--scheme", "hht"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("solver.hht_alpha"), "{}", stderr(&o));
}

/// Bad usage exits 2 and names what was wrong: a flag by its name, a range without a change,
/// an output in a folder that does not exist.
#[test]
fn bad_usage_exits_2_naming_the_flag() {
    let o = clunk(&["simulate", "fixtures/ip_b1mm.json", "--dt", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--dt 0: expected a finite time > 0"),
        "{}",
        stderr(&o)
    );
    let o = clunk(&["simulate", "fixtures/ip_b1mm.json", "--t-end", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--t-end -1"), "{}", stderr(&o));
    let o = clunk(&[
        "threshold",
        "fixtures/ip_b1mm.json",
        "--param",
        "loads[0].signal.value",
        "--range",
        "0.4",
        "0.5",
        "--criterion",
        "impacts>=1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no threshold to bisect"));
    for sub in [
        &["simulate", "fixtures/ip_b1mm.json", "--out"][..],
        &[
            "sweep",
            "fixtures/ip_b1mm.json",
            "--param",
            "meshes[0].backlash=1e-3:2e-3:2",
            "--out",
        ][..],
        &["schema", "--out"][..],
    ] {
        let mut args = sub.to_vec();
        args.push("no/such/folder/x.csv");
        let o = clunk(&args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("found no folder no/such/folder"),
            "{}",
            stderr(&o)
        );
    }
}

/// A sweep's counts are integers.
#[test]
fn sweep_counts_print_as_integers() {
    let dir = scratch("usage", "sweep");
    let out = dir.join("s.csv");
    let o = clunk(&[
        "sweep",
        "fixtures/ip_b1mm.json",
        "--param",
        "meshes[0].backlash=1e-3:2e-3:2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "impacts").unwrap();
    for line in lines {
        let impacts = line.split(',').nth(col).unwrap();
        assert!(impacts.parse::<u64>().is_ok(), "{impacts} in {line}");
    }
}

/// Every flag that the README's usage lines give a subcommand (`clunk simulate ... --report`,
/// continued over `\` lines) is one that the subcommand's `--help` lists.
#[test]
fn the_readme_usage_lines_name_only_flags_that_exist() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut usage: Vec<(String, String)> = Vec::new();
    let mut continued = false;
    for line in readme.lines() {
        let text = line.split(" # ").next().unwrap_or(line);
        if continued {
            usage.last_mut().unwrap().1.push_str(text);
        } else if let Some(rest) = text.strip_prefix("clunk ") {
            let sub = rest
                .split_whitespace()
                .next()
                .unwrap_or_default()
                .to_owned();
            usage.push((sub, rest.to_owned()));
        } else {
            continue;
        }
        continued = text.trim_end().ends_with('\\');
    }
    let subcommands = ["simulate", "threshold", "sweep", "merge", "plot", "sample"];
    for sub in subcommands {
        assert!(
            usage.iter().any(|(s, _)| s == sub),
            "no usage line for {sub}"
        );
    }
    for (sub, line) in usage
        .iter()
        .filter(|(s, _)| subcommands.contains(&s.as_str()))
    {
        let help = clunk(&[sub.as_str(), "--help"]);
        assert!(help.status.success(), "{sub} --help: {}", stderr(&help));
        let help = String::from_utf8(help.stdout).unwrap();
        let flags = line
            .split(|c: char| c.is_whitespace() || "[]|='\"".contains(c))
            .filter(|w| w.starts_with("--"));
        for flag in flags {
            assert!(
                help.split_whitespace()
                    .any(|w| w.trim_end_matches(',') == flag),
                "README: clunk {sub} {flag} is not in `clunk {sub} --help`"
            );
        }
    }
}

/// `--grid-only` writes the grid points alone, uniformly sampled: ip_tip's 50,001 points at
/// `k dt`; by default the 38 located contact changes add a row each, off the grid.
#[test]
fn grid_only_keeps_the_time_history_uniformly_sampled() {
    let dir = scratch("usage", "grid_only");
    let times = |extra: &[&str]| -> Vec<f64> {
        let out = dir.join("h.csv");
        let mut args = vec![
            "simulate",
            "fixtures/ip_tip.json",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = clunk(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    let dt = 1e-4;
    let grid = times(&["--grid-only"]);
    assert_eq!(grid.len(), 50_001);
    for (k, t) in grid.iter().enumerate() {
        assert!((t - k as f64 * dt).abs() <= 1e-12, "row {k}: t = {t}");
    }
    let all = times(&[]);
    assert_eq!(all.len(), 50_001 + 38);
    let off_grid = all
        .iter()
        .filter(|t| ((*t / dt).round() * dt - *t).abs() > 1e-12)
        .count();
    assert_eq!(off_grid, 38);
}

/// Linked parameter paths vary several numbers by one value, and an element can be named
/// instead of indexed: the sweep over `meshes[mesh].backlash,meshes[0].alpha` equals, run by
/// run, the sweeps that set both numbers by index.
#[test]
fn linked_and_named_parameter_paths_set_every_number_they_name() {
    let dir = scratch("usage", "linked");
    let (linked, plain) = (dir.join("linked.csv"), dir.join("plain.csv"));
    let o = clunk(&[
        "sweep",
        "fixtures/ip_b1mm.json",
        "--param",
        "meshes[mesh].backlash,meshes[0].alpha=0:0.001:3",
        "--out",
        linked.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&linked).unwrap();
    assert!(text.starts_with("run,runs,\"meshes[mesh].backlash,meshes[0].alpha\",status,"));
    // The same three models by a grid whose second axis repeats the first's value.
    let o = clunk(&[
        "sweep",
        "fixtures/ip_b1mm.json",
        "--param",
        "meshes[0].backlash=0:0.001:3",
        "--param",
        "meshes[0].alpha=0:0.001:3",
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = |t: &str| -> Vec<String> {
        t.lines()
            .skip(1)
            .map(|l| l.splitn(4, ',').last().unwrap().to_owned())
            .collect()
    };
    let plain_text = std::fs::read_to_string(&plain).unwrap();
    let plain_rows = rows(&plain_text);
    let diagonal: Vec<String> = [0, 4, 8]
        .iter()
        .map(|&k| plain_rows[k].splitn(2, ',').last().unwrap().to_owned())
        .collect();
    assert_eq!(rows(&text), diagonal);
    let o = clunk(&[
        "sweep",
        "fixtures/ip_b1mm.json",
        "--param",
        "meshes[msh].backlash=0:0.001:3",
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("(did you mean `mesh`?)"),
        "{}",
        stderr(&o)
    );
}

/// `clunk schema` prints the model format's JSON Schema, to standard output or `--out`, the
/// same either way and the library's own.
#[test]
fn the_schema_is_printed_or_written() {
    let o = clunk(&["schema"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed, drivetrain::Model::schema());
    let out = scratch("usage", "schema").join("model.schema.json");
    let o = clunk(&["schema", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_json(&out), printed);
    assert_eq!(printed["properties"]["solver"]["$ref"], "#/$defs/Solver");
}
