//! What an observer keeps of the integrator's last step, so that the next step can start from
//! the forces the last one ended on.

use integrator::{State, Substep};

/// When the last integrator step ended, and whether the forces evaluated there still hold at
/// the start of the next (`carry`).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct LastStep {
    t: f64,
    carry: bool,
}

impl LastStep {
    /// Starts at `state`; nothing is carried.
    pub(crate) fn reset(&mut self, state: &State<'_>) {
        self.t = state.t;
        self.carry = false;
    }

    /// Whether `step` starts where the last one ended with nothing changed in between, so
    /// that the forces at the last end are those at its start.
    pub(crate) fn continues(&self, step: &Substep<'_>) -> bool {
        self.carry && step.start.t == self.t
    }

    /// Moves to the end of `step`; `carry`: the forces evaluated there hold for the next start.
    pub(crate) fn advance(&mut self, step: &Substep<'_>, carry: bool) {
        self.t = step.end.t;
        self.carry = carry;
    }

    /// Something changed the forces at this point (a contact event switched the damping).
    pub(crate) fn drop_carry(&mut self) {
        self.carry = false;
    }
}
