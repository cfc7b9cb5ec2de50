//! What each step of a branch's continuation adds between its two nodes: the grid
//! frequencies it passes, landed on, the bifurcation marked on its end, and a grazing located
//! on a point of its own.

use drivetrain::Valid;

use super::branch::{Bifurcation, Continuation, Node, Point};
use super::{Shooting, shoot};
use crate::Failure;

/// What one step of the continuation adds to the branch: the points landed on between its
/// nodes (grid frequencies, a grazing), the bifurcation marked on its end node, and the grid
/// points that could not be landed on.
#[derive(Default)]
pub(super) struct Segment {
    pub(super) points: Vec<Point>,
    pub(super) bifurcation: Option<(Bifurcation, f64)>,
    pub(super) failures: Vec<String>,
}

/// The step from node `a` to node `b` (measured as `pa`, `pb`): see [`Segment`]. A grazing
/// is located by the secant method on the extreme `delta`'s distance to the flank, each
/// iterate an orbit shot at its frequency, and reported on a point of its own at the
/// frequency found; the other bifurcations are marked on `b`.
#[allow(clippy::too_many_arguments)]
pub(super) fn segment(
    model: &Valid,
    source: &str,
    spec: &Continuation,
    system: &drivetrain::Drivetrain,
    (a, b): (&Node, &Node),
    (pa, pb): (&Point, &Point),
) -> Segment {
    let (fa, fb) = (a.orbit.frequency_hz, b.orbit.frequency_hz);
    let (lo, hi) = spec.range;
    let mut out = Segment::default();
    let mut between: Vec<f64> = spec
        .grid
        .iter()
        .copied()
        .filter(|g| (fa - g) * (fb - g) < 0.0)
        .collect();
    between.sort_by(|x, y| (x - fa).abs().total_cmp(&(y - fa).abs()));
    for g in between {
        match land(model, source, spec, a, b, g, true) {
            Ok(p) => out.points.push(p),
            Err(why) => out
                .failures
                .push(format!("the grid point at {g} Hz was not landed on: {why}")),
        }
    }
    let (ds, rates) = a.step_to(b);
    let mut found = super::detect::between(a, b, rates, ds);
    if let Some(test) = super::detect::grazing(pa, pb, system) {
        let hz = locate_grazing(model, source, spec, (a, b), test);
        if (lo..=hi).contains(&hz)
            && let Ok(mut p) = land(model, source, spec, a, b, hz, false)
        {
            p.bifurcation = Some(Bifurcation::Grazing);
            p.bifurcation_hz = Some(hz);
            out.points.push(p);
            out.points.sort_by(|x, y| {
                (x.orbit.frequency_hz - fa)
                    .abs()
                    .total_cmp(&(y.orbit.frequency_hz - fa).abs())
            });
        } else {
            found = found.or(Some((Bifurcation::Grazing, hz)));
        }
    }
    out.bifurcation = found;
    out
}

/// The frequency where `test` (a mesh's extreme `delta` against a flank) is zero between
/// `a` and `b`, by the secant method with a bracket (regula falsi, Illinois), each value from
/// the orbit shot at its frequency; the linear interpolation if a shot fails.
fn locate_grazing(
    model: &Valid,
    source: &str,
    spec: &Continuation,
    (a, b): (&Node, &Node),
    test: super::detect::Graze,
) -> f64 {
    let (mut f0, mut f1) = (a.orbit.frequency_hz, b.orbit.frequency_hz);
    let (mut g0, mut g1) = (test.at_a, test.at_b);
    let mut f = f0 + (f1 - f0) * g0 / (g0 - g1);
    for _ in 0..8 {
        let Ok(p) = land(model, source, spec, a, b, f, false) else {
            break;
        };
        let g = test.value(&p);
        if g.abs() <= 1e-9 * test.scale() {
            break;
        }
        if (g > 0.0) == (g0 > 0.0) {
            (f0, g0) = (f, g);
            g1 *= 0.5;
        } else {
            (f1, g1) = (f, g);
            g0 *= 0.5;
        }
        f = f0 + (f1 - f0) * g0 / (g0 - g1);
    }
    f
}

/// The orbit at frequency `g` (a grid point if `grid`), between nodes `a` and `b`: shot at
/// `g` from the state interpolated between theirs.
fn land(
    model: &Valid,
    source: &str,
    spec: &Continuation,
    a: &Node,
    b: &Node,
    g: f64,
    grid: bool,
) -> Result<Point, Failure> {
    let (fa, fb) = (a.orbit.frequency_hz, b.orbit.frequency_hz);
    let x = (g - fa) / (fb - fa);
    let mix = |p: &[f64], q: &[f64]| -> Vec<f64> {
        p.iter().zip(q).map(|(p, q)| p + x * (q - p)).collect()
    };
    let u = mix(&a.orbit.u, &b.orbit.u);
    let v = mix(&a.orbit.v, &b.orbit.v);
    let shooting = Shooting {
        frequency_hz: g,
        ..spec.shooting.clone()
    };
    let orbit = shoot(model, source, &shooting, Some((&u, &v)))?;
    super::measure::point(model, source, &spec.shooting, &orbit, grid)
}
