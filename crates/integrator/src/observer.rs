//! Sinks that watch an integration as it runs.

use std::ops::ControlFlow;

use crate::{Side, State};

/// Why [`crate::Stepper::run`] returned without error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunEnd {
    /// The end time was reached.
    Finished,
    /// An observer asked to stop at the given grid point.
    Stopped {
        /// Index of the last grid point reached.
        step: u64,
    },
}

/// What a run does, told to observers before its first step, so that none has to be told by
/// hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// The start time (s).
    pub t0: f64,
    /// The end time (s): the last point observed is there.
    pub t_end: f64,
    /// Whether events are located ([`crate::Events::locate`]).
    pub located: bool,
    /// Whether steps are adaptive (else a fixed grid).
    pub adaptive: bool,
}

/// One committed integrator step, as [`Observer::substep`] sees it.
#[derive(Clone, Copy, Debug)]
pub struct Substep<'a> {
    /// The state the step started from, with the regime the forces followed there (the
    /// step's frozen regime when events are located).
    pub start: State<'a>,
    /// The side of the end time on which the step balanced the load: [`Side::Before`] when
    /// it ends on a load breakpoint (the force just before the jump), else [`Side::After`].
    pub side: Side,
    /// The state the step reached, with the regime the forces follow there (when events are
    /// located, the step's frozen regime: a switch at its end comes after, as an
    /// [`Observer::event`]).
    pub end: State<'a>,
    /// The external force `F` at the end, on `side`, as the step balanced it: what an observer
    /// that books the loads' work needs, without evaluating the loads again.
    pub load: &'a [f64],
}

/// A located sign change of an event function ([`crate::Residual::events`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Event {
    /// Which event function.
    pub index: usize,
    /// Whether its branch became active (`g` turned positive) or inactive.
    pub rising: bool,
}

/// Receives the initial state and every accepted step of a run; returning
/// `ControlFlow::Break(())` stops the run after that step. Both methods default to doing nothing.
pub trait Observer<R: ?Sized> {
    /// Called once with what the run does and its initial state (step 0), after the initial
    /// acceleration is known.
    fn initial(&mut self, system: &R, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        let _ = (system, run, state);
        ControlFlow::Continue(())
    }

    /// Called at each grid point `step = 1..=steps` once the state has reached it.
    fn step(&mut self, system: &R, step: u64, state: &State<'_>) -> ControlFlow<()> {
        let _ = (system, step, state);
        ControlFlow::Continue(())
    }

    /// Called after every step the integrator commits, before [`Observer::step`] or
    /// [`Observer::event`] report the point it reached: grid steps, and also the landings on
    /// load breakpoints and events and the halves of a retried step, which no other method
    /// sees. For accounting that must follow the integrator exactly, such as an energy
    /// balance.
    fn substep(&mut self, system: &R, step: &Substep<'_>) {
        let _ = (system, step);
    }

    /// Called at each located event, with the state there on the new regime (`state.regime`
    /// already switched, the acceleration restarted). Breaking stops the run at the next grid
    /// point.
    fn event(&mut self, system: &R, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        let _ = (system, event, state);
        ControlFlow::Continue(())
    }
}

/// The observer that watches nothing.
impl<R: ?Sized> Observer<R> for () {}

impl<R: ?Sized, O: Observer<R> + ?Sized> Observer<R> for &mut O {
    fn initial(&mut self, system: &R, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        (**self).initial(system, run, state)
    }
    fn step(&mut self, system: &R, step: u64, state: &State<'_>) -> ControlFlow<()> {
        (**self).step(system, step, state)
    }
    fn substep(&mut self, system: &R, step: &Substep<'_>) {
        (**self).substep(system, step);
    }
    fn event(&mut self, system: &R, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        (**self).event(system, event, state)
    }
}

