//! The equations of motion of a drivetrain model, written out from the model file's numbers
//! and docs/model-format.md, independently of the drivetrain crate's assembly: its own name
//! resolution, its own shaft and mesh laws (seed eqs. 8-9 with the damping gated to contact),
//! its own contact events and its own evaluation of the load signals, and of the memoryless
//! driveline laws (a clutch's stages without hysteresis, a mesh's stiffness variation,
//! transmission error and no-tension release). Only the parsed file
//! (`drivetrain::Model`) is shared, so that a mistake in the assembly (a radius, a sign, eq. 9,
//! the gating, a load) shows up as a disagreement with the reference instead of in both.

use std::collections::HashMap;

use drivetrain::{GROUND, Model, Signal};
use integrator::{At, Residual, Side};

use crate::ReferenceError;
use crate::driveline::{Clutch, Wave};

/// A shaft: `T = k x + cubic x^3 + c x'` on `x = u_from - u_to` (docs/model-format.md,
/// `springs[i]`), ground being `None`.
#[derive(Clone, Debug)]
struct Shaft {
    from: Option<usize>,
    to: Option<usize>,
    k: f64,
    cubic: f64,
    c: f64,
}

/// A gear mesh (`meshes[i]`): `delta = r1 u1 - r2 u2` (eq. 8),
/// `F = k f(delta) + c g delta'` with `f` of eq. 9 and `g = 1` in contact, `alpha` inside.
#[derive(Clone, Debug)]
struct Gear {
    driver: usize,
    driven: usize,
    r1: f64,
    r2: f64,
    k: f64,
    c: f64,
    /// Half-clearance `b = backlash / 2` (m).
    b: f64,
    alpha: f64,
    /// The first of its two event functions, when its law has kinks (`b > 0`, `alpha < 1`).
    events: Option<usize>,
    /// `contact_law = "no_tension"`: a flank lets go where its contact force reaches zero.
    no_tension: bool,
    /// The relative stiffness variation `s - 1` (`stiffness_variation`).
    variation: Option<Wave>,
    /// The transmission error `e` (m) (`transmission_error`).
    error: Option<Wave>,
}

/// The flank a gear mesh is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flank {
    /// `delta > b`: the drive flank.
    Drive,
    /// `|delta| <= b`: in the clearance.
    Free,
    /// `delta < -b`: the back flank.
    Back,
}

impl Gear {
    fn delta(&self, u: &[f64]) -> f64 {
        self.r1 * u[self.driver] - self.r2 * u[self.driven]
    }

    /// `d = delta - e`, `d' = delta' - e'` and the stiffness `k s` at `t`.
    fn relative(&self, t: f64, u: &[f64], v: &[f64]) -> (f64, f64, f64) {
        let (theta, omega) = (u[self.driver], v[self.driver]);
        let (e, de) = self
            .error
            .as_ref()
            .map_or((0.0, 0.0), |w| w.at(t, theta, omega));
        let s = self
            .variation
            .as_ref()
            .map_or(1.0, |w| 1.0 + w.at(t, theta, omega).0);
        (self.delta(u) - e, self.delta(v) - de, self.k * s)
    }

    /// The flank on the regime's flags (two per mesh with kinks), else from `delta`.
    fn flank(&self, regime: &[bool], delta: f64) -> Flank {
        match self.events {
            Some(e) if regime[e] => Flank::Drive,
            Some(e) if regime[e + 1] => Flank::Back,
            Some(_) => Flank::Free,
            None if delta > self.b => Flank::Drive,
            None if delta < -self.b => Flank::Back,
            None => Flank::Free,
        }
    }

    /// Eq. 9 on a flank and its slope.
    fn law(&self, flank: Flank, delta: f64) -> (f64, f64) {
        let (b, alpha) = (self.b, self.alpha);
        match flank {
            Flank::Drive => (delta - b + alpha * b, 1.0),
            Flank::Back => (delta + b - alpha * b, 1.0),
            // Without a clearance the mesh is a linear spring-damper.
            Flank::Free if b == 0.0 => (delta, 1.0),
            Flank::Free => (alpha * delta, alpha),
        }
    }

    /// The damping ratio `g`: 1 in contact (and without a clearance), `alpha` inside.
    fn gate(&self, flank: Flank) -> f64 {
        if flank == Flank::Free && self.b > 0.0 {
            self.alpha
        } else {
            1.0
        }
    }
}

