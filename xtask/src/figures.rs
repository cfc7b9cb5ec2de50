//! The study's figures, after the seed's: SDOF histories (Figs. 4-5), variable stiffness
//! (Fig. 7), SDOF phase portraits (Figs. 8-9), the impact pair's histories (Figs. 13-14) and
//! phase portraits (Fig. 15), and the error against the step.

use std::path::Path;

use drivetrain::{Model, Scheme, Simulation};
use integrator::History;
use plotters::prelude::*;

use crate::error::{Error, io};
use crate::study::{self, CaseResult};
use plot::{Curve, PALETTE, loglog, panel, thin};

/// A quantity read off a mesh.
type MeshQuantity = dyn Fn(drivetrain::MeshReading) -> f64;

/// Buckets per curve: enough for a smooth line, few enough for a small file.
const BUCKETS: usize = 1500;

/// Newmark in the SDOF figures: the seed's scheme at the coarsest step, where it visibly departs.
const SDOF_DT: f64 = 0.1;
/// Reference sampling of the SDOF figures.
const SDOF_REF_DT: f64 = 0.01;
/// Newmark in the impact-pair figures.
const IP_DT: f64 = 1e-3;
/// Reference sampling of the impact-pair figures.
const IP_REF_DT: f64 = 1e-4;

fn curve(
    label: String,
    color: RGBColor,
    dashed: bool,
    x: impl Iterator<Item = f64>,
    y: impl Iterator<Item = f64>,
) -> Curve {
    let points: Vec<(f64, f64)> = x.zip(y).collect();
    Curve {
        label,
        color,
        dashed,
        dots: false,
        points: if dashed || points.len() > 2 * BUCKETS {
            thin(&points, BUCKETS)
        } else {
            points
        },
    }
}

/// A DOF's displacement or velocity over a history.
fn series(h: &History, dof: usize, velocity: bool) -> Vec<f64> {
    let n = h.dim();
    let x = if velocity { &h.v } else { &h.u };
    x.iter().skip(dof).step_by(n).copied().collect()
}

fn accel(h: &History, dof: usize) -> Vec<f64> {
    h.a.iter().skip(dof).step_by(h.dim()).copied().collect()
}

fn load(root: &Path, name: &str) -> Result<Model, Error> {
    Ok(Model::from_path(
        &root.join("fixtures").join(format!("{name}.json")),
    )?)
}

fn svg_area(path: &Path, size: (u32, u32)) -> DrawingArea<SVGBackend<'_>, plotters::coord::Shift> {
    plot::register_font();
    let area = SVGBackend::new(path, size).into_drawing_area();
    let _ = area.fill(&WHITE);
    area
}

fn present<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    path: &Path,
) -> Result<(), Error> {
    area.present()
        .map_err(|e| Error::Plot(plot::Error::file(path, e)))
}

/// The three cubic coefficients of the SDOF figures: file tag and value (N/m^3).
const ALPHAS: [(&str, &str); 3] = [("neg", "-0.1"), ("lin", "0"), ("pos", "+0.1")];
/// The three forces of the SDOF figures: file tag and description.
const FORCES: [(&str, &str); 3] = [
    ("force1", "80 N"),
    ("force2", "80 sin(2t) N"),
    ("force3", "80 N on [0, 10) s"),
];

/// One SDOF case: its cubic coefficient (N/m^3), the Newmark history and the reference's.
type SdofRun = (f64, History, History);
/// One impact-pair case: its fixture, its assembled system, the Newmark and reference histories.
type IpRun = (&'static str, drivetrain::Drivetrain, History, History);
/// A figure's file name and caption.
type Written = (String, String);

/// Writes every figure into `dir`; returns each file name with its caption.
pub fn write_all(root: &Path, dir: &Path, results: &[CaseResult]) -> Result<Vec<Written>, Error> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut out = Vec::new();
    let sdof = sdof_runs(root)?;
    for (f, runs) in sdof.iter().enumerate() {
        out.push(sdof_history(dir, FORCES[f], runs)?);
    }
    out.push(sdof_stiffness(dir, &sdof)?);
    out.push(sdof_phase(dir, &sdof)?);
    let ip = ip_runs(root)?;
    for run in &ip {
        out.push(ip_history(dir, run)?);
    }
    out.push(ip_phase(dir, &ip)?);
    out.push(convergence(dir, results)?);
    Ok(out)
}

