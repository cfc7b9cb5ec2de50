//! The step ladder of adaptive runs: step lengths `dt_max 2^(-k/4)`, `k = 0, 1, ...`.
//!
//! The controller takes the step its error estimate allows down to the ladder, shortening it
//! by at most 16 %. In exchange consecutive steps repeat a few lengths, so that a
//! piecewise-linear system factorizes its effective matrix once per contact state and rung
//! (the tangent cache) instead of at every step whose length the estimate moved. The rung is
//! read off the bits of one quotient: no root, logarithm or power per step.

use super::Adaptive;

/// `2^(j/4)`, `j = 0..4`.
const QUARTERS: [f64; 4] = [
    1.0,
    1.189_207_115_002_721,
    std::f64::consts::SQRT_2,
    1.681_792_830_507_429,
];

/// The step's safety factor on the estimate's ideal length.
const SAFETY: f64 = 0.9;

/// The most a step may grow or shrink against the one just taken.
const GROWTH: [f64; 2] = [0.2, 5.0];

/// `floor(4 log2 x)`, read off the bits of `x` (`x = 2^e m`, `m` in `[1, 2)`); saturated
/// for infinite, zero and subnormal `x`.
fn quarter_octaves(x: f64) -> i64 {
    if x.is_infinite() {
        return i64::MAX / 2;
    }
    if !x.is_normal() {
        return i64::MIN / 2;
    }
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    // The quarters passed, counted without a branch to mispredict.
    let j = QUARTERS[1..]
        .iter()
        .map(|&q| i64::from(q <= m))
        .sum::<i64>();
    4 * e + j
}

/// The length of rung `k`, `dt_max 2^(k/4)` (`k <= 0`).
fn length(k: i64, top: f64) -> f64 {
    let e = k.div_euclid(4).max(-1022);
    top * f64::from_bits(((e + 1023) as u64) << 52) * QUARTERS[k.rem_euclid(4) as usize]
}

/// The step after one of length `h` whose error estimate is `err` (1 at the tolerance): the
/// highest rung at most `h min(5, max(0.2, 0.9 err^(-1/3)))` (the estimate's error is third
/// order in the step), and at least `dt_min`.
pub(super) fn next(h: f64, err: f64, adaptive: &Adaptive) -> f64 {
    let top = adaptive.dt_max;
    // The reciprocal does not wait on `h`: only a product is on the step's critical path.
    let x = h * (1.0 / top);
    // Rung k is within the estimate's bound when 2^(k/4) dt_max <= 0.9 h err^(-1/3), that is
    // k <= (4/3) log2(y) with y = (0.9 x)^3 / err, and floor((4/3) log2 y) is
    // floor(floor(4 log2 y) / 3).
    let k = if err > 0.0 {
        let r = SAFETY * x;
        quarter_octaves(r * r * r / err).div_euclid(3)
    } else if err == 0.0 {
        0
    } else {
        i64::MIN / 2
    }
    .min(0);
    // The growth limits, rarely reached, are found only then.
    let k = if length(k, top) > GROWTH[1] * h {
        quarter_octaves(GROWTH[1] * x).min(0)
    } else if length(k + 1, top) <= GROWTH[0] * h {
        quarter_octaves(GROWTH[0] * x)
    } else {
        k
    };
    length(k, top).max(adaptive.dt_min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const ADAPTIVE: Adaptive = Adaptive {
        tol: 1e-6,
        dt_min: 1e-12,
        dt_max: 1e-2,
    };

    /// The ladder's lengths from their definition: `dt_max 2^(-k/4)`.
    fn ladder() -> Vec<f64> {
        (0..160)
            .map(|k| ADAPTIVE.dt_max * (-f64::from(k) / 4.0).exp2())
            .collect()
    }

    #[test]
    fn the_rungs_are_the_quarter_octaves_below_dt_max() {
        for (k, &exact) in ladder().iter().enumerate() {
            let rung = quarter_octaves(exact / ADAPTIVE.dt_max * (1.0 + 1e-12));
            assert_eq!(rung, -(k as i64));
            let found = length(rung, ADAPTIVE.dt_max);
            assert!(
                (found - exact).abs() <= 4.0 * f64::EPSILON * exact,
                "rung {k}: {found} against {exact}"
            );
        }
    }

    proptest! {
        /// The step is the highest rung at most the estimate's `h * factor`, computed here
        /// with the power the controller avoids.
        #[test]
        fn the_step_is_the_highest_rung_under_the_estimate(
            h in 1e-9f64..1e-2,
            err in prop_oneof![Just(0.0), 1e-6f64..1e3],
        ) {
            let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 5.0) };
            let bound = h * factor;
            let step = next(h, err, &ADAPTIVE);
            let expected = ladder().into_iter().find(|&r| r <= bound * (1.0 + 1e-12)).unwrap();
            // A rung within round-off of the bound may go either way.
            let ok = (step - expected).abs() <= 1e-12 * expected
                || (step - bound).abs() <= 1e-9 * bound;
            prop_assert!(ok, "h {h}, err {err}: {step} against {expected} (bound {bound})");
        }
    }
}