/// A load signal `s(t)` (`loads[i].signal`), or a torque of the loaded DOF's angle.
#[derive(Clone, Debug)]
enum Load {
    Constant(f64),
    Harmonic {
        amplitude: f64,
        omega: f64,
        phase: f64,
        offset: f64,
    },
    Steps(Vec<f64>, Vec<f64>),
    Table(Vec<f64>, Vec<f64>),
    /// `offset + sum a cos(k u + p)` over the terms `(k, a, p)`.
    Orders(f64, Vec<(f64, f64, f64)>),
    /// A cycle `(period, angles, values)` of a measured torque over the angle.
    Cycle(f64, Vec<f64>, Vec<f64>),
}

impl Load {
    /// The reference's own form of a model file's load signal.
    fn of(signal: &Signal) -> Self {
        match signal {
            Signal::Constant { value } => Self::Constant(*value),
            Signal::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => Self::Harmonic {
                amplitude: *amplitude,
                omega: *omega,
                phase: *phase,
                offset: *offset,
            },
            Signal::Steps { times, values } => Self::Steps(times.clone(), values.clone()),
            Signal::Table { times, values } => Self::Table(times.clone(), values.clone()),
            Signal::Orders { offset, harmonics } => Self::Orders(
                *offset,
                harmonics
                    .iter()
                    .map(|h| (h.order, h.amplitude, h.phase))
                    .collect(),
            ),
            Signal::AngleTable {
                period,
                angles,
                values,
            } => Self::Cycle(*period, angles.clone(), values.clone()),
        }
    }

    /// The torque of the angle `u` and its derivative, for a load of the angle.
    fn of_angle(&self, u: f64) -> Option<(f64, f64)> {
        match self {
            Self::Orders(offset, terms) => {
                Some(terms.iter().fold((*offset, 0.0), |(s, ds), &(k, a, p)| {
                    (s + a * (k * u + p).cos(), ds - a * k * (k * u + p).sin())
                }))
            }
            Self::Cycle(period, angles, values) => {
                // The angle brought into the cycle that starts at the first angle, and the
                // table closed by its first point one period on.
                let cycles = ((u - angles[0]) / period).floor();
                let x = u - cycles * period;
                let closed_a: Vec<f64> =
                    angles.iter().copied().chain([angles[0] + period]).collect();
                let closed_v: Vec<f64> = values.iter().copied().chain([values[0]]).collect();
                let i = (0..closed_a.len() - 1)
                    .rev()
                    .find(|&i| closed_a[i] <= x)
                    .unwrap_or(0);
                let width = closed_a[i + 1] - closed_a[i];
                if width <= 0.0 {
                    return Some((closed_v[i], 0.0));
                }
                let slope = (closed_v[i + 1] - closed_v[i]) / width;
                Some((closed_v[i] + slope * (x - closed_a[i]), slope))
            }
            _ => None,
        }
    }

    /// `s(t)`; on `Side::Before`, the limit from the left (the value a step ending at a jump
    /// balances).
    fn at(&self, t: f64, side: Side) -> f64 {
        match self {
            Self::Constant(x) => *x,
            // Forces of the state, in `P`.
            Self::Orders(..) | Self::Cycle(..) => 0.0,
            Self::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => offset + amplitude * (omega * t + phase).sin(),
            // `values[i]` on `[times[i], times[i+1])`, the last after the last time, 0 before
            // the first.
            Self::Steps(times, values) => {
                let passed = times
                    .iter()
                    .take_while(|&&ti| match side {
                        Side::After => ti <= t,
                        Side::Before => ti < t,
                    })
                    .count();
                if passed == 0 { 0.0 } else { values[passed - 1] }
            }
            // Piecewise linear through the points, constant outside: continuous, so both
            // sides agree.
            Self::Table(times, values) => {
                let last = times.len() - 1;
                if t <= times[0] {
                    values[0]
                } else if t >= times[last] {
                    values[last]
                } else {
                    let i = times
                        .iter()
                        .rposition(|&ti| ti <= t)
                        .unwrap_or(0)
                        .min(last - 1);
                    let w = (t - times[i]) / (times[i + 1] - times[i]);
                    values[i] + w * (values[i + 1] - values[i])
                }
            }
        }
    }

