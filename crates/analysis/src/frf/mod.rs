//! `clunk frf`: the steady-state response to a harmonic load stepped through frequency, with
//! continuation (each frequency starts from the previous one's steady state, so that the
//! branches of a nonlinear response and the jumps between them appear), periodicity found on
//! the Poincaré map, and the rattle regime of each mesh (no impact, single- or double-sided
//! impacts; Comparin & Singh 1989).

use drivetrain::{Drivetrain, Initial, Model, Signal, Simulation, Valid};
use serde::Serialize;

use crate::Failure;

mod output;
mod watch;
pub use output::MESH_COLUMNS;
use watch::Watch;

/// The longest period detected, in excitation periods.
pub const MAX_PERIOD: usize = 8;
/// Poincaré points kept for a response that does not settle.
pub const POINCARE_KEPT: usize = 32;
/// Relative difference of a response quantity between the up and down sweeps above which the
/// two branches are taken as separate.
pub const BRANCH_DIFFERENCE: f64 = 0.05;

/// Which way the frequency is stepped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// From the lowest frequency to the highest.
    Up,
    /// From the highest to the lowest.
    Down,
}

impl Direction {
    /// Its name in the CSV.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Up => "up",
            Self::Down => "down",
        }
    }
}

/// A rattle regime over the steady period(s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Regime {
    /// No impact: the mesh stays on one flank or in its clearance.
    #[serde(rename = "NI")]
    NoImpact,
    /// Impacts on one flank only.
    #[serde(rename = "SSI")]
    SingleSided,
    /// Impacts on both flanks.
    #[serde(rename = "DSI")]
    DoubleSided,
}

impl Regime {
    /// Its abbreviation: `NI`, `SSI`, `DSI`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::NoImpact => "NI",
            Self::SingleSided => "SSI",
            Self::DoubleSided => "DSI",
        }
    }

    fn of(drive: u32, back: u32) -> Self {
        match (drive > 0, back > 0) {
            (true, true) => Self::DoubleSided,
            (false, false) => Self::NoImpact,
            _ => Self::SingleSided,
        }
    }
}

/// What is swept and how steady a response must be.
#[derive(Clone, Debug)]
pub struct Spec {
    /// The index of the harmonic load in `loads`.
    pub load: usize,
    /// The frequencies (Hz), increasing.
    pub frequencies: Vec<f64>,
    /// The sweeps run (in parallel).
    pub directions: Vec<Direction>,
    /// The Poincaré map's change, relative to each quantity's peak-to-peak, below which a
    /// response is periodic.
    pub tol: f64,
    /// The excitation periods integrated at most per frequency.
    pub max_periods: u32,
    /// The fewest steps per excitation period (the step is also at most `solver.dt`).
    pub min_steps: u32,
}

/// `n` frequencies from `lo` to `hi` (Hz), evenly spaced in decimal ([`crate::grid::even`])
/// or logarithmically spaced.
///
/// # Errors
/// [`Failure::Flag`] unless `0 < lo < hi` are finite and `n >= 2` (or `n = 1` and `lo = hi`).
pub fn frequencies(lo: f64, hi: f64, n: usize, log: bool) -> Result<Vec<f64>, Failure> {
    let valid =
        lo.is_finite() && hi.is_finite() && lo > 0.0 && (hi > lo && n >= 2 || hi == lo && n == 1);
    if !valid {
        return Err(Failure::flag(
            "--freq",
            format!("{lo}:{hi}:{n}"),
            "LO:HI:N with 0 < LO < HI (Hz) and N >= 2",
        ));
    }
    if n == 1 {
        return Ok(vec![lo]);
    }
    if !log {
        return Ok(crate::grid::even(lo, hi, n));
    }
    let step = |k: usize| k as f64 / (n - 1) as f64;
    Ok((0..n)
        .map(|k| {
            if k == n - 1 {
                hi
            } else {
                lo * (hi / lo).powf(step(k))
            }
        })
        .collect())
}

/// A DOF's response.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DofResponse {
    /// The DOF.
    pub name: String,
    /// Half the peak-to-peak of `u` about its mean motion (rad or m): a drift at constant mean
    /// speed over the steady period(s) is taken out.
    pub u_amplitude: f64,
}

