//! `clunk threshold`, `sweep`, `merge` and `plot` end to end.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::{clunk, root, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch("analysis", name)
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The single-mode tip-out estimate: a mass preloaded by `T0` on its flank, the torque
/// stepping to `T1`, sees the mesh force swing to `F1 - OS (F0 - F1)`, so contact is lost for
/// `T1 / T0 < OS / (1 + OS)`, `OS = exp(-zeta pi / sqrt(1 - zeta^2))`.
fn single_mode_threshold(t0: f64, zeta: f64) -> f64 {
    let os = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    t0 * os / (1.0 + os)
}

#[test]
fn threshold_finds_the_tip_out_torque_of_the_single_mode_estimate() {
    let dir = scratch("threshold");
    // Undamped, and with 10 % of critical damping on the mesh:
    // c = 2 zeta sqrt(k m_eff), m_eff = J / r^2 = 5000 kg (the output is 2e9 times heavier).
    let text = std::fs::read_to_string(root().join("fixtures/tip_out_single_mode.json")).unwrap();
    for zeta in [0.0f64, 0.1] {
        let c = 2.0 * zeta * (1e8f64 * 5000.0).sqrt();
        let model = dir.join(format!("zeta{zeta}.json"));
        std::fs::write(
            &model,
            text.replace("\"damping\": 0.0", &format!("\"damping\": {c}")),
        )
        .unwrap();
        let tol = 1e-4;
        let o = clunk(&[
            "threshold",
            model.to_str().unwrap(),
            "--param",
            "loads[0].signal.values[1]",
            "--range",
            "0",
            "0.45",
            "--criterion",
            "separations>=1",
            "--tol",
            &tol.to_string(),
            "--json",
        ]);
        let r = json(&o);
        let found = r["threshold"].as_f64().unwrap();
        let expected = single_mode_threshold(0.45, zeta);
        // The bracket's midpoint is within tol / 2 of the discrete threshold, which is within
        // O((omega dt)^2) = 2e-6 relative of the exact one.
        assert!(
            (found - expected).abs() <= tol,
            "zeta {zeta}: found {found}, expected {expected}"
        );
        let [a, b] = [
            r["bracket"][0].as_f64().unwrap(),
            r["bracket"][1].as_f64().unwrap(),
        ];
        assert!(b - a <= tol && a <= found && found <= b);
        assert_eq!(r["holds_above"], false);
        assert_eq!(
            r["runs"].as_u64().unwrap() as usize,
            r["probes"].as_array().unwrap().len()
        );
    }
}

#[test]
fn threshold_refuses_a_range_without_a_change() {
    let o = clunk(&[
        "threshold",
        "fixtures/tip_out_single_mode.json",
        "--param",
        "loads[0].signal.values[1]",
        "--range",
        "0.3",
        "0.45",
        "--criterion",
        "separations>=1",
    ]);
    // A range in which the criterion does not change is bad usage: exit 2.
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("is false at both ends of --range"),
        "{}",
        stderr(&o)
    );
    let o = clunk(&[
        "threshold",
        "fixtures/tip_out_single_mode.json",
        "--param",
        "loads[0].signal.values[7]",
        "--range",
        "0",
        "1",
        "--criterion",
        "impacts>=1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("expected an index below 2 at loads[0].signal.values[7]"),
        "{}",
        stderr(&o)
    );
}

