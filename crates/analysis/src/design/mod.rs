//! Designs of experiments over a model's tolerances (`clunk sample`, `clunk.ensemble`): a
//! Latin hypercube, a scrambled Sobol sequence, plain Monte Carlo, and Saltelli's design for
//! first-order and total Sobol indices, each point drawn on the unit cube and mapped through
//! each tolerance's quantile function. The same method, parameters, size and seed give the
//! same values to the bit on every platform: the random stream is ChaCha20, the Sobol points
//! are Burley's hash-based Owen scrambling, the quantiles are `libm`'s.

mod correlate;
mod dist;
mod normal;

use std::fmt;
use std::str::FromStr;

use rand_chacha::ChaCha20Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

use crate::Failure;
use crate::study::{Base, ParamPath};
pub use dist::{Dist, FORMS};
pub use normal::quantile as normal_quantile;

/// How the points of a design are placed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// A Latin hypercube: each of the `n` equal-probability strata of every parameter holds
    /// exactly one sample (McKay, Beckman & Conover, Technometrics 21(2), 1979).
    Lhs,
    /// The first `n` points of a scrambled Sobol sequence: low discrepancy, best at `n` a
    /// power of 2.
    Sobol,
    /// Independent uniform draws: plain Monte Carlo.
    Random,
    /// Saltelli's design for Sobol indices (Saltelli 2002; Saltelli et al. 2010): base `n`,
    /// `n (D + 2)` rows in SALib's order (per base point: `A`, then `A` with column `j` from
    /// `B` for each `j`, then `B`), for first-order and total indices.
    Saltelli,
}

impl Method {
    /// Every method, as the command line names them.
    pub const ALL: [Method; 4] = [Self::Lhs, Self::Sobol, Self::Random, Self::Saltelli];

    /// Its name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Lhs => "lhs",
            Self::Sobol => "sobol",
            Self::Random => "random",
            Self::Saltelli => "saltelli",
        }
    }
}

impl FromStr for Method {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == text)
            .ok_or_else(|| Failure::flag("--method", text, "lhs, sobol, random or saltelli"))
    }
}

/// One tolerance: `PATH=DIST`, a model path as `sweep` takes it and its distribution.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The number (or linked numbers) drawn.
    pub path: ParamPath,
    /// How it spreads.
    pub dist: Dist,
}

impl FromStr for Param {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        let (path, dist) = text.split_once('=').ok_or_else(|| {
            Failure::flag(
                "--param",
                text,
                format!("PATH=DIST, DIST one of {FORMS}, for example meshes[0].backlash=normal(1e-4,1e-5)"),
            )
        })?;
        Ok(Self {
            path: path.parse()?,
            dist: Dist::parse(dist).map_err(|why| Failure::flag("--param", text, why))?,
        })
    }
}

impl fmt::Display for Param {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.path, self.dist)
    }
}

/// The most Sobol points: the sequence's length (2^16).
pub const MAX_SOBOL: usize = 1 << 16;

/// The most rows a design may have: a study of 1e8 runs is a mistake.
pub const MAX_ROWS: usize = 100_000_000;

/// A design: its tolerances, method, size and seed, and the correlations between them.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// The tolerances, one column each.
    pub params: Vec<Param>,
    /// How the points are placed.
    pub method: Method,
    /// The rows (`lhs`, `sobol`, `random`) or the base size (`saltelli`).
    pub n: usize,
    /// The seed of the random stream (or of the Sobol scrambling).
    pub seed: u64,
    /// Correlations `(i, j, rho)` between the normal scores of parameters `i` and `j`.
    pub correlations: Vec<(usize, usize, f64)>,
}

