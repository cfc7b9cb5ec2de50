//! Nonlinear force elements of torsional drivetrains, as pure functions with their derivatives.
//!
//! This crate holds the element laws of the impact-pair model (Comparin 1988), the cubic
//! (Duffing) spring and the backlash force of eq. 9 with its contact-state classifier, and
//! those of the driveline around it: the staged spring of a clutch damper, a Coulomb slider
//! with stick and slip, and the coefficient of restitution of a contact that never pulls. Each law
//! comes with its slope, for the Newton tangent, and its potential, for energy accounting. It
//! knows nothing of time integration or of how elements are wired into a drivetrain: it is for
//! evaluating one element at one deflection, not for assembling systems.

mod backlash;
mod cubic;
mod restitution;
mod slider;
mod stages;

pub use backlash::{Backlash, BacklashError, Contact};
pub use cubic::CubicSpring;
pub use restitution::{damping_ratio, restitution};
pub use slider::{Phase, Slider};
pub use stages::{Stages, StagesError};
