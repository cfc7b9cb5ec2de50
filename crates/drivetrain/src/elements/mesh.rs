//! Gear meshes with backlash: seed eq. 8 for the deflection along the line of action, eq. 9
//! for the force, with the damping gated to contact; optionally a stiffness that varies with
//! time or with the driver's angle, a transmission error, and flanks that never pull.

use nonlin::{Backlash, Contact};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::periodic::Periodic;
use super::{Assembly, Coordinate, Element, Local, Record, Traits};
use crate::Issue;
use crate::columns::Quantity;
use crate::model::parameters::Gather;
use crate::validate::{Checker, Dofs, Site, fmt_num};

/// A gear mesh: relative displacement along the line of action
/// `delta = driver_radius u_driver - driven_radius u_driven` (seed eq. 8), force
/// `stiffness f(delta) + damping g delta'` with `f` of eq. 9 and `g = 1` in contact, `alpha`
/// inside the clearance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    /// Unique name.
    pub name: String,
    /// Driving gear's DOF (not ground).
    pub driver: String,
    /// Driven gear's DOF (not ground).
    pub driven: String,
    /// Driver base radius (m), > 0.
    pub driver_radius: f64,
    /// Driven base radius (m), > 0.
    pub driven_radius: f64,
    /// Mesh stiffness along the line of action (N/m), > 0.
    pub stiffness: f64,
    /// Mesh damping along the line of action (N s/m), >= 0 (default: 0).
    #[serde(default)]
    pub damping: f64,
    /// Total free play along the line of action (m), >= 0; eq. 9's half-clearance is
    /// `b = backlash / 2`.
    pub backlash: f64,
    /// Stiffness (and damping) ratio inside the clearance, in [0, 1] (default: 0).
    #[serde(default)]
    pub alpha: f64,
    /// How the flanks push (default: `gated`).
    #[serde(default, skip_serializing_if = "is_default")]
    pub contact_law: ContactLaw,
    /// The coefficient of restitution in (0, 1], with `contact_law = "restitution"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// The stiffness's variation, relative: `stiffness (1 + sum a cos(...))` (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_variation: Option<crate::Periodic>,
    /// The transmission error `e` (m): the mesh acts on `delta - e` (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transmission_error: Option<crate::Periodic>,
}

fn is_default<T: Default + PartialEq>(x: &T) -> bool {
    *x == T::default()
}

/// How a mesh's flanks push.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum ContactLaw {
    /// Eq. 9 with the damping gated to contact: a flank may pull while its damper does.
    #[default]
    Gated,
    /// As `gated`, but the contact force is clipped at zero: a flank lets go where its force
    /// would turn to a pull.
    NoTension,
    /// `no_tension` with the damping set from the mesh's `restitution`.
    Restitution,
}

impl ContactLaw {
    /// The name as written in the model file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Gated => "gated",
            Self::NoTension => "no_tension",
            Self::Restitution => "restitution",
        }
    }
}

/// The mesh's columns: deflection, contact state, force.
pub const MESH: [Quantity; 3] = [
    Quantity::real("delta", "m"),
    Quantity::integer("contact", "-1 / 0 / +1"),
    Quantity::real("force", "N"),
];

/// The columns of a mesh with a transmission error: the mesh's, then the error `e` (m) that
/// its flanks act against (`delta - e` is what eq. 9 sees).
pub const MESH_TE: [Quantity; 4] = [
    MESH[0],
    MESH[1],
    MESH[2],
    Quantity::real("transmission_error", "m"),
];

