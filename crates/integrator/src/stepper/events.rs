//! Event location: the crossing of an event function inside a converged step, landed on.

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

/// The search for a sign change of `g(h)` on `(0, hi]`, where each value is a trial step of
/// length `h`: the bracket `[lo, hi]` around the crossing, the last trial and the slope of `g`
/// there.
///
/// Each trial is aimed at the root of the line through the last trial with that slope: the
/// secant through the last two trials (the secant method, superlinear near a simple crossing;
/// Dahlquist & Bjorck, Numerical Methods, sec. 6.3), or, for the first, an estimate given by
/// [`Search::aim`]; where that leaves the bracket, at the bracket's own secant (regula falsi).
/// The trial is placed `0.4 width` past the aim, away from the last trial's side: once the aim
/// is within that of the crossing, the next two trials land on either side of it and close the
/// bracket to `width` (the end-game of Brent's method, Algorithms for Minimization without
/// Derivatives, ch. 4, with its step of the tolerance taken on the far side). It bisects
/// instead where the bracket has not halved in two trials and `|g|` did not halve in the last,
/// or has not halved in four (an end with `g = 0` exactly, a crossing at zero slope), so
/// that the search ends in at most 5 trials per halving.
#[derive(Clone, Copy, Debug)]
struct Search {
    lo: f64,
    hi: f64,
    g_lo: f64,
    g_hi: f64,
    width: f64,
    /// The last trial `(h, g)` (the bracket's end `hi` before the first, or an aimed estimate
    /// with `g = 0` when `aimed`), the slope of `g` there, and `|g|` of the trial before it.
    last: (f64, f64),
    slope: f64,
    aimed: bool,
    g_before: f64,
    /// Trials since the bracket last halved, and its width then.
    slow: u32,
    halved_at: f64,
}

impl Search {
    /// The search of a crossing between `g(0) = g_lo` and `g(hi) = g_hi`, of opposite signs,
    /// to `width`.
    fn new(hi: f64, g_lo: f64, g_hi: f64, width: f64) -> Self {
        Self {
            lo: 0.0,
            hi,
            g_lo,
            g_hi,
            width,
            last: (hi, g_hi),
            slope: (g_hi - g_lo) / hi,
            aimed: false,
            g_before: f64::INFINITY,
            slow: 0,
            halved_at: hi,
        }
    }

    /// Aims the first trial at `h` (an estimate of the crossing, with the slope of `g` there):
    /// the next trial's slope is this one too.
    fn aim(&mut self, h: f64, slope: f64) {
        if h > self.lo && h < self.hi && slope.is_finite() && slope != 0.0 {
            (self.last, self.slope, self.aimed) = ((h, 0.0), slope, true);
        }
    }

    /// The next trial's step length, `None` once the bracket is `width` wide.
    fn next(&self) -> Option<f64> {
        let (lo, hi, w) = (self.lo, self.hi, self.width);
        if hi - lo <= w {
            return None;
        }
        let (x, g) = self.last;
        let aim = x - g / self.slope;
        let aim = if aim > lo && aim < hi {
            aim
        } else {
            lo + (hi - lo) * self.g_lo / (self.g_lo - self.g_hi)
        };
        let converging = g.abs() <= 0.5 * self.g_before && self.slow < 4;
        if aim.is_nan() || (self.slow >= 2 && !converging) {
            return Some(0.5 * (lo + hi));
        }
        // Past the aim, away from the side of the last trial (towards the end `hi` from an
        // aimed estimate).
        let past = if self.aimed || (g > 0.0) == (self.g_lo > 0.0) {
            0.4 * w
        } else {
            -0.4 * w
        };
        Some((aim + past).clamp(lo + 0.5 * w, hi - 0.5 * w))
    }

