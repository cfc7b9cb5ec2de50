//! The cubic (Duffing) spring `f(u) = k u + alpha u^3` of the seed's single-DOF problem.

/// A spring whose force grows with the cube of its deflection.
///
/// `alpha > 0` stiffens (hardening), `alpha < 0` softens, `alpha = 0` is the linear spring.
/// Units follow the deflection: for a translational spring `k` in N/m and `alpha` in N/m^3;
/// for a torsional one N m/rad and N m/rad^3.
///
/// # References
/// Seed paper, single-DOF problem: `m u'' + c u' + k u + alpha u^3 = F(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicSpring {
    /// Linear stiffness `k` (N/m or N m/rad).
    pub k: f64,
    /// Cubic coefficient `alpha` (N/m^3 or N m/rad^3).
    pub alpha: f64,
}

impl CubicSpring {
    /// Force `k u + alpha u^3`.
    #[inline]
    #[must_use]
    pub fn force(&self, u: f64) -> f64 {
        u * (self.k + self.alpha * u * u)
    }

    /// Tangent stiffness `df/du = k + 3 alpha u^2`.
    #[inline]
    #[must_use]
    pub fn slope(&self, u: f64) -> f64 {
        self.k + 3.0 * self.alpha * u * u
    }

    /// Potential energy `k u^2 / 2 + alpha u^4 / 4`, whose derivative is [`Self::force`].
    #[inline]
    #[must_use]
    pub fn potential(&self, u: f64) -> f64 {
        let u2 = u * u;
        u2 * (0.5 * self.k + 0.25 * self.alpha * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_slope_and_potential_match_their_definitions() {
        let s = CubicSpring {
            k: 20.0,
            alpha: -0.1,
        };
        // 20 * 3 - 0.1 * 27 = 57.3; 20 - 0.3 * 9 = 17.3; 10 * 9 - 0.025 * 81 = 87.975.
        assert!((s.force(3.0) - 57.3).abs() < 1e-12);
        assert!((s.slope(3.0) - 17.3).abs() < 1e-12);
        assert!((s.potential(3.0) - 87.975).abs() < 1e-12);
        assert_eq!(s.force(-3.0), -s.force(3.0));
    }

    #[test]
    fn slope_and_force_are_derivatives_by_central_differences() {
        for alpha in [-0.1, 0.0, 0.1] {
            let s = CubicSpring { k: 20.0, alpha };
            for u in [-7.0, -1.0, 0.0, 0.5, 4.0] {
                let h = 1e-5;
                let df = (s.force(u + h) - s.force(u - h)) / (2.0 * h);
                let dv = (s.potential(u + h) - s.potential(u - h)) / (2.0 * h);
                // Central differences are exact for cubics up to h^2 f'''/6 = h^2 alpha.
                assert!((df - s.slope(u)).abs() < 1e-6 * (1.0 + s.slope(u).abs()));
                assert!((dv - s.force(u)).abs() < 1e-6 * (1.0 + s.force(u).abs()));
            }
        }
    }
}
