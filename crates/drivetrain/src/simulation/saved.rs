//! A simulation's saved state: its snapshot and checkpoint, restoring them, and a
//! continuation's start from another simulation's end.

use integrator::State;

use super::Simulation;
use crate::Drivetrain;
use crate::snapshot::{Parts, Progress, model_hash};
use crate::{Checkpoint, EnergyLedger, MeshMonitor, MeshRecord, Snapshot, SnapshotError, Written};

impl Simulation {
    /// The model's hash as instantiated, which snapshots carry.
    fn hash(&self) -> u64 {
        model_hash(&self.model, &self.hash)
    }

    /// The whole state of the run at this point (see [`Snapshot`]): between two calls of
    /// [`Simulation::advance_to`], before a run, or after it.
    #[must_use]
    pub fn snapshot(&self) -> Snapshot {
        self.snapshot_with(&self.ledger, &self.monitor, self.written)
    }

    pub(super) fn snapshot_with(
        &self,
        ledger: &EnergyLedger,
        monitor: &MeshMonitor,
        w: Written,
    ) -> Snapshot {
        let parts = Parts {
            stepper: self.stepper.snapshot(),
            progress: self.progress,
            ledger: ledger.clone(),
            monitor: monitor.state(),
            inputs: self.stepper.system().inputs(),
            written: w,
        };
        Snapshot::new(&self.model, self.hash(), parts)
    }

