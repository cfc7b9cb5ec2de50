//! One FMU instance, whatever the FMI version: the model read from the FMU's resources, its
//! variables, the parameters and inputs the importer set, and the [`Simulation`] built at the
//! end of initialisation and advanced one communication step at a time.

use std::path::Path;

use crate::{Error, resource_path};

use analysis::fmu::{Causality, Interface, Source, Unit, Variable};
use drivetrain::{Model, Simulation, Snapshot, Valid};
use serde_json::Value;

/// Where an instance is in the FMI life cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
enum Phase {
    /// Instantiated: parameters and inputs may be set.
    Instantiated,
    /// In initialisation mode: the same.
    Initializing,
    /// Stepping: inputs may be set, parameters are fixed.
    Stepping,
    /// A step failed: only getting values, resetting and freeing remain.
    Failed,
    /// Terminated.
    Terminated,
}

/// An instance's whole state, as `fmi2GetFMUstate` saves it: the simulation's [`Snapshot`]
/// (none before initialisation ends), the values the importer set, the inputs last applied,
/// the experiment and the life-cycle phase (FMI 2.0 sec. 2.1.8; FMI 3.0 sec. 2.2.6.4).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Saved {
    /// The token of the FMU it was taken from.
    token: String,
    /// The simulation's snapshot, as bytes ([`Snapshot::to_bytes`]).
    snapshot: Option<Vec<u8>>,
    set: Vec<f64>,
    applied: Vec<Option<f64>>,
    start: f64,
    stop: Option<f64>,
    phase: Phase,
}

impl Saved {
    /// The state as bytes, for `fmi2SerializeFMUstate`.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        postcard::to_stdvec(self).unwrap_or_default()
    }

    /// The state from [`Saved::to_bytes`].
    ///
    /// # Errors
    /// Bytes that are not a saved state of a clunk FMU.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, Error> {
        postcard::from_bytes(bytes).map_err(|e| Error::NotAState { why: e.to_string() })
    }
}

/// An FMU instance.
pub struct Instance {
    /// The model file's JSON, as the FMU carries it.
    base: Value,
    /// The model file's model, validated once: the experiment's model when no parameter
    /// changes it.
    valid: Valid,
    /// The token of its model description ([`fmu::token`]).
    token: String,
    /// Its variables, in value-reference order from 1.
    vars: Vec<Variable>,
    /// The current value of each variable that the importer sets (parameters, inputs).
    set: Vec<f64>,
    /// The inputs as last handed to the simulation, per input variable.
    applied: Vec<Option<f64>>,
    /// The FMU time of the simulation's t = 0 (s).
    start: f64,
    /// The stop time the importer gave, if it did (s).
    stop: Option<f64>,
    sim: Option<Simulation>,
    /// The element columns at the state, refreshed after each step.
    values: Vec<f64>,
    /// The drives' reaction torques at the state, refreshed with them.
    drives: Vec<f64>,
    phase: Phase,
    /// The model's name, for messages.
    name: String,
}

impl Instance {
    /// The instance of the FMU whose resources are at `location` (an importer's resource
    /// location, [`resource_path`]), checked against the `token` the importer read from the
    /// model description (`what` names it: `GUID` or `instantiation token`).
    ///
    /// # Errors
    /// What is missing or wrong, naming the file; a token that is not this model's.
    pub fn open(location: &str, token: &str, what: &'static str) -> Result<Self, Error> {
        let instance = Self::new(&resource_path(location)?)?;
        if token != instance.token {
            return Err(Error::Token {
                model: instance.name,
                what,
                found: token.to_owned(),
                expected: instance.token,
            });
        }
        Ok(instance)
    }

