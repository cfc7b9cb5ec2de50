//! A lumped driveline (`fixtures/driveline_tip_in.json`) written for diffsol from its own
//! equations: inertias joined by linear shafts, backlash meshes (seed eqs. 8-9, the damping
//! gated to contact), staged clutch dampers with a hysteresis slider, Coulomb friction with a
//! bonded stick phase, and table loads, in first-order form `y = [u, v]`.
//!
//! On a contact state every force is affine in `y`: a mesh is a spring on a flank or in the
//! clearance, a clutch's curve is linear on the region between two of its breakpoints, a
//! slider holds through its bond `k_s (x - z) + c_s x'` about a fixed anchor `z` while it sticks
//! and pushes at `+-F_k` while it slides (Jenkins' element; Berger, J. Fluids Struct. 16,
//! 2002). The switches are root functions: each flank `[delta - b, -delta - b]`, each clutch
//! breakpoint, each slider's breakaway `+-k_s (x - z) - F_s` while stuck and its velocity while
//! sliding, and each kink of a table load. At a root the run moves back to it, switches the
//! state, and restarts the method from the new state's rate. The slider's anchor is the state's
//! memory: set where the slider sticks, so that its force is continuous there.

mod laws;
mod solve;
#[cfg(test)]
mod tests;

use drivetrain::{GROUND, Model, Signal};

use crate::Method;
use laws::{Bond, Damper, Ends, Gear, Phase, Slide, bond, damper};
pub use solve::{driveline_run, max_delta_error, reference_deltas};

/// The loosest tolerance of clunk (`None`) and of each of diffsol's methods in the
/// work-precision sweep (`work_precision driveline`) that reaches max |delta - delta_ref| <=
/// [`TARGET`] on `fixtures/driveline_tip_in.json`.
pub const SETTINGS: [(Option<Method>, f64); 5] = [
    (None, 3e-12),
    (Some(Method::Tsit45), 3e-8),
    (Some(Method::TrBdf2), 3e-9),
    (Some(Method::Esdirk34), 1e-8),
    (Some(Method::Bdf), 3e-8),
];

/// The accuracy of the comparison (m): 1e-3 of the second gear's half-clearance.
pub const TARGET: f64 = 5e-8;

/// The switching state: each mesh's flanks, each clutch's region and slider, each friction's
/// slider.
#[derive(Clone, Debug)]
struct Regime {
    flanks: Vec<[bool; 2]>,
    clutches: Vec<(usize, Slide)>,
    frictions: Vec<Slide>,
}

/// The driveline's equations and parameters, read from a model file's fields.
#[derive(Clone, Debug)]
pub struct Driveline {
    inertia: Vec<f64>,
    /// Linear shafts: ends, stiffness (N m/rad), damping (N m s/rad).
    shafts: Vec<(Ends, f64, f64)>,
    gears: Vec<Gear>,
    clutches: Vec<Damper>,
    /// Friction: ends, slider, viscous drag (N m s/rad).
    frictions: Vec<(Ends, Bond, f64)>,
    /// Table loads: the DOF, the times (s) and values (N m).
    loads: Vec<(usize, Vec<f64>, Vec<f64>)>,
    /// The tables' kinks inside the run (s).
    kinks: Vec<f64>,
    y0: Vec<f64>,
    t_end: f64,
}

impl Driveline {
    /// The driveline of a validated model: springs without a cubic term, meshes under the gated
    /// law without stiffness variation or transmission error, table or constant loads.
    ///
    /// # Panics
    /// On a model outside that family.
    #[must_use]
    pub fn new(model: &Model) -> Self {
        let at = Nodes(model);
        let shafts = model
            .springs
            .iter()
            .map(|s| {
                assert!(s.cubic == 0.0, "linear springs only");
                (at.ends(&s.from, &s.to), s.stiffness, s.damping)
            })
            .collect();
        let gears = model.meshes.iter().map(|m| at.gear(m)).collect();
        let clutches = model.clutches.iter().map(|c| at.clutch(c)).collect();
        let frictions = model.frictions.iter().map(|f| at.friction(f)).collect();
        let loads: Vec<_> = model.loads.iter().map(|l| at.load(l)).collect();
        let t_end = model.solver.t_end;
        let mut kinks: Vec<f64> = loads
            .iter()
            .flat_map(|l| l.1.iter().copied())
            .filter(|&t| t > 0.0 && t < t_end)
            .collect();
        kinks.sort_by(f64::total_cmp);
        kinks.dedup();
        let n = model.dofs.len();
        let mut y0 = vec![0.0; 2 * n];
        for init in &model.initial {
            let i = at.dof(&init.dof).expect("a DOF");
            (y0[i], y0[n + i]) = (init.u, init.v);
        }
        Self {
            inertia: model.dofs.iter().map(|d| d.inertia).collect(),
            shafts,
            gears,
            clutches,
            frictions,
            loads,
            kinks,
            y0,
            t_end,
        }
    }
}