impl Record for Mesh {
    type Element = MeshElement;
    const SECTION: &'static str = "meshes";

    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, i: usize, c: &mut Checker, dofs: &Dofs<'_>) {
        let p = Site(Self::SECTION, i, "");
        c.dof_ref(|| format!("{p}.driver"), &self.driver, dofs, false);
        c.dof_ref(|| format!("{p}.driven"), &self.driven, dofs, false);
        if self.driver == self.driven {
            c.push(
                format!("{p}.driven"),
                format!("a DOF other than driver = {:?}", self.driver),
                format!("{:?}", self.driven),
            );
        }
        c.positive(|| format!("{p}.driver_radius"), self.driver_radius);
        c.positive(|| format!("{p}.driven_radius"), self.driven_radius);
        c.positive(|| format!("{p}.stiffness"), self.stiffness);
        c.non_negative(|| format!("{p}.damping"), self.damping);
        c.non_negative(|| format!("{p}.backlash"), self.backlash);
        if Backlash::new(0.0, self.alpha).is_err() {
            c.push(
                format!("{p}.alpha"),
                "a ratio in [0, 1]",
                fmt_num(self.alpha),
            );
        }
        self.check_contact_law(&p, c);
        if let Some(v) = &self.stiffness_variation {
            let path = format!("{p}.stiffness_variation");
            c.periodic(&path, v);
            let sum: f64 = v.harmonics.iter().map(|h| h.amplitude.abs()).sum();
            if sum.is_finite() && sum >= 1.0 {
                c.push(
                    format!("{path}.harmonics"),
                    "relative amplitudes whose magnitudes sum to less than 1 (so that the stiffness stays positive)",
                    format!("a sum of {}", fmt_num(sum)),
                );
            }
        }
        if let Some(e) = &self.transmission_error {
            c.periodic(&format!("{p}.transmission_error"), e);
        }
    }

    fn element(&self, i: usize, at: &Assembly<'_>) -> Result<MeshElement, Issue> {
        let law = Backlash::new(0.5 * self.backlash, self.alpha).map_err(|e| Issue {
            path: format!("{}[{i}]", Self::SECTION),
            expected: "a valid backlash law".into(),
            found: e.to_string(),
        })?;
        let (driver, driven) = (at.dof(&self.driver), at.dof(&self.driven));
        let damping = match (self.contact_law, self.restitution) {
            // The damping ratio of an isolated impact of the two gears on the mesh
            // stiffness, through their effective mass along the line of action.
            (ContactLaw::Restitution, Some(e)) => {
                let inertia = |i: usize| at.model.dofs[i].inertia;
                let m_eff = 1.0
                    / (self.driver_radius.powi(2) / inertia(driver)
                        + self.driven_radius.powi(2) / inertia(driven));
                let zeta = nonlin::damping_ratio(e).unwrap_or(0.0);
                2.0 * zeta * (self.stiffness * m_eff).sqrt()
            }
            _ => self.damping,
        };
        let mut mesh = MeshElement::new(
            (driver, self.driver_radius),
            (driven, self.driven_radius),
            self.stiffness,
            damping,
            law,
        );
        mesh.no_tension = self.contact_law != ContactLaw::Gated;
        mesh.variation = self.stiffness_variation.as_ref().map(Periodic::new);
        mesh.error = self.transmission_error.as_ref().map(Periodic::new);
        mesh.restitution = self
            .restitution
            .filter(|_| self.contact_law == ContactLaw::Restitution);
        Ok(mesh)
    }

    fn parameters(&self, p: &mut Gather<'_>) {
        p.add(
            "driver_radius",
            self.driver_radius,
            "m",
            "driver's base radius",
        );
        p.add(
            "driven_radius",
            self.driven_radius,
            "m",
            "driven gear's base radius",
        );
        p.add("stiffness", self.stiffness, "N/m", "mesh stiffness");
        p.add("damping", self.damping, "N.s/m", "mesh damping");
        p.add(
            "backlash",
            self.backlash,
            "m",
            "backlash (full clearance 2b)",
        );
        p.add(
            "alpha",
            self.alpha,
            "1",
            "stiffness ratio inside the clearance",
        );
        p.some(
            "restitution",
            self.restitution,
            "1",
            "coefficient of restitution of the contact",
        );
        if let Some(v) = &self.stiffness_variation {
            v.parameters(
                &mut p.inner("stiffness_variation"),
                "1",
                "relative stiffness variation",
            );
        }
        if let Some(e) = &self.transmission_error {
            e.parameters(
                &mut p.inner("transmission_error"),
                "m",
                "transmission error",
            );
        }
    }
}

