//! The figures of a run-up (`clunk runup`): order cuts and rattle metrics over rpm from its
//! CSV, and the waterfall of one signal's order spectrum over rpm from its `--json`.

use std::path::Path;

use analysis::runup::MESH_METRICS;
use plot::{Curve, PALETTE, Panel, Tile, heat};

use super::{Table, curve};
use crate::Error;

/// The dynamic range of a waterfall's colours (dB below its largest amplitude).
const WATERFALL_DB: f64 = 60.0;

/// Whether a CSV header is a run-up's.
pub fn is_runup(names: &[String]) -> bool {
    names.first().is_some_and(|n| n == "rpm") && names.iter().any(|n| n == "cycles_to_settle")
}

fn content(path: &Path, why: String) -> Error {
    Error::Content {
        flag: None,
        path: path.to_path_buf(),
        why,
    }
}

/// The unit of a run-up signal `<owner>.<quantity>`.
fn unit(signal: &str) -> &'static str {
    match signal.rsplit('.').next().unwrap_or_default() {
        "torque" => "N m",
        "force" => "N",
        "v" => "rad/s",
        "a" => "rad/s^2",
        _ => "-",
    }
}

/// One panel per signal (`--columns`; default: every torque and force), each order's
/// amplitude against rpm. A speed whose run failed is a gap.
pub fn order_cut_panels(table: &Table, path: &Path, asked: &[String]) -> Result<Vec<Panel>, Error> {
    let rpm = table.require("rpm", path)?;
    let mut signals: Vec<String> = Vec::new();
    for name in &table.names {
        if let Some((signal, _)) = name.split_once("_order")
            && !signals.iter().any(|s| s == signal)
        {
            signals.push(signal.to_owned());
        }
    }
    let chosen: Vec<String> = if asked.is_empty() {
        signals
            .iter()
            .filter(|s| matches!(unit(s), "N m" | "N"))
            .cloned()
            .collect()
    } else {
        asked.to_vec()
    };
    chosen
        .iter()
        .map(|signal| {
            let prefix = format!("{signal}_order");
            let orders: Vec<&String> = table
                .names
                .iter()
                .filter(|n| n.starts_with(&prefix))
                .collect();
            if orders.is_empty() {
                return Err(content(
                    path,
                    format!("expected order columns of {signal:?}, one of {signals:?}"),
                ));
            }
            let curves = orders
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let order = name[prefix.len()..].replace('_', ".");
                    curve(
                        &format!("order {order}"),
                        i,
                        rpm,
                        table.get(name).unwrap_or_default(),
                    )
                })
                .collect();
            Ok(Panel {
                title: format!("order cut of {signal}"),
                x_desc: "speed of the reference (rpm)".into(),
                y_desc: format!("amplitude ({})", unit(signal)),
                curves,
                markers: true,
                ..Panel::default()
            })
        })
        .collect()
}

/// `panels` (of the file `path`) with `other`'s curves (of the file `other_path`, the same
/// panels) drawn dashed over them, every curve labelled with its file's name.
pub fn overlay(panels: &mut [Panel], path: &Path, other: Vec<Panel>, other_path: &Path) {
    let stem = |p: &Path| {
        p.file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
    };
    let (mine, theirs) = (stem(path), stem(other_path));
    for (panel, o) in panels.iter_mut().zip(other) {
        for c in &mut panel.curves {
            c.label = format!("{} ({mine})", c.label);
        }
        panel.curves.extend(o.curves.into_iter().map(|mut c| {
            c.label = format!("{} ({theirs})", c.label);
            c.dashed = true;
            c
        }));
    }
}

/// The rattle metrics over rpm: one panel per metric, a curve per mesh.
pub fn rattle_panels(table: &Table, path: &Path) -> Result<Vec<Panel>, Error> {
    let rpm = table.require("rpm", path)?;
    let meshes: Vec<&str> = table
        .names
        .iter()
        .filter_map(|n| n.strip_suffix(".impacts_per_s"))
        .collect();
    if meshes.is_empty() {
        return Err(content(
            path,
            "expected the rattle metrics of a mesh (a clunk runup file with meshes)".into(),
        ));
    }
    let units = ["1/s", "W", "-", "N", "N", "rad/s^2"];
    Ok(MESH_METRICS
        .iter()
        .zip(units)
        .filter(|(m, _)| **m != "force_std")
        .map(|(metric, unit)| Panel {
            title: format!("{metric} over speed"),
            x_desc: "speed of the reference (rpm)".into(),
            y_desc: format!("{metric} ({unit})"),
            curves: meshes
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    curve(
                        m,
                        i,
                        rpm,
                        table.get(&format!("{m}.{metric}")).unwrap_or_default(),
                    )
                })
                .collect(),
            markers: true,
            ..Panel::default()
        })
        .collect())
}