impl Design {
    /// A design, its correlations given as `PATH1,PATH2=RHO` (`--correlate`) between two of
    /// `params` (each path as written in its `--param`).
    ///
    /// # Errors
    /// [`Failure::Flag`] naming `--n`, `--param`, `--correlate` or `--method` and what it takes.
    pub fn new(
        params: Vec<Param>,
        method: Method,
        n: usize,
        seed: u64,
        correlate: &[String],
    ) -> Result<Self, Failure> {
        if params.is_empty() {
            return Err(Failure::flag("--param", "(none)", "at least one PATH=DIST"));
        }
        let d = params.len();
        let rows = match method {
            Method::Saltelli => n.checked_mul(d + 2),
            _ => Some(n),
        };
        if n == 0 || rows.is_none_or(|r| r > MAX_ROWS) {
            return Err(Failure::flag("--n", n, format!("1 to {MAX_ROWS} rows")));
        }
        let sobol_dims = match method {
            Method::Sobol => d,
            Method::Saltelli => 2 * d,
            _ => 0,
        };
        if sobol_dims > 0 && (n > MAX_SOBOL || sobol_dims > sobol_burley::NUM_DIMENSIONS as usize) {
            return Err(Failure::flag(
                "--n",
                n,
                format!(
                    "at most {MAX_SOBOL} points of at most {} dimensions for method {} \
                     (saltelli takes two per parameter)",
                    sobol_burley::NUM_DIMENSIONS,
                    method.name()
                ),
            ));
        }
        let correlations = correlate
            .iter()
            .map(|c| correlation(c, &params))
            .collect::<Result<Vec<_>, _>>()?;
        if method == Method::Saltelli && !correlations.is_empty() {
            return Err(Failure::flag(
                "--correlate",
                &correlate[0],
                "no correlation with method saltelli: Sobol indices assume independent \
                 parameters",
            ));
        }
        let design = Self {
            params,
            method,
            n,
            seed,
            correlations,
        };
        if !design.correlations.is_empty() && design.factor().is_none() {
            return Err(Failure::flag(
                "--correlate",
                correlate.join(" "),
                "correlations that together make a positive definite matrix",
            ));
        }
        Ok(design)
    }

    /// Checks that every path leads to a number of `base`'s model, before any run.
    ///
    /// # Errors
    /// [`Failure::Path`] naming the path and where it goes astray.
    pub fn check_paths(&self, base: &Base) -> Result<(), Failure> {
        let paths: Vec<ParamPath> = self.params.iter().map(|p| p.path.clone()).collect();
        let values: Vec<f64> = self.params.iter().map(|p| p.dist.quantile(0.5)).collect();
        base.with(&paths, &values).map(|_| ())
    }

    /// The rows of the design: `n`, or `n (D + 2)` for `saltelli`.
    #[must_use]
    pub fn rows(&self) -> usize {
        match self.method {
            Method::Saltelli => self.n * (self.params.len() + 2),
            _ => self.n,
        }
    }

    /// What the design's size `n` does to its quality, each warning to follow the flag or
    /// argument that sets `n`: a Sobol or Saltelli design of a base size that is not a power
    /// of 2 loses the sequence's balance.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        match self.method {
            Method::Sobol | Method::Saltelli if !self.n.is_power_of_two() => vec![format!(
                "a {} design is balanced at a power of 2 ({} or {})",
                self.method.name(),
                self.n.next_power_of_two() / 2,
                self.n.next_power_of_two()
            )],
            _ => Vec::new(),
        }
    }

    /// The file's columns: `sample`, then each path as written.
    #[must_use]
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["sample".to_owned()];
        h.extend(self.params.iter().map(|p| p.path.to_string()));
        h
    }

    /// The samples file's rows ([`Design::header`]): the sample's index, then its values in
    /// shortest round-trip form.
    #[must_use]
    pub fn table(&self) -> Vec<Vec<String>> {
        let mut buffer = ryu::Buffer::new();
        self.draw()
            .into_iter()
            .enumerate()
            .map(|(k, row)| {
                let mut cells = vec![k.to_string()];
                cells.extend(row.iter().map(|&x| buffer.format(x).to_owned()));
                cells
            })
            .collect()
    }

    /// The lower Cholesky factor of the correlation matrix, `None` if it is not positive
    /// definite.
    fn factor(&self) -> Option<Vec<f64>> {
        let d = self.params.len();
        let mut c = vec![0.0; d * d];
        for i in 0..d {
            c[i * d + i] = 1.0;
        }
        for &(i, j, rho) in &self.correlations {
            c[i * d + j] = rho;
            c[j * d + i] = rho;
        }
        correlate::cholesky(&c, d)
    }

    /// The values, one row per sample, one column per parameter.
    #[must_use]
    pub fn draw(&self) -> Vec<Vec<f64>> {
        let d = self.params.len();
        let mut unit = match self.method {
            Method::Random => random(self.n, d, self.seed),
            Method::Lhs => latin_hypercube(self.n, d, self.seed),
            Method::Sobol => sobol(self.n, d, self.seed),
            Method::Saltelli => saltelli(self.n, d, self.seed),
        };
        if !self.correlations.is_empty()
            && let Some(l) = self.factor()
        {
            if self.method == Method::Lhs {
                correlate::iman_conover(&mut unit, &l);
            } else {
                correlate::copula(&mut unit, &l);
            }
        }
        unit.into_iter()
            .map(|row| {
                row.iter()
                    .zip(&self.params)
                    .map(|(&u, p)| p.dist.quantile(u))
                    .collect()
            })
            .collect()
    }
}

