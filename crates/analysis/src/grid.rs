//! Evenly spaced values between two decimal ends, as a person typing `LO:HI:N` means them:
//! value `i` is the `f64` nearest the exact `lo + i (hi - lo) / (N - 1)`, computed in decimal
//! from the ends' digits, so that `5e-5:2e-4:4` gives `1.5e-4` and not
//! `0.00015000000000000001`, and `2:40:39` gives `23` and not `23.000000000000004`.
//!
//! The ends' digits are their shortest round-trip decimals (ryu), which are the digits as typed
//! for any end of up to 15 significant digits. The exact value is a rational with denominator
//! `N - 1`; its decimal expansion, to 60 digits with a sticky last digit for a nonzero
//! remainder, is rounded to the nearest `f64` by the standard library's correctly rounded
//! parser. Where the scaled integers would overflow `i128` (ends some 20 orders of magnitude
//! apart) the values fall back to the floating-point formula.

/// `n` values from `lo` to `hi`, both included (`n = 1`: `lo` alone), each the `f64` nearest
/// the exact decimal grid point.
#[must_use]
pub fn even(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => (0..n)
            .map(|i| exact(lo, hi, i, n - 1).unwrap_or_else(|| float(lo, hi, i, n - 1)))
            .collect(),
    }
}

/// `lo + (hi - lo) i / steps` in floating point.
fn float(lo: f64, hi: f64, i: usize, steps: usize) -> f64 {
    if i == steps {
        hi
    } else {
        lo + (hi - lo) * i as f64 / steps as f64
    }
}

/// A finite decimal `mantissa * 10^exponent`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Decimal {
    mantissa: i128,
    exponent: i32,
}

impl Decimal {
    /// The shortest round-trip decimal of a finite `x`.
    fn of(x: f64) -> Option<Self> {
        if !x.is_finite() {
            return None;
        }
        let mut buffer = ryu::Buffer::new();
        let text = buffer.format_finite(x);
        let (digits, exponent) = match text.split_once('e') {
            Some((d, e)) => (d, e.parse::<i32>().ok()?),
            None => (text, 0),
        };
        let (sign, digits) = match digits.strip_prefix('-') {
            Some(rest) => (-1, rest),
            None => (1, digits),
        };
        let (whole, fraction) = digits.split_once('.').unwrap_or((digits, ""));
        let mut mantissa: i128 = 0;
        for c in whole.chars().chain(fraction.chars()) {
            mantissa = mantissa
                .checked_mul(10)?
                .checked_add(i128::from(c.to_digit(10)?))?;
        }
        Some(Self {
            mantissa: sign * mantissa,
            exponent: exponent - i32::try_from(fraction.len()).ok()?,
        })
    }

    /// The mantissa at the smaller `exponent`.
    fn scaled(self, exponent: i32) -> Option<i128> {
        let shift = u32::try_from(self.exponent - exponent).ok()?;
        self.mantissa.checked_mul(10i128.checked_pow(shift)?)
    }
}

/// `lo + (hi - lo) i / steps` rounded once, from the ends' decimals; `None` on overflow.
fn exact(lo: f64, hi: f64, i: usize, steps: usize) -> Option<f64> {
    let (a, b) = (Decimal::of(lo)?, Decimal::of(hi)?);
    let exponent = a.exponent.min(b.exponent);
    let (a, b) = (a.scaled(exponent)?, b.scaled(exponent)?);
    let (i, steps) = (i128::try_from(i).ok()?, i128::try_from(steps).ok()?);
    // (a steps + (b - a) i) / steps, times 10^exponent.
    let numerator = a
        .checked_mul(steps)?
        .checked_add(b.checked_sub(a)?.checked_mul(i)?)?;
    Some(quotient(numerator, steps, exponent))
}

/// The `f64` nearest `numerator / denominator * 10^exponent` (`denominator > 0`).
fn quotient(numerator: i128, denominator: i128, exponent: i32) -> f64 {
    let sign = if numerator < 0 { "-" } else { "" };
    let n = numerator.unsigned_abs();
    let d = denominator.unsigned_abs();
    let mut text = format!("{sign}{}.", n / d);
    let mut rest = n % d;
    for _ in 0..60 {
        if rest == 0 {
            break;
        }
        rest *= 10;
        text.push(char::from(b'0' + u8::try_from(rest / d).expect("a digit")));
        rest %= d;
    }
    if rest != 0 {
        // A sticky digit: the expansion lies strictly between its truncation and the next
        // digit, so a value just above a rounding midpoint is not rounded down to it.
        text.push('1');
    }
    text.push_str(&format!("e{exponent}"));
    text.parse().expect("a decimal number")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shortest(values: &[f64]) -> Vec<String> {
        values
            .iter()
            .map(|&x| ryu::Buffer::new().format(x).to_owned())
            .collect()
    }

    #[test]
    fn grid_points_are_the_decimals_meant() {
        assert_eq!(
            shortest(&even(5e-5, 2e-4, 4)),
            ["0.00005", "0.0001", "0.00015", "0.0002"]
        );
        let f = even(2.0, 40.0, 39);
        assert!(
            f.iter().enumerate().all(|(k, &x)| x == (k + 2) as f64),
            "{f:?}"
        );
        // The floating-point formula misses some of these; the decimal grid hits each.
        let tenths = even(0.1, 0.9, 9);
        for (k, &x) in tenths.iter().enumerate() {
            assert_eq!(x, format!("0.{}", k + 1).parse::<f64>().unwrap());
        }
        assert_eq!(even(-0.45, 0.45, 91)[45], 0.0);
        assert_eq!(even(-0.45, 0.45, 91)[1], -0.44);
        assert_eq!(even(3.5, 3.5, 1), [3.5]);
        assert_eq!(even(1.0, 2.0, 0), Vec::<f64>::new());
    }

    #[test]
    fn an_inexact_point_is_the_nearest_double() {
        // 1/3 and 2/3: the nearest doubles are those of their decimal expansions.
        assert_eq!(even(0.0, 1.0, 4), [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]);
        // 1e-3 + 2e-3 / 7 * i against an independent rounding: within half an ulp of the
        // exact value, which an f64 formula evaluated with rounding at every operation does
        // not promise.
        for (i, &x) in even(1e-3, 3e-3, 8).iter().enumerate() {
            let exact = (7.0 * 1e-3 + 2e-3 * i as f64) / 7.0;
            assert!(
                (x - exact).abs() <= 2.0 * f64::EPSILON * exact,
                "{i}: {x} {exact}"
            );
        }
    }

    #[test]
    fn ends_far_apart_fall_back_to_the_formula() {
        let v = even(1e-300, 1e300, 3);
        assert_eq!(v[0], 1e-300);
        assert_eq!(v[2], 1e300);
        assert_eq!(v[1], 1e-300 + (1e300 - 1e-300) / 2.0);
    }
}
