//! The impact-report totals over a grid of parameter values or the samples of a design
//! ([`crate::design`]), run in parallel, optionally one deterministic shard of the runs
//! (`clunk sweep`); the program writes the table and joins the shards' files (`clunk merge`).

use std::str::FromStr;

use rayon::prelude::*;

use crate::Failure;
use crate::study::{Base, Metric, ParamPath, Totals, select};

/// `PATH=LO:HI:N`: `N` values from `LO` to `HI`, evenly spaced in decimal
/// ([`crate::grid::even`]; `N = 1`: `LO` alone).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The number varied.
    pub path: ParamPath,
    /// Its values.
    pub values: Vec<f64>,
}

impl FromStr for Axis {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        let bad = || {
            Failure::flag(
                "--param",
                text,
                "PATH=LO:HI:N, for example meshes[0].backlash=1e-4:2e-3:20",
            )
        };
        let (path, range) = text.split_once('=').ok_or_else(bad)?;
        let parts: Vec<&str> = range.split(':').collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad());
        };
        let (lo, hi): (f64, f64) = (
            lo.parse().map_err(|_| bad())?,
            hi.parse().map_err(|_| bad())?,
        );
        let n: usize = n.parse().map_err(|_| bad())?;
        if !(lo.is_finite() && hi.is_finite()) || n == 0 {
            return Err(bad());
        }
        Ok(Self {
            path: path.parse()?,
            values: crate::grid::even(lo, hi, n),
        })
    }
}

/// `I/N`: the runs whose index is `I` modulo `N`, `0 <= I < N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// `I`.
    pub index: usize,
    /// `N`.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        let bad = || Failure::flag("--shard", text, "I/N with 0 <= I < N, for example 0/4");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) =
            (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// The points a sweep runs.
#[derive(Clone, Debug, PartialEq)]
pub enum Points {
    /// Every point of the grid of the axes, the first varying slowest.
    Grid(Vec<Axis>),
    /// The rows of a design (`clunk sample`), run `k` being sample `k`.
    Samples {
        /// The numbers drawn, one column each.
        params: Vec<ParamPath>,
        /// One row of values per sample.
        values: Vec<Vec<f64>>,
    },
}

impl Points {
    /// The numbers varied.
    #[must_use]
    pub fn params(&self) -> Vec<ParamPath> {
        match self {
            Self::Grid(axes) => axes.iter().map(|a| a.path.clone()).collect(),
            Self::Samples { params, .. } => params.clone(),
        }
    }

    /// The values of run `k`: of the grid, the first axis varying slowest; or sample `k`.
    fn at(&self, mut k: usize) -> Vec<f64> {
        match self {
            Self::Grid(axes) => {
                let mut values = vec![0.0; axes.len()];
                for (j, axis) in axes.iter().enumerate().rev() {
                    let n = axis.values.len();
                    values[j] = axis.values[k % n];
                    k /= n;
                }
                values
            }
            Self::Samples { values, .. } => values[k].clone(),
        }
    }
}

fn number(x: f64) -> String {
    ryu::Buffer::new().format(x).to_owned()
}

/// One CSV row: run index, run count, the parameters, then the totals or the failure.
fn row(base: &Base, points: &Points, runs: usize, k: usize, mesh: Option<&str>) -> Vec<String> {
    let values = points.at(k);
    let params = points.params();
    let mut fields = vec![k.to_string(), runs.to_string()];
    fields.extend(values.iter().map(|&x| number(x)));
    // A failed run is a row whose last cell says why.
    let outcome = crate::ensemble::outcome(base, &params, &values).and_then(|meshes| {
        select(&meshes, mesh)
            .map(|m| Totals::of(&m))
            .map_err(|e| e.to_string())
    });
    match outcome {
        Ok(t) => {
            fields.push("completed".into());
            fields.extend(Metric::ALL.iter().map(|&m| {
                if m.is_count() {
                    // Counts print as integers: 78, not 78.0.
                    format!("{}", t.get(m) as u64)
                } else {
                    number(t.get(m))
                }
            }));
            fields.push(t.first_contact_time.map_or_else(String::new, number));
            fields.push(String::new());
        }
        Err(e) => {
            fields.push("failed".into());
            fields.extend(std::iter::repeat_n(String::new(), Metric::ALL.len() + 1));
            fields.push(e);
        }
    }
    fields
}

/// The sweep file's columns: `run,runs`, the parameters, `status`, the metrics,
/// `first_contact_time`, `error`.
#[must_use]
pub fn header(params: &[ParamPath]) -> Vec<String> {
    let mut h = vec!["run".to_owned(), "runs".to_owned()];
    h.extend(params.iter().map(ToString::to_string));
    h.push("status".into());
    h.extend(Metric::ALL.iter().map(|m| m.name().to_owned()));
    h.push("first_contact_time".into());
    h.push("error".into());
    h
}

/// A sweep: every one of its points, or one shard of them, on `jobs` threads (default: the
/// cores available), reporting `mesh` (default: all).
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The numbers varied, with their values.
    pub points: Points,
    /// Threads.
    pub jobs: Option<usize>,
    /// The shard run (default: all of the grid).
    pub shard: Option<Shard>,
    /// The mesh reported.
    pub mesh: Option<String>,
}

