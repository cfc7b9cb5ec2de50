//! The one owner of the path from a model to a finished run: validate once, assemble, build the
//! stepper, attach the standard observers from the run's own settings, run (whole, or step by
//! step), hand back the state, the statistics, the impact report and the energy account.

use std::path::Path;
use std::sync::OnceLock;

use integrator::{Observer, RunEnd, State, Stats, Stepper, TimeGrid};

mod parts;
mod saved;

use crate::Valid;
use crate::snapshot::Progress;
use crate::stability::{Stability, instability_cause};
use crate::{
    Checkpoint, Drivetrain, EnergyLedger, EnergyWriter, Error, HistoryWriter, LoadError,
    MeshMonitor, MeshSummary, Model, RunError, Sink, Written,
};
use parts::{RunParts, grid_point_at};

/// Where a whole run records, besides what it keeps for its report: a time history and an
/// energy account, each into any [`Sink`] the front end chose (CSV to a file or standard
/// output, [`crate::Csv`]; columns in memory, [`crate::Columns`]).
#[derive(Default)]
pub struct Outputs<'a> {
    /// The time history ([`HistoryWriter`], every `output.every`-th step): `None` records none.
    pub history: Option<&'a mut dyn Sink>,
    /// The energy account ([`EnergyWriter`]): `None` records none.
    pub energy: Option<&'a mut dyn Sink>,
    /// For a run resumed from a snapshot: whether the history's sink already holds the rows
    /// written before it (the file of the interrupted run, cut back to the checkpoint's rows),
    /// so that no header is written; otherwise it gets its header, then the rows after the
    /// snapshot (default: false).
    pub append_history: bool,
    /// The same for the energy account's sink (default: false).
    pub append_energy: bool,
}

/// Checkpoints of a whole run: a [`Checkpoint`] handed to `save` at the first accepted step end
/// at or after each multiple `k every` (k >= 1) of model time before the end, the sinks flushed
/// first so that they hold every row the checkpoint counts. Checkpoints never change a step.
pub struct Checkpoints<'a> {
    /// Model time between two checkpoints (s), positive.
    pub every: f64,
    /// Stores a checkpoint (atomically, for a file: a killed process leaves the last whole one).
    pub save: &'a mut dyn FnMut(&Checkpoint) -> std::io::Result<()>,
}

/// How a whole run ended and what it wrote.
#[derive(Debug)]
pub struct Outcome {
    /// `Ok` when the run reached its end and everything was written.
    pub result: Result<(), RunError>,
    /// Time-history rows written, by this run and, for a resumed one, before it.
    pub rows: u64,
    /// The time of the last row written (s).
    pub last_row_t: Option<f64>,
}

/// A model being simulated: its assembled drivetrain in a stepper, with the energy ledger and
/// the impact monitor attached.
///
/// ```
/// use drivetrain::{Model, Outputs, Simulation};
///
/// let model = Model::from_json(r#"{
///     "name": "one_shaft",
///     "dofs": [{"name": "rotor", "inertia": 0.5}],
///     "springs": [{"name": "shaft", "from": "rotor", "to": "ground", "stiffness": 10.0}],
///     "loads": [{"dof": "rotor", "signal": {"kind": "constant", "value": 1.0}}],
///     "solver": {"t_end": 1.0, "dt": 1e-3}
/// }"#, "example")?;
/// let mut sim = Simulation::new(model)?;
/// sim.run(Outputs::default(), ()).result?;
/// // Undamped step response: u = (T/k) (1 - cos(w t)), w = sqrt(k/J).
/// let w = (10.0f64 / 0.5).sqrt();
/// assert!((sim.state().u[0] - 0.1 * (1.0 - w.cos())).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Simulation {
    model: Model,
    stepper: Stepper<Drivetrain>,
    ledger: EnergyLedger,
    monitor: MeshMonitor,
    grid: Option<TimeGrid>,
    stability: Option<Option<Stability>>,
    /// Whether a run known to be unstable before its first step goes ahead
    /// ([`Simulation::allow_unstable`]).
    allow_unstable: bool,
    progress: Progress,
    /// The rows the run has written.
    written: Written,
    /// The model's hash, computed on first use ([`model_hash`]).
    hash: OnceLock<u64>,
}

