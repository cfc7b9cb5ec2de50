//! Torque (or force) signals of the loads: functions of time, or of the loaded DOF's own
//! angle (an engine's gas and inertia torque in its orders, or measured over its cycle).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A load history `s(t)`, in N m for a rotational DOF (N for a translational one), or a
/// torque `s(u)` that depends on the loaded DOF's own angle `u` (rad; [`Signal::of_angle`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Signal {
    /// `s(t) = value`.
    Constant {
        /// The level.
        value: f64,
    },
    /// `s(t) = offset + amplitude sin(omega t + phase)`.
    Harmonic {
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency (rad/s).
        omega: f64,
        /// Phase (rad) (default: 0).
        #[serde(default)]
        phase: f64,
        /// Mean level (default: 0).
        #[serde(default)]
        offset: f64,
    },
    /// Piecewise constant: `s(t) = values[i]` on `[times[i], times[i+1])`, the last value after
    /// the last time, 0 before `times[0]`. Times (s) strictly increasing.
    Steps {
        /// Switching times (s).
        times: Vec<f64>,
        /// Levels, one per time.
        values: Vec<f64>,
    },
    /// Piecewise linear through `(times[i], values[i])`, held constant before the first and
    /// after the last point. Times (s) strictly increasing.
    Table {
        /// Sample times (s).
        times: Vec<f64>,
        /// Sample values, one per time.
        values: Vec<f64>,
    },
    /// `s(u) = offset + sum_k amplitude_k cos(order_k u + phase_k)`, the orders of the loaded
    /// DOF's own angle `u` (rad): a crank's gas and inertia torque, order 2 the firing order
    /// of a four-stroke four-cylinder engine.
    Orders {
        /// Mean level (N m) (default: 0).
        #[serde(default)]
        offset: f64,
        /// The terms, each an order of one revolution.
        harmonics: Vec<Order>,
    },
    /// A torque measured over one cycle of the loaded DOF's angle: periodic in `period` (rad;
    /// `4 pi` for a four-stroke engine's crank), linear between the points
    /// `(angles[i], values[i])` and from the last point to the first one a period on.
    AngleTable {
        /// The cycle (rad).
        period: f64,
        /// Sample angles (rad), strictly increasing, spanning at most one period.
        angles: Vec<f64>,
        /// Sample values (N m), one per angle.
        values: Vec<f64>,
    },
}

/// One term `amplitude cos(order u + phase)` of a function periodic in an angle `u`: an
/// order of the revolution (`0.5` and `1.5` for a four-stroke's half orders).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Order {
    /// The order (-), > 0: cycles per revolution.
    pub order: f64,
    /// Amplitude (N m for a torque, rad for an angle), >= 0.
    pub amplitude: f64,
    /// Phase (rad) (default: 0).
    #[serde(default)]
    pub phase: f64,
}

impl Signal {
    /// The mean of a periodic signal over its period: a harmonic's or an order sum's offset,
    /// an angle table's mean over its period by the trapezoidal rule (exact for its linear
    /// pieces, the closing one from the last point to the first a period on); `None` for a
    /// constant (its value is its mean) and for the signals of time that do not repeat
    /// (steps, tables).
    #[must_use]
    pub fn periodic_mean(&self) -> Option<f64> {
        match self {
            Self::Constant { .. } | Self::Steps { .. } | Self::Table { .. } => None,
            Self::Harmonic { offset, .. } | Self::Orders { offset, .. } => Some(*offset),
            Self::AngleTable {
                period,
                angles,
                values,
            } => {
                let n = angles.len();
                let area: f64 = (0..n)
                    .map(|i| {
                        let (a1, v1) = if i + 1 < n {
                            (angles[i + 1], values[i + 1])
                        } else {
                            (angles[0] + period, values[0])
                        };
                        0.5 * (values[i] + v1) * (a1 - angles[i])
                    })
                    .sum();
                Some(area / period)
            }
        }
    }

