//! Shafts and other spring-dampers: `F = k x + cubic x^3 + c x'` on `x = u_from - u_to`.

use nonlin::CubicSpring;

use super::{Coordinate, Element, Local};
use crate::columns::{Quantity, SPRING};

/// A spring with a parallel damper between two nodes (either may be ground), acting on the
/// twist `x = u_from - u_to`: force `k x + alpha x^3 + c x'` (the seed's cubic spring).
#[derive(Clone, Debug)]
pub struct SpringElement {
    pub(crate) name: String,
    pub(crate) at: Coordinate,
    pub(crate) law: CubicSpring,
    /// Viscous damping (N m s/rad or N s/m).
    pub(crate) damping: f64,
}

impl SpringElement {
    /// A spring-damper between `from` and `to` (`None`: ground).
    #[must_use]
    pub fn new(
        name: String,
        from: Option<usize>,
        to: Option<usize>,
        law: CubicSpring,
        damping: f64,
    ) -> Self {
        Self {
            name,
            at: Coordinate::between(from, to),
            law,
            damping,
        }
    }

    /// The law's linear stiffness (N m/rad or N/m).
    #[must_use]
    pub fn stiffness(&self) -> f64 {
        self.law.k
    }
}

impl Element for SpringElement {
    fn name(&self) -> &str {
        &self.name
    }

    fn coordinate(&self) -> &Coordinate {
        &self.at
    }

    #[inline]
    fn force(&self, _at: &Local<'_>, x: f64, xd: f64) -> f64 {
        self.law.force(x) + self.damping * xd
    }

    #[inline]
    fn tangent(&self, _at: &Local<'_>, x: f64, _xd: f64, cu: f64, cv: f64) -> f64 {
        cu * self.law.slope(x) + cv * self.damping
    }

    #[inline]
    fn damping_force(&self, _at: &Local<'_>, _x: f64, xd: f64) -> f64 {
        self.damping * xd
    }

    fn undamped(&self) -> bool {
        self.damping == 0.0
    }

    /// `k x^2 / 2 + alpha x^4 / 4`.
    #[inline]
    fn potential(&self, _at: &Local<'_>, x: f64) -> f64 {
        self.law.potential(x)
    }

    /// Linear springs are; a cubic one is not.
    fn linear_in_regime(&self) -> bool {
        self.law.alpha == 0.0
    }

    fn quantities(&self) -> &'static [Quantity] {
        &SPRING
    }

    /// The torque (or force) the spring-damper transmits, `k x + alpha x^3 + c x'`: what a
    /// torque transducer on the shaft measures.
    fn values(&self, at: &Local<'_>, x: f64, xd: f64, out: &mut dyn FnMut(f64)) {
        out(self.force(at, x, xd));
    }
}
