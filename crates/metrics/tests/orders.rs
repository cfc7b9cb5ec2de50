//! Computed order tracking of synthetic signals of known order content under a speed ramp.

use std::f64::consts::PI;

use metrics::order_cut;

/// A linear ramp from 1,000 to 3,000 rpm over 2 s, sampled every 0.1 ms.
const W0: f64 = 1000.0 * PI / 30.0; // rad/s
const ALPHA: f64 = 2000.0 * PI / 30.0 / 2.0; // rad/s^2
const DT: f64 = 1e-4; // s

fn theta(t: f64) -> f64 {
    W0 * t + 0.5 * ALPHA * t * t
}

/// The time the ramp reaches the angle `a`, the root of `ALPHA t^2 / 2 + W0 t - a = 0`.
fn time_of(a: f64) -> f64 {
    (-W0 + (W0 * W0 + 2.0 * ALPHA * a).sqrt()) / ALPHA
}

/// Terms `(order, amplitude, phase)` of the signal; order 3.5 is not tracked, but it repeats
/// over the same two revolutions as 0.5, so it is orthogonal to the tracked orders there.
const TERMS: [(f64, f64, f64); 4] = [
    (0.5, 0.8, 0.2),
    (2.0, 3.0, 0.4),
    (3.5, 2.0, 0.0),
    (4.0, 1.5, -1.0),
];

#[test]
fn a_ramp_of_steady_orders_shows_each_orders_amplitude_and_phase_at_every_speed() {
    let n = (2.0 / DT).round() as usize;
    let t: Vec<f64> = (0..=n).map(|i| i as f64 * DT).collect();
    let angle: Vec<f64> = t.iter().map(|&t| theta(t)).collect();
    let x: Vec<f64> = angle
        .iter()
        .map(|&a| {
            5.0 + TERMS
                .iter()
                .map(|(k, amp, p)| amp * (k * a + p).cos())
                .sum::<f64>()
        })
        .collect();
    let orders = [0.5, 2.0, 4.0];
    let cut = order_cut(&t, &angle, &x, &orders, 1).unwrap();
    // Over the ramp's 2 s the crank turns 2 W0 + 2 ALPHA = 628 rad, 49 cycles of 4 pi.
    assert_eq!(cut.len(), (theta(2.0) / (4.0 * PI)).floor() as usize);
    // The interpolation's bound, 3 (k h)^4 A / 128 a term at the largest step h, and twice
    // that on a coefficient.
    let h = (W0 + ALPHA * 2.0) * DT;
    let bound: f64 = 2.0
        * TERMS
            .iter()
            .map(|(k, a, _)| 3.0 * (k * h).powi(4) * a / 128.0)
            .sum::<f64>();
    for (w, window) in cut.iter().enumerate() {
        for (j, &k) in orders.iter().enumerate() {
            let (_, a, p) = TERMS.iter().find(|term| term.0 == k).unwrap();
            assert!(
                (window.amplitude[j] - a).abs() <= bound,
                "window {w}, order {k}: {} against {a} (bound {bound:e})",
                window.amplitude[j]
            );
            assert!(
                (window.phase[j] - p).abs() <= bound / a,
                "order {k}: {}",
                window.phase[j]
            );
        }
        // The mean speed over the window: its angle over the time the ramp takes to turn it.
        let (a0, a1) = (w as f64 * 4.0 * PI, (w + 1) as f64 * 4.0 * PI);
        let rpm = (a1 - a0) / (time_of(a1) - time_of(a0)) * 30.0 / PI;
        assert!(
            (window.rpm - rpm).abs() <= 1e-6 * rpm,
            "{} against {rpm}",
            window.rpm
        );
    }
    // The speeds run up the ramp.
    assert!(cut.windows(2).all(|w| w[1].rpm > w[0].rpm));
    assert!(cut[0].rpm > 1000.0 && cut[cut.len() - 1].rpm < 3000.0);
}

#[test]
fn an_order_missing_from_the_signal_shows_nothing_and_bad_input_is_refused() {
    let t: Vec<f64> = (0..20_000).map(|i| f64::from(i) * DT).collect();
    let angle: Vec<f64> = t.iter().map(|&t| 200.0 * t).collect();
    let x: Vec<f64> = angle.iter().map(|&a| (2.0 * a).cos()).collect();
    let cut = order_cut(&t, &angle, &x, &[1.0, 2.0, 3.0], 2).unwrap();
    // Only the interpolation's error, 3 (2 h)^4 / 128 at h = 0.02 rad, leaks into the others.
    let bound = 2.0 * 3.0 * (2.0 * 200.0 * DT).powi(4) / 128.0;
    for w in &cut {
        assert!(w.amplitude[0] < bound && w.amplitude[2] < bound, "{w:?}");
        assert!((w.amplitude[1] - 1.0).abs() < bound);
        assert!((w.rpm - 200.0 * 30.0 / PI).abs() < 1e-6);
    }
    assert!(order_cut(&t, &angle, &x, &[0.0], 1).is_err());
    let mut back = angle.clone();
    back[7] = back[6];
    assert!(order_cut(&t, &back, &x, &[2.0], 1).is_err());
    // 2 s at 200 rad/s is 400 rad: no window of 1,000 revolutions.
    assert!(order_cut(&t, &angle, &x, &[2.0], 1000).is_err());
}