/// A model's nodes, for its elements' parameters.
struct Nodes<'a>(&'a Model);

impl Nodes<'_> {
    /// The DOF named `name` (`None`: ground).
    fn dof(&self, name: &str) -> Option<usize> {
        (name != GROUND).then(|| {
            self.0
                .dofs
                .iter()
                .position(|d| d.name == name)
                .expect("a DOF")
        })
    }

    fn ends(&self, from: &str, to: &str) -> Ends {
        Ends(self.dof(from), self.dof(to))
    }

    /// The effective inertia `1 / (1 / J_from + 1 / J_to)` of two ends (kg m^2).
    fn effective(&self, e: Ends) -> f64 {
        let flex: f64 = [e.0, e.1]
            .iter()
            .flatten()
            .map(|&i| 1.0 / self.0.dofs[i].inertia)
            .sum();
        1.0 / flex
    }

    fn gear(&self, m: &drivetrain::Mesh) -> Gear {
        assert!(m.stiffness_variation.is_none() && m.transmission_error.is_none());
        Gear {
            driver: self.dof(&m.driver).expect("a DOF"),
            driven: self.dof(&m.driven).expect("a DOF"),
            r: [m.driver_radius, m.driven_radius],
            k: m.stiffness,
            c: m.damping,
            b: 0.5 * m.backlash,
            alpha: m.alpha,
        }
    }

    fn clutch(&self, c: &drivetrain::Clutch) -> Damper {
        let at = self.ends(&c.from, &c.to);
        let side = |s: &[drivetrain::Stage]| {
            s.iter()
                .map(|s| (s.stiffness, s.until, s.hysteresis.unwrap_or(c.hysteresis)))
                .collect::<Vec<_>>()
        };
        let drive = side(&c.stages);
        let coast = side(c.coast_stages.as_deref().unwrap_or(&c.stages));
        let bond = (c.stick_stiffness, self.effective(at), self.0.solver.dt);
        damper(at, [&drive, &coast], bond, c.damping)
    }

    fn friction(&self, f: &drivetrain::Friction) -> (Ends, Bond, f64) {
        let at = self.ends(&f.from, &f.to);
        let breakaway = f.breakaway.unwrap_or(f.torque);
        let dt = self.0.solver.dt;
        let mut b = bond(breakaway, f.stick_stiffness, self.effective(at), dt);
        b.level = f.torque;
        (at, b, f.viscous)
    }

    fn load(&self, l: &drivetrain::Load) -> (usize, Vec<f64>, Vec<f64>) {
        let i = self.dof(&l.dof).expect("a DOF");
        match &l.signal {
            Signal::Table { times, values } => (i, times.clone(), values.clone()),
            Signal::Constant { value } => (i, vec![0.0], vec![*value]),
            other => panic!("table or constant loads only, not {other:?}"),
        }
    }
}

impl Driveline {
    /// The number of DOFs.
    fn n(&self) -> usize {
        self.inertia.len()
    }

