//! Parameters of the Newmark family and of its Newton-Raphson iteration.

use crate::Error;

/// The Newmark parameters: `gamma` weighs the accelerations in the velocity update, `beta` in the
/// displacement update (seed eqs. 3 and 7; Geradin & Rixen, Mechanical Vibrations, 3rd ed.,
/// sec. 7.3; Chopra, Dynamics of Structures, sec. 5.4).
///
/// With `gamma = 1/2` the scheme is second-order accurate and free of numerical damping;
/// `gamma > 1/2` damps high frequencies at the cost of first order. It is unconditionally stable
/// for linear systems when `2 beta >= gamma >= 1/2`; linear acceleration (`beta = 1/6`) is stable
/// only for `omega dt <= 2 sqrt(3)` (Chopra, table 5.3.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newmark {
    /// Velocity weight `gamma` (-), at least 1/2.
    pub gamma: f64,
    /// Displacement weight `beta` (-), positive.
    pub beta: f64,
}

impl Newmark {
    /// Average (constant) acceleration, the trapezoidal rule: `gamma = 1/2`, `beta = 1/4`.
    /// Unconditionally stable and energy conserving for linear undamped systems.
    pub const AVERAGE_ACCELERATION: Self = Self {
        gamma: 0.5,
        beta: 0.25,
    };

    /// Linear acceleration, the seed's choice: `gamma = 1/2`, `beta = 1/6`.
    pub const LINEAR_ACCELERATION: Self = Self {
        gamma: 0.5,
        beta: 1.0 / 6.0,
    };

    /// Explicit parameters.
    ///
    /// # Errors
    /// [`Error::Scheme`] unless `gamma >= 1/2` and `beta > 0`, both finite. `gamma < 1/2`
    /// brings negative numerical damping and `beta = 0` an explicit scheme, which the effective
    /// matrix of eq. 6 cannot express.
    pub fn new(gamma: f64, beta: f64) -> Result<Self, Error> {
        if gamma.is_finite() && beta.is_finite() && gamma >= 0.5 && beta > 0.0 {
            Ok(Self { gamma, beta })
        } else {
            Err(Error::Scheme { gamma, beta })
        }
    }

    /// Checks the parameters of a value built field by field.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn validate(self) -> Result<Self, Error> {
        Self::new(self.gamma, self.beta)
    }

    /// `a3 = gamma / (beta dt)`: the velocity correction per unit displacement correction (eq. 6).
    #[inline]
    #[must_use]
    pub fn a3(&self, dt: f64) -> f64 {
        self.gamma / (self.beta * dt)
    }

    /// `a4 = 1 / (beta dt^2)`: the acceleration correction per unit displacement correction (eq. 6).
    #[inline]
    #[must_use]
    pub fn a4(&self, dt: f64) -> f64 {
        1.0 / (self.beta * dt * dt)
    }
}

impl Default for Newmark {
    /// Average acceleration.
    fn default() -> Self {
        Self::AVERAGE_ACCELERATION
    }
}

/// Options of the Newton-Raphson iteration inside each step.
///
/// A step has converged when, after an increment `du`, both
/// `|psi|_inf <= tol * max(|F|_inf, |P|_inf, |M a|_inf)` (the residual of eq. 4 against the
/// scale of the forces it balances) and `|du|_inf <= tol * max(|u_{n+1}|_inf, |u_{n+1} - u_n|_inf)`
/// (the increment against the displacement and its change over the step) hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newton {
    /// Relative tolerance of both tests (-) (default: 1e-10).
    pub tol: f64,
    /// Iterations allowed per step (default: 30).
    pub max_iter: usize,
    /// How many times a failed step may be halved before the failure is reported (default: 8,
    /// down to dt / 256).
    pub max_halvings: u32,
}

impl Newton {
    /// Checks the options.
    ///
    /// # Errors
    /// [`Error::Newton`] unless `0 < tol < 1` and `max_iter >= 1`.
    pub fn validate(self) -> Result<Self, Error> {
        if self.tol > 0.0 && self.tol < 1.0 && self.max_iter >= 1 {
            Ok(self)
        } else {
            Err(Error::Newton {
                tol: self.tol,
                max_iter: self.max_iter,
            })
        }
    }
}

impl Default for Newton {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 30,
            max_halvings: 8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_schemes_and_coefficients() {
        let s = Newmark::LINEAR_ACCELERATION;
        assert_eq!(s.gamma, 0.5);
        assert!((s.beta - 1.0 / 6.0).abs() < 1e-17);
        // a3 = (1/2) / (1/6 * 0.1) = 30, a4 = 1 / (1/6 * 0.01) = 600.
        assert!((s.a3(0.1) - 30.0).abs() < 1e-12);
        assert!((s.a4(0.1) - 600.0).abs() < 1e-9);
        assert_eq!(Newmark::default(), Newmark::AVERAGE_ACCELERATION);
    }

    #[test]
    fn rejects_parameters_outside_the_family() {
        assert!(Newmark::new(0.4, 0.25).is_err());
        assert!(Newmark::new(0.5, 0.0).is_err());
        assert!(Newmark::new(f64::NAN, 0.25).is_err());
        assert!(Newmark::new(0.6, 0.3025).is_ok());
        let newton = Newton::default();
        assert!(Newton { tol: 0.0, ..newton }.validate().is_err());
        assert!(
            Newton {
                max_iter: 0,
                ..newton
            }
            .validate()
            .is_err()
        );
    }
}
