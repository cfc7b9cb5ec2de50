//! Watching the meshes during a run: contact changes, impacts, contact episodes, peak forces.

use std::ops::ControlFlow;

use integrator::{Event, Observer, Run, State, Substep};
use nonlin::Contact;
use serde::Serialize;

use crate::Drivetrain;
use crate::elements::MeshReading;
use crate::last_step::LastStep;

/// A change of a mesh's contact state: at the located crossing when the integrator locates
/// events, else at the first grid point in the new state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ContactChange {
    /// Time of the change (s).
    pub t: f64,
    /// State before (written -1, 0, +1).
    pub from: Contact,
    /// State after.
    pub to: Contact,
    /// Mesh relative velocity there (m/s).
    pub delta_dot: f64,
}

/// One stay of a mesh on one flank, from entering it to leaving it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Episode {
    /// The flank: drive (`Positive`, written +1) or back (`Negative`, -1).
    pub flank: Contact,
    /// Whether it began with an impact (false for contact at the start of the run).
    pub impact: bool,
    /// Entry time (s).
    pub start: f64,
    /// Exit time (s); `None` while still in contact at the end of the run.
    pub end: Option<f64>,
    /// Time on the flank so far (s).
    pub duration: f64,
    /// `delta'` at entry (m/s): the impact velocity along the line of action.
    pub impact_velocity: f64,
    /// `delta'` at exit (m/s), when it left.
    pub rebound_velocity: Option<f64>,
    /// Largest `|F|` during the episode (N).
    pub peak_force: f64,
    /// `integral F dt` over the episode (N s), trapezoidal over every integrator step.
    pub impulse: f64,
}

/// Time spent in each contact state (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StateTimes {
    /// On the back flank (-1).
    pub back_flank: f64,
    /// In the clearance (0).
    pub free: f64,
    /// On the drive flank (+1).
    pub drive_flank: f64,
}

impl StateTimes {
    fn add(&mut self, state: Contact, dt: f64) {
        match state {
            Contact::Negative => self.back_flank += dt,
            Contact::Free => self.free += dt,
            Contact::Positive => self.drive_flank += dt,
        }
    }
}

/// What one mesh did over a run: its impact report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeshSummary {
    /// Mesh name.
    pub name: String,
    /// First time a flank was engaged (s), if ever.
    pub first_contact_time: Option<f64>,
    /// Entries into contact: transitions to +1 or -1 from free flight (0) or from the other
    /// flank (the lash crossed within one step).
    pub impacts: u64,
    /// Impacts onto the drive flank (+1).
    pub drive_impacts: u64,
    /// Impacts onto the back flank (-1): the clunk of a tip-out.
    pub back_impacts: u64,
    /// Exits from contact: transitions from +1 or -1.
    pub separations: u64,
    /// Largest mesh force magnitude `|F|` seen (N).
    pub max_force: f64,
    /// Largest `|delta'|` at an impact (m/s), 0 without impacts.
    pub max_impact_velocity: f64,
    /// When that impact happened (s).
    pub max_impact_time: Option<f64>,
    /// The mesh's effective mass along the line of action (kg),
    /// `1 / (r_driver^2 / J_driver + r_driven^2 / J_driven)`.
    pub effective_mass: f64,
    /// `sum 1/2 m_eff delta'^2` over the impacts (J): the relative kinetic energy brought into
    /// contact.
    pub impact_energy: f64,
    /// Time in each contact state (s).
    pub time_in_state: StateTimes,
    /// Every stay on a flank, in time order.
    pub episodes: Vec<Episode>,
    /// Every contact change, in time order.
    pub contact_changes: Vec<ContactChange>,
}

/// An observer that builds a [`MeshSummary`] for every mesh: contact changes at the grid
/// points and located events it sees, and the episodes' impulse, peak force and the time in
/// each state over every integrator step ([`Observer::substep`]).
#[derive(Clone, Debug)]
pub struct MeshMonitor {
    summaries: Vec<MeshSummary>,
    last: Vec<Contact>,
    /// The end of the last integrator step and its mesh forces, which the next step starts
    /// from unless a contact event came in between.
    step_end: LastStep,
    force: Vec<f64>,
}

impl Default for MeshMonitor {
    fn default() -> Self {
        Self::new()
    }
}

