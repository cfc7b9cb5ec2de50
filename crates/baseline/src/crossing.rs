//! The crossing search of a located contact switch, as the general stepper runs it: a secant
//! aimed past the estimate and kept inside a bracket, its first trial aimed at the root of the
//! step's cubic Hermite interpolant.

/// The search for a sign change of `g(h)` on `(0, hi]`, each value a trial step of length
/// `h`: the bracket, the last trial and the slope of `g` there. Each trial is aimed at the root
/// of the line through the last trial with that slope (the secant of the last two trials), or
/// at the bracket's secant where that leaves the bracket, and placed `0.4 width` past the aim,
/// away from the last trial's side (past it while the secant converges); it bisects where the
/// bracket has not halved in two trials and `|g|` did not halve in the last, or has not halved
/// in four. It ends once the bracket is `width` wide, or at a trial past the crossing whose
/// secant correction is within `width`, when `|g|` fell to at most `SHRINK` of the value
/// before it at the trial before and at one of its neighbours.
pub(crate) struct Search {
    lo: f64,
    /// The bracket's end past the crossing.
    pub(crate) hi: f64,
    g_lo: f64,
    g_hi: f64,
    width: f64,
    last: (f64, f64),
    slope: f64,
    aimed: bool,
    g_before: f64,
    slow: u32,
    halved_at: f64,
    g_last: f64,
    /// Whether `|g|` fell to `SHRINK` of the value before it: bit 0 the last trial.
    falls: u8,
    converged: bool,
}

const SHRINK: f64 = 0.01;

impl Search {
    pub(crate) fn new(hi: f64, g_lo: f64, g_hi: f64, width: f64) -> Self {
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

    /// Aims the first trial at `h`, where `g` has the slope `slope`.
    pub(crate) fn aim(&mut self, h: f64, slope: f64) {
        if h > self.lo && h < self.hi && slope.is_finite() && slope != 0.0 {
            (self.last, self.slope, self.aimed) = ((h, 0.0), slope, true);
        }
    }

    /// The next trial's step length, `None` once the search has ended.
    pub(crate) fn next(&self) -> Option<f64> {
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
        let past = if self.aimed || self.falls & 1 == 1 || (g > 0.0) == (self.g_lo > 0.0) {
            0.4 * w
        } else {
            -0.4 * w
        };
        Some((aim + past).clamp(lo + 0.5 * w, hi - 0.5 * w))
    }

    /// Takes the trial `g(h)` in; whether it is the bracket's new end past the crossing.
    pub(crate) fn update(&mut self, h: f64, g: f64) -> bool {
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
        if past && (self.falls & 0b011 == 0b011 || self.falls & 0b110 == 0b110) {
            let correction = g / self.slope;
            self.converged =
                correction >= 0.0 && correction <= self.width && h - correction > self.lo;
        }
        past
    }
}

/// The cubic Hermite interpolant on `[0, 1]` with end values `p0`, `p1` and end slopes `d0`,
/// `d1`: its coefficients.
pub(crate) fn hermite(p0: f64, d0: f64, p1: f64, d1: f64) -> [f64; 4] {
    [
        p0,
        d0,
        3.0 * (p1 - p0) - 2.0 * d0 - d1,
        2.0 * (p0 - p1) + d0 + d1,
    ]
}

/// The roots of the cubic's derivative, increasing (NaN where there is none).
pub(crate) fn stationary_points(c: &[f64; 4]) -> [f64; 2] {
    let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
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

/// The cubic's value at `s`.
pub(crate) fn at(c: &[f64; 4], s: f64) -> f64 {
    c[0] + s * (c[1] + s * (c[2] + s * c[3]))
}

/// The first root in `(0, 1)` of the cubic and its slope there: Newton's method on the first
/// monotone piece whose end has left the sign of `p(0)`, kept inside it by bisection.
pub(crate) fn first_root(c: &[f64; 4]) -> Option<(f64, f64)> {
    let side = c[0] > 0.0;
    let slope = |s: f64| c[1] + s * (2.0 * c[2] + s * 3.0 * c[3]);
    let (mut a, mut b) = (0.0, 1.0);
    for s in stationary_points(c)
        .into_iter()
        .filter(|s| *s > 0.0 && *s < 1.0)
    {
        if (at(c, s) > 0.0) != side {
            b = s;
            break;
        }
        a = s;
    }
    let mut s = 0.5 * (a + b);
    for _ in 0..60 {
        let (p, d) = (at(c, s), slope(s));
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