    /// The first time strictly after `t` where the signal jumps or has a kink.
    fn next_kink(&self, t: f64) -> Option<f64> {
        match self {
            Self::Steps(times, _) | Self::Table(times, _) => {
                times.iter().copied().find(|&ti| ti > t)
            }
            _ => None,
        }
    }
}

/// The meshes' gears, each numbering its two flank events from `events` on when its contact
/// is kinked (a backlash and a force that jumps at the flanks).
fn gears(model: &Model, index: &HashMap<&str, usize>, events: &mut usize) -> Vec<Gear> {
    model
        .meshes
        .iter()
        .map(|m| {
            let b = 0.5 * m.backlash;
            let kinked = b > 0.0 && m.alpha < 1.0;
            let first = kinked.then_some(*events);
            *events += if kinked { 2 } else { 0 };
            Gear {
                driver: index[m.driver.as_str()],
                driven: index[m.driven.as_str()],
                r1: m.driver_radius,
                r2: m.driven_radius,
                k: m.stiffness,
                c: m.damping,
                b,
                alpha: m.alpha,
                events: first,
                no_tension: m.contact_law == drivetrain::ContactLaw::NoTension,
                variation: m.stiffness_variation.as_ref().map(Wave::of),
                error: m.transmission_error.as_ref().map(Wave::of),
            }
        })
        .collect()
}

/// The clutches, each numbering its stage events from `events` on: its stages (stiffness,
/// start, end in rad) on the drive side and on the coast side.
fn clutches(
    model: &Model,
    node: &dyn Fn(&str) -> Option<usize>,
    events: &mut usize,
) -> Vec<Clutch> {
    model
        .clutches
        .iter()
        .map(|c| {
            let side = |stages: &[drivetrain::Stage]| {
                let mut start = 0.0;
                stages
                    .iter()
                    .map(|st| {
                        let end = st.until.unwrap_or(f64::INFINITY);
                        let stage = (st.stiffness, start, end);
                        start = end;
                        stage
                    })
                    .collect::<Vec<_>>()
            };
            let drive = side(&c.stages);
            let coast = side(c.coast_stages.as_deref().unwrap_or(&c.stages));
            let clutch = Clutch {
                from: node(&c.from),
                to: node(&c.to),
                sides: [drive, coast],
                c: c.damping,
                events: *events,
            };
            *events += clutch.event_count();
            clutch
        })
        .collect()
}

/// A model's equations of motion `M u'' + P(u', u) = F(t)` as the reference integrates them.
#[derive(Clone, Debug)]
pub struct Equations {
    inertia: Vec<f64>,
    shafts: Vec<Shaft>,
    gears: Vec<Gear>,
    clutches: Vec<Clutch>,
    loads: Vec<(usize, Load)>,
    initial: (Vec<f64>, Vec<f64>),
    events: usize,
}