/// Figs. 4-9: every SDOF fixture, by force then cubic coefficient, at the figures' steps.
fn sdof_runs(root: &Path) -> Result<Vec<Vec<SdofRun>>, Error> {
    let mut runs = Vec::new();
    for (force, _) in FORCES {
        let mut per_alpha = Vec::new();
        for (tag, _) in ALPHAS {
            let model = load(root, &format!("sdof_{force}_{tag}"))?;
            let nm = study::newmark(&model, Scheme::LinearAcceleration, true, SDOF_DT)?.history;
            let rf = study::reference(&model, SDOF_REF_DT)?.history;
            per_alpha.push((model.springs[0].cubic, nm, rf));
        }
        runs.push(per_alpha);
    }
    Ok(runs)
}

/// Figs. 4-5: u(t) of the three cubic coefficients under one force.
fn sdof_history(
    dir: &Path,
    (force, desc): (&str, &str),
    runs: &[SdofRun],
) -> Result<Written, Error> {
    let file = format!("sdof_{force}.svg");
    let path = dir.join(&file);
    let area = svg_area(&path, (900, 420));
    let mut curves = Vec::new();
    for (i, ((_, alpha), (_, nm, rf))) in ALPHAS.iter().zip(runs).enumerate() {
        curves.push(curve(
            format!("alpha = {alpha}: reference"),
            PALETTE[i],
            false,
            rf.t.iter().copied(),
            series(rf, 0, false).into_iter(),
        ));
        curves.push(curve(
            format!("alpha = {alpha}: Newmark LA, dt = {SDOF_DT} s"),
            PALETTE[i],
            true,
            nm.t.iter().copied(),
            series(nm, 0, false).into_iter(),
        ));
    }
    panel(
        &area,
        &format!("SDOF cubic spring under {desc}: displacement"),
        "t (s)",
        "u (m)",
        &curves,
    )
    .map_err(Error::Plot)?;
    present(&area, &path)?;
    Ok((
        file,
        format!("SDOF displacement under {force} for alpha = -0.1, 0, +0.1 N/m^3 (seed Figs. 4-5)"),
    ))
}

/// Fig. 7: the tangent stiffness k + 3 alpha u^2 of the nonlinear springs under each force.
fn sdof_stiffness(dir: &Path, runs: &[Vec<SdofRun>]) -> Result<Written, Error> {
    let file = "sdof_stiffness.svg".to_string();
    let path = dir.join(&file);
    let area = svg_area(&path, (900, 900));
    for (f, sub) in area.split_evenly((3, 1)).iter().enumerate() {
        let mut curves = Vec::new();
        for (i, (alpha, nm, rf)) in runs[f].iter().enumerate().filter(|(_, r)| r.0 != 0.0) {
            let kt = |h: &History| {
                series(h, 0, false)
                    .into_iter()
                    .map(|u| 20.0 + 3.0 * alpha * u * u)
                    .collect::<Vec<_>>()
            };
            curves.push(curve(
                format!("alpha = {alpha:+}: reference"),
                PALETTE[i],
                false,
                rf.t.iter().copied(),
                kt(rf).into_iter(),
            ));
            curves.push(curve(
                format!("alpha = {alpha:+}: Newmark LA, dt = {SDOF_DT} s"),
                PALETTE[i],
                true,
                nm.t.iter().copied(),
                kt(nm).into_iter(),
            ));
        }
        panel(
            sub,
            &format!("Tangent stiffness k + 3 alpha u^2 under {}", FORCES[f].1),
            "t (s)",
            "k_t (N/m)",
            &curves,
        )
        .map_err(Error::Plot)?;
    }
    present(&area, &path)?;
    Ok((
        file,
        "SDOF tangent stiffness k + 3 alpha u^2 against time (seed Fig. 7)".into(),
    ))
}

