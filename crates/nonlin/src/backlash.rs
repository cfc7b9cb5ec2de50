//! The backlash (dead-zone) force of the seed's eq. 9 and its contact-state classifier.

/// Which flank of a clearance is in contact.
///
/// The integer values are the seed's contact condition: `+1` when the relative displacement
/// exceeds the half-clearance (`delta > b`), `0` inside the clearance (`|delta| <= b`), `-1` on
/// the back flank (`delta < -b`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(i8)]
pub enum Contact {
    /// Back-flank contact, `delta < -b`.
    Negative = -1,
    /// Free flight inside the clearance, `|delta| <= b`.
    Free = 0,
    /// Drive-flank contact, `delta > b`.
    Positive = 1,
}

impl Contact {
    /// The seed's integer contact condition: -1, 0 or +1.
    #[inline]
    #[must_use]
    pub fn as_i8(self) -> i8 {
        self as i8
    }

    /// The state with the flanks exchanged (`+1 <-> -1`), as under a mirrored load.
    #[inline]
    #[must_use]
    pub fn mirrored(self) -> Self {
        match self {
            Self::Negative => Self::Positive,
            Self::Free => Self::Free,
            Self::Positive => Self::Negative,
        }
    }

    /// Whether a flank is engaged (`+1` or `-1`).
    #[inline]
    #[must_use]
    pub fn is_engaged(self) -> bool {
        self != Self::Free
    }
}

/// Written as the seed's integer contact condition (-1, 0, +1).
impl serde::Serialize for Contact {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_i8(self.as_i8())
    }
}

/// Read from the seed's integer contact condition (-1, 0, +1).
impl<'de> serde::Deserialize<'de> for Contact {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match i8::deserialize(d)? {
            -1 => Ok(Self::Negative),
            0 => Ok(Self::Free),
            1 => Ok(Self::Positive),
            k => Err(serde::de::Error::custom(format!(
                "contact state {k}: expected -1, 0 or 1"
            ))),
        }
    }
}

/// An invalid backlash parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BacklashError {
    /// The half-clearance must be finite and non-negative.
    #[error("half-clearance b must be finite and >= 0, got {b}")]
    HalfClearance {
        /// The value given.
        b: f64,
    },
    /// The stiffness ratio inside the clearance must lie in [0, 1].
    #[error("stiffness ratio alpha must lie in [0, 1], got {alpha}")]
    Ratio {
        /// The value given.
        alpha: f64,
    },
}

/// The normalized backlash law of eq. 9: a unit-stiffness spring with a clearance of half-width
/// `b`, inside which a fraction `alpha` of the stiffness remains.
///
/// ```text
///          | delta - b + alpha b    delta >  b
/// f(delta) = | alpha delta            |delta| <= b        (eq. 9)
///          | delta + b - alpha b    delta < -b
/// ```
///
/// `f` has the units of `delta` (m along the line of action for a gear mesh); multiply by the
/// mesh stiffness for a force. It is odd, continuous, and piecewise linear with slope `alpha`
/// inside and 1 outside. `alpha = 0` is the classical dead zone (no force in free flight);
/// `b = 0` is a linear spring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backlash {
    b: f64,
    alpha: f64,
}

impl Backlash {
    /// A backlash law with half-clearance `b` (m) and stiffness ratio `alpha` (-).
    ///
    /// # Errors
    /// [`BacklashError`] when `b` is negative or not finite, or `alpha` lies outside [0, 1].
    pub fn new(b: f64, alpha: f64) -> Result<Self, BacklashError> {
        if !(b.is_finite() && b >= 0.0) {
            return Err(BacklashError::HalfClearance { b });
        }
        if !(0.0..=1.0).contains(&alpha) {
            return Err(BacklashError::Ratio { alpha });
        }
        Ok(Self { b, alpha })
    }

    /// The half-clearance `b` (m).
    #[inline]
    #[must_use]
    pub fn half_clearance(&self) -> f64 {
        self.b
    }

