//! The rules of a load's signal: of time (`constant`, `harmonic`, `steps`, `table`) or of
//! the loaded DOF's angle (`orders`, `angle_table`), which only a turning DOF has.

use super::{Checker, Site, fmt_num};
use crate::{Motion, Order, Signal};

impl Checker {
    /// The signal of `loads[i]` (at `p`, `loads[i].signal`) on a DOF of `motion` (`None`:
    /// not a DOF, reported with the load's `dof`).
    pub(crate) fn signal(&mut self, p: &Site, signal: &Signal, motion: Option<Motion>) {
        match signal {
            Signal::Constant { value } => self.finite(|| format!("{p}.value"), *value),
            Signal::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                self.finite(|| format!("{p}.amplitude"), *amplitude);
                self.finite(|| format!("{p}.omega"), *omega);
                self.finite(|| format!("{p}.phase"), *phase);
                self.finite(|| format!("{p}.offset"), *offset);
            }
            Signal::Steps { times, values } | Signal::Table { times, values } => {
                self.times(p, times, values);
            }
            Signal::Orders { offset, harmonics } => {
                self.finite(|| format!("{p}.offset"), *offset);
                if harmonics.is_empty() {
                    self.push(format!("{p}.harmonics"), "at least one order", "[]");
                }
                self.orders(&format!("{p}.harmonics"), harmonics);
            }
            Signal::AngleTable {
                period,
                angles,
                values,
            } => self.angle_table(p, *period, angles, values),
        }
        if signal.of_angle_kind() && motion == Some(Motion::Translation) {
            self.push(
                format!("{p}.kind"),
                "a signal of time on a sliding DOF (orders and angle tables are of a turning DOF's angle)",
                format!("{signal_kind:?} on a DOF of motion translation", signal_kind = kind(signal)),
            );
        }
    }

    /// Terms `amplitude cos(order u + phase)` at `path[k]`: order > 0 (fractional orders
    /// allowed), amplitude >= 0, phase finite.
    pub(crate) fn orders(&mut self, path: &str, orders: &[Order]) {
        for (k, o) in orders.iter().enumerate() {
            self.positive(|| format!("{path}[{k}].order"), o.order);
            self.non_negative(|| format!("{path}[{k}].amplitude"), o.amplitude);
            self.finite(|| format!("{path}[{k}].phase"), o.phase);
        }
    }

    /// A table over one cycle of the angle: period > 0; at least two angles (rad), strictly
    /// increasing, spanning at most one period; a value per angle; where the table spans the
    /// whole period its last value is its first, as the next cycle starts there.
    fn angle_table(&mut self, p: &Site, period: f64, angles: &[f64], values: &[f64]) {
        self.positive(|| format!("{p}.period"), period);
        self.samples(p, ("angles", "angle", 2), angles, values);
        let (Some(&first), Some(&last)) = (angles.first(), angles.last()) else {
            return;
        };
        let span = last - first;
        if period.is_finite() && period > 0.0 && span > period {
            self.push(
                format!("{p}.angles"),
                format!(
                    "angles spanning at most one period = {} rad",
                    fmt_num(period)
                ),
                format!("{} to {} rad", fmt_num(first), fmt_num(last)),
            );
        }
        if span == period
            && let (Some(v0), Some(v1)) = (values.first(), values.get(angles.len() - 1))
            && v0 != v1
        {
            self.push(
                format!("{p}.values[{}]", angles.len() - 1),
                format!(
                    "the first value {} at the end of a table that spans its whole period",
                    fmt_num(*v0)
                ),
                fmt_num(*v1),
            );
        }
    }
}

/// The kind as the model file names it.
fn kind(signal: &Signal) -> &'static str {
    match signal {
        Signal::Constant { .. } => "constant",
        Signal::Harmonic { .. } => "harmonic",
        Signal::Steps { .. } => "steps",
        Signal::Table { .. } => "table",
        Signal::Orders { .. } => "orders",
        Signal::AngleTable { .. } => "angle_table",
    }
}
