//! A Coulomb slider with an elastic bond while it sticks: Jenkins' element (a spring in series
//! with a Coulomb slider) with a static level above the sliding one.
//!
//! Sticking, the slider holds through a stiff bond `F = k_s (x - z) + c_s x'` about its anchor
//! `z`, the bond's damper `c_s` keeping it from ringing (critically damped for the inertia of
//! its two nodes, the bond is a numerical device, not a mode of the driveline). When the
//! bond force reaches the breakaway level `F_s` it slips at the sliding level
//! `F_k <= F_s`, `F = F_k sign(x')`, its anchor trailing at `z = x - F_k sign(x') / k_s` so that
//! the force is continuous when it sticks again, which it does where `x'` reverses. The anchor
//! is the element's memory (a history variable). The pre-slip displacement `F_s / k_s` is the
//! bond's price: the slider creeps by at most that much while it holds (Jenkins' elastoplastic
//! law; Berger, J. Fluids Struct. 16, 2002, sec. 3.1, for friction in structural dynamics).

/// The branch a slider is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Holding through the bond.
    Stick,
    /// Sliding forward (`x' > 0`), at `+F_k`.
    Forward,
    /// Sliding backward (`x' < 0`), at `-F_k`.
    Backward,
}

impl Phase {
    /// The phase of the two event flags `[forward, backward]` of [`Slider::events`].
    #[inline]
    #[must_use]
    pub fn of(flags: &[bool]) -> Self {
        match flags {
            [true, _] => Self::Forward,
            [_, true] => Self::Backward,
            _ => Self::Stick,
        }
    }

    /// `+1` forward, `-1` backward, `0` sticking.
    #[inline]
    #[must_use]
    pub fn sign(self) -> f64 {
        match self {
            Self::Stick => 0.0,
            Self::Forward => 1.0,
            Self::Backward => -1.0,
        }
    }
}

/// A slider's levels and bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slider {
    /// The sliding level `F_k` (N m or N), >= 0.
    pub level: f64,
    /// The static (breakaway) level `F_s >= F_k` (N m or N).
    pub breakaway: f64,
    /// The bond's stiffness `k_s` while it sticks (N m/rad or N/m), > 0.
    pub stiffness: f64,
    /// The bond's damping `c_s` while it sticks (N m s/rad or N s/m), >= 0.
    pub damping: f64,
}

impl Slider {
    /// The default bond stiffness for a slider between nodes of effective inertia `inertia`
    /// (kg m^2 or kg, `1 / (1 / J_from + 1 / J_to)`) taking steps of `dt` (s): the stiffness
    /// that creeps by `preslip` (rad or m) at `breakaway`, softened if need be to
    /// `omega_s dt <= 1/2` with `omega_s = sqrt(k_s / inertia)`: half a radian of the bond's
    /// mode per step, which the step resolves (13 steps a period). Critically damped
    /// ([`Slider::critical_damping`]), the trapezoidal rule's factor
    /// `(1 - omega_s dt / 2) / (1 + omega_s dt / 2)` is then 0.6, a monotone decay; past
    /// `omega_s dt = 2` it turns negative and the bond would overshoot from step to step.
    #[must_use]
    pub fn default_stiffness(breakaway: f64, preslip: f64, inertia: f64, dt: f64) -> f64 {
        (breakaway / preslip).min(inertia / (2.0 * dt).powi(2))
    }

    /// The damping that makes a bond of `stiffness` on `inertia` critically damped.
    #[must_use]
    pub fn critical_damping(stiffness: f64, inertia: f64) -> f64 {
        2.0 * (stiffness * inertia).sqrt()
    }

    /// The bond's force while stuck.
    #[inline]
    fn bond_force(&self, x: f64, xd: f64, z: f64) -> f64 {
        self.stiffness * (x - z) + self.damping * xd
    }
}

impl Slider {
    /// The force on `phase` at `x`, `x'` with the anchor `z`.
    #[inline]
    #[must_use]
    pub fn force(&self, phase: Phase, x: f64, xd: f64, z: f64) -> f64 {
        match phase {
            Phase::Stick => self.bond_force(x, xd, z),
            _ => phase.sign() * self.level,
        }
    }