impl Sweep {
    /// Runs in the whole sweep.
    ///
    /// # Errors
    /// [`Failure::Flag`] for a grid of more than 1e8 runs.
    pub fn runs(&self) -> Result<usize, Failure> {
        let axes = match &self.points {
            Points::Grid(axes) => axes,
            Points::Samples { values, .. } => return Ok(values.len()),
        };
        axes.iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .filter(|&n| n <= 100_000_000)
            .ok_or_else(|| {
                let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
                Failure::flag("--param", sizes.join(" x "), "a grid of at most 1e8 runs")
            })
    }

    /// The shard run: all of the grid by default.
    #[must_use]
    pub fn shard(&self) -> Shard {
        self.shard.unwrap_or(Shard { index: 0, count: 1 })
    }

    /// The indices of the runs of the shard, in run order.
    ///
    /// # Errors
    /// As [`Sweep::runs`].
    pub fn mine(&self) -> Result<Vec<usize>, Failure> {
        let shard = self.shard();
        Ok((shard.index..self.runs()?).step_by(shard.count).collect())
    }
}

/// The rows of a sweep, with what it cost.
#[derive(Clone, Debug)]
pub struct Table {
    /// The columns ([`header`]).
    pub header: Vec<String>,
    /// One row per run of the shard, in run order; a failed run is a row with its error.
    pub rows: Vec<Vec<String>>,
    /// Runs in the whole sweep.
    pub runs: usize,
    /// Runs that failed.
    pub failed: usize,
    /// Threads used.
    pub jobs: usize,
}

/// A pool of `jobs` threads (default: the cores available).
///
/// # Errors
/// [`Failure::Threads`] when the threads cannot start.
pub(crate) fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, Failure> {
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Failure::Threads {
            jobs,
            why: e.to_string(),
        })
}

/// Runs `sweep` over variants of `base`, calling `on_run` after each run (a progress bar).
///
/// # Errors
/// [`Failure::Flag`] for a grid too large, [`Failure::Path`] for a path that leads to no
/// number; [`Failure::Threads`] when the threads cannot start. A failed run is a row, not an error.
pub fn run(base: &Base, sweep: &Sweep, on_run: &(dyn Fn() + Sync)) -> Result<Table, Failure> {
    let points = &sweep.points;
    let runs = sweep.runs()?;
    let mine = sweep.mine()?;
    // Every path must lead to a number of the model before any run is spent.
    let params = points.params();
    if runs > 0 {
        base.with(&params, &points.at(0))?;
    }
    let pool = pool(sweep.jobs)?;
    let jobs = pool.current_num_threads();
    let rows: Vec<Vec<String>> = pool.install(|| {
        mine.par_iter()
            .map(|&k| {
                let r = row(base, points, runs, k, sweep.mesh.as_deref());
                on_run();
                r
            })
            .collect()
    });
    let failed = rows
        .iter()
        .filter(|r| r[2 + params.len()] == "failed")
        .count();
    Ok(Table {
        header: header(&params),
        rows,
        runs,
        failed,
        jobs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_shards_and_grid_points() {
        let a: Axis = "meshes[0].backlash=0:1:3".parse().unwrap();
        assert_eq!(a.values, vec![0.0, 0.5, 1.0]);
        let b: Axis = "loads[0].signal.value=2:9:1".parse().unwrap();
        assert_eq!(b.values, vec![2.0]);
        for bad in ["x", "x=1:2", "x=1:2:0", "x=a:2:3", "x=1:2:3:4"] {
            assert!(bad.parse::<Axis>().is_err(), "{bad}");
        }
        let c: Axis = "y=10:20:2".parse().unwrap();
        let grid = Points::Grid(vec![a, c]);
        let points: Vec<Vec<f64>> = (0..6).map(|k| grid.at(k)).collect();
        assert_eq!(points[0], vec![0.0, 10.0]);
        assert_eq!(points[1], vec![0.0, 20.0]);
        assert_eq!(points[5], vec![1.0, 20.0]);
        assert_eq!(
            "1/3".parse::<Shard>().unwrap(),
            Shard { index: 1, count: 3 }
        );
        for bad in ["3/3", "1", "a/2", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }
}
