//! `clunk plot`: figures from the CSV files clunk writes: time histories with the contact state
//! as bands, phase portraits, contact histories, sweeps.

mod campbell;
mod frequency;
mod orbits;
mod runup;
mod table;

use std::path::Path;

use plot::{Band, Curve, PALETTE, Panel, thin};

use analysis::Failure;
use drivetrain::columns;
use table::Table;

use crate::{Error, PlotArgs, PlotKind};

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
        dots: false,
        points: thin(&points, 2000),
    }
}

/// A piecewise-constant series drawn as steps: each value holds until the next point's time,
/// where it jumps (a contact state changes at its located event row).
fn step_curve(label: &str, i: usize, x: &[f64], y: &[f64]) -> Curve {
    let mut xs = Vec::with_capacity(2 * x.len());
    let mut ys = Vec::with_capacity(2 * y.len());
    for (k, (&xk, &yk)) in x.iter().zip(y).enumerate() {
        if k > 0 && y[k - 1] != yk {
            xs.push(xk);
            ys.push(y[k - 1]);
        }
        xs.push(xk);
        ys.push(yk);
    }
    curve(label, i, &xs, &ys)
}

/// The rows of a sweep grouped by the values of the parameters in columns `others`, in run
/// order: one curve each.
fn groups(table: &Table, others: std::ops::Range<usize>) -> Vec<(Vec<u64>, Vec<usize>)> {
    let key = |k: usize| -> Vec<u64> {
        others
            .clone()
            .map(|j| table.columns[j][k].to_bits())
            .collect()
    };
    let mut groups: Vec<(Vec<u64>, Vec<usize>)> = Vec::new();
    for k in 0..table.columns[2].len() {
        let kk = key(k);
        match groups.iter_mut().find(|(g, _)| *g == kk) {
            Some((_, rows)) => rows.push(k),
            None => groups.push((kk, vec![k])),
        }
    }
    groups
}

/// A sweep of samples (`sweep --samples`) as scatter: each metric against each parameter, one
/// panel per pair, the failed runs left out.
fn scatter_panels(table: &Table, path: &Path, metrics: &[String]) -> Result<Vec<Panel>, Error> {
    let status = table
        .names
        .iter()
        .position(|n| n == "status")
        .filter(|&s| s > 2)
        .ok_or_else(|| Error::Content {
            flag: None,
            path: path.to_path_buf(),
            why: "expected a sweep file (clunk sweep), with parameters and a status column".into(),
        })?;
    let mut panels = Vec::new();
    for metric in metrics {
        let y = table.require(metric, path)?;
        for p in 2..status {
            let (name, x) = (&table.names[p], &table.columns[p]);
            let points: Vec<(f64, f64)> = x
                .iter()
                .zip(y)
                .map(|(&x, &y)| (x, y))
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            let (xs, ys): (Vec<f64>, Vec<f64>) = points.into_iter().unzip();
            panels.push(Panel {
                title: format!("{metric} against {name}, {} runs", xs.len()),
                x_desc: table.describe_param(name),
                y_desc: table.describe(metric),
                curves: vec![curve(metric, p - 2, &xs, &ys)],
                scatter: true,
                ..Panel::default()
            });
        }
    }
    Ok(panels)
}