impl Mesh {
    /// The contact law with its restitution: required with the `restitution` law (which sets
    /// the damping), refused with the others.
    fn check_contact_law(&self, p: &Site, c: &mut Checker) {
        match (self.contact_law, self.restitution) {
            (ContactLaw::Restitution, None) => c.push(
                format!("{p}.restitution"),
                "a coefficient of restitution in (0, 1], required with contact_law \"restitution\"",
                "nothing",
            ),
            (ContactLaw::Restitution, Some(e)) => {
                if !(e > 0.0 && e <= 1.0) {
                    c.push(
                        format!("{p}.restitution"),
                        "a coefficient of restitution in (0, 1]",
                        fmt_num(e),
                    );
                }
                if self.damping != 0.0 {
                    c.push(
                        format!("{p}.damping"),
                        "no damping with contact_law \"restitution\" (it is set from restitution)",
                        fmt_num(self.damping),
                    );
                }
            }
            (law, Some(e)) => c.push(
                format!("{p}.restitution"),
                format!(
                    "no restitution with contact_law {:?} (it belongs to contact_law \"restitution\")",
                    law.name()
                ),
                fmt_num(e),
            ),
            (_, None) => {}
        }
    }
}

/// A gear mesh between two DOFs: deflection along the line of action
/// `delta = r_driver u_driver - r_driven u_driven` (eq. 8), acting on `d = delta - e` with the
/// transmission error `e` (0 without one): force `F = k s f(d) + c g d'` with `f` of eq. 9,
/// `s = 1 + sum a cos(...)` the stiffness variation (1 without one) and `g = 1` in contact,
/// `alpha` inside the clearance. The driver feels `-r_driver F` as a load, the driven
/// `+r_driven F`.
#[derive(Clone, Debug)]
pub struct MeshElement {
    pub(crate) at: Coordinate,
    /// Mean stiffness along the line of action (N/m).
    pub(crate) stiffness: f64,
    /// Damping along the line of action (N s/m).
    pub(crate) damping: f64,
    pub(crate) law: Backlash,
    /// Whether a flank lets go where its contact force would turn to a pull (the `no_tension`
    /// and `restitution` laws).
    pub(crate) no_tension: bool,
    /// The relative stiffness variation `s - 1`.
    pub(crate) variation: Option<Periodic>,
    /// The transmission error `e` (m).
    pub(crate) error: Option<Periodic>,
    /// The coefficient of restitution its damping was derived from (the `restitution` law).
    pub(crate) restitution: Option<f64>,
}

/// The state of one mesh at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshReading {
    /// Relative displacement along the line of action (m), seed eq. 8.
    pub delta: f64,
    /// Its rate (m/s).
    pub delta_dot: f64,
    /// Contact state of eq. 9's classifier.
    pub contact: Contact,
    /// Mesh force along the line of action (N), positive when the drive flank pushes.
    pub force: f64,
}

impl MeshElement {
    /// A mesh between `driver` and `driven` with their base radii (m), with the gated contact
    /// law and neither stiffness variation nor transmission error.
    #[must_use]
    pub fn new(
        (driver, driver_radius): (usize, f64),
        (driven, driven_radius): (usize, f64),
        stiffness: f64,
        damping: f64,
        law: Backlash,
    ) -> Self {
        Self {
            at: Coordinate::new(
                [Some(driver), Some(driven)],
                [driver_radius, -driven_radius],
            ),
            stiffness,
            damping,
            law,
            no_tension: false,
            variation: None,
            error: None,
            restitution: None,
        }
    }