    /// `(dF/dx, dF/dx')` on `phase`.
    #[inline]
    #[must_use]
    pub fn slope(&self, phase: Phase) -> (f64, f64) {
        if phase == Phase::Stick {
            (self.stiffness, self.damping)
        } else {
            (0.0, 0.0)
        }
    }

    /// The dissipative part of the force: the sliding force, or the bond's damper while it
    /// sticks.
    #[inline]
    #[must_use]
    pub fn friction(&self, phase: Phase, xd: f64) -> f64 {
        match phase {
            Phase::Stick => self.damping * xd,
            _ => phase.sign() * self.level,
        }
    }

    /// The energy in the bond (J): `k_s (x - z)^2 / 2` sticking, `F_k^2 / (2 k_s)` sliding.
    #[inline]
    #[must_use]
    pub fn potential(&self, phase: Phase, x: f64, z: f64) -> f64 {
        match phase {
            Phase::Stick => 0.5 * self.stiffness * (x - z).powi(2),
            _ => 0.5 * self.level * self.level / self.stiffness,
        }
    }

    /// The anchor at the start of a run at `x`, `x'`: the bond unstretched at rest, or already
    /// stretched past the breakaway level in the direction of an initial slide, so that the
    /// first regime is that slide rather than a stick that the bond would have to break.
    #[inline]
    #[must_use]
    pub fn initial_anchor(&self, x: f64, xd: f64) -> f64 {
        if xd == 0.0 {
            x
        } else {
            x - xd.signum() * 2.0 * self.breakaway.max(self.level) / self.stiffness
        }
    }

    /// The anchor that gives this slider, at `x`, the bond force that `from` had with the
    /// anchor `z`: `z' = x - k_from (x - z) / k`. The same slider keeps its anchor; a bond
    /// whose stiffness changed with the step (its default, [`Slider::default_stiffness`])
    /// holds the same force, so that a continuation with another step does not jolt it.
    #[inline]
    #[must_use]
    pub fn reanchored(&self, from: &Self, x: f64, z: f64) -> f64 {
        if from.stiffness == self.stiffness {
            z
        } else {
            x - from.stiffness * (x - z) / self.stiffness
        }
    }

    /// The anchor after a step that reached `x` on `phase` from the anchor `z`.
    #[inline]
    #[must_use]
    pub fn anchor(&self, phase: Phase, x: f64, z: f64) -> f64 {
        match phase {
            Phase::Stick => z,
            _ => x - phase.sign() * self.level / self.stiffness,
        }
    }

    /// The event functions `[forward, backward]` seen from `phase` (each one's branch active
    /// where it is > 0). Sticking: the bond's elastic force against the breakaway level, either
    /// way (its damper only calms the bond: it breaks away at the stretch `F_s / k_s`, so that
    /// the bond's energy is `F_s^2 / (2 k_s)` on either side of the switch);
    /// sliding: the velocity, whose reversal ends the slide (the other flag stays off). The
    /// breakaway test carries a guard of a few ulps of `k_s (|x| + |z|)`, the resolution of
    /// the bond's stretch, so that a slider that sticks at `F_k = F_s` is not read as sliding
    /// at once from round-off.
    #[inline]
    pub fn events(&self, phase: Phase, x: f64, xd: f64, z: f64, g: &mut [f64]) {
        match phase {
            Phase::Stick => {
                let bond = self.stiffness * (x - z);
                let guard =
                    8.0 * f64::EPSILON * (self.stiffness * (x.abs() + z.abs()) + self.breakaway);
                g[0] = bond - self.breakaway - guard;
                g[1] = -bond - self.breakaway - guard;
            }
            Phase::Forward => {
                g[0] = xd;
                g[1] = -1.0;
            }
            Phase::Backward => {
                g[0] = -1.0;
                g[1] = -xd;
            }
        }
    }