/// `PATH1,PATH2=RHO` between two of `params`: the comma that splits it into two of their
/// paths as written (a path may link numbers with commas itself).
fn correlation(text: &str, params: &[Param]) -> Result<(usize, usize, f64), Failure> {
    let bad = |why: String| Failure::flag("--correlate", text, why);
    let (pair, rho) = text.rsplit_once('=').ok_or_else(|| {
        bad("PATH1,PATH2=RHO, two of the parameters' paths and -1 < RHO < 1".into())
    })?;
    let rho: f64 = rho
        .trim()
        .parse()
        .ok()
        .filter(|r: &f64| r.abs() < 1.0)
        .ok_or_else(|| bad(format!("a correlation -1 < RHO < 1, found {rho:?}")))?;
    let index = |path: &str| params.iter().position(|p| p.path.to_string() == path);
    let found = pair
        .match_indices(',')
        .find_map(|(k, _)| Some((index(&pair[..k])?, index(&pair[k + 1..])?)));
    let paths: Vec<String> = params.iter().map(|p| p.path.to_string()).collect();
    match found {
        Some((i, j)) if i != j => Ok((i, j, rho)),
        _ => Err(bad(format!(
            "two different paths of the parameters, {paths:?}, separated by a comma"
        ))),
    }
}

/// A uniform double in (0, 1): the top 53 bits of a draw, centred in their cell.
fn unit(rng: &mut ChaCha20Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// `n` rows of `d` independent uniforms, drawn row by row.
fn random(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..d).map(|_| unit(&mut rng)).collect())
        .collect()
}

/// `n` rows of a Latin hypercube in `d` columns: column by column, a random permutation of the
/// strata (Fisher-Yates) and a uniform point inside each stratum.
fn latin_hypercube(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut rows = vec![vec![0.0; d]; n];
    for j in 0..d {
        let mut strata: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            // An index uniform in 0..=i (Lemire's multiply-shift; the bias at n < 2^32 is
            // below 2^-32).
            let k = ((u128::from(rng.next_u64()) * (i as u128 + 1)) >> 64) as usize;
            strata.swap(i, k);
        }
        for (row, &s) in rows.iter_mut().zip(&strata) {
            row[j] = (s as f64 + unit(&mut rng)) / n as f64;
        }
    }
    rows
}

/// Burley's scrambled Sobol point `i` in dimension `j`, inside (0, 1): its 2^-23 grid
/// shifted by half a cell.
fn sobol_point(i: usize, j: usize, seed: u64) -> f64 {
    let scramble = (seed ^ (seed >> 32)) as u32;
    let x = sobol_burley::sample(i as u32, j as u32, scramble);
    f64::from(x) + 1.0 / f64::from(1u32 << 24)
}

fn sobol(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| (0..d).map(|j| sobol_point(i, j, seed)).collect())
        .collect()
}

/// Saltelli's rows from a `2 D`-dimensional Sobol base: `A` the first `D` dimensions, `B` the
/// others.
fn saltelli(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rows = Vec::with_capacity(n * (d + 2));
    for i in 0..n {
        let a: Vec<f64> = (0..d).map(|j| sobol_point(i, j, seed)).collect();
        let b: Vec<f64> = (0..d).map(|j| sobol_point(i, d + j, seed)).collect();
        rows.push(a.clone());
        for j in 0..d {
            let mut ab = a.clone();
            ab[j] = b[j];
            rows.push(ab);
        }
        rows.push(b);
    }
    rows
}

#[cfg(test)]
mod tests;
