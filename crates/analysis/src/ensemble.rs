//! The runs of a design's samples (`clunk.ensemble`) and what they show: each sample's
//! outputs by name, and the share of samples that meet a criterion with its confidence
//! interval. `clunk sweep --samples` runs the same samples into a sweep's table
//! ([`crate::sweep`]).

use rayon::prelude::*;

use drivetrain::MeshSummary;

use crate::Failure;
use crate::design::normal_quantile;
use crate::study::{Base, Criterion, Metric, ParamPath, evaluate};

/// What one sample's run gave: its meshes' summaries, or why it failed.
pub type Outcome = Result<Vec<MeshSummary>, String>;

/// The run of `base` with the numbers `params` set to `values`: its meshes' summaries, or
/// why it failed (a variant that does not validate, a step that does not converge, an
/// unstable run).
pub fn outcome(base: &Base, params: &[ParamPath], values: &[f64]) -> Outcome {
    base.variant(params, values)
        .map_err(|e| e.to_string())
        .and_then(|sim| evaluate(sim).map_err(|e| e.to_string()))
}

/// Runs every row of `values` (one value per path of `params`) on `jobs` threads (default:
/// the cores available), calling `on_run` after each; the outcomes in row order. Each run is
/// deterministic and single-threaded, so the outcomes do not depend on `jobs`.
///
/// # Errors
/// [`Failure::Path`] for a path that leads to no number (checked on the first row, before
/// any run); [`Failure::Threads`] when the threads cannot start. A failed run is an outcome.
pub fn run(
    base: &Base,
    params: &[ParamPath],
    values: &[Vec<f64>],
    jobs: Option<usize>,
    on_run: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>, Failure> {
    if let Some(first) = values.first() {
        base.with(params, first)?;
    }
    let pool = crate::sweep::pool(jobs)?;
    Ok(pool.install(|| {
        values
            .par_iter()
            .map(|v| {
                let o = outcome(base, params, v);
                on_run();
                o
            })
            .collect()
    }))
}

/// Every output of a run by name: each metric over all meshes (`impacts`, `max_force`, as a
/// sweep's totals) and per mesh (`<mesh>.impacts`), and the first contact time overall and per
/// mesh (`None` where there was none).
#[must_use]
pub fn outputs(meshes: &[MeshSummary]) -> Vec<(String, Option<f64>)> {
    let all: Vec<&MeshSummary> = meshes.iter().collect();
    let mut out: Vec<(String, Option<f64>)> = Metric::ALL
        .iter()
        .map(|m| (m.name().to_owned(), Some(m.of(&all))))
        .collect();
    let first = meshes
        .iter()
        .filter_map(|m| m.first_contact_time)
        .reduce(f64::min);
    out.push(("first_contact_time".into(), first));
    for mesh in meshes {
        for m in Metric::ALL {
            out.push((format!("{}.{}", mesh.name, m.name()), Some(m.of(&[mesh]))));
        }
        out.push((
            format!("{}.first_contact_time", mesh.name),
            mesh.first_contact_time,
        ));
    }
    out
}

/// A criterion on one output: `[MESH.]METRIC OP VALUE` (`back_impacts>=1` over all meshes,
/// `final_drive.max_force>2e4` on one), in the syntax of `clunk threshold`.
#[derive(Clone, Debug, PartialEq)]
pub struct Condition {
    /// The output compared ([`outputs`]).
    pub output: String,
    /// The comparison.
    pub criterion: Criterion,
}

impl std::str::FromStr for Condition {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        let at = text.find(['>', '<']).unwrap_or(text.len());
        let (mesh, rest) = match text[..at].rsplit_once('.') {
            Some((mesh, metric)) => (Some(mesh.trim()), format!("{metric}{}", &text[at..])),
            None => (None, text.to_owned()),
        };
        let criterion: Criterion = rest.parse()?;
        let output = match mesh {
            Some(m) => format!("{m}.{}", criterion.metric.name()),
            None => criterion.metric.name().to_owned(),
        };
        Ok(Self { output, criterion })
    }
}

