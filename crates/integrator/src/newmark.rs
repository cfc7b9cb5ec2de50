//! Parameters of the Newmark family and of its Newton-Raphson iteration.

use crate::Error;

/// The parameters of the Newmark family and of its alpha extensions.
///
/// `gamma` weighs the accelerations in the velocity update, `beta` in the displacement update
/// (seed eqs. 3 and 7; Geradin & Rixen, Mechanical Vibrations, 3rd ed., sec. 7.3; Chopra,
/// Dynamics of Structures, sec. 5.4). With `gamma = 1/2` the scheme is second-order accurate and
/// free of numerical damping; `gamma > 1/2` damps high frequencies at the cost of first order.
/// It is unconditionally stable for linear systems when `2 beta >= gamma >= 1/2`; linear
/// acceleration (`beta = 1/6`) is stable only for `omega dt <= 2 sqrt(3)` (Chopra, table 5.3.2).
///
/// `alpha_m` and `alpha_f` shift where the equation of motion is balanced: the residual is
/// `(1 - alpha_m) M a_{n+1} + alpha_m M a_n + (1 - alpha_f) (P_{n+1} - F_{n+1}) +
/// alpha_f (P_n - F_n)`. Both 0 is Newmark; `alpha_m = 0` is HHT-alpha (Hilber, Hughes & Taylor
/// 1977); both chosen from `rho_inf` is the generalized-alpha method (Chung & Hulbert 1993), which
/// damps the highest frequencies to the spectral radius `rho_inf` while staying second order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Newmark {
    /// Velocity weight `gamma` (-), at least 1/2.
    pub gamma: f64,
    /// Displacement weight `beta` (-), positive.
    pub beta: f64,
    /// Weight of the previous step's inertia, `alpha_m` (-) (default: 0).
    pub alpha_m: f64,
    /// Weight of the previous step's forces, `alpha_f` (-), in [0, 1/2] (default: 0).
    pub alpha_f: f64,
}

impl Newmark {
    /// Average (constant) acceleration, the trapezoidal rule: `gamma = 1/2`, `beta = 1/4`.
    /// Unconditionally stable and energy conserving for linear undamped systems.
    pub const AVERAGE_ACCELERATION: Self = Self {
        gamma: 0.5,
        beta: 0.25,
        alpha_m: 0.0,
        alpha_f: 0.0,
    };

    /// Linear acceleration, the seed's choice: `gamma = 1/2`, `beta = 1/6`.
    pub const LINEAR_ACCELERATION: Self = Self {
        gamma: 0.5,
        beta: 1.0 / 6.0,
        alpha_m: 0.0,
        alpha_f: 0.0,
    };

    /// Explicit parameters.
    ///
    /// # Errors
    /// [`Error::Scheme`] unless `gamma >= 1/2` and `beta > 0`, both finite. `gamma < 1/2`
    /// brings negative numerical damping and `beta = 0` an explicit scheme, which the effective
    /// matrix of eq. 6 cannot express.
    pub fn new(gamma: f64, beta: f64) -> Result<Self, Error> {
        Self {
            gamma,
            beta,
            alpha_m: 0.0,
            alpha_f: 0.0,
        }
        .validate()
    }

