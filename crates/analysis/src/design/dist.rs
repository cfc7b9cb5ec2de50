//! The distributions of a tolerance: `uniform(lo,hi)`, `loguniform(lo,hi)`, `normal(mean,sd)`,
//! `truncnormal(mean,sd,lo,hi)`, each drawn by its quantile function from a point of the unit
//! cube.

use std::fmt;

use super::normal;

/// A tolerance's distribution, in the unit of the number it spreads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dist {
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound, > `lo`.
        hi: f64,
    },
    /// `ln x` uniform on `[ln lo, ln hi]`, `0 < lo < hi`: a spread over decades.
    LogUniform {
        /// Lower bound, > 0.
        lo: f64,
        /// Upper bound, > `lo`.
        hi: f64,
    },
    /// Normal with `mean` and standard deviation `sd > 0`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, > 0.
        sd: f64,
    },
    /// The normal `(mean, sd)` conditioned on `[lo, hi]`: a tolerance band that a part outside
    /// of is scrapped.
    TruncNormal {
        /// Mean of the parent normal.
        mean: f64,
        /// Its standard deviation, > 0.
        sd: f64,
        /// Lower bound.
        lo: f64,
        /// Upper bound, > `lo`.
        hi: f64,
    },
}

/// What a distribution is written as, for messages.
pub const FORMS: &str =
    "uniform(lo,hi), loguniform(lo,hi), normal(mean,sd) or truncnormal(mean,sd,lo,hi)";

impl Dist {
    /// The distribution written `text` (`normal(1e-4,1e-5)`), or what is wrong with it.
    ///
    /// # Errors
    /// What was expected, for the caller to name its flag with.
    pub fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        let (name, rest) = text
            .split_once('(')
            .ok_or_else(|| format!("a distribution, one of {FORMS}"))?;
        let args = rest
            .strip_suffix(')')
            .ok_or_else(|| format!("a closing parenthesis: one of {FORMS}"))?;
        let numbers: Vec<f64> = args
            .split(',')
            .map(|a| a.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| format!("finite numbers as the arguments of {name}(...)"))?;
        let arity = |n: usize, form: &str| {
            if numbers.len() == n {
                Ok(())
            } else {
                Err(format!("{form}, with {n} numbers"))
            }
        };
        let dist = match name.trim() {
            "uniform" => {
                arity(2, "uniform(lo,hi)")?;
                Self::Uniform {
                    lo: numbers[0],
                    hi: numbers[1],
                }
            }
            "loguniform" => {
                arity(2, "loguniform(lo,hi)")?;
                Self::LogUniform {
                    lo: numbers[0],
                    hi: numbers[1],
                }
            }
            "normal" => {
                arity(2, "normal(mean,sd)")?;
                Self::Normal {
                    mean: numbers[0],
                    sd: numbers[1],
                }
            }
            "truncnormal" => {
                arity(4, "truncnormal(mean,sd,lo,hi)")?;
                Self::TruncNormal {
                    mean: numbers[0],
                    sd: numbers[1],
                    lo: numbers[2],
                    hi: numbers[3],
                }
            }
            other => return Err(format!("one of {FORMS}, found {other:?}")),
        };
        dist.check().map(|()| dist)
    }

    /// Its parameters' own rules.
    fn check(&self) -> Result<(), String> {
        match *self {
            Self::Uniform { lo, hi } if lo >= hi => Err(format!("lo < hi, found {lo} >= {hi}")),
            Self::LogUniform { lo, .. } if lo <= 0.0 => {
                Err(format!("lo > 0 for a loguniform, found {lo}"))
            }
            Self::LogUniform { lo, hi } if lo >= hi => Err(format!("lo < hi, found {lo} >= {hi}")),
            Self::Normal { sd, .. } | Self::TruncNormal { sd, .. } if sd <= 0.0 => {
                Err(format!("sd > 0, found {sd}"))
            }
            Self::TruncNormal { lo, hi, .. } if lo >= hi => {
                Err(format!("lo < hi, found {lo} >= {hi}"))
            }
            _ => Ok(()),
        }
    }

    /// The value at probability `p` in (0, 1): the distribution's quantile function.
    #[must_use]
    pub fn quantile(&self, p: f64) -> f64 {
        match *self {
            Self::Uniform { lo, hi } => lo + p * (hi - lo),
            Self::LogUniform { lo, hi } => {
                let (a, b) = (libm::log(lo), libm::log(hi));
                libm::exp(a + p * (b - a)).clamp(lo, hi)
            }
            Self::Normal { mean, sd } => mean + sd * normal::quantile(p),
            Self::TruncNormal { mean, sd, lo, hi } => {
                let (a, b) = ((lo - mean) / sd, (hi - mean) / sd);
                // In the upper tail, Phi's complement keeps the digits: draw the mirror image.
                let z = if a > 0.0 {
                    let (fa, fb) = (normal::cdf(-a), normal::cdf(-b));
                    -normal::quantile(fa - p * (fa - fb))
                } else {
                    let (fa, fb) = (normal::cdf(a), normal::cdf(b));
                    normal::quantile(fa + p * (fb - fa))
                };
                (mean + sd * z).clamp(lo, hi)
            }
        }
    }
}

impl fmt::Display for Dist {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Uniform { lo, hi } => write!(f, "uniform({lo},{hi})"),
            Self::LogUniform { lo, hi } => write!(f, "loguniform({lo},{hi})"),
            Self::Normal { mean, sd } => write!(f, "normal({mean},{sd})"),
            Self::TruncNormal { mean, sd, lo, hi } => {
                write!(f, "truncnormal({mean},{sd},{lo},{hi})")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distributions_parse_refuse_and_draw_their_quantiles() {
        let d = Dist::parse("normal(1e-4, 1e-5)").unwrap();
        assert_eq!(
            d,
            Dist::Normal {
                mean: 1e-4,
                sd: 1e-5
            }
        );
        assert!((d.quantile(0.975) - (1e-4 + 1.959_963_984_540_054e-5)).abs() < 1e-18);
        let u = Dist::parse("uniform(2,4)").unwrap();
        assert_eq!(u.quantile(0.25), 2.5);
        let l = Dist::parse("loguniform(1e-3,1e-1)").unwrap();
        assert!((l.quantile(0.5) - 1e-2).abs() < 1e-15);
        // A truncated normal stays in its band, with its median at the mean when centred, and
        // in a far tail (10 sd out) still spreads over the band rather than piling on an end.
        let t = Dist::parse("truncnormal(0,1,-1,1)").unwrap();
        assert!(t.quantile(0.5).abs() < 1e-15);
        assert!((t.quantile(1e-9) + 1.0).abs() < 1e-6 && t.quantile(1e-9) >= -1.0);
        let far = Dist::parse("truncnormal(0,1,10,11)").unwrap();
        let mid = far.quantile(0.5);
        assert!(mid > 10.0 && mid < 10.1, "{mid}");
        for bad in [
            "normal",
            "normal(1,2",
            "normal(1)",
            "normal(1,0)",
            "normal(1,-1)",
            "uniform(2,2)",
            "uniform(3,2)",
            "loguniform(0,1)",
            "loguniform(-1,1)",
            "truncnormal(0,1,2,1)",
            "beta(1,2)",
            "uniform(a,2)",
            "uniform(1,inf)",
        ] {
            assert!(Dist::parse(bad).is_err(), "{bad}");
        }
    }
}