    /// Whether the signal is a function of the loaded DOF's angle ([`Signal::of_angle`])
    /// rather than of time.
    #[must_use]
    pub fn of_angle_kind(&self) -> bool {
        matches!(self, Self::Orders { .. } | Self::AngleTable { .. })
    }

    /// The value and slope `(s(u), ds/du)` of a signal of the angle `u` (rad); `None` for a
    /// signal of time.
    #[must_use]
    pub fn of_angle(&self, u: f64) -> Option<(f64, f64)> {
        match self {
            Self::Orders { offset, harmonics } => {
                let mut value = *offset;
                let mut slope = 0.0;
                for h in harmonics {
                    let (sin, cos) = (h.order * u + h.phase).sin_cos();
                    value += h.amplitude * cos;
                    slope -= h.amplitude * h.order * sin;
                }
                Some((value, slope))
            }
            Self::AngleTable {
                period,
                angles,
                values,
            } => Some(periodic_table(*period, angles, values, u)),
            _ => None,
        }
    }

    /// The value at `t`; at a jump of a `steps` signal, the value just after it. A signal of
    /// the angle ([`Signal::of_angle`]) has no value in time: 0.
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Self::Orders { .. } | Self::AngleTable { .. } => 0.0,
            Self::Constant { value } => *value,
            Self::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => offset + amplitude * (omega * t + phase).sin(),
            Self::Steps { times, values } => {
                // Number of switching times at or before t.
                let i = times.partition_point(|&ti| ti <= t);
                if i == 0 { 0.0 } else { values[i - 1] }
            }
            Self::Table { times, values } => table(times, values, t),
        }
    }

    /// The value just before `t`: differs from [`Self::eval`] only at the jumps of a `steps`
    /// signal.
    #[must_use]
    pub fn eval_before(&self, t: f64) -> f64 {
        match self {
            Self::Steps { times, values } => {
                let i = times.partition_point(|&ti| ti < t);
                if i == 0 { 0.0 } else { values[i - 1] }
            }
            _ => self.eval(t),
        }
    }

    /// The first time strictly after `t` where the signal jumps (`steps`) or has a kink
    /// (`table`); constant and harmonic signals have none.
    #[must_use]
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        match self {
            Self::Steps { times, .. } | Self::Table { times, .. } => {
                times.get(times.partition_point(|&ti| ti <= t)).copied()
            }
            Self::Constant { .. }
            | Self::Harmonic { .. }
            | Self::Orders { .. }
            | Self::AngleTable { .. } => None,
        }
    }
}

/// The value and slope at `u` of the table `(angles[i], values[i])` repeated every `period`:
/// linear between its points, and from its last point to its first one a period on.
fn periodic_table(period: f64, angles: &[f64], values: &[f64], u: f64) -> (f64, f64) {
    let first = angles[0];
    let x = first + (u - first).rem_euclid(period);
    let i = angles.partition_point(|&a| a <= x);
    let n = angles.len();
    // The segment [i - 1, i], or the wrap from the last point to the first one.
    let (a0, v0, a1, v1) = if i < n {
        (angles[i - 1], values[i - 1], angles[i], values[i])
    } else {
        (angles[n - 1], values[n - 1], first + period, values[0])
    };
    if a1 <= a0 {
        return (v0, 0.0);
    }
    let slope = (v1 - v0) / (a1 - a0);
    (v0 + slope * (x - a0), slope)
}