    /// Whether eq. 9 has kinks: a clearance with less stiffness inside it than outside.
    fn switches(&self) -> bool {
        self.law.half_clearance() > 0.0 && self.law.alpha() < 1.0
    }

    /// The driver's and the driven gear's DOF and base radius (m).
    #[must_use]
    pub fn gears(&self) -> [(usize, f64); 2] {
        let [Some(i), Some(j)] = self.at.dofs() else {
            unreachable!("a mesh joins two DOFs");
        };
        [(i, self.at.gains[0]), (j, -self.at.gains[1])]
    }

    /// The half-clearance `b` (m).
    #[must_use]
    pub fn half_clearance(&self) -> f64 {
        self.law.half_clearance()
    }

    /// The contact state on the element's regime, or from `d = delta - e` when it has no
    /// events or no regime is given.
    #[must_use]
    pub fn contact(&self, regime: &[bool], d: f64) -> Contact {
        match regime {
            [drive, back] => {
                if *drive {
                    Contact::Positive
                } else if *back {
                    Contact::Negative
                } else {
                    Contact::Free
                }
            }
            _ => self.law.contact(d),
        }
    }

    /// Whether the mesh transmits nothing on `regime`, its own events' branches: both flanks
    /// open, inside a clearance with `alpha = 0`, where neither eq. 9's clearance branch
    /// `alpha k delta` nor the damping `alpha c delta'` pushes. An empty regime (a state that
    /// follows the signs of the event functions) says nothing.
    #[must_use]
    pub fn quiet_on(&self, regime: &[bool]) -> bool {
        self.law.alpha() == 0.0
            && self.law.half_clearance() > 0.0
            && matches!(regime, [false, false])
    }

    /// The damping coefficient on a contact state (N s/m): full in contact, with the ratio
    /// alpha inside the clearance; without a clearance the mesh is a linear spring-damper
    /// (full at `delta = 0` too).
    fn damping_in(&self, contact: Contact) -> f64 {
        if contact.is_engaged() || self.law.half_clearance() == 0.0 {
            self.damping
        } else {
            self.damping * self.law.alpha()
        }
    }

    /// The stiffness factor `s` at `at`.
    #[inline]
    fn factor(&self, at: &Local<'_>) -> f64 {
        self.variation
            .as_ref()
            .map_or(1.0, |p| 1.0 + p.value(at.t, at.angle))
    }

    /// `d = delta - e` and `d' = delta' - e'` at `at`.
    #[inline]
    fn relative(&self, at: &Local<'_>, x: f64, xd: f64) -> (f64, f64) {
        match &self.error {
            None => (x, xd),
            Some(e) => (
                x - e.value(at.t, at.angle),
                xd - e.rate(at.t, at.angle, at.angle_rate),
            ),
        }
    }

    /// The time constant `tau = c / (k s)` of a flank that never pulls (zero for one that may,
    /// whose functions do not use it).
    #[inline]
    fn tau(&self, at: &Local<'_>) -> f64 {
        if self.no_tension {
            self.damping / (self.stiffness * self.factor(at))
        } else {
            0.0
        }
    }

    /// The flank functions at the relative deflection `d` and its rate `dd`, with the
    /// no-tension time constant `tau` ([`Element::events`]).
    #[inline]
    fn flanks(&self, tau: f64, d: f64, dd: f64, g: &mut [f64]) {
        let b = self.law.half_clearance();
        g[0] = d - b;
        g[1] = -d - b;
        if self.no_tension {
            g[0] += (tau * dd).min(0.0);
            g[1] += (-tau * dd).min(0.0);
        }
    }

    /// The flank functions' rates at the relative rate `dd` with the coordinate's
    /// acceleration `xdd` ([`Element::event_rates`]). The error's second derivative is left
    /// out of a no-tension flank's: the rates only steer the search for a crossing inside a
    /// step, which the functions themselves confirm.
    #[inline]
    fn flank_rates(tau: f64, dd: f64, xdd: f64, g_rate: &mut [f64]) {
        g_rate[0] = dd;
        g_rate[1] = -dd;
        if tau * dd < 0.0 {
            g_rate[0] += tau * xdd;
        } else if tau * dd > 0.0 {
            g_rate[1] -= tau * xdd;
        }
    }

