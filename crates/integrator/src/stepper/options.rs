//! The options of a run: its time grid, event location and adaptive stepping.

use crate::{Error, Newmark};

/// A uniform time grid `t_k = t0 + k dt`, `k = 0..=steps`, whose last point is `t_end` exactly.
///
/// When `(t_end - t0) / dt` is an integer to within `1e-9` relative it is the step count;
/// otherwise the count rounds up and the last step is shorter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    t0: f64,
    t_end: f64,
    dt: f64,
    steps: u64,
}

impl TimeGrid {
    /// The grid from `t0` to `t_end` with step `dt`.
    ///
    /// # Errors
    /// [`Error::TimeStep`] unless `dt` is positive and finite and `t_end > t0`, both finite.
    pub fn new(t0: f64, t_end: f64, dt: f64) -> Result<Self, Error> {
        if !(dt.is_finite() && dt > 0.0 && t0.is_finite() && t_end.is_finite() && t_end > t0) {
            return Err(Error::TimeStep { dt });
        }
        let n = (t_end - t0) / dt;
        let rounded = n.round();
        let steps = if (n - rounded).abs() <= 1e-9 * rounded.max(1.0) {
            rounded
        } else {
            n.ceil()
        };
        Ok(Self {
            t0,
            t_end,
            dt,
            steps: (steps as u64).max(1),
        })
    }

    /// The number of steps.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The nominal step.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The time of grid point `k` (`t_end` for `k = steps`).
    #[must_use]
    pub fn time(&self, k: u64) -> f64 {
        if k >= self.steps {
            self.t_end
        } else {
            self.t0 + k as f64 * self.dt
        }
    }
}

/// How the stepper treats the kinks that event functions mark ([`crate::Residual::events`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Events {
    /// Locate each sign change inside its step, land a step on it and switch the regime there
    /// (default: true). Off, the force law follows the sign of each `g_i` at every Newton
    /// iterate, and a change of regime is seen only at the end of a step.
    pub locate: bool,
    /// How closely a located event is bracketed in time, as a fraction of the step (default:
    /// 1e-10).
    pub tol: f64,
}

impl Default for Events {
    fn default() -> Self {
        Self {
            locate: true,
            tol: 1e-10,
        }
    }
}

/// Adaptive time stepping: the step follows a local error estimate instead of a grid.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adaptive {
    /// Local error allowed per step, relative to the largest |u| (-).
    pub tol: f64,
    /// The smallest step (s); a step that would need less fails.
    pub dt_min: f64,
    /// The largest step (s).
    pub dt_max: f64,
}

impl Adaptive {
    /// Checks the options against a scheme.
    ///
    /// # Errors
    /// [`Error::Adaptive`] unless `0 < tol < 1`, `0 < dt_min <= dt_max` (finite), and the scheme's
    /// `beta` differs from 1/6 (where the estimate vanishes).
    pub fn validate(self, scheme: Newmark) -> Result<Self, Error> {
        let ok = self.tol > 0.0
            && self.tol < 1.0
            && self.dt_min > 0.0
            && self.dt_max.is_finite()
            && self.dt_min <= self.dt_max
            && (scheme.beta - 1.0 / 6.0).abs() > 1e-3;
        if ok {
            Ok(self)
        } else {
            Err(Error::Adaptive {
                tol: self.tol,
                dt_min: self.dt_min,
                dt_max: self.dt_max,
                beta: scheme.beta,
            })
        }
    }
}