/// The panels of a sweep: each metric against the first parameter, one curve per value of the
/// other parameters (a 2-D grid: one curve per value of the second, with a legend), in run
/// order within each curve; `marks` as vertical lines (a threshold).
fn sweep_panels(
    table: &Table,
    path: &Path,
    metrics: &[String],
    marks: &[f64],
) -> Result<Vec<Panel>, Error> {
    let status = table
        .names
        .iter()
        .position(|n| n == "status")
        .ok_or_else(|| Error::Content {
            flag: None,
            path: path.to_path_buf(),
            why: "expected a sweep file (clunk sweep), with a status column".into(),
        })?;
    let x_name = table
        .names
        .get(2)
        .filter(|_| status > 2)
        .ok_or_else(|| Error::Content {
            flag: None,
            path: path.to_path_buf(),
            why: "expected a parameter column after run,runs".into(),
        })?;
    let x = &table.columns[2];
    let others = 3..status;
    let groups = groups(table, others.clone());
    let label = |rows: &[usize], metric: &str| -> String {
        let parts: Vec<String> = others
            .clone()
            .map(|j| format!("{} = {}", table.names[j], table.columns[j][rows[0]]))
            .collect();
        if parts.is_empty() {
            metric.to_owned()
        } else {
            parts.join(", ")
        }
    };
    let marks: Vec<(f64, String)> = marks
        .iter()
        .map(|&m| (m, format!("threshold {m}")))
        .collect();
    metrics
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let y = table.require(c, path)?;
            let curves = groups
                .iter()
                .enumerate()
                .map(|(g, (_, rows))| {
                    let xs: Vec<f64> = rows.iter().map(|&k| x[k]).collect();
                    let ys: Vec<f64> = rows.iter().map(|&k| y[k]).collect();
                    let mut k = curve(
                        &label(rows, c),
                        if groups.len() == 1 { i } else { g },
                        &xs,
                        &ys,
                    );
                    k.dashed = g >= PALETTE.len();
                    k
                })
                .collect();
            Ok(Panel {
                title: format!("{c} against {x_name}"),
                x_desc: table.describe_param(x_name),
                y_desc: table.describe(c),
                curves,
                marks: marks.clone(),
                markers: true,
                ..Panel::default()
            })
        })
        .collect()
}

/// The panels of a time history: each column against time, shaded with the contact state of
/// its own mesh (`<mesh>.delta`, `<mesh>.force`, ...), or, for a DOF's columns, of `mesh`
/// (default: the first mesh). By default the DOFs' angles and the deltas and forces of every
/// mesh, or of `mesh` alone when it is named.
fn history_panels(
    table: &Table,
    path: &Path,
    mesh: Option<&str>,
    columns_asked: &[String],
) -> Result<Vec<Panel>, Error> {
    let t = table.require("t", path)?;
    let meshes: Vec<&str> = table
        .ending(&columns::CONTACT)
        .iter()
        .filter_map(|c| columns::owner(c, &columns::CONTACT))
        .collect();
    if let Some(m) = mesh
        && !meshes.contains(&m)
    {
        return Err(analysis::Failure::Flag {
            flag: "--mesh".into(),
            value: m.to_owned(),
            expected: format!("one of the meshes in {}, {meshes:?}", path.display()),
        }
        .into());
    }
    let shading = mesh.or(meshes.first().copied());
    let bands_of =
        |m: &str| contact_bands(t, table.get(&format!("{m}.contact")).unwrap_or_default());
    let mut defaults = table.ending(&columns::DISPLACEMENT);
    for quantity in [&columns::DELTA, &columns::FORCE] {
        defaults.extend(
            table
                .ending(quantity)
                .into_iter()
                .filter(|c| mesh.is_none_or(|m| columns::owner(c, quantity) == Some(m))),
        );
    }
    if defaults.is_empty() {
        defaults = table.names.iter().skip(1).map(String::as_str).collect();
    }
    let chosen: Vec<String> = if columns_asked.is_empty() {
        defaults.into_iter().map(str::to_owned).collect()
    } else {
        columns_asked.to_vec()
    };
    chosen
        .iter()
        .map(|c| {
            // The mesh a column belongs to, if any: the longest mesh name it starts with.
            let own = meshes
                .iter()
                .filter(|m| {
                    c.strip_prefix(**m)
                        .is_some_and(|rest| rest.starts_with('.'))
                })
                .max_by_key(|m| m.len())
                .copied();
            let shade = own.or(shading);
            let bands = shade.map(bands_of).unwrap_or_default();
            Ok(Panel {
                title: match shade {
                    Some(m) if !bands.is_empty() => {
                        format!("{c} (shaded: {m} on its drive flank blue, back flank red)")
                    }
                    _ => c.clone(),
                },
                x_desc: "t (s)".into(),
                y_desc: table.describe(c),
                curves: vec![curve(c, 0, t, table.require(c, path)?)],
                bands,
                ..Panel::default()
            })
        })
        .collect()
}

