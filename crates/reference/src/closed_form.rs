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

/// The exact period (s) of the undamped free oscillation of a mass on a backlash spring
/// (eq. 9: stiffness `k` outside the half-clearance `b`, `alpha k` inside) from the amplitude
/// `amplitude > b`, with `omega_n = sqrt(k / m)` (rad/s).
///
/// Outside the gap the motion is a harmonic arc about `x_c = (1 - alpha) b` of radius
/// `R = A - x_c`, spending `t_out = acos(alpha b / R) / omega_n` from the turning point to the
/// flank, where the speed is `v_b = omega_n sqrt(R^2 - alpha^2 b^2)`. Inside, with
/// `omega_a = sqrt(alpha) omega_n`, an arc of amplitude `S = sqrt(b^2 + v_b^2 / omega_a^2)`
/// crosses from the centre to the flank in `t_in = asin(b / S) / omega_a`, or in `b / v_b` when
/// `alpha = 0`. The period is `4 (t_in + t_out)`; for `alpha = 0` it is
/// `(2 pi / omega_n) (1 + (2 / pi) b / (A - b))`.
///
/// # Panics
/// Unless `omega_n > 0`, `b >= 0`, `alpha` in [0, 1] and `amplitude > b`.
#[must_use]
pub fn backlash_free_period(omega_n: f64, b: f64, alpha: f64, amplitude: f64) -> f64 {
    assert!(omega_n > 0.0 && b >= 0.0 && (0.0..=1.0).contains(&alpha) && amplitude > b);
    let x_c = (1.0 - alpha) * b;
    let r = amplitude - x_c;
    let t_out = (alpha * b / r).acos() / omega_n;
    let v_b = omega_n * (r * r - alpha * alpha * b * b).sqrt();
    let t_in = if alpha == 0.0 {
        b / v_b
    } else {
        let omega_a = alpha.sqrt() * omega_n;
        let s = (b * b + (v_b / omega_a).powi(2)).sqrt();
        (b / s).asin() / omega_a
    };
    4.0 * (t_in + t_out)
}

/// The speed (rad/s or m/s) at which a gear released from rest against one flank meets the
/// other under a constant torque `torque` on its inertia `inertia`, the gap being `2 b` in its
/// own coordinate: `v = sqrt(2 T (2 b) / J) = sqrt(4 T b / J)` (work-energy over the lash).
///
/// # Panics
/// Unless `torque`, `b` and `inertia` are positive.
#[must_use]
pub fn tip_in_impact_velocity(torque: f64, b: f64, inertia: f64) -> f64 {
    assert!(torque > 0.0 && b > 0.0 && inertia > 0.0);
    (4.0 * torque * b / inertia).sqrt()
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

    #[test]
    fn backlash_period_reduces_to_its_limits() {
        let (w, b, a) = (3.0, 0.2, 1.0);
        // No stiffness inside: the closed form of the dead zone.
        let dead =
            (2.0 * std::f64::consts::PI / w) * (1.0 + (2.0 / std::f64::consts::PI) * b / (a - b));
        assert!((backlash_free_period(w, b, 0.0, a) - dead).abs() < 1e-14);
        // The same stiffness inside: a linear oscillator.
        let linear = 2.0 * std::f64::consts::PI / w;
        assert!((backlash_free_period(w, b, 1.0, a) - linear).abs() < 1e-14);
        assert!((backlash_free_period(w, 0.0, 0.4, a) - linear).abs() < 1e-14);
        // Continuous in alpha at 0, and longer for a softer gap.
        assert!((backlash_free_period(w, b, 1e-12, a) - dead).abs() < 1e-5);
        let p: Vec<f64> = [0.0, 0.25, 0.5, 0.75, 1.0]
            .iter()
            .map(|&al| backlash_free_period(w, b, al, a))
            .collect();
        assert!(p.windows(2).all(|q| q[1] < q[0]), "{p:?}");
    }

    #[test]
    fn tip_in_velocity_by_hand() {
        // 0.45 N m over a 2 x 0.05 rad lash on 0.5 kg m^2: v^2 = 2 * 0.45 * 0.1 / 0.5.
        assert!((tip_in_impact_velocity(0.45, 0.05, 0.5) - 0.18f64.sqrt()).abs() < 1e-15);
    }
}
