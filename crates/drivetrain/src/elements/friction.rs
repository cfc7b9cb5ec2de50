//! Coulomb friction with stick and slip, and viscous drag, between two nodes.

use nonlin::{Phase, Slider};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{Assembly, Coordinate, Element, Local, Record, SPRING};
use crate::Issue;
use crate::columns::Quantity;
use crate::model::parameters::Gather;
use crate::validate::{Checker, Dofs, Site, fmt_num};

/// Coulomb friction with viscous drag on the relative motion `x = u_from - u_to` of two nodes
/// (`to` may be `ground`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Unique name.
    pub name: String,
    /// DOF name or `ground`.
    pub from: String,
    /// DOF name or `ground`.
    pub to: String,
    /// The sliding friction level (N m or N), > 0.
    pub torque: f64,
    /// Viscous drag (N m s/rad or N s/m), >= 0 (default: 0).
    #[serde(default)]
    pub viscous: f64,
    /// The static level at which a stuck contact breaks away (N m or N), >= `torque`
    /// (default: `torque`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakaway: Option<f64>,
    /// The bond stiffness while it sticks (N m/rad or N/m), > 0 (default: `breakaway` over
    /// [`crate::DEFAULT_PRESLIP`], softened to `J_eff / (2 dt)^2` where the step could not follow
    /// that bond).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stick_stiffness: Option<f64>,
}

/// A friction element's columns: the torque it transmits and its phase, `+1` sliding forward
/// (`from` ahead), `0` stuck, `-1` sliding backward.
pub const FRICTION: [Quantity; 2] = [SPRING[0], Quantity::integer("slip", "-1 / 0 / +1")];

impl Record for Friction {
    type Element = FrictionElement;
    const SECTION: &'static str = "frictions";

    fn name(&self) -> &str {
        &self.name
    }

    /// Its nodes, levels, drag and bond.
    fn check(&self, i: usize, c: &mut Checker, dofs: &Dofs<'_>) {
        let p = Site(Self::SECTION, i, "");
        c.ends(&p, (&self.from, &self.to), dofs);
        c.positive(|| format!("{p}.torque"), self.torque);
        c.non_negative(|| format!("{p}.viscous"), self.viscous);
        if let Some(b) = self.breakaway
            && !(b.is_finite() && b >= self.torque)
        {
            c.push(
                format!("{p}.breakaway"),
                format!("a finite level >= torque = {}", fmt_num(self.torque)),
                fmt_num(b),
            );
        }
        if let Some(k) = self.stick_stiffness {
            c.positive(|| format!("{p}.stick_stiffness"), k);
        }
    }

    fn element(&self, _: usize, at: &Assembly<'_>) -> Result<FrictionElement, Issue> {
        let breakaway = self.breakaway.unwrap_or(self.torque);
        let (stiffness, damping) = at.bond(self.stick_stiffness, breakaway, (&self.from, &self.to));
        let slider = Slider {
            level: self.torque,
            breakaway,
            stiffness,
            damping,
        };
        Ok(FrictionElement::new(
            at.end(&self.from),
            at.end(&self.to),
            slider,
            self.viscous,
        ))
    }

    fn parameters(&self, p: &mut Gather<'_>) {
        p.tunable(
            "torque",
            self.torque,
            "N.m",
            "sliding (Coulomb) friction torque",
        );
        p.tunable("viscous", self.viscous, "N.m.s/rad", "viscous drag");
        p.some_tunable(
            "breakaway",
            self.breakaway,
            "N.m",
            "static (breakaway) friction torque",
        );
        p.some(
            "stick_stiffness",
            self.stick_stiffness,
            "N.m/rad",
            "bond stiffness while it sticks",
        );
    }
}

/// Friction on the relative motion `x = u_from - u_to` (either node may be ground): a Coulomb
/// slider ([`nonlin::Slider`]: sliding at `torque`, breaking away at `breakaway`, holding
/// through a stiff bond while stuck) in parallel with viscous drag `c x'`. Its regime is the
/// slider's phase (two located events: the breakaway either way while stuck, the velocity's
/// reversal while sliding); its history variable is the bond's anchor.
#[derive(Clone, Debug)]
pub struct FrictionElement {
    pub(crate) at: Coordinate,
    pub(crate) slider: Slider,
    /// Viscous drag (N m s/rad or N s/m).
    pub(crate) viscous: f64,
}

impl FrictionElement {
    /// Friction between `from` and `to` (`None`: ground).
    #[must_use]
    pub fn new(from: Option<usize>, to: Option<usize>, slider: Slider, viscous: f64) -> Self {
        Self {
            at: Coordinate::between(from, to),
            slider,
            viscous,
        }
    }
}

impl Element for FrictionElement {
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

    fn static_events(&self, at: &Local<'_>, x: f64, g: &mut [f64]) {
        self.slider.events(Phase::Stick, x, 0.0, at.history[0], g);
    }

    fn hold(&self, regime: &mut [bool]) {
        regime.fill(false);
    }

    fn stuck(&self, at: &Local<'_>) -> Option<bool> {
        Some(Phase::of(at.regime) == Phase::Stick)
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