fn table(times: &[f64], values: &[f64], t: f64) -> f64 {
    let i = times.partition_point(|&ti| ti <= t);
    if i == 0 {
        return values[0];
    }
    if i == times.len() {
        return values[i - 1];
    }
    let (t0, t1) = (times[i - 1], times[i]);
    let w = (t - t0) / (t1 - t0);
    values[i - 1] + w * (values[i] - values[i - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_right_continuous_with_left_limits() {
        let s = Signal::Steps {
            times: vec![0.0, 10.0],
            values: vec![80.0, 0.0],
        };
        assert_eq!(s.eval(-1.0), 0.0);
        assert_eq!(s.eval(0.0), 80.0);
        assert_eq!(s.eval(9.999), 80.0);
        assert_eq!(s.eval(10.0), 0.0);
        assert_eq!(s.eval_before(10.0), 80.0);
        assert_eq!(s.eval_before(0.0), 0.0);
        assert_eq!(s.eval(1e9), 0.0);
        assert_eq!(s.next_breakpoint(-1.0), Some(0.0));
        assert_eq!(s.next_breakpoint(0.0), Some(10.0));
        assert_eq!(s.next_breakpoint(10.0), None);
    }

    #[test]
    fn table_interpolates_and_holds() {
        let s = Signal::Table {
            times: vec![1.0, 3.0, 4.0],
            values: vec![2.0, 6.0, -1.0],
        };
        assert_eq!(s.eval(0.0), 2.0);
        assert_eq!(s.eval(1.0), 2.0);
        assert_eq!(s.eval(2.0), 4.0);
        assert_eq!(s.eval(3.5), 2.5);
        assert_eq!(s.eval(4.0), -1.0);
        assert_eq!(s.eval(9.0), -1.0);
        assert_eq!(s.next_breakpoint(3.0), Some(4.0));
    }

    #[test]
    fn orders_are_cosines_of_the_angle_with_their_slope() {
        let s = Signal::Orders {
            offset: 10.0,
            harmonics: vec![
                Order {
                    order: 2.0,
                    amplitude: 50.0,
                    phase: 0.3,
                },
                Order {
                    order: 0.5,
                    amplitude: 5.0,
                    phase: 0.0,
                },
            ],
        };
        let value = |u: f64| 10.0 + 50.0 * (2.0 * u + 0.3).cos() + 5.0 * (0.5 * u).cos();
        for u in [-3.0, 0.0, 0.7, 12.0] {
            let (v, slope) = s.of_angle(u).unwrap();
            assert!((v - value(u)).abs() < 1e-12);
            // A central difference errs by h^2 max |s(3)| / 6, at most 7e-11 here for h = 1e-6,
            // and by round-off 1e-16 |s| / h, about 6e-9.
            let h = 1e-6;
            let fd = (value(u + h) - value(u - h)) / (2.0 * h);
            assert!((slope - fd).abs() < 1e-7, "{slope} against {fd}");
        }
        assert_eq!(s.eval(1.0), 0.0);
        assert_eq!(s.next_breakpoint(0.0), None);
    }

    #[test]
    fn an_angle_table_repeats_every_period_and_wraps_to_its_first_point() {
        use std::f64::consts::PI;
        let s = Signal::AngleTable {
            period: 4.0 * PI,
            angles: vec![0.0, PI, 2.0 * PI],
            values: vec![100.0, -20.0, 0.0],
        };
        let at = |u: f64| s.of_angle(u).unwrap();
        assert_eq!(at(0.0), (100.0, -120.0 / PI));
        assert!((at(0.5 * PI).0 - 40.0).abs() < 1e-12);
        // The wrap segment, from (2 pi, 0) to (4 pi, 100).
        let (v, slope) = at(3.0 * PI);
        assert!((v - 50.0).abs() < 1e-12 && (slope - 50.0 / PI).abs() < 1e-12);
        // One cycle on, and one back.
        for u in [0.3, 2.5, 9.0] {
            let (a, b, c) = (at(u), at(u + 4.0 * PI), at(u - 4.0 * PI));
            assert!((a.0 - b.0).abs() < 1e-9 && (a.0 - c.0).abs() < 1e-9);
        }
    }

    #[test]
    fn harmonic_and_constant() {
        let h = Signal::Harmonic {
            amplitude: 80.0,
            omega: 2.0,
            phase: 0.0,
            offset: 1.0,
        };
        assert!((h.eval(0.25 * std::f64::consts::PI) - 81.0).abs() < 1e-12);
        assert_eq!(h.next_breakpoint(0.0), None);
        assert_eq!(Signal::Constant { value: 0.45 }.eval(3.0), 0.45);
    }
}