    /// Reads the FMU's model and interface from its `resources` folder.
    ///
    /// # Errors
    /// What is missing or wrong, naming the file.
    pub fn new(resources: &Path) -> Result<Self, Error> {
        let read = |file: &str| {
            let path = resources.join(file);
            std::fs::read_to_string(&path).map_err(|source| Error::Read { path, source })
        };
        let text = read("model.json")?;
        let source = resources.join("model.json").display().to_string();
        let model = Model::from_json(&text, &source).map_err(drivetrain::Error::from)?;
        let valid = Valid::new(model, &source).map_err(drivetrain::Error::from)?;
        let interface: Interface =
            serde_json::from_str(&read("fmu.json")?).map_err(|source| Error::Interface {
                path: resources.join("fmu.json"),
                source,
            })?;
        let Unit {
            variables: vars,
            json: base,
            token,
        } = Unit::new(&valid, &interface).map_err(Error::Variables)?;
        let set = vars.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        let applied = vec![None; vars.len()];
        Ok(Self {
            name: valid.name.clone(),
            valid,
            base,
            token,
            vars,
            set,
            applied,
            start: 0.0,
            stop: None,
            sim: None,
            values: Vec::new(),
            drives: Vec::new(),
            phase: Phase::Instantiated,
        })
    }

    /// The experiment: the FMU time of t = 0 and the stop time, if given (s).
    pub fn setup(&mut self, start: f64, stop: Option<f64>) {
        self.start = start;
        self.stop = stop;
    }

    /// Enters initialisation mode.
    pub fn enter_initialization(&mut self) {
        self.phase = Phase::Initializing;
    }

    /// Leaves initialisation mode: the model with its parameters as set is validated,
    /// assembled and started, and the inputs applied.
    ///
    /// # Errors
    /// The model's issues with the parameters set (each with its path), or why it cannot start.
    pub fn exit_initialization(&mut self) -> Result<(), Error> {
        let sim = self.build(&self.set, self.start, self.stop)?;
        self.sim = Some(sim);
        self.apply_inputs()?;
        self.refresh();
        self.phase = Phase::Stepping;
        Ok(())
    }

    /// The simulation of the model with the parameters `set` over the experiment from `start`
    /// to `stop` (FMU time, s), at its initial state.
    fn build(&self, set: &[f64], start: f64, stop: Option<f64>) -> Result<Simulation, Error> {
        let source = format!("{} (FMU)", self.name);
        let unchanged = self.vars.iter().zip(set).all(|(v, &x)| {
            !matches!(v.source, Source::Parameter(_))
                || v.start.is_some_and(|s| s.to_bits() == x.to_bits())
        });
        if unchanged && stop.is_none_or(|stop| stop - start == self.valid.solver.t_end) {
            // The file's model as it is: validated when the instance was made.
            return Ok(Simulation::of(self.valid.clone(), &source)?);
        }
        let model = self.experiment_model(set, start, stop)?;
        Ok(Simulation::with_source(model, &source)?)
    }

    /// The model file's model with the parameters `set`, over the experiment from `start` to
    /// `stop` (FMU time, s).
    fn experiment_model(&self, set: &[f64], start: f64, stop: Option<f64>) -> Result<Model, Error> {
        let source = format!("{} (FMU)", self.name);
        let mut json = self.base.clone();
        for (v, &x) in self.vars.iter().zip(set) {
            if let Source::Parameter(path) = &v.source {
                path.set(&mut json, x).map_err(|e| match e {
                    analysis::Failure::Path { param, why } => Error::Parameter { param, why },
                    other => Error::Variables(other),
                })?;
            }
        }
        let mut model =
            Model::from_json(&json.to_string(), &source).map_err(drivetrain::Error::from)?;
        if let Some(stop) = stop {
            model.solver.t_end = stop - start;
        }
        Ok(model)
    }

    /// Sets the tunable parameter `k` to `x` while the model runs: the running simulation
    /// goes on with it from its state ([`Simulation::retune`]).
    fn tune(&mut self, k: usize, x: f64) -> Result<(), Error> {
        if self.set[k].to_bits() == x.to_bits() {
            return Ok(());
        }
        let mut next = self.set.clone();
        next[k] = x;
        let model = self.experiment_model(&next, self.start, self.stop)?;
        let source = format!("{} (FMU)", self.name);
        let valid = Valid::new(model, &source).map_err(drivetrain::Error::from)?;
        let sim = self.sim.as_mut().expect("running");
        sim.retune(valid).map_err(|source| Error::Retune {
            name: self.vars[k].name.clone(),
            source,
        })?;
        self.set[k] = x;
        self.refresh();
        Ok(())
    }