/// A mesh's response over the steady period(s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeshResponse {
    /// The mesh.
    pub name: String,
    /// Its rattle regime.
    pub regime: Regime,
    /// Smallest `delta` (m).
    pub delta_min: f64,
    /// Largest `delta` (m).
    pub delta_max: f64,
    /// Root-mean-square of `delta` about its mean (m).
    pub delta_rms: f64,
    /// Largest `|F|` (N).
    pub force_max: f64,
    /// Impacts (entries into contact from the clearance) per excitation period.
    pub impacts_per_period: f64,
    /// Amplitude of `delta`'s component at the excitation frequency (m).
    pub delta_h1_amplitude: f64,
    /// Its phase relative to the load's `sin(omega t + phase)` (rad).
    pub delta_h1_phase: f64,
    /// `delta` at the Poincaré points (m).
    pub poincare_delta: Vec<f64>,
}

/// A state on the Poincaré section (at the start of an excitation period).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Section {
    /// Displacements (rad or m), by DOF.
    pub u: Vec<f64>,
    /// Velocities (rad/s or m/s), by DOF.
    pub v: Vec<f64>,
}

/// The steady response at one frequency of one sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// The sweep.
    pub direction: Direction,
    /// The excitation frequency (Hz).
    pub frequency_hz: f64,
    /// The most severe mesh regime.
    pub regime: Regime,
    /// The response's period in excitation periods (1 to [`MAX_PERIOD`]); `None` when it did
    /// not settle within `max_periods` (aperiodic: chaotic or quasi-periodic).
    pub period: Option<u32>,
    /// The periods integrated until the response was periodic (the limit when it was not).
    pub periods_to_settle: u32,
    /// Steps per excitation period.
    pub steps_per_period: u64,
    /// The DOFs' responses.
    pub dofs: Vec<DofResponse>,
    /// The meshes' responses.
    pub meshes: Vec<MeshResponse>,
    /// The states at the Poincaré points: the `period` states of the steady orbit, or the last
    /// [`POINCARE_KEPT`] of an aperiodic response. The first is at time 0 of the excitation's
    /// phase.
    pub poincare: Vec<Section>,
}

/// A frequency band where the up and down sweeps are on different branches.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Band {
    /// The lowest frequency of the band (Hz).
    pub from_hz: f64,
    /// The highest (Hz).
    pub to_hz: f64,
    /// The up sweep jumps between these frequencies (Hz): the band's top and the next one
    /// (the top alone at the end of the sweep).
    pub up_jump_hz: [f64; 2],
    /// The down sweep jumps between these (Hz): the one below the band and its bottom.
    pub down_jump_hz: [f64; 2],
}

/// A frequency response.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frf {
    /// The model's name.
    pub model: String,
    /// The load stepped (`loads[K]`).
    pub load: usize,
    /// The periodicity tolerance.
    pub tol: f64,
    /// The period limit.
    pub max_periods: u32,
    /// Every point computed, the up sweep first.
    pub points: Vec<Point>,
    /// Where the two sweeps differ (both directions run).
    pub hysteresis: Vec<Band>,
    /// Why a sweep stopped before its last frequency, if one did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// Checks that `spec` applies to `model` (named `source`): the load is harmonic, the settings
/// are in range.
///
/// # Errors
/// [`Failure::Flag`] or [`Failure::Field`] naming the flag or field.
pub fn check(model: &Model, source: &str, spec: &Spec) -> Result<(), Failure> {
    let load = model.loads.get(spec.load).ok_or_else(|| {
        Failure::flag(
            "--load",
            spec.load,
            format!(
                "the index of one of the {} loads of {source}",
                model.loads.len()
            ),
        )
    })?;
    if !matches!(load.signal, Signal::Harmonic { .. }) {
        return Err(Failure::Field {
            model: source.to_owned(),
            field: format!("loads[{}].signal", spec.load),
            expected: "a harmonic signal (kind \"harmonic\") for the frequency response".into(),
        });
    }
    if !(spec.tol.is_finite() && spec.tol > 0.0 && spec.tol < 1.0) {
        return Err(Failure::flag(
            "--tol",
            spec.tol,
            "a relative tolerance in (0, 1)",
        ));
    }
    if spec.max_periods < 2 || spec.min_steps < 8 {
        return Err(Failure::flag(
            "--max-periods / --min-steps",
            format!("{} / {}", spec.max_periods, spec.min_steps),
            "at least 2 periods and 8 steps per period",
        ));
    }
    if spec.directions.is_empty() {
        return Err(Failure::flag("--direction", "", "up, down or both"));
    }
    Ok(())
}