/// The phase portraits of the DOFs named (default: every DOF), one panel each.
fn phase_panels(table: &Table, path: &Path, asked: &[String]) -> Result<Vec<Panel>, Error> {
    let dofs: Vec<String> = if asked.is_empty() {
        table
            .ending(&columns::DISPLACEMENT)
            .iter()
            .filter_map(|c| columns::owner(c, &columns::DISPLACEMENT).map(str::to_owned))
            .collect()
    } else {
        asked.to_vec()
    };
    dofs.iter()
        .enumerate()
        .map(|(i, d)| {
            let (u, v) = (format!("{d}.u"), format!("{d}.v"));
            Ok(Panel {
                title: format!("{d}: phase portrait"),
                x_desc: table.describe(&u),
                y_desc: table.describe(&v),
                curves: vec![curve(
                    d,
                    i,
                    table.require(&u, path)?,
                    table.require(&v, path)?,
                )],
                ..Panel::default()
            })
        })
        .collect()
}

/// The contact histories of the columns named, one panel each.
fn contact_panels(table: &Table, path: &Path, chosen: &[String]) -> Result<Vec<Panel>, Error> {
    let t = table.require("t", path)?;
    chosen
        .iter()
        .enumerate()
        .map(|(i, c)| {
            Ok(Panel {
                title: format!("{c}: contact state"),
                x_desc: "t (s)".into(),
                y_desc: table.describe(c),
                curves: vec![step_curve(c, i, t, table.require(c, path)?)],
                ..Panel::default()
            })
        })
        .collect()
}

/// `--window T0:T1`: the time range, `T0 < T1`, for the kinds drawn over time.
fn window(text: &str, timed: bool) -> Result<(f64, f64), Error> {
    let bad = |expected: &str| Error::from(Failure::flag("--window", text, expected));
    if !timed {
        return Err(bad("--kind history, phase, contact or spectrum"));
    }
    let range = "T0:T1 with T0 < T1 (s), for example 1.0:1.5";
    let (a, b) = text.split_once(':').ok_or_else(|| bad(range))?;
    match (a.trim().parse::<f64>(), b.trim().parse::<f64>()) {
        (Ok(t0), Ok(t1)) if t0.is_finite() && t1.is_finite() && t0 < t1 => Ok((t0, t1)),
        _ => Err(bad(range)),
    }
}

/// A panel's amplitudes in dB re 1 unit of the quantity, `20 log10(|y| / 1 unit)`, said on
/// its axis; a zero amplitude is left out.
fn decibels(mut p: Panel) -> Panel {
    for c in &mut p.curves {
        c.points = c
            .points
            .iter()
            .filter(|(_, y)| *y != 0.0 && y.is_finite())
            .map(|&(x, y)| (x, 20.0 * y.abs().log10()))
            .collect();
    }
    let (name, unit) = match p.y_desc.rsplit_once(" (") {
        Some((name, unit)) => (name.to_owned(), unit.trim_end_matches(')').to_owned()),
        None => (p.y_desc.clone(), "-".to_owned()),
    };
    p.y_desc = format!("{name} (dB re 1 {unit})");
    p
}

/// The result file, in its model's units (`--model`) and time window (`--window`), and the
/// kind of figure asked or recognised from its columns.
fn read(args: &PlotArgs) -> Result<(Table, PlotKind), Error> {
    let path = &args.result;
    let mut table = Table::read(path)?;
    if let Some(model) = &args.model {
        table.units_of(model, path)?;
    }
    let kind = args.kind.unwrap_or(if table.get("run").is_some() {
        PlotKind::Sweep
    } else if frequency::is_frf(&table.names) {
        PlotKind::Frf
    } else if orbits::is_orbits(&table.names) {
        PlotKind::Orbits
    } else if runup::is_runup(&table.names) {
        PlotKind::OrderCut
    } else {
        PlotKind::History
    });
    let timed = matches!(
        kind,
        PlotKind::History | PlotKind::Phase | PlotKind::Contact | PlotKind::Spectrum
    );
    if let Some(text) = &args.window {
        let (t0, t1) = window(text, timed)?;
        table.window(t0, t1, path, text)?;
    }
    Ok((table, kind))
}