    /// The snapshot and the impact report's lists up to it: what a checkpoint file holds.
    #[must_use]
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            snapshot: self.snapshot(),
            records: self.monitor.records(),
        }
    }

    /// Goes back to `snapshot`, taken from this simulation or another of the same model:
    /// advancing or running on from here gives the same numbers, to the bit, as the run it
    /// was taken from. The impact report's lists of episodes and contact changes keep what
    /// this simulation recorded before the snapshot's point (all of them when the snapshot is
    /// of its own past; [`Simulation::restore_checkpoint`] brings another run's).
    ///
    /// # Errors
    /// [`SnapshotError::Model`] for a snapshot of another model (or the same file with other
    /// numbers), [`SnapshotError::Mismatch`] when it does not fit the system; the simulation
    /// is then unchanged.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<(), SnapshotError> {
        self.restore_parts(snapshot, None)
    }

    /// As [`Simulation::restore`], with the impact report's lists from the checkpoint: the
    /// report then covers the whole run from t = 0.
    ///
    /// # Errors
    /// As [`Simulation::restore`].
    pub fn restore_checkpoint(&mut self, checkpoint: &Checkpoint) -> Result<(), SnapshotError> {
        self.restore_parts(&checkpoint.snapshot, Some(&checkpoint.records))
    }

    fn restore_parts(
        &mut self,
        s: &Snapshot,
        records: Option<&[MeshRecord]>,
    ) -> Result<(), SnapshotError> {
        s.check_model(&self.model.name, self.hash())?;
        let mismatch = |why: String| SnapshotError::Mismatch { why };
        match (s.progress, self.grid) {
            (Progress::Grid(k), Some(grid)) if k > grid.steps() => {
                return Err(mismatch(format!(
                    "it is past grid point {k} of {}",
                    grid.steps()
                )));
            }
            (Progress::Grid(_), None) => {
                return Err(mismatch("it is of a fixed-step run".to_owned()));
            }
            (Progress::Adaptive(_), Some(_)) => {
                return Err(mismatch("it is of an adaptive run".to_owned()));
            }
            _ => {}
        }
        // Everything that can refuse is checked before anything changes; the monitor's own
        // lists are then cut in place, not copied.
        s.monitor.check(records)?;
        // The inputs go through the system first: the stepper's restore then sets what it
        // knows of the state, untouched by anything after it.
        let inputs = self.stepper.system().inputs();
        self.stepper.system_mut().set_inputs(&s.inputs)?;
        if let Err(e) = self.stepper.restore(&s.stepper) {
            let _ = self.stepper.system_mut().set_inputs(&inputs);
            return Err(mismatch(e.to_string()));
        }
        self.monitor.restore(&s.monitor, records)?;
        self.ledger = s.ledger.clone();
        self.progress = s.progress;
        self.written = s.written;
        Ok(())
    }

    /// Starts this simulation, not yet run, from the state `from` has reached (the last point
    /// of a continuation: the same model at another frequency, speed or parameter value,
    /// perhaps with another step): its displacements, velocities, regime and every element's
    /// history, re-anchored where this model's numbers differ so that forces are continuous
    /// ([`Drivetrain::carry_history`]); the acceleration is made consistent with this model's
    /// forces at its start time.
    ///
    /// # Errors
    /// [`SnapshotError::Mismatch`] for a drivetrain of another structure, or a state this one
    /// cannot start from.
    ///
    /// # Panics
    /// If this simulation has already been run or advanced.
    pub fn continue_from(&mut self, from: &Simulation) -> Result<(), SnapshotError> {
        self.continue_turned(from, &[])
    }

    /// [`Simulation::continue_from`] with every displacement `u_i` of `from`'s state moved by
    /// `turn[i]` (rad or m; none when `turn` is empty): a rigid rotation, which moves no
    /// element's deflection, that brings the state to where this model's drives start (a
    /// ramp that goes on from the steady state a constant speed settled on, its angles
    /// turned back by whole cycles of the excitation).
    ///
    /// # Errors
    /// As [`Simulation::continue_from`].
    ///
    /// # Panics
    /// If this simulation has already been run or advanced, or `turn` is neither empty nor
    /// one entry per DOF.
    pub fn continue_turned(
        &mut self,
        from: &Simulation,
        turn: &[f64],
    ) -> Result<(), SnapshotError> {
        assert_eq!(
            self.progress,
            Progress::Fresh,
            "a continuation starts a simulation"
        );
        let mismatch = |why: String| SnapshotError::Mismatch { why };
        let s = from.state();
        let mut u = s.u.to_vec();
        if !turn.is_empty() {
            assert_eq!(turn.len(), u.len(), "one turn per DOF");
            for (x, d) in u.iter_mut().zip(turn) {
                *x += d;
            }
        }
        let mut history = s.history.to_vec();
        self.stepper
            .system()
            .carry_history(from.system(), &u, &mut history)?;
        let t = self.stepper.state().t;
        let carried = State {
            u: &u,
            history: &history,
            ..s
        };
        self.stepper
            .set_state(t, &carried)
            .map_err(|e| mismatch(e.to_string()))
    }

    /// Goes on, between two steps, with `valid`: this simulation's model with other values of
    /// its tunable numbers (a friction level, a clutch's hysteresis, a load's level:
    /// [`crate::Parameter::tunable`]), as an FMU's master changes them between communication
    /// steps. The run keeps its time, steps, grid, impact report and inputs; every element's
    /// history is carried to the new numbers with its force continuous
    /// ([`Drivetrain::carry_history`]), the acceleration is made consistent with the new
    /// forces (as at a load breakpoint), and the stored energy that the change adds or takes
    /// (a slider's bond that follows its level) is booked as work done on the system, so
    /// that the energy balance stays closed.
    ///
    /// # Errors
    /// [`SnapshotError::Mismatch`] naming a fixed number that differs, another structure or
    /// other solver settings; the simulation is then left as it was.
    pub fn retune(&mut self, valid: crate::Valid) -> Result<(), SnapshotError> {
        let mismatch = |why: String| SnapshotError::Mismatch { why };
        let (old, new) = (self.model.parameters(), valid.parameters());
        let fixed = old.iter().zip(&new).find(|(a, b)| {
            a.path == b.path && a.value.to_bits() != b.value.to_bits() && !a.tunable
        });
        if let Some((a, _)) = fixed {
            return Err(mismatch(format!(
                "{} is fixed: it cannot change while the model runs",
                a.path
            )));
        }
        if !self.model.differs_in_tunables_only(&valid) {
            return Err(mismatch(
                "the model's structure, a fixed setting or its solver changed: only tunable \
                 numbers may change while the model runs"
                    .into(),
            ));
        }
        let mut system = Drivetrain::of(&valid).map_err(|issues| {
            let issues: Vec<String> = issues.iter().map(ToString::to_string).collect();
            mismatch(issues.join("; "))
        })?;
        let current = self.stepper.system();
        system.set_inputs(&current.inputs())?;
        let s = self.stepper.state();
        let before = current.elastic_energy(&s);
        let mut carried = s.to_owned_state();
        system.carry_history(current, s.u, &mut carried.history)?;
        let jump = system.elastic_energy(&carried.view()) - before;
        self.stepper
            .replace_system(system, &carried.view())
            .map_err(|e| mismatch(e.to_string()))?;
        self.ledger.retuned(jump);
        self.ledger
            .settle(self.stepper.system(), &self.stepper.state());
        self.model = valid.into_model();
        self.hash = std::sync::OnceLock::new();
        self.stability = None;
        Ok(())
    }
}
