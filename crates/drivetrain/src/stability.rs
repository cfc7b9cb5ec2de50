//! The stiffest state's frequency against the scheme's stability limit: the warning before a
//! run and the likely cause named when one grows without bound.

use integrator::Newmark;

/// The highest natural frequency of a drivetrain and the scheme's limit on `omega dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stability {
    /// Highest natural frequency with every element on its stiffest branch (rad/s), or a bound
    /// on it ([`crate::Drivetrain::max_frequency`]).
    pub omega_max: f64,
    /// Whether `omega_max` is the eigenvalue (else Gershgorin's bound).
    pub exact: bool,
    /// The scheme's limit on `omega dt`, if it has one ([`Newmark::stability_limit`]).
    pub limit: Option<f64>,
}

impl Stability {
    /// The figures for `omega_max` (exact or a bound) under `scheme`.
    #[must_use]
    pub fn new((omega_max, exact): (f64, bool), scheme: Newmark) -> Self {
        Self {
            omega_max,
            exact,
            limit: scheme.stability_limit(),
        }
    }

    /// Why the scheme is unstable at step `dt` (s), if it is.
    #[must_use]
    pub fn unstable_at(&self, dt: f64) -> Option<String> {
        let limit = self.limit?;
        let w = self.omega_max;
        (w * dt > limit).then(|| {
            format!(
                "the scheme is unstable at omega_max dt = {:.4} > {limit:.4} (omega_max = {w:.4e} \
                 rad/s with every mesh in contact{}); use average acceleration, or dt below \
                 {:.3e} s",
                w * dt,
                if self.exact { "" } else { ", an upper bound" },
                limit / w
            )
        })
    }
}

/// The likely cause of a run that grew without bound at step `dt`.
#[must_use]
pub fn instability_cause(stability: Option<&Stability>, dt: f64) -> String {
    stability
        .and_then(|s| s.unstable_at(dt))
        .unwrap_or_else(|| {
            "a numerical instability of the step; try a smaller dt or average acceleration"
                .to_owned()
        })
}