impl Simulation {
    /// Validates and assembles `model`, and sets its stepper at the initial state (t = 0) with
    /// the solver section's scheme, Newton options and event location.
    ///
    /// # Errors
    /// [`Error::Load`] with every validation issue (the model's name as the source),
    /// [`Error::Start`] when the integrator cannot start.
    pub fn new(model: Model) -> Result<Self, Error> {
        let source = model.name.clone();
        Self::with_source(model, &source)
    }

    /// As [`Simulation::new`], naming the model `source` (a file path) in errors.
    ///
    /// # Errors
    /// As [`Simulation::new`].
    pub fn with_source(model: Model, source: &str) -> Result<Self, Error> {
        Self::of(Valid::new(model, source)?, source)
    }

    /// As [`Simulation::with_source`], for a model already validated: it is assembled, not
    /// validated again.
    ///
    /// # Errors
    /// As [`Simulation::new`], less the validation's.
    pub fn of(valid: Valid, source: &str) -> Result<Self, Error> {
        let system = Drivetrain::of(&valid).map_err(|issues| LoadError::Invalid {
            source_name: source.to_owned(),
            issues,
        })?;
        let model = valid.into_model();
        let start = |source| Error::Start {
            model: model.name.clone(),
            source,
        };
        let solver = &model.solver;
        let (u0, v0) = model.initial_state(system.dof_map());
        let mut stepper = Stepper::new(system, solver.newmark(), solver.newton(), 0.0, &u0, &v0)
            .map_err(start)?;
        stepper.set_events(solver.events()).map_err(start)?;
        let grid = match solver.adaptive {
            Some(_) => None,
            None => Some(TimeGrid::new(0.0, solver.t_end, solver.dt).map_err(start)?),
        };
        Ok(Self {
            model,
            stepper,
            ledger: EnergyLedger::new(),
            monitor: MeshMonitor::new(),
            grid,
            stability: None,
            allow_unstable: false,
            progress: Progress::Fresh,
            written: Written::default(),
            hash: OnceLock::new(),
        })
    }

    /// Reads, parses, validates and assembles a model file.
    ///
    /// # Errors
    /// As [`Model::read`] and [`Simulation::new`].
    pub fn from_path(path: &Path) -> Result<Self, Error> {
        let model = Model::read(path)?;
        Self::with_source(model, &path.display().to_string())
    }

    /// The model simulated.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The assembled drivetrain.
    #[must_use]
    pub fn system(&self) -> &Drivetrain {
        self.stepper.system()
    }

    /// The stepper, for its counters and options.
    #[must_use]
    pub fn stepper(&self) -> &Stepper<Drivetrain> {
        &self.stepper
    }

    /// The stepper, to change its options (the tangent cache, say) before the run.
    pub fn stepper_mut(&mut self) -> &mut Stepper<Drivetrain> {
        &mut self.stepper
    }