/// An observer that may be absent: `None` watches nothing.
impl<R: ?Sized, O: Observer<R>> Observer<R> for Option<O> {
    fn initial(&mut self, system: &R, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.as_mut()
            .map_or(ControlFlow::Continue(()), |o| o.initial(system, run, state))
    }
    fn step(&mut self, system: &R, step: u64, state: &State<'_>) -> ControlFlow<()> {
        self.as_mut()
            .map_or(ControlFlow::Continue(()), |o| o.step(system, step, state))
    }
    fn substep(&mut self, system: &R, step: &Substep<'_>) {
        if let Some(o) = self {
            o.substep(system, step);
        }
    }
    fn event(&mut self, system: &R, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.as_mut()
            .map_or(ControlFlow::Continue(()), |o| o.event(system, event, state))
    }
}

/// Two observers watching the same run; the run stops when either asks.
impl<R: ?Sized, A: Observer<R>, B: Observer<R>> Observer<R> for (A, B) {
    fn initial(&mut self, system: &R, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        let a = self.0.initial(system, run, state);
        let b = self.1.initial(system, run, state);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
    fn step(&mut self, system: &R, step: u64, state: &State<'_>) -> ControlFlow<()> {
        let a = self.0.step(system, step, state);
        let b = self.1.step(system, step, state);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
    fn substep(&mut self, system: &R, step: &Substep<'_>) {
        self.0.substep(system, step);
        self.1.substep(system, step);
    }
    fn event(&mut self, system: &R, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        let a = self.0.event(system, event, state);
        let b = self.1.event(system, event, state);
        if a.is_break() || b.is_break() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// Records every observed state in memory: times, and displacements, velocities and
/// accelerations as rows of `dim` values. For studies and tests; long runs should stream instead.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    /// Times of the recorded points.
    pub t: Vec<f64>,
    /// Displacements, `dim` per point.
    pub u: Vec<f64>,
    /// Velocities, `dim` per point.
    pub v: Vec<f64>,
    /// Accelerations, `dim` per point.
    pub a: Vec<f64>,
    /// Active branches, one flag per event function per point.
    pub regime: Vec<bool>,
    /// History variables, the system's count per point.
    pub history: Vec<f64>,
}

impl History {
    /// An empty history.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of recorded points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The number of DOFs per point (0 when empty).
    #[must_use]
    pub fn dim(&self) -> usize {
        self.u.len().checked_div(self.t.len()).unwrap_or(0)
    }

    /// The state of point `k`.
    ///
    /// # Panics
    /// If `k >= self.len()`.
    #[must_use]
    pub fn state(&self, k: usize) -> State<'_> {
        let n = self.dim();
        let r = k * n..(k + 1) * n;
        let ne = self.regime.len().checked_div(self.t.len()).unwrap_or(0);
        let nh = self.history.len().checked_div(self.t.len()).unwrap_or(0);
        State {
            t: self.t[k],
            u: &self.u[r.clone()],
            v: &self.v[r.clone()],
            a: &self.a[r],
            regime: &self.regime[k * ne..(k + 1) * ne],
            history: &self.history[k * nh..(k + 1) * nh],
        }
    }

    /// One DOF's displacement over time.
    pub fn displacement(&self, dof: usize) -> impl Iterator<Item = f64> + '_ {
        let n = self.dim();
        self.u.iter().skip(dof).step_by(n.max(1)).copied()
    }

    fn push(&mut self, state: &State<'_>) {
        self.t.push(state.t);
        self.u.extend_from_slice(state.u);
        self.v.extend_from_slice(state.v);
        self.a.extend_from_slice(state.a);
        self.regime.extend_from_slice(state.regime);
        self.history.extend_from_slice(state.history);
    }
}

impl<R: ?Sized> Observer<R> for History {
    fn initial(&mut self, _system: &R, _run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.push(state);
        ControlFlow::Continue(())
    }
    fn step(&mut self, _system: &R, _step: u64, state: &State<'_>) -> ControlFlow<()> {
        self.push(state);
        ControlFlow::Continue(())
    }
}
