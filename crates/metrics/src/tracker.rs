//! Order tracking as a run goes: the Fourier coefficients of several signals at orders of a
//! reference shaft's angle, summed step by step over windows of whole cycles of the angle,
//! without storing the signals.
//!
//! Each window's coefficient of order `k` is `(2 / Phi) int x(theta) e^{-i k theta} dtheta`
//! over the window's angle `Phi`, by the trapezoidal rule on the samples as they come. At a
//! constant speed the samples are equally spaced in angle, and over whole periods the
//! trapezoidal rule is exact for every harmonic below the samples' Nyquist order (Davis &
//! Rabinowitz, Methods of Numerical Integration, 2nd ed., 1984, sec. 2.9): a steady order
//! shows its amplitude exactly, and content at higher orders, which a rattling gear's impacts
//! spread over every frequency, does not alias onto them as it would from a decimated
//! record (content at orders that are not whole over the window leaks as through any
//! rectangular window). Under a ramp the spacing varies slowly, and the rule errs by
//! `(k h)^2 / 12` relative at most, `h` the largest angle step. A window ends where the angle
//! reaches its end, the sample there interpolated linearly between the two steps around it.
//! This is the computed order tracking of Fyfe & Munck (Mech. Syst. Signal Process. 11(2),
//! 1997) with the resampling replaced by quadrature at the samples.

use std::f64::consts::PI;

/// One window of whole cycles: its time span and each signal's coefficient at each order.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackedWindow {
    /// Its start (s).
    pub t0: f64,
    /// Its end (s).
    pub t1: f64,
    /// The reference's mean speed over it (rpm).
    pub rpm: f64,
    /// Per signal, each order's amplitude `A` of a term `A cos(k theta + p)`.
    pub amplitude: Vec<Vec<f64>>,
    /// Per signal, each order's phase `p` (rad).
    pub phase: Vec<Vec<f64>>,
}

/// Sums the coefficients of `signals` signals at `orders` over consecutive windows of
/// `window` rad of the reference angle, from the first sample's angle on.
#[derive(Clone, Debug)]
pub struct OrderTracker {
    orders: Vec<f64>,
    window: f64,
    signals: usize,
    /// The current window's start angle (rad) and time (s).
    start: Option<(f64, f64)>,
    /// The last sample: time, angle, values.
    last: Option<(f64, f64, Vec<f64>)>,
    /// Per signal and order, the running sums (real, imaginary).
    sums: Vec<[f64; 2]>,
    twiddle: Vec<[f64; 2]>,
    windows: Vec<TrackedWindow>,
}

impl OrderTracker {
    /// A tracker of `signals` signals at `orders` (> 0) over windows of `window` rad.
    ///
    /// # Panics
    /// If `window` is not positive.
    #[must_use]
    pub fn new(orders: &[f64], window: f64, signals: usize) -> Self {
        assert!(window > 0.0, "a window of positive angle");
        Self {
            orders: orders.to_vec(),
            window,
            signals,
            start: None,
            last: None,
            sums: vec![[0.0; 2]; signals * orders.len()],
            twiddle: vec![[0.0; 2]; orders.len()],
            windows: Vec::new(),
        }
    }

    /// Adds the sample `x` (one value per signal) at time `t` and reference angle `angle`
    /// (rad, not decreasing).
    ///
    /// # Panics
    /// If `x` is not one value per signal.
    pub fn push(&mut self, t: f64, angle: f64, x: &[f64]) {
        assert_eq!(x.len(), self.signals, "one value per signal");
        let Some((t_prev, a_prev, x_prev)) = self.last.take() else {
            self.start = Some((angle, t));
            self.last = Some((t, angle, x.to_vec()));
            return;
        };
        let mut from = (t_prev, a_prev, x_prev);
        while let Some((a0, _)) = self.start {
            let end = a0 + self.window;
            if angle < end {
                break;
            }
            // The window ends inside this step: its sample there, by linear interpolation.
            let f = if angle > from.1 {
                (end - from.1) / (angle - from.1)
            } else {
                1.0
            };
            let t_end = from.0 + f * (t - from.0);
            let x_end: Vec<f64> = from.2.iter().zip(x).map(|(a, b)| a + f * (b - a)).collect();
            self.add(from.1, &from.2, end, &x_end);
            self.close(t_end);
            self.start = Some((end, t_end));
            from = (t_end, end, x_end);
        }
        self.add(from.1, &from.2, angle, x);
        self.last = Some((t, angle, x.to_vec()));
    }