    /// The stiffness ratio `alpha` inside the clearance (-).
    #[inline]
    #[must_use]
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The contact state of a relative displacement `delta`; `|delta| = b` counts as free.
    #[inline]
    #[must_use]
    pub fn contact(&self, delta: f64) -> Contact {
        if delta > self.b {
            Contact::Positive
        } else if delta < -self.b {
            Contact::Negative
        } else {
            Contact::Free
        }
    }

    /// The normalized force `f(delta)` of eq. 9 (units of `delta`).
    #[inline]
    #[must_use]
    pub fn force(&self, delta: f64) -> f64 {
        self.force_in(self.contact(delta), delta)
    }

    /// Eq. 9 evaluated on the branch of a given contact state, whatever `delta` is.
    ///
    /// This is the linear law a Newton iteration sees once the regime is fixed.
    #[inline]
    #[must_use]
    pub fn force_in(&self, state: Contact, delta: f64) -> f64 {
        let gap = (1.0 - self.alpha) * self.b;
        match state {
            Contact::Positive => delta - gap,
            Contact::Free => self.alpha * delta,
            Contact::Negative => delta + gap,
        }
    }

    /// The slope `df/ddelta`: 1 in contact, `alpha` inside (and at `|delta| = b > 0`).
    #[inline]
    #[must_use]
    pub fn slope(&self, delta: f64) -> f64 {
        self.slope_in(self.contact(delta))
    }

    /// The slope of the branch of a given contact state. Without a clearance (`b = 0`) the
    /// law is the line `f = delta` and its slope 1 in every state, `delta = 0` included.
    #[inline]
    #[must_use]
    pub fn slope_in(&self, state: Contact) -> f64 {
        match state {
            Contact::Free if self.b > 0.0 => self.alpha,
            _ => 1.0,
        }
    }