    /// The force on a contact state (eq. 9's branch) at `d`, `d'`, whatever `d` says.
    #[inline]
    fn force_in(&self, at: &Local<'_>, contact: Contact, d: f64, dd: f64) -> f64 {
        self.stiffness * self.factor(at) * self.law.force_in(contact, d)
            + self.damping_in(contact) * dd
    }

    /// The potential's shape on a contact state at `d`: eq. 9's, or the clearance branch's
    /// `alpha d^2 / 2` alone for a no-tension flank that let go beyond `b`.
    fn shape(&self, contact: Contact, d: f64) -> f64 {
        if self.no_tension && contact == Contact::Free {
            0.5 * self.law.alpha() * d * d
        } else {
            self.law.potential(d)
        }
    }

    /// The reading at `u`, `v` on the element's regime (`at.regime`; from `d` when empty).
    #[must_use]
    pub fn read(&self, at: &Local<'_>, u: &[f64], v: &[f64]) -> MeshReading {
        let (delta, delta_dot) = (self.at.of(u), self.at.of(v));
        let (d, dd) = self.relative(at, delta, delta_dot);
        let contact = self.contact(at.regime, d);
        MeshReading {
            delta,
            delta_dot,
            contact,
            force: self.force_in(at, contact, d, dd),
        }
    }
}

impl Element for MeshElement {
    /// Memoryless; with the `restitution` law, its damping derived from the coefficient.
    fn traits(&self) -> Traits {
        Traits {
            memory: false,
            restitution: self.restitution.is_some(),
        }
    }

    fn coordinate(&self) -> &Coordinate {
        &self.at
    }

    #[inline]
    fn force(&self, at: &Local<'_>, x: f64, xd: f64) -> f64 {
        let (d, dd) = self.relative(at, x, xd);
        self.force_in(at, self.contact(at.regime, d), d, dd)
    }

    /// The tangent along `delta`. With a stiffness or error periodic in the driver's angle,
    /// the force also depends on that angle alone; that small coupling (relative size
    /// `z dk/k delta / r` or `z e / r`) is left out, and Newton converges on the exact force
    /// with a slightly inexact matrix.
    #[inline]
    fn tangent(&self, at: &Local<'_>, x: f64, _xd: f64, cu: f64, cv: f64) -> f64 {
        let (d, _) = self.relative(at, x, 0.0);
        let contact = self.contact(at.regime, d);
        cu * self.stiffness * self.factor(at) * self.law.slope_in(contact)
            + cv * self.damping_in(contact)
    }

    #[inline]
    fn damping_force(&self, at: &Local<'_>, x: f64, xd: f64) -> f64 {
        let (d, dd) = self.relative(at, x, xd);
        self.damping_in(self.contact(at.regime, d)) * dd
    }

    fn undamped(&self) -> bool {
        self.damping == 0.0
    }

    fn idle_at(&self, at: &Local<'_>) -> bool {
        self.quiet_on(at.regime)
    }

    /// `k s` times the piecewise-quadratic potential of eq. 9 at `d`
    /// ([`nonlin::Backlash::potential`]). A flank that let go beyond `b` (no tension) holds
    /// the clearance branch's `alpha d^2 / 2` only: the contact spring's `(1 - alpha) (d - b)^2
    /// / 2` left with the contact (the energy account keeps that loss in its residual).
    #[inline]
    fn potential(&self, at: &Local<'_>, x: f64) -> f64 {
        let (d, _) = self.relative(at, x, 0.0);
        self.stiffness * self.factor(at) * self.shape(self.contact(at.regime, d), d)
    }

