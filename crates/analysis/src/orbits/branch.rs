//! Pseudo-arclength continuation of a periodic orbit in the load's frequency (Keller 1977;
//! Seydel, Practical Bifurcation and Stability Analysis, 3rd ed., 2010, sec. 4.4): the
//! unknowns `z = (y, f)`, the start of the period and the frequency, are predicted along the
//! branch's unit tangent `t`, `z* = z_k + s t`, and corrected by Newton's method on
//!
//! ```text
//! Phi(y, f) - y = 0,   t . W (z - z*) = 0,
//! [ M - I   dPhi/df ] dz = -[ Phi(y, f) - y    ]
//! [ t^T W           ]       [ t . W (z - z*)   ]
//! ```
//!
//! with `M` the monodromy and `dPhi/df = -dPhi/dT / f^2` its column of the period, both from
//! the chain ([`integrator::Monodromy`]), and `W` a diagonal scaling that weighs the state by
//! the start orbit's size and the frequency by the range. The tangent at a new point solves
//! the same matrix with the old tangent as its last row, so that it turns with the branch: at
//! a fold its frequency component changes sign. The step grows after an easy correction and
//! halves after a failed one, down to a smallest step where the branch ends with the reason.

use rayon::prelude::*;
use serde::Serialize;

use drivetrain::{Model, Valid};
use faer::Mat;
use faer::linalg::solvers::Solve;

use super::landing::{Segment, segment};
use super::{Orbit, Shooting, shoot, shoot_once};
use crate::Failure;
use crate::frf::{DofResponse, MeshResponse, Regime};

/// What a continuation follows and where.
#[derive(Clone, Debug)]
pub struct Continuation {
    /// The shooting: its `frequency_hz` is the branch's start.
    pub shooting: Shooting,
    /// The frequency range (Hz) the branch is followed over.
    pub range: (f64, f64),
    /// Frequencies (Hz) the branch also reports a point at, wherever it passes one.
    pub grid: Vec<f64>,
    /// The most points of the continuation itself, both directions together.
    pub max_points: usize,
}

/// A bifurcation detected between two points of a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bifurcation {
    /// The branch turns back in frequency: a real multiplier passes +1.
    Fold,
    /// A real multiplier passes -1: an orbit of twice the period branches off.
    PeriodDoubling,
    /// A complex pair of multipliers leaves or enters the unit circle: a quasi-periodic
    /// response branches off.
    NeimarkSacker,
    /// Contact with a flank appears or disappears along the branch.
    Grazing,
}

impl Bifurcation {
    /// Its name in the JSON and CSV.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Fold => "fold",
            Self::PeriodDoubling => "period_doubling",
            Self::NeimarkSacker => "neimark_sacker",
            Self::Grazing => "grazing",
        }
    }
}

/// One point of a branch.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Point {
    /// The orbit.
    pub orbit: Orbit,
    /// Whether it is one of the grid frequencies, landed on.
    pub grid: bool,
    /// The bifurcation detected between the previous point of the continuation and this one.
    pub bifurcation: Option<Bifurcation>,
    /// Its frequency, interpolated (Hz).
    pub bifurcation_hz: Option<f64>,
    /// The most severe mesh regime over the orbit.
    pub regime: Regime,
    /// The DOFs' responses over the orbit, as `clunk frf` measures them.
    pub dofs: Vec<DofResponse>,
    /// The meshes' responses.
    pub meshes: Vec<MeshResponse>,
}

/// A branch of periodic orbits, in the order of its arclength.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Branch {
    /// The frequency it was started from (Hz).
    pub start_hz: f64,
    /// Its points, from one end to the other.
    pub points: Vec<Point>,
    /// Why each direction stopped short of the range, if it did.
    pub ended: Vec<String>,
}

/// Smallest, first and largest arclength step, in the scaled norm.
const STEP: [f64; 4] = [1e-5, 0.01, 0.2, 5e-3];
/// The largest first correction, relative to the step.
const DRIFT: f64 = 0.3;
/// The largest turn of the tangent over one step (rad).
const TURN: f64 = 1.0;
/// Corrector iterations at most.
const CORRECTOR: u32 = 8;
/// Corrector iterations at or below which the step grows.
const EASY: u32 = 3;

