//! `clunk runup`: a driveline across its speed range. At each of a set of constant speeds
//! (`steps`), or along one ramp of the model's drive (`ramp`), the amplitudes of the
//! requested orders of every torque, force, speed and acceleration (computed order
//! tracking as the run goes, [`metrics::OrderTracker`]) and the rattle metrics of every
//! mesh: impacts and impact energy per second, the time in contact, the force's RMS and
//! spread, and each DOF's acceleration RMS, the loose gear's being the rattle index.
//!
//! Orders are per revolution of the reference DOF, whose speed is the rpm axis; the drive's
//! speed follows from it through the kinematic shares of the steady rigid rotation
//! ([`rigid`]). Each constant speed starts from that rotation and is measured once it has
//! settled ([`watch::Settle`]).

use std::f64::consts::{PI, TAU};

use drivetrain::{Drivetrain, Model, Simulation, Speed, Valid};
use rayon::prelude::*;
use serde::Serialize;

use crate::Failure;

mod output;
mod rattle;
mod rigid;
mod watch;

use watch::{Monitored, Plan, RampWatch, SteadyWatch};

/// The rattle metrics of a mesh, in the order of its columns `<mesh>.<metric>`, with the
/// rattle index last.
pub const MESH_METRICS: [&str; 6] = [
    "impacts_per_s",
    "impact_energy_per_s",
    "contact_fraction",
    "force_rms",
    "force_std",
    "rattle_index",
];

/// The spectrum of every signal goes up to this multiple of the highest requested order.
const SPECTRUM_SPAN: f64 = 2.0;

/// The speeds a run-up visits.
#[derive(Clone, Debug, PartialEq)]
pub enum Mode {
    /// One run at each of these speeds of the reference (rpm, > 0).
    Steps(Vec<f64>),
    /// One run along the drive's ramp, its metrics in this many equal bins of the
    /// reference's speed.
    Ramp(usize),
}

/// What a run-up does.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The speeds.
    pub mode: Mode,
    /// The drive whose speed is set (`--drive`; default: the first).
    pub drive: Option<String>,
    /// The DOF whose revolutions the orders count and whose speed is the rpm axis
    /// (`--reference`; default: the drive's).
    pub reference: Option<String>,
    /// The orders cut (> 0).
    pub orders: Vec<f64>,
    /// The state's change from one cycle to the next, relative to its range over the cycle,
    /// below which a constant speed has settled (`--settle-tol`).
    pub settle_tol: f64,
    /// The longest settling (s) before measuring anyway (`--settle-max`).
    pub settle_max: f64,
    /// Cycles measured (`--measure-cycles`).
    pub measure_cycles: u32,
    /// The shortest measured window (s) (`--measure-min`).
    pub measure_min: f64,
}

/// What [`check`] found: the drive, the reference and the kinematics.
#[derive(Clone, Debug)]
struct Setup {
    drive: usize,
    /// Each drive's DOF.
    drive_dofs: Vec<usize>,
    reference: usize,
    /// Each DOF's speed per unit speed of the drive's DOF.
    share: Vec<f64>,
    /// Revolutions of the reference per excitation cycle, and whether the response can be
    /// periodic in it.
    cycle: rigid::Cycle,
    /// Revolutions per common cycle of the requested orders.
    order_revolutions: u32,
}

impl Setup {
    /// The reference's angle per drive angle.
    fn ratio(&self) -> f64 {
        self.share[self.reference].abs()
    }
}

/// `--rpm LO:HI:N`: `N` speeds from `LO` to `HI` (rpm), [`speeds`].
///
/// # Errors
/// [`Failure::Flag`] naming `--rpm`.
pub fn parse_speeds(text: &str) -> Result<Vec<f64>, Failure> {
    let bad = || Failure::flag("--rpm", text, "LO:HI:N with 0 < LO <= HI (rpm) and N >= 1");
    let parts: Vec<&str> = text.split(':').collect();
    let [lo, hi, n] = parts[..] else {
        return Err(bad());
    };
    match (lo.parse(), hi.parse(), n.parse()) {
        (Ok(lo), Ok(hi), Ok(n)) => speeds(lo, hi, n).map_err(|_| bad()),
        _ => Err(bad()),
    }
}

