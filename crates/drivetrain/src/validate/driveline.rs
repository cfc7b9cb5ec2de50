//! The rules of the driveline elements: clutch dampers, friction, and a mesh's contact law,
//! stiffness variation and transmission error.

use super::{Checker, Dofs, Site, fmt_num};
use crate::{Clutch, ContactLaw, Friction, Mesh, Periodic, Stage};

impl Checker {
    /// A clutch damper's nodes, stages, hysteresis, damping and bond.
    pub(super) fn clutch(&mut self, i: usize, c: &Clutch, dofs: &Dofs<'_>) {
        let p = Site("clutches", i, "");
        self.ends(&p, (&c.from, &c.to), dofs);
        self.stages(&format!("{p}.stages"), &c.stages);
        if let Some(coast) = &c.coast_stages {
            self.stages(&format!("{p}.coast_stages"), coast);
        }
        self.non_negative(|| format!("{p}.hysteresis"), c.hysteresis);
        self.non_negative(|| format!("{p}.damping"), c.damping);
        if let Some(k) = c.stick_stiffness {
            self.positive(|| format!("{p}.stick_stiffness"), k);
        }
    }

    /// A friction element's nodes, levels, drag and bond.
    pub(super) fn friction(&mut self, i: usize, f: &Friction, dofs: &Dofs<'_>) {
        let p = Site("frictions", i, "");
        self.ends(&p, (&f.from, &f.to), dofs);
        self.positive(|| format!("{p}.torque"), f.torque);
        self.non_negative(|| format!("{p}.viscous"), f.viscous);
        if let Some(b) = f.breakaway
            && !(b.is_finite() && b >= f.torque)
        {
            self.push(
                format!("{p}.breakaway"),
                format!("a finite level >= torque = {}", fmt_num(f.torque)),
                fmt_num(b),
            );
        }
        if let Some(k) = f.stick_stiffness {
            self.positive(|| format!("{p}.stick_stiffness"), k);
        }
    }

    /// A mesh's contact law with its restitution, and its periodic excitations.
    pub(super) fn mesh_extras(&mut self, i: usize, m: &Mesh) {
        let p = Site("meshes", i, "");
        match (m.contact_law, m.restitution) {
            (ContactLaw::Restitution, None) => self.push(
                format!("{p}.restitution"),
                "a coefficient of restitution in (0, 1], required with contact_law \"restitution\"",
                "nothing",
            ),
            (ContactLaw::Restitution, Some(e)) => {
                if !(e > 0.0 && e <= 1.0) {
                    self.push(
                        format!("{p}.restitution"),
                        "a coefficient of restitution in (0, 1]",
                        fmt_num(e),
                    );
                }
                if m.damping != 0.0 {
                    self.push(
                        format!("{p}.damping"),
                        "no damping with contact_law \"restitution\" (it is set from restitution)",
                        fmt_num(m.damping),
                    );
                }
            }
            (law, Some(e)) => self.push(
                format!("{p}.restitution"),
                format!(
                    "no restitution with contact_law {:?} (it belongs to contact_law \"restitution\")",
                    law.name()
                ),
                fmt_num(e),
            ),
            (_, None) => {}
        }
        if let Some(v) = &m.stiffness_variation {
            let path = format!("{p}.stiffness_variation");
            self.periodic(&path, v);
            let sum: f64 = v.harmonics.iter().map(|h| h.amplitude.abs()).sum();
            if sum.is_finite() && sum >= 1.0 {
                self.push(
                    format!("{path}.harmonics"),
                    "relative amplitudes whose magnitudes sum to less than 1 (so that the stiffness stays positive)",
                    format!("a sum of {}", fmt_num(sum)),
                );
            }
        }
        if let Some(e) = &m.transmission_error {
            self.periodic(&format!("{p}.transmission_error"), e);
        }
    }

    /// Two distinct nodes, each a DOF or ground (`from` and `to` of a spring, a clutch, a
    /// friction element).
    pub(super) fn ends(&mut self, p: &Site, (from, to): (&str, &str), dofs: &Dofs<'_>) {
        self.dof_ref(|| format!("{p}.from"), from, dofs, true);
        self.dof_ref(|| format!("{p}.to"), to, dofs, true);
        if from == to {
            self.push(
                format!("{p}.to"),
                format!("a node other than from = {from:?}"),
                format!("{to:?}"),
            );
        }
    }

    /// One side of a clutch's curve: at least one stage, increasing ends, the last open.
    fn stages(&mut self, path: &str, stages: &[Stage]) {
        if stages.is_empty() {
            self.push(path, "at least one stage", "[]");
        }
        let mut before = 0.0;
        for (k, s) in stages.iter().enumerate() {
            self.non_negative(|| format!("{path}[{k}].stiffness"), s.stiffness);
            if let Some(h) = s.hysteresis {
                self.non_negative(|| format!("{path}[{k}].hysteresis"), h);
            }
            let last = k + 1 == stages.len();
            match (s.until, last) {
                (Some(x), true) => self.push(
                    format!("{path}[{k}].until"),
                    "no until on the last stage (it extends beyond)",
                    fmt_num(x),
                ),
                (None, false) => self.push(
                    format!("{path}[{k}].until"),
                    "the angle where the stage ends (rad), required on every stage but the last",
                    "nothing",
                ),
                (Some(x), false) => {
                    if !(x.is_finite() && x > before) {
                        self.push(
                            format!("{path}[{k}].until"),
                            format!("a finite angle > {} (rad)", fmt_num(before)),
                            fmt_num(x),
                        );
                    } else {
                        before = x;
                    }
                }
                (None, true) => {}
            }
        }
    }

    /// A sum of cosines in time (each harmonic with a frequency) or, with `teeth`, in the
    /// driver's angle (each with an order).
    fn periodic(&mut self, path: &str, p: &Periodic) {
        if p.harmonics.is_empty() {
            self.push(format!("{path}.harmonics"), "at least one harmonic", "[]");
        }
        if let Some(z) = p.teeth
            && !(z.is_finite() && z >= 1.0 && z.fract() == 0.0)
        {
            self.push(
                format!("{path}.teeth"),
                "a whole tooth count >= 1",
                fmt_num(z),
            );
        }
        for (k, h) in p.harmonics.iter().enumerate() {
            let at = format!("{path}.harmonics[{k}]");
            self.finite(|| format!("{at}.amplitude"), h.amplitude);
            self.finite(|| format!("{at}.phase"), h.phase);
            match (p.teeth.is_some(), h.frequency, h.order) {
                (false, Some(f), None) => self.positive(|| format!("{at}.frequency"), f),
                (true, None, Some(n)) => {
                    if !(n.is_finite() && n >= 1.0 && n.fract() == 0.0) {
                        self.push(format!("{at}.order"), "a whole order >= 1", fmt_num(n));
                    }
                }
                (false, _, _) => self.push(
                    format!("{at}.frequency"),
                    "a frequency (Hz) and no order, for a function of time (an order needs teeth)",
                    match h.order {
                        Some(n) => format!("order {}", fmt_num(n)),
                        None => "nothing".into(),
                    },
                ),
                (true, _, _) => self.push(
                    format!("{at}.order"),
                    "an order and no frequency, for a function of the driver's angle (with teeth)",
                    match h.frequency {
                        Some(f) => format!("frequency {}", fmt_num(f)),
                        None => "nothing".into(),
                    },
                ),
            }
        }
    }
}
