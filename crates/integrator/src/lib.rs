//! Implicit time integration of second-order systems `M u'' + P(u', u) = F(t)` by the nonlinear
//! Newmark method with Newton-Raphson iterations (seed eqs. 3-7).
//!
//! A system describes itself through the [`Residual`] trait: its mass matrix, its internal force
//! and tangents, and its external force, each written into buffers the caller owns. The
//! [`Stepper`] owns every buffer it needs, allocated once, and advances the state one step at a
//! time, reporting accepted steps to an [`Observer`]. This crate knows nothing of gears, meshes or
//! model files: it is for integrating any system that implements [`Residual`], not for building
//! one.
//!
//! ```
//! use integrator::{LinearSystem, Newmark, Newton, Stepper};
//! use faer::mat;
//!
//! // Undamped unit oscillator released from u = 1: u(t) = cos t.
//! let system = LinearSystem::new(mat![[1.0]], mat![[0.0]], mat![[1.0]], |_t: f64, f: &mut [f64]| f[0] = 0.0);
//! let mut stepper = Stepper::new(system, Newmark::AVERAGE_ACCELERATION, Newton::default(), 0.0, &[1.0], &[0.0])?;
//! for _ in 0..1000 {
//!     stepper.step(1e-3)?;
//! }
//! assert!((stepper.state().u[0] - 1.0f64.cos()).abs() < 1e-6);
//! # Ok::<(), integrator::Error>(())
//! ```

mod error;
mod ldl;
mod linear;
mod lu;
mod modal;
mod monodromy;
mod newmark;
mod observer;
mod residual;
mod spectrum;
mod statics;
mod stats;
mod stepper;
mod tangent_cache;

pub use error::Error;
pub use modal::{Decay, Mode, Modes, RIGID_FRACTION, modes};
pub use monodromy::{LoadRate, Monodromy};
pub use newmark::{Newmark, Newton};
pub use observer::{Event, History, Observer, Run, RunEnd, Substep};
pub use residual::{At, LinearSystem, Residual, Side, classify, dense, dense_tangent, same_regime};
pub use spectrum::max_frequency;
pub use statics::{Equilibrium, StaticError, equilibrium};
pub use stats::Stats;
pub use stepper::{
    Adapting, Adaptive, Events, OwnedState, State, Stepper, StepperSnapshot, TimeGrid,
};

/// Numbers uniform in `[-1, 1)` from Marsaglia's xorshift64 (Xorshift RNGs, J. Stat. Softw.
/// 8, 2003) started at `seed`: the random cases of the tests, repeatable from run to run.
#[cfg(test)]
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