/// The waterfall of one signal (`--columns`; default: the first mesh force, else the first
/// signal) from a run-up's `--json`: its order spectrum at each speed as colours against
/// speed and frequency `f = k rpm / 60`, in dB below the largest amplitude, with the cut's
/// order lines.
pub fn waterfall_panels(path: &Path, asked: &[String]) -> Result<Vec<Panel>, Error> {
    let text =
        std::fs::read_to_string(path).map_err(|e| content(path, format!("cannot read it: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| content(path, format!("expected clunk runup --json output: {e}")))?;
    let strings = |v: &serde_json::Value| -> Vec<String> {
        v.as_array()
            .into_iter()
            .flatten()
            .filter_map(|s| s.as_str().map(str::to_owned))
            .collect()
    };
    let numbers = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .into_iter()
            .flatten()
            .filter_map(serde_json::Value::as_f64)
            .collect()
    };
    let signals = strings(&json["signals"]);
    let orders = numbers(&json["spectrum_orders"]);
    let rows = json["rows"].as_array().cloned().unwrap_or_default();
    if signals.is_empty() || orders.is_empty() || rows.is_empty() {
        return Err(content(
            path,
            "expected clunk runup --json output: its signals, spectrum_orders and rows".into(),
        ));
    }
    let signal = match asked.first() {
        Some(s) => s.clone(),
        None => signals
            .iter()
            .find(|s| s.ends_with(".force"))
            .unwrap_or(&signals[0])
            .clone(),
    };
    let k = signals.iter().position(|s| *s == signal).ok_or_else(|| {
        content(
            path,
            format!("--columns {signal}: expected one of the signals {signals:?}"),
        )
    })?;
    let rpm: Vec<f64> = rows
        .iter()
        .map(|r| r["rpm"].as_f64().unwrap_or(f64::NAN))
        .collect();
    let spectra: Vec<Vec<f64>> = rows.iter().map(|r| numbers(&r["spectra"][k])).collect();
    let (tiles, top) = tiles(&rpm, &spectra, &orders);
    let (lo, hi) = (
        rpm.iter().copied().fold(f64::INFINITY, f64::min),
        rpm.iter().copied().fold(0.0, f64::max),
    );
    let curves = numbers(&json["orders"])
        .into_iter()
        .enumerate()
        .map(|(i, order)| Curve {
            label: format!("order {order}"),
            color: PALETTE[(i + 1) % PALETTE.len()],
            dashed: true,
            dots: false,
            points: vec![(lo, order * lo / 60.0), (hi, order * hi / 60.0)],
        })
        .collect();
    let name = json["model"].as_str().unwrap_or("model");
    Ok(vec![Panel {
        title: format!(
            "{name}: waterfall of {signal} ({WATERFALL_DB:.0} dB range, top {top:.3e} {})",
            unit(&signal)
        ),
        x_desc: "speed of the reference (rpm)".into(),
        y_desc: "frequency (Hz)".into(),
        curves,
        tiles,
        ..Panel::default()
    }])
}

/// The waterfall's cells: at each speed, each order's amplitude as a colour, `WATERFALL_DB`
/// below the largest (`top`, returned) black; each cell spans half the way to the next
/// speed and half an order step either side of its order's frequency.
fn tiles(rpm: &[f64], spectra: &[Vec<f64>], orders: &[f64]) -> (Vec<Tile>, f64) {
    let top = spectra.iter().flatten().copied().fold(0.0f64, f64::max);
    let half = |i: usize| {
        let left = if i > 0 {
            rpm[i] - rpm[i - 1]
        } else {
            f64::INFINITY
        };
        let right = if i + 1 < rpm.len() {
            rpm[i + 1] - rpm[i]
        } else {
            f64::INFINITY
        };
        let w = left.min(right);
        if w.is_finite() {
            0.5 * w
        } else {
            0.02 * rpm[i]
        }
    };
    let step = orders.first().copied().unwrap_or(1.0);
    let mut tiles = Vec::new();
    for (i, spectrum) in spectra.iter().enumerate() {
        let dx = half(i);
        let f = |order: f64| order * rpm[i] / 60.0;
        for (&a, &order) in spectrum.iter().zip(orders) {
            let level = if top > 0.0 && a > 0.0 {
                1.0 + 20.0 * (a / top).log10() / WATERFALL_DB
            } else {
                0.0
            };
            tiles.push(Tile {
                x: [rpm[i] - dx, rpm[i] + dx],
                y: [f(order - 0.5 * step), f(order + 0.5 * step)],
                color: heat(level),
            });
        }
    }
    (tiles, top)
}
