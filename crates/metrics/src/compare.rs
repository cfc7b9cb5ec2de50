//! Mean absolute and mean percentage errors (the seed's Tables 1 and 2).

/// Two series that cannot be compared.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// The series differ in length.
    #[error("series of different lengths: reference {reference}, simulated {simulated}")]
    Length {
        /// Reference length.
        reference: usize,
        /// Simulated length.
        simulated: usize,
    },
    /// Nothing to average.
    #[error("empty series")]
    Empty,
    /// Sample times that do not strictly increase.
    #[error("times not strictly increasing at index {index}")]
    NotIncreasing {
        /// The first offending index.
        index: usize,
    },
    /// A value is NaN or infinite.
    #[error("non-finite value at index {index}")]
    NonFinite {
        /// Where.
        index: usize,
    },
}

fn check(reference: &[f64], simulated: &[f64]) -> Result<(), MetricsError> {
    if reference.len() != simulated.len() {
        return Err(MetricsError::Length {
            reference: reference.len(),
            simulated: simulated.len(),
        });
    }
    if reference.is_empty() {
        return Err(MetricsError::Empty);
    }
    match reference
        .iter()
        .zip(simulated)
        .position(|(r, x)| !(r.is_finite() && x.is_finite()))
    {
        Some(index) => Err(MetricsError::NonFinite { index }),
        None => Ok(()),
    }
}

/// Mean absolute error `(1/N) sum |ref_i - x_i|`, in the series' unit.
///
/// # Errors
/// [`MetricsError`] for series of different or zero length, or with non-finite values.
pub fn mae(reference: &[f64], simulated: &[f64]) -> Result<f64, MetricsError> {
    check(reference, simulated)?;
    let sum: f64 = reference
        .iter()
        .zip(simulated)
        .map(|(r, x)| (r - x).abs())
        .sum();
    Ok(sum / reference.len() as f64)
}

/// Root-mean-square error `sqrt((1/N) sum (ref_i - x_i)^2)`, in the series' unit.
///
/// # Errors
/// As [`mae`].
pub fn rmse(reference: &[f64], simulated: &[f64]) -> Result<f64, MetricsError> {
    check(reference, simulated)?;
    let sum: f64 = reference
        .iter()
        .zip(simulated)
        .map(|(r, x)| (r - x).powi(2))
        .sum();
    Ok((sum / reference.len() as f64).sqrt())
}

/// Largest absolute error `max |ref_i - x_i|`, in the series' unit.
///
/// # Errors
/// As [`mae`].
pub fn max_abs(reference: &[f64], simulated: &[f64]) -> Result<f64, MetricsError> {
    check(reference, simulated)?;
    Ok(reference
        .iter()
        .zip(simulated)
        .map(|(r, x)| (r - x).abs())
        .fold(0.0, f64::max))
}

/// RMSE normalised by the reference's range `max ref - min ref` (-); `None` for a constant
/// reference.
///
/// # Errors
/// As [`mae`].
pub fn nrmse(reference: &[f64], simulated: &[f64]) -> Result<Option<f64>, MetricsError> {
    let e = rmse(reference, simulated)?;
    let (lo, hi) = reference
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
    let range = hi - lo;
    Ok((range > 0.0).then(|| e / range))
}

/// A mean percentage error and how many samples it left out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mpe {
    /// `(100/N') sum |ref_i - x_i| / |ref_i|` over the `N'` samples kept (%); `None` when every
    /// sample was below the floor.
    pub percent: Option<f64>,
    /// Samples with `|ref_i| < floor`, left out because the ratio blows up near zero.
    pub skipped: usize,
}

/// The seed's mean percentage error, `(100/N') sum |ref_i - x_i| / |ref_i|`, over the samples
/// where `|ref_i| >= floor` (in the series' unit); the others are counted, not averaged.
///
/// # Errors
/// As [`mae`].
pub fn mpe(reference: &[f64], simulated: &[f64], floor: f64) -> Result<Mpe, MetricsError> {
    check(reference, simulated)?;
    let (mut sum, mut kept) = (0.0, 0usize);
    for (r, x) in reference.iter().zip(simulated) {
        if r.abs() >= floor && *r != 0.0 {
            sum += (r - x).abs() / r.abs();
            kept += 1;
        }
    }
    Ok(Mpe {
        percent: (kept > 0).then(|| 100.0 * sum / kept as f64),
        skipped: reference.len() - kept,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mae_by_hand() {
        // |1-1.5| + |2-2| + |-3+2| = 0.5 + 0 + 1 = 1.5, over 3.
        assert!((mae(&[1.0, 2.0, -3.0], &[1.5, 2.0, -2.0]).unwrap() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn mpe_by_hand_with_a_floor() {
        // Kept: |1-1.1|/1 = 0.1 and |-4+3|/4 = 0.25, mean 0.175 = 17.5 %; 1e-9 is skipped.
        let m = mpe(&[1.0, 1e-9, -4.0], &[1.1, 5.0, -3.0], 1e-6).unwrap();
        assert_eq!(m.skipped, 1);
        assert!((m.percent.unwrap() - 17.5).abs() < 1e-12);
        let none = mpe(&[0.0, 0.0], &[1.0, 1.0], 0.0).unwrap();
        assert_eq!((none.percent, none.skipped), (None, 2));
    }

    #[test]
    fn rmse_max_and_nrmse_by_hand() {
        let r = [0.0, 2.0, 4.0, 2.0];
        let x = [1.0, 2.0, 4.0, -1.0];
        // Errors 1, 0, 0, 3: mean square 10/4, max 3, range 4.
        assert!((rmse(&r, &x).unwrap() - 2.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(max_abs(&r, &x).unwrap(), 3.0);
        assert!((nrmse(&r, &x).unwrap().unwrap() - 2.5f64.sqrt() / 4.0).abs() < 1e-15);
        assert_eq!(nrmse(&[1.0, 1.0], &[1.0, 2.0]).unwrap(), None);
    }

    #[test]
    fn refuses_series_it_cannot_compare() {
        assert_eq!(
            mae(&[1.0], &[1.0, 2.0]),
            Err(MetricsError::Length {
                reference: 1,
                simulated: 2
            })
        );
        assert_eq!(mae(&[], &[]), Err(MetricsError::Empty));
        assert_eq!(
            mae(&[1.0, f64::NAN], &[1.0, 2.0]),
            Err(MetricsError::NonFinite { index: 1 })
        );
    }
}
