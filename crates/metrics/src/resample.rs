//! Resampling a series onto other time points.

use crate::MetricsError;

/// The interval `[t[i], t[i+1]]` holding `x` (clamped to the ends) and the local coordinate.
fn locate(t: &[f64], x: f64) -> (usize, f64) {
    let i = t.partition_point(|&ti| ti <= x).clamp(1, t.len() - 1) - 1;
    let h = t[i + 1] - t[i];
    (i, (x - t[i]) / h)
}

fn check(t: &[f64], lens: &[usize]) -> Result<(), MetricsError> {
    if t.len() < 2 {
        return Err(MetricsError::Empty);
    }
    for &len in lens {
        if len != t.len() {
            return Err(MetricsError::Length {
                reference: t.len(),
                simulated: len,
            });
        }
    }
    match t
        .windows(2)
        .position(|w| w[1].is_nan() || w[0].is_nan() || w[1] <= w[0])
    {
        Some(i) => Err(MetricsError::NotIncreasing { index: i + 1 }),
        None => Ok(()),
    }
}

/// Linear interpolation of `(t, x)` at `at`; outside `[t_0, t_last]` the end intervals are
/// extended. Second-order accurate: error `h^2 max|x''| / 8`.
///
/// # Errors
/// [`MetricsError`] for fewer than two points, lengths that differ, or times not strictly
/// increasing.
pub fn linear(t: &[f64], x: &[f64], at: &[f64]) -> Result<Vec<f64>, MetricsError> {
    check(t, &[x.len()])?;
    Ok(at
        .iter()
        .map(|&s| {
            let (i, w) = locate(t, s);
            x[i] + w * (x[i + 1] - x[i])
        })
        .collect())
}

/// Cubic Hermite interpolation of `(t, x)` with derivatives `dx` at `at`: exact for cubics,
/// fourth-order accurate, error `h^4 max|x''''| / 384`.
///
/// # Errors
/// As [`linear`].
pub fn hermite(t: &[f64], x: &[f64], dx: &[f64], at: &[f64]) -> Result<Vec<f64>, MetricsError> {
    check(t, &[x.len(), dx.len()])?;
    Ok(at
        .iter()
        .map(|&s| {
            let (i, w) = locate(t, s);
            let h = t[i + 1] - t[i];
            let (w2, w3) = (w * w, w * w * w);
            let h00 = 2.0 * w3 - 3.0 * w2 + 1.0;
            let h10 = w3 - 2.0 * w2 + w;
            let h01 = -2.0 * w3 + 3.0 * w2;
            let h11 = w3 - w2;
            h00 * x[i] + h10 * h * dx[i] + h01 * x[i + 1] + h11 * h * dx[i + 1]
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_by_hand() {
        let y = linear(&[0.0, 1.0, 3.0], &[0.0, 2.0, -2.0], &[0.5, 2.0, 3.0, -1.0]).unwrap();
        assert_eq!(y, vec![1.0, 0.0, -2.0, -2.0]);
    }

    #[test]
    fn hermite_is_exact_on_a_cubic() {
        let f = |t: f64| t * t * t - 2.0 * t + 1.0;
        let df = |t: f64| 3.0 * t * t - 2.0;
        let t = [0.0, 0.7, 1.5, 3.0];
        let x: Vec<f64> = t.iter().map(|&s| f(s)).collect();
        let dx: Vec<f64> = t.iter().map(|&s| df(s)).collect();
        let at = [0.1, 0.7, 1.2, 2.9];
        for (s, y) in at.iter().zip(hermite(&t, &x, &dx, &at).unwrap()) {
            assert!((y - f(*s)).abs() < 1e-13, "{s}: {y} vs {}", f(*s));
        }
    }

    #[test]
    fn refuses_bad_grids() {
        assert_eq!(linear(&[0.0], &[1.0], &[0.0]), Err(MetricsError::Empty));
        assert_eq!(
            linear(&[0.0, 0.0], &[1.0, 2.0], &[0.0]),
            Err(MetricsError::NotIncreasing { index: 1 })
        );
        assert!(hermite(&[0.0, 1.0], &[1.0, 2.0], &[1.0], &[0.5]).is_err());
    }
}
