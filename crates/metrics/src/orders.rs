//! Computed order tracking: a signal's content at orders of a reference shaft's revolution
//! (order 2 of a crank: twice a revolution), at every speed of a run-up.
//!
//! The signal, sampled in time, is resampled at equal steps of the reference's angle by
//! four-point Lagrange interpolation, and each order's complex amplitude is the discrete
//! Fourier coefficient over a window of whole cycles, the cycle being the angle over which
//! every requested order repeats (one revolution for whole orders, two for half orders). Over
//! whole cycles the orders are orthogonal, so no window function is needed and a steady order
//! shows its amplitude exactly: this is the computed order tracking of Fyfe & Munck (Mech.
//! Syst. Signal Process. 11(2), 1997), with the DFT taken at the orders alone.

use std::f64::consts::PI;

/// Why an order cut cannot be taken.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OrderError {
    /// The series differ in length, or are shorter than four samples.
    #[error("expected at least 4 samples of time, angle and signal alike, found {0}, {1} and {2}")]
    Length(usize, usize, usize),
    /// An order that is not a positive number.
    #[error("expected orders > 0, found {0}")]
    Order(f64),
    /// Orders with no common cycle of at most 1,000 revolutions (an order of 1/3 and one of
    /// 0.001 repeat together only every 1,000).
    #[error(
        "expected orders that repeat together within 1000 revolutions (as 0.5 and 1.5 do every 2), found {0:?}"
    )]
    NoCycle(Vec<f64>),
    /// A sample that is not finite, or an angle that does not increase.
    #[error(
        "expected finite samples and a strictly increasing angle, found {what} at sample {index}"
    )]
    Sample {
        /// What is wrong.
        what: &'static str,
        /// Where.
        index: usize,
    },
    /// The run turns through less than one window.
    #[error("expected the reference to turn through at least {needed} rad, found {found} rad")]
    TooShort {
        /// The window's angle (rad).
        needed: f64,
        /// The angle turned (rad).
        found: f64,
    },
}

/// The content at the requested orders over one window of whole cycles.
#[derive(Clone, Debug, PartialEq)]
pub struct OrderWindow {
    /// The window's middle in time (s).
    pub t: f64,
    /// The reference's mean speed over the window (rpm).
    pub rpm: f64,
    /// Each order's amplitude, in the signal's unit: `A` for a term `A cos(k theta + p)`.
    pub amplitude: Vec<f64>,
    /// Each order's phase `p` (rad).
    pub phase: Vec<f64>,
}

/// The revolutions over which every one of `orders` repeats: the least whole `L <= 1000`
/// with every `order L` whole (to 1e-9).
///
/// # Errors
/// [`OrderError::Order`] for an order <= 0, [`OrderError::NoCycle`] when there is none.
pub fn common_revolutions(orders: &[f64]) -> Result<u32, OrderError> {
    if let Some(&k) = orders.iter().find(|k| !(k.is_finite() && **k > 0.0)) {
        return Err(OrderError::Order(k));
    }
    (1..=1000u32)
        .find(|&l| {
            orders.iter().all(|k| {
                let kl = k * f64::from(l);
                (kl - kl.round()).abs() <= 1e-9 * kl.max(1.0)
            })
        })
        .ok_or_else(|| OrderError::NoCycle(orders.to_vec()))
}

