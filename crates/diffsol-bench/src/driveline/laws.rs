//! The driveline's element laws on a contact state: the relative coordinate of two nodes, the
//! bonded Coulomb slider and its switches, the staged clutch damper's curve, the backlash mesh
//! (seed eqs. 8-9).

/// The relative coordinate `x = u_from - u_to` of two nodes (`None`: ground).
#[derive(Clone, Copy, Debug)]
pub(super) struct Ends(pub(super) Option<usize>, pub(super) Option<usize>);

impl Ends {
    pub(super) fn of(&self, u: &[f64]) -> f64 {
        self.0.map_or(0.0, |i| u[i]) - self.1.map_or(0.0, |j| u[j])
    }

    /// Adds the element's force `f` on `x`: `-f` on `from`, `+f` on `to`.
    pub(super) fn push(&self, f: f64, a: &mut [f64]) {
        if let Some(i) = self.0 {
            a[i] -= f;
        }
        if let Some(j) = self.1 {
            a[j] += f;
        }
    }
}

/// A slider's branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Phase {
    Stick,
    Forward,
    Backward,
}

impl Phase {
    pub(super) fn sign(self) -> f64 {
        match self {
            Self::Stick => 0.0,
            Self::Forward => 1.0,
            Self::Backward => -1.0,
        }
    }
}

/// A slider's level (its breakaway level too), bond stiffness and bond damping.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bond {
    pub(super) level: f64,
    pub(super) breakaway: f64,
    pub(super) k: f64,
    pub(super) c: f64,
}

impl Bond {
    pub(super) fn force(&self, phase: Phase, x: f64, xd: f64, z: f64) -> f64 {
        match phase {
            Phase::Stick => self.k * (x - z) + self.c * xd,
            _ => phase.sign() * self.level,
        }
    }

    /// `[forward, backward]`: the breakaway either way while stuck, the velocity while
    /// sliding (its reversal ends the slide).
    pub(super) fn roots(&self, phase: Phase, x: f64, xd: f64, z: f64, g: &mut [f64]) {
        let bond = self.k * (x - z);
        match phase {
            Phase::Stick => {
                g[0] = bond - self.breakaway;
                g[1] = -bond - self.breakaway;
            }
            Phase::Forward => (g[0], g[1]) = (xd, -1.0),
            Phase::Backward => (g[0], g[1]) = (-1.0, -xd),
        }
    }
}

/// A slider's state: its phase and anchor (rad or m).
#[derive(Clone, Copy, Debug)]
pub(super) struct Slide {
    pub(super) phase: Phase,
    pub(super) z: f64,
}

impl Slide {
    /// Its state after root `flank` (0 forward, 1 backward) at `x`, `x'`: a stuck slider breaks
    /// away if its bond force is rising through the level; a sliding one sticks, its anchor set
    /// to carry the sliding force.
    pub(super) fn switch(&mut self, bond: &Bond, flank: usize, x: f64, xd: f64) {
        match self.phase {
            Phase::Stick if flank == 0 && xd > 0.0 => self.phase = Phase::Forward,
            Phase::Stick if flank == 1 && xd < 0.0 => self.phase = Phase::Backward,
            Phase::Stick => {}
            moving => {
                self.z = x - moving.sign() * bond.level / bond.k;
                self.phase = Phase::Stick;
            }
        }
    }

    /// A stuck slider whose bond holds more than `bond`'s breakaway slides.
    pub(super) fn settle(&mut self, bond: &Bond, x: f64) {
        let f = bond.k * (x - self.z);
        if self.phase == Phase::Stick && f.abs() > bond.breakaway {
            self.phase = if f > 0.0 {
                Phase::Forward
            } else {
                Phase::Backward
            };
        }
    }
}

/// A staged clutch damper: the piecewise-linear curve `K(x) = s_r x + o_r` on region `r`
/// (between breakpoints `r - 1` and `r`, continuous, `K(0) = 0`), one hysteresis slider per
/// region, and viscous damping (Gaillard & Singh, J. Sound Vib. 231, 2000).
#[derive(Clone, Debug)]
pub(super) struct Damper {
    pub(super) at: Ends,
    pub(super) knees: Vec<f64>,
    pub(super) slopes: Vec<f64>,
    pub(super) offsets: Vec<f64>,
    pub(super) bonds: Vec<Bond>,
    pub(super) damping: f64,
}

