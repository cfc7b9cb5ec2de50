//! One DOF on a cubic spring under a constant force: `m u'' + c u' + k u + alpha u^3 = F`, by
//! Newmark with full Newton-Raphson (seed eqs. 3-7).

use serde_json::Value;

use crate::{Scheme, number};

/// The oscillator and its solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CubicOscillator {
    /// Mass (kg).
    pub mass: f64,
    /// Linear stiffness `k` (N/m).
    pub stiffness: f64,
    /// Cubic coefficient `alpha` (N/m^3).
    pub cubic: f64,
    /// Viscous damping (N s/m).
    pub damping: f64,
    /// Constant force (N).
    pub force: f64,
    /// Newmark parameters.
    pub scheme: Scheme,
    /// Newton tolerance, relative to the forces and to the displacement.
    pub tol: f64,
    /// Newton iterations allowed per step.
    pub max_iter: usize,
}

impl CubicOscillator {
    /// The oscillator of a model file laid out as `fixtures/sdof_force1_neg.json`: one DOF, one
    /// spring to ground, one constant load.
    #[must_use]
    pub fn from_model(model: &Value) -> Self {
        let n = |p: &str| number(model, p);
        Self {
            mass: n("/dofs/0/inertia"),
            stiffness: n("/springs/0/stiffness"),
            cubic: n("/springs/0/cubic"),
            damping: n("/springs/0/damping"),
            force: n("/loads/0/signal/value"),
            scheme: Scheme::of(model),
            tol: n("/solver/tol"),
            max_iter: n("/solver/max_iter") as usize,
        }
    }

    /// `m a = F - c v - k u - alpha u^3`: the acceleration consistent with the forces.
    fn acceleration(&self, u: f64, v: f64) -> f64 {
        let p = u * (self.stiffness + self.cubic * u * u) + self.damping * v;
        (self.force - p) * (1.0 / self.mass)
    }

    /// Integrates `steps` steps of `dt` from `(u0, v0)`; the final `(u, v, a)` and the Newton
    /// iterations spent, or `None` when a step does not converge.
    #[must_use]
    pub fn run(&self, u0: f64, v0: f64, dt: f64, steps: u64) -> Option<([f64; 3], u64)> {
        let Scheme { gamma, beta } = self.scheme;
        let (cu, cv) = (beta * dt * dt, gamma * dt);
        let (m, k, alpha, c, f) = (
            self.mass,
            self.stiffness,
            self.cubic,
            self.damping,
            self.force,
        );
        let (mut u, mut v) = (u0, v0);
        let mut a = self.acceleration(u, v);
        let mut iterations = 0;
        for _ in 0..steps {
            // Predictor, eq. 3.
            let (u_n, v_n, a_n) = (u, v, a);
            let mut a1 = 0.0;
            let mut v1 = v_n + (1.0 - gamma) * dt * a_n;
            let mut u1 = u_n + dt * v_n + (0.5 - beta) * dt * dt * a_n;
            let mut converged = false;
            for iter in 1..=self.max_iter {
                // Residual, eq. 4, and the effective matrix, eq. 6, times beta dt^2.
                let p = u1 * (k + alpha * u1 * u1) + c * v1;
                let ma = if iter == 1 { 0.0 } else { m * a1 };
                let x = -(ma + (p - f));
                let s = m + (cu * (k + 3.0 * alpha * u1 * u1) + cv * c);
                let residual_ok = x.abs() <= self.tol * f.abs().max(p.abs()).max(ma.abs());
                // Increment, eq. 5, and corrector, eq. 7.
                let da = x * (1.0 / s);
                a1 += da;
                v1 += cv * da;
                u1 += cu * da;
                let scale = u1.abs().max((u1 - u_n).abs());
                if residual_ok && (cu * da).abs() <= self.tol * scale {
                    iterations += iter as u64;
                    converged = true;
                    break;
                }
            }
            if !converged || !u1.is_finite() {
                return None;
            }
            (u, v, a) = (u1, v1, a1);
        }
        Some(([u, v, a], iterations))
    }
}
