//! Bifurcations between two consecutive points of a branch, from test functions that change
//! sign across them (Seydel, Practical Bifurcation and Stability Analysis, 3rd ed., 2010,
//! secs. 7.4-7.6; Kuznetsov, Elements of Applied Bifurcation Theory, 3rd ed., 2004, sec. 10.2),
//! each located by interpolating its test function to zero.

use drivetrain::Drivetrain;

use super::Point;
use super::branch::{Bifurcation, Node};

/// A multiplier is real when its imaginary part is below this fraction of its modulus.
const REAL: f64 = 1e-9;

/// The first bifurcation found between `a` and `b`, a step `ds` apart with the tangents'
/// frequency components `ta` and `tb` (in one scaling), with its frequency interpolated: a
/// fold (the tangent's frequency component changes sign; the
/// frequency from the cubic through both ends and their slopes, at the component's zero), a
/// period doubling (a real multiplier passes -1), a Neimark-Sacker point (the count of
/// complex multipliers outside the unit circle changes); grazing has its own test,
/// [`grazing`].
pub(super) fn between(
    a: &Node,
    b: &Node,
    (ta, tb): (f64, f64),
    ds: f64,
) -> Option<(Bifurcation, f64)> {
    let (fa, fb) = (a.orbit.frequency_hz, b.orbit.frequency_hz);
    let lerp = |x: f64| fa + x * (fb - fa);
    if ta * tb < 0.0 {
        let x = ta / (ta - tb);
        // Cubic Hermite interpolation of f(s) over the step.
        let (h00, h10, h01, h11) = (
            2.0 * x.powi(3) - 3.0 * x * x + 1.0,
            x.powi(3) - 2.0 * x * x + x,
            -2.0 * x.powi(3) + 3.0 * x * x,
            x.powi(3) - x * x,
        );
        return Some((
            Bifurcation::Fold,
            h00 * fa + h10 * ta * ds + h01 * fb + h11 * tb * ds,
        ));
    }
    let (ma, mb) = (&a.orbit.multipliers, &b.orbit.multipliers);
    // The multiplier nearest -1, its real part: a real one where there is one (a pair that
    // has just met on the negative axis, or is about to, stands for it otherwise).
    let flip = |m: &[[f64; 2]]| {
        let real = m
            .iter()
            .filter(|[re, im]| im.abs() <= REAL * re.hypot(*im))
            .map(|[re, _]| *re)
            .min_by(|x, y| (x + 1.0).abs().total_cmp(&(y + 1.0).abs()));
        real.or_else(|| {
            m.iter()
                .map(|[re, im]| (re + 1.0).hypot(*im))
                .zip(m)
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, [re, _])| *re)
        })
    };
    let sign = |m: &[[f64; 2]]| {
        m.iter()
            .filter(|[re, im]| im.abs() <= REAL * re.hypot(*im))
            .map(|[re, _]| 1.0 + re)
            .product::<f64>()
    };
    if sign(ma) * sign(mb) < 0.0
        && let (Some(x), Some(y)) = (flip(ma), flip(mb))
    {
        return Some((Bifurcation::PeriodDoubling, lerp((x + 1.0) / (x - y))));
    }
    let outside = |m: &[[f64; 2]]| {
        m.iter()
            .filter(|[re, im]| im.abs() > REAL * re.hypot(*im) && re.hypot(*im) > 1.0)
            .count()
    };
    let pair = |m: &[[f64; 2]]| {
        m.iter()
            .filter(|[re, im]| im.abs() > REAL * re.hypot(*im))
            .map(|[re, im]| re.hypot(*im))
            .fold(f64::NAN, f64::max)
    };
    if outside(ma) != outside(mb) {
        let (x, y) = (pair(ma), pair(mb));
        return Some((Bifurcation::NeimarkSacker, lerp((x - 1.0) / (x - y))));
    }
    None
}

/// A mesh's extreme `delta` against one of its flanks, on both ends of a step where it
/// changes sign: where contact with that flank appears or disappears along the branch.
#[derive(Clone, Copy, Debug)]
pub(super) struct Graze {
    mesh: usize,
    flank: f64,
    /// The largest `delta` (else the smallest).
    max: bool,
    pub(super) at_a: f64,
    pub(super) at_b: f64,
}

impl Graze {
    /// The test's value at a point.
    pub(super) fn value(&self, p: &Point) -> f64 {
        let m = &p.meshes[self.mesh];
        (if self.max { m.delta_max } else { m.delta_min }) - self.flank
    }

    /// The scale the value is located against: the flank's distance from the centre.
    pub(super) fn scale(&self) -> f64 {
        self.flank.abs()
    }
}

/// The first grazing between `pa` and `pb`: a mesh's smallest or largest `delta` crossing a
/// flank, `+-b` (Nordmark 1991 for the impact oscillator's grazing; Comparin & Singh 1989
/// for the impact pair's no-impact to single-sided boundary).
pub(super) fn grazing(pa: &Point, pb: &Point, system: &Drivetrain) -> Option<Graze> {
    for (m, (ra, rb)) in pa.meshes.iter().zip(&pb.meshes).enumerate() {
        let half = system.half_clearance(m);
        for flank in [half, -half] {
            for (max, x, y) in [
                (false, ra.delta_min - flank, rb.delta_min - flank),
                (true, ra.delta_max - flank, rb.delta_max - flank),
            ] {
                if x * y < 0.0 {
                    return Some(Graze {
                        mesh: m,
                        flank,
                        max,
                        at_a: x,
                        at_b: y,
                    });
                }
            }
        }
    }
    None
}
