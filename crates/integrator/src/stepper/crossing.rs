//! The crossing search's arithmetic: the secant search on the step length and the cubic
//! Hermite interpolant of an event function over a step, which aims its first trial and
//! checks a step for a crossing inside it.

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
///
/// **Ending on the secant's correction.** The search also ends at a trial past the crossing
/// whose secant correction `g / slope` puts the crossing less than `width` before it, once the
/// secant is seen to converge: `|g|` fell to at most [`SHRINK`] of the value before it at the
/// trial before this one and at one of its neighbours (the first trial's value is compared
/// with the bracket's end). Near a simple crossing the secant's errors follow
/// `e_k ~ c e_(k-1) e_(k-2)` (`c = g'' / 2 g'`; Dahlquist & Bjorck, sec. 6.3), so a fall
/// `|g_j / g_(j-1)| ~ e_j / e_(j-1) ~ c e_(j-2)` at the trial `j = k - 1` bounds the relative
/// error `c (e_k + e_(k-1))` of the slope through the last two trials, and with it the
/// correction's, whatever `g_k` is (it may be at round-off). Two falls in a row keep a side
/// where `g` is flat or zero from ending it: there the trials alternate between a fall onto
/// the flat side and a rise off it. While the secant converges, each trial is placed past the
/// aim, so that the trial that meets the crossing to within `0.4 width` is the one the search
/// ends on, without a second on the near side.
#[derive(Clone, Copy, Debug)]
pub(super) struct Search {
    lo: f64,
    pub(super) hi: f64,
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
    /// `|g|` of the last trial (of the bracket's end `hi` before the first); whether `|g|`
    /// fell to at most [`SHRINK`] of the value before it, at the last trial (bit 0) and at
    /// the two before it (bits 1, 2); whether the last trial's secant correction ended the
    /// search.
    g_last: f64,
    falls: u8,
    converged: bool,
}

/// The fall of `|g|` from one trial to the next at which the secant is taken to converge (the
/// slope then right to about this fraction): see [`Search`].
const SHRINK: f64 = 0.01;

impl Search {
    /// The search of a crossing between `g(0) = g_lo` and `g(hi) = g_hi`, of opposite signs,
    /// to `width`.
    pub(super) fn new(hi: f64, g_lo: f64, g_hi: f64, width: f64) -> Self {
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
            g_last: g_hi.abs(),
            falls: 0,
            converged: false,
        }
    }

    /// Aims the first trial at `h` (an estimate of the crossing, with the slope of `g` there):
    /// the next trial's slope is this one too.
    pub(super) fn aim(&mut self, h: f64, slope: f64) {
        if h > self.lo && h < self.hi && slope.is_finite() && slope != 0.0 {
            (self.last, self.slope, self.aimed) = ((h, 0.0), slope, true);
        }
    }

    /// The next trial's step length, `None` once the bracket is `width` wide or the last
    /// trial's correction puts the crossing within `width` before `hi`.
    pub(super) fn next(&self) -> Option<f64> {
        let (lo, hi, w) = (self.lo, self.hi, self.width);
        if hi - lo <= w || self.converged {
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
        // Past the aim: away from the side of the last trial, or towards the end `hi` from
        // an aimed estimate and while the secant converges.
        let past = if self.aimed || self.falls & 1 == 1 || (g > 0.0) == (self.g_lo > 0.0) {
            0.4 * w
        } else {
            -0.4 * w
        };
        Some((aim + past).clamp(lo + 0.5 * w, hi - 0.5 * w))
    }

    /// Takes the trial `g(h)` in; whether it became the bracket's end past the crossing.
    pub(super) fn update(&mut self, h: f64, g: f64) -> bool {
        let past = (g > 0.0) != (self.g_lo > 0.0);
        self.falls = (self.falls << 1 | u8::from(g.abs() <= SHRINK * self.g_last)) & 0b111;
        self.g_last = g.abs();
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
        let converging = self.falls & 0b011 == 0b011 || self.falls & 0b110 == 0b110;
        if past && converging {
            // The secant's correction: the crossing lies `g / slope` before this trial.
            let correction = g / self.slope;
            self.converged =
                correction >= 0.0 && correction <= self.width && h - correction > self.lo;
        }
        past
    }
}

/// The cubic `p(s) = c0 + c1 s + c2 s^2 + c3 s^3` on `s` in `[0, 1]` with the values `p0`, `p1`
/// and the slopes `d0`, `d1` (per unit `s`) at its ends (cubic Hermite interpolation).
pub(super) struct Hermite([f64; 4]);

impl Hermite {
    pub(super) fn new(p0: f64, d0: f64, p1: f64, d1: f64) -> Self {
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
    pub(super) fn stays(p0: f64, d0: f64, p1: f64, d1: f64, active: bool) -> bool {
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
    pub(super) fn first_root(&self) -> Option<(f64, f64)> {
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
    pub(super) fn first_extremum_across(&self, active: bool) -> Option<f64> {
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
        // 30 % over the span: the search ends with its end `hi` past r and at most `width`
        // beyond it.
        let (span, r, width) = (1e-4, 2.730243333e-5, 1e-14);
        let g = |h: f64| (h - r) * (1.0 + 3e3 * h);
        let (trials, lo, hi) = run(Search::new(span, g(0.0), g(span), width), g);
        assert!(
            lo < r && r <= hi && hi - r <= width,
            "[{lo}, {hi}] against {r}"
        );
        assert!(g(hi) > 0.0 && g(lo) <= 0.0);
        // Secant convergence from the bracket's secant, ending on the trial past the crossing
        // whose correction is within `width` (closing the bracket from both sides takes 6).
        assert!(trials <= 5, "{trials} trials");
        // Aimed at an estimate 1e-5 of the span off, with the slope there, it takes fewer.
        let mut aimed = Search::new(span, g(0.0), g(span), width);
        let slope = (g(r + 1e-9) - g(r - 1e-9)) / 2e-9;
        aimed.aim(r + 1e-9, slope);
        let (fewer, lo, hi) = run(aimed, g);
        assert!(lo < r && r <= hi && hi - r <= width, "[{lo}, {hi}]");
        assert!(
            fewer < trials && fewer <= 2,
            "{fewer} trials aimed, {trials} not"
        );
    }

    #[test]
    fn the_search_ends_where_the_secant_crawls() {
        // A crossing at zero slope, g = (h - r)^3, and one whose side beyond is flat: the
        // bisections bound the trials (at most 5 a halving of the bracket), and neither ends
        // on a secant correction (the flat side's trials alternate a fall and a rise of |g|,
        // the cubic's |g| falls by a constant factor, above `SHRINK`): the bracket closes.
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