/// The order cut of `x` against the reference angle `angle` (rad, strictly increasing),
/// both sampled at the times `t` (s): one [`OrderWindow`] per `cycles` whole common cycles
/// ([`common_revolutions`]) from the first sample on, each order's amplitude and phase there.
///
/// The resampling takes `points` samples per cycle (at least 16 per period of the highest
/// order); its error on a term `A cos(k theta)` is at most `3 (k h)^4 A / 128` with `h` the
/// largest angle step of the input (four-point Lagrange interpolation, Abramowitz & Stegun
/// 25.2.13 with its remainder), and the coefficients err by at most twice the resampled
/// signal's largest error.
///
/// # Errors
/// [`OrderError`] for bad orders, series or a run that turns through less than one window.
pub fn order_cut(
    t: &[f64],
    angle: &[f64],
    x: &[f64],
    orders: &[f64],
    cycles: u32,
) -> Result<Vec<OrderWindow>, OrderError> {
    let n = t.len();
    if n < 4 || angle.len() != n || x.len() != n {
        return Err(OrderError::Length(n, angle.len(), x.len()));
    }
    let revolutions = common_revolutions(orders)?;
    check(t, angle, x)?;
    let cycle = 2.0 * PI * f64::from(revolutions);
    let window = cycle * f64::from(cycles.max(1));
    let highest = orders.iter().copied().fold(0.0, f64::max) * f64::from(revolutions);
    // Samples per window: 16 per period of the highest order, and at least 64.
    let points = ((16.0 * highest).ceil() as usize * cycles.max(1) as usize).max(64);
    let turned = angle[n - 1] - angle[0];
    // A record of exactly whole windows ends on its last window's end to round-off.
    let whole = turned / window * (1.0 + 1e-12);
    if whole < 1.0 {
        return Err(OrderError::TooShort {
            needed: window,
            found: turned,
        });
    }
    let windows = whole.floor() as usize;
    let mut out = Vec::with_capacity(windows);
    let mut at = 0; // the sample at or below the angle being resampled
    let mut resampled = vec![0.0; points];
    for w in 0..windows {
        let start = angle[0] + w as f64 * window;
        let step = window / points as f64;
        for (j, r) in resampled.iter_mut().enumerate() {
            let theta = start + j as f64 * step;
            while at + 1 < n - 1 && angle[at + 1] <= theta {
                at += 1;
            }
            *r = lagrange(angle, x, at, theta);
        }
        let mut amplitude = Vec::with_capacity(orders.len());
        let mut phase = Vec::with_capacity(orders.len());
        for &k in orders {
            // x = A cos(k theta + p) has the coefficient (2 / N) sum x e^{-i k theta} = A e^{i p}.
            let (mut re, mut im) = (0.0, 0.0);
            for (j, r) in resampled.iter().enumerate() {
                let (s, c) = (k * (start + j as f64 * step)).sin_cos();
                re += r * c;
                im -= r * s;
            }
            let scale = 2.0 / points as f64;
            let (re, im) = (re * scale, im * scale);
            amplitude.push(re.hypot(im));
            phase.push(im.atan2(re));
        }
        let (t0, t1) = (time_at(t, angle, start), time_at(t, angle, start + window));
        out.push(OrderWindow {
            t: 0.5 * (t0 + t1),
            rpm: window / (t1 - t0) * 60.0 / (2.0 * PI),
            amplitude,
            phase,
        });
    }
    Ok(out)
}

fn check(t: &[f64], angle: &[f64], x: &[f64]) -> Result<(), OrderError> {
    for i in 0..t.len() {
        let what = if !t[i].is_finite() {
            Some("a time that is not finite")
        } else if !angle[i].is_finite() {
            Some("an angle that is not finite")
        } else if !x[i].is_finite() {
            Some("a value that is not finite")
        } else if i > 0 && angle[i] <= angle[i - 1] {
            Some("an angle that does not increase")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(OrderError::Sample { what, index: i });
        }
    }
    Ok(())
}

/// The value at `theta` of the cubic through the four samples around `angle[at]`, clamped
/// to the ends of the series.
fn lagrange(angle: &[f64], x: &[f64], at: usize, theta: f64) -> f64 {
    let first = at.saturating_sub(1).min(angle.len() - 4);
    let (a, y) = (&angle[first..first + 4], &x[first..first + 4]);
    let mut value = 0.0;
    for i in 0..4 {
        let mut w = 1.0;
        for j in 0..4 {
            if j != i {
                w *= (theta - a[j]) / (a[i] - a[j]);
            }
        }
        value += w * y[i];
    }
    value
}

/// The time at which the angle reaches `theta`, linear between samples.
fn time_at(t: &[f64], angle: &[f64], theta: f64) -> f64 {
    let i = angle
        .partition_point(|&a| a <= theta)
        .clamp(1, angle.len() - 1);
    let (a0, a1) = (angle[i - 1], angle[i]);
    t[i - 1] + (theta - a0) / (a1 - a0) * (t[i] - t[i - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_share_the_least_whole_cycle() {
        assert_eq!(common_revolutions(&[2.0, 4.0, 6.0]), Ok(1));
        assert_eq!(common_revolutions(&[0.5, 1.5, 2.0]), Ok(2));
        assert_eq!(common_revolutions(&[1.0 / 3.0, 2.0]), Ok(3));
        assert_eq!(common_revolutions(&[0.0]), Err(OrderError::Order(0.0)));
        assert!(matches!(
            common_revolutions(&[std::f64::consts::E]),
            Err(OrderError::NoCycle(_))
        ));
    }
}