    /// The generalized-alpha method with high-frequency spectral radius `rho_inf` in [0, 1]
    /// (Chung & Hulbert, J. Appl. Mech. 60, 1993, eqs. 25-27): `alpha_m = (2 rho - 1)/(rho + 1)`,
    /// `alpha_f = rho/(rho + 1)`, `gamma = 1/2 - alpha_m + alpha_f`,
    /// `beta = (1 - alpha_m + alpha_f)^2 / 4`. `rho_inf = 1` is average acceleration (no
    /// damping); `rho_inf = 0` annihilates the highest frequencies in one step.
    ///
    /// # Errors
    /// [`Error::Scheme`] for `rho_inf` outside [0, 1].
    pub fn generalized_alpha(rho_inf: f64) -> Result<Self, Error> {
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(Error::Scheme {
                gamma: f64::NAN,
                beta: f64::NAN,
            });
        }
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 - alpha_m + alpha_f;
        let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
        Self {
            gamma,
            beta,
            alpha_m,
            alpha_f,
        }
        .validate()
    }

    /// The HHT-alpha method with `alpha` in [-1/3, 0] (Hilber, Hughes & Taylor, Earthquake Eng.
    /// Struct. Dyn. 5, 1977): `alpha_f = -alpha`, `gamma = (1 - 2 alpha)/2`,
    /// `beta = (1 - alpha)^2 / 4`. `alpha = 0` is average acceleration.
    ///
    /// # Errors
    /// [`Error::Scheme`] for `alpha` outside [-1/3, 0].
    pub fn hht(alpha: f64) -> Result<Self, Error> {
        if !(-1.0 / 3.0..=0.0).contains(&alpha) {
            return Err(Error::Scheme {
                gamma: f64::NAN,
                beta: f64::NAN,
            });
        }
        Self {
            gamma: 0.5 - alpha,
            beta: 0.25 * (1.0 - alpha).powi(2),
            alpha_m: 0.0,
            alpha_f: -alpha,
        }
        .validate()
    }

    /// Checks the parameters of a value built field by field.
    ///
    /// # Errors
    /// [`Error::Scheme`] unless `gamma >= 1/2`, `beta > 0`, `0 <= alpha_f <= 1/2` and
    /// `alpha_m <= alpha_f`, all finite (`alpha_m < 1` follows).
    pub fn validate(self) -> Result<Self, Error> {
        let Self {
            gamma,
            beta,
            alpha_m,
            alpha_f,
        } = self;
        let finite = [gamma, beta, alpha_m, alpha_f]
            .iter()
            .all(|x| x.is_finite());
        if finite
            && gamma >= 0.5
            && beta > 0.0
            && (0.0..=0.5).contains(&alpha_f)
            && alpha_m <= alpha_f
        {
            Ok(self)
        } else {
            Err(Error::Scheme { gamma, beta })
        }
    }

    /// The largest `Omega = omega dt` at which plain Newmark (`alpha_m = alpha_f = 0`) is
    /// stable on an undamped linear mode of circular frequency `omega`: `None` when it is
    /// stable at every step (`2 beta >= gamma`), else `1 / sqrt(gamma / 2 - beta)`
    /// (Hughes, The Finite Element Method, sec. 9.1.1; Chopra, table 5.3.2): `2 sqrt(3)` for
    /// linear acceleration. The alpha extensions are unconditionally stable as constructed.
    #[must_use]
    pub fn stability_limit(&self) -> Option<f64> {
        let gap = 0.5 * self.gamma - self.beta;
        (gap > 0.0 && self.alpha_m == 0.0 && self.alpha_f == 0.0).then(|| 1.0 / gap.sqrt())
    }

    /// How many times the energy put into a stable run its stored energy `T + V` may reach
    /// at `Omega = omega_max dt`: 1 for the unconditionally stable schemes, and
    /// `1 / (1 - (Omega / Omega_lim)^2)` below the limit of a conditionally stable one, `None`
    /// at or past it. For `gamma = 1/2` the scheme conserves `E_h = T + V + (beta - 1/4) dt^2
    /// a^T M a / 2` on a linear undamped system (Krenk, Comput. Struct. 84, 2006); with
    /// `a = -omega^2 u` on a mode the last term is at least `-(1/4 - beta) Omega^2 (T + V)`,
    /// so `T + V <= E_h / (1 - (1/4 - beta) Omega^2)`, and `(1/4 - beta) = 1 / Omega_lim^2`.
    /// Linear acceleration at `Omega = 2` stores up to 1.5 times what it was given.
    #[must_use]
    pub fn energy_bound(&self, omega_dt: f64) -> Option<f64> {
        match self.stability_limit() {
            None => Some(1.0),
            Some(limit) => {
                let r = omega_dt / limit;
                (r < 1.0).then(|| 1.0 / (1.0 - r * r))
            }
        }
    }

    /// The phase advance per step `Omega_bar` of the discrete free vibration of an undamped
    /// linear mode with `Omega = omega dt`, for plain Newmark with `gamma = 1/2` (no numerical
    /// damping): `cos Omega_bar = 1 - Omega^2 / (2 (1 + beta Omega^2))` (Geradin & Rixen,
    /// Mechanical Vibrations, 3rd ed., sec. 7.3.3). The discrete period is
    /// `2 pi / Omega_bar` steps, so the period elongation is `Omega / Omega_bar - 1`. `None`
    /// for other schemes and beyond the stability limit.
    #[must_use]
    pub fn discrete_phase(&self, omega_dt: f64) -> Option<f64> {
        let plain = self.gamma == 0.5 && self.alpha_m == 0.0 && self.alpha_f == 0.0;
        let w2 = omega_dt * omega_dt;
        let c = 1.0 - w2 / (2.0 * (1.0 + self.beta * w2));
        (plain && omega_dt >= 0.0 && (-1.0..=1.0).contains(&c)).then(|| c.acos())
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
    /// Modified Newton: the effective matrix is factorized at a step's first iteration and
    /// reused for the others (one factorization a step, linear convergence); otherwise
    /// (default) full Newton refactorizes at every iteration (quadratic convergence). Systems
    /// whose tangent depends on the regime alone ([`crate::Residual::linear_in_regime`])
    /// reuse their factorizations across steps either way.
    pub modified: bool,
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
            modified: false,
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
    fn linear_acceleration_stores_at_most_its_energy_bound() {
        // An undamped oscillator (m = 1 kg, omega = 1 rad/s) set off from rest at u = 0 with
        // v = 1 m/s, stepped by Newmark's own update (Chopra sec. 5.4, written out here): the
        // stored energy peaks at the bound where the velocity vanishes.
        let s = Newmark::LINEAR_ACCELERATION;
        assert_eq!(Newmark::AVERAGE_ACCELERATION.energy_bound(10.0), Some(1.0));
        assert_eq!(s.energy_bound(2.0 * 3f64.sqrt()), None);
        for omega_dt in [0.5, 2.0, 3.0, 3.4] {
            let bound = s.energy_bound(omega_dt).unwrap();
            let (dt, mut u, mut v, mut a) = (omega_dt, 0.0f64, 1.0f64, 0.0f64);
            let mut peak = 0.0f64;
            for _ in 0..20_000 {
                let predicted = u + dt * v + dt * dt * (0.5 - s.beta) * a;
                let a1 = -predicted / (1.0 + s.beta * dt * dt);
                u = predicted + s.beta * dt * dt * a1;
                v += dt * ((1.0 - s.gamma) * a + s.gamma * a1);
                a = a1;
                peak = peak.max(0.5 * (v * v + u * u) / 0.5);
            }
            assert!(
                peak <= bound * (1.0 + 1e-12),
                "{omega_dt}: {peak} > {bound}"
            );
            assert!(
                peak >= 0.99 * bound,
                "{omega_dt}: {peak} well under {bound}"
            );
        }
    }

    #[test]
    fn rejects_parameters_outside_the_family() {
        assert!(Newmark::new(0.4, 0.25).is_err());
        assert!(Newmark::new(0.5, 0.0).is_err());
        assert!(Newmark::new(f64::NAN, 0.25).is_err());
        assert!(Newmark::new(0.6, 0.3025).is_ok());
        // rho_inf = 1 is the trapezoidal rule; rho_inf = 0.5 by Chung & Hulbert's formulas:
        // alpha_m = 0, alpha_f = 1/3, gamma = 5/6, beta = 4/9.
        let ga = Newmark::generalized_alpha(1.0).unwrap();
        assert_eq!(
            (ga.gamma, ga.beta, ga.alpha_m, ga.alpha_f),
            (0.5, 0.25, 0.5, 0.5)
        );
        let ga = Newmark::generalized_alpha(0.5).unwrap();
        assert!(ga.alpha_m.abs() < 1e-15 && (ga.alpha_f - 1.0 / 3.0).abs() < 1e-15);
        assert!((ga.gamma - 5.0 / 6.0).abs() < 1e-15 && (ga.beta - 4.0 / 9.0).abs() < 1e-15);
        let h = Newmark::hht(-0.1).unwrap();
        assert!(
            (h.gamma - 0.6).abs() < 1e-15 && (h.beta - 0.3025).abs() < 1e-15 && h.alpha_f == 0.1
        );
        assert!(Newmark::generalized_alpha(1.5).is_err());
        assert!(Newmark::hht(-0.5).is_err());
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
