//! The model file's driveline elements: clutch dampers, friction, and the mesh's stiffness
//! variation, transmission error and contact law. `docs/model-format.md` documents each field.

use serde::{Deserialize, Serialize};

/// A clutch damper between two nodes (`to` may be `ground`), acting on its wind-up angle
/// `x = u_from - u_to`: a staged spring, a Coulomb slider in parallel (its hysteresis) and a
/// viscous damper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clutch {
    /// Unique name.
    pub name: String,
    /// DOF name or `ground`.
    pub from: String,
    /// DOF name or `ground`.
    pub to: String,
    /// The torque-angle curve for `x >= 0` (drive), from the origin outwards; the last stage
    /// has no `until` and extends beyond.
    pub stages: Vec<Stage>,
    /// The same for `x <= 0` (coast), with positive `until` magnitudes (default: the mirror of
    /// `stages`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coast_stages: Option<Vec<Stage>>,
    /// The friction torque of the hysteresis slider (N m), >= 0 (default: 0), on every stage
    /// that does not give its own.
    #[serde(default)]
    pub hysteresis: f64,
    /// Viscous damping (N m s/rad), >= 0 (default: 0).
    #[serde(default)]
    pub damping: f64,
    /// The slider's bond stiffness while it sticks (N m/rad), > 0 (default: as a friction
    /// element's, at the largest hysteresis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stick_stiffness: Option<f64>,
}

/// One stage of a clutch damper's curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    /// The slope of the torque-angle curve on this stage (N m/rad), >= 0.
    pub stiffness: f64,
    /// The angle magnitude where the stage ends (rad), > 0 and above the stage before; absent
    /// on the last stage only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<f64>,
    /// The hysteresis torque on this stage (N m), >= 0 (default: the clutch's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<f64>,
}

/// Coulomb friction with viscous drag on the relative motion `x = u_from - u_to` of two nodes
/// (`to` may be `ground`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Unique name.
    pub name: String,
    /// DOF name or `ground`.
    pub from: String,
    /// DOF name or `ground`.
    pub to: String,
    /// The sliding friction level (N m or N), > 0.
    pub torque: f64,
    /// Viscous drag (N m s/rad or N s/m), >= 0 (default: 0).
    #[serde(default)]
    pub viscous: f64,
    /// The static level at which a stuck contact breaks away (N m or N), >= `torque`
    /// (default: `torque`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakaway: Option<f64>,
    /// The bond stiffness while it sticks (N m/rad or N/m), > 0 (default: `breakaway` over
    /// [`DEFAULT_PRESLIP`], softened to `J_eff / (2 dt)^2` where the step could not follow
    /// that bond).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stick_stiffness: Option<f64>,
}

/// The pre-slip displacement of a slider's default bond (rad or m): a stuck slider creeps by
/// at most this much before it breaks away.
pub const DEFAULT_PRESLIP: f64 = 1e-6;

/// A periodic function: a sum of cosines in time or, with `teeth`, in the driver's angle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Periodic {
    /// The driver's tooth count: the harmonics are then orders of the mesh period `2 pi / z`
    /// in the driver's angle (default: none, the harmonics are in time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teeth: Option<f64>,
    /// The terms `amplitude cos(2 pi frequency t + phase)` or
    /// `amplitude cos(order teeth theta + phase)`.
    pub harmonics: Vec<Harmonic>,
}

/// One term of a [`Periodic`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Harmonic {
    /// Frequency (Hz), > 0, for a function of time (without `teeth`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency: Option<f64>,
    /// The order of the mesh frequency, an integer >= 1, for a function of the angle (with
    /// `teeth`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<f64>,
    /// Amplitude: relative (-) for a stiffness variation, m for a transmission error.
    pub amplitude: f64,
    /// Phase (rad) (default: 0).
    #[serde(default)]
    pub phase: f64,
}

/// How a mesh's flanks push.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ContactLaw {
    /// Eq. 9 with the damping gated to contact: a flank may pull while its damper does.
    #[default]
    Gated,
    /// As `gated`, but the contact force is clipped at zero: a flank lets go where its force
    /// would turn to a pull.
    NoTension,
    /// `no_tension` with the damping set from the mesh's `restitution`.
    Restitution,
}

impl ContactLaw {
    /// The name as written in the model file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Gated => "gated",
            Self::NoTension => "no_tension",
            Self::Restitution => "restitution",
        }
    }
}
