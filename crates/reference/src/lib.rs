//! Reference solutions of `M u'' + P(u', u) = F(t)` by a method independent of Newmark: the
//! explicit adaptive Runge-Kutta method of Dormand and Prince of order 8 (DOP853) on the
//! first-order form, at tight tolerances, landing exactly on every kink of the force law.
//!
//! The equations of a drivetrain model are written out here too ([`Equations`]), from the model
//! file's numbers and the format's documentation, sharing the parsed file and nothing of the
//! drivetrain crate's assembly: the reference checks the model's equations, not only the
//! integrator.
//!
//! A kink is where an event function of the [`integrator::Residual`] changes sign (a backlash
//! flank: contact begins or ends) or a load breakpoint (a jump of a `steps` signal). The solver
//! never integrates across one: it lands on it, the crossing located by bisection on the step
//! map itself, and restarts on the new branch, so the method keeps its order everywhere. This
//! crate is for validating the Newmark integrator, not for production runs: it is explicit, so a
//! stiff mesh costs it many small steps.
//!
//! # References
//! E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
//! Springer 1993, sec. II.5 (the method, its coefficients and error estimate) and II.4
//! (step-size control).

pub mod closed_form;
mod dop853;
mod driveline;
mod equations;
mod solver;

pub use equations::{Equations, Flank};
pub use solver::{Crossing, Options, ReferenceError, Solution, solve};
