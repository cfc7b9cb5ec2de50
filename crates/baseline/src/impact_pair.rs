//! The two-gear impact pair: inertias `J1` (driver) and `J2` (driven), a backlash mesh on base
//! radii `r1`, `r2` (seed eqs. 8-9, damping gated to contact), a shaft from the driven gear to
//! ground and a constant torque on the driver. Fixed steps with located contact switches.

use serde_json::Value;

use crate::crossing::{self, Search};
use crate::{Scheme, number};

/// Relative width of the bracket that locates a crossing, as a fraction of the step.
const EVENT_TOL: f64 = 1e-10;

/// Switches allowed at one instant before a graze is left to the state's signs.
const MAX_SWITCHES_AT_ONCE: u32 = 4;

/// The pair's parameters (SI units, angles in rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactPair {
    /// Inertias `J1`, `J2` (kg m^2).
    pub inertia: [f64; 2],
    /// Base radii `r1`, `r2` (m).
    pub radius: [f64; 2],
    /// Mesh stiffness (N/m) and damping (N s/m) along the line of action.
    pub mesh_stiffness: f64,
    /// Mesh damping (N s/m), in contact; `alpha` times it in the clearance.
    pub mesh_damping: f64,
    /// Half the backlash `b` (m).
    pub half_clearance: f64,
    /// The clearance's stiffness ratio `alpha` (eq. 9).
    pub alpha: f64,
    /// The driven gear's shaft to ground: stiffness (N m/rad) and damping (N m s/rad).
    pub shaft: [f64; 2],
    /// Constant torque on the driver (N m).
    pub torque: f64,
    /// Newmark parameters.
    pub scheme: Scheme,
}

/// The pair's state: angles, rates and accelerations, and the flanks engaged (`[drive,
/// coast]`: `delta > b`, `delta < -b`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairState {
    /// Time (s).
    pub t: f64,
    /// Angles (rad).
    pub u: [f64; 2],
    /// Angular velocities (rad/s).
    pub v: [f64; 2],
    /// Angular accelerations (rad/s^2).
    pub a: [f64; 2],
    /// Flanks engaged.
    pub regime: [bool; 2],
}

/// The LU factors of a 2 x 2 matrix with partial pivoting (Golub & Van Loan, alg. 3.4.1).
#[derive(Clone, Copy, Debug)]
struct Lu2 {
    swap: bool,
    l: f64,
    u01: f64,
    inv: [f64; 2],
}

impl Lu2 {
    /// `s` row-major.
    fn new(s: [[f64; 2]; 2]) -> Self {
        let swap = s[1][0].abs() > s[0][0].abs();
        let s = if swap { [s[1], s[0]] } else { s };
        let l = s[1][0] / s[0][0];
        Self {
            swap,
            l,
            u01: s[0][1],
            inv: [1.0 / s[0][0], 1.0 / (s[1][1] - l * s[0][1])],
        }
    }

    fn solve(&self, b: [f64; 2]) -> [f64; 2] {
        let [y0, y1] = if self.swap { [b[1], b[0]] } else { b };
        let y1 = y1 - self.l * y0;
        let x1 = y1 * self.inv[1];
        [(y0 - self.u01 * x1) * self.inv[0], x1]
    }
}

/// What a trial step to the end of its interval found.
struct Trial {
    u: [f64; 2],
    v: [f64; 2],
    a: [f64; 2],
}

impl ImpactPair {
    /// The pair of a model file laid out as `fixtures/ip_b1mm.json`: two DOFs, the driven
    /// gear's shaft first among the springs, one mesh, one constant load on the driver.
    #[must_use]
    pub fn from_model(model: &Value) -> Self {
        let n = |p: &str| number(model, p);
        Self {
            inertia: [n("/dofs/0/inertia"), n("/dofs/1/inertia")],
            radius: [n("/meshes/0/driver_radius"), n("/meshes/0/driven_radius")],
            mesh_stiffness: n("/meshes/0/stiffness"),
            mesh_damping: n("/meshes/0/damping"),
            half_clearance: 0.5 * n("/meshes/0/backlash"),
            alpha: n("/meshes/0/alpha"),
            shaft: [n("/springs/0/stiffness"), n("/springs/0/damping")],
            torque: n("/loads/0/signal/value"),
            scheme: Scheme::of(model),
        }
    }

