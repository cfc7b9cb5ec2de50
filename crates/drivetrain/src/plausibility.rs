//! Plausibility checks of a valid model: numbers the format accepts but that are likely slips
//! (a backlash in mm where m is meant, a DOF joined to nothing, a load that spins a free body
//! away, a step too coarse for the fastest mode). They are warnings: the run goes on.

use std::collections::HashMap;

use serde::Serialize;

use crate::{GROUND, Model, Role, Simulation};

/// A backlash above this fraction of the smaller base radius is taken for a units slip.
pub const BACKLASH_PER_RADIUS: f64 = 0.1;

/// `omega_max dt` above this leaves the fastest mode with fewer than `2 pi / 0.5 = 12.6` steps
/// per period: average acceleration then lengthens its period by `(omega dt)^2 / 12 = 2 %`
/// (Geradin & Rixen, Mechanical Vibrations, 3rd ed., sec. 7.3), enough to move impact times
/// and counts.
pub const ACCURATE_OMEGA_DT: f64 = 0.5;

/// One plausibility warning: a short code for scripts to filter on, and the sentence.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Warning {
    /// What kind of slip it suspects ([`Warning::CODES`]).
    pub code: &'static str,
    /// The sentence naming the field and what to check.
    pub message: String,
}

impl Warning {
    /// Every code, with what it means (docs/model-format.md, "Warnings").
    pub const CODES: [(&'static str, &'static str); 5] = [
        (
            "backlash_units",
            "a backlash above a tenth of the gear's base radius",
        ),
        ("unjoined_dof", "a DOF no element joins to anything"),
        (
            "free_body",
            "a load on a group of DOFs that nothing joins to ground",
        ),
        (
            "coarse_step",
            "a step that resolves the fastest mode with fewer than 13 steps",
        ),
        (
            "unstable_scheme",
            "a step past the scheme's stability limit",
        ),
    ];

    fn new(code: &'static str, message: String) -> Self {
        debug_assert!(Self::CODES.iter().any(|(c, _)| *c == code));
        Self { code, message }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// The warnings for `sim`'s model, each naming the field and what to check.
pub fn warnings(sim: &mut Simulation) -> Vec<Warning> {
    let model = sim.model().clone();
    let mut out = Vec::new();
    for (i, m) in model.meshes.iter().enumerate() {
        let radius = m.driver_radius.min(m.driven_radius);
        if m.backlash > BACKLASH_PER_RADIUS * radius {
            out.push(Warning::new(
                "backlash_units",
                format!(
                    "meshes[{i}].backlash: {} m is more than a tenth of the gear's base radius \
                     {} m; backlash is in m (1 mm is 0.001)",
                    m.backlash, radius
                ),
            ));
        }
    }
    let groups = Groups::of(&model);
    for (d, dof) in model.dofs.iter().enumerate() {
        if !groups.joined[d] {
            out.push(Warning::new(
                "unjoined_dof",
                format!(
                    "dofs[{d}] ({}): no spring or mesh joins it to anything; it moves only \
                     under its own loads",
                    dof.name
                ),
            ));
        }
    }
    let loaded_free: Vec<String> = model
        .loads
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            groups.index.get(l.dof.as_str()).is_some_and(|&d| {
                let root = groups.find(d);
                !groups.grounded[root] && !groups.vehicle[root]
            })
        })
        .map(|(k, l)| format!("loads[{k}] on {}", l.dof))
        .collect();
    if !loaded_free.is_empty() {
        out.push(Warning::new(
            "free_body",
            format!(
                "{}: no spring or mesh connects this DOF to ground, so a net load turns it and \
                 everything joined to it as a rigid body (u drifts without bound); if the \
                 driveline is to be held, join it to ground; if it is a vehicle meant to roll, \
                 mark its inertia with \"role\": \"vehicle\"",
                loaded_free.join(", ")
            ),
        ));
    }
    out.extend(step_warnings(sim));
    out
}