    /// The end time (s).
    #[must_use]
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// The meshes' deflections `delta = r1 u1 - r2 u2` (m, eq. 8) at the angles `u`.
    fn deltas<'a>(&'a self, u: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        self.gears.iter().map(move |g| g.delta(u))
    }

    /// The table loads at `t` (N m): linear between the points, held outside them.
    fn load(times: &[f64], values: &[f64], t: f64) -> f64 {
        let j = times.partition_point(|s| *s <= t);
        if j == 0 {
            values[0]
        } else if j == times.len() {
            values[j - 1]
        } else {
            let w = (t - times[j - 1]) / (times[j] - times[j - 1]);
            values[j - 1] + w * (values[j] - values[j - 1])
        }
    }

    /// The contact state at the start: each flank engaged past its clearance, each clutch on
    /// the region of its wind-up, each slider stuck with its bond unstretched at rest, or set
    /// to slide where its nodes already move apart (its bond stretched to twice its breakaway,
    /// as the engine starts it).
    fn initial(&self) -> Regime {
        let n = self.n();
        let (u, v) = self.y0.split_at(n);
        let start = |b: &Bond, x: f64, xd: f64| {
            let z = if xd == 0.0 {
                x
            } else {
                x - xd.signum() * 2.0 * b.breakaway.max(b.level) / b.k
            };
            let mut s = Slide {
                phase: Phase::Stick,
                z,
            };
            s.settle(b, x);
            s
        };
        Regime {
            flanks: self
                .gears
                .iter()
                .map(|g| {
                    let d = g.delta(u);
                    [d > g.b, -d > g.b]
                })
                .collect(),
            clutches: self
                .clutches
                .iter()
                .map(|c| {
                    let (x, xd) = (c.at.of(u), c.at.of(v));
                    let r = c.knees.partition_point(|p| *p < x);
                    (r, start(&c.bonds[r], x, xd))
                })
                .collect(),
            frictions: self
                .frictions
                .iter()
                .map(|(at, b, _)| start(b, at.of(u), at.of(v)))
                .collect(),
        }
    }

    /// `dy/dt = [v, M^-1 (T(t) - f(u, v))]` on the contact state `s`.
    fn rhs(&self, s: &Regime, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.n();
        let (u, v) = y.split_at(n);
        let (du, a) = dy.split_at_mut(n);
        du.copy_from_slice(v);
        a.fill(0.0);
        for (i, times, values) in &self.loads {
            a[*i] += Self::load(times, values, t);
        }
        for (at, k, c) in &self.shafts {
            at.push(k * at.of(u) + c * at.of(v), a);
        }
        for (g, flanks) in self.gears.iter().zip(&s.flanks) {
            let f = g.force(*flanks, g.delta(u), g.delta(v));
            a[g.driver] -= g.r[0] * f;
            a[g.driven] += g.r[1] * f;
        }
        for (c, (r, slide)) in self.clutches.iter().zip(&s.clutches) {
            let (x, xd) = (c.at.of(u), c.at.of(v));
            let curve = c.slopes[*r] * x + c.offsets[*r];
            let hysteresis = c.bonds[*r].force(slide.phase, x, xd, slide.z);
            c.at.push(curve + hysteresis + c.damping * xd, a);
        }
        for ((at, b, viscous), slide) in self.frictions.iter().zip(&s.frictions) {
            let (x, xd) = (at.of(u), at.of(v));
            at.push(b.force(slide.phase, x, xd, slide.z) + viscous * xd, a);
        }
        for (ai, j) in a.iter_mut().zip(&self.inertia) {
            *ai /= j;
        }
    }

    /// The number of root functions.
    fn root_count(&self) -> usize {
        2 * self.gears.len()
            + self
                .clutches
                .iter()
                .map(|c| c.knees.len() + 2)
                .sum::<usize>()
            + 2 * self.frictions.len()
            + self.kinks.len()
    }

    /// The root functions on the contact state `s`, in the order meshes (two flanks each),
    /// clutches (breakpoints, then the slider's two), frictions (two each), kinks.
    fn roots(&self, s: &Regime, t: f64, y: &[f64], g: &mut [f64]) {
        let n = self.n();
        let (u, v) = y.split_at(n);
        let mut k = 0;
        for gear in &self.gears {
            let d = gear.delta(u);
            (g[k], g[k + 1]) = (d - gear.b, -d - gear.b);
            k += 2;
        }
        for (c, (r, slide)) in self.clutches.iter().zip(&s.clutches) {
            let x = c.at.of(u);
            let home = c.knees.partition_point(|p| *p < 0.0);
            for (j, p) in c.knees.iter().enumerate() {
                g[k] = if j < home { p - x } else { x - p };
                k += 1;
            }
            c.bonds[*r].roots(slide.phase, x, c.at.of(v), slide.z, &mut g[k..k + 2]);
            k += 2;
        }
        for ((at, b, _), slide) in self.frictions.iter().zip(&s.frictions) {
            b.roots(slide.phase, at.of(u), at.of(v), slide.z, &mut g[k..k + 2]);
            k += 2;
        }
        for kink in &self.kinks {
            g[k] = t - kink;
            k += 1;
        }
    }

    /// The contact state after root `index` at the state `y`.
    fn switch(&self, s: &mut Regime, index: usize, y: &[f64]) {
        let n = self.n();
        let (u, v) = y.split_at(n);
        let mut k = index;
        if k < 2 * self.gears.len() {
            let (m, flank) = (k / 2, k % 2);
            let rate = self.gears[m].delta(v);
            s.flanks[m][flank] = if flank == 0 { rate > 0.0 } else { rate < 0.0 };
            return;
        }
        k -= 2 * self.gears.len();
        for (c, (r, slide)) in self.clutches.iter().zip(&mut s.clutches) {
            let m = c.knees.len();
            if k < m + 2 {
                let (x, xd) = (c.at.of(u), c.at.of(v));
                if k < m {
                    // Breakpoint k bounds regions k and k + 1.
                    *r = if xd > 0.0 { k + 1 } else { k };
                    slide.settle(&c.bonds[*r], x);
                } else {
                    slide.switch(&c.bonds[*r], k - m, x, xd);
                }
                return;
            }
            k -= m + 2;
        }
        if k < 2 * self.frictions.len() {
            let (at, b, _) = &self.frictions[k / 2];
            s.frictions[k / 2].switch(b, k % 2, at.of(u), at.of(v));
        }
    }
}
