//! Shafts and other spring-dampers: `F = k x + cubic x^3 + c x'` on `x = u_from - u_to`.

use nonlin::CubicSpring;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{Assembly, Coordinate, Element, Local, Record};
use crate::Issue;
use crate::columns::Quantity;
use crate::model::parameters::Gather;
use crate::validate::{Checker, Dofs, Site};

/// A spring with a parallel damper between two DOFs, or a DOF and ground, acting on
/// `x = u_from - u_to`: force `stiffness x + cubic x^3 + damping x'`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Spring {
    /// Unique name.
    pub name: String,
    /// DOF name or `ground`.
    pub from: String,
    /// DOF name or `ground`.
    pub to: String,
    /// Linear stiffness (N m/rad or N/m), >= 0.
    pub stiffness: f64,
    /// Viscous damping (N m s/rad or N s/m), >= 0 (default: 0).
    #[serde(default)]
    pub damping: f64,
    /// Cubic coefficient (N m/rad^3 or N/m^3), any sign (default: 0).
    #[serde(default)]
    pub cubic: f64,
}

/// A spring-damper's column: the torque (or force) it transmits, positive when it twists
/// `from` ahead of `to`.
pub const SPRING: [Quantity; 1] = [Quantity::moving("torque", "N m", "N")];

impl Record for Spring {
    type Element = SpringElement;
    const SECTION: &'static str = "springs";

    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, i: usize, c: &mut Checker, dofs: &Dofs<'_>) {
        let p = Site(Self::SECTION, i, "");
        c.ends(&p, (&self.from, &self.to), dofs);
        c.non_negative(|| format!("{p}.stiffness"), self.stiffness);
        c.non_negative(|| format!("{p}.damping"), self.damping);
        c.finite(|| format!("{p}.cubic"), self.cubic);
    }

    fn element(&self, _: usize, at: &Assembly<'_>) -> Result<SpringElement, Issue> {
        Ok(SpringElement::new(
            at.end(&self.from),
            at.end(&self.to),
            CubicSpring {
                k: self.stiffness,
                alpha: self.cubic,
            },
            self.damping,
        ))
    }

    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("stiffness", self.stiffness, "N.m/rad", "stiffness");
        p.add("damping", self.damping, "N.m.s/rad", "viscous damping");
        p.add("cubic", self.cubic, "N.m/rad3", "cubic stiffness");
    }
}

/// A spring with a parallel damper between two nodes (either may be ground), acting on the
/// twist `x = u_from - u_to`: force `k x + alpha x^3 + c x'` (the seed's cubic spring).
#[derive(Clone, Debug)]
pub struct SpringElement {
    pub(crate) at: Coordinate,
    pub(crate) law: CubicSpring,
    /// Viscous damping (N m s/rad or N s/m).
    pub(crate) damping: f64,
}

impl SpringElement {
    /// A spring-damper between `from` and `to` (`None`: ground).
    #[must_use]
    pub fn new(from: Option<usize>, to: Option<usize>, law: CubicSpring, damping: f64) -> Self {
        Self {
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