    /// The rates of [`Slider::events`] along a motion with `x'` and `x''`.
    #[inline]
    pub fn event_rates(&self, phase: Phase, xd: f64, xdd: f64, g_rate: &mut [f64]) {
        match phase {
            Phase::Stick => {
                g_rate[0] = self.stiffness * xd;
                g_rate[1] = -self.stiffness * xd;
            }
            Phase::Forward => {
                g_rate[0] = xdd;
                g_rate[1] = 0.0;
            }
            Phase::Backward => {
                g_rate[0] = 0.0;
                g_rate[1] = -xdd;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Phase, Slider};

    const S: Slider = Slider {
        level: 2.0,
        breakaway: 3.0,
        stiffness: 1e4,
        damping: 0.0,
    };

    #[test]
    fn the_force_is_continuous_where_a_slide_sticks() {
        let x = 0.7;
        let z = S.anchor(Phase::Forward, x, 0.0);
        let damped = Slider { damping: 30.0, ..S };
        // A slide sticks where the velocity is zero: the bond's damper carries nothing then.
        for s in [S, damped] {
            assert!(
                (s.force(Phase::Stick, x, 0.0, z) - s.force(Phase::Forward, x, 0.0, z)).abs()
                    < 1e-12
            );
        }
        let z = S.anchor(Phase::Backward, x, 0.0);
        assert!(
            (S.force(Phase::Stick, x, 0.0, z) - S.force(Phase::Backward, x, 0.0, z)).abs() < 1e-12
        );
    }

    #[test]
    fn a_stuck_slider_breaks_away_at_the_static_level_either_way() {
        let mut g = [0.0; 2];
        S.events(Phase::Stick, 2.9e-4, 0.0, 0.0, &mut g);
        assert!(g[0] < 0.0 && g[1] < 0.0);
        S.events(Phase::Stick, 3.1e-4, 0.0, 0.0, &mut g);
        assert!(g[0] > 0.0 && g[1] < 0.0);
        S.events(Phase::Stick, -3.1e-4, 0.0, 0.0, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0);
    }

    #[test]
    fn sticking_at_the_sliding_level_is_not_read_as_sliding() {
        let s = Slider {
            breakaway: 2.0,
            ..S
        };
        let mut g = [0.0; 2];
        // Far from the origin the anchor carries round-off in the bond's stretch.
        for x in [1e-3, 1.0, 1e3, 1e5] {
            let z = s.anchor(Phase::Forward, x, 0.0);
            s.events(Phase::Stick, x, 0.0, z, &mut g);
            assert!(g[0] < 0.0 && g[1] < 0.0, "x = {x}: {g:?}");
        }
    }

    #[test]
    fn the_bond_creeps_by_the_preslip_unless_the_step_cannot_follow_it() {
        // 1e7 N m/rad would ring at 3.2e4 rad/s, 3.2 rad per step: softened to 0.5 rad a step.
        let k = Slider::default_stiffness(10.0, 1e-6, 0.01, 1e-4);
        assert!((k - 2.5e5).abs() < 1e-6);
        assert!(((k / 0.01f64).sqrt() * 1e-4 - 0.5).abs() < 1e-12);
        assert!((Slider::critical_damping(k, 0.01) - 100.0).abs() < 1e-9);
        let k = Slider::default_stiffness(0.1, 1e-6, 1.0, 1e-3);
        assert!((k - 1e5).abs() < 1e-9);
    }

    #[test]
    fn a_run_that_starts_sliding_starts_on_the_slide() {
        let mut g = [0.0; 2];
        for (v, phase) in [
            (0.3, Phase::Forward),
            (-0.3, Phase::Backward),
            (0.0, Phase::Stick),
        ] {
            let z = S.initial_anchor(2.0, v);
            S.events(Phase::Stick, 2.0, v, z, &mut g);
            assert_eq!(Phase::of(&[g[0] > 0.0, g[1] > 0.0]), phase);
        }
    }

    #[test]
    fn a_slide_ends_where_the_velocity_reverses() {
        let mut g = [0.0; 2];
        S.events(Phase::Forward, 0.0, 0.1, 0.0, &mut g);
        assert_eq!(Phase::of(&[g[0] > 0.0, g[1] > 0.0]), Phase::Forward);
        S.events(Phase::Forward, 0.0, -0.1, 0.0, &mut g);
        assert_eq!(Phase::of(&[g[0] > 0.0, g[1] > 0.0]), Phase::Stick);
        S.events(Phase::Backward, 0.0, 0.1, 0.0, &mut g);
        assert_eq!(Phase::of(&[g[0] > 0.0, g[1] > 0.0]), Phase::Stick);
    }
}
