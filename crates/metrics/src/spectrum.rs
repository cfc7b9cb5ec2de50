//! Amplitude spectra of uniformly sampled series: a Hann window and a real FFT.

use realfft::RealFftPlanner;

/// The one-sided amplitude spectrum of a series.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Frequencies (Hz), `k / (N dt)` for `k = 0 ..= N / 2`.
    pub frequency: Vec<f64>,
    /// The amplitude at each frequency, in the series' unit: a sinusoid of amplitude `A` on a
    /// bin shows `A` there (the window's coherent gain, 1/2, divided out).
    pub amplitude: Vec<f64>,
    /// The frequency resolution `1 / (N dt)` (Hz).
    pub resolution: f64,
}

/// Why a spectrum cannot be taken.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// Fewer than 8 samples.
    #[error("expected at least 8 samples, found {0}")]
    TooShort(usize),
    /// The times are not evenly spaced.
    #[error(
        "expected evenly spaced times (step {dt} s), found a step of {found} s at sample {index}"
    )]
    Uneven {
        /// The step of the first two samples (s).
        dt: f64,
        /// The offending step (s).
        found: f64,
        /// Where.
        index: usize,
    },
    /// A value or time is not finite.
    #[error("expected finite values, found {0} at sample {1}")]
    NotFinite(f64, usize),
}

/// The indices of the samples of `t` that lie on its regular grid `t_0 + k dt`, `dt` the
/// largest spacing (rows written at located events only ever split a grid step): the grid rows
/// of a time history, without the event rows between them.
#[must_use]
pub fn grid_rows(t: &[f64]) -> Vec<usize> {
    if t.len() < 3 {
        return (0..t.len()).collect();
    }
    let dt = t.windows(2).map(|w| w[1] - w[0]).fold(0.0f64, f64::max);
    if dt.is_nan() || dt <= 0.0 {
        return Vec::new();
    }
    (0..t.len())
        .filter(|&i| {
            let k = (t[i] - t[0]) / dt;
            (k - k.round()).abs() <= 1e-6
        })
        .collect()
}

/// The amplitude spectrum of `x` sampled at the evenly spaced times `t` (s): mean removed, a
/// Hann window `w_k = (1 - cos(2 pi k / N)) / 2` (Oppenheim & Schafer, Discrete-Time Signal
/// Processing, 3rd ed., sec. 7.5), a real FFT, and the one-sided amplitudes
/// `2 |X_k| / sum(w)`.
///
/// # Errors
/// [`SpectrumError`] for fewer than 8 samples, uneven times or non-finite values.
///
/// # Panics
/// If `t` and `x` differ in length.
pub fn amplitude_spectrum(t: &[f64], x: &[f64]) -> Result<Spectrum, SpectrumError> {
    assert_eq!(t.len(), x.len(), "one time per value");
    let n = x.len();
    if n < 8 {
        return Err(SpectrumError::TooShort(n));
    }
    for (i, (&ti, &xi)) in t.iter().zip(x).enumerate() {
        if !ti.is_finite() {
            return Err(SpectrumError::NotFinite(ti, i));
        }
        if !xi.is_finite() {
            return Err(SpectrumError::NotFinite(xi, i));
        }
    }
    let dt = t[1] - t[0];
    for (index, w) in t.windows(2).enumerate() {
        let found = w[1] - w[0];
        if dt.is_nan() || dt <= 0.0 || (found - dt).abs() > 1e-6 * dt {
            return Err(SpectrumError::Uneven { dt, found, index });
        }
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let window: Vec<f64> = (0..n)
        .map(|k| 0.5 * (1.0 - (std::f64::consts::TAU * k as f64 / n as f64).cos()))
        .collect();
    let gain: f64 = window.iter().sum();
    let mut input: Vec<f64> = x
        .iter()
        .zip(&window)
        .map(|(xi, wi)| (xi - mean) * wi)
        .collect();
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut output = fft.make_output_vec();
    fft.process(&mut input, &mut output)
        .map_err(|_| SpectrumError::TooShort(n))?;
    let resolution = 1.0 / (n as f64 * dt);
    Ok(Spectrum {
        frequency: (0..output.len()).map(|k| k as f64 * resolution).collect(),
        amplitude: output
            .iter()
            .enumerate()
            .map(|(k, c)| if k == 0 { 0.0 } else { 2.0 } * c.norm() / gain)
            .collect(),
        resolution,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sinusoid_on_a_bin_shows_its_amplitude_at_its_frequency() {
        // 3 V at 12.5 Hz over 2 s at 1 kHz: exactly bin 25.
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-3).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|t| 1.0 + 3.0 * (std::f64::consts::TAU * 12.5 * t).sin())
            .collect();
        let s = amplitude_spectrum(&t, &x).unwrap();
        assert!((s.resolution - 0.5).abs() < 1e-12);
        let peak = (0..s.amplitude.len())
            .max_by(|&a, &b| s.amplitude[a].total_cmp(&s.amplitude[b]))
            .unwrap();
        assert_eq!(s.frequency[peak], 12.5);
        assert!((s.amplitude[peak] - 3.0).abs() < 1e-9);
    }

    #[test]
    fn event_rows_between_grid_points_are_left_out() {
        let t = [0.0, 0.1, 0.15, 0.2, 0.3, 0.31, 0.4];
        assert_eq!(grid_rows(&t), vec![0, 1, 3, 4, 6]);
    }

    #[test]
    fn uneven_times_are_refused() {
        let t = [0.0, 0.1, 0.2, 0.25, 0.4, 0.5, 0.6, 0.7];
        assert!(matches!(
            amplitude_spectrum(&t, &[0.0; 8]),
            Err(SpectrumError::Uneven { index: 2, .. })
        ));
    }
}
