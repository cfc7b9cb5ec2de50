//! Drives: DOFs whose angle the model prescribes (a dyno holding a shaft's speed, an engine's
//! crank as a speed source with its irregularity), and the motion they prescribe.

use std::f64::consts::PI;

use integrator::Side;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::Order;

/// A DOF turned at a prescribed speed: it stops being an unknown (the elements on it see its
/// motion), and the torque the motion takes is its reaction, `<name>.torque`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Unique name (letters, digits, `_`, `-`).
    pub name: String,
    /// The DOF driven (a turning one).
    pub dof: String,
    /// Its mean speed.
    pub speed: Speed,
    /// Its angle's ripple about the mean, each term `amplitude cos(order phi + phase)` of the
    /// mean angle `phi` (amplitude in rad) (default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub irregularity: Vec<Order>,
}

/// A drive's mean speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Speed {
    /// `rpm` throughout.
    Constant {
        /// The speed (rpm), >= 0.
        rpm: f64,
    },
    /// Linear in time from `from_rpm` at t = 0 to `to_rpm` at `duration`, held after.
    Ramp {
        /// The speed at t = 0 (rpm), >= 0.
        from_rpm: f64,
        /// The speed from `duration` on (rpm), >= 0.
        to_rpm: f64,
        /// The ramp's length (s), > 0.
        duration: f64,
    },
}

/// rad/s per rpm.
const RPM: f64 = PI / 30.0;

impl Speed {
    /// The mean angle `phi(t)` (rad, 0 at t = 0), its speed and its acceleration; at the end
    /// of a ramp, where the acceleration jumps, the ramp's on `Side::Before`.
    #[must_use]
    pub fn mean(&self, t: f64, side: Side) -> (f64, f64, f64) {
        match *self {
            Self::Constant { rpm } => (rpm * RPM * t, rpm * RPM, 0.0),
            Self::Ramp {
                from_rpm,
                to_rpm,
                duration,
            } => {
                let (w0, w1) = (from_rpm * RPM, to_rpm * RPM);
                let alpha = (w1 - w0) / duration;
                if t < duration || (t == duration && side == Side::Before) {
                    (w0 * t + 0.5 * alpha * t * t, w0 + alpha * t, alpha)
                } else {
                    let at_end = w0 * duration + 0.5 * alpha * duration * duration;
                    (at_end + w1 * (t - duration), w1, 0.0)
                }
            }
        }
    }

    /// Where the speed has a kink (the end of a ramp), after `t`.
    #[must_use]
    pub fn next_kink(&self, t: f64) -> Option<f64> {
        match *self {
            Self::Ramp { duration, .. } if duration > t => Some(duration),
            _ => None,
        }
    }
}

impl Drive {
    /// The angle `theta(t) = phi(t) + sum a_k cos(k phi(t) + p_k)` (rad), its velocity and
    /// acceleration, by the chain rule through the mean angle `phi`.
    #[must_use]
    pub fn motion(&self, t: f64, side: Side) -> (f64, f64, f64) {
        let (phi, w, alpha) = self.speed.mean(t, side);
        let (mut u, mut du, mut ddu) = (phi, 1.0, 0.0);
        for h in &self.irregularity {
            let (sin, cos) = (h.order * phi + h.phase).sin_cos();
            u += h.amplitude * cos;
            du -= h.amplitude * h.order * sin;
            ddu -= h.amplitude * h.order * h.order * cos;
        }
        (u, du * w, du * alpha + ddu * w * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The velocity and acceleration are the angle's derivatives: central differences of
    /// step `h` err by `h^2` times the third and fourth derivatives over 6 and 12.
    #[test]
    fn the_motion_is_consistent_with_its_derivatives() {
        let drive = Drive {
            name: "crank".into(),
            dof: "crank".into(),
            speed: Speed::Ramp {
                from_rpm: 800.0,
                to_rpm: 3000.0,
                duration: 2.0,
            },
            irregularity: vec![
                Order {
                    order: 2.0,
                    amplitude: 0.004,
                    phase: 0.3,
                },
                Order {
                    order: 0.5,
                    amplitude: 0.001,
                    phase: 0.0,
                },
            ],
        };
        let h = 1e-5;
        for t in [0.1, 0.77, 1.9, 2.5] {
            let (u, v, a) = drive.motion(t, Side::After);
            let (um, vm, _) = drive.motion(t - h, Side::After);
            let (up, vp, _) = drive.motion(t + h, Side::After);
            // |u'''| <= (k w)^3 a_k summed, about 0.004 * 630^3 = 1e6 rad/s^3 at 3000 rpm.
            assert!((v - (up - um) / (2.0 * h)).abs() <= 1e6 * h * h, "{t}");
            assert!(
                (a - (vp - vm) / (2.0 * h)).abs() <= 1e9 * h * h + 1e-6 * a.abs(),
                "{t}"
            );
            assert!(u.is_finite());
        }
        // The mean speed holds after the ramp, continuous at its end.
        let end = drive.speed.mean(2.0, Side::After);
        let before = drive.speed.mean(2.0 - 1e-9, Side::After);
        // At the end itself, the ramp's acceleration before and none after.
        assert!(drive.speed.mean(2.0, Side::Before).2 > 0.0 && end.2 == 0.0);
        assert!((end.0 - before.0).abs() < 1e-6 && (end.1 - 3000.0 * RPM).abs() < 1e-9);
        assert_eq!(drive.speed.next_kink(1.0), Some(2.0));
        assert_eq!(drive.speed.next_kink(2.0), None);
    }
}