/// The share of samples that meet a criterion, with its 95 % confidence interval.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Share {
    /// Samples whose run completed and meets the criterion.
    pub meeting: usize,
    /// Samples whose run completed.
    pub samples: usize,
    /// Samples whose run failed (in neither count).
    pub failed: usize,
    /// `meeting / samples`.
    pub share: f64,
    /// The Wilson score interval's lower end.
    pub low: f64,
    /// Its upper end.
    pub high: f64,
}

impl Share {
    /// The share of the completed samples whose output `values` meet `condition` (an output
    /// that a run did not have, such as the first contact of a run without one, does not meet
    /// it), `failed` samples beside; `None` without a completed sample.
    #[must_use]
    pub fn count(condition: &Condition, values: &[Option<f64>], failed: usize) -> Option<Self> {
        let meeting = values
            .iter()
            .filter(|v| v.is_some_and(|x| condition.criterion.holds(x)))
            .count();
        Self::wilson(meeting, values.len(), failed)
    }

    /// Wilson's score interval for `k` of `n > 0` at 95 % (Wilson, JASA 22(158), 1927; Agresti &
    /// Coull, Am. Stat. 52(2), 1998): centre `(k + z^2/2) / (n + z^2)`, half-width
    /// `z sqrt(p (1 - p) / n + z^2 / (4 n^2)) / (1 + z^2 / n)`, `z = Phi^-1(0.975)`.
    #[must_use]
    pub fn wilson(k: usize, n: usize, failed: usize) -> Option<Self> {
        if n == 0 || k > n {
            return None;
        }
        let z = normal_quantile(0.975);
        let (kf, nf) = (k as f64, n as f64);
        let p = kf / nf;
        let z2 = z * z;
        let centre = (kf + z2 / 2.0) / (nf + z2);
        let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / (1.0 + z2 / nf);
        Some(Self {
            meeting: k,
            samples: n,
            failed,
            share: p,
            // At k = 0 and k = n the interval ends at 0 and 1 exactly (centre = half-width).
            low: if k == 0 {
                0.0
            } else {
                (centre - half).max(0.0)
            },
            high: if k == n {
                1.0
            } else {
                (centre + half).min(1.0)
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_intervals_match_their_closed_forms() {
        // 0 of 10: [0, z^2 / (n + z^2)] exactly (the centre and half-width coincide).
        let z2 = 1.959_963_984_540_054f64.powi(2);
        let s = Share::wilson(0, 10, 0).unwrap();
        assert_eq!(s.low, 0.0);
        assert!((s.high - z2 / (10.0 + z2)).abs() < 1e-15);
        // Symmetry: k of n and n - k of n mirror about 1/2.
        let (a, b) = (
            Share::wilson(3, 40, 0).unwrap(),
            Share::wilson(37, 40, 0).unwrap(),
        );
        assert!((a.low - (1.0 - b.high)).abs() < 1e-15 && (a.high - (1.0 - b.low)).abs() < 1e-15);
        // 10 of 20: centre 1/2, half-width 1.96 sqrt(1/80 + 1.96^2/1600) / (1 + 1.96^2/20)
        // = 0.2007, worked by hand.
        let h = Share::wilson(10, 20, 0).unwrap();
        assert!(Share::wilson(0, 0, 3).is_none());
        assert!(
            (h.low - 0.299_3).abs() < 1e-4 && (h.high - 0.700_7).abs() < 1e-4,
            "{h:?}"
        );
    }

    #[test]
    fn conditions_name_their_output() {
        let c: Condition = "back_impacts>=1".parse().unwrap();
        assert_eq!(c.output, "back_impacts");
        let c: Condition = "final_drive.max_force > 2e4".parse().unwrap();
        assert_eq!(c.output, "final_drive.max_force");
        assert!(c.criterion.holds(2.5e4) && !c.criterion.holds(1e4));
        assert!("mesh.nope>1".parse::<Condition>().is_err());
    }
}
