//! Event location: the crossing of an event function inside a converged step, landed on.

use super::Stepper;
use super::newton::Cache;
use crate::residual::Side;
use crate::{Error, Event, Observer, Residual};

impl<R: Residual> Stepper<R> {
    /// With a converged trial step to `t1` in hand: if its end leaves the regime, finds the first
    /// crossing, commits a step to it, switches the regime there, restarts the acceleration and
    /// tells the observer. Returns the Newton iterations spent, or `None` when the trial stays
    /// in its regime.
    pub(super) fn land_on_event<O: Observer<R>>(
        &mut self,
        t1: f64,
        observer: &mut O,
    ) -> Result<Option<usize>, Error> {
        self.system
            .events(t1, &self.trial.u, &self.trial.v, &mut self.g_end);
        let mismatch =
            |g: &[f64], regime: &[bool]| g.iter().zip(regime).any(|(gi, r)| (*gi > 0.0) != *r);
        if !mismatch(&self.g_end, &self.now.regime) {
            return Ok(None);
        }
        self.system
            .events(self.now.t, &self.now.u, &self.now.v, &mut self.g_start);
        let span = t1 - self.now.t;
        let width = (self.events.tol * span).max(4.0 * f64::EPSILON * self.now.t.abs());
        let mut iterations = 0;
        // The earliest crossing over the events that left their regime.
        let mut first = span;
        for i in 0..self.now.regime.len() {
            let (g0, g1) = (self.g_start[i], self.g_end[i]);
            if (g1 > 0.0) == self.now.regime[i] {
                continue;
            }
            if (g0 > 0.0) == (g1 > 0.0) {
                // Already past the flank at the start (a graze right after a switch).
                first = 0.0;
                continue;
            }
            let (h, it) = self.crossing(i, span.min(first), g0, g1, width)?;
            iterations += it;
            first = first.min(h);
        }
        if first > 0.0 {
            let t = self.now.t + first;
            iterations += self.try_step(t, Side::After, Cache::Use)?;
            self.commit(t, Side::After, observer);
            self.system
                .events(self.now.t, &self.now.u, &self.now.v, &mut self.g_end);
        } else {
            self.g_end.copy_from_slice(&self.g_start);
        }
        // Switch every event whose sign now disagrees with its regime: the one located and any
        // that crossed within the same bracket.
        self.switched.clear();
        for i in 0..self.now.regime.len() {
            if (self.g_end[i] > 0.0) != self.now.regime[i] {
                self.now.regime[i] = !self.now.regime[i];
                self.switched.push(i);
            }
        }
        self.stats.events += self.switched.len() as u64;
        self.restart()?;
        let state = self.now.view();
        for &index in &self.switched {
            let event = Event {
                index,
                rising: self.now.regime[index],
            };
            if observer.event(&self.system, &event, &state).is_break() {
                self.stop = true;
            }
        }
        Ok(Some(iterations))
    }

    /// The step length `h` in `(0, hi]` at which event `i` changes sign along the frozen
    /// regime, by regula falsi with the Illinois modification (Dahlquist & Bjorck, Numerical
    /// Methods, sec. 6.2), bracketed to `width`; returns the end of the bracket past the
    /// crossing and the Newton iterations spent.
    fn crossing(
        &mut self,
        i: usize,
        hi: f64,
        g_lo: f64,
        g_hi: f64,
        width: f64,
    ) -> Result<(f64, usize), Error> {
        let (mut lo, mut hi, mut g_lo, mut g_hi) = (0.0, hi, g_lo, g_hi);
        let mut iterations = 0;
        let mut side = 0i8;
        for _ in 0..200 {
            if hi - lo <= width {
                break;
            }
            let mut h = lo + (hi - lo) * g_lo / (g_lo - g_hi);
            // Stay inside the bracket by a fraction of it, or bisect.
            let margin = 0.01 * (hi - lo);
            if !(h > lo + margin && h < hi - margin) {
                h = 0.5 * (lo + hi);
            }
            let t = self.now.t + h;
            iterations += self.try_step(t, Side::After, Cache::Bypass)?;
            self.system
                .events(t, &self.trial.u, &self.trial.v, &mut self.g_end);
            let g = self.g_end[i];
            if (g > 0.0) == (g_lo > 0.0) {
                lo = h;
                g_lo = g;
                if side == -1 {
                    g_hi *= 0.5;
                }
                side = -1;
            } else {
                hi = h;
                g_hi = g;
                if side == 1 {
                    g_lo *= 0.5;
                }
                side = 1;
            }
        }
        Ok((hi, iterations))
    }
}
