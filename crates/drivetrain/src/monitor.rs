//! Watching the meshes during a run: contact changes, impacts, peak forces.

use std::ops::ControlFlow;

use integrator::{Event, Observer, State};
use nonlin::Contact;
use serde::Serialize;

use crate::Drivetrain;

/// A change of a mesh's contact state: at the located crossing when the integrator locates
/// events, else at the first grid point in the new state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContactChange {
    /// Time of the change (s).
    pub t: f64,
    /// State before (-1, 0, +1).
    pub from: i8,
    /// State after.
    pub to: i8,
    /// Mesh relative velocity there (m/s).
    pub delta_dot: f64,
}

/// What one mesh did over a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeshSummary {
    /// Mesh name.
    pub name: String,
    /// First time a flank was engaged (s), if ever.
    pub first_contact_time: Option<f64>,
    /// Entries into contact: transitions to +1 or -1 from free flight (0) or from the other
    /// flank (the lash crossed within one step).
    pub impacts: u64,
    /// Largest |mesh force| seen (N).
    pub max_abs_force: f64,
    /// Every contact change, in time order.
    pub contact_changes: Vec<ContactChange>,
}

/// An observer that builds a [`MeshSummary`] for every mesh from the grid points it sees.
#[derive(Clone, Debug, Default)]
pub struct MeshMonitor {
    summaries: Vec<MeshSummary>,
    last: Vec<Contact>,
}

impl MeshMonitor {
    /// A monitor with nothing seen yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The summaries so far, one per mesh in model order.
    #[must_use]
    pub fn summaries(&self) -> &[MeshSummary] {
        &self.summaries
    }

    /// Consumes the monitor, returning its summaries.
    #[must_use]
    pub fn into_summaries(self) -> Vec<MeshSummary> {
        self.summaries
    }

    fn see(&mut self, system: &Drivetrain, state: &State<'_>) {
        for (m, summary) in self.summaries.iter_mut().enumerate() {
            let r = system.mesh_in(m, state.regime, state.u, state.v);
            summary.max_abs_force = summary.max_abs_force.max(r.force.abs());
            if r.contact.is_engaged() && summary.first_contact_time.is_none() {
                summary.first_contact_time = Some(state.t);
            }
            let before = self.last[m];
            if r.contact != before {
                // Entering a flank is an impact, also straight from the other flank: the whole
                // lash was then crossed between two grid points.
                if r.contact.is_engaged() {
                    summary.impacts += 1;
                }
                summary.contact_changes.push(ContactChange {
                    t: state.t,
                    from: before.as_i8(),
                    to: r.contact.as_i8(),
                    delta_dot: r.delta_dot,
                });
                self.last[m] = r.contact;
            }
        }
    }
}

impl Observer<&Drivetrain> for MeshMonitor {
    fn initial(&mut self, system: &&Drivetrain, state: &State<'_>) -> ControlFlow<()> {
        self.summaries = system
            .mesh_names()
            .iter()
            .map(|name| MeshSummary {
                name: name.clone(),
                first_contact_time: None,
                impacts: 0,
                max_abs_force: 0.0,
                contact_changes: Vec::new(),
            })
            .collect();
        self.last = (0..system.mesh_names().len())
            .map(|m| system.mesh_in(m, state.regime, state.u, state.v).contact)
            .collect();
        for (m, s) in self.summaries.iter_mut().enumerate() {
            let r = system.mesh_in(m, state.regime, state.u, state.v);
            s.max_abs_force = r.force.abs();
            if r.contact.is_engaged() {
                s.first_contact_time = Some(state.t);
            }
        }
        ControlFlow::Continue(())
    }

    fn step(&mut self, system: &&Drivetrain, _step: u64, state: &State<'_>) -> ControlFlow<()> {
        self.see(system, state);
        ControlFlow::Continue(())
    }

    fn event(
        &mut self,
        system: &&Drivetrain,
        _event: &Event,
        state: &State<'_>,
    ) -> ControlFlow<()> {
        self.see(system, state);
        ControlFlow::Continue(())
    }
}
