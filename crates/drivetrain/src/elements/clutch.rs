//! Clutch dampers: a staged spring, a hysteresis slider in parallel and a viscous damper.

use nonlin::{Phase, Slider, Stages};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{Assembly, Coordinate, Element, FRICTION, Local, Record, SPRING};
use crate::Issue;
use crate::columns::Quantity;
use crate::model::parameters::Gather;
use crate::validate::{Checker, Dofs, Site, fmt_num};

/// A clutch damper between two nodes (`to` may be `ground`), acting on its wind-up angle
/// `x = u_from - u_to`: a staged spring, a Coulomb slider in parallel (its hysteresis) and a
/// viscous damper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Clutch {
    /// Unique name.
    pub name: String,
    /// DOF name or `ground`.
    pub from: String,
    /// DOF name or `ground`.
    pub to: String,
    /// The torque-angle curve for `x >= 0` (drive), from the origin outwards; the last stage
    /// has no `until` and extends beyond.
    pub stages: Vec<Stage>,
    /// The same for `x <= 0` (coast), with positive `until` magnitudes (default: the mirror of
    /// `stages`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coast_stages: Option<Vec<Stage>>,
    /// The friction torque of the hysteresis slider (N m), >= 0 (default: 0), on every stage
    /// that does not give its own.
    #[serde(default)]
    pub hysteresis: f64,
    /// Viscous damping (N m s/rad), >= 0 (default: 0).
    #[serde(default)]
    pub damping: f64,
    /// The slider's bond stiffness while it sticks (N m/rad), > 0 (default: as a friction
    /// element's, at the largest hysteresis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stick_stiffness: Option<f64>,
}

/// One stage of a clutch damper's curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    /// The slope of the torque-angle curve on this stage (N m/rad), >= 0.
    pub stiffness: f64,
    /// The angle magnitude where the stage ends (rad), > 0 and above the stage before; absent
    /// on the last stage only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<f64>,
    /// The hysteresis torque on this stage (N m), >= 0 (default: the clutch's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<f64>,
}

/// A clutch damper's columns: its wind-up angle, the torque it transmits, its stage (`+k` on
/// drive stage `k`, counted from 1, `-k` on coast stage `k`) and its hysteresis slider's phase.
pub const CLUTCH: [Quantity; 4] = [
    Quantity::real("angle", "rad"),
    SPRING[0],
    Quantity::integer("stage", "stage number"),
    FRICTION[1],
];

impl Record for Clutch {
    type Element = ClutchElement;
    const SECTION: &'static str = "clutches";

    fn name(&self) -> &str {
        &self.name
    }

    /// Its nodes, stages, hysteresis, damping and bond.
    fn check(&self, i: usize, c: &mut Checker, dofs: &Dofs<'_>) {
        let p = Site(Self::SECTION, i, "");
        c.ends(&p, (&self.from, &self.to), dofs);
        check_stages(c, &format!("{p}.stages"), &self.stages);
        if let Some(coast) = &self.coast_stages {
            check_stages(c, &format!("{p}.coast_stages"), coast);
        }
        c.non_negative(|| format!("{p}.hysteresis"), self.hysteresis);
        c.non_negative(|| format!("{p}.damping"), self.damping);
        if let Some(k) = self.stick_stiffness {
            c.positive(|| format!("{p}.stick_stiffness"), k);
        }
    }

    fn element(&self, _: usize, at: &Assembly<'_>) -> Result<ClutchElement, Issue> {
        let side = |stages: &[Stage]| -> Side {
            stages
                .iter()
                .map(|s| {
                    (
                        s.stiffness,
                        s.until,
                        s.hysteresis.unwrap_or(self.hysteresis),
                    )
                })
                .collect()
        };
        let drive = side(&self.stages);
        let coast = self
            .coast_stages
            .as_deref()
            .map_or_else(|| drive.clone(), side);
        let most = drive.iter().chain(&coast).fold(0.0f64, |m, s| m.max(s.2));
        let bond = at.bond(self.stick_stiffness, most, (&self.from, &self.to));
        Ok(ClutchElement::new(
            (at.end(&self.from), at.end(&self.to)),
            [drive, coast],
            bond,
            self.damping,
        ))
    }

