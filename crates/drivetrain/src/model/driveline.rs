//! What the element kinds' records share: a periodic excitation (a mesh's stiffness variation
//! and transmission error) and the default pre-slip of a slider's bond (clutches and
//! frictions). `docs/model-format.md` documents each field.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The pre-slip displacement of a slider's default bond (rad or m): a stuck slider creeps by
/// at most this much before it breaks away.
pub const DEFAULT_PRESLIP: f64 = 1e-6;

/// A periodic function: a sum of cosines in time or, with `teeth`, in the driver's angle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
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
