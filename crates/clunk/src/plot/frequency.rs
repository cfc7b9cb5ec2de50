//! The frequency-domain figures: a frequency response (`clunk frf`'s CSV) with its rattle
//! regimes shaded, its bifurcation diagram (the Poincaré points of delta), and the amplitude
//! spectra of time-history columns with the natural frequencies of `clunk modes` marked.

use std::path::Path;

use plot::{Band, Curve, PALETTE, Panel};

use super::table::{describe_param, open, unreadable};
use super::{Table, curve};
use crate::Error;

/// A CSV read as text, for the columns that hold words or lists.
pub struct Text {
    pub(super) names: Vec<String>,
    pub(super) rows: Vec<Vec<String>>,
}

impl Text {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let (mut r, names) = open(path)?;
        let rows = r
            .records()
            .enumerate()
            .map(|(i, rec)| {
                rec.map(|r| r.iter().map(str::to_owned).collect())
                    .map_err(|e| unreadable(path, format!("row {}: {e}", i + 1)))
            })
            .collect::<Result<Vec<Vec<String>>, _>>()?;
        Ok(Self { names, rows })
    }

    pub(super) fn column(&self, name: &str, path: &Path) -> Result<usize, Error> {
        self.names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::Content {
                flag: None,
                path: path.to_path_buf(),
                why: format!(
                    "expected a column {name:?} (a clunk frf or orbits file), found {:?}",
                    self.names
                ),
            })
    }

    /// The meshes of an FRF file, from its `<mesh>.regime` columns.
    pub(super) fn meshes(&self) -> Vec<&str> {
        self.names
            .iter()
            .filter_map(|n| n.strip_suffix(".regime"))
            .collect()
    }

    /// The rows of one sweep direction, in file order.
    pub(super) fn sweep<'a>(&'a self, dir: usize, direction: &str) -> Vec<&'a Vec<String>> {
        self.rows.iter().filter(|r| r[dir] == direction).collect()
    }

    /// The varied number's column and its distinct values in file order, for a file of
    /// `clunk frf --param` (its first column); `None` for a single response.
    fn param(&self) -> Option<(usize, Vec<String>)> {
        if self.names.first().is_none_or(|n| n == "direction") {
            return None;
        }
        let mut values: Vec<String> = Vec::new();
        for r in &self.rows {
            if !values.contains(&r[0]) {
                values.push(r[0].clone());
            }
        }
        Some((0, values))
    }
}

/// Whether a CSV header is that of a frequency response.
pub fn is_frf(names: &[String]) -> bool {
    names.iter().take(2).any(|n| n == "direction") && names.iter().any(|n| n == "frequency_hz")
}

pub(super) fn number(cell: &str) -> f64 {
    cell.parse().unwrap_or(f64::NAN)
}

/// The default columns of an frf figure: each mesh's `delta_h1_amplitude`, or without
/// meshes each DOF's `u_amplitude`.
pub(super) fn default_columns(text: &Text, meshes: &[&str]) -> Vec<String> {
    let c: Vec<String> = meshes
        .iter()
        .map(|m| format!("{m}.delta_h1_amplitude"))
        .collect();
    if !c.is_empty() {
        return c;
    }
    text.names
        .iter()
        .filter(|n| n.ends_with(".u_amplitude"))
        .cloned()
        .collect()
}

/// The curves of column `col` against frequency `freq`, one per sweep direction (column
/// `dir`) and, for a map (`clunk frf --param`), per parameter value.
fn frf_curves(
    text: &Text,
    (dir, freq, col): (usize, usize, usize),
    directions: &[&str],
) -> Vec<Curve> {
    let groups: Vec<Option<String>> = match text.param() {
        Some((_, values)) => values.into_iter().map(Some).collect(),
        None => vec![None],
    };
    let param_name = text.names[0].clone();
    let mut curves = Vec::new();
    for (g, value) in groups.iter().enumerate() {
        for (i, d) in directions.iter().enumerate() {
            let rows: Vec<_> = text
                .sweep(dir, d)
                .into_iter()
                .filter(|r| value.as_ref().is_none_or(|v| &r[0] == v))
                .collect();
            let x: Vec<f64> = rows.iter().map(|r| number(&r[freq])).collect();
            let y: Vec<f64> = rows.iter().map(|r| number(&r[col])).collect();
            let label = match value {
                Some(v) => format!("{param_name} = {v}, {d}"),
                None => format!("{d} sweep"),
            };
            let color = if value.is_some() { g } else { i };
            let mut k = curve(&label, color, &x, &y);
            k.dashed = i > 0;
            curves.push(k);
        }
    }
    curves
}