    /// Hands the inputs that changed since the last step to the simulation (the acceleration
    /// restarts from them; an unchanged input is left alone, so that a run with constant
    /// inputs is the run of the same loads in the file).
    fn apply_inputs(&mut self) -> Result<(), Error> {
        let Some(sim) = self.sim.as_mut() else {
            return Ok(());
        };
        for (k, v) in self.vars.iter().enumerate() {
            if let Source::Input(dof) = v.source {
                let x = self.set[k];
                // An input at zero before any was applied is the file's loads alone.
                let before = self.applied[k].unwrap_or(0.0);
                if before != x {
                    sim.set_input(dof, x).map_err(|source| Error::Run {
                        model: self.name.clone(),
                        at: None,
                        source,
                    })?;
                }
                self.applied[k] = Some(x);
            }
        }
        Ok(())
    }

    fn refresh(&mut self) {
        self.values.clear();
        self.drives.clear();
        if let Some(sim) = &self.sim {
            let (system, state) = (sim.system(), sim.state());
            let values = &mut self.values;
            system.element_values(&state, &mut |x| values.push(x));
            self.drives.resize(system.drive_names().len(), 0.0);
            let mut p = vec![0.0; state.u.len()];
            system.drive_torques(&state, &mut p, &mut self.drives);
        }
    }

    fn variable(&self, reference: u32) -> Result<(usize, &Variable), Error> {
        let k = (reference as usize).wrapping_sub(1);
        self.vars
            .get(k)
            .map(|v| (k, v))
            .ok_or(Error::Reference { reference })
    }

    /// The value of variable `reference`.
    ///
    /// # Errors
    /// An unknown reference.
    pub fn get(&self, reference: u32) -> Result<f64, Error> {
        let (k, v) = self.variable(reference)?;
        let Some(sim) = &self.sim else {
            // Before initialisation ends, what was set (or the file's) and zero outputs.
            return Ok(self.set[k]);
        };
        let state = sim.state();
        Ok(match &v.source {
            Source::Dof { dof, q } => [state.u, state.v, state.a][*q][*dof],
            Source::Element(column) => self.values[*column],
            Source::Drive(d) => self.drives[*d],
            // The impact report starts with the first step.
            Source::Report { mesh, total } => sim.report().get(*mesh).map_or(0.0, |m| total.of(m)),
            Source::Input(_) | Source::Parameter(_) => self.set[k],
        })
    }

    /// Whether variable `reference` holds integers.
    ///
    /// # Errors
    /// An unknown reference.
    pub fn is_integer(&self, reference: u32) -> Result<bool, Error> {
        Ok(self.variable(reference)?.1.integer)
    }

    /// Sets variable `reference` to `x`: an input at any time, a fixed parameter only before
    /// initialisation ends, a tunable one also between communication steps (the run goes on
    /// with it).
    ///
    /// # Errors
    /// An unknown reference, an output, a parameter once running, a value that is not finite.
    pub fn set(&mut self, reference: u32, x: f64) -> Result<(), Error> {
        let phase = self.phase;
        let (k, v) = self.variable(reference)?;
        let name = v.name.clone();
        if !x.is_finite() {
            return Err(Error::NotFinite { name, value: x });
        }
        match v.causality {
            Causality::Output => return Err(Error::Output { name }),
            Causality::Parameter if phase == Phase::Stepping && v.tunable => {
                return self.tune(k, x);
            }
            Causality::Parameter if !matches!(phase, Phase::Instantiated | Phase::Initializing) => {
                return Err(Error::Fixed { name });
            }
            _ => {}
        }
        self.set[k] = x;
        Ok(())
    }

