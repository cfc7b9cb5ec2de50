//! Watching the meshes during a run: contact changes, impacts, contact episodes, peak forces.

use std::ops::ControlFlow;

use integrator::{Event, Observer, Run, State, Substep};
use nonlin::Contact;
use serde::{Deserialize, Serialize};

use crate::elements::MeshReading;
use crate::last_step::LastStep;
use crate::{Drivetrain, SnapshotError};

/// A change of a mesh's contact state: at the located crossing when the integrator locates
/// events, else at the first grid point in the new state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// `delta'` at the latest impact (m/s), 0 before the first.
    pub last_impact_velocity: f64,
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

/// What a [`MeshMonitor`] holds at one point of a run, but for the lists that grow with it:
/// each mesh's running totals with only the episode in progress, how many episodes and
/// contact changes were complete before it, and the forces carried into the next step. Its
/// size is bounded whatever the run's length; [`MeshRecord`] holds the lists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorState {
    summaries: Vec<MeshSummary>,
    /// Per mesh, the completed episodes and the contact changes before the point.
    counts: Vec<(usize, usize)>,
    last: Vec<Contact>,
    step_end: LastStep,
    force: Vec<f64>,
}

impl MonitorState {
    /// Whether `records` (when given) hold the lists this state counts: one per mesh, each
    /// at least as long as the state's counts.
    ///
    /// # Errors
    /// [`SnapshotError::Mismatch`] for records of other meshes or shorter lists.
    pub(crate) fn check(&self, records: Option<&[MeshRecord]>) -> Result<(), SnapshotError> {
        let Some(records) = records else {
            return Ok(());
        };
        let fits = records.len() == self.summaries.len()
            && records
                .iter()
                .zip(&self.counts)
                .all(|(r, &(e, c))| r.episodes.len() >= e && r.contact_changes.len() >= c);
        if fits {
            return Ok(());
        }
        Err(SnapshotError::Mismatch {
            why: format!(
                "its impact record holds {} meshes' lists, or fewer entries than its state \
                 counts for {} meshes",
                records.len(),
                self.summaries.len()
            ),
        })
    }
}

