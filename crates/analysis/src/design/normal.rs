//! The standard normal distribution's CDF and quantile, from `libm` so that a design is the
//! same on every platform.

/// `Phi(x)`, the standard normal CDF: `erfc(-x / sqrt 2) / 2` (Abramowitz & Stegun 26.2.29).
pub fn cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// `Phi^-1(p)` for `0 < p < 1`: Wichura's AS 241 (PPND16, Applied Statistics 37(3), 1988),
/// relative error about 1e-16; `-inf` and `+inf` at 0 and 1.
// The coefficients as AS 241 publishes them, to 20 digits: the compiler rounds them once.
#[allow(clippy::excessive_precision)]
pub fn quantile(p: f64) -> f64 {
    const A: [f64; 8] = [
        3.387_132_872_796_366_608,
        1.331_416_678_917_843_774_5e2,
        1.971_590_950_306_551_442_7e3,
        1.373_169_376_550_946_112_5e4,
        4.592_195_393_154_987_145_7e4,
        6.726_577_092_700_870_085_3e4,
        3.343_057_558_358_812_810_5e4,
        2.509_080_928_730_122_672_7e3,
    ];
    const B: [f64; 8] = [
        1.0,
        4.231_333_070_160_091_125_2e1,
        6.871_870_074_920_579_083e2,
        5.394_196_021_424_751_107_7e3,
        2.121_379_430_158_659_586_7e4,
        3.930_789_580_009_271_061e4,
        2.872_908_573_572_194_267_4e4,
        5.226_495_278_852_854_561e3,
    ];
    const C: [f64; 8] = [
        1.423_437_110_749_683_577_34,
        4.630_337_846_156_545_295_9,
        5.769_497_221_460_691_405_5,
        3.647_848_324_763_204_605_04,
        1.270_458_252_452_368_382_58,
        2.417_807_251_774_506_117_7e-1,
        2.272_384_498_926_918_458_33e-2,
        7.745_450_142_783_414_076_4e-4,
    ];
    const D: [f64; 8] = [
        1.0,
        2.053_191_626_637_758_821_87,
        1.676_384_830_183_803_849_4,
        6.897_673_349_851_000_045_5e-1,
        1.481_039_764_274_800_745_9e-1,
        1.519_866_656_361_645_719_66e-2,
        5.475_938_084_995_344_946e-4,
        1.050_750_071_644_416_843_24e-9,
    ];
    const E: [f64; 8] = [
        6.657_904_643_501_103_777_2,
        5.463_784_911_164_114_369_9,
        1.784_826_539_917_291_335_8,
        2.965_605_718_285_048_912_3e-1,
        2.653_218_952_657_612_309_3e-2,
        1.242_660_947_388_078_438_6e-3,
        2.711_555_568_743_487_578_15e-5,
        2.010_334_399_292_288_132_65e-7,
    ];
    const F: [f64; 8] = [
        1.0,
        5.998_322_065_558_879_376_9e-1,
        1.369_298_809_227_358_053_1e-1,
        1.487_536_129_085_061_485_25e-2,
        7.868_691_311_456_132_591e-4,
        1.846_318_317_510_054_681_8e-5,
        1.421_511_758_316_445_888_7e-7,
        2.044_263_103_389_939_785_64e-15,
    ];
    let ratio = |num: &[f64; 8], den: &[f64; 8], r: f64| horner(num, r) / horner(den, r);
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        return q * ratio(&A, &B, 0.180_625 - q * q);
    }
    let r = (-libm::log(if q < 0.0 { p } else { 1.0 - p })).sqrt();
    let x = if r <= 5.0 {
        ratio(&C, &D, r - 1.6)
    } else {
        ratio(&E, &F, r - 5.0)
    };
    if q < 0.0 { -x } else { x }
}

/// `c[0] + c[1] r + ... + c[7] r^7`.
fn horner(c: &[f64; 8], r: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * r + k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quantile_inverts_the_cdf_and_has_its_known_values() {
        // Known quantiles (to 16 digits, from the closed series of erf's inverse).
        assert!((quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-15);
        assert!((quantile(0.841_344_746_068_542_9) - 1.0).abs() < 1e-14);
        assert_eq!(quantile(0.5), 0.0);
        // Where Phi(x) keeps its digits (the lower tail and the middle), Phi^-1 gives x back
        // to the two functions' round-off.
        for &x in &[-8.0, -5.5, -3.0, -1.0, -0.1, 0.3, 1.5] {
            let back = quantile(cdf(x));
            assert!(
                (back - x).abs() < 1e-13 * (1.0 + x.abs()),
                "x {x}: back {back}"
            );
        }
        // Symmetry, at probabilities whose complements are exact: 1 - 2^-k.
        for k in 2..=40 {
            let p = 0.5f64.powi(k);
            let (lo, hi) = (quantile(p), quantile(1.0 - p));
            assert!(
                (lo + hi).abs() < 1e-15 * hi.abs().max(1.0),
                "p 2^-{k}: {lo} {hi}"
            );
        }
        assert_eq!(quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(quantile(1.0), f64::INFINITY);
    }
}
