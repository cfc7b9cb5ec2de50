//! Event location: the crossing of an event function inside a converged step, landed on.

use super::crossing::{Hermite, Search};
use super::newton::Cache;
use super::{Stepper, Trial};
use crate::residual::Side;
use crate::{Error, Event, Observer, Residual};

impl<R: Residual> Stepper<R> {
    /// With a converged trial step to `t1` in hand: if its end leaves the regime, or its cubic
    /// interpolant shows an event function crossing zero and coming back inside it, finds the
    /// first crossing, commits a step to it, switches the regime there, restarts the
    /// acceleration and tells the observer. Returns the Newton iterations spent, or `None` when
    /// the trial stays in its regime.
    pub(super) fn land_on_event<O: Observer<R>>(
        &mut self,
        t1: f64,
        observer: &mut O,
    ) -> Result<Option<usize>, Error> {
        // The functions and their rates at the trial's end, in one pass: the rates steer the
        // check for an excursion inside the step, needed unless the end already left.
        let tr = &self.trial;
        self.rate_end_known = self.system.events_and_rates(
            &self.now.at_time(t1),
            &tr.u,
            &tr.v,
            &tr.a,
            &mut self.g_end,
            &mut self.rate_end,
        );
        let mismatch =
            |g: &[f64], regime: &[bool]| g.iter().zip(regime).any(|(gi, r)| (*gi > 0.0) != *r);
        if !self.start_known.g {
            self.system
                .events(&self.now.at(), &self.now.u, &self.now.v, &mut self.g_start);
        }
        let mut span = t1 - self.now.t;
        let width = (self.events.tol * span).max(4.0 * f64::EPSILON * self.now.t.abs());
        let mut iterations = 0;
        let mut rates = self.rate_end_known;
        self.kept.t = f64::NAN;
        if !mismatch(&self.g_end, &self.now.regime) {
            let Some(h) = self.excursion(t1, width) else {
                return Ok(None);
            };
            // The interpolant leaves the regime and comes back: a shorter step to where it is
            // farthest out either confirms the crossing, which is then located before it, or
            // is committed as it is, and the step goes on from there.
            self.stats.probes += 1;
            let t = self.now.t + h;
            iterations += self.try_step(t, Side::After, Cache::Bypass)?;
            self.system.events(
                &self.now.at_time(t),
                &self.trial.u,
                &self.trial.v,
                &mut self.g_end,
            );
            if !mismatch(&self.g_end, &self.now.regime) {
                self.commit(t, Side::After, observer);
                return Ok(Some(iterations));
            }
            self.kept.keep(t, &mut self.trial);
            span = h;
            rates = false;
        }
        let now = &self.now;
        rates = rates
            && (self.start_known.rates
                || self.system.event_rates(
                    &now.at(),
                    &now.u,
                    &now.v,
                    &now.a,
                    &mut self.rate_start,
                ));
        let (first, it) = self.earliest_crossing(span, width, rates)?;
        iterations += it;
        if first > 0.0 {
            // The step to the bracket's end, kept from the search (the same solve), or taken.
            let t = self.now.t + first;
            if !self.kept.give_back(t, &mut self.trial) {
                iterations += self.try_step(t, Side::After, Cache::Use)?;
            }
            self.commit(t, Side::After, observer);
            self.system
                .events(&self.now.at(), &self.now.u, &self.now.v, &mut self.g_end);
        } else {
            self.g_end.copy_from_slice(&self.g_start);
        }
        self.switch_at_landing(observer)?;
        Ok(Some(iterations))
    }

    /// At a landing (the state at the crossing): switches every event whose sign disagrees
    /// with its regime, restarts the acceleration on the new branches and tells the observer.
    fn switch_at_landing<O: Observer<R>>(&mut self, observer: &mut O) -> Result<(), Error> {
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
        Ok(())
    }

