//! A whole run in parts: the standard observers that a checkpoint reads between two parts,
//! and where a part of a grid run ends.

use integrator::{Observer, TimeGrid};

use super::Simulation;
use crate::{
    Checkpoint, Drivetrain, EnergyWriter, HistoryWriter, MeshMonitor, RunError, Sink, Written,
};

/// The standard observers of a whole run, which a checkpoint reads between its parts.
pub(super) struct RunParts<'r, S: Sink, E: Sink> {
    pub(super) energy: &'r mut EnergyWriter<E>,
    pub(super) monitor: &'r mut MeshMonitor,
    pub(super) csv: &'r mut Option<HistoryWriter<S>>,
}

impl<S: Sink, E: Sink> RunParts<'_, S, E> {
    /// The observers, in the order they see every call: the energy account, the impact
    /// monitor, the time history.
    pub(super) fn observers(&mut self) -> impl Observer<Drivetrain> + '_ {
        (&mut *self.energy, (&mut *self.monitor, &mut *self.csv))
    }

    /// The checkpoint of `sim` at this point, its sinks flushed first.
    pub(super) fn checkpoint(&mut self, sim: &Simulation) -> Result<Checkpoint, RunError> {
        if let Some(csv) = self.csv.as_mut() {
            csv.flush().map_err(|source| RunError::Write {
                what: "time history",
                source,
            })?;
        }
        self.energy.flush().map_err(|source| RunError::Write {
            what: "energy account",
            source,
        })?;
        let (history, last_t) = self.csv.as_ref().map_or((0, None), HistoryWriter::written);
        let written = Written {
            history,
            energy: self.energy.written(),
            last_t,
        };
        Ok(Checkpoint {
            snapshot: sim.snapshot_with(self.energy.ledger(), self.monitor, written),
            records: self.monitor.records(),
        })
    }
}

/// The first grid point after `k` at or after time `pause`, or the last.
pub(super) fn grid_point_at(grid: &TimeGrid, k: u64, pause: f64) -> u64 {
    let steps = grid.steps();
    if !pause.is_finite() || k + 1 >= steps {
        return steps;
    }
    let guess = ((pause - grid.time(0)) / grid.dt()).ceil();
    let mut to = if guess >= steps as f64 {
        steps
    } else {
        (guess.max(0.0) as u64).clamp(k + 1, steps)
    };
    while to < steps && grid.time(to) < pause {
        to += 1;
    }
    while to > k + 1 && grid.time(to - 1) >= pause {
        to -= 1;
    }
    to
}