/// `n` speeds from `lo` to `hi` (rpm), `0 < lo <= hi` (`lo = hi` only for `n = 1`), evenly
/// spaced in decimal ([`crate::grid::even`]).
///
/// # Errors
/// [`Failure::Flag`] naming `--rpm`.
pub fn speeds(lo: f64, hi: f64, n: usize) -> Result<Vec<f64>, Failure> {
    let ok =
        lo.is_finite() && hi.is_finite() && lo > 0.0 && (hi > lo && n >= 1 || hi == lo && n == 1);
    if !ok {
        return Err(Failure::flag(
            "--rpm",
            format!("{lo}:{hi}:{n}"),
            "LO:HI:N with 0 < LO <= HI (rpm) and N >= 1",
        ));
    }
    Ok(crate::grid::even(lo, hi, n))
}

/// Checks that `spec` applies to `model` (named `source`) and works out its kinematics.
///
/// # Errors
/// [`Failure::Field`] for a model without drives (naming `drives`), or a drive that cannot
/// turn steadily or is not a ramp for [`Mode::Ramp`]; [`Failure::Flag`] for a flag out of
/// range, naming it.
fn check(model: &Model, system: &Drivetrain, source: &str, spec: &Spec) -> Result<Setup, Failure> {
    if model.drives.is_empty() {
        return Err(Failure::Field {
            model: source.to_owned(),
            field: "drives".into(),
            expected: "a drive for the run-up to set the speed of (a `drives` entry, \
                       docs/model-format.md)"
                .into(),
        });
    }
    let drive = match &spec.drive {
        None => 0,
        Some(name) => model
            .drives
            .iter()
            .position(|d| &d.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = model.drives.iter().map(|d| d.name.as_str()).collect();
                Failure::flag(
                    "--drive",
                    name,
                    format!("one of the drives of {source}: {names:?}"),
                )
            })?,
    };
    flags(spec)?;
    let dof = system.dof_index(&model.drives[drive].dof).unwrap_or(0);
    let reference = match &spec.reference {
        None => dof,
        Some(name) => system
            .dof_index(name)
            .ok_or_else(|| Failure::flag("--reference", name, format!("a DOF of {source}")))?,
    };
    let share = kinematics(model, system, source, drive, reference)?;
    let bad_orders = |e: metrics::orders::OrderError| {
        Failure::flag("--orders", format!("{:?}", spec.orders), e.to_string())
    };
    let cycle = rigid::cycle(model, system, &share, reference, &spec.orders).map_err(bad_orders)?;
    let order_revolutions =
        metrics::orders::common_revolutions(&spec.orders).map_err(bad_orders)?;
    if matches!(spec.mode, Mode::Ramp(_))
        && !matches!(model.drives[drive].speed, Speed::Ramp { .. })
    {
        return Err(Failure::Field {
            model: source.to_owned(),
            field: format!("drives[{drive}].speed"),
            expected: "a ramp (kind \"ramp\") for --mode ramp".into(),
        });
    }
    let drive_dofs = model
        .drives
        .iter()
        .map(|d| system.dof_index(&d.dof).unwrap_or(0))
        .collect();
    Ok(Setup {
        drive,
        drive_dofs,
        reference,
        share,
        cycle,
        order_revolutions,
    })
}

/// Each DOF's kinematic share of drive `drive`'s speed ([`rigid::shares`]), checked: the
/// reference turns, the drive turns it, and every other drive turns forward with it.
///
/// # Errors
/// [`Failure::Field`] naming the drive, [`Failure::Flag`] naming `--reference`.
fn kinematics(
    model: &Model,
    system: &Drivetrain,
    source: &str,
    drive: usize,
    reference: usize,
) -> Result<Vec<f64>, Failure> {
    let dof = system.dof_index(&model.drives[drive].dof).unwrap_or(0);
    let field = |field: String, expected: String| Failure::Field {
        model: source.to_owned(),
        field,
        expected,
    };
    let share = rigid::shares(system, model, dof).map_err(|why| {
        field(
            format!("drives[{drive}].dof"),
            format!("a DOF that can turn: {why}"),
        )
    })?;
    if model.dofs[reference].motion != drivetrain::Motion::Rotation {
        return Err(Failure::flag(
            "--reference",
            &system.dof_names()[reference],
            "a DOF that turns: its speed is the rpm axis",
        ));
    }
    if let Some((j, d)) = model
        .drives
        .iter()
        .enumerate()
        .find(|(_, d)| system.dof_index(&d.dof).is_some_and(|i| share[i] < -1e-9))
    {
        return Err(field(
            format!("drives[{j}].dof"),
            format!(
                "a DOF that turns forward when drive {} does ({} turns backward in the \
                 rigid rotation, and a drive's speed is >= 0)",
                model.drives[drive].name, d.dof
            ),
        ));
    }
    if share[reference].abs() <= 1e-9 {
        return Err(Failure::flag(
            "--reference",
            &system.dof_names()[reference],
            format!(
                "a DOF that drive {} turns through springs, clutches or meshes",
                model.drives[drive].name
            ),
        ));
    }
    Ok(share)
}

