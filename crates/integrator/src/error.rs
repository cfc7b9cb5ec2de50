//! Why a time integration could not start or could not go on.

/// An integration failure. Every variant that arises while stepping says when (`t`, the time the
/// step was heading for, in the system's time unit, s for drivetrains), which step (`step`,
/// counted from 1) and, where it applies, which Newton iteration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Newmark parameters outside the implicit family this stepper supports.
    #[error(
        "Newmark parameters gamma = {gamma}, beta = {beta}: expected finite gamma >= 1/2 and beta > 0"
    )]
    Scheme {
        /// The gamma given.
        gamma: f64,
        /// The beta given.
        beta: f64,
    },
    /// Newton options that cannot converge.
    #[error(
        "Newton options tol = {tol}, max_iter = {max_iter}: expected 0 < tol < 1 and max_iter >= 1"
    )]
    Newton {
        /// The tolerance given.
        tol: f64,
        /// The iteration limit given.
        max_iter: usize,
    },
    /// Event options that cannot bracket a crossing.
    #[error("event location tol = {tol}: expected 0 < tol < 1 (a fraction of the step)")]
    Events {
        /// The tolerance given.
        tol: f64,
    },
    /// Adaptive stepping options that cannot work with the scheme.
    #[error(
        "adaptive stepping tol = {tol}, dt_min = {dt_min}, dt_max = {dt_max} with beta = {beta}: expected 0 < tol < 1, 0 < dt_min <= dt_max, and beta other than 1/6 (its error estimate vanishes)"
    )]
    Adaptive {
        /// The tolerance given.
        tol: f64,
        /// The smallest step given.
        dt_min: f64,
        /// The largest step given.
        dt_max: f64,
        /// The scheme's beta.
        beta: f64,
    },
    /// A time step that is not a positive finite number.
    #[error("time step dt = {dt}: expected a finite dt > 0")]
    TimeStep {
        /// The step given.
        dt: f64,
    },
    /// A saved state that does not fit the system it is restored into.
    #[error("the saved state does not fit this system: {why}")]
    Snapshot {
        /// What does not fit.
        why: String,
    },
    /// The initial state is not finite, or the initial acceleration could not be computed.
    #[error("initial state at t = {t} is not finite (DOF {dof})")]
    InitialState {
        /// The start time.
        t: f64,
        /// The first offending DOF index.
        dof: usize,
    },
    /// The mass matrix is singular: `M a0 = F(0) - P(v0, u0)` has no unique solution.
    #[error("mass matrix is singular (pivot {pivot} of the LU factorization is {value:e})")]
    SingularMass {
        /// Index of the zero pivot.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// The effective matrix `S` of eq. 6 is singular at some iterate.
    #[error(
        "effective matrix S (eq. 6) is singular at t = {t}, step {step}, iteration {iter} (pivot {pivot} is {value:e})"
    )]
    SingularTangent {
        /// Target time of the step.
        t: f64,
        /// Step index, from 1.
        step: u64,
        /// Newton iteration, from 1.
        iter: usize,
        /// Index of the zero pivot.
        pivot: usize,
        /// Its value.
        value: f64,
    },
    /// Newton-Raphson did not meet both convergence tests within `max_iter` iterations.
    #[error(
        "Newton-Raphson did not converge at t = {t}, step {step}, after {iter} iterations: \
         residual {residual:e} (relative {rel_residual:e}), increment relative {rel_increment:e}, \
         tolerance {tol:e}; try a smaller dt or a larger max_iter"
    )]
    NotConverged {
        /// Target time of the step.
        t: f64,
        /// Step index, from 1.
        step: u64,
        /// Iterations spent.
        iter: usize,
        /// Infinity norm of the last residual `psi` (eq. 4), in force units.
        residual: f64,
        /// That norm relative to the force scale.
        rel_residual: f64,
        /// Infinity norm of the last increment relative to the displacement scale.
        rel_increment: f64,
        /// The tolerance both relative norms had to meet.
        tol: f64,
    },
    /// The state or the residual became NaN or infinite.
    #[error(
        "state is not finite at t = {t}, step {step}, iteration {iter} (DOF {dof}); the step is likely too large for the stiffness, or the model unstable"
    )]
    NonFinite {
        /// Target time of the step.
        t: f64,
        /// Step index, from 1.
        step: u64,
        /// Newton iteration, from 1.
        iter: usize,
        /// The first offending DOF index.
        dof: usize,
    },
}

impl Error {
    /// A singular effective matrix at Newton iteration `iter` of step `step` to `t`.
    pub(crate) fn singular_tangent(
        t: f64,
        step: u64,
        iter: usize,
        z: crate::lu::ZeroPivot,
    ) -> Self {
        Self::SingularTangent {
            t,
            step,
            iter,
            pivot: z.index,
            value: z.value,
        }
    }

    /// Whether this is a failure of one step that a shorter step may cure (non-convergence, a
    /// non-finite state, a singular tangent), rather than of the set-up.
    #[must_use]
    pub fn is_step_failure(&self) -> bool {
        matches!(
            self,
            Self::NotConverged { .. } | Self::NonFinite { .. } | Self::SingularTangent { .. }
        )
    }
}
