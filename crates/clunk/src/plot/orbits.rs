//! The figures of `clunk orbits`: the response along each branch against frequency, stable
//! parts solid and unstable ones dashed, the bifurcations marked, a stepped sine's points
//! over it; and the Floquet multipliers in the complex plane with the unit circle.

use std::path::Path;

use plot::{Curve, PALETTE, Panel};

use super::curve;
use super::frequency::{Text, default_columns, describe_frf, number};
use crate::Error;

/// Whether a CSV header is that of `clunk orbits`.
pub fn is_orbits(names: &[String]) -> bool {
    names.first().is_some_and(|n| n == "branch") && names.iter().any(|n| n == "spectral_radius")
}

/// `columns` (default: each mesh's `delta_h1_amplitude`, or each DOF's `u_amplitude`) along
/// each branch against frequency, with the bifurcations marked and, with `stepped`, the
/// points of a `clunk frf` CSV over them.
pub fn panels(path: &Path, asked: &[String], stepped: Option<&Path>) -> Result<Vec<Panel>, Error> {
    let text = Text::read(path)?;
    let at = |name: &str| text.column(name, path);
    let (branch, freq, stable, kind, hz) = (
        at("branch")?,
        at("frequency_hz")?,
        at("stable")?,
        at("bifurcation")?,
        at("bifurcation_hz")?,
    );
    let columns: Vec<String> = if asked.is_empty() {
        default_columns(&text, &text.meshes())
    } else {
        asked.to_vec()
    };
    let sine = stepped.map(Text::read).transpose()?;
    let marks: Vec<(f64, String)> = text
        .rows
        .iter()
        .filter(|r| !r[kind].is_empty())
        .map(|r| {
            let f = number(&r[hz]);
            (f, format!("{} at {f:.3} Hz", r[kind]))
        })
        .collect();
    let mut branches: Vec<&str> = Vec::new();
    for r in &text.rows {
        if !branches.contains(&r[branch].as_str()) {
            branches.push(&r[branch]);
        }
    }
    columns
        .iter()
        .map(|c| {
            let col = at(c)?;
            let mut curves = Vec::new();
            for (b, name) in branches.iter().enumerate() {
                let rows: Vec<&Vec<String>> =
                    text.rows.iter().filter(|r| r[branch] == *name).collect();
                curves.extend(stretches(&rows, (freq, col, stable), b, branches.len() > 1));
            }
            if let (Some(sine), Some(sine_path)) = (&sine, stepped) {
                curves.extend(stepped_points(sine, sine_path, c)?);
            }
            Ok(Panel {
                title: format!("{c} along the branch (solid: stable, dashed: unstable)"),
                x_desc: "frequency (Hz)".into(),
                y_desc: describe_frf(c),
                curves,
                marks: marks.clone(),
                ..Panel::default()
            })
        })
        .collect()
}

/// A branch's rows as curves, one per stretch of equal stability: solid where stable, dashed
/// where not, each stretch sharing its first point with the last one's end.
fn stretches(
    rows: &[&Vec<String>],
    (freq, col, stable): (usize, usize, usize),
    b: usize,
    several: bool,
) -> Vec<Curve> {
    let mut curves: Vec<Curve> = Vec::new();
    let mut labelled = [false, false];
    let mut start = 0;
    while start < rows.len() {
        let kind = rows[start][stable] == "true";
        let mut end = start;
        while end + 1 < rows.len() && (rows[end + 1][stable] == "true") == kind {
            end += 1;
        }
        let upto = (end + 1).min(rows.len() - 1);
        let x: Vec<f64> = rows[start..=upto]
            .iter()
            .map(|r| number(&r[freq]))
            .collect();
        let y: Vec<f64> = rows[start..=upto].iter().map(|r| number(&r[col])).collect();
        let word = if kind { "stable" } else { "unstable" };
        let label = match (labelled[usize::from(kind)], several) {
            (true, _) => String::new(),
            (false, true) => format!("branch {b}, {word}"),
            (false, false) => word.to_owned(),
        };
        labelled[usize::from(kind)] = true;
        let mut k = curve(&label, b, &x, &y);
        k.dashed = !kind;
        curves.push(k);
        start = end + 1;
    }
    curves
}

/// The points of a stepped sine (`clunk frf` CSV) in column `c`, one set per direction.
fn stepped_points(sine: &Text, path: &Path, c: &str) -> Result<Vec<Curve>, Error> {
    let (dir, freq, col) = (
        sine.column("direction", path)?,
        sine.column("frequency_hz", path)?,
        sine.column(c, path)?,
    );
    Ok(["up", "down"]
        .iter()
        .enumerate()
        .filter_map(|(i, d)| {
            let rows = sine.sweep(dir, d);
            (!rows.is_empty()).then(|| {
                let x: Vec<f64> = rows.iter().map(|r| number(&r[freq])).collect();
                let y: Vec<f64> = rows.iter().map(|r| number(&r[col])).collect();
                let mut k = curve(&format!("stepped sine, {d}"), 2 + i, &x, &y);
                k.dots = true;
                k
            })
        })
        .collect())
}

/// The multipliers of every point of `clunk orbits --json` in the complex plane: the stable
/// orbits' in one colour, the unstable ones' in another, and the unit circle.
pub fn multipliers_panels(path: &Path) -> Result<Vec<Panel>, Error> {
    let bad = |why: String| Error::Content {
        flag: None,
        path: path.to_path_buf(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("expected clunk orbits --json output: {e}")))?;
    let Some(branches) = json["branches"].as_array() else {
        return Err(bad(
            "expected a \"branches\" array (clunk orbits --json)".into()
        ));
    };
    let mut sets = [Vec::new(), Vec::new()];
    for p in branches
        .iter()
        .filter_map(|b| b["points"].as_array())
        .flatten()
    {
        let stable = usize::from(p["stable"].as_bool().unwrap_or(false));
        for m in p["multipliers"].as_array().into_iter().flatten() {
            if let (Some(re), Some(im)) = (m[0].as_f64(), m[1].as_f64()) {
                sets[stable].push((re, im));
            }
        }
    }
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|k| f64::from(k).to_radians())
        .map(|a| (a.cos(), a.sin()))
        .collect();
    let mut curves = vec![Curve {
        label: "unit circle".into(),
        color: PALETTE[2],
        dashed: true,
        dots: false,
        points: circle,
    }];
    for (stable, points) in sets.into_iter().enumerate().rev() {
        curves.push(Curve {
            label: if stable == 1 {
                "stable orbits"
            } else {
                "unstable orbits"
            }
            .into(),
            color: PALETTE[1 - stable],
            dashed: false,
            dots: true,
            points,
        });
    }
    Ok(vec![Panel {
        title: "Floquet multipliers along the branches".into(),
        x_desc: "real part (-)".into(),
        y_desc: "imaginary part (-)".into(),
        curves,
        ..Panel::default()
    }])
}
