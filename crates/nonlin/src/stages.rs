//! A piecewise-linear torque-angle curve: the staged springs of a clutch damper.

/// A continuous piecewise-linear spring law through the origin: breakpoints `p_1 < ... < p_m`
/// (rad or m) dividing the line into `m + 1` regions, each with its slope. Region `i` lies
/// between `p_i` and `p_{i+1}`; the force there is `F(p_i) + s_i (x - p_i)` with `F(0) = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Stages {
    points: Vec<f64>,
    slopes: Vec<f64>,
    /// `F` at each breakpoint.
    forces: Vec<f64>,
    /// The potential `int_0^p F dx` at each breakpoint.
    energies: Vec<f64>,
}

/// An invalid staged curve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StagesError {
    /// There must be one more slope than breakpoints.
    #[error("expected {expected} slopes for {points} breakpoints, got {found}")]
    Count {
        /// Breakpoints given.
        points: usize,
        /// Slopes expected.
        expected: usize,
        /// Slopes given.
        found: usize,
    },
    /// Breakpoints must be finite and strictly increasing.
    #[error("breakpoint {index} must be finite and above the one before, got {value}")]
    Order {
        /// Which breakpoint.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Slopes must be finite and >= 0.
    #[error("slope {index} must be finite and >= 0, got {value}")]
    Slope {
        /// Which slope.
        index: usize,
        /// Its value.
        value: f64,
    },
}