impl Equations {
    /// The equations of a model file.
    ///
    /// # Errors
    /// [`ReferenceError::Invalid`] with the model's validation issues;
    /// [`ReferenceError::Unsupported`] naming each element whose law has memory or restitution.
    pub fn new(model: &Model) -> Result<Self, ReferenceError> {
        let system =
            drivetrain::Drivetrain::new(model).map_err(|issues| ReferenceError::Invalid {
                model: model.name.clone(),
                issues,
            })?;
        // Memoryless laws only: what the elements declare of themselves decides (a slider's
        // stick and slip or hysteresis is memory; the restitution law's damping is set
        // through its inverse formula). Nothing else of the assembly is used.
        let mut refused: Vec<(String, &'static str)> = system
            .element_traits()
            .into_iter()
            .filter_map(|(name, t)| {
                let why = if t.memory {
                    "a law with memory"
                } else if t.restitution {
                    "the restitution law"
                } else {
                    return None;
                };
                Some((name.to_string(), why))
            })
            .collect();
        // Its equations are those of free DOFs alone.
        refused.extend(
            model
                .drives
                .iter()
                .map(|d| (d.name.clone(), "a prescribed motion (a drive)")),
        );
        if !refused.is_empty() {
            return Err(ReferenceError::Unsupported {
                model: model.name.clone(),
                refused,
            });
        }
        let index: HashMap<&str, usize> = model
            .dofs
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.as_str(), i))
            .collect();
        let node = |name: &str| (name != GROUND).then(|| index[name]);
        let shafts = model
            .springs
            .iter()
            .map(|s| Shaft {
                from: node(&s.from),
                to: node(&s.to),
                k: s.stiffness,
                cubic: s.cubic,
                c: s.damping,
            })
            .collect();
        let mut events = 0;
        let gears = gears(model, &index, &mut events);
        let clutches = clutches(model, &node, &mut events);
        let loads = model
            .loads
            .iter()
            .map(|l| (index[l.dof.as_str()], Load::of(&l.signal)))
            .collect();
        let n = model.dofs.len();
        let (mut u0, mut v0) = (vec![0.0; n], vec![0.0; n]);
        for init in &model.initial {
            let i = index[init.dof.as_str()];
            (u0[i], v0[i]) = (init.u, init.v);
        }
        Ok(Self {
            inertia: model.dofs.iter().map(|d| d.inertia).collect(),
            shafts,
            gears,
            clutches,
            loads,
            initial: (u0, v0),
            events,
        })
    }

    /// The initial displacements and velocities (`initial[i]`, the rest at rest at 0).
    #[must_use]
    pub fn initial(&self) -> (&[f64], &[f64]) {
        (&self.initial.0, &self.initial.1)
    }

    /// The deflection `delta` of mesh `m` at `u` (m), eq. 8.
    ///
    /// # Panics
    /// If `m` is not a mesh index.
    #[must_use]
    pub fn delta(&self, m: usize, u: &[f64]) -> f64 {
        self.gears[m].delta(u)
    }

    /// The flank of mesh `m` at `u` from the sign of `|delta| - b`.
    ///
    /// # Panics
    /// If `m` is not a mesh index.
    #[must_use]
    pub fn flank(&self, m: usize, u: &[f64]) -> Flank {
        let g = &self.gears[m];
        let delta = g.delta(u);
        if delta > g.b {
            Flank::Drive
        } else if delta < -g.b {
            Flank::Back
        } else {
            Flank::Free
        }
    }

    /// The mesh and flank that event function `e` watches: `(mesh, true)` for the drive flank
    /// (`delta - b`), `(mesh, false)` for the back flank (`-delta - b`).
    #[must_use]
    pub fn event_owner(&self, e: usize) -> Option<(usize, bool)> {
        self.gears
            .iter()
            .position(|g| g.events.is_some_and(|f| f == e || f + 1 == e))
            .map(|m| (m, self.gears[m].events == Some(e)))
    }
}

