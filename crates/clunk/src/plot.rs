//! `clunk plot`: figures from the CSV files clunk writes: time histories with the contact state
//! as bands, phase portraits, contact histories, sweeps.

use std::path::Path;

use plot::{Band, Curve, PALETTE, Panel, thin};

use clunk::analysis::Metric;
use drivetrain::columns;

use crate::{Failure, PlotArgs, PlotKind};

/// A CSV file's columns by name, as numbers (`NaN` where a cell is empty or text).
struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Self, Failure> {
        let bad = |why: String| Failure::Input(format!("{}: {why}", path.display()));
        let mut r =
            csv::Reader::from_path(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
        let names: Vec<String> = r
            .headers()
            .map_err(|e| bad(e.to_string()))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (line, record) in r.records().enumerate() {
            let record = record.map_err(|e| bad(format!("row {}: {e}", line + 1)))?;
            for (c, cell) in columns.iter_mut().zip(record.iter()) {
                c.push(cell.parse().unwrap_or(f64::NAN));
            }
        }
        if columns.first().is_none_or(Vec::is_empty) {
            return Err(bad("expected a header and at least one row".into()));
        }
        Ok(Self { names, columns })
    }

    fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i][..])
    }

    fn require(&self, name: &str, path: &Path) -> Result<&[f64], Failure> {
        self.get(name).ok_or_else(|| {
            Failure::Input(format!(
                "{}: expected a column {name:?}, found {:?}",
                path.display(),
                self.names
            ))
        })
    }

    /// The columns of a quantity (`<owner>.u`, `<owner>.delta`, ...), in file order.
    fn ending(&self, quantity: &columns::Quantity) -> Vec<&str> {
        self.names
            .iter()
            .filter(|n| columns::owner(n, quantity).is_some())
            .map(String::as_str)
            .collect()
    }
}

/// The axis description of a column, with its unit.
fn describe(column: &str) -> String {
    let unit = columns::unit(column).unwrap_or_else(|| match column {
        "first_contact_time" => "s",
        _ => Metric::ALL
            .iter()
            .find(|m| m.name() == column)
            .map_or("-", |m| m.unit()),
    });
    format!("{column} ({unit})")
}

/// The axis description of a model number by its path (`loads[0].signal.values[1]`), with the
/// unit of the field it ends in (docs/model-format.md).
fn describe_param(path: &str) -> String {
    let field = path
        .rsplit('.')
        .next()
        .unwrap_or(path)
        .split('[')
        .next()
        .unwrap_or_default();
    let unit = match field {
        "inertia" => "kg m^2 or kg",
        "stiffness" => "N m/rad, N/m (mesh: N/m)",
        "damping" => "N m s/rad, N s/m",
        "cubic" => "N m/rad^3 or N/m^3",
        "backlash" | "driver_radius" | "driven_radius" => "m",
        "value" | "values" | "amplitude" | "offset" => "N m or N",
        "omega" => "rad/s",
        "phase" => "rad",
        "times" | "t_end" | "dt" => "s",
        "u" => "rad or m",
        "v" => "rad/s or m/s",
        _ => "-",
    };
    format!("{path} ({unit})")
}

/// The stretches of `t` where `contact` is +1 and -1, as bands (drive flank blue, back red).
fn contact_bands(t: &[f64], contact: &[f64]) -> Vec<Band> {
    let mut bands = Vec::new();
    let mut start: Option<(f64, f64)> = None;
    for (k, (&tk, &c)) in t.iter().zip(contact).enumerate() {
        let open = start.map(|s| s.1);
        if open != Some(c) {
            if let Some((t0, state)) = start.take()
                && state != 0.0
            {
                bands.push(band(t0, tk, state));
            }
            start = Some((tk, c));
        }
        if k + 1 == t.len()
            && let Some((t0, state)) = start
            && state != 0.0
        {
            bands.push(band(t0, tk, state));
        }
    }
    bands
}

fn band(x0: f64, x1: f64, state: f64) -> Band {
    Band {
        x0,
        x1,
        color: if state > 0.0 { PALETTE[0] } else { PALETTE[1] },
    }
}

fn curve(label: &str, i: usize, x: &[f64], y: &[f64]) -> Curve {
    let points: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect();
    Curve {
        label: label.to_owned(),
        color: PALETTE[i % PALETTE.len()],
        dashed: false,
        points: thin(&points, 2000),
    }
}