    /// The trapezoid between two samples, into the running sums.
    fn add(&mut self, a0: f64, x0: &[f64], a1: f64, x1: &[f64]) {
        let h = 0.5 * (a1 - a0);
        if h <= 0.0 {
            return;
        }
        for (end, xs) in [(a0, x0), (a1, x1)] {
            for (tw, k) in self.twiddle.iter_mut().zip(&self.orders) {
                let (s, c) = (k * end).sin_cos();
                *tw = [c * h, -s * h];
            }
            let n = self.orders.len();
            for (sig, &v) in xs.iter().enumerate() {
                for (sum, tw) in self.sums[sig * n..(sig + 1) * n]
                    .iter_mut()
                    .zip(&self.twiddle)
                {
                    sum[0] += v * tw[0];
                    sum[1] += v * tw[1];
                }
            }
        }
    }

    fn close(&mut self, t1: f64) {
        let (_, t0) = self.start.unwrap_or((0.0, t1));
        let scale = 2.0 / self.window;
        let n = self.orders.len();
        let mut amplitude = vec![vec![0.0; n]; self.signals];
        let mut phase = vec![vec![0.0; n]; self.signals];
        for sig in 0..self.signals {
            for j in 0..n {
                let [re, im] = self.sums[sig * n + j];
                amplitude[sig][j] = (re * scale).hypot(im * scale);
                phase[sig][j] = im.atan2(re);
            }
        }
        self.sums.fill([0.0; 2]);
        let span = (t1 - t0).max(f64::MIN_POSITIVE);
        self.windows.push(TrackedWindow {
            t0,
            t1,
            rpm: self.window / span * 30.0 / PI,
            amplitude,
            phase,
        });
    }

    /// Closes the window in progress if the angle has reached its end but for `slack` of the
    /// window (a window meant to end on the last sample, which round-off left short of it).
    pub fn finish(&mut self, slack: f64) {
        if let (Some((a0, _)), Some((t, angle, _))) = (self.start, &self.last)
            && *angle >= a0 + self.window * (1.0 - slack)
        {
            let t = *t;
            self.close(t);
            self.start = None;
        }
    }

    /// The windows completed so far.
    #[must_use]
    pub fn windows(&self) -> &[TrackedWindow] {
        &self.windows
    }

    /// The orders tracked.
    #[must_use]
    pub fn orders(&self) -> &[f64] {
        &self.orders
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At a constant speed the trapezoidal sums over whole revolutions give every whole
    /// order's amplitude and phase but for the windows' ends, which fall between samples:
    /// the interpolated end sample errs by at most `(k h)^2 A_k / 8` per term over a piece
    /// of at most `h` of the window (signal 0); a term at order 7.3 leaks onto
    /// order `k` through the window's rectangle by at most `A / (pi |7.3 - k| R)` over `R`
    /// revolutions (signal 1).
    #[test]
    fn steady_orders_are_exact_and_a_term_between_them_leaks_as_its_window_says() {
        let (w, dt, revolutions) = (100.0, 1e-4, 10.0);
        let mut tracker = OrderTracker::new(&[1.0, 2.0], 2.0 * PI * revolutions, 2);
        let steps = (3.0 * 2.0 * PI * revolutions / (w * dt)).round() as usize + 10;
        for i in 0..=steps {
            let t = i as f64 * dt;
            let a = w * t;
            let whole = 3.0 + 2.0 * (a + 0.3).cos() + 0.5 * (2.0 * a - 1.0).cos() + (9.0 * a).sin();
            tracker.push(t, a, &[whole, whole + 0.7 * (7.3 * a).cos()]);
        }
        let windows = tracker.windows();
        assert_eq!(windows.len(), 3);
        let h = w * dt;
        let ends: f64 = [(1.0, 2.0), (2.0, 0.5), (9.0, 1.0)]
            .iter()
            .map(|(k, amp)| (k * h).powi(2) * amp / 8.0)
            .sum();
        let tol = 2.0 * 2.0 / (2.0 * PI * revolutions) * h * ends;
        for win in windows {
            assert!((win.amplitude[0][0] - 2.0).abs() < tol, "{win:?}");
            assert!((win.amplitude[0][1] - 0.5).abs() < tol, "{win:?}");
            assert!((win.phase[0][1] + 1.0).abs() < tol / 0.5, "{win:?}");
            for (j, k) in [1.0, 2.0].iter().enumerate() {
                let leak = 0.7 / (PI * (7.3 - k) * revolutions);
                assert!(
                    (win.amplitude[1][j] - win.amplitude[0][j]).abs() <= leak,
                    "{win:?}"
                );
            }
            assert!((win.rpm - w * 30.0 / PI).abs() < 1e-6 * win.rpm);
        }
    }
}