/// The branch through the settled orbit at the start frequency, followed both ways over the
/// range, with the grid frequencies landed on and the bifurcations marked.
///
/// # Errors
/// The failures of [`shoot`] at the start: the branch needs its first orbit. Later failures
/// end a direction and are recorded in [`Branch::ended`].
pub fn follow(
    model: &Valid,
    source: &str,
    spec: &Continuation,
    start: (&[f64], &[f64]),
    progress: &(dyn Fn() + Sync),
) -> Result<Branch, Failure> {
    let first = shoot(model, source, &spec.shooting, Some(start))?;
    let Some(slope) = first.slope.clone() else {
        return Err(Failure::Field {
            model: source.to_owned(),
            field: "drives".into(),
            expected: "a model without prescribed motion: the continuation follows the \
                       frequency of a load alone"
                .into(),
        });
    };
    let scale = Scale::of(&first, spec.range);
    let mut tangent: Vec<f64> = slope.iter().copied().chain([1.0]).collect();
    scale.normalise(&mut tangent);
    let seed = Node {
        orbit: first,
        tangent,
        scale,
    };
    let budget = spec.max_points.max(2) / 2;
    // The two directions at once, one core each.
    let mut halves: Vec<(Vec<Node>, Option<String>)> = std::thread::scope(|scope| {
        let walks: Vec<_> = [-1.0, 1.0]
            .map(|sign| {
                let seed = &seed;
                scope.spawn(move || walk(model, source, spec, seed, sign, budget, progress))
            })
            .into_iter()
            .collect();
        walks
            .into_iter()
            .map(|w| {
                w.join()
                    .unwrap_or_else(|_| (Vec::new(), Some("a direction panicked".into())))
            })
            .collect()
    });
    let mut ended: Vec<String> = halves.iter().filter_map(|(_, why)| why.clone()).collect();
    let halves: Vec<Vec<Node>> = halves.drain(..).map(|(n, _)| n).collect();
    let mut halves = halves;
    // The way down is read backwards: its tangents turned to point along the branch.
    let mut nodes: Vec<Node> = halves
        .remove(0)
        .into_iter()
        .rev()
        .map(|mut n| {
            n.tangent.iter_mut().for_each(|x| *x = -*x);
            n
        })
        .collect();
    nodes.push(seed);
    nodes.extend(halves.remove(0));
    let points = assemble(model, source, spec, &nodes, &mut ended)?;
    Ok(Branch {
        start_hz: spec.shooting.frequency_hz,
        points,
        ended,
    })
}

/// A point of the continuation: its orbit and the unit tangent of the branch there.
#[derive(Clone)]
pub(super) struct Node {
    pub(super) orbit: Orbit,
    /// The unit tangent in the node's own scaling.
    tangent: Vec<f64>,
    scale: Scale,
}

impl Node {
    /// `df/ds`: the tangent's frequency component.
    pub(super) fn frequency_rate(&self) -> f64 {
        self.tangent[self.tangent.len() - 1]
    }

    /// The step to `b` in this node's scaling, and both tangents' frequency components in it.
    pub(super) fn step_to(&self, b: &Node) -> (f64, (f64, f64)) {
        let d: Vec<f64> = b.z().iter().zip(self.z()).map(|(x, y)| x - y).collect();
        let mut tb = b.tangent.clone();
        self.scale.normalise(&mut tb);
        (
            self.scale.dot(&d, &d).sqrt(),
            (self.frequency_rate(), tb[tb.len() - 1]),
        )
    }

    pub(super) fn z(&self) -> Vec<f64> {
        let o = &self.orbit;
        o.u.iter()
            .chain(&o.v)
            .copied()
            .chain([o.frequency_hz])
            .collect()
    }
}

/// The diagonal scaling `W` of `z = (u, v, f)`, each node's from its own orbit, for the step
/// that leaves it.
#[derive(Clone)]
struct Scale {
    w: Vec<f64>,
}

impl Scale {
    /// The orbit's largest amplitude of displacement and of velocity (half their
    /// peak-to-peak over the period), and the frequency range: a step of 1 moves the orbit by
    /// about its own size, or the frequency by the range.
    fn of(orbit: &Orbit, range: (f64, f64)) -> Self {
        let k = orbit.u.len();
        let span = (range.1 - range.0).abs().max(f64::MIN_POSITIVE);
        let size = |r: std::ops::Range<usize>| {
            r.map(|i| orbit.amplitudes[i])
                .fold(0.0f64, f64::max)
                .max(1e-300)
        };
        let (su, sv) = (size(0..k), size(k..2 * k));
        let mut w = vec![1.0 / su; k];
        w.extend(vec![1.0 / sv; k]);
        w.push(1.0 / span);
        Self { w }
    }

    fn dot(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.w)
            .map(|((x, y), w)| x * y * w * w)
            .sum()
    }

    fn normalise(&self, t: &mut [f64]) {
        let n = self.dot(t, t).sqrt();
        t.iter_mut().for_each(|x| *x /= n);
    }
}

