//! Clutch dampers: a staged spring, a hysteresis slider in parallel and a viscous damper.

use nonlin::{Phase, Slider, Stages};

use super::{Coordinate, Element, Local};
use crate::columns::{CLUTCH, Quantity};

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
    pub(crate) name: String,
    pub(crate) at: Coordinate,
    curve: Stages,
    /// The slider on each region of the curve; `None` without hysteresis anywhere.
    sliders: Option<Vec<Slider>>,
    damping: f64,
    /// The drive and coast stages' ends (rad, positive), for the stage numbers.
    ends: [Vec<f64>; 2],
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
        name: String,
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
            name,
            at: Coordinate::between(from, to),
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

    /// The breakpoints on the coast side (below 0), which come first.
    #[inline]
    fn coast_knees(&self) -> usize {
        self.curve.points().partition_point(|p| *p < 0.0)
    }

    /// The region of the curve on the regime: the breakpoints below `x`. A breakpoint's flag
    /// is on beyond it, outwards from the origin: below a coast one, above a drive one (so that
    /// a mirrored curve's flags are the mirror of each other's).
    #[inline]
    fn region(&self, regime: &[bool]) -> usize {
        let (coast, drive) = regime[..self.knees()].split_at(self.coast_knees());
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
    fn name(&self) -> &str {
        &self.name
    }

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
        let coast = self.coast_knees();
        for (j, (gj, p)) in g[..m].iter_mut().zip(self.curve.points()).enumerate() {
            *gj = if j < coast { p - x } else { x - p };
        }
        if let Some((s, phase)) = self.slider(at.regime) {
            s.events(phase, x, xd, at.history[0], &mut g[m..]);
        }
    }

    fn event_rates(&self, at: &Local<'_>, _x: f64, xd: f64, xdd: f64, g_rate: &mut [f64]) {
        let (m, coast) = (self.knees(), self.coast_knees());
        g_rate[..coast].fill(-xd);
        g_rate[coast..m].fill(xd);
        if let Some((s, phase)) = self.slider(at.regime) {
            s.event_rates(phase, xd, xdd, &mut g_rate[m..]);
        }
    }

    /// The stiffer end stage of the two sides, the slider stuck.
    fn stiffest(&self, regime: &mut [bool]) {
        let (m, coast) = (self.knees(), self.coast_knees());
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