    /// The earliest crossing, as a step from the committed state, over the events that left
    /// their regime by `span`, located to `width`, with the Newton iterations spent; `0` when
    /// an event is already past its flank at the start (a graze right after a switch). An event
    /// that has not changed sign by the end of the earliest bracket found so far crosses after
    /// it (its search would only confirm that bracket's end): it is not searched. With `rates`
    /// (the event rates at both ends of `span` are known), a search over the whole span starts
    /// from the crossing of the functions' cubic Hermite interpolant.
    fn earliest_crossing(
        &mut self,
        span: f64,
        width: f64,
        rates: bool,
    ) -> Result<(f64, usize), Error> {
        let mut first = span;
        let mut iterations = 0;
        // The event functions at the end of the earliest bracket so far.
        self.g_first.copy_from_slice(&self.g_end);
        for i in 0..self.now.regime.len() {
            let (g0, g1) = (self.g_start[i], self.g_first[i]);
            if (g1 > 0.0) == self.now.regime[i] {
                continue;
            }
            if (g0 > 0.0) == (g1 > 0.0) {
                // Already past the flank at the start (a graze right after a switch).
                first = 0.0;
                continue;
            }
            if first == 0.0 {
                continue;
            }
            let mut search = Search::new(first, g0, g1, width);
            if rates && first == span {
                let (d0, d1) = (span * self.rate_start[i], span * self.rate_end[i]);
                if let Some((s, slope)) = Hermite::new(g0, d0, g1, d1).first_root() {
                    search.aim(s * span, slope / span);
                }
            }
            let (h, it) = self.crossing(i, search)?;
            iterations += it;
            first = first.min(h);
        }
        Ok((first, iterations))
    }

    /// The step length at which the cubic Hermite interpolant of the converged trial step to
    /// `t1` (through the event functions and their rates at both ends) is farthest across zero
    /// for the earliest event that leaves its regime there although both ends stay in it, if
    /// any lies more than `width` into the step. `None` when the system gives no rates.
    #[inline]
    fn excursion(&mut self, t1: f64, width: f64) -> Option<f64> {
        let now = &self.now;
        if !self.start_known.rates
            && !self
                .system
                .event_rates(&now.at(), &now.u, &now.v, &now.a, &mut self.rate_start)
        {
            return None;
        }
        if !self.rate_end_known {
            return None;
        }
        let span = t1 - now.t;
        let mut first: Option<f64> = None;
        for i in 0..now.regime.len() {
            let (p0, d0) = (self.g_start[i], span * self.rate_start[i]);
            let (p1, d1) = (self.g_end[i], span * self.rate_end[i]);
            if Hermite::stays(p0, d0, p1, d1, now.regime[i]) {
                continue;
            }
            let cubic = Hermite::new(p0, d0, p1, d1);
            if let Some(theta) = cubic.first_extremum_across(now.regime[i]) {
                first = Some(first.map_or(theta, |f| f.min(theta)));
            }
        }
        first.map(|theta| theta * span).filter(|h| *h > width)
    }

    /// The step length at which event `i` changes sign along the frozen regime, bracketed by
    /// the trials of `search`; returns the end of the bracket past the crossing and the Newton
    /// iterations spent, leaves the event functions at that end in `g_first` and its state in
    /// `kept` when the bracket moved.
    fn crossing(&mut self, i: usize, mut search: Search) -> Result<(f64, usize), Error> {
        let mut iterations = 0;
        for _ in 0..200 {
            let Some(h) = search.next() else { break };
            let t = self.now.t + h;
            iterations += self.try_step(t, Side::After, Cache::Bypass)?;
            self.system.events(
                &self.now.at_time(t),
                &self.trial.u,
                &self.trial.v,
                &mut self.g_end,
            );
            if search.update(h, self.g_end[i]) {
                self.g_first.copy_from_slice(&self.g_end);
                self.kept.keep(t, &mut self.trial);
            }
        }
        Ok((search.hi, iterations))
    }
}

/// The end state of the trial step to `t` that ended the earliest crossing's bracket past the
/// crossing, kept aside while the search tries other steps: the landing commits it instead of
/// solving the same step again. `t` is NaN when nothing is kept.
pub(super) struct Kept {
    t: f64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    f: Vec<f64>,
}

impl Kept {
    pub(super) fn new(n: usize) -> Self {
        Self {
            t: f64::NAN,
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            f: vec![0.0; n],
        }
    }

    /// Keeps the trial's end state (its displacement, velocity, acceleration and load) as
    /// the step to `t`, leaving the trial vectors to be overwritten by the next solve.
    fn keep(&mut self, t: f64, trial: &mut Trial) {
        self.swap(trial);
        self.t = t;
    }

    /// Gives the kept step back to the trial vectors, if it is the step to `t`; whether it was.
    fn give_back(&mut self, t: f64, trial: &mut Trial) -> bool {
        let kept = self.t == t;
        if kept {
            self.swap(trial);
        }
        self.t = f64::NAN;
        kept
    }

    fn swap(&mut self, trial: &mut Trial) {
        std::mem::swap(&mut self.u, &mut trial.u);
        std::mem::swap(&mut self.v, &mut trial.v);
        std::mem::swap(&mut self.a, &mut trial.a);
        std::mem::swap(&mut self.f, &mut trial.f);
    }
}