/// `columns` (default: each mesh's `delta_h1_amplitude`, or each DOF's `u_amplitude`) against
/// frequency, one curve per sweep direction, each panel shaded with the up sweep's regime of
/// the column's mesh (or the combined regime): single-sided impacts blue, double-sided red.
pub fn frf_panels(path: &Path, asked: &[String]) -> Result<Vec<Panel>, Error> {
    let text = Text::read(path)?;
    let (dir, freq) = (
        text.column("direction", path)?,
        text.column("frequency_hz", path)?,
    );
    let meshes = text.meshes();
    let columns: Vec<String> = if asked.is_empty() {
        default_columns(&text, &meshes)
    } else {
        asked.to_vec()
    };
    let directions: Vec<&str> = ["up", "down"]
        .into_iter()
        .filter(|d| text.rows.iter().any(|r| r[dir] == *d))
        .collect();
    columns
        .iter()
        .map(|c| {
            let col = text.column(c, path)?;
            let own = meshes
                .iter()
                .find(|m| c.strip_prefix(**m).is_some_and(|r| r.starts_with('.')));
            let regime = match own {
                Some(m) => text.column(&format!("{m}.regime"), path)?,
                None => text.column("regime", path)?,
            };
            let shaded = directions.first().copied().unwrap_or("up");
            // With several responses (clunk frf --param) the first one's regime is shaded.
            let first = text.param().and_then(|(_, v)| v.into_iter().next());
            let rows: Vec<_> = text
                .sweep(dir, shaded)
                .into_iter()
                .filter(|r| first.as_ref().is_none_or(|v| &r[0] == v))
                .collect();
            let bands = regime_bands(
                &rows.iter().map(|r| number(&r[freq])).collect::<Vec<_>>(),
                &rows.iter().map(|r| r[regime].as_str()).collect::<Vec<_>>(),
            );
            let curves = frf_curves(&text, (dir, freq, col), &directions);
            Ok(Panel {
                title: format!(
                    "{c} against frequency (shaded: the {shaded} sweep's regime, SSI blue, DSI red)"
                ),
                x_desc: "frequency (Hz)".into(),
                y_desc: describe_frf(c),
                curves,
                bands,
                markers: true,
                ..Panel::default()
            })
        })
        .collect()
}

/// The stretches of frequency where a regime is `SSI` (blue) or `DSI` (red), each point's band
/// reaching halfway to its neighbours.
fn regime_bands(f: &[f64], regime: &[&str]) -> Vec<Band> {
    let mut order: Vec<usize> = (0..f.len()).collect();
    order.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
    let mid = |a: usize, b: usize| 0.5 * (f[a] + f[b]);
    order
        .iter()
        .enumerate()
        .filter_map(|(k, &i)| {
            let color = match regime[i] {
                "SSI" => PALETTE[0],
                "DSI" => PALETTE[1],
                _ => return None,
            };
            let x0 = if k == 0 { f[i] } else { mid(order[k - 1], i) };
            let x1 = order.get(k + 1).map_or(f[i], |&j| mid(i, j));
            Some(Band { x0, x1, color })
        })
        .collect()
}

pub(super) fn describe_frf(column: &str) -> String {
    let quantity = column.rsplit('.').next().unwrap_or(column);
    let unit = match quantity {
        "u_amplitude" => "rad",
        "force_max" => "N",
        "impacts_per_period" => "1/period",
        "delta_h1_phase" => "rad",
        _ => "m",
    };
    format!("{column} ({unit})")
}