    /// The mesh deflection `delta = r1 u1 - r2 u2` (eq. 8).
    fn delta(&self, u: &[f64; 2]) -> f64 {
        self.radius[0] * u[0] + -self.radius[1] * u[1]
    }

    /// Eq. 9 times the stiffness, plus the gated damping: the mesh force on a contact state.
    fn mesh_force(&self, regime: [bool; 2], d: f64, dd: f64) -> f64 {
        let gap = (1.0 - self.alpha) * self.half_clearance;
        let (shape, c) = match regime {
            [true, _] => (d - gap, self.mesh_damping),
            [false, true] => (d + gap, self.mesh_damping),
            [false, false] => (self.alpha * d, self.mesh_damping * self.alpha),
        };
        self.mesh_stiffness * shape + c * dd
    }

    /// `F - P(u, v)`, the unbalanced torques.
    fn unbalanced(&self, regime: [bool; 2], u: &[f64; 2], v: &[f64; 2]) -> [f64; 2] {
        let f = self.mesh_force(regime, self.delta(u), self.delta(v));
        let [k_s, c_s] = self.shaft;
        let p = [
            self.radius[0] * f,
            k_s * u[1] + c_s * v[1] + -self.radius[1] * f,
        ];
        [self.torque - p[0], -p[1]]
    }

    /// The effective matrix `M + gamma dt C + beta dt^2 K` of a contact state (eq. 6 times
    /// `beta dt^2`), factorized.
    fn factor(&self, regime: [bool; 2], dt: f64) -> Lu2 {
        let Scheme { gamma, beta } = self.scheme;
        let (cu, cv) = (beta * dt * dt, gamma * dt);
        let engaged = regime[0] || regime[1];
        let (slope, c) = if engaged || self.half_clearance == 0.0 {
            (1.0, self.mesh_damping)
        } else {
            (self.alpha, self.mesh_damping * self.alpha)
        };
        let t = cu * self.mesh_stiffness * 1.0 * slope + cv * c;
        let [k_s, c_s] = self.shaft;
        let [r1, r2] = [self.radius[0], -self.radius[1]];
        let shaft = cu * k_s + cv * c_s;
        Lu2::new([
            [self.inertia[0] + t * r1 * r1, t * r1 * r2],
            [t * r1 * r2, self.inertia[1] + shaft + t * r2 * r2],
        ])
    }

    /// The event functions `[delta - b, -delta - b]` and their rates.
    fn events(&self, u: &[f64; 2], v: &[f64; 2]) -> ([f64; 2], [f64; 2]) {
        let (d, dd) = (self.delta(u), self.delta(v));
        let b = self.half_clearance;
        ([d - b, -d - b], [dd, -dd])
    }

    /// The acceleration consistent with the forces on the state's regime.
    fn restart(&self, s: &mut PairState) {
        let r = self.unbalanced(s.regime, &s.u, &s.v);
        s.a = [
            r[0] * (1.0 / self.inertia[0]),
            r[1] * (1.0 / self.inertia[1]),
        ];
    }

    /// The state with angles `u0` and rates `v0` at `t0`, its regime from the signs of the
    /// events.
    #[must_use]
    pub fn start(&self, t0: f64, u0: [f64; 2], v0: [f64; 2]) -> PairState {
        let (g, _) = self.events(&u0, &v0);
        let mut s = PairState {
            t: t0,
            u: u0,
            v: v0,
            a: [0.0; 2],
            regime: [g[0] > 0.0, g[1] > 0.0],
        };
        self.restart(&mut s);
        s
    }

    /// [`ImpactPair::run`] from rest at the origin at time 0, as the fixtures start.
    #[must_use]
    pub fn run_from_rest(&self, dt: f64, steps: u64) -> (PairState, u64) {
        self.run(self.start(0.0, [0.0; 2], [0.0; 2]), dt, steps)
    }

    /// One Newmark step of `dt` on the state's regime (eqs. 3-7; one iteration solves a linear
    /// regime exactly).
    fn trial(&self, s: &PairState, dt: f64, lu: &Lu2) -> Trial {
        let Scheme { gamma, beta } = self.scheme;
        let (cu, cv) = (beta * dt * dt, gamma * dt);
        let mut u = [0.0; 2];
        let mut v = [0.0; 2];
        for i in 0..2 {
            v[i] = s.v[i] + (1.0 - gamma) * dt * s.a[i];
            u[i] = s.u[i] + dt * s.v[i] + (0.5 - beta) * dt * dt * s.a[i];
        }
        let da = lu.solve(self.unbalanced(s.regime, &u, &v));
        for i in 0..2 {
            v[i] += cv * da[i];
            u[i] += cu * da[i];
        }
        Trial { u, v, a: da }
    }

