//! The rules the element kinds share: two distinct nodes, a periodic excitation.

use super::{Checker, Dofs, Site, fmt_num};
use crate::Periodic;

impl Checker {
    /// Two distinct nodes, each a DOF or ground (`from` and `to` of a spring, a clutch, a
    /// friction element).
    pub(crate) fn ends(&mut self, p: &Site, (from, to): (&str, &str), dofs: &Dofs<'_>) {
        self.dof_ref(|| format!("{p}.from"), from, dofs, true);
        self.dof_ref(|| format!("{p}.to"), to, dofs, true);
        if from == to {
            self.push(
                format!("{p}.to"),
                format!("a node other than from = {from:?}"),
                format!("{to:?}"),
            );
        }
        // A torque between an angle and a length has no unit.
        if let (Some(a), Some(b)) = (dofs.motion(from), dofs.motion(to))
            && a != b
        {
            self.push(
                format!("{p}.to"),
                format!("a DOF that moves as from = {from:?} does ({})", a.name()),
                format!("{to:?} ({})", b.name()),
            );
        }
    }

    /// A sum of cosines in time (each harmonic with a frequency) or, with `teeth`, in the
    /// driver's angle (each with an order).
    pub(crate) fn periodic(&mut self, path: &str, p: &Periodic) {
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