    /// `dV/dt` at constant `delta`: `k s' Phi(d) - F_el e'`, with `Phi` the potential's shape
    /// and `F_el = k s f(d)` the elastic force (the excitation's rates through the driver's
    /// angle when it is periodic in it).
    fn excitation_power(&self, at: &Local<'_>, x: f64, _xd: f64) -> f64 {
        let (d, _) = self.relative(at, x, 0.0);
        let contact = self.contact(at.regime, d);
        let rate = |p: &Option<Periodic>| {
            p.as_ref()
                .map_or(0.0, |p| p.rate(at.t, at.angle, at.angle_rate))
        };
        let (ds, de) = (rate(&self.variation), rate(&self.error));
        let stored = if ds == 0.0 {
            0.0
        } else {
            self.stiffness * ds * self.shape(contact, d)
        };
        stored - self.stiffness * self.factor(at) * self.law.force_in(contact, d) * de
    }

    fn excited(&self) -> bool {
        self.variation.is_some() || self.error.is_some()
    }

    /// Within a regime the tangent is constant unless the stiffness varies or the
    /// transmission error follows the driver's angle (a time-periodic error only shifts the
    /// force).
    fn linear_in_regime(&self) -> bool {
        self.variation.is_none() && self.error.as_ref().is_none_or(|e| !e.in_angle())
    }

    /// Two for a mesh with a clearance: `d - b` (drive flank engaged where > 0) and
    /// `-d - b` (back flank engaged where > 0), the branches of eq. 9's classifier.
    fn event_count(&self) -> usize {
        if self.switches() { 2 } else { 0 }
    }

    /// The flank functions `d - b` and `-d - b`. A flank that never pulls lets go where its
    /// contact force `k s (1 - alpha) (d - b) + c (1 - alpha) d'` falls to zero, before `d`
    /// is back at `b` when it withdraws: its function is `d - b + min(0, tau d')` with
    /// `tau = c / (k s)`, which is `d - b` while it approaches and the contact force over
    /// `k s (1 - alpha)` while it withdraws.
    #[inline]
    fn events(&self, at: &Local<'_>, x: f64, xd: f64, g: &mut [f64]) {
        let (d, dd) = self.relative(at, x, xd);
        self.flanks(self.tau(at), d, dd, g);
    }

    #[inline]
    fn event_rates(&self, at: &Local<'_>, x: f64, xd: f64, xdd: f64, g_rate: &mut [f64]) {
        let (_, dd) = self.relative(at, x, xd);
        Self::flank_rates(self.tau(at), dd, xdd, g_rate);
    }

    #[inline]
    fn events_and_rates(
        &self,
        at: &Local<'_>,
        (x, xd, xdd): (f64, f64, f64),
        g: &mut [f64],
        g_rate: &mut [f64],
    ) {
        let (d, dd) = self.relative(at, x, xd);
        let tau = self.tau(at);
        self.flanks(tau, d, dd, g);
        Self::flank_rates(tau, dd, xdd, g_rate);
    }

    fn reads_angle(&self) -> bool {
        [&self.variation, &self.error]
            .into_iter()
            .any(|p| p.as_ref().is_some_and(Periodic::in_angle))
    }

    /// The drive flank engaged.
    fn stiffest(&self, regime: &mut [bool]) {
        if let [drive, _] = regime {
            *drive = true;
        }
    }

    fn quantities(&self) -> &'static [Quantity] {
        if self.error.is_some() {
            &MESH_TE
        } else {
            &MESH
        }
    }

    fn values(&self, at: &Local<'_>, x: f64, xd: f64, out: &mut dyn FnMut(f64)) {
        let (d, dd) = self.relative(at, x, xd);
        let contact = self.contact(at.regime, d);
        out(x);
        out(f64::from(contact.as_i8()));
        out(self.force_in(at, contact, d, dd));
        if self.error.is_some() {
            out(x - d);
        }
    }
}