/// The rattle regime over frequency and the number varied by `clunk frf --param`, one panel
/// per sweep direction: each point marked by its regime (NI green, SSI blue, DSI red).
pub fn regime_map_panels(path: &Path) -> Result<Vec<Panel>, Error> {
    let text = Text::read(path)?;
    let (dir, freq) = (
        text.column("direction", path)?,
        text.column("frequency_hz", path)?,
    );
    let regime = text.column("regime", path)?;
    if text.param().is_none() {
        return Err(Error::Content {
            flag: None,
            path: path.to_path_buf(),
            why: "expected a file of clunk frf --param (a varied number in its first column)"
                .into(),
        });
    }
    let param = &text.names[0];
    let colors = [("NI", PALETTE[2]), ("SSI", PALETTE[0]), ("DSI", PALETTE[1])];
    Ok(["up", "down"]
        .iter()
        .filter(|d| text.rows.iter().any(|r| r[dir] == **d))
        .map(|d| Panel {
            title: format!("rattle regime of the {d} sweep over frequency and {param}"),
            x_desc: "frequency (Hz)".into(),
            y_desc: describe_param(param, None),
            curves: colors
                .iter()
                .map(|(name, color)| Curve {
                    label: (*name).to_owned(),
                    color: *color,
                    dashed: false,
                    dots: false,
                    points: text
                        .sweep(dir, d)
                        .iter()
                        .filter(|r| r[regime] == *name)
                        .map(|r| (number(&r[freq]), number(&r[0])))
                        .collect(),
                })
                .filter(|c| !c.points.is_empty())
                .collect(),
            scatter: true,
            ..Panel::default()
        })
        .collect())
}

/// The Poincaré points of each mesh's delta against frequency, per sweep direction: one point
/// per frequency for a period-1 response, n for period n, a cloud for an aperiodic one.
pub fn bifurcation_panels(path: &Path, asked: &[String]) -> Result<Vec<Panel>, Error> {
    let text = Text::read(path)?;
    let (dir, freq) = (
        text.column("direction", path)?,
        text.column("frequency_hz", path)?,
    );
    let meshes: Vec<String> = if asked.is_empty() {
        text.meshes().into_iter().map(str::to_owned).collect()
    } else {
        asked.to_vec()
    };
    if meshes.is_empty() {
        return Err(Error::Content {
            flag: None,
            path: path.to_path_buf(),
            why: "expected <mesh>.poincare_delta columns: a bifurcation diagram needs a mesh"
                .into(),
        });
    }
    meshes
        .iter()
        .map(|m| {
            let col = text.column(&format!("{m}.poincare_delta"), path)?;
            let curves = ["up", "down"]
                .iter()
                .enumerate()
                .filter_map(|(i, d)| {
                    let points: Vec<(f64, f64)> = text
                        .sweep(dir, d)
                        .iter()
                        .flat_map(|r| {
                            let f = number(&r[freq]);
                            r[col].split_whitespace().map(move |x| (f, number(x)))
                        })
                        .filter(|(f, x)| f.is_finite() && x.is_finite())
                        .collect();
                    (!points.is_empty()).then(|| Curve {
                        label: format!("{d} sweep"),
                        color: PALETTE[i],
                        dashed: false,
                        dots: false,
                        points,
                    })
                })
                .collect();
            Ok(Panel {
                title: format!("{m}: Poincaré points of delta against frequency"),
                x_desc: "frequency (Hz)".into(),
                y_desc: format!("{m}.delta at the period starts (m)"),
                curves,
                scatter: true,
                ..Panel::default()
            })
        })
        .collect()
}