/// The step's warnings: too coarse for the fastest mode, past the scheme's stability limit.
fn step_warnings(sim: &mut Simulation) -> Vec<Warning> {
    let mut out = Vec::new();
    if let (Some(grid), Some(stability)) = (sim.grid(), sim.stability()) {
        let (w, dt) = (stability.omega_max, grid.dt());
        if w * dt > ACCURATE_OMEGA_DT {
            out.push(Warning::new(
                "coarse_step",
                format!(
                    "solver.dt: {dt} s resolves the fastest mode ({:.4e} Hz, every mesh in \
                     contact) with omega_max dt = {:.3} > {ACCURATE_OMEGA_DT}, under 13 steps \
                     per period: impacts and their counts depend on the step; dt <= {:.3e} s \
                     resolves it",
                    w / std::f64::consts::TAU,
                    w * dt,
                    ACCURATE_OMEGA_DT / w
                ),
            ));
        }
    }
    if let Some(why) = sim.instability_warning() {
        out.push(Warning::new(
            "unstable_scheme",
            format!(
                "solver.scheme: {}: {why}; the run will likely grow without bound",
                sim.model().solver.scheme.name()
            ),
        ));
    }
    out
}

/// The DOFs grouped by the elements that join them (union-find), with whether each
/// group reaches ground.
struct Groups {
    index: HashMap<String, usize>,
    parent: Vec<usize>,
    grounded: Vec<bool>,
    /// Whether the group holds a DOF marked `"role": "vehicle"`: free to turn by design.
    vehicle: Vec<bool>,
    joined: Vec<bool>,
}

impl Groups {
    fn of(model: &Model) -> Self {
        let n = model.dofs.len();
        let mut g = Self {
            index: model.dof_map(),
            parent: (0..n).collect(),
            grounded: vec![false; n],
            vehicle: model
                .dofs
                .iter()
                .map(|d| d.role == Some(Role::Vehicle))
                .collect(),
            joined: vec![false; n],
        };
        let links = model
            .springs
            .iter()
            .map(|s| (s.from.as_str(), s.to.as_str()))
            .chain(
                model
                    .meshes
                    .iter()
                    .map(|m| (m.driver.as_str(), m.driven.as_str())),
            )
            .chain(
                model
                    .clutches
                    .iter()
                    .map(|c| (c.from.as_str(), c.to.as_str())),
            )
            .chain(
                model
                    .frictions
                    .iter()
                    .map(|f| (f.from.as_str(), f.to.as_str())),
            );
        // A drive holds its DOF as ground does.
        let drives = model.drives.iter().map(|d| (d.dof.as_str(), GROUND));
        let links: Vec<(&str, &str)> = links.chain(drives).collect();
        for (a, b) in links {
            let (ia, ib) = (g.index.get(a).copied(), g.index.get(b).copied());
            for i in [ia, ib].into_iter().flatten() {
                g.joined[i] = true;
            }
            match (ia, ib) {
                (Some(i), Some(j)) => g.union(i, j),
                (Some(i), None) | (None, Some(i)) if a == GROUND || b == GROUND => {
                    let r = g.find(i);
                    g.grounded[r] = true;
                }
                _ => {}
            }
        }
        g
    }

    fn find(&self, mut i: usize) -> usize {
        while self.parent[i] != i {
            i = self.parent[i];
        }
        i
    }