    fn parameters(&self, p: &mut Gather<'_>) {
        for (k, s) in self.stages.iter().enumerate() {
            s.parameters(&mut p.inner(&format!("stages[{k}]")));
        }
        for (k, s) in self.coast_stages.iter().flatten().enumerate() {
            s.parameters(&mut p.inner(&format!("coast_stages[{k}]")));
        }
        p.tunable(
            "hysteresis",
            self.hysteresis,
            "N.m",
            "hysteresis torque of every stage",
        );
        p.add("damping", self.damping, "N.m.s/rad", "viscous damping");
        p.some(
            "stick_stiffness",
            self.stick_stiffness,
            "N.m/rad",
            "hysteresis slider's bond while it sticks",
        );
    }
}

impl Stage {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("stiffness", self.stiffness, "N.m/rad", "stage stiffness");
        p.some("until", self.until, "rad", "wind-up where the stage ends");
        p.some_tunable(
            "hysteresis",
            self.hysteresis,
            "N.m",
            "the stage's hysteresis torque",
        );
    }
}

/// One side of a clutch's curve: at least one stage, increasing ends, the last open.
fn check_stages(c: &mut Checker, path: &str, stages: &[Stage]) {
    if stages.is_empty() {
        c.push(path, "at least one stage", "[]");
    }
    let mut before = 0.0;
    for (k, s) in stages.iter().enumerate() {
        c.non_negative(|| format!("{path}[{k}].stiffness"), s.stiffness);
        if let Some(h) = s.hysteresis {
            c.non_negative(|| format!("{path}[{k}].hysteresis"), h);
        }
        let last = k + 1 == stages.len();
        match (s.until, last) {
            (Some(x), true) => c.push(
                format!("{path}[{k}].until"),
                "no until on the last stage (it extends beyond)",
                fmt_num(x),
            ),
            (None, false) => c.push(
                format!("{path}[{k}].until"),
                "the angle where the stage ends (rad), required on every stage but the last",
                "nothing",
            ),
            (Some(x), false) => {
                if !(x.is_finite() && x > before) {
                    c.push(
                        format!("{path}[{k}].until"),
                        format!("a finite angle > {} (rad)", fmt_num(before)),
                        fmt_num(x),
                    );
                } else {
                    before = x;
                }
            }
            (None, true) => {}
        }
    }
}

/// A clutch damper on its wind-up angle `x = u_from - u_to` (either node may be ground):
/// torque `T = K(x) + H + c x'` with `K` the piecewise-linear curve of its stages
/// ([`nonlin::Stages`]), `H` a Coulomb slider whose level is the hysteresis of the stage it is
/// on ([`nonlin::Slider`], breaking away at that level) and `c` viscous damping (Gaillard &
/// Singh, J. Sound Vib. 231, 2000, for the staged, hysteretic clutch damper).
///
/// Its events are one per breakpoint of the curve (on beyond it, outwards from the origin) and,
/// with hysteresis, the slider's two; its history variable is the slider's anchor.
#[derive(Clone, Debug)]
pub struct ClutchElement {
    pub(crate) at: Coordinate,
    curve: Stages,
    /// The slider on each region of the curve; `None` without hysteresis anywhere.
    sliders: Option<Vec<Slider>>,
    damping: f64,
    /// The drive and coast stages' ends (rad, positive), for the stage numbers.
    ends: [Vec<f64>; 2],
    /// The curve's breakpoints below 0 (the coast side's), which come first.
    coast_knees: usize,
}

/// One side of a clutch's curve, from the origin outwards: each stage's stiffness (N m/rad),
/// the angle magnitude where it ends (rad; none on the last) and its hysteresis (N m).
pub type Side = Vec<(f64, Option<f64>, f64)>;