/// The amplitude spectrum of each of `columns` (default: each mesh's force) of a time history,
/// over its grid rows (the rows at located events left out), with the natural frequencies of a
/// `clunk modes --json` file marked, each regime's ([`mode_marks`]).
pub fn spectrum_panels(
    table: &Table,
    path: &Path,
    asked: &[String],
    modes: Option<&Path>,
) -> Result<Vec<Panel>, Error> {
    let t = table.require("t", path)?;
    let rows = metrics::grid_rows(t);
    let columns: Vec<String> = if asked.is_empty() {
        table
            .ending(&drivetrain::columns::FORCE)
            .into_iter()
            .map(str::to_owned)
            .collect()
    } else {
        asked.to_vec()
    };
    let marks = match modes {
        Some(p) => mode_marks(p)?,
        None => Vec::new(),
    };
    let tg: Vec<f64> = rows.iter().map(|&i| t[i]).collect();
    columns
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let x = table.require(c, path)?;
            let xg: Vec<f64> = rows.iter().map(|&k| x[k]).collect();
            let s = metrics::amplitude_spectrum(&tg, &xg).map_err(|e| Error::Content {
                flag: None,
                path: path.to_path_buf(),
                why: format!("column {c}: {e}"),
            })?;
            // Up to 3 times the highest mode marked, or 1.5 times the frequency below which
            // 99.9 % of the spectrum's energy lies.
            let top = marks.iter().map(|m| 3.0 * m.0).fold(0.0f64, f64::max);
            let total: f64 = s.amplitude.iter().map(|a| a * a).sum();
            let mut acc = 0.0;
            let energetic = s
                .frequency
                .iter()
                .zip(&s.amplitude)
                .find(|(_, a)| {
                    acc += *a * *a;
                    acc >= 0.999 * total
                })
                .map_or(s.frequency[s.frequency.len() - 1], |(f, _)| 1.5 * f);
            let f_max = if top > 0.0 { top } else { energetic };
            let keep = s.frequency.partition_point(|f| *f <= f_max).max(2);
            Ok(Panel {
                title: format!(
                    "{c}: amplitude spectrum (Hann window, resolution {:.4} Hz, {} grid rows)",
                    s.resolution,
                    tg.len()
                ),
                x_desc: "frequency (Hz)".into(),
                y_desc: table.describe(c),
                curves: vec![curve(c, i, &s.frequency[..keep], &s.amplitude[..keep])],
                marks: marks.clone(),
                ..Panel::default()
            })
        })
        .collect()
}

/// The oscillating modes' frequencies of a `clunk modes --json` file, as labelled marks: the
/// static, engaged, free, initial and given regimes', each labelled by its regime (a given one
/// by its meshes' contact states) and numbered as `clunk modes` numbers it (rigid-body modes
/// at 0 Hz counted, not marked).
fn mode_marks(path: &Path) -> Result<Vec<(f64, String)>, Error> {
    let bad = |why: String| Error::Content {
        flag: Some("--modes"),
        path: path.to_path_buf(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| bad(format!("expected clunk modes --json output: {e}")))?;
    let regimes = json["regimes"]
        .as_array()
        .ok_or_else(|| bad("expected a \"regimes\" array (clunk modes --json)".into()))?;
    if regimes.is_empty() {
        return Err(bad("expected at least one regime".into()));
    }
    let mut marks = Vec::new();
    // The mixed combinations are left out: their modes lie between the engaged and free
    // regimes' and would crowd the figure.
    for regime in regimes.iter().filter(|r| r["kind"] != "combination") {
        let label = match regime["kind"].as_str().unwrap_or("?") {
            "given" => regime["contacts"]
                .as_object()
                .into_iter()
                .flatten()
                .map(|(mesh, c)| format!("{mesh}={c}"))
                .collect::<Vec<_>>()
                .join(","),
            kind => kind.to_owned(),
        };
        let modes = regime["modes"].as_array().into_iter().flatten();
        for (i, f) in modes.filter_map(|m| m["frequency_hz"].as_f64()).enumerate() {
            if f > 0.0 {
                marks.push((f, format!("{label} {}: {f:.4} Hz", i + 1)));
            }
        }
    }
    Ok(marks)
}
