//! A Newmark run against the reference on the same grid: the errors of every displacement and
//! mesh deflection, and the contact events.

use crate::error::Error;
use drivetrain::{Drivetrain, MeshSummary, columns};
use integrator::{History, Residual};
use metrics::ContactEvents;
use reference::{Equations, Flank, Solution};

use super::{MeshEvents, SeriesErrors};

pub(super) fn column(h: &History, i: usize) -> Vec<f64> {
    h.displacement(i).collect()
}

/// Mesh `m`'s delta along a Newmark history, by the assembly's coordinate.
pub(super) fn deltas(system: &Drivetrain, h: &History, m: usize) -> Vec<f64> {
    (0..h.len())
        .map(|k| system.delta(m, h.state(k).u))
        .collect()
}

/// Mesh `m`'s delta along a reference history, by the reference's own equations.
pub(super) fn reference_deltas(eq: &Equations, h: &History, m: usize) -> Vec<f64> {
    (0..h.len()).map(|k| eq.delta(m, h.state(k).u)).collect()
}

/// The reference's contact events of mesh `m`: first entry into contact and number of entries,
/// from its located crossings (or, for a mesh without kinks, its flank along the history).
pub(super) fn reference_events(eq: &Equations, sol: &Solution, m: usize) -> (Option<f64>, u64) {
    let watched = (0..eq.event_count()).any(|e| eq.event_owner(e).is_some_and(|(o, _)| o == m));
    if !watched {
        let states: Vec<i8> = (0..sol.history.len())
            .map(|k| match eq.flank(m, sol.history.state(k).u) {
                Flank::Drive => 1,
                Flank::Free => 0,
                Flank::Back => -1,
            })
            .collect();
        let ev = ContactEvents::from_series(&sol.history.t, &states);
        return (ev.first_contact, ev.impacts as u64);
    }
    let entries: Vec<f64> = sol
        .crossings
        .iter()
        .filter(|c| c.rising && eq.event_owner(c.event).is_some_and(|(o, _)| o == m))
        .map(|c| c.t)
        .collect();
    (entries.first().copied(), entries.len() as u64)
}

/// A Newmark run's errors against the reference.
pub(super) struct Comparison {
    pub(super) u: Vec<SeriesErrors>,
    pub(super) delta: Vec<SeriesErrors>,
    pub(super) events: Vec<MeshEvents>,
}

/// Compares a Newmark run with the reference on the same grid.
pub(super) fn compare(
    system: &Drivetrain,
    eq: &Equations,
    nm: &History,
    report: &[MeshSummary],
    sol: &Solution,
) -> Result<Comparison, Error> {
    let r = &sol.history;
    if r.len() != nm.len() || r.t.iter().zip(&nm.t).any(|(a, b)| a != b) {
        return Err(Error::Grids);
    }
    let mut u = Vec::new();
    for (i, name) in system.dof_names().iter().enumerate() {
        u.push(SeriesErrors::new(
            columns::header(name, &columns::DISPLACEMENT),
            &column(r, i),
            &column(nm, i),
        )?);
    }
    let mut delta = Vec::new();
    let mut events = Vec::new();
    for (m, name) in system.mesh_names().iter().enumerate() {
        delta.push(SeriesErrors::new(
            columns::header(name, &columns::DELTA),
            &reference_deltas(eq, r, m),
            &deltas(system, nm, m),
        )?);
        let summary = &report[m];
        let (first_ref, impacts_ref) = reference_events(eq, sol, m);
        let entries = || {
            summary
                .contact_changes
                .iter()
                .filter(|c| c.to.is_engaged())
                .map(|c| (c.t, c.delta_dot))
        };
        events.push(MeshEvents {
            name: name.clone(),
            first_contact: summary.first_contact_time,
            first_contact_reference: first_ref,
            first_contact_error: summary
                .first_contact_time
                .zip(first_ref)
                .map(|(a, b)| a - b),
            impacts: summary.impacts,
            impacts_reference: impacts_ref,
            first_impact: entries().next(),
            slowest_impact: entries().min_by(|a, b| a.1.abs().total_cmp(&b.1.abs())),
        });
    }
    Ok(Comparison { u, delta, events })
}