fn sweep(dir: &Path, out: &str, extra: &[&str]) -> String {
    let path = dir.join(out);
    let mut args = vec![
        "sweep",
        "fixtures/tip_out_single_mode.json",
        "--param",
        "loads[0].signal.values[1]=-0.45:0.45:7",
        "--param",
        "dofs[1].inertia=1e9:2e9:2",
        "--out",
        path.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = clunk(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn two_shards_merged_equal_the_whole_sweep() {
    let dir = scratch("sweep");
    let whole = sweep(&dir, "whole.csv", &["--jobs", "2"]);
    sweep(&dir, "s0.csv", &["--shard", "0/2", "--jobs", "1"]);
    sweep(&dir, "s1.csv", &["--shard", "1/2"]);
    let merged = dir.join("merged.csv");
    let o = clunk(&[
        "merge",
        dir.join("s1.csv").to_str().unwrap(),
        dir.join("s0.csv").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), whole);

    let mut lines = whole.lines();
    assert_eq!(
        lines.next().unwrap(),
        "run,runs,loads[0].signal.values[1],dofs[1].inertia,status,impacts,drive_impacts,back_impacts,\
         separations,max_impact_velocity,max_force,impact_energy,first_contact_time,error"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 14);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k.to_string());
        assert_eq!(r[4], "completed");
    }
    // Contact is lost below 0.225 N m (undamped): -0.45, -0.3, -0.15, 0 and 0.15 separate,
    // 0.3 and 0.45 do not, whatever the output inertia.
    for r in &rows {
        let t1: f64 = r[2].parse().unwrap();
        let separations: f64 = r[8].parse().unwrap();
        assert_eq!(separations > 0.0, t1 < 0.225, "{r:?}");
    }

    // A missing shard and a duplicated one are refused.
    let o = clunk(&[
        "merge",
        dir.join("s0.csv").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("expected runs 0 to 13 once each, found 7 missing (runs 1, 3, 5"),
        "{}",
        stderr(&o)
    );
    let o = clunk(&[
        "merge",
        dir.join("s0.csv").to_str().unwrap(),
        dir.join("whole.csv").to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("run 0 is also in"), "{}", stderr(&o));
}

#[test]
fn a_failed_run_is_a_row_and_does_not_stop_the_sweep() {
    let dir = scratch("sweep_failure");
    // A negative inertia is refused by validation: that run fails, the others complete.
    let out = dir.join("s.csv");
    let o = clunk(&[
        "sweep",
        "fixtures/tip_out_single_mode.json",
        "--param",
        "dofs[0].inertia=-0.5:0.5:3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut r = csv_rows(&out);
    r.remove(0);
    assert_eq!(r[0][3], "failed");
    assert!(
        r[0].last()
            .unwrap()
            .contains("dofs[0].inertia: expected a finite number > 0")
    );
    assert_eq!(r[1][3], "failed"); // inertia 0
    assert_eq!(r[2][3], "completed");
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap();
    reader
        .records()
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect()
}

/// Parses an SVG back: well-formed XML whose root is `<svg>` of the size asked for, with
/// polylines drawn and the given texts among its labels.
fn assert_svg(path: &Path, texts: &[&str]) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc =
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.attribute("width"), Some("900"));
    let lines = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .count();
    assert!(lines > 0, "no curve drawn in {}", path.display());
    let labels: Vec<&str> = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "text")
        .filter_map(|n| n.text())
        .collect();
    for t in texts {
        assert!(
            labels.iter().any(|l| l.contains(t)),
            "{t:?} not among {labels:?}"
        );
    }
}

/// Decodes a PNG back: 8-bit RGB of the size asked for, not blank.
fn assert_png(path: &Path) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((info.width, info.color_type), (900, png::ColorType::Rgb));
    let pixels = &pixels[..info.buffer_size()];
    let ink = pixels
        .chunks_exact(3)
        .filter(|p| p != &[255, 255, 255])
        .count();
    assert!(
        ink > pixels.len() / 300,
        "a blank picture: {ink} pixels drawn"
    );
}

#[test]
fn plots_are_written_as_svg_and_png() {
    let dir = scratch("plot");
    let history = dir.join("h.csv");
    let o = clunk(&[
        "simulate",
        "fixtures/ip_tip.json",
        "--out",
        history.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (kind, label) in [
        ("history", "mesh.delta (m)"),
        ("phase", "gear_in.v (rad/s)"),
        ("contact", "mesh.contact (-1 / 0 / +1)"),
    ] {
        let fig = dir.join(format!("{kind}.svg"));
        let o = clunk(&[
            "plot",
            history.to_str().unwrap(),
            "--kind",
            kind,
            "--out",
            fig.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{kind}: {}", stderr(&o));
        assert_svg(
            &fig,
            &[label, "t (s)"][..if kind == "phase" { 1 } else { 2 }],
        );
    }
    let png = dir.join("history.png");
    let o = clunk(&[
        "plot",
        history.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_png(&png);

    let s = sweep(&dir, "s.csv", &[]);
    assert!(s.contains("completed"));
    let fig = dir.join("sweep.svg");
    let o = clunk(&[
        "plot",
        dir.join("s.csv").to_str().unwrap(),
        "--out",
        fig.to_str().unwrap(),
        "--mark",
        "0.225",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_svg(
        &fig,
        &["threshold 0.225", "loads[0].signal.values[1] (N m)"],
    );
    // Bad input: an unknown column, an unknown format.
    let o = clunk(&[
        "plot",
        history.to_str().unwrap(),
        "--columns",
        "nope.u",
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("expected a column \"nope.u\""),
        "{}",
        stderr(&o)
    );
    let o = clunk(&["plot", history.to_str().unwrap(), "--out", "fig.jpg"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("expected a file name ending in .svg or .png"),
        "{}",
        stderr(&o)
    );
}

/// Each panel in its own unit: a sliding DOF's in m, m/s and N when `--model` says how it moves,
/// a turning DOF's in rad and N m, and a sweep's model number in the loaded DOF's unit; a
/// model without the file's DOFs is refused naming `--model`.
#[test]
fn panels_are_labelled_in_the_units_of_the_model_that_wrote_them() {
    let dir = scratch("plot_units");
    let history = dir.join("sdof.csv");
    let sdof = "fixtures/sdof_force1_lin.json";
    let o = clunk(&[
        "simulate",
        sdof,
        "--t-end",
        "1",
        "--out",
        history.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fig = dir.join("sdof.svg");
    let plot = |extra: &[&str]| {
        let mut args = vec![
            "plot",
            history.to_str().unwrap(),
            "--columns",
            "mass.u,mass.v,spring.torque",
            "--out",
            fig.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        clunk(&args)
    };
    let o = plot(&["--model", sdof]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_svg(&fig, &["mass.u (m)", "mass.v (m/s)", "spring.torque (N)"]);
    let o = plot(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_svg(
        &fig,
        &["mass.u (rad)", "mass.v (rad/s)", "spring.torque (N m)"],
    );
    let o = plot(&["--model", "fixtures/ip_b1mm.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--model fixtures/ip_b1mm.json") && stderr(&o).contains("\"mass\""),
        "{}",
        stderr(&o)
    );

    let sweep = dir.join("sweep.csv");
    let o = clunk(&[
        "sweep",
        sdof,
        "--param",
        "loads[0].signal.value=40:80:2",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = clunk(&[
        "plot",
        sweep.to_str().unwrap(),
        "--columns",
        "max_force",
        "--model",
        sdof,
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_svg(&fig, &["loads[0].signal.value (N)"]);
}