fn flags(spec: &Spec) -> Result<(), Failure> {
    if spec.orders.is_empty() || spec.orders.iter().any(|k| !(k.is_finite() && *k > 0.0)) {
        return Err(Failure::flag(
            "--orders",
            format!("{:?}", spec.orders),
            "orders > 0, as 2,4,0.5",
        ));
    }
    if !(spec.settle_tol.is_finite() && spec.settle_tol > 0.0 && spec.settle_tol < 1.0) {
        return Err(Failure::flag(
            "--settle-tol",
            spec.settle_tol,
            "a relative tolerance in (0, 1)",
        ));
    }
    if !(spec.settle_max.is_finite() && spec.settle_max >= 0.0) {
        return Err(Failure::flag(
            "--settle-max",
            spec.settle_max,
            "a time >= 0 (s)",
        ));
    }
    if spec.measure_cycles == 0 {
        return Err(Failure::flag("--measure-cycles", 0, "at least 1 cycle"));
    }
    if !(spec.measure_min.is_finite() && spec.measure_min >= 0.0) {
        return Err(Failure::flag(
            "--measure-min",
            spec.measure_min,
            "a time >= 0 (s)",
        ));
    }
    match &spec.mode {
        Mode::Steps(rpm) if rpm.is_empty() || rpm.iter().any(|r| !(r.is_finite() && *r > 0.0)) => {
            Err(Failure::flag(
                "--rpm",
                format!("{rpm:?}"),
                "speeds > 0 (rpm)",
            ))
        }
        Mode::Ramp(0) => Err(Failure::flag("--bins", 0, "at least 1 bin")),
        _ => Ok(()),
    }
}

/// One speed of a run-up, or one bin of a ramp.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The reference's speed (rpm): the constant speed, or the bin's middle.
    pub rpm: f64,
    /// Whether the response settled before it was measured (a ramp's: at its first speed).
    pub settled: bool,
    /// How: `"periodic"` (the state repeats each cycle), `"statistics"` (the rattle metrics'
    /// batch means are steady), or `null`.
    pub settled_by: Option<&'static str>,
    /// The excitation cycles integrated before measuring.
    pub cycles_to_settle: u64,
    /// Why this speed has no values (its run failed), or, in a ramp, where its run stopped.
    pub failure: Option<String>,
    /// The values, one per column of [`Runup::columns`]; none when the run failed before
    /// them.
    pub values: Vec<f64>,
    /// Each signal's amplitude at each order of [`Runup::spectrum_orders`], signal by
    /// signal in the order of [`Runup::signals`].
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub spectra: Vec<Vec<f64>>,
}

/// A run-up.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Runup {
    /// The model's name.
    pub model: String,
    /// `"steps"` or `"ramp"`.
    pub mode: &'static str,
    /// The drive set.
    pub drive: String,
    /// The reference DOF.
    pub reference: String,
    /// The orders cut.
    pub orders: Vec<f64>,
    /// The excitation cycle (revolutions of the reference), and whether the response can be
    /// periodic in it.
    pub cycle_revolutions: u32,
    /// Whether every input of the model repeats over the cycle.
    pub periodic_inputs: bool,
    /// The signals whose orders are cut (`<owner>.<quantity>`).
    pub signals: Vec<String>,
    /// The value columns, between `cycles_to_settle` and `failure` in the CSV.
    pub columns: Vec<String>,
    /// The orders of the spectra (per revolution of the reference).
    pub spectrum_orders: Vec<f64>,
    /// One row per speed, in the order given, or per bin, by speed.
    pub rows: Vec<Row>,
}