/// Runs the sweeps of `spec` on `model` (validated, named `source` in messages), the
/// directions in parallel, calling `progress` after each frequency. A sweep whose integration
/// fails stops there; the points before it are kept and [`Frf::failure`] says where and why.
///
/// # Errors
/// [`Failure::Flag`] or [`Failure::Field`] for a bad spec, [`Failure::Model`] for a bad model
/// (before any run).
pub fn run(
    model: &Valid,
    source: &str,
    spec: &Spec,
    progress: &(dyn Fn() + Sync),
) -> Result<Frf, Failure> {
    check(model, source, spec)?;
    Simulation::of(model.clone(), source)?;
    let results: Vec<(Vec<Point>, Option<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = spec
            .directions
            .iter()
            .map(|&d| scope.spawn(move || sweep(model, source, spec, d, progress)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| (Vec::new(), Some("a sweep panicked".into())))
            })
            .collect()
    });
    let mut points = Vec::new();
    let mut failure = None;
    for (p, f) in results {
        points.extend(p);
        failure = failure.or(f);
    }
    let hysteresis = output::bands(&points, &spec.frequencies);
    Ok(Frf {
        model: model.name.clone(),
        load: spec.load,
        tol: spec.tol,
        max_periods: spec.max_periods,
        points,
        hysteresis,
        failure,
    })
}

/// Frequency responses for each value of one model number (the excitation's amplitude, say):
/// the data of a regime map over frequency and that number.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Map {
    /// The number varied, by its path in the model file.
    pub param: String,
    /// Its values, one response each.
    pub values: Vec<f64>,
    /// The responses, in the order of the values.
    pub responses: Vec<Frf>,
}

/// Runs [`run`] for each value of `axis` in the model, in parallel.
///
/// # Errors
/// [`Failure::Path`] for a path that does not lead to a number, [`Failure::Model`] for a
/// variant that does not validate, or the failures of [`check`].
pub fn map(
    model: &Model,
    source: &str,
    spec: &Spec,
    axis: &crate::sweep::Axis,
    progress: &(dyn Fn() + Sync),
) -> Result<Map, Failure> {
    use rayon::prelude::*;
    let base = crate::study::Base::new(model, source);
    let variants = axis
        .values
        .iter()
        .map(|&x| {
            let json = base.with(std::slice::from_ref(&axis.path), &[x])?;
            let name = format!("{source} with {} = {x}", axis.path);
            let m = Valid::new(Model::from_json(&json.to_string(), &name)?, &name)?;
            Ok((m, name))
        })
        .collect::<Result<Vec<_>, Failure>>()?;
    let responses = variants
        .par_iter()
        .map(|(m, name)| run(m, name, spec, progress))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Map {
        param: axis.path.to_string(),
        values: axis.values.clone(),
        responses,
    })
}

/// One sweep, each frequency from the previous one's end state.
fn sweep(
    model: &Model,
    source: &str,
    spec: &Spec,
    direction: Direction,
    progress: &(dyn Fn() + Sync),
) -> (Vec<Point>, Option<String>) {
    let mut order: Vec<f64> = spec.frequencies.clone();
    if direction == Direction::Down {
        order.reverse();
    }
    let mut points = Vec::with_capacity(order.len());
    let equilibrium = mean_equilibrium(model, spec.load);
    let mut last: Option<Simulation> = None;
    for f in order {
        let start = match &last {
            Some(sim) => Start::After(sim),
            None => Start::At(equilibrium.as_ref()),
        };
        match settle(model, source, spec, direction, f, start) {
            Ok((point, end)) => {
                points.push(point);
                last = Some(end);
            }
            Err(why) => {
                return (
                    points,
                    Some(format!(
                        "the {} sweep stopped at {f} Hz: {why}",
                        direction.name()
                    )),
                );
            }
        }
        progress();
    }
    (points, None)
}