    /// The FMU time of the state (s).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.start + self.sim.as_ref().map_or(0.0, |s| s.state().t)
    }

    /// Advances from FMU time `t` by `h` (s) with the model's own steps inside, the inputs
    /// held over the step.
    ///
    /// # Errors
    /// A step asked for out of order or past the end, or a failed run (the instance is then
    /// failed).
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        let model = self.name.clone();
        if self.phase != Phase::Stepping {
            return Err(Error::NotRunning { model });
        }
        let now = self.time();
        if !(h > 0.0 && h.is_finite()) || (t - now).abs() > 1e-9 * h.max(1e-300) + 1e-12 * now.abs()
        {
            return Err(Error::StepOrder { model, t, h, now });
        }
        if let Err(e) = self.apply_inputs() {
            self.phase = Phase::Failed;
            return Err(e);
        }
        let sim = self.sim.as_mut().expect("running");
        let target = t + h - self.start;
        let t_end = sim.model().solver.t_end;
        // A last step that rounds past the end lands on it.
        let target = if target > t_end && target <= t_end * (1.0 + 1e-9) {
            t_end
        } else {
            target
        };
        let done = sim.advance_to(target);
        self.refresh();
        done.map_err(|source| {
            self.phase = Phase::Failed;
            let at = match source {
                drivetrain::RunError::Time { .. } => None,
                _ => Some(self.time()),
            };
            Error::Run { model, at, source }
        })
    }

    /// The instance's whole state, to be set again by [`Instance::load`].
    #[must_use]
    pub fn save(&self) -> Saved {
        Saved {
            token: self.token.clone(),
            snapshot: self.sim.as_ref().map(|s| s.snapshot().to_bytes()),
            set: self.set.clone(),
            applied: self.applied.clone(),
            start: self.start,
            stop: self.stop,
            phase: self.phase,
        }
    }

    /// Goes back to a state that [`Instance::save`] took, from this instance or another of the
    /// same FMU (a deserialized one): stepping on from it gives the numbers stepping on from
    /// the saved point gave, to the bit. A simulation with other parameters than the state's
    /// is built anew from the state's.
    ///
    /// # Errors
    /// A state of another FMU, or one whose simulation cannot be restored (the message says
    /// why); the instance is then unchanged.
    pub fn load(&mut self, saved: &Saved) -> Result<(), Error> {
        let model = || self.name.clone();
        if saved.token != self.token {
            return Err(Error::ForeignState {
                model: model(),
                found: saved.token.clone(),
                expected: self.token.clone(),
            });
        }
        let sim = match &saved.snapshot {
            None => None,
            Some(bytes) => {
                let snapshot = Snapshot::from_bytes(bytes).map_err(|source| Error::Restore {
                    model: model(),
                    source,
                })?;
                let same = self.sim.as_ref().is_some_and(|s| {
                    self.set == saved.set
                        && self.start == saved.start
                        && self.stop == saved.stop
                        && s.model().name == snapshot.model_name()
                });
                let restored = if same {
                    // The running simulation goes back; on a refusal it is left as it was.
                    let sim = self.sim.as_mut().expect("checked above");
                    sim.restore(&snapshot).map(|()| None)
                } else {
                    let mut sim = self.build(&saved.set, saved.start, saved.stop)?;
                    sim.restore(&snapshot).map(|()| Some(sim))
                };
                match restored {
                    Ok(Some(built)) => Some(built),
                    Ok(None) => self.sim.take(),
                    Err(source) => {
                        return Err(Error::Restore {
                            model: self.name.clone(),
                            source,
                        });
                    }
                }
            }
        };
        self.sim = sim;
        self.set.clone_from(&saved.set);
        self.applied.clone_from(&saved.applied);
        self.start = saved.start;
        self.stop = saved.stop;
        self.phase = saved.phase;
        self.refresh();
        Ok(())
    }

    /// Ends the run.
    pub fn terminate(&mut self) {
        self.phase = Phase::Terminated;
    }

    /// Back to the state after instantiation: parameters and inputs at their start values,
    /// no simulation.
    pub fn reset(&mut self) {
        self.set = self.vars.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        self.applied = vec![None; self.vars.len()];
        self.sim = None;
        self.values.clear();
        self.drives.clear();
        self.start = 0.0;
        self.stop = None;
        self.phase = Phase::Instantiated;
    }
}
