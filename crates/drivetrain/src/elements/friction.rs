//! Coulomb friction with stick and slip, and viscous drag, between two nodes.

use nonlin::{Phase, Slider};

use super::{Coordinate, Element, Local};
use crate::columns::{FRICTION, Quantity};

/// Friction on the relative motion `x = u_from - u_to` (either node may be ground): a Coulomb
/// slider ([`nonlin::Slider`]: sliding at `torque`, breaking away at `breakaway`, holding
/// through a stiff bond while stuck) in parallel with viscous drag `c x'`. Its regime is the
/// slider's phase (two located events: the breakaway either way while stuck, the velocity's
/// reversal while sliding); its history variable is the bond's anchor.
#[derive(Clone, Debug)]
pub struct FrictionElement {
    pub(crate) name: String,
    pub(crate) at: Coordinate,
    pub(crate) slider: Slider,
    /// Viscous drag (N m s/rad or N s/m).
    pub(crate) viscous: f64,
}

impl FrictionElement {
    /// Friction between `from` and `to` (`None`: ground).
    #[must_use]
    pub fn new(
        name: String,
        from: Option<usize>,
        to: Option<usize>,
        slider: Slider,
        viscous: f64,
    ) -> Self {
        Self {
            name,
            at: Coordinate::between(from, to),
            slider,
            viscous,
        }
    }
}

impl Element for FrictionElement {
    fn name(&self) -> &str {
        &self.name
    }

    fn coordinate(&self) -> &Coordinate {
        &self.at
    }

    fn force(&self, at: &Local<'_>, x: f64, xd: f64) -> f64 {
        self.slider
            .force(Phase::of(at.regime), x, xd, at.history[0])
            + self.viscous * xd
    }

    fn tangent(&self, at: &Local<'_>, _x: f64, _xd: f64, cu: f64, cv: f64) -> f64 {
        let (k, c) = self.slider.slope(Phase::of(at.regime));
        cu * k + cv * (c + self.viscous)
    }

    /// The sliding force (or the stuck bond's damper) and the drag.
    fn damping_force(&self, at: &Local<'_>, _x: f64, xd: f64) -> f64 {
        self.slider.friction(Phase::of(at.regime), xd) + self.viscous * xd
    }

    /// The bond's energy.
    fn potential(&self, at: &Local<'_>, x: f64) -> f64 {
        self.slider
            .potential(Phase::of(at.regime), x, at.history[0])
    }

    /// Stuck, a linear bond about a fixed anchor; sliding, a constant force.
    fn linear_in_regime(&self) -> bool {
        true
    }

    fn event_count(&self) -> usize {
        2
    }

    fn events(&self, at: &Local<'_>, x: f64, xd: f64, g: &mut [f64]) {
        self.slider
            .events(Phase::of(at.regime), x, xd, at.history[0], g);
    }

    fn event_rates(&self, at: &Local<'_>, _x: f64, xd: f64, xdd: f64, g_rate: &mut [f64]) {
        self.slider
            .event_rates(Phase::of(at.regime), xd, xdd, g_rate);
    }

    /// Stuck (every flag off): the bond.
    fn stiffest(&self, _regime: &mut [bool]) {}

    fn history_len(&self) -> usize {
        1
    }

    /// The bond unstretched at rest, or set to slide with an initial relative velocity.
    fn initial_history(&self, x: f64, xd: f64, h: &mut [f64]) {
        h[0] = self.slider.initial_anchor(x, xd);
    }

    fn commit_history(&self, at: &Local<'_>, x: f64, _xd: f64, h: &mut [f64]) {
        h[0] = self.slider.anchor(Phase::of(at.regime), x, h[0]);
    }

    /// The bond holds the force it had (its default stiffness follows the step).
    fn carry_history(&self, from: &Self, x: f64, h: &mut [f64]) {
        h[0] = self.slider.reanchored(&from.slider, x, h[0]);
    }

    fn quantities(&self) -> &'static [Quantity] {
        &FRICTION
    }

    fn values(&self, at: &Local<'_>, x: f64, xd: f64, out: &mut dyn FnMut(f64)) {
        out(self.force(at, x, xd));
        out(Phase::of(at.regime).sign());
    }
}