    /// Integrates `steps` steps of `dt` from `s`; returns the state at the end and the number
    /// of contact switches located.
    #[must_use]
    pub fn run(&self, mut s: PairState, dt: f64, steps: u64) -> (PairState, u64) {
        let t0 = s.t;
        // The grid step's factorizations, one per contact state, made at the first step of each
        // state and shared by the grid steps within 1e-12 of it (as the general stepper's
        // cache shares them: grid steps differ in their last bits).
        let mut grid: [Option<(f64, Lu2)>; 3] = [None; 3];
        let index = |r: [bool; 2]| match r {
            [true, _] => 0,
            [false, true] => 1,
            [false, false] => 2,
        };
        let mut switches_total = 0;
        let (mut g0, mut rate0) = self.events(&s.u, &s.v);
        for k in 1..=steps {
            let t1 = t0 + k as f64 * dt;
            let mut switches = 0;
            loop {
                let h = t1 - s.t;
                let slot = &mut grid[index(s.regime)];
                let lu = match slot {
                    Some((h0, lu)) if (h - *h0).abs() <= 0.5e-12 * h0.abs() => *lu,
                    _ if (h - dt).abs() <= 0.5e-12 * dt => {
                        slot.insert((h, self.factor(s.regime, h))).1
                    }
                    _ => self.factor(s.regime, h),
                };
                let tr = self.trial(&s, h, &lu);
                let (g1, rate1) = self.events(&tr.u, &tr.v);
                let checked = switches < MAX_SWITCHES_AT_ONCE;
                if checked && let Some(n) = self.land(&mut s, t1, [g0, rate0], g1, rate1) {
                    switches = if n.moved { 0 } else { switches + 1 };
                    switches_total += n.switched;
                    (g0, rate0) = self.events(&s.u, &s.v);
                    continue;
                }
                s = PairState {
                    t: t1,
                    u: tr.u,
                    v: tr.v,
                    a: tr.a,
                    regime: s.regime,
                };
                if !checked {
                    s.regime = [g1[0] > 0.0, g1[1] > 0.0];
                }
                (g0, rate0) = (g1, rate1);
                break;
            }
        }
        (s, switches_total)
    }

    /// With a trial step to `t1` in hand: when it leaves its regime (at its end, or inside it
    /// by the cubic interpolant of the event functions), commits a step to the crossing and
    /// switches there, or commits a probe that stayed inside; `None` when the trial stays.
    fn land(
        &self,
        s: &mut PairState,
        t1: f64,
        [g0, rate0]: [[f64; 2]; 2],
        mut g1: [f64; 2],
        rate1: [f64; 2],
    ) -> Option<Landing> {
        let t_before = s.t;
        let mismatch = |g: &[f64; 2], r: &[bool; 2]| (g[0] > 0.0) != r[0] || (g[1] > 0.0) != r[1];
        let mut span = t1 - s.t;
        let width = (EVENT_TOL * span).max(4.0 * f64::EPSILON * s.t.abs());
        // The trial to the end of the earliest bracket past a crossing, and its time.
        let mut kept: Option<(f64, Trial)> = None;
        let mut rates = true;
        if !mismatch(&g1, &s.regime) {
            let h = excursion(g0, rate0, g1, rate1, s.regime, span).filter(|h| *h > width)?;
            let dt = (s.t + h) - s.t;
            let probe = self.trial(s, dt, &self.factor(s.regime, dt));
            g1 = self.events(&probe.u, &probe.v).0;
            if !mismatch(&g1, &s.regime) {
                *s = PairState {
                    t: s.t + h,
                    u: probe.u,
                    v: probe.v,
                    a: probe.a,
                    regime: s.regime,
                };
                return Some(Landing {
                    moved: true,
                    switched: 0,
                });
            }
            kept = Some((s.t + h, probe));
            span = h;
            rates = false;
        }
        let first = self.earliest(
            s,
            [g0, rate0],
            (&mut g1, rate1),
            span,
            width,
            rates,
            &mut kept,
        );
        let g = if first > 0.0 {
            let t = s.t + first;
            let tr = match kept {
                Some((at, tr)) if at == t => tr,
                _ => {
                    let dt = t - s.t;
                    self.trial(s, dt, &self.factor(s.regime, dt))
                }
            };
            *s = PairState {
                t,
                u: tr.u,
                v: tr.v,
                a: tr.a,
                regime: s.regime,
            };
            self.events(&s.u, &s.v).0
        } else {
            g0
        };
        let mut switched = 0;
        for i in 0..2 {
            if (g[i] > 0.0) != s.regime[i] {
                s.regime[i] = !s.regime[i];
                switched += 1;
            }
        }
        self.restart(s);
        Some(Landing {
            moved: s.t != t_before,
            switched,
        })
    }

