//! Torque (or force) signals of the loads: functions of time.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A load history `s(t)`, in N m for a rotational DOF (N for a translational one).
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
}

impl Signal {
    /// The value at `t`; at a jump of a `steps` signal, the value just after it.
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        match self {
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
            Self::Constant { .. } | Self::Harmonic { .. } => None,
        }
    }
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
