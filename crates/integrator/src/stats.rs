//! Work counters of an integration.

/// What an integration has cost so far. Counters only grow; tests may assert them exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Accepted steps, counting those that land on breakpoints and events.
    pub steps: u64,
    /// Newton iterations over all step attempts, failed ones and event searches included (one
    /// linear solve each).
    pub iterations: u64,
    /// The largest number of Newton iterations one converged step attempt took.
    pub max_iterations: usize,
    /// Evaluations of the internal force `P`.
    pub residual_evals: u64,
    /// Evaluations of the tangents `K_t`, `C_t`.
    pub tangent_evals: u64,
    /// LU factorizations of the effective matrix (and of `M` at start-up).
    pub factorizations: u64,
    /// Steps that failed and were retried as two half steps.
    pub retries: u64,
    /// Located events (regime switches).
    pub events: u64,
    /// Steps whose cubic interpolant of an event function crossed zero between two ends on the
    /// same side, each probed with a shorter step ([`crate::Residual::event_rates`]).
    pub probes: u64,
    /// Adaptive steps rejected by the error estimate.
    pub rejected: u64,
    /// Of those, the ones tried first after a located event, before a step was accepted again:
    /// the cost of a step size that suited the regime before the switch.
    pub rejected_after_event: u64,
    /// Newton iterations that reused a cached factorization of a piecewise-linear system.
    pub cache_hits: u64,
}