/// A mesh: its two gears and radii (m), stiffness (N/m), damping (N s/m), half-clearance
/// (m) and clearance ratio.
#[derive(Clone, Copy, Debug)]
pub(super) struct Gear {
    pub(super) driver: usize,
    pub(super) driven: usize,
    pub(super) r: [f64; 2],
    pub(super) k: f64,
    pub(super) c: f64,
    pub(super) b: f64,
    pub(super) alpha: f64,
}

impl Gear {
    pub(super) fn delta(&self, u: &[f64]) -> f64 {
        self.r[0] * u[self.driver] - self.r[1] * u[self.driven]
    }

    /// Eq. 9 times the stiffness, with the damping gated to contact.
    pub(super) fn force(&self, flanks: [bool; 2], d: f64, dd: f64) -> f64 {
        let gap = (1.0 - self.alpha) * self.b;
        match flanks {
            [true, _] => self.k * (d - gap) + self.c * dd,
            [false, true] => self.k * (d + gap) + self.c * dd,
            [false, false] => self.alpha * (self.k * d + self.c * dd),
        }
    }
}

/// A slider's bond: the given stiffness, or the engine's default for the model's step (the
/// stiffness that creeps 1e-6 rad at the breakaway level, softened to `J / (2 dt)^2`),
/// critically damped on the effective inertia `J` of its two nodes.
pub(super) fn bond(level: f64, given: Option<f64>, inertia: f64, dt: f64) -> Bond {
    let k = given
        .unwrap_or_else(|| (level / drivetrain::DEFAULT_PRESLIP).min(inertia / (2.0 * dt).powi(2)));
    Bond {
        level,
        breakaway: level,
        k,
        c: 2.0 * (k * inertia).sqrt(),
    }
}

/// A clutch damper from its drive and coast sides (each `(slope, end, hysteresis)` from the
/// origin outwards): the breakpoints in increasing order (the origin one where the two first
/// stages differ), each region's slope, offset and slider (its bond's given stiffness, the
/// effective inertia and the model's step for the default).
pub(super) fn damper(
    at: Ends,
    [drive, coast]: [&[(f64, Option<f64>, f64)]; 2],
    (stick, inertia, dt): (Option<f64>, f64, f64),
    damping: f64,
) -> Damper {
    let origin = drive[0].0 != coast[0].0 || drive[0].2 != coast[0].2;
    let ends = |s: &[(f64, Option<f64>, f64)]| s.iter().filter_map(|s| s.1).collect::<Vec<_>>();
    let mut knees: Vec<f64> = ends(coast).iter().rev().map(|p| -p).collect();
    let mut stages: Vec<(f64, f64)> = coast.iter().rev().map(|s| (s.0, s.2)).collect();
    if origin {
        knees.push(0.0);
    } else {
        stages.pop();
    }
    knees.extend(ends(drive));
    stages.extend(drive.iter().map(|s| (s.0, s.2)));
    let slopes: Vec<f64> = stages.iter().map(|s| s.0).collect();
    // K(0) = 0 on the origin's region; continuity at each breakpoint outwards.
    let home = knees.partition_point(|p| *p < 0.0);
    let mut offsets = vec![0.0; slopes.len()];
    for r in home + 1..slopes.len() {
        let p = knees[r - 1];
        offsets[r] = offsets[r - 1] + (slopes[r - 1] - slopes[r]) * p;
    }
    for r in (0..home).rev() {
        let p = knees[r];
        offsets[r] = offsets[r + 1] + (slopes[r + 1] - slopes[r]) * p;
    }
    let most = stages.iter().fold(0.0f64, |m, s| m.max(s.1));
    let template = bond(most, stick, inertia, dt);
    let bonds = stages
        .iter()
        .map(|s| Bond {
            level: s.1,
            breakaway: s.1,
            ..template
        })
        .collect();
    Damper {
        at,
        knees,
        slopes,
        offsets,
        bonds,
        damping,
    }
}