    /// The potential `V(delta)` with `dV/ddelta = f(delta)` and `V(0) = 0` (units of `delta^2`):
    /// `alpha delta^2 / 2` inside, and outside
    /// `alpha b^2 / 2 + alpha b (|delta| - b) + (|delta| - b)^2 / 2`.
    #[inline]
    #[must_use]
    pub fn potential(&self, delta: f64) -> f64 {
        let x = delta.abs();
        if x <= self.b {
            0.5 * self.alpha * x * x
        } else {
            let s = x - self.b;
            self.alpha * self.b * (0.5 * self.b + s) + 0.5 * s * s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const ALPHAS: [f64; 4] = [0.0, 0.3, 0.6, 1.0];

    #[test]
    fn rejects_bad_parameters() {
        assert_eq!(
            Backlash::new(-1e-3, 0.0),
            Err(BacklashError::HalfClearance { b: -1e-3 })
        );
        assert!(Backlash::new(f64::NAN, 0.0).is_err());
        assert!(Backlash::new(f64::INFINITY, 0.0).is_err());
        assert_eq!(
            Backlash::new(1e-3, 1.5),
            Err(BacklashError::Ratio { alpha: 1.5 })
        );
        assert!(Backlash::new(1e-3, -0.1).is_err());
        assert!(Backlash::new(1e-3, f64::NAN).is_err());
    }

    #[test]
    fn classifier_at_and_around_the_flanks() {
        let b = 5e-4;
        let g = Backlash::new(b, 0.3).unwrap();
        let up = b * (1.0 + f64::EPSILON);
        assert_eq!(g.contact(0.0), Contact::Free);
        assert_eq!(g.contact(b), Contact::Free);
        assert_eq!(g.contact(-b), Contact::Free);
        assert_eq!(g.contact(up), Contact::Positive);
        assert_eq!(g.contact(-up), Contact::Negative);
        assert_eq!(g.contact(b * (1.0 - f64::EPSILON)), Contact::Free);
        assert_eq!(g.contact(1.0), Contact::Positive);
        assert_eq!(g.contact(-1.0), Contact::Negative);
        assert_eq!(Contact::Positive.as_i8(), 1);
        assert_eq!(Contact::Free.as_i8(), 0);
        assert_eq!(Contact::Negative.as_i8(), -1);
    }

    #[test]
    fn force_values_by_hand_for_each_alpha() {
        let b = 1.0;
        for alpha in ALPHAS {
            let g = Backlash::new(b, alpha).unwrap();
            // Inside: alpha delta.
            assert_eq!(g.force(0.5), alpha * 0.5);
            assert_eq!(g.force(-0.5), -alpha * 0.5);
            // At the flank: alpha b from either branch.
            assert_eq!(g.force(b), alpha * b);
            assert!((g.force_in(Contact::Positive, b) - alpha * b).abs() < 1e-15);
            // Outside: delta - b + alpha b.
            assert!((g.force(3.0) - (3.0 - 1.0 + alpha)).abs() < 1e-15);
            assert!((g.force(-3.0) - (-3.0 + 1.0 - alpha)).abs() < 1e-15);
            assert_eq!(g.slope(0.5), alpha);
            assert_eq!(g.slope(b), alpha);
            assert_eq!(g.slope(2.0), 1.0);
            assert_eq!(g.slope(-2.0), 1.0);
        }
    }

    #[test]
    fn alpha_one_is_a_linear_spring_whatever_b() {
        let g = Backlash::new(0.7, 1.0).unwrap();
        for d in [-2.0, -0.7, -0.1, 0.0, 0.3, 0.7, 5.0] {
            assert!((g.force(d) - d).abs() < 1e-15);
            assert_eq!(g.slope(d), 1.0);
        }
    }

    #[test]
    fn zero_clearance_is_a_linear_spring_with_contact_by_sign() {
        for alpha in ALPHAS {
            let g = Backlash::new(0.0, alpha).unwrap();
            assert_eq!(g.force(2.5), 2.5);
            assert_eq!(g.force(-2.5), -2.5);
            assert_eq!(g.force(0.0), 0.0);
            assert_eq!(g.contact(1e-300), Contact::Positive);
            assert_eq!(g.contact(-1e-300), Contact::Negative);
            assert_eq!(g.contact(0.0), Contact::Free);
            assert_eq!(g.potential(2.0), 2.0);
            // A line through the origin: slope 1 there too, whatever alpha.
            assert_eq!(g.slope(0.0), 1.0);
        }
    }

    #[test]
    fn dead_zone_has_no_force_or_energy_inside() {
        let g = Backlash::new(1e-3, 0.0).unwrap();
        for d in [-1e-3, -4e-4, 0.0, 7e-4, 1e-3] {
            assert_eq!(g.force(d), 0.0);
            assert_eq!(g.potential(d), 0.0);
        }
        assert!((g.potential(3e-3) - 0.5 * 4e-6).abs() < 1e-20);
    }

    proptest! {
        #[test]
        fn odd_continuous_and_consistent(
            b in 0.0..2.0f64,
            alpha in 0.0..=1.0f64,
            delta in -5.0..5.0f64,
        ) {
            let g = Backlash::new(b, alpha).unwrap();
            // Odd: the classifier and the law are mirror images.
            prop_assert_eq!(g.force(-delta), -g.force(delta));
            prop_assert_eq!(g.contact(-delta), g.contact(delta).mirrored());
            prop_assert_eq!(g.potential(-delta), g.potential(delta));
            // Continuous at the flanks: both branches agree there to round-off.
            for flank in [b, -b] {
                let state = if flank > 0.0 { Contact::Positive } else { Contact::Negative };
                prop_assert!((g.force_in(state, flank) - g.force_in(Contact::Free, flank)).abs()
                    <= 4.0 * f64::EPSILON * b.max(f64::MIN_POSITIVE));
            }
            // The slope is the derivative of the force, the force that of the potential,
            // away from the kinks (central differences are exact on linear and quadratic
            // pieces, up to round-off of order eps |x| / h).
            let h = 1e-6;
            if (delta.abs() - b).abs() > 2.0 * h {
                let df = (g.force(delta + h) - g.force(delta - h)) / (2.0 * h);
                let dv = (g.potential(delta + h) - g.potential(delta - h)) / (2.0 * h);
                prop_assert!((df - g.slope(delta)).abs() < 1e-8);
                prop_assert!((dv - g.force(delta)).abs() < 1e-8);
            }
        }
    }
}