/// `clunk plot`: the figure of a result file, of the kind asked or recognised from its columns.
pub fn run(args: &PlotArgs) -> Result<(), Error> {
    let path = &args.result;
    match args.kind {
        // A modal report or a run-up's JSON, not a table.
        Some(PlotKind::Campbell) => return write(args, campbell::panels(path)?),
        Some(PlotKind::Waterfall) => {
            return write(args, runup::waterfall_panels(path, &args.columns)?);
        }
        Some(PlotKind::Multipliers) => return write(args, orbits::multipliers_panels(path)?),
        _ => {}
    }
    let (table, kind) = read(args)?;
    if args.with.is_some()
        && !matches!(
            kind,
            PlotKind::OrderCut | PlotKind::Rattle | PlotKind::Orbits
        )
    {
        return Err(Failure::flag("--with", "given", "--kind order-cut, rattle or orbits").into());
    }
    if args.db && !matches!(kind, PlotKind::Spectrum | PlotKind::Frf) {
        return Err(Failure::flag("--db", "given", "--kind spectrum or frf").into());
    }
    let chosen = |defaults: Vec<&str>| -> Vec<String> {
        if args.columns.is_empty() {
            defaults.into_iter().map(str::to_owned).collect()
        } else {
            args.columns.clone()
        }
    };
    let panels: Vec<Panel> = match kind {
        PlotKind::History => history_panels(&table, path, args.mesh.as_deref(), &args.columns)?,
        PlotKind::Frf => frequency::frf_panels(path, &args.columns)?,
        PlotKind::Bifurcation => frequency::bifurcation_panels(path, &args.columns)?,
        PlotKind::RegimeMap => frequency::regime_map_panels(path)?,
        PlotKind::Spectrum => {
            frequency::spectrum_panels(&table, path, &args.columns, args.modes.as_deref())?
        }
        PlotKind::Phase => phase_panels(&table, path, &args.columns)?,
        PlotKind::Contact => {
            contact_panels(&table, path, &chosen(table.ending(&columns::CONTACT)))?
        }
        PlotKind::Scatter => scatter_panels(
            &table,
            path,
            &chosen(vec!["impacts", "max_impact_velocity"]),
        )?,
        PlotKind::Sweep => sweep_panels(
            &table,
            path,
            &chosen(vec!["impacts", "max_impact_velocity"]),
            &args.mark,
        )?,
        PlotKind::OrderCut | PlotKind::Rattle => {
            let draw = |table: &Table, path: &Path| match kind {
                PlotKind::OrderCut => runup::order_cut_panels(table, path, &args.columns),
                _ => runup::rattle_panels(table, path),
            };
            let mut panels = draw(&table, path)?;
            if let Some(other) = &args.with {
                runup::overlay(&mut panels, path, draw(&Table::read(other)?, other)?, other);
            }
            panels
        }
        PlotKind::Orbits => orbits::panels(path, &args.columns, args.with.as_deref())?,
        PlotKind::Campbell | PlotKind::Waterfall | PlotKind::Multipliers => {
            unreachable!("drawn from their JSON above")
        }
    };
    write(args, panels)
}