    fn union(&mut self, i: usize, j: usize) {
        let (ri, rj) = (self.find(i), self.find(j));
        if ri != rj {
            self.parent[rj] = ri;
            self.grounded[ri] |= self.grounded[rj];
            self.vehicle[ri] |= self.vehicle[rj];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(text: &str) -> Simulation {
        Simulation::new(Model::from_json(text, "test").unwrap()).unwrap()
    }

    const PAIR: &str = r#"{
        "name": "pair",
        "dofs": [{"name": "a", "inertia": 0.5}, {"name": "b", "inertia": 0.5}],
        "springs": [{"name": "s", "from": "b", "to": "ground", "stiffness": 10.0}],
        "meshes": [{"name": "m", "driver": "a", "driven": "b", "driver_radius": 0.01,
                    "driven_radius": 0.01, "stiffness": 1e8, "backlash": BACKLASH}],
        "loads": [{"dof": "a", "signal": {"kind": "constant", "value": 1.0}}],
        "solver": {"t_end": 1.0, "dt": DT}
    }"#;

    fn pair(backlash: &str, dt: &str) -> Simulation {
        model(&PAIR.replace("BACKLASH", backlash).replace("DT", dt))
    }

    fn codes(w: &[Warning]) -> Vec<&str> {
        w.iter().map(|w| w.code).collect()
    }

    #[test]
    fn a_sound_model_has_no_warning() {
        assert_eq!(warnings(&mut pair("0.001", "1e-5")), Vec::new());
    }

    #[test]
    fn a_backlash_in_mm_is_flagged() {
        let w = warnings(&mut pair("1.0", "1e-5"));
        assert_eq!(codes(&w), ["backlash_units"], "{w:?}");
        assert!(
            w[0].message.starts_with("meshes[0].backlash: 1 m"),
            "{}",
            w[0]
        );
    }

    #[test]
    fn a_coarse_step_is_flagged_with_the_step_that_resolves_the_mode() {
        // omega_max = sqrt(2 k r^2 / J) ~ 200 rad/s: dt = 1e-2 gives omega dt ~ 2.
        let w = warnings(&mut pair("0.001", "1e-2"));
        assert_eq!(codes(&w), ["coarse_step"], "{w:?}");
        assert!(w[0].message.starts_with("solver.dt: 0.01 s"), "{}", w[0]);
        assert!(w[0].message.contains("dt <= 2.5"), "{}", w[0]);
        // Past linear acceleration's limit 2 sqrt(3) / 200 = 0.01732 s: unstable as well.
        let mut la = model(&PAIR.replace("BACKLASH", "0.001").replace(
            r#""dt": DT"#,
            r#""dt": 0.018, "scheme": "linear_acceleration""#,
        ));
        let w = warnings(&mut la);
        assert_eq!(codes(&w), ["coarse_step", "unstable_scheme"], "{w:?}");
        assert!(w[1].message.contains("dt below 1.73"), "{}", w[1]);
    }

    #[test]
    fn a_loose_dof_and_a_free_body_under_load_are_flagged() {
        let free = PAIR
            .replace(r#""to": "ground""#, r#""to": "a""#)
            .replace("BACKLASH", "0.001")
            .replace("DT", "1e-5")
            .replace(
                r#"{"name": "b", "inertia": 0.5}"#,
                r#"{"name": "b", "inertia": 0.5}, {"name": "c", "inertia": 1.0}"#,
            );
        let w = warnings(&mut model(&free));
        assert_eq!(codes(&w), ["unjoined_dof", "free_body"], "{w:?}");
        assert!(
            w[0].message.starts_with("dofs[2] (c): no spring or mesh"),
            "{}",
            w[0]
        );
        assert!(
            w[1].message
                .starts_with("loads[0] on a: no spring or mesh connects"),
            "{}",
            w[1]
        );
        // A vehicle's inertia in the group: its rigid rotation is meant.
        let vehicle = free.replace(
            r#"{"name": "b", "inertia": 0.5}"#,
            r#"{"name": "b", "inertia": 0.5, "role": "vehicle"}"#,
        );
        let w = warnings(&mut model(&vehicle));
        assert_eq!(codes(&w), ["unjoined_dof"], "{w:?}");
        // A vehicle elsewhere does not ground this group.
        let elsewhere = free.replace(
            r#"{"name": "c", "inertia": 1.0}"#,
            r#"{"name": "c", "inertia": 1.0, "role": "vehicle"}"#,
        );
        let w = warnings(&mut model(&elsewhere));
        assert_eq!(codes(&w), ["unjoined_dof", "free_body"], "{w:?}");
    }
}