/// One direction from `seed` (`sign` of the frequency's first move), until the range's end,
/// the budget, or a step that cannot be corrected: the nodes and, if it stopped short, why.
#[allow(clippy::too_many_arguments)]
fn walk(
    model: &Model,
    source: &str,
    spec: &Continuation,
    seed: &Node,
    sign: f64,
    budget: usize,
    progress: &(dyn Fn() + Sync),
) -> (Vec<Node>, Option<String>) {
    let (lo, hi) = spec.range;
    let mut nodes = Vec::new();
    let mut last = seed.clone();
    last.tangent.iter_mut().for_each(|x| *x *= sign);
    let mut step = STEP[1];
    while nodes.len() < budget {
        match correct(model, source, spec, &last, step) {
            // The orbit's events change over the step: contact appears or disappears, and the
            // branch, smooth on either side, has a corner there. The step that crosses it is
            // taken short, so that the corner and a fold right after it are resolved.
            Ok((node, _)) if node.orbit.events != last.orbit.events && step > STEP[3] => {
                step = (0.25 * step).max(STEP[3]);
            }
            Ok((node, iterations)) => {
                let f = node.orbit.frequency_hz;
                let inside = (lo..=hi).contains(&f);
                nodes.push(node.clone());
                progress();
                if !inside {
                    return (nodes, None);
                }
                if iterations <= EASY {
                    step = (step * 1.5).min(STEP[2]);
                }
                last = node;
            }
            Err(why) => {
                step *= 0.5;
                if step < STEP[0] {
                    let f = last.orbit.frequency_hz;
                    return (
                        nodes,
                        Some(format!(
                            "the branch could not be continued past {f} Hz (step {step:.1e}): {why}"
                        )),
                    );
                }
            }
        }
    }
    let f = last.orbit.frequency_hz;
    (
        nodes,
        Some(format!(
            "the branch stopped at {f} Hz after {budget} points (--max-points)"
        )),
    )
}

/// The next node, a step `s` along the branch from `last`: the predictor and Newton's
/// corrector on the extended system; the node and the iterations taken.
fn correct(
    model: &Model,
    source: &str,
    spec: &Continuation,
    last: &Node,
    s: f64,
) -> Result<(Node, u32), Failure> {
    let (t, scale) = (&last.tangent, &last.scale);
    let predicted: Vec<f64> = last.z().iter().zip(t).map(|(z, t)| z + s * t).collect();
    let mut z = predicted.clone();
    let n = z.len();
    let k = (n - 1) / 2;
    for iteration in 0..=CORRECTOR {
        let f = z[n - 1];
        if !(f.is_finite() && f > 0.0) {
            return Err(Failure::flag(
                "--freq",
                f,
                "a positive frequency on the branch",
            ));
        }
        let shooting = Shooting {
            frequency_hz: f,
            ..spec.shooting.clone()
        };
        let free = last.orbit.dofs.clone();
        let period = shoot_once(model, source, &shooting, &free, &z[..n - 1])?;
        let by_f: Vec<f64> = period
            .by_period
            .as_ref()
            .map(|c| c.iter().map(|x| -x / (f * f)).collect())
            .unwrap_or_default();
        let r: Vec<f64> = period.end.iter().zip(&z).map(|(a, b)| a - b).collect();
        let size = super::relative(&r, &z[..n - 1], &period.end);
        let along: Vec<f64> = z.iter().zip(&predicted).map(|(a, b)| a - b).collect();
        let off = scale.dot(t, &along);
        let j = extended(&period.monodromy, &by_f, &scale.w, t);
        let rhs = Mat::from_fn(n, 1, |i, _| if i < 2 * k { -r[i] } else { -off });
        let dz = j.partial_piv_lu().solve(&rhs);
        let dz: Vec<f64> = (0..n).map(|i| dz[(i, 0)]).collect();
        for i in 0..n {
            z[i] += dz[i];
        }
        // The first correction against the step: the predictor's error, which grows as the
        // square of the step with the branch's curvature. A first correction of more than
        // DRIFT of the step means the branch bends too much over it (or the corrector is
        // heading for another part of the branch, past a fold): the step is taken again
        // shorter.
        let first = scale.dot(&dz, &dz).sqrt();
        if iteration == 0 && s > STEP[0] && first > DRIFT * s {
            return Err(Failure::Untaken {
                frequency_hz: z[n - 1],
                why: format!("the first correction is {:.2} of the step", first / s),
            });
        }
        // Newton converges quadratically: once its update is below the square root of the
        // tolerance relative to the state (and the frequency), the next residual is below the
        // tolerance, and the run that would confirm it is spared. The multipliers and the
        // tangent are those of the last run, an update's size away.
        let update =
            super::relative(&dz[..n - 1], &z[..n - 1], &z[..n - 1]).max(dz[n - 1].abs() / z[n - 1]);
        if size <= spec.shooting.tol || update <= spec.shooting.tol.sqrt() * 1e-2 {
            let node = accept(
                spec,
                last,
                &j,
                &z,
                (free, period),
                iteration + 1,
                update.min(size),
            )?;
            return Ok((node, iteration + 1));
        }
    }
    Err(Failure::Untaken {
        frequency_hz: z[n - 1],
        why: format!("the corrector did not converge in {CORRECTOR} iterations"),
    })
}