impl MeshMonitor {
    /// A monitor with nothing seen yet; it learns what the run does from the run.
    #[must_use]
    pub fn new() -> Self {
        Self {
            summaries: Vec::new(),
            last: Vec::new(),
            step_end: LastStep::default(),
            force: Vec::new(),
        }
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
        for m in 0..self.summaries.len() {
            let r = system.mesh(m, state);
            let summary = &mut self.summaries[m];
            summary.max_force = summary.max_force.max(r.force.abs());
            if r.contact.is_engaged() && summary.first_contact_time.is_none() {
                summary.first_contact_time = Some(state.t);
            }
            let before = self.last[m];
            if r.contact == before {
                continue;
            }
            if before.is_engaged() {
                summary.separations += 1;
                if let Some(e) = summary.episodes.last_mut().filter(|e| e.end.is_none()) {
                    e.end = Some(state.t);
                    e.duration = state.t - e.start;
                    e.rebound_velocity = Some(r.delta_dot);
                }
            }
            // Entering a flank is an impact, also straight from the other flank: the whole
            // lash was then crossed between two grid points.
            if r.contact.is_engaged() {
                summary.impacts += 1;
                if r.contact == Contact::Positive {
                    summary.drive_impacts += 1;
                } else {
                    summary.back_impacts += 1;
                }
                summary.impact_energy += 0.5 * summary.effective_mass * r.delta_dot * r.delta_dot;
                if r.delta_dot.abs() > summary.max_impact_velocity {
                    summary.max_impact_velocity = r.delta_dot.abs();
                    summary.max_impact_time = Some(state.t);
                }
                summary.episodes.push(Episode::open(&r, state.t, true));
            }
            summary.contact_changes.push(ContactChange {
                t: state.t,
                from: before,
                to: r.contact,
                delta_dot: r.delta_dot,
            });
            self.last[m] = r.contact;
            // The damping switches with the contact state: the next step starts on new forces.
            self.step_end.drop_carry();
        }
    }
}

impl Episode {
    fn open(r: &MeshReading, t: f64, impact: bool) -> Self {
        Self {
            flank: r.contact,
            impact,
            start: t,
            end: None,
            duration: 0.0,
            impact_velocity: r.delta_dot,
            rebound_velocity: None,
            peak_force: r.force.abs(),
            impulse: 0.0,
        }
    }
}

impl Observer<Drivetrain> for MeshMonitor {
    fn initial(&mut self, system: &Drivetrain, _run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.step_end.reset(state);
        self.force.clear();
        self.force.resize(system.mesh_names().len(), 0.0);
        self.summaries.clear();
        self.last.clear();
        for (m, name) in system.mesh_names().iter().enumerate() {
            let r = system.mesh(m, state);
            let engaged = r.contact.is_engaged();
            self.summaries.push(MeshSummary {
                name: name.clone(),
                first_contact_time: engaged.then_some(state.t),
                impacts: 0,
                drive_impacts: 0,
                back_impacts: 0,
                separations: 0,
                max_force: r.force.abs(),
                max_impact_velocity: 0.0,
                max_impact_time: None,
                effective_mass: system.effective_mass(m),
                impact_energy: 0.0,
                time_in_state: StateTimes::default(),
                episodes: if engaged {
                    vec![Episode::open(&r, state.t, false)]
                } else {
                    Vec::new()
                },
                contact_changes: Vec::new(),
            });
            self.last.push(r.contact);
        }
        ControlFlow::Continue(())
    }

    /// The forces at the step's start and end on the regimes they followed there.
    fn substep(&mut self, system: &Drivetrain, step: &Substep<'_>) {
        let end = &step.end;
        let dt = end.t - step.start.t;
        let carry = self.step_end.continues(step);
        for m in 0..self.summaries.len() {
            let state = self.last[m];
            self.summaries[m].time_in_state.add(state, dt);
            if !state.is_engaged() {
                continue;
            }
            let f0 = if carry {
                self.force[m]
            } else {
                system.mesh(m, &step.start).force
            };
            let f1 = system.mesh(m, end).force;
            self.force[m] = f1;
            if let Some(e) = self.summaries[m]
                .episodes
                .last_mut()
                .filter(|e| e.end.is_none())
            {
                e.impulse += 0.5 * (f0 + f1) * dt;
                e.peak_force = e.peak_force.max(f1.abs());
                e.duration = end.t - e.start;
            }
        }
        // Mesh forces do not depend on the loads: they carry over load breakpoints.
        self.step_end.advance(step, true);
    }

    fn step(&mut self, system: &Drivetrain, _step: u64, state: &State<'_>) -> ControlFlow<()> {
        self.see(system, state);
        ControlFlow::Continue(())
    }

    fn event(&mut self, system: &Drivetrain, _event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.see(system, state);
        ControlFlow::Continue(())
    }
}