impl ClutchElement {
    /// A clutch damper between `from` and `to` (`None`: ground) with its drive and coast
    /// stages (validated: each side's ends increasing, the last stage open), the hysteresis
    /// slider's bond stiffness (N m/rad) and damping (N m s/rad), and viscous damping
    /// (N m s/rad).
    ///
    /// # Panics
    /// If a side has no stage.
    #[must_use]
    pub fn new(
        (from, to): (Option<usize>, Option<usize>),
        [drive, coast]: [Side; 2],
        (stick_stiffness, stick_damping): (f64, f64),
        damping: f64,
    ) -> Self {
        let ends = |side: &Side| side.iter().filter_map(|s| s.1).collect::<Vec<_>>();
        let (d0, c0) = (drive[0], coast[0]);
        // The origin is a breakpoint where the two sides' first stages differ.
        let origin = d0.0 != c0.0 || d0.2 != c0.2;
        let mut points: Vec<f64> = ends(&coast).iter().rev().map(|p| -p).collect();
        let mut slopes: Vec<f64> = coast.iter().rev().map(|s| s.0).collect();
        let mut levels: Vec<f64> = coast.iter().rev().map(|s| s.2).collect();
        if origin {
            points.push(0.0);
        } else {
            slopes.pop();
            levels.pop();
        }
        points.extend(ends(&drive));
        slopes.extend(drive.iter().map(|s| s.0));
        levels.extend(drive.iter().map(|s| s.2));
        let curve = Stages::new(points, slopes).expect("validated clutch stages");
        let sliders = levels.iter().any(|h| *h > 0.0).then(|| {
            levels
                .iter()
                .map(|&h| Slider {
                    level: h,
                    breakaway: h,
                    stiffness: stick_stiffness,
                    damping: stick_damping,
                })
                .collect()
        });
        Self {
            at: Coordinate::between(from, to),
            coast_knees: curve.points().partition_point(|p| *p < 0.0),
            curve,
            sliders,
            damping,
            ends: [ends(&drive), ends(&coast)],
        }
    }

    /// The breakpoints of the curve (rad).
    fn knees(&self) -> usize {
        self.curve.points().len()
    }

    /// The region of the curve on the regime: the breakpoints below `x`. A breakpoint's flag
    /// is on beyond it, outwards from the origin: below a coast one, above a drive one (so that
    /// a mirrored curve's flags are the mirror of each other's).
    #[inline]
    fn region(&self, regime: &[bool]) -> usize {
        let (coast, drive) = regime[..self.knees()].split_at(self.coast_knees);
        let on = |flags: &[bool]| flags.iter().filter(|f| **f).count();
        coast.len() - on(coast) + on(drive)
    }

    /// The slider of the region and its phase on the regime.
    #[inline]
    fn slider(&self, regime: &[bool]) -> Option<(&Slider, Phase)> {
        let sliders = self.sliders.as_ref()?;
        Some((
            &sliders[self.region(regime)],
            Phase::of(&regime[self.knees()..]),
        ))
    }

    /// The stage number at `x`: `+k` on drive stage `k` (from 1), `-k` on coast stage `k`.
    fn stage(&self, x: f64) -> f64 {
        let count = |ends: &[f64], a: f64| 1 + ends.iter().filter(|p| **p < a).count();
        if x >= 0.0 {
            count(&self.ends[0], x) as f64
        } else {
            -(count(&self.ends[1], -x) as f64)
        }
    }
}

impl Element for ClutchElement {
    fn coordinate(&self) -> &Coordinate {
        &self.at
    }

    fn force(&self, at: &Local<'_>, x: f64, xd: f64) -> f64 {
        let spring = self.curve.force_in(self.region(at.regime), x);
        let slider = self
            .slider(at.regime)
            .map_or(0.0, |(s, phase)| s.force(phase, x, xd, at.history[0]));
        spring + slider + self.damping * xd
    }

    fn tangent(&self, at: &Local<'_>, _x: f64, _xd: f64, cu: f64, cv: f64) -> f64 {
        let spring = self.curve.slopes()[self.region(at.regime)];
        let (k, c) = self
            .slider(at.regime)
            .map_or((0.0, 0.0), |(s, phase)| s.slope(phase));
        cu * (spring + k) + cv * (c + self.damping)
    }

    /// The sliding hysteresis torque (or the stuck bond's damper) and the viscous one.
    fn damping_force(&self, at: &Local<'_>, _x: f64, xd: f64) -> f64 {
        let slider = self
            .slider(at.regime)
            .map_or(0.0, |(s, phase)| s.friction(phase, xd));
        slider + self.damping * xd
    }

