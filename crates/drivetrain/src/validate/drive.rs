//! The rules of the drives: each turns one turning DOF that nothing else sets (no second
//! drive, no load, no initial condition), at a speed >= 0, with a ripple of orders > 0.

use std::collections::HashMap;

use super::{Checker, Dofs, Site};
use crate::{Model, Motion, Speed};

impl Checker {
    /// Every drive of `model`, each name unique among the model's (`names`).
    pub(crate) fn drives<'m>(
        &mut self,
        model: &'m Model,
        dofs: &Dofs<'_>,
        names: &mut HashMap<&'m str, (&'static str, usize)>,
    ) {
        let mut driven: HashMap<&str, usize> = HashMap::new();
        for (i, d) in model.drives.iter().enumerate() {
            self.name(("drives", i), &d.name, names);
            let p = Site("drives", i, "");
            self.dof_ref(|| format!("{p}.dof"), &d.dof, dofs, false);
            if dofs.motion(&d.dof) == Some(Motion::Translation) {
                self.push(
                    format!("{p}.dof"),
                    "a turning DOF (a drive sets a speed in rpm)",
                    format!("{:?} (translation)", d.dof),
                );
            }
            if let Some(first) = driven.insert(&d.dof, i) {
                self.push(
                    format!("{p}.dof"),
                    format!("a DOF no other drive turns (drives[{first}] turns it)"),
                    format!("{:?}", d.dof),
                );
            }
            match d.speed {
                Speed::Constant { rpm } => self.non_negative(|| format!("{p}.speed.rpm"), rpm),
                Speed::Ramp {
                    from_rpm,
                    to_rpm,
                    duration,
                } => {
                    self.non_negative(|| format!("{p}.speed.from_rpm"), from_rpm);
                    self.non_negative(|| format!("{p}.speed.to_rpm"), to_rpm);
                    self.positive(|| format!("{p}.speed.duration"), duration);
                }
            }
            self.orders(&format!("{p}.irregularity"), &d.irregularity);
        }
        // What a drive sets, nothing else may.
        let sets = |section: &'static str, i: usize, dof: &str, c: &mut Self| {
            if let Some(k) = driven.get(dof) {
                c.push(
                    format!("{}.dof", Site(section, i, "")),
                    format!("a DOF no drive turns (drives[{k}] turns {dof:?})"),
                    format!("{dof:?}"),
                );
            }
        };
        for (i, l) in model.loads.iter().enumerate() {
            sets("loads", i, &l.dof, self);
        }
        for (i, init) in model.initial.iter().enumerate() {
            sets("initial", i, &init.dof, self);
        }
    }
}