pub fn run(args: &PlotArgs) -> Result<(), Failure> {
    let path = &args.result;
    let table = Table::read(path)?;
    let kind = args.kind.unwrap_or(if table.get("run").is_some() {
        PlotKind::Sweep
    } else {
        PlotKind::History
    });
    let chosen = |defaults: Vec<&str>| -> Vec<String> {
        if args.columns.is_empty() {
            defaults.into_iter().map(str::to_owned).collect()
        } else {
            args.columns.clone()
        }
    };
    let panels: Vec<Panel> = match kind {
        PlotKind::History => {
            let t = table.require("t", path)?;
            // The first mesh's contact state shades every panel.
            let bands = table
                .ending(&columns::CONTACT)
                .first()
                .map(|c| contact_bands(t, table.get(c).unwrap_or_default()))
                .unwrap_or_default();
            let mut defaults = table.ending(&columns::DISPLACEMENT);
            defaults.extend(table.ending(&columns::DELTA));
            defaults.extend(table.ending(&columns::FORCE));
            if defaults.is_empty() {
                defaults = table.names.iter().skip(1).map(String::as_str).collect();
            }
            chosen(defaults)
                .iter()
                .map(|c| {
                    Ok(Panel {
                        title: if bands.is_empty() {
                            c.clone()
                        } else {
                            format!("{c} (shaded: drive flank blue, back flank red)")
                        },
                        x_desc: "t (s)".into(),
                        y_desc: describe(c),
                        curves: vec![curve(c, 0, t, table.require(c, path)?)],
                        bands: bands.clone(),
                        ..Panel::default()
                    })
                })
                .collect::<Result<_, Failure>>()?
        }
        PlotKind::Phase => {
            let dofs: Vec<String> = table
                .ending(&columns::DISPLACEMENT)
                .iter()
                .filter_map(|c| columns::owner(c, &columns::DISPLACEMENT).map(str::to_owned))
                .collect();
            let dofs = if args.columns.is_empty() {
                dofs
            } else {
                args.columns.clone()
            };
            dofs.iter()
                .enumerate()
                .map(|(i, d)| {
                    let (u, v) = (format!("{d}.u"), format!("{d}.v"));
                    Ok(Panel {
                        title: format!("{d}: phase portrait"),
                        x_desc: describe(&u),
                        y_desc: describe(&v),
                        curves: vec![curve(
                            d,
                            i,
                            table.require(&u, path)?,
                            table.require(&v, path)?,
                        )],
                        ..Panel::default()
                    })
                })
                .collect::<Result<_, Failure>>()?
        }
        PlotKind::Contact => {
            let t = table.require("t", path)?;
            chosen(table.ending(&columns::CONTACT))
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    Ok(Panel {
                        title: format!("{c}: contact state"),
                        x_desc: "t (s)".into(),
                        y_desc: describe(c),
                        curves: vec![curve(c, i, t, table.require(c, path)?)],
                        ..Panel::default()
                    })
                })
                .collect::<Result<_, Failure>>()?
        }
        PlotKind::Sweep => {
            let status = table
                .names
                .iter()
                .position(|n| n == "status")
                .ok_or_else(|| {
                    Failure::Input(format!(
                        "{}: expected a sweep file (clunk sweep), with a status column",
                        path.display()
                    ))
                })?;
            let x_name = table.names.get(2).filter(|_| status > 2).ok_or_else(|| {
                Failure::Input(format!(
                    "{}: expected a parameter column after run,runs",
                    path.display()
                ))
            })?;
            let x = &table.columns[2];
            let marks: Vec<(f64, String)> = args
                .mark
                .iter()
                .map(|&m| (m, format!("threshold {m}")))
                .collect();
            chosen(vec!["impacts", "max_impact_velocity"])
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    Ok(Panel {
                        title: format!("{c} against {x_name}"),
                        x_desc: describe_param(x_name),
                        y_desc: describe(c),
                        curves: vec![curve(c, i, x, table.require(c, path)?)],
                        marks: marks.clone(),
                        markers: true,
                        ..Panel::default()
                    })
                })
                .collect::<Result<_, Failure>>()?
        }
    };
    let out = &args.out;
    let height = 260 * panels.len().max(1) as u32;
    match out.extension().and_then(|e| e.to_str()) {
        Some("svg") => plot::write_svg(out, 900, height, &panels),
        Some("png") => plot::write_png(out, 900, height, &panels),
        _ => {
            return Err(Failure::Input(format!(
                "--out {}: expected a file name ending in .svg or .png",
                out.display()
            )));
        }
    }
    .map_err(Failure::Run)?;
    eprintln!(
        "{}: {} panel{} written to {}",
        path.display(),
        panels.len(),
        if panels.len() == 1 { "" } else { "s" },
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_bands_cover_the_engaged_stretches() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let c = [0.0, 1.0, 1.0, 0.0, -1.0, -1.0];
        let b = contact_bands(&t, &c);
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].x0, b[0].x1), (1.0, 3.0));
        assert_eq!((b[1].x0, b[1].x1), (4.0, 5.0));
    }
}