/// Writes `panels` to `--out`, in decibels or on logarithmic axes where asked.
fn write(args: &PlotArgs, panels: Vec<Panel>) -> Result<(), Error> {
    let path = &args.result;
    let panels: Vec<Panel> = panels
        .into_iter()
        .map(|mut p| {
            if args.db {
                p = decibels(p);
            }
            p.log_x |= args.log_x;
            p.log_y |= args.log_y;
            p
        })
        .collect();
    let out = &args.out;
    let height = 260 * panels.len().max(1) as u32;
    match out.extension().and_then(|e| e.to_str()) {
        Some("svg") => plot::write_svg(out, 900, height, &panels),
        Some("png") => plot::write_png(out, 900, height, &panels),
        _ => {
            return Err(Error::Output {
                flag: "--out",
                path: out.clone(),
                expected: "a file name ending in .svg or .png".into(),
            });
        }
    }?;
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

    /// A 2 x 3 grid (the first parameter slowest) draws one curve per value of the second
    /// parameter, each through the three runs that share it, labelled with that value.
    #[test]
    fn a_two_parameter_sweep_draws_one_curve_per_value_of_the_second() {
        let names = ["run", "runs", "torque", "backlash", "status", "impacts"];
        let table = Table::new(
            names.iter().map(|n| (*n).to_owned()).collect(),
            vec![
                (0..6).map(f64::from).collect(),
                vec![6.0; 6],
                vec![-0.4, -0.4, -0.2, -0.2, 0.0, 0.0],
                vec![1e-3, 2e-3, 1e-3, 2e-3, 1e-3, 2e-3],
                vec![f64::NAN; 6],
                vec![5.0, 3.0, 4.0, 2.0, 1.0, 0.0],
            ],
        );
        let panels =
            sweep_panels(&table, Path::new("s.csv"), &["impacts".to_owned()], &[]).unwrap();
        assert_eq!(panels.len(), 1);
        let curves = &panels[0].curves;
        assert_eq!(curves.len(), 2);
        assert_eq!(curves[0].label, "backlash = 0.001");
        assert_eq!(curves[0].points, [(-0.4, 5.0), (-0.2, 4.0), (0.0, 1.0)]);
        assert_eq!(curves[1].label, "backlash = 0.002");
        assert_eq!(curves[1].points, [(-0.4, 3.0), (-0.2, 2.0), (0.0, 0.0)]);
        assert_ne!(curves[0].color, curves[1].color);
    }

    /// Two meshes whose contacts differ in time: mesh2's panels carry mesh2's bands, the DOF
    /// panels the first mesh's, or mesh2's with `--mesh mesh2`, which also keeps only its panels.
    #[test]
    fn each_mesh_shades_its_own_panels() {
        let names = [
            "t",
            "gear.u",
            "mesh.delta",
            "mesh.contact",
            "mesh2.delta",
            "mesh2.contact",
        ];
        let table = Table::new(
            names.iter().map(|n| (*n).to_owned()).collect(),
            vec![
                vec![0.0, 1.0, 2.0, 3.0],
                vec![0.0; 4],
                vec![0.0; 4],
                vec![1.0, 1.0, 0.0, 0.0],
                vec![0.0; 4],
                vec![0.0, 0.0, -1.0, -1.0],
            ],
        );
        let path = Path::new("h.csv");
        let spans = |p: &Panel| p.bands.iter().map(|b| (b.x0, b.x1)).collect::<Vec<_>>();
        let panels = history_panels(&table, path, None, &[]).unwrap();
        let titles: Vec<&str> = panels.iter().map(|p| p.title.as_str()).collect();
        assert_eq!(panels.len(), 3, "{titles:?}");
        assert_eq!(spans(&panels[0]), [(0.0, 2.0)], "gear.u: the first mesh");
        assert_eq!(spans(&panels[1]), [(0.0, 2.0)], "mesh.delta: its own");
        assert_eq!(spans(&panels[2]), [(2.0, 3.0)], "mesh2.delta: its own");
        assert!(panels[2].title.contains("mesh2 on its drive flank"));
        let panels = history_panels(&table, path, Some("mesh2"), &[]).unwrap();
        assert_eq!(panels.len(), 2);
        assert_eq!(
            spans(&panels[0]),
            [(2.0, 3.0)],
            "gear.u: the mesh asked for"
        );
        assert!(history_panels(&table, path, Some("nope"), &[]).is_err());
    }

    #[test]
    fn contact_states_are_drawn_as_steps() {
        let c = step_curve("c", 0, &[0.0, 1.0, 2.0], &[0.0, 1.0, 1.0]);
        let points: Vec<(f64, f64)> = c.points.clone();
        assert_eq!(points, [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0)]);
    }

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