/// Runs the run-up `spec` of `model` (validated, named `source` in messages), the speeds of
/// [`Mode::Steps`] in parallel, calling `progress` after each. A speed whose run fails is a
/// row with its reason; the others go on.
///
/// # Errors
/// [`Failure::Flag`] or [`Failure::Field`] for a bad spec, [`Failure::Model`] for a bad
/// model. A speed's run that fails, or a ramp's, is not an error: its rows say where and why
/// (a ramp keeps the bins it reached).
pub fn run(
    model: &Valid,
    source: &str,
    spec: &Spec,
    progress: &(dyn Fn() + Sync),
) -> Result<Runup, Failure> {
    let system = &Drivetrain::of(model).map_err(|issues| drivetrain::LoadError::Invalid {
        source_name: source.to_owned(),
        issues,
    })?;
    let setup = check(model, system, source, spec)?;
    let highest = spec.orders.iter().copied().fold(0.0, f64::max);
    let per = f64::from(setup.order_revolutions);
    let top = (SPECTRUM_SPAN * highest * per).ceil().min(2048.0) as u32;
    let spectrum_orders: Vec<f64> = (1..=top).map(|j| f64::from(j) / per).collect();
    let (signals, _) = watch::Signals::new(system);
    let columns = output::columns(system, &signals, &spec.orders);
    let rows = match &spec.mode {
        Mode::Steps(speeds) => speeds
            .par_iter()
            .map(|&rpm| {
                let row = at_speed(model, source, spec, &setup, &spectrum_orders, rpm);
                progress();
                row
            })
            .collect(),
        Mode::Ramp(bins) => ramp(model, source, spec, &setup, &spectrum_orders, *bins)?,
    };
    Ok(Runup {
        model: model.name.clone(),
        mode: match spec.mode {
            Mode::Steps(_) => "steps",
            Mode::Ramp(_) => "ramp",
        },
        drive: model.drives[setup.drive].name.clone(),
        reference: system.dof_names()[setup.reference].clone(),
        orders: spec.orders.clone(),
        cycle_revolutions: setup.cycle.revolutions,
        periodic_inputs: setup.cycle.periodic,
        signals,
        columns,
        spectrum_orders,
        rows,
    })
}

/// The drive's speed (rpm) for the reference at `rpm`.
fn drive_rpm(setup: &Setup, rpm: f64) -> f64 {
    rpm / setup.ratio()
}

/// The model at the reference's constant speed `rpm`, starting from its steady rigid
/// rotation on a grid that divides the excitation cycle, and the plan of its watch.
fn steady_model(
    model: &Model,
    spec: &Spec,
    setup: &Setup,
    lines: &[f64],
    rpm: f64,
    measure: bool,
) -> (Model, Plan) {
    let drive_rpm = drive_rpm(setup, rpm);
    let mut m = rigid::with_speeds(
        model,
        &setup.drive_dofs,
        setup.drive,
        drive_rpm,
        &setup.share,
    );
    let omega = drive_rpm * PI / 30.0;
    let cycle_s = TAU * f64::from(setup.cycle.revolutions) / (omega * setup.ratio());
    let steps = ((cycle_s / model.solver.dt).ceil() as u64).max(16);
    m.solver.dt = cycle_s / steps as f64;
    m.solver.adaptive = None;
    m.output.every = 0;
    let settle_cycles = (spec.settle_max / cycle_s).ceil() as u64;
    let measure_cycles = if measure {
        u64::from(spec.measure_cycles).max((spec.measure_min / cycle_s).ceil() as u64)
    } else {
        0
    };
    m.solver.t_end = (settle_cycles + measure_cycles + 1) as f64 * cycle_s;
    m.solver.max_steps = m
        .solver
        .max_steps
        .max((settle_cycles + measure_cycles + 2) as f64 * steps as f64);
    m.initial = rigid::steady_start(&m, &setup.share, omega);
    let plan = Plan {
        speed: m.drives[setup.drive].speed.clone(),
        ratio: setup.ratio(),
        steps_per_cycle: steps,
        settle_cycles,
        measure_cycles,
        orders: lines.to_vec(),
        tol: spec.settle_tol,
        periodic: setup.cycle.periodic,
        cycle_s,
        share: setup.share.clone(),
    };
    (m, plan)
}