impl Residual for Equations {
    fn dim(&self) -> usize {
        self.inertia.len()
    }

    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        self.inertia
            .iter()
            .enumerate()
            .map(|(i, &j)| (i, i, j))
            .collect()
    }

    fn internal_force(&self, at: &At<'_>, u: &[f64], v: &[f64], p: &mut [f64]) {
        p.fill(0.0);
        let at_node = |x: &[f64], i: Option<usize>| i.map_or(0.0, |i| x[i]);
        for s in &self.shafts {
            let x = at_node(u, s.from) - at_node(u, s.to);
            let xd = at_node(v, s.from) - at_node(v, s.to);
            let torque = s.k * x + s.cubic * x * x * x + s.c * xd;
            if let Some(i) = s.from {
                p[i] += torque;
            }
            if let Some(j) = s.to {
                p[j] -= torque;
            }
        }
        for c in &self.clutches {
            let x = at_node(u, c.from) - at_node(u, c.to);
            let xd = at_node(v, c.from) - at_node(v, c.to);
            let torque = c.curve(x).0 + c.c * xd;
            if let Some(i) = c.from {
                p[i] += torque;
            }
            if let Some(j) = c.to {
                p[j] -= torque;
            }
        }
        for g in &self.gears {
            let (d, dd, k) = g.relative(at.t, u, v);
            let flank = g.flank(at.regime, d);
            let force = k * g.law(flank, d).0 + g.c * g.gate(flank) * dd;
            // The driver feels -r1 F, the driven +r2 F: P is their negatives.
            p[g.driver] += g.r1 * force;
            p[g.driven] -= g.r2 * force;
        }
        for (i, load) in &self.loads {
            if let Some((torque, _)) = load.of_angle(u[*i]) {
                p[*i] -= torque;
            }
        }
    }

    fn add_tangent(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        let at_node = |x: &[f64], i: Option<usize>| i.map_or(0.0, |i| x[i]);
        let mut block = |ends: [(Option<usize>, f64); 2], k: f64| {
            for (a, ga) in ends {
                for (b, gb) in ends {
                    if let (Some(i), Some(j)) = (a, b) {
                        add(i, j, k * ga * gb);
                    }
                }
            }
        };
        for s in &self.shafts {
            let x = at_node(u, s.from) - at_node(u, s.to);
            let k = cu * (s.k + 3.0 * s.cubic * x * x) + cv * s.c;
            block([(s.from, 1.0), (s.to, -1.0)], k);
        }
        for c in &self.clutches {
            let x = at_node(u, c.from) - at_node(u, c.to);
            block([(c.from, 1.0), (c.to, -1.0)], cu * c.curve(x).1 + cv * c.c);
        }
        for g in &self.gears {
            let (d, _, k) = g.relative(at.t, u, v);
            let flank = g.flank(at.regime, d);
            let k = cu * k * g.law(flank, 0.0).1 + cv * g.c * g.gate(flank);
            block([(Some(g.driver), g.r1), (Some(g.driven), -g.r2)], k);
        }
        for (i, load) in &self.loads {
            if let Some((_, slope)) = load.of_angle(u[*i]) {
                add(*i, *i, -cu * slope);
            }
        }
    }

    fn external_force(&self, t: f64, side: Side, f: &mut [f64]) {
        f.fill(0.0);
        for (i, load) in &self.loads {
            f[*i] += load.at(t, side);
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.loads
            .iter()
            .filter_map(|(_, l)| l.next_kink(t))
            .reduce(f64::min)
    }

    fn event_count(&self) -> usize {
        self.events
    }

    /// `d - b` and `-d - b` for each mesh with kinks (`d = delta - e`), each lowered by
    /// `c |d'| / (k s)` while its flank withdraws under the no-tension law; then each clutch's
    /// stage ends, `x - end` on the drive side and `-x - end` on the coast side, and its
    /// origin, `x`.
    fn events(&self, at: &At<'_>, u: &[f64], v: &[f64], g: &mut [f64]) {
        for gear in &self.gears {
            if let Some(e) = gear.events {
                let (d, dd, k) = gear.relative(at.t, u, v);
                let tau = if gear.no_tension { gear.c / k } else { 0.0 };
                g[e] = d - gear.b + (tau * dd).min(0.0);
                g[e + 1] = -d - gear.b + (-tau * dd).min(0.0);
            }
        }
        let at_node = |x: &[f64], i: Option<usize>| i.map_or(0.0, |i| x[i]);
        for c in &self.clutches {
            let x = at_node(u, c.from) - at_node(u, c.to);
            let mut e = c.events;
            for (side, sign) in c.sides.iter().zip([1.0, -1.0]) {
                for &(_, _, end) in &side[..side.len() - 1] {
                    g[e] = sign * x - end;
                    e += 1;
                }
            }
            g[e] = x;
        }
    }

    /// `d'` and `-d'`: the flank functions' rates along the motion (the no-tension term's
    /// left out), and the clutch's stage ends'.
    fn event_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        _a: &[f64],
        g_rate: &mut [f64],
    ) -> bool {
        for gear in &self.gears {
            if let Some(e) = gear.events {
                let rate = gear.relative(at.t, u, v).1;
                g_rate[e] = rate;
                g_rate[e + 1] = -rate;
            }
        }
        let at_node = |x: &[f64], i: Option<usize>| i.map_or(0.0, |i| x[i]);
        for c in &self.clutches {
            let xd = at_node(v, c.from) - at_node(v, c.to);
            let mut e = c.events;
            for (side, sign) in c.sides.iter().zip([1.0, -1.0]) {
                for _ in &side[..side.len() - 1] {
                    g_rate[e] = sign * xd;
                    e += 1;
                }
            }
            g_rate[e] = xd;
        }
        true
    }

    fn linear_in_regime(&self) -> bool {
        self.shafts.iter().all(|s| s.cubic == 0.0)
            && self.clutches.is_empty()
            && self
                .gears
                .iter()
                .all(|g| g.variation.is_none() && g.error.is_none())
    }
}