/// Figs. 8-9: the SDOF phase portraits under each force.
fn sdof_phase(dir: &Path, runs: &[Vec<SdofRun>]) -> Result<Written, Error> {
    let file = "sdof_phase.svg".to_string();
    let path = dir.join(&file);
    let area = svg_area(&path, (1350, 450));
    for (f, sub) in area.split_evenly((1, 3)).iter().enumerate() {
        let mut curves = Vec::new();
        for (i, ((_, alpha), (_, nm, rf))) in ALPHAS.iter().zip(&runs[f]).enumerate() {
            curves.push(curve(
                format!("alpha = {alpha}: reference"),
                PALETTE[i],
                false,
                series(rf, 0, false).into_iter(),
                series(rf, 0, true).into_iter(),
            ));
            curves.push(curve(
                format!("alpha = {alpha}: Newmark LA"),
                PALETTE[i],
                true,
                series(nm, 0, false).into_iter(),
                series(nm, 0, true).into_iter(),
            ));
        }
        panel(
            sub,
            &format!("Phase portrait under {}", FORCES[f].1),
            "u (m)",
            "v (m/s)",
            &curves,
        )
        .map_err(Error::Plot)?;
    }
    present(&area, &path)?;
    Ok((
        file,
        "SDOF phase portraits of the three cubic coefficients (seed Figs. 8-9)".into(),
    ))
}

/// Figs. 13-15: the impact pair without and with backlash.
fn ip_runs(root: &Path) -> Result<Vec<IpRun>, Error> {
    let mut ip = Vec::new();
    for name in ["ip_b0", "ip_b1mm"] {
        let model = load(root, name)?;
        let system = Simulation::new(model.clone())?.system().clone();
        let nm = study::newmark(&model, Scheme::LinearAcceleration, true, IP_DT)?.history;
        let rf = study::reference(&model, IP_REF_DT)?.history;
        ip.push((name, system, nm, rf));
    }
    Ok(ip)
}

/// A DOF quantity of a history: the DOF's angle, velocity or acceleration.
type Getter<'g> = Box<dyn Fn(&History, usize) -> Vec<f64> + 'g>;

/// Figs. 13-14: one impact pair's angles, velocities, accelerations, mesh deflection and
/// contact state.
fn ip_history(dir: &Path, (name, system, nm, rf): &IpRun) -> Result<Written, Error> {
    let file = format!("{name}_history.svg");
    let path = dir.join(&file);
    let area = svg_area(&path, (900, 1300));
    let subs = area.split_evenly((5, 1));
    let dofs = system.dof_names();
    let rows: [(&str, &str, Getter); 3] = [
        (
            "angle",
            "u (rad)",
            Box::new(|h: &History, i| series(h, i, false)),
        ),
        (
            "angular velocity",
            "v (rad/s)",
            Box::new(|h: &History, i| series(h, i, true)),
        ),
        (
            "angular acceleration",
            "a (rad/s^2)",
            Box::new(|h: &History, i| accel(h, i)),
        ),
    ];
    for (sub, (what, unit, get)) in subs.iter().zip(rows.iter()) {
        let mut curves = Vec::new();
        for (i, dof) in dofs.iter().enumerate() {
            curves.push(curve(
                format!("{dof}: reference"),
                PALETTE[i],
                false,
                rf.t.iter().copied(),
                get(rf, i).into_iter(),
            ));
            curves.push(curve(
                format!("{dof}: Newmark LA+ev, dt = {IP_DT} s"),
                PALETTE[i],
                true,
                nm.t.iter().copied(),
                get(nm, i).into_iter(),
            ));
        }
        panel(sub, &format!("{name}: {what}"), "t (s)", unit, &curves).map_err(Error::Plot)?;
    }
    ip_mesh_rows(&subs[3..], name, system, nm, rf)?;
    present(&area, &path)?;
    let b = if *name == "ip_b0" {
        "no backlash"
    } else {
        "1 mm backlash"
    };
    Ok((
        file,
        format!(
            "Impact pair, {b}: angles, velocities, accelerations, mesh deflection, contact state (seed Figs. 13-14)"
        ),
    ))
}

