//! Hand-written Newmark loops for two fixed problems, written for speed and nothing else: the
//! yardstick that the benches time the general engine against, not a product feature.
//!
//! - [`ImpactPair`]: the two-gear impact pair (seed eqs. 8-9) with one shaft to ground, fixed
//!   steps, contact switches located the way the general stepper locates them.
//! - [`CubicOscillator`]: one DOF on a cubic spring `k u + alpha u^3` with a damper and a
//!   constant force, full Newton-Raphson at every step (seed eqs. 3-7).
//!
//! Everything lives in stack arrays; the impact pair's effective matrix of each contact state
//! at the grid step is factorized once. The arithmetic follows the general stepper's operation
//! for operation (the acceleration form of eqs. 5-7, the same LU with partial pivoting, the
//! same crossing search), so the two agree to round-off and the benches compare equal work.

mod crossing;
mod cubic;
mod impact_pair;

use serde_json::Value;

pub use cubic::CubicOscillator;
pub use impact_pair::{ImpactPair, PairState};

/// The Newmark parameters (seed eq. 3): `gamma = 1/2`, `beta = 1/4` is the average
/// acceleration scheme, `beta = 1/6` the linear acceleration one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scheme {
    /// Velocity weight.
    pub gamma: f64,
    /// Displacement weight.
    pub beta: f64,
}

impl Scheme {
    /// The scheme a model file's `solver.scheme` names.
    fn of(model: &Value) -> Self {
        let beta = match model["solver"]["scheme"].as_str() {
            Some("linear_acceleration") => 1.0 / 6.0,
            _ => 0.25,
        };
        Self { gamma: 0.5, beta }
    }
}

/// A number at a JSON pointer of a model file (the fixtures' own fields, read here without the
/// general model code).
fn number(model: &Value, pointer: &str) -> f64 {
    model
        .pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("the fixture has no number at {pointer}"))
}