    /// The current state.
    #[must_use]
    pub fn state(&self) -> State<'_> {
        self.stepper.state()
    }

    /// The work counters so far.
    #[must_use]
    pub fn stats(&self) -> Stats {
        self.stepper.stats()
    }

    /// The fixed time grid, or `None` for adaptive steps.
    #[must_use]
    pub fn grid(&self) -> Option<TimeGrid> {
        self.grid
    }

    /// The impact report so far, one summary per mesh in model order.
    #[must_use]
    pub fn report(&self) -> &[MeshSummary] {
        self.monitor.summaries()
    }

    /// The energy account so far.
    #[must_use]
    pub fn energy(&self) -> &EnergyLedger {
        &self.ledger
    }

    /// The highest natural frequency and the scheme's stability limit, computed on first use
    /// (an eigenproblem up to [`crate::EXACT_FREQUENCY_DOFS`] DOFs); `None` if the eigen-solver
    /// fails.
    pub fn stability(&mut self) -> Option<Stability> {
        let scheme = self.stepper.scheme();
        let system = self.stepper.system();
        *self
            .stability
            .get_or_insert_with(|| system.max_frequency().map(|w| Stability::new(w, scheme)))
    }

    /// Why a fixed-step run of this model is likely to be unstable, before it starts: the
    /// scheme's limit on `omega_max dt` exceeded. `None` for adaptive runs, stable schemes and
    /// steps within the limit.
    pub fn instability_warning(&mut self) -> Option<String> {
        self.stepper.scheme().stability_limit()?;
        let dt = self.grid?.dt();
        self.stability()?.unstable_at(dt)
    }

    /// Lets a run known to be unstable before its first step ([`Self::instability_warning`])
    /// go ahead, for studies of the instability itself; by default it is refused
    /// ([`RunError::UnstableScheme`]). The energy ledger still stops a run whose stored
    /// energy runs away ([`crate::energy::RUNAWAY_FACTOR`]).
    pub fn allow_unstable(&mut self, allow: bool) {
        self.allow_unstable = allow;
    }

    /// Before the first step: refuses a run known to be unstable unless allowed, and sets the
    /// energy ledger's runaway limit from the scheme's bound at this step
    /// ([`crate::energy::EnergyLedger::runaway_limit`]).
    fn arm(&mut self) -> Result<(), RunError> {
        if !self.allow_unstable
            && let Some(cause) = self.instability_warning()
        {
            return Err(RunError::UnstableScheme { cause });
        }
        let scheme = self.stepper.scheme();
        let bound = match (self.grid, scheme.stability_limit()) {
            (_, None) => scheme.energy_bound(0.0),
            (None, Some(_)) => None,
            (Some(grid), Some(_)) => self
                .stability()
                .and_then(|s| scheme.energy_bound(s.omega_max * grid.dt())),
        };
        self.ledger.set_bound(bound);
        Ok(())
    }

    /// Runs to the model's end time with the standard observers, writing to `outputs` and
    /// calling `extra` (a progress bar, a recorder) as well: from the start, or on from the
    /// point a snapshot was restored at or [`Simulation::advance_to`] reached.
    ///
    /// # Panics
    /// If the simulation has already run to its end.
    pub fn run<O: Observer<Drivetrain>>(&mut self, outputs: Outputs<'_>, extra: O) -> Outcome {
        self.run_with(outputs, extra, None)
    }

    /// As [`Simulation::run`], saving a [`Checkpoint`] as `checkpoints` says.
    ///
    /// # Panics
    /// If the simulation has already run to its end.
    pub fn run_with<O: Observer<Drivetrain>>(
        &mut self,
        outputs: Outputs<'_>,
        extra: O,
        checkpoints: Option<Checkpoints<'_>>,
    ) -> Outcome {
        assert_ne!(
            self.progress,
            Progress::Ended,
            "a run goes on from a state before its end"
        );
        if self.progress == Progress::Fresh
            && let Err(e) = self.arm()
        {
            return Outcome {
                result: Err(e),
                rows: 0,
                last_row_t: None,
            };
        }
        let every = self.model.output.every;
        let t_end = self.model.solver.t_end;
        let events = self.model.output.events;
        let mut csv = outputs.history.map(|w| {
            let writer = HistoryWriter::new(w, every);
            if events { writer } else { writer.grid_only() }
        });
        let mut energy = EnergyWriter::new(std::mem::take(&mut self.ledger), outputs.energy, every);
        let mut monitor = std::mem::take(&mut self.monitor);
        if self.progress != Progress::Fresh {
            let w = self.written;
            if let Some(csv) = csv.as_mut() {
                let header = !outputs.append_history;
                let _ = csv.resume(self.stepper.system(), t_end, w.history, w.last_t, header);
            }
            let _ = energy.resume(t_end, w.energy, !outputs.append_energy);
        }
        let mut parts = RunParts {
            energy: &mut energy,
            monitor: &mut monitor,
            csv: &mut csv,
        };
        let end = self.drive(&mut parts, extra, checkpoints);
        self.progress = Progress::Ended;
        if matches!(end, Ok(RunEnd::Finished)) {
            energy.settle(self.stepper.system(), &self.stepper.state());
        }
        self.monitor = monitor;
        let (rows, last_row_t) = csv.as_ref().map_or((0, None), HistoryWriter::written);
        self.written = Written {
            history: rows,
            energy: energy.written(),
            last_t: last_row_t,
        };
        let written = csv
            .map_or(Ok(()), |w| w.finish().map(drop))
            .map_err(|source| RunError::Write {
                what: "time history",
                source,
            })
            .and({
                let (ledger, flushed) = energy.finish();
                self.ledger = ledger;
                flushed.map_err(|source| RunError::Write {
                    what: "energy account",
                    source,
                })
            });
        let result = match end {
            Err(e) => Err(self.diagnosed(e)),
            Ok(end) => written.and_then(|()| self.ending(end)),
        };
        Outcome {
            result,
            rows,
            last_row_t,
        }
    }

    /// Integrates to the end with the run's observers, in parts between checkpoints.
    fn drive<S: Sink, E: Sink, O: Observer<Drivetrain>>(
        &mut self,
        parts: &mut RunParts<'_, S, E>,
        mut extra: O,
        mut checkpoints: Option<Checkpoints<'_>>,
    ) -> Result<RunEnd, RunError> {
        if self.progress == Progress::Fresh {
            let stopped = self.start(&mut (parts.observers(), &mut extra))?;
            if let Some(end) = stopped {
                return Ok(end);
            }
        }
        loop {
            let pause = checkpoints.as_ref().map_or(f64::INFINITY, |c| {
                let t = self.stepper.state().t;
                ((t / c.every).floor() + 1.0) * c.every
            });
            let observers = (parts.observers(), &mut extra);
            let end = match self.progress {
                Progress::Grid(k) => {
                    let grid = self.grid.expect("a grid run has a grid");
                    let to = grid_point_at(&grid, k, pause);
                    let end = self.stepper.run_grid(&grid, k + 1..=to, observers)?;
                    self.progress = Progress::Grid(to);
                    (end != RunEnd::Finished || to == grid.steps()).then_some(end)
                }
                Progress::Adaptive(mut c) => {
                    let end = self.stepper.adapt(&mut c, pause, observers)?;
                    self.progress = Progress::Adaptive(c);
                    end
                }
                Progress::Fresh | Progress::Ended => unreachable!("started and not ended"),
            };
            if let Some(end) = end {
                return Ok(end);
            }
            if let Some(c) = checkpoints.as_mut() {
                let checkpoint = parts.checkpoint(self)?;
                (c.save)(&checkpoint).map_err(|source| RunError::Write {
                    what: "checkpoint",
                    source,
                })?;
            }
        }
    }

    /// Shows the initial state to `observer` and sets the run on its grid or its adaptive
    /// controller; `Some` when an observer stopped it there.
    fn start<O: Observer<Drivetrain>>(
        &mut self,
        observer: &mut O,
    ) -> Result<Option<RunEnd>, RunError> {
        let solver = &self.model.solver;
        let t_end = solver.t_end;
        self.progress = match (self.grid, solver.adaptive) {
            (Some(_), _) => Progress::Grid(0),
            (None, Some(adaptive)) => {
                Progress::Adaptive(self.stepper.adapting(t_end, solver.dt, &adaptive.into())?)
            }
            (None, None) => unreachable!("a run is on a grid or adaptive"),
        };
        let run = self.stepper.run_info(t_end, self.grid.is_none());
        let stopped = observer
            .initial(self.stepper.system(), &run, &self.stepper.state())
            .is_break();
        Ok(stopped.then_some(RunEnd::Stopped { step: 0 }))
    }

    /// Integrates from the start to the model's end time on its grid or adaptive steps with
    /// `observer` alone, without the standard observers: the integration by itself, for
    /// measurements and for studies that record their own history. A scheme known to be
    /// unstable at the step is not refused here.
    ///
    /// # Errors
    /// The first step failure.
    ///
    /// # Panics
    /// If the simulation was already run or advanced.
    pub fn integrate<O: Observer<Drivetrain>>(
        &mut self,
        observer: O,
    ) -> Result<RunEnd, integrator::Error> {
        assert_eq!(
            self.progress,
            Progress::Fresh,
            "a run starts from the initial state"
        );
        self.progress = Progress::Ended;
        let solver = &self.model.solver;
        match (self.grid, solver.adaptive) {
            (Some(grid), _) => self.stepper.run(&grid, observer),
            (None, Some(adaptive)) => {
                self.stepper
                    .run_adaptive(solver.t_end, solver.dt, &adaptive.into(), observer)
            }
            (None, None) => unreachable!("a run is on a grid or adaptive"),
        }
    }

    /// Whether the run has gone to its end (or failed on the way) by [`Simulation::run`] or
    /// [`Simulation::integrate`]: nothing is left to run.
    #[must_use]
    pub fn ended(&self) -> bool {
        self.progress == Progress::Ended
    }

    /// The element whose own tangent stiffness has turned negative at the last committed
    /// state or at the next step's predictor (eq. 3, `u + dt v + dt^2 (1/2 - beta) a`), with
    /// that tangent and its deflection ([`Drivetrain::negative_tangent`]).
    fn softened(&self) -> Option<(String, f64, f64)> {
        let (state, system) = (self.stepper.state(), self.stepper.system());
        let (dt, beta) = (self.model.solver.dt, self.stepper.scheme().beta);
        let predicted: Vec<f64> = (0..state.u.len())
            .map(|i| state.u[i] + dt * state.v[i] + dt * dt * (0.5 - beta) * state.a[i])
            .collect();
        system
            .negative_tangent(&state, state.u)
            .or_else(|| system.negative_tangent(&state, &predicted))
    }

    /// A failed step named for what it is when an element's own tangent stiffness had turned
    /// negative ([`Self::softened`]): [`RunError::Softened`].
    fn diagnosed(&self, e: RunError) -> RunError {
        let RunError::Integrator(source) = e else {
            return e;
        };
        if !matches!(
            source,
            integrator::Error::NotConverged { .. } | integrator::Error::NonFinite { .. }
        ) {
            return RunError::Integrator(source);
        }
        match self.softened() {
            Some((element, tangent, x)) => RunError::Softened {
                element,
                tangent,
                x,
                t: self.stepper.state().t,
                source: Box::new(source),
            },
            None => RunError::Integrator(source),
        }
    }

    /// Why a run that returned `end` did not finish, if it did not.
    fn ending(&mut self, end: RunEnd) -> Result<(), RunError> {
        match end {
            RunEnd::Finished => Ok(()),
            RunEnd::Stopped { step } => match self.ledger.runaway() {
                Some(runaway) => {
                    let cause = match self.softened() {
                        Some((element, tangent, x)) => format!(
                            "the tangent stiffness of element `{element}` has turned negative (dF/dx = \
                             {tangent:.4e} at x = {x:.4e}): a softening cubic spring past its \
                             peak force runs away whatever the step; check its cubic \
                             coefficient against the loads it carries"
                        ),
                        None => {
                            let dt = self.model.solver.dt;
                            instability_cause(self.stability().as_ref(), dt)
                        }
                    };
                    Err(RunError::Unstable {
                        step,
                        runaway,
                        cause,
                    })
                }
                None => Err(RunError::Stopped { step }),
            },
        }
    }

    /// Advances to time `t` (s), within the model's end time, with the model's own steps
    /// inside (grid steps of `dt`, landing on located events and load breakpoints; a point
    /// between two grid points is reached by a shorter step, and the grid resumes from it).
    /// The energy ledger and the impact monitor see every step. For front ends that drive the
    /// run themselves (a co-simulation's communication steps, a controller in a loop).
    ///
    /// # Errors
    /// [`RunError::Time`] for a `t` not ahead of the state or past the end;
    /// [`RunError::Integrator`] for a failed step, [`RunError::Unstable`] for a run that
    /// grows without bound; adaptive models, and simulations already run whole, cannot be
    /// advanced piece by piece ([`RunError::Time`]).
    pub fn advance_to(&mut self, t: f64) -> Result<(), RunError> {
        let now = self.stepper.state().t;
        let t_end = self.model.solver.t_end;
        let refused = RunError::Time { t, now, t_end };
        let Some(grid) = self.grid else {
            return Err(refused);
        };
        if !(t > now && t <= t_end * (1.0 + 1e-12)) {
            return Err(refused);
        }
        let mut k = match self.progress {
            Progress::Grid(k) => k,
            Progress::Ended | Progress::Adaptive(_) => return Err(refused),
            Progress::Fresh => {
                self.arm()?;
                let run = self.stepper.run_info(t_end, false);
                let mut observers = (&mut self.ledger, &mut self.monitor);
                let _ = observers.initial(self.stepper.system(), &run, &self.stepper.state());
                0
            }
        };
        let snap = 1e-9 * grid.dt();
        loop {
            let next = grid.time(k + 1);
            let (target, on_grid) = if next <= t + snap {
                (next, true)
            } else {
                (t, false)
            };
            let mut observers = (&mut self.ledger, &mut self.monitor);
            if let Err(e) = self.stepper.advance_to(target, &mut observers) {
                return Err(self.diagnosed(e.into()));
            }
            if on_grid {
                k += 1;
            }
            let state = self.stepper.state();
            let stop = observers.step(self.stepper.system(), k, &state);
            self.progress = Progress::Grid(k);
            if stop.is_break() {
                return self.ending(RunEnd::Stopped { step: k });
            }
            if !on_grid || next >= t - snap {
                // The balance and the runaway check at the point reached, whatever the
                // ledger's decimation.
                self.ledger.settle(self.stepper.system(), &state);
                if self.ledger.runaway().is_some() {
                    return self.ending(RunEnd::Stopped { step: k });
                }
                return Ok(());
            }
        }
    }

    /// Sets an external load on the DOF `dof` (N m or N), added to the model's loads and held
    /// from now on until set again; the acceleration restarts from it.
    ///
    /// # Errors
    /// [`RunError::Integrator`] when the acceleration is not finite.
    ///
    /// # Panics
    /// If `dof` is not a DOF index.
    pub fn set_input(&mut self, dof: usize, value: f64) -> Result<(), RunError> {
        self.stepper.system_mut().set_input(dof, value);
        self.loads_changed()
    }

    /// Sets the whole external load on the DOF `dof` (N m or N): the model's loads on it are
    /// dropped from now on, and `value` is held until set again; the acceleration restarts
    /// from it.
    ///
    /// # Errors
    /// [`RunError::Integrator`] when the acceleration is not finite.
    ///
    /// # Panics
    /// If `dof` is not a DOF index.
    pub fn replace_loads(&mut self, dof: usize, value: f64) -> Result<(), RunError> {
        self.stepper.system_mut().replace_loads(dof, value);
        self.loads_changed()
    }

    fn loads_changed(&mut self) -> Result<(), RunError> {
        self.stepper.restart()?;
        // The loads jumped here: the next step's work starts from the new ones.
        self.ledger.loads_changed();
        Ok(())
    }
}