impl Stages {
    /// The curve with `slopes[i]` between `points[i - 1]` and `points[i]`.
    ///
    /// # Errors
    /// [`StagesError`] for a wrong count, unordered breakpoints or a negative slope.
    pub fn new(points: Vec<f64>, slopes: Vec<f64>) -> Result<Self, StagesError> {
        if slopes.len() != points.len() + 1 {
            return Err(StagesError::Count {
                points: points.len(),
                expected: points.len() + 1,
                found: slopes.len(),
            });
        }
        for (i, p) in points.iter().enumerate() {
            if !p.is_finite() || (i > 0 && *p <= points[i - 1]) {
                return Err(StagesError::Order {
                    index: i,
                    value: *p,
                });
            }
        }
        if let Some((i, s)) = slopes
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s >= 0.0))
        {
            return Err(StagesError::Slope {
                index: i,
                value: *s,
            });
        }
        // Integrate out from the origin's region both ways: each breakpoint's force and
        // energy from the one before it, nearer the origin, across the region between.
        let zero = points.partition_point(|p| *p <= 0.0);
        let m = points.len();
        let (mut forces, mut energies) = (vec![0.0; m], vec![0.0; m]);
        let mut walk = |order: &mut dyn Iterator<Item = (usize, f64)>| {
            let (mut f, mut e, mut at) = (0.0, 0.0, 0.0);
            for (i, s) in order {
                let d = points[i] - at;
                e += f * d + 0.5 * s * d * d;
                f += s * d;
                at = points[i];
                forces[i] = f;
                energies[i] = e;
            }
        };
        walk(&mut (zero..m).map(|i| (i, slopes[i])));
        walk(&mut (0..zero).rev().map(|i| (i, slopes[i + 1])));
        Ok(Self {
            points,
            slopes,
            forces,
            energies,
        })
    }

    /// The breakpoints.
    #[must_use]
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// The slope of each region.
    #[must_use]
    pub fn slopes(&self) -> &[f64] {
        &self.slopes
    }

    /// The region holding `x` (a breakpoint belongs to the region below it).
    #[inline]
    #[must_use]
    pub fn region(&self, x: f64) -> usize {
        self.points.partition_point(|p| *p < x)
    }

    /// The force on region `i` at `x` (the region's line, extended beyond it).
    #[inline]
    #[must_use]
    pub fn force_in(&self, i: usize, x: f64) -> f64 {
        let (p, f) = self.anchor(i);
        f + self.slopes[i] * (x - p)
    }

    /// The force at `x`.
    #[inline]
    #[must_use]
    pub fn force(&self, x: f64) -> f64 {
        self.force_in(self.region(x), x)
    }

    /// `int_0^x F dx` (J).
    #[must_use]
    pub fn potential(&self, x: f64) -> f64 {
        let i = self.region(x);
        let (p, f) = self.anchor(i);
        let e = self.energy_at(i);
        let d = x - p;
        e + f * d + 0.5 * self.slopes[i] * d * d
    }

    /// A point of region `i`'s line and the force there: the breakpoint nearer the origin, or
    /// the origin in its own region.
    #[inline]
    fn anchor(&self, i: usize) -> (f64, f64) {
        let zero = self.points.partition_point(|p| *p <= 0.0);
        if i == zero {
            (0.0, 0.0)
        } else if i > zero {
            (self.points[i - 1], self.forces[i - 1])
        } else {
            (self.points[i], self.forces[i])
        }
    }

    fn energy_at(&self, i: usize) -> f64 {
        let zero = self.points.partition_point(|p| *p <= 0.0);
        if i == zero {
            0.0
        } else if i > zero {
            self.energies[i - 1]
        } else {
            self.energies[i]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Stages;

    fn clutch() -> Stages {
        // Coast: 300 N m/rad to -0.05 rad, then 3000; drive: 100 to 0.1, 1000 to 0.2, 1e5.
        Stages::new(vec![-0.05, 0.1, 0.2], vec![3000.0, 100.0, 1000.0, 1e5]).unwrap()
    }

    #[test]
    fn the_curve_is_continuous_with_its_slopes_between_breakpoints() {
        let c = clutch();
        assert_eq!(c.force(0.0), 0.0);
        assert!((c.force(0.1) - 10.0).abs() < 1e-12);
        assert!((c.force(0.15) - 60.0).abs() < 1e-12);
        assert!((c.force(0.25) - (110.0 + 5000.0)).abs() < 1e-9);
        assert!((c.force(-0.05) + 5.0).abs() < 1e-12);
        assert!((c.force(-0.06) + 35.0).abs() < 1e-12);
        for &p in c.points() {
            let (below, above) = (c.force(p - 1e-12), c.force(p + 1e-12));
            assert!((below - above).abs() < 1e-6);
        }
    }

    #[test]
    fn the_potential_is_the_integral_of_the_force() {
        let c = clutch();
        for x in [-0.3, -0.05, -0.01, 0.0, 0.05, 0.1, 0.17, 0.31] {
            // Simpson's rule is exact on each quadratic piece; split at the breakpoints.
            let mut knots = vec![0.0, x];
            knots.extend(
                c.points()
                    .iter()
                    .filter(|p| (0.0f64.min(x)..0.0f64.max(x)).contains(*p)),
            );
            knots.sort_by(f64::total_cmp);
            let mut e = 0.0;
            for w in knots.windows(2) {
                let (a, b) = (w[0], w[1]);
                e += (b - a) / 6.0 * (c.force(a) + 4.0 * c.force(0.5 * (a + b)) + c.force(b));
            }
            let e = if x < 0.0 { -e } else { e };
            assert!(
                (c.potential(x) - e).abs() <= 1e-12 * e.abs().max(1.0),
                "x = {x}"
            );
        }
    }

    #[test]
    fn one_region_is_a_linear_spring() {
        let c = Stages::new(vec![], vec![250.0]).unwrap();
        for x in [-1.0, 0.3, 2.0] {
            assert_eq!(c.force(x), 250.0 * x);
            assert_eq!(c.potential(x), 125.0 * x * x);
        }
    }

    #[test]
    fn bad_curves_are_refused() {
        assert!(Stages::new(vec![0.1], vec![1.0]).is_err());
        assert!(Stages::new(vec![0.2, 0.1], vec![1.0, 1.0, 1.0]).is_err());
        assert!(Stages::new(vec![0.1], vec![1.0, -1.0]).is_err());
    }
}