/// Where a frequency of a sweep starts.
#[derive(Clone, Copy)]
pub(crate) enum Start<'a> {
    /// The first: at this state (the mean load's equilibrium), or at the model's initial one.
    At(Option<&'a Section>),
    /// Any other: from where the previous frequency's run ended, its whole state carried
    /// (regime, and every element's history: a friction's anchor, a clutch slider's),
    /// re-anchored where the step changed.
    After(&'a Simulation),
}

/// The static equilibrium under the loads with the swept one at its mean (`offset`), at rest:
/// where the first frequency starts, so that the mean load applied at once does not ring the
/// lightly damped low modes (which would take many periods to die out). `None` without one (a
/// free body under a net mean load), and the model's initial state is used.
pub(crate) fn mean_equilibrium(model: &Model, load: usize) -> Option<Section> {
    let mut mean = model.clone();
    if let Signal::Harmonic { offset, .. } = mean.loads[load].signal {
        mean.loads[load].signal = Signal::Constant { value: offset };
    }
    let system = Drivetrain::new(&mean).ok()?;
    let (u0, _) = mean.initial_state(system.dof_map());
    let eq = system.static_point(0.0, &u0).ok()?;
    let v = vec![0.0; eq.u.len()];
    Some(Section { u: eq.u, v })
}

/// The model with `loads[load]` at frequency `f` (Hz) on the step rule of every frequency
/// response (the orbits' too, so that the two compare point for point): a fixed grid that
/// divides the period, at most `solver.dt` and at least `min_steps` per period, `periods`
/// periods long, writing no time history (the response is reduced as it runs); and the steps
/// per period.
pub(crate) fn on_grid(
    model: &Model,
    load: usize,
    f: f64,
    min_steps: u32,
    periods: u32,
) -> (Model, u64) {
    let mut m = model.clone();
    if let Signal::Harmonic { omega, .. } = &mut m.loads[load].signal {
        *omega = std::f64::consts::TAU * f;
    }
    let period = 1.0 / f;
    let steps = ((period / model.solver.dt).ceil() as u64).max(u64::from(min_steps));
    m.solver.dt = period / steps as f64;
    m.solver.adaptive = None;
    m.solver.t_end = period * f64::from(periods);
    m.output.every = 0;
    (m, steps)
}

/// The model at frequency `f` (Hz): the load's frequency set, a grid that divides the period
/// (at most `solver.dt`, at least `min_steps` per period), the period limit as its end time,
/// and `start`, if given, as its initial state.
fn at_frequency(model: &Model, spec: &Spec, f: f64, start: Option<&Section>) -> (Model, u64) {
    let (mut m, steps) = on_grid(model, spec.load, f, spec.min_steps, spec.max_periods);
    if let Some(s) = start {
        m.initial = m
            .dofs
            .iter()
            .zip(s.u.iter().zip(&s.v))
            .map(|(d, (&u, &v))| Initial {
                dof: d.name.clone(),
                u,
                v,
            })
            .collect();
    }
    (m, steps)
}

/// Integrates at frequency `f` until the response is periodic or the period limit; the point
/// and the end state (a period boundary, where the next frequency starts).
pub(crate) fn settle(
    model: &Model,
    source: &str,
    spec: &Spec,
    direction: Direction,
    f: f64,
    start: Start<'_>,
) -> Result<(Point, Simulation), Failure> {
    let section = match start {
        Start::At(s) => s,
        Start::After(_) => None,
    };
    let (m, steps) = at_frequency(model, spec, f, section);
    let Signal::Harmonic { phase, .. } = m.loads[spec.load].signal else {
        unreachable!("checked harmonic");
    };
    let mut sim = Simulation::with_source(m, source)?;
    if let Start::After(previous) = start {
        sim.continue_from(previous)?;
    }
    let mut watch = Watch::new(
        sim.system(),
        steps,
        spec.tol,
        std::f64::consts::TAU * f,
        phase,
    );
    sim.integrate(&mut watch).map_err(Failure::Step)?;
    let point = watch.point(sim.system(), direction, f, spec.max_periods);
    Ok((point, sim))
}
