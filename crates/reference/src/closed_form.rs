//! Closed-form responses of the linear single-DOF oscillator `m u'' + c u' + k u = F(t)` from
//! rest, underdamped (`c < 2 sqrt(k m)`), for the loads of the seed's SDOF problem.
//!
//! # References
//! Chopra, *Dynamics of Structures*, eqs. 2.2.4 (free vibration), 3.2.1-3.2.4 (harmonic load),
//! 4.3.3 (step load).

/// A linear oscillator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillator {
    /// Mass (kg) or inertia (kg m^2).
    pub m: f64,
    /// Damping (N s/m).
    pub c: f64,
    /// Stiffness (N/m).
    pub k: f64,
}

impl Oscillator {
    fn parts(&self) -> (f64, f64, f64) {
        let w = (self.k / self.m).sqrt();
        let zeta = self.c / (2.0 * (self.k * self.m).sqrt());
        (w, zeta, w * (1.0 - zeta * zeta).sqrt())
    }

    /// Free response `e^{-zeta w t} (c1 cos wd t + c2 sin wd t)` matching `u(0) = u0`,
    /// `u'(0) = v0`, and its velocity.
    fn free(&self, u0: f64, v0: f64, t: f64) -> (f64, f64) {
        let (w, zeta, wd) = self.parts();
        let (c1, c2) = (u0, (v0 + zeta * w * u0) / wd);
        let e = (-zeta * w * t).exp();
        let (s, co) = (wd * t).sin_cos();
        let u = e * (c1 * co + c2 * s);
        let v = e * ((-zeta * w * c1 + wd * c2) * co + (-zeta * w * c2 - wd * c1) * s);
        (u, v)
    }

    /// Displacement under a unit step load applied at `t = 0` (0 before).
    #[must_use]
    pub fn unit_step(&self, t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        let u_static = 1.0 / self.k;
        u_static + self.free(-u_static, 0.0, t).0
    }

    /// Displacement under a piecewise-constant load, `values[i]` from `times[i]` on (0 before
    /// `times[0]`), by superposition of step responses.
    #[must_use]
    pub fn steps(&self, times: &[f64], values: &[f64], t: f64) -> f64 {
        let mut previous = 0.0;
        let mut u = 0.0;
        for (t0, v) in times.iter().zip(values) {
            u += (v - previous) * self.unit_step(t - t0);
            previous = *v;
        }
        u
    }

    /// Displacement under `amplitude sin(omega t)` from rest at `t = 0`: the steady state
    /// `X sin(omega t - phi)` plus the free response that cancels its initial state.
    #[must_use]
    pub fn harmonic(&self, amplitude: f64, omega: f64, t: f64) -> f64 {
        let (re, im) = (self.k - self.m * omega * omega, self.c * omega);
        let x = amplitude / re.hypot(im);
        let phi = im.atan2(re);
        let steady = x * (omega * t - phi).sin();
        // Steady state at t = 0: u = -X sin(phi), v = X omega cos(phi).
        steady + self.free(x * phi.sin(), -x * omega * phi.cos(), t).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residual of the equation of motion by central differences: should vanish to O(h^2).
    fn residual(o: &Oscillator, u: impl Fn(f64) -> f64, f: impl Fn(f64) -> f64, t: f64) -> f64 {
        let h = 1e-4;
        let (um, u0, up) = (u(t - h), u(t), u(t + h));
        let a = (up - 2.0 * u0 + um) / (h * h);
        let v = (up - um) / (2.0 * h);
        o.m * a + o.c * v + o.k * u0 - f(t)
    }

    #[test]
    fn the_closed_forms_satisfy_the_equation_and_start_at_rest() {
        let o = Oscillator {
            m: 1.0,
            c: 1.0,
            k: 20.0,
        };
        let h = 1e-6;
        for t in [0.3, 1.7, 6.0, 12.5] {
            // m u''' ~ 80 * w^3 ~ 7000 scaled by h^2 / 12: residuals below 1e-3 N.
            assert!(residual(&o, |t| 80.0 * o.unit_step(t), |_| 80.0, t).abs() < 1e-3);
            assert!(
                residual(
                    &o,
                    |t| o.harmonic(80.0, 2.0, t),
                    |t| 80.0 * (2.0 * t).sin(),
                    t
                )
                .abs()
                    < 1e-3
            );
        }
        assert_eq!(o.unit_step(0.0), 0.0);
        assert!(o.harmonic(80.0, 2.0, 0.0).abs() < 1e-14);
        // Zero initial velocity, by a one-sided difference.
        assert!((o.unit_step(h) / h).abs() < 1e-4);
        assert!((o.harmonic(80.0, 2.0, h) / h).abs() < 1e-3);
        // The step response settles on the static deflection.
        assert!((o.unit_step(60.0) - 0.05).abs() < 1e-12);
        // A step up and back down is a step response minus a delayed one.
        let u = o.steps(&[0.0, 10.0], &[80.0, 0.0], 12.0);
        assert!((u - 80.0 * (o.unit_step(12.0) - o.unit_step(2.0))).abs() < 1e-14);
    }
}