/// The node at the corrected `z`, with its tangent from the extended matrix `j` (the old
/// tangent as its last row), turned to go on the way `last`'s went; `Err` if the branch
/// turned by more than [`TURN`] over the step.
fn accept(
    spec: &Continuation,
    last: &Node,
    j: &Mat<f64>,
    z: &[f64],
    (free, period): (Vec<String>, super::Period),
    iterations: u32,
    residual: f64,
) -> Result<Node, Failure> {
    let (t, scale, n) = (&last.tangent, &last.scale, z.len());
    let unit = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let next = j.partial_piv_lu().solve(&unit);
    let mut tangent: Vec<f64> = (0..n).map(|i| next[(i, 0)]).collect();
    scale.normalise(&mut tangent);
    let turn = scale.dot(&tangent, t);
    if turn < 0.0 {
        tangent.iter_mut().for_each(|x| *x = -*x);
    }
    // A step over which the branch turns by more than TURN is taken again shorter: a long
    // step can land on another part of the branch, past a fold.
    if turn.abs() < TURN.cos() {
        return Err(Failure::Untaken {
            frequency_hz: z[n - 1],
            why: format!("the branch turns by {:.2} rad over it", turn.abs().acos()),
        });
    }
    let shooting = Shooting {
        frequency_hz: z[n - 1],
        ..spec.shooting.clone()
    };
    let orbit = super::orbit(
        &shooting,
        free,
        z[..n - 1].to_vec(),
        period,
        iterations,
        residual,
    );
    let scale = Scale::of(&orbit, spec.range);
    scale.normalise(&mut tangent);
    Ok(Node {
        orbit,
        tangent,
        scale,
    })
}

/// `[M - I, dPhi/df; t^T W^2]`.
fn extended(mono: &Mat<f64>, by_f: &[f64], w: &[f64], t: &[f64]) -> Mat<f64> {
    let m = mono.nrows();
    Mat::from_fn(m + 1, m + 1, |i, j| match (i < m, j < m) {
        (true, true) => mono[(i, j)] - if i == j { 1.0 } else { 0.0 },
        (true, false) => by_f[i],
        (false, _) => t[j] * w[j] * w[j],
    })
}

/// The points of the branch: every node measured, the grid frequencies landed on between
/// them, and the bifurcations detected between consecutive nodes. Nodes outside the range are
/// dropped once the grid between them and the last inside is landed on.
fn assemble(
    model: &Valid,
    source: &str,
    spec: &Continuation,
    nodes: &[Node],
    ended: &mut Vec<String>,
) -> Result<Vec<Point>, Failure> {
    let (lo, hi) = spec.range;
    let sim = drivetrain::Simulation::of(model.clone(), source)?;
    let system = sim.system();
    let measured: Vec<Point> = nodes
        .par_iter()
        .map(|n| super::measure::point(model, source, &spec.shooting, &n.orbit, false))
        .collect::<Result<_, _>>()?;
    // Per step between two nodes, in parallel: the grid frequencies it passes, landed on,
    // and the bifurcations detected over it, a grazing located on a point of its own.
    let segments: Vec<Segment> = (0..nodes.len())
        .into_par_iter()
        .map(|i| {
            if i == 0 {
                return Segment::default();
            }
            let (a, b) = (&nodes[i - 1], &nodes[i]);
            segment(
                model,
                source,
                spec,
                system,
                (a, b),
                (&measured[i - 1], &measured[i]),
            )
        })
        .collect();
    let mut points = Vec::new();
    for (i, (node, segment)) in nodes.iter().zip(segments).enumerate() {
        ended.extend(segment.failures);
        points.extend(segment.points);
        let f = node.orbit.frequency_hz;
        if (lo..=hi).contains(&f) {
            let mut p = measured[i].clone();
            // A node on a grid frequency is that grid point.
            p.grid = spec.grid.contains(&f);
            if let Some((kind, hz)) = segment.bifurcation {
                p.bifurcation = Some(kind);
                p.bifurcation_hz = Some(hz);
            }
            points.push(p);
        }
    }
    Ok(points)
}