    /// Takes the trial `g(h)` in; whether it became the bracket's end past the crossing.
    fn update(&mut self, h: f64, g: f64) -> bool {
        let past = (g > 0.0) != (self.g_lo > 0.0);
        if past {
            (self.hi, self.g_hi) = (h, g);
        } else {
            (self.lo, self.g_lo) = (h, g);
        }
        let (x, g_last) = self.last;
        if !self.aimed {
            self.slope = (g - g_last) / (h - x);
        }
        self.g_before = if self.aimed {
            f64::INFINITY
        } else {
            g_last.abs()
        };
        (self.last, self.aimed) = ((h, g), false);
        if self.hi - self.lo <= 0.5 * self.halved_at {
            (self.slow, self.halved_at) = (0, self.hi - self.lo);
        } else {
            self.slow += 1;
        }
        past
    }
}

/// The cubic `p(s) = c0 + c1 s + c2 s^2 + c3 s^3` on `s` in `[0, 1]` with the values `p0`, `p1`
/// and the slopes `d0`, `d1` (per unit `s`) at its ends (cubic Hermite interpolation).
struct Hermite([f64; 4]);

impl Hermite {
    fn new(p0: f64, d0: f64, p1: f64, d1: f64) -> Self {
        Self([
            p0,
            d0,
            3.0 * (p1 - p0) - 2.0 * d0 - d1,
            2.0 * (p0 - p1) + d0 + d1,
        ])
    }

    fn at(&self, s: f64) -> f64 {
        let [c0, c1, c2, c3] = self.0;
        c0 + s * (c1 + s * (c2 + s * c3))
    }

    /// Whether the interpolant certainly stays on the `active` side of zero over `[0, 1]`: in
    /// the Hermite basis `p = p0 h00 + p1 h01 + d0 h10 + d1 h11`, the value functions are a
    /// partition of unity on `[0, 1]` and the slope functions are bounded by 4/27 there, so
    /// `p` lies within `4/27 (|d0| + |d1|)` of `[min(p0, p1), max(p0, p1)]`. The usual step,
    /// far from any flank, is settled by this test alone.
    fn stays(p0: f64, d0: f64, p1: f64, d1: f64, active: bool) -> bool {
        let reach = 0.15 * (d0.abs() + d1.abs()) + 1e-12 * (p0.abs() + p1.abs());
        if active {
            p0.min(p1) > reach
        } else {
            p0.max(p1) < -reach
        }
    }

    /// The first root in `(0, 1)` of a cubic whose ends have opposite signs, with the slope
    /// `p'` there: the first of its monotone pieces (between `0`, its stationary points and
    /// `1`) whose end has left the sign of `p(0)`, solved by Newton's method kept inside that
    /// piece by bisection. `None` when the slope there is zero.
    fn first_root(&self) -> Option<(f64, f64)> {
        let [c0, c1, c2, c3] = self.0;
        let side = c0 > 0.0;
        let slope = |s: f64| c1 + s * (2.0 * c2 + s * 3.0 * c3);
        let (mut a, mut b) = (0.0, 1.0);
        for s in self
            .stationary_points()
            .into_iter()
            .filter(|s| *s > 0.0 && *s < 1.0)
        {
            if (self.at(s) > 0.0) != side {
                b = s;
                break;
            }
            a = s;
        }
        let mut s = 0.5 * (a + b);
        for _ in 0..60 {
            let (p, d) = (self.at(s), slope(s));
            if (p > 0.0) == side {
                a = s;
            } else {
                b = s;
            }
            let newton = s - p / d;
            let next = if newton > a && newton < b {
                newton
            } else {
                0.5 * (a + b)
            };
            let done = (next - s).abs() <= 4.0 * f64::EPSILON;
            s = next;
            if done {
                break;
            }
        }
        let d = slope(s);
        (d != 0.0 && d.is_finite()).then_some((s, d))
    }