    /// The curve's energy `int_0^x K dx` and the slider bond's.
    fn potential(&self, at: &Local<'_>, x: f64) -> f64 {
        let slider = self
            .slider(at.regime)
            .map_or(0.0, |(s, phase)| s.potential(phase, x, at.history[0]));
        self.curve.potential(x) + slider
    }

    /// Each region of the curve is linear, the slider is a bond or a constant.
    fn linear_in_regime(&self) -> bool {
        true
    }

    fn event_count(&self) -> usize {
        self.knees() + if self.sliders.is_some() { 2 } else { 0 }
    }

    /// `p - x` for a coast breakpoint `p < 0`, `x - p` for a drive one, then the slider's.
    fn events(&self, at: &Local<'_>, x: f64, xd: f64, g: &mut [f64]) {
        let m = self.knees();
        let coast = self.coast_knees;
        for (j, (gj, p)) in g[..m].iter_mut().zip(self.curve.points()).enumerate() {
            *gj = if j < coast { p - x } else { x - p };
        }
        if let Some((s, phase)) = self.slider(at.regime) {
            s.events(phase, x, xd, at.history[0], &mut g[m..]);
        }
    }

    fn static_events(&self, at: &Local<'_>, x: f64, g: &mut [f64]) {
        self.events(at, x, 0.0, g);
        if let Some((s, _)) = self.slider(at.regime) {
            let m = self.knees();
            s.events(Phase::Stick, x, 0.0, at.history[0], &mut g[m..]);
        }
    }

    fn hold(&self, regime: &mut [bool]) {
        let m = self.knees();
        regime[m..].fill(false);
    }

    fn stuck(&self, at: &Local<'_>) -> Option<bool> {
        self.slider(at.regime)
            .map(|(_, phase)| phase == Phase::Stick)
    }

    fn event_rates(&self, at: &Local<'_>, _x: f64, xd: f64, xdd: f64, g_rate: &mut [f64]) {
        let (m, coast) = (self.knees(), self.coast_knees);
        g_rate[..coast].fill(-xd);
        g_rate[coast..m].fill(xd);
        if let Some((s, phase)) = self.slider(at.regime) {
            s.event_rates(phase, xd, xdd, &mut g_rate[m..]);
        }
    }

    /// The stiffer end stage of the two sides, the slider stuck.
    fn stiffest(&self, regime: &mut [bool]) {
        let (m, coast) = (self.knees(), self.coast_knees);
        let slopes = self.curve.slopes();
        let flags = &mut regime[..m];
        flags.fill(false);
        if slopes[m] >= slopes[0] {
            flags[coast..].fill(true);
        } else {
            flags[..coast].fill(true);
        }
    }

    fn history_len(&self) -> usize {
        usize::from(self.sliders.is_some())
    }

    /// The slider's bond unstretched at rest, or set to slide with an initial wind-up rate.
    fn initial_history(&self, x: f64, xd: f64, h: &mut [f64]) {
        if let (Some(z), Some(sliders)) = (h.first_mut(), &self.sliders) {
            *z = sliders[self.curve.region(x)].initial_anchor(x, xd);
        }
    }

    fn commit_history(&self, at: &Local<'_>, x: f64, _xd: f64, h: &mut [f64]) {
        if let Some((s, phase)) = self.slider(at.regime) {
            h[0] = s.anchor(phase, x, h[0]);
        }
    }

    /// The slider of the region `x` is in holds the force it had (its default bond follows
    /// the step).
    fn carry_history(&self, from: &Self, x: f64, h: &mut [f64]) {
        if let (Some(z), Some(mine), Some(theirs)) = (h.first_mut(), &self.sliders, &from.sliders) {
            let region = self.curve.region(x);
            if let (Some(a), Some(b)) = (mine.get(region), theirs.get(region)) {
                *z = a.reanchored(b, x, *z);
            }
        }
    }

    fn quantities(&self) -> &'static [Quantity] {
        &CLUTCH
    }

    fn values(&self, at: &Local<'_>, x: f64, xd: f64, out: &mut dyn FnMut(f64)) {
        out(x);
        out(self.force(at, x, xd));
        out(self.stage(x));
        out(self
            .slider(at.regime)
            .map_or(0.0, |(_, phase)| phase.sign()));
    }
}