/// The lists of one mesh's report that grow with the run: its completed episodes and its
/// contact changes, up to a point.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshRecord {
    /// Completed episodes, in time order.
    pub episodes: Vec<Episode>,
    /// Contact changes, in time order.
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
    /// The meshes read at the end of the last step (`substep`, those in contact during it)
    /// and that end's time, which the step's report (`step`) would otherwise read again.
    ends: Vec<Option<MeshReading>>,
    ends_at: Option<f64>,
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
            ends: Vec::new(),
            ends_at: None,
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

    /// What the monitor holds now, but for its growing lists.
    #[must_use]
    pub fn state(&self) -> MonitorState {
        let mut counts = Vec::with_capacity(self.summaries.len());
        let summaries = self
            .summaries
            .iter()
            .map(|s| {
                let open = s.episodes.last().filter(|e| e.end.is_none());
                counts.push((
                    s.episodes.len() - usize::from(open.is_some()),
                    s.contact_changes.len(),
                ));
                s.with_lists(open.into_iter().copied().collect(), Vec::new())
            })
            .collect();
        MonitorState {
            summaries,
            counts,
            last: self.last.clone(),
            step_end: self.step_end,
            force: self.force.clone(),
        }
    }

    /// The growing lists of every mesh's report, in mesh order.
    #[must_use]
    pub fn records(&self) -> Vec<MeshRecord> {
        self.summaries
            .iter()
            .map(|s| {
                let done = s.episodes.iter().take_while(|e| e.end.is_some()).count();
                MeshRecord {
                    episodes: s.episodes[..done].to_vec(),
                    contact_changes: s.contact_changes.clone(),
                }
            })
            .collect()
    }

    /// Tracks the episode of mesh `m`, in contact over `step`: its impulse by the trapezoidal
    /// rule on the forces at the step's ends (the start's carried from the last step's end
    /// when `carry`), its peak force and its duration; the reading at the step's end. Kept out
    /// of line, as [`Self::book`].
    #[inline(never)]
    fn track(
        &mut self,
        system: &Drivetrain,
        m: usize,
        step: &Substep<'_>,
        carry: bool,
    ) -> MeshReading {
        let end = &step.end;
        let dt = end.t - step.start.t;
        let f0 = if carry {
            self.force[m]
        } else {
            system.mesh(m, &step.start).force
        };
        let r = system.mesh(m, end);
        let f1 = r.force;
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
        r
    }

    /// Goes back to `state`. The lists before it come from `records` when given (one per
    /// mesh, cut to the state's counts); otherwise this monitor's own lists are kept up to
    /// those counts: the same run's past when the state was taken from this run, and only
    /// what this monitor has recorded when it has recorded less.
    ///
    /// # Errors
    /// Records that are fewer than the state's meshes or hold less than the state counts.
    pub fn restore(
        &mut self,
        state: &MonitorState,
        records: Option<&[MeshRecord]>,
    ) -> Result<(), SnapshotError> {
        state.check(records)?;
        let mut own = std::mem::take(&mut self.summaries);
        self.summaries = state
            .summaries
            .iter()
            .zip(&state.counts)
            .enumerate()
            .map(|(m, (s, &(episodes, changes)))| {
                let (mut e, mut c) = match (records, own.get_mut(m)) {
                    (Some(r), _) => (r[m].episodes.clone(), r[m].contact_changes.clone()),
                    (None, Some(mine)) => (
                        std::mem::take(&mut mine.episodes),
                        std::mem::take(&mut mine.contact_changes),
                    ),
                    (None, None) => (Vec::new(), Vec::new()),
                };
                e.truncate(episodes);
                c.truncate(changes);
                e.extend_from_slice(&s.episodes);
                s.with_lists(e, c)
            })
            .collect();
        self.last.clone_from(&state.last);
        self.step_end = state.step_end;
        self.force.clone_from(&state.force);
        self.ends_at = None;
        Ok(())
    }

    /// Books what the meshes show at `state`: read there, or taken from the last step's end
    /// when `state` is that end (`ends_at`). A mesh that stays in a clearance where it
    /// transmits nothing has nothing to book and is not read.
    #[inline]
    fn see(&mut self, system: &Drivetrain, state: &State<'_>) {
        if !(0..self.last.len()).all(|m| self.quiet(system, m, state)) {
            self.see_each(system, state);
        }
    }

    /// Whether mesh `m` was free and stays in a clearance where it transmits nothing at
    /// `state`: it has nothing to book there.
    #[inline]
    fn quiet(&self, system: &Drivetrain, m: usize, state: &State<'_>) -> bool {
        self.last[m] == Contact::Free && system.mesh_quiet(m, state)
    }

    /// [`Self::see`] mesh by mesh, when one of them may have something to book.
    #[inline(never)]
    fn see_each(&mut self, system: &Drivetrain, state: &State<'_>) {
        let at_end = self.ends_at == Some(state.t);
        for m in 0..self.last.len() {
            let ended = if at_end { self.ends.get(m) } else { None };
            let r = match ended {
                Some(Some(r)) => *r,
                _ if self.quiet(system, m, state) => continue,
                _ => system.mesh(m, state),
            };
            self.book(m, &r, state.t);
        }
    }

    /// Books mesh `m`'s reading `r` at time `t`: its peak force, its first contact, and a
    /// change of its contact state. Kept out of line: the loop over meshes that stay quiet
    /// in their clearance, the usual case of a rattling drivetrain, does not carry its code.
    #[inline(never)]
    fn book(&mut self, m: usize, r: &MeshReading, t: f64) {
        let summary = &mut self.summaries[m];
        summary.max_force = summary.max_force.max(r.force.abs());
        if r.contact.is_engaged() && summary.first_contact_time.is_none() {
            summary.first_contact_time = Some(t);
        }
        let before = self.last[m];
        if r.contact == before {
            return;
        }
        if before.is_engaged() {
            summary.separations += 1;
            if let Some(e) = summary.episodes.last_mut().filter(|e| e.end.is_none()) {
                e.end = Some(t);
                e.duration = t - e.start;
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
            summary.last_impact_velocity = r.delta_dot;
            if r.delta_dot.abs() > summary.max_impact_velocity {
                summary.max_impact_velocity = r.delta_dot.abs();
                summary.max_impact_time = Some(t);
            }
            summary.episodes.push(Episode::open(r, t, true));
        }
        summary.contact_changes.push(ContactChange {
            t,
            from: before,
            to: r.contact,
            delta_dot: r.delta_dot,
        });
        self.last[m] = r.contact;
        // The damping switches with the contact state: the next step starts on new forces.
        self.step_end.drop_carry();
    }
}

impl MeshSummary {
    /// This summary's totals with other lists of episodes and contact changes.
    fn with_lists(&self, episodes: Vec<Episode>, contact_changes: Vec<ContactChange>) -> Self {
        Self {
            name: self.name.clone(),
            first_contact_time: self.first_contact_time,
            impacts: self.impacts,
            drive_impacts: self.drive_impacts,
            back_impacts: self.back_impacts,
            separations: self.separations,
            max_force: self.max_force,
            max_impact_velocity: self.max_impact_velocity,
            max_impact_time: self.max_impact_time,
            last_impact_velocity: self.last_impact_velocity,
            effective_mass: self.effective_mass,
            impact_energy: self.impact_energy,
            time_in_state: self.time_in_state,
            episodes,
            contact_changes,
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
        self.ends_at = None;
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
                last_impact_velocity: 0.0,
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
        self.ends.resize(self.last.len(), None);
        for m in 0..self.last.len() {
            let state = self.last[m];
            self.summaries[m].time_in_state.add(state, dt);
            let r = state
                .is_engaged()
                .then(|| self.track(system, m, step, carry));
            self.ends[m] = r;
        }
        // Mesh forces do not depend on the loads: they carry over load breakpoints.
        self.step_end.advance(step, true);
        self.ends_at = Some(end.t);
    }

    fn step(&mut self, system: &Drivetrain, _step: u64, state: &State<'_>) -> ControlFlow<()> {
        self.see(system, state);
        ControlFlow::Continue(())
    }

    /// The regimes switched: the meshes are read again.
    fn event(&mut self, system: &Drivetrain, _event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.ends_at = None;
        self.see(system, state);
        ControlFlow::Continue(())
    }
}