    /// The earliest crossing over the events that left their regime by `span` (`g1` there,
    /// then at the end of the earliest bracket), as a step from `s`, located to `width`; `0`
    /// when one is already past its flank at the start. With `rates`, a search over the whole
    /// span is aimed first at the crossing of the events' cubic Hermite interpolant. The trial
    /// to the bracket's end is kept in `kept`, with its time.
    #[allow(clippy::too_many_arguments)]
    fn earliest(
        &self,
        s: &PairState,
        [g0, rate0]: [[f64; 2]; 2],
        (g1, rate1): (&mut [f64; 2], [f64; 2]),
        span: f64,
        width: f64,
        rates: bool,
        kept: &mut Option<(f64, Trial)>,
    ) -> f64 {
        let mut first = span;
        for i in 0..2 {
            if (g1[i] > 0.0) == s.regime[i] {
                continue;
            }
            if (g0[i] > 0.0) == (g1[i] > 0.0) {
                first = 0.0;
                continue;
            }
            if first == 0.0 {
                continue;
            }
            let mut search = Search::new(first, g0[i], g1[i], width);
            if rates && first == span {
                let c = crossing::hermite(g0[i], span * rate0[i], g1[i], span * rate1[i]);
                if let Some((x, slope)) = crossing::first_root(&c) {
                    search.aim(x * span, slope / span);
                }
            }
            for _ in 0..200 {
                let Some(h) = search.next() else { break };
                let dt = (s.t + h) - s.t;
                let tr = self.trial(s, dt, &self.factor(s.regime, dt));
                let g = self.events(&tr.u, &tr.v).0;
                if search.update(h, g[i]) {
                    *g1 = g;
                    *kept = Some((s.t + h, tr));
                }
            }
            first = first.min(search.hi);
        }
        first
    }
}

/// What a landing did: whether the state moved in time, and how many flanks switched.
struct Landing {
    moved: bool,
    switched: u64,
}

/// The step length at which the cubic Hermite interpolant of an event function over the step
/// (values and rates at both ends) is farthest across zero, for the earliest event whose ends
/// stay in the regime.
fn excursion(
    g0: [f64; 2],
    rate0: [f64; 2],
    g1: [f64; 2],
    rate1: [f64; 2],
    regime: [bool; 2],
    span: f64,
) -> Option<f64> {
    let mut first: Option<f64> = None;
    for i in 0..2 {
        let (p0, d0, p1, d1) = (g0[i], span * rate0[i], g1[i], span * rate1[i]);
        if hermite_stays(p0, d0, p1, d1, regime[i]) {
            continue;
        }
        let c = crossing::hermite(p0, d0, p1, d1);
        if let Some(theta) = crossing::stationary_points(&c)
            .into_iter()
            .find(|x| *x > 0.0 && *x < 1.0 && (crossing::at(&c, *x) > 0.0) != regime[i])
        {
            first = Some(first.map_or(theta, |f| f.min(theta)));
        }
    }
    first.map(|theta| theta * span)
}

/// Whether the cubic Hermite interpolant with end values `p0`, `p1` and end slopes `d0`, `d1`
/// certainly stays on the `active` side of zero over `[0, 1]`: it lies within
/// `4/27 (|d0| + |d1|)` of the values' range, since the value basis functions are a partition
/// of unity on `[0, 1]` and the slope basis functions are bounded by 4/27 there.
fn hermite_stays(p0: f64, d0: f64, p1: f64, d1: f64, active: bool) -> bool {
    let reach = 0.15 * (d0.abs() + d1.abs()) + 1e-12 * (p0.abs() + p1.abs());
    if active {
        p0.min(p1) > reach
    } else {
        p0.max(p1) < -reach
    }
}
