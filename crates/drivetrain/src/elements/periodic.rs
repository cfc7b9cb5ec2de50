//! A periodic excitation of a mesh: a sum of cosines in time or in the driver's angle.

use std::f64::consts::TAU;

/// `sum a_i cos(w_i s + phi_i)` with `s` the time (s) or the driver's angle (rad): a mesh's
/// stiffness variation or transmission error.
#[derive(Clone, Debug, PartialEq)]
pub struct Periodic {
    /// Whether `s` is the driver's angle (`w_i = order_i z`) rather than the time
    /// (`w_i = 2 pi f_i`).
    in_angle: bool,
    /// `(w_i, a_i, phi_i)`.
    terms: Vec<(f64, f64, f64)>,
}

impl Periodic {
    /// The terms of a validated model's [`crate::Periodic`].
    #[must_use]
    pub fn new(p: &crate::Periodic) -> Self {
        let terms = p
            .harmonics
            .iter()
            .map(|h| {
                let w = match p.teeth {
                    Some(z) => h.order.unwrap_or(0.0) * z,
                    None => TAU * h.frequency.unwrap_or(0.0),
                };
                (w, h.amplitude, h.phase)
            })
            .collect();
        Self {
            in_angle: p.teeth.is_some(),
            terms,
        }
    }

    /// Whether it depends on the driver's angle.
    #[must_use]
    pub fn in_angle(&self) -> bool {
        self.in_angle
    }

    /// The value at time `t` with the driver at `angle`.
    #[inline]
    #[must_use]
    pub fn value(&self, t: f64, angle: f64) -> f64 {
        let s = if self.in_angle { angle } else { t };
        self.terms
            .iter()
            .map(|(w, a, phi)| a * (w * s + phi).cos())
            .sum()
    }

    /// Its time derivative, with the driver turning at `angle_rate`.
    #[inline]
    #[must_use]
    pub fn rate(&self, t: f64, angle: f64, angle_rate: f64) -> f64 {
        let (s, ds) = if self.in_angle {
            (angle, angle_rate)
        } else {
            (t, 1.0)
        };
        -ds * self
            .terms
            .iter()
            .map(|(w, a, phi)| a * w * (w * s + phi).sin())
            .sum::<f64>()
    }
}
