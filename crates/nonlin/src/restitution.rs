//! The coefficient of restitution of a linear spring-dashpot contact that never pulls.
//!
//! An impact at `x' = v_0` into `m x'' + c x' + k x = 0` (`x` the penetration), with the contact
//! released where its force `k x + c x'` returns to zero rather than where `x` does, rebounds
//! at `e v_0` with (Schwager & Poeschel, Phys. Rev. E 75, 2007, eq. 11, for `zeta < 1`)
//!
//! `e = exp(-zeta phi / sqrt(1 - zeta^2))`, `phi = atan2(2 zeta sqrt(1 - zeta^2), 2 zeta^2 - 1)`,
//!
//! `zeta = c / (2 sqrt(k m))`: `phi` is the phase `omega_d t` at which the force vanishes,
//! `cot phi = (2 zeta^2 - 1) / (2 zeta sqrt(1 - zeta^2))`, and at that instant
//! `x' / v_0 = -exp(-zeta omega_n t) sin(phi) / (2 zeta sqrt(1 - zeta^2))`, whose prefactor is 1.
//! It falls from 1 at `zeta = 0` to `exp(-2)` at critical damping and on to 0 overdamped, so
//! each `e` in `(0, 1]` has one `zeta`, found by bisection.

/// The rebound ratio of an isolated impact at damping ratio `zeta >= 0`.
///
/// Overdamped (`zeta > 1`), with `s = sqrt(zeta^2 - 1)` and `lambda = -zeta +- s`, the force
/// vanishes at `omega_n t = ln((zeta + s) / (zeta - s)) / s`, where
/// `e = -(lambda_1 exp(lambda_1 t) - lambda_2 exp(lambda_2 t)) / (lambda_1 - lambda_2)`; both
/// branches meet at `e = exp(-2)` for critical damping.
#[must_use]
pub fn restitution(zeta: f64) -> f64 {
    if zeta <= 0.0 {
        return 1.0;
    }
    if zeta < 1.0 {
        let root = (1.0 - zeta * zeta).sqrt();
        let phi = (2.0 * zeta * root).atan2(2.0 * zeta * zeta - 1.0);
        return (-zeta * phi / root).exp();
    }
    if zeta == 1.0 {
        return (-2.0f64).exp();
    }
    let s = (zeta * zeta - 1.0).sqrt();
    let (l1, l2) = (-zeta + s, -zeta - s);
    let t = ((zeta + s) / (zeta - s)).ln() / s;
    -(l1 * (l1 * t).exp() - l2 * (l2 * t).exp()) / (l1 - l2)
}

/// The damping ratio whose [`restitution`] is `e`, for `e` in `(0, 1]` (`None` outside): the
/// ratio falls with `zeta` from 1 to 0, so the bracket is widened until it holds `e` and then
/// halved to round-off.
#[must_use]
pub fn damping_ratio(e: f64) -> Option<f64> {
    if !(e > 0.0 && e <= 1.0) {
        return None;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while restitution(hi) > e {
        (lo, hi) = (hi, 2.0 * hi);
        if !hi.is_finite() {
            return None;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if restitution(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::{damping_ratio, restitution};

    /// The rebound of `x'' + 2 zeta x' + x = 0` from `x = 0`, `x' = 1` until `x + 2 zeta x' = 0`,
    /// by a fine classical Runge-Kutta march: the law from its own equation.
    fn rebound(zeta: f64) -> f64 {
        let (mut x, mut v, h) = (0.0f64, 1.0f64, 1e-5);
        let f = |x: f64, v: f64| (v, -2.0 * zeta * v - x);
        loop {
            let (k1x, k1v) = f(x, v);
            let (k2x, k2v) = f(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
            let (k3x, k3v) = f(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
            let (k4x, k4v) = f(x + h * k3x, v + h * k3v);
            let (xn, vn) = (
                x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
                v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
            );
            let (g0, g1) = (x + 2.0 * zeta * v, xn + 2.0 * zeta * vn);
            if g0 > 0.0 && g1 <= 0.0 {
                // Linear interpolation to the release: O(h^2) on v.
                let s = g0 / (g0 - g1);
                return -(v + s * (vn - v));
            }
            (x, v) = (xn, vn);
        }
    }

    #[test]
    fn the_formula_is_the_rebound_of_the_equation() {
        for zeta in [0.05, 0.2, 0.5, 0.7, 0.9, 1.0, 1.5, 4.0] {
            let (e, r) = (restitution(zeta), rebound(zeta));
            assert!((e - r).abs() < 1e-6, "zeta {zeta}: {e} vs {r}");
        }
    }

    #[test]
    fn the_inverse_returns_the_damping_ratio() {
        for e in [0.01, 0.1, 0.3, 0.6, 0.9, 1.0] {
            let z = damping_ratio(e).unwrap();
            assert!((restitution(z) - e).abs() < 1e-12);
        }
        assert_eq!(damping_ratio(0.0), None);
        assert_eq!(damping_ratio(1.5), None);
    }
}