    /// The roots of `p'`, in increasing order (NaN where there is none).
    fn stationary_points(&self) -> [f64; 2] {
        let [_, c1, c2, c3] = self.0;
        // p'(s) = c1 + 2 c2 s + 3 c3 s^2, its roots by the cancellation-free quadratic formula.
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
        if qa == 0.0 {
            return [if qb != 0.0 { -qc / qb } else { f64::NAN }, f64::NAN];
        }
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return [f64::NAN; 2];
        }
        let q = -0.5 * (qb + qb.signum() * disc.sqrt());
        let mut roots = [q / qa, if q == 0.0 { f64::NAN } else { qc / q }];
        if roots[1] < roots[0] {
            roots.swap(0, 1);
        }
        roots
    }

    /// The first stationary point inside `(0, 1)` at which `p > 0` differs from `active`:
    /// where an interpolant whose ends are on the `active` side is farthest across zero.
    fn first_extremum_across(&self, active: bool) -> Option<f64> {
        self.stationary_points()
            .into_iter()
            .find(|s| *s > 0.0 && *s < 1.0 && (self.at(*s) > 0.0) != active)
    }
}

#[cfg(test)]
mod tests {
    use super::{Hermite, Search};

    /// Runs `search` on `g`; the trials taken and the final bracket.
    fn run(mut search: Search, g: impl Fn(f64) -> f64) -> (usize, f64, f64) {
        let mut trials = 0;
        while let Some(h) = search.next() {
            assert!(h > search.lo && h < search.hi, "{h} outside the bracket");
            search.update(h, g(h));
            trials += 1;
            assert!(trials < 200, "the search does not end");
        }
        (trials, search.lo, search.hi)
    }

    #[test]
    fn the_search_closes_its_bracket_on_the_crossing() {
        // A smooth event function along the trial length, crossing at r, its slope changing by
        // 30 % over the span: the bracket ends at most `width` wide around r, with its end `hi`
        // past it.
        let (span, r, width) = (1e-4, 2.730243333e-5, 1e-14);
        let g = |h: f64| (h - r) * (1.0 + 3e3 * h);
        let (trials, lo, hi) = run(Search::new(span, g(0.0), g(span), width), g);
        assert!(
            hi - lo <= width && lo < r && r <= hi,
            "[{lo}, {hi}] against {r}"
        );
        assert!(g(hi) > 0.0 && g(lo) <= 0.0);
        // Secant convergence from the bracket's secant, then two trials across the crossing.
        assert!(trials <= 6, "{trials} trials");
        // Aimed at an estimate 1e-5 of the span off, with the slope there, it takes fewer.
        let mut aimed = Search::new(span, g(0.0), g(span), width);
        let slope = (g(r + 1e-9) - g(r - 1e-9)) / 2e-9;
        aimed.aim(r + 1e-9, slope);
        let (fewer, lo, hi) = run(aimed, g);
        assert!(hi - lo <= width && lo < r && r <= hi);
        assert!(
            fewer < trials && fewer <= 4,
            "{fewer} trials aimed, {trials} not"
        );
    }

    #[test]
    fn the_search_ends_where_the_secant_crawls() {
        // A crossing at zero slope, g = (h - r)^3, and one whose side beyond is flat: the
        // bisections bound the trials (at most 5 a halving of the bracket).
        let (span, r, width) = (1.0f64, 0.3, 1e-10);
        let halvings = (span / width).log2().ceil() as usize;
        for g in [
            &(|h: f64| (h - r).powi(3)) as &dyn Fn(f64) -> f64,
            &|h: f64| if h < r { h - r } else { 1e-300 },
        ] {
            let (trials, lo, hi) = run(Search::new(span, g(0.0), g(span), width), g);
            assert!(
                hi - lo <= width && lo < r && r <= hi + width,
                "[{lo}, {hi}]"
            );
            assert!(trials <= 5 * halvings, "{trials} trials");
        }
    }