/// The mesh rows of Figs. 13-14: the deflection and the contact state against time.
fn ip_mesh_rows<DB: DrawingBackend>(
    subs: &[DrawingArea<DB, plotters::coord::Shift>],
    name: &str,
    system: &drivetrain::Drivetrain,
    nm: &History,
    rf: &History,
) -> Result<(), Error> {
    let mesh = |h: &History, f: &MeshQuantity| -> Vec<f64> {
        (0..h.len())
            .map(|k| {
                let s = h.state(k);
                f(system.mesh_by_delta(0, s.t, s.u, s.v))
            })
            .collect()
    };
    let mesh_rows: [(&str, &str, &MeshQuantity); 2] = [
        ("mesh deflection", "delta (m)", &|r| r.delta),
        ("contact state", "contact (-1, 0, +1)", &|r| {
            f64::from(r.contact.as_i8())
        }),
    ];
    for (sub, (what, unit, read)) in subs.iter().zip(mesh_rows) {
        panel(
            sub,
            &format!("{name}: {what}"),
            "t (s)",
            unit,
            &[
                curve(
                    "reference".into(),
                    PALETTE[0],
                    false,
                    rf.t.iter().copied(),
                    mesh(rf, read).into_iter(),
                ),
                curve(
                    format!("Newmark LA+ev, dt = {IP_DT} s"),
                    PALETTE[1],
                    true,
                    nm.t.iter().copied(),
                    mesh(nm, read).into_iter(),
                ),
            ],
        )
        .map_err(Error::Plot)?;
    }
    Ok(())
}

/// Fig. 15: the impact pair's phase portraits, each DOF of each backlash.
fn ip_phase(dir: &Path, ip: &[IpRun]) -> Result<Written, Error> {
    let file = "ip_phase.svg".to_string();
    let path = dir.join(&file);
    let area = svg_area(&path, (1100, 850));
    for (k, sub) in area.split_evenly((2, 2)).iter().enumerate() {
        let (name, system, nm, rf) = &ip[k / 2];
        let i = k % 2;
        let dof = &system.dof_names()[i];
        panel(
            sub,
            &format!("{name}: {dof}"),
            "u (rad)",
            "v (rad/s)",
            &[
                curve(
                    "reference".into(),
                    PALETTE[0],
                    false,
                    series(rf, i, false).into_iter(),
                    series(rf, i, true).into_iter(),
                ),
                curve(
                    format!("Newmark LA+ev, dt = {IP_DT} s"),
                    PALETTE[1],
                    true,
                    series(nm, i, false).into_iter(),
                    series(nm, i, true).into_iter(),
                ),
            ],
        )
        .map_err(Error::Plot)?;
    }
    present(&area, &path)?;
    Ok((
        file,
        "Impact pair phase portraits, backlash 0 and 1 mm (seed Fig. 15)".into(),
    ))
}

/// Colours of the convergence figure's curves, one per case and location.
const CONVERGENCE_PALETTE: [RGBColor; 9] = [
    PALETTE[0],
    PALETTE[1],
    PALETTE[2],
    PALETTE[3],
    RGBColor(200, 140, 0),
    RGBColor(0, 160, 170),
    RGBColor(90, 90, 90),
    RGBColor(170, 0, 120),
    RGBColor(100, 160, 0),
];

/// The largest displacement error against the step, average acceleration, per family.
fn convergence(dir: &Path, results: &[CaseResult]) -> Result<Written, Error> {
    let file = "convergence.svg".to_string();
    let path = dir.join(&file);
    let area = svg_area(&path, (1300, 520));
    let halves = area.split_evenly((1, 2));
    // The SDOF cases are masses on springs (m), the impact pair's gears turn (rad).
    for (sub, (family, title, unit)) in halves
        .iter()
        .zip([("sdof", "SDOF cases", "m"), ("ip", "Impact pair", "rad")])
    {
        let mut curves = Vec::new();
        for c in results.iter().filter(|c| c.name.starts_with(family)) {
            for located in [false, true] {
                let pts: Vec<(f64, f64)> = c
                    .runs
                    .iter()
                    .filter(|r| {
                        r.scheme == Scheme::AverageAcceleration.name() && r.located == located
                    })
                    .filter_map(|r| r.u_error().map(|(e, _)| (r.dt, e)))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                curves.push(Curve {
                    label: if located {
                        format!("{}, events located", c.name)
                    } else {
                        c.name.clone()
                    },
                    color: CONVERGENCE_PALETTE[curves.len() % CONVERGENCE_PALETTE.len()],
                    dots: false,
                    dashed: false,
                    points: pts,
                });
            }
        }
        loglog(
            sub,
            &format!("{title}: largest u error, average acceleration"),
            &format!("max |u - u_ref| ({unit})"),
            &curves,
        )
        .map_err(Error::Plot)?;
    }
    present(&area, &path)?;
    Ok((
        file,
        "Largest displacement error against the step, average acceleration".into(),
    ))
}
