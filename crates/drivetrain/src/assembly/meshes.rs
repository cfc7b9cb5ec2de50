//! The meshes seen from outside the step: their readings, deflections and event owners.

use integrator::State;
use nonlin::Contact;

use super::Drivetrain;
use crate::elements::{Element, MeshReading};

impl Drivetrain {
    /// The state of mesh `m` at `state`, on its regime: at a located event the contact state
    /// is the one switched to, whatever round-off says of `|delta| - b`.
    ///
    /// # Panics
    /// If `m` is not a mesh index or the state is not of this system.
    #[must_use]
    pub fn mesh(&self, m: usize, state: &State<'_>) -> MeshReading {
        let set = &self.elements.meshes;
        let local = set.local(m, &state.at(), state.u, state.v);
        set.items[m].read(&local, state.u, state.v)
    }

    /// The state of mesh `m` at `t`, `u`, `v` with its contact state from the sign of
    /// `|delta - e| - b`: for states that carry no regime (an independent solver's).
    ///
    /// # Panics
    /// If `m` is not a mesh index.
    #[must_use]
    pub fn mesh_by_delta(&self, m: usize, t: f64, u: &[f64], v: &[f64]) -> MeshReading {
        let e = &self.elements.meshes.items[m];
        let driver = e.gears()[0].0;
        let local = crate::elements::Local {
            t,
            regime: &[],
            history: &[],
            angle: u[driver],
            angle_rate: v[driver],
        };
        e.read(&local, u, v)
    }

    /// The deflection `delta` of mesh `m` along its line of action at `u` (m), seed eq. 8.
    ///
    /// # Panics
    /// If `m` is not a mesh index.
    #[must_use]
    pub fn delta(&self, m: usize, u: &[f64]) -> f64 {
        self.elements.meshes.items[m].coordinate().of(u)
    }

    /// The mesh and flank of event function `event`
    /// ([`Residual::events`](integrator::Residual::events)), if a mesh owns it: the drive
    /// flank (`Contact::Positive`), then the back flank.
    #[must_use]
    pub fn event_owner(&self, event: usize) -> Option<(usize, Contact)> {
        let set = &self.elements.meshes;
        let m = (0..set.items.len()).position(|m| set.events(m).contains(&event))?;
        let flank = if event == set.events(m).start {
            Contact::Positive
        } else {
            Contact::Negative
        };
        Some((m, flank))
    }

    /// Whether mesh `m` is in its clearance on `state`'s regime and transmits nothing there
    /// (a clearance ratio `alpha` of 0: neither stiffness nor damping inside the clearance),
    /// so that its reading would show no force: what an observer that books forces and
    /// contact changes can skip, without reading the mesh's motion.
    ///
    /// # Panics
    /// If `m` is not a mesh index.
    #[must_use]
    pub fn mesh_quiet(&self, m: usize, state: &State<'_>) -> bool {
        let set = &self.elements.meshes;
        state
            .regime
            .get(set.events(m))
            .is_some_and(|regime| set.items[m].quiet_on(regime))
    }
}