    #[test]
    fn the_interpolants_first_root_is_found_with_its_slope() {
        // p = 8 (s - 0.2)(s - 0.5)(s - 0.9): three roots in (0, 1); the first is wanted, from
        // both signs of p(0).
        for k in [8.0, -8.0] {
            let p = |s: f64| k * (s - 0.2) * (s - 0.5) * (s - 0.9);
            let d = |s: f64| {
                k * ((s - 0.5) * (s - 0.9) + (s - 0.2) * (s - 0.9) + (s - 0.2) * (s - 0.5))
            };
            let cubic = Hermite::new(p(0.0), d(0.0), p(1.0), d(1.0));
            let (s, slope) = cubic.first_root().unwrap();
            assert!((s - 0.2).abs() < 1e-15, "{s}");
            assert!((slope - d(0.2)).abs() < 1e-13 * d(0.2).abs(), "{slope}");
        }
        // A monotone cubic has its one root: p = -1 + s + 3 s^2 - 2 s^3 at s = 1/2.
        let (s, _) = Hermite::new(-1.0, 1.0, 1.0, 1.0).first_root().unwrap();
        assert!((s - 0.5).abs() < 1e-14, "{s}");
    }

    #[test]
    fn the_interpolant_finds_an_excursion_between_two_ends_on_one_side() {
        // p(s) = 1 - 4 (s - 1/2)^2 - 0.5: ends at -0.5, up to +0.5 at s = 1/2.
        let p = Hermite::new(-0.5, 4.0, -0.5, -4.0);
        assert!((p.at(0.5) - 0.5).abs() < 1e-15);
        assert_eq!(p.first_extremum_across(false), Some(0.5));
        // Seen from the active side it never leaves it there (its low points are the ends).
        assert_eq!(p.first_extremum_across(true), None);
        // Lowered below zero, nothing crosses.
        assert_eq!(
            Hermite::new(-1.5, 4.0, -1.5, -4.0).first_extremum_across(false),
            None
        );
        // A monotone cubic has no stationary point inside.
        assert_eq!(
            Hermite::new(-1.0, 1.0, 1.0, 1.0).first_extremum_across(false),
            None
        );
        // With c3 != 0: p = -0.05 + s - 3 s^2 + 2 s^3 peaks at s = (1 - sqrt(1/3))/2, at 0.046.
        let p = Hermite::new(-0.05, 1.0, -0.05, 1.0);
        let s = p.first_extremum_across(false).unwrap();
        assert!((s - 0.5 * (1.0 - (1.0f64 / 3.0).sqrt())).abs() < 1e-15);
    }

    /// The bound never settles a case that the roots would find: over random ends and slopes,
    /// wherever `stays` holds, the interpolant sampled finely keeps its side, and its tightness
    /// shows on the extreme case `h10 = 4/27` at `s = 1/3`.
    #[test]
    fn the_stay_bound_is_never_wrong() {
        let mut next = crate::uniform(0x2545_f491_4f6c_dd1d);
        let mut settled = 0;
        for _ in 0..20_000 {
            let (p0, d0, p1, d1) = (next(), 4.0 * next(), next(), 4.0 * next());
            for active in [false, true] {
                if Hermite::stays(p0, d0, p1, d1, active) {
                    settled += 1;
                    let p = Hermite::new(p0, d0, p1, d1);
                    assert!((0..=1000).all(|k| (p.at(k as f64 / 1000.0) > 0.0) == active));
                    assert_eq!(p.first_extremum_across(active), None);
                }
            }
        }
        assert!(settled > 2_000, "{settled}");
        // p0 = p1 = 0.148, d0 = -1, d1 = 0 dips to 0.148 - 4/27 = -1.5e-4 at s = 1/3.
        let p = Hermite::new(0.148, -1.0, 0.148, 0.0);
        assert!(p.at(1.0 / 3.0) < 0.0 && !Hermite::stays(0.148, -1.0, 0.148, 0.0, true));
    }
}
