//! Event location: the crossing of an event function inside a converged step, landed on.

use super::Stepper;
use super::newton::Cache;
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
            span = h;
        }
        let (first, it) = self.earliest_crossing(span, width)?;
        iterations += it;
        if first > 0.0 {
            let t = self.now.t + first;
            iterations += self.try_step(t, Side::After, Cache::Use)?;
            self.commit(t, Side::After, observer);
            self.system
                .events(&self.now.at(), &self.now.u, &self.now.v, &mut self.g_end);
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

    /// The earliest crossing, as a step from the committed state, over the events that left
    /// their regime by `span`, located to `width`, with the Newton iterations spent; `0` when
    /// an event is already past its flank at the start (a graze right after a switch). An event
    /// that has not changed sign by the end of the earliest bracket found so far crosses after
    /// it (its search would only confirm that bracket's end): it is not searched.
    fn earliest_crossing(&mut self, span: f64, width: f64) -> Result<(f64, usize), Error> {
        let mut first = span;
        let mut iterations = 0;
        self.g_first.copy_from_slice(&self.g_end);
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
            if first == 0.0 || (self.g_first[i] > 0.0) == (g0 > 0.0) {
                continue;
            }
            let (h, it) = self.crossing(i, span.min(first), g0, g1, width)?;
            iterations += it;
            first = first.min(h);
        }
        Ok((first, iterations))
    }

    /// The step length at which the cubic Hermite interpolant of the converged trial step to
    /// `t1` (through the event functions and their rates at both ends) is farthest across zero
    /// for the earliest event that leaves its regime there although both ends stay in it, if
    /// any lies more than `width` into the step. `None` when the system gives no rates.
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

    /// The step length `h` in `(0, hi]` at which event `i` changes sign along the frozen
    /// regime, by regula falsi with the Illinois modification (Dahlquist & Bjorck, Numerical
    /// Methods, sec. 6.2), bracketed to `width`; returns the end of the bracket past the
    /// crossing and the Newton iterations spent, and leaves the event functions at that end in
    /// `g_first` when the bracket moved.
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
        // Trials since the bracket last halved: past two, the next one bisects, so that the
        // search ends even where the secant crawls (a crossing at zero slope, an end at g = 0).
        let (mut slow, mut halved_at) = (0, hi - lo);
        for _ in 0..200 {
            if hi - lo <= width {
                break;
            }
            // The secant through the bracket's ends, kept half the target width inside them so
            // that a trial next to the crossing closes the bracket; bisection if it is not a number
            // or the bracket has been slow to shrink.
            let h = lo + (hi - lo) * g_lo / (g_lo - g_hi);
            let h = if h.is_nan() || slow >= 2 {
                0.5 * (lo + hi)
            } else {
                h.clamp(lo + 0.5 * width, hi - 0.5 * width)
            };
            let t = self.now.t + h;
            iterations += self.try_step(t, Side::After, Cache::Bypass)?;
            self.system.events(
                &self.now.at_time(t),
                &self.trial.u,
                &self.trial.v,
                &mut self.g_end,
            );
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
                self.g_first.copy_from_slice(&self.g_end);
                if side == 1 {
                    g_lo *= 0.5;
                }
                side = 1;
            }
            if hi - lo <= 0.5 * halved_at {
                (slow, halved_at) = (0, hi - lo);
            } else {
                slow += 1;
            }
        }
        Ok((hi, iterations))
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

    /// The first stationary point inside `(0, 1)` at which `p > 0` differs from `active`:
    /// where an interpolant whose ends are on the `active` side is farthest across zero.
    fn first_extremum_across(&self, active: bool) -> Option<f64> {
        let [_, c1, c2, c3] = self.0;
        // p'(s) = c1 + 2 c2 s + 3 c3 s^2, its roots by the cancellation-free quadratic formula.
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
        let mut roots = [f64::NAN; 2];
        if qa == 0.0 {
            if qb != 0.0 {
                roots[0] = -qc / qb;
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                return None;
            }
            let q = -0.5 * (qb + qb.signum() * disc.sqrt());
            roots = [q / qa, if q == 0.0 { f64::NAN } else { qc / q }];
            if roots[1] < roots[0] {
                roots.swap(0, 1);
            }
        }
        roots
            .into_iter()
            .find(|s| *s > 0.0 && *s < 1.0 && (self.at(*s) > 0.0) != active)
    }
}

#[cfg(test)]
mod tests {
    use super::Hermite;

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
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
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