/// One constant speed: settled, measured, reduced to its row.
fn at_speed(
    model: &Model,
    source: &str,
    spec: &Spec,
    setup: &Setup,
    spectrum: &[f64],
    rpm: f64,
) -> Row {
    let (m, plan) = steady_model(model, spec, setup, spectrum, rpm, true);
    let failed = |why: String| Row {
        rpm,
        settled: false,
        settled_by: None,
        cycles_to_settle: 0,
        failure: Some(why),
        values: Vec::new(),
        spectra: Vec::new(),
    };
    let mut sim = match Simulation::with_source(m, source) {
        Ok(sim) => sim,
        Err(e) => return failed(e.to_string()),
    };
    let mut watch = Monitored::new(SteadyWatch::new(sim.system(), &plan));
    if let Err(e) = sim.integrate(&mut watch) {
        return failed(format!("at {rpm} rpm: {e}"));
    }
    let steady = watch.watch.finish();
    let Some(metrics) = &steady.metrics else {
        return failed(format!(
            "at {rpm} rpm: the run ended before its measured window did"
        ));
    };
    let Some(window) = steady.windows.first() else {
        return failed(format!(
            "at {rpm} rpm: the measured window turned the reference through less than its cycles"
        ));
    };
    let values = output::amplitudes(window, &output::picks(&spec.orders, spectrum));
    let spectra = window.amplitude.clone();
    Row {
        rpm,
        settled: steady.settled.is_some(),
        settled_by: output::settled_by(steady.settled),
        cycles_to_settle: steady.cycles_to_settle,
        failure: None,
        values: output::values(sim.system(), &values, metrics),
        spectra,
    }
}

/// The ramp: settled at its first speed, then run over its duration from there, its orders
/// cut window by window and binned by speed with the rattle metrics.
fn ramp(
    model: &Model,
    source: &str,
    spec: &Spec,
    setup: &Setup,
    spectrum: &[f64],
    bins: usize,
) -> Result<Vec<Row>, Failure> {
    let Speed::Ramp {
        from_rpm,
        to_rpm,
        duration,
    } = model.drives[setup.drive].speed
    else {
        unreachable!("checked: a ramp");
    };
    let ratio = setup.ratio();
    let (lo, hi) = (from_rpm * ratio, to_rpm * ratio);
    let mut m = model.clone();
    m.output.every = 0;
    m.solver.t_end = duration;
    m.solver.max_steps = m.solver.max_steps.max(2.0 * duration / m.solver.dt);
    let mut sim = Simulation::with_source(m, source)?;
    let mut settled = None;
    let mut cycles_to_settle = 0;
    if from_rpm > 0.0 {
        let (start, plan) = steady_model(model, spec, setup, spectrum, lo, false);
        let mut first = Simulation::with_source(start, source)?;
        let mut watch = Monitored::new(SteadyWatch::new(first.system(), &plan));
        if let Err(e) = first.integrate(&mut watch) {
            let why = format!("the ramp's settling at {lo} rpm failed: {e}");
            return Ok(output::failed_rows((lo, hi, bins), &why));
        }
        let steady = watch.watch.finish();
        settled = steady.settled;
        cycles_to_settle = steady.cycles_to_settle;
        let turn = turn_back(&first, &sim, setup);
        sim.continue_turned(&first, &turn)?;
    }
    // Windows of one common cycle of the requested orders.
    let window = TAU * f64::from(setup.order_revolutions);
    let mut watch = Monitored::new(RampWatch::new(
        sim.system(),
        model.drives[setup.drive].speed.clone(),
        ratio,
        (lo, hi, bins),
        (spectrum, window),
    ));
    // A run that fails part way keeps the bins it reached; the rest say where and why.
    let stopped = sim
        .integrate(&mut watch)
        .err()
        .map(|e| format!("the ramp stopped at t = {} s: {e}", sim.state().t));
    let reached = watch.watch.bin(sim.state().t);
    watch.watch.close(sim.state().t, &watch.monitor);
    let mut rows = output::ramp_rows(
        sim.system(),
        watch.watch.finish(),
        spec,
        spectrum,
        (lo, hi, bins),
        (settled, cycles_to_settle),
    );
    if let Some(why) = stopped {
        output::mark_stopped(&mut rows, reached, lo > hi, &why);
    }
    Ok(rows)
}

/// The turn that brings `settled`'s end state to the ramp's start: the rigid rotation that
/// puts the drive's DOF where the ramp's drive starts at t = 0, every DOF by its share.
fn turn_back(settled: &Simulation, ramp: &Simulation, setup: &Setup) -> Vec<f64> {
    let system = ramp.system();
    let drive = system
        .dof_index(&ramp.model().drives[setup.drive].dof)
        .unwrap_or(0);
    let (start, _, _) = ramp.model().drives[setup.drive].motion(0.0, integrator::Side::After);
    let offset = start - settled.state().u[drive];
    setup.share.iter().map(|s| s * offset).collect()
}
