//! A validated model assembled into the system `M u'' + P(u', u) = F(t)` the integrator solves.

use faer::MatMut;
use integrator::{Residual, Stepper};
use nonlin::{Backlash, Contact, CubicSpring};

use crate::{Issue, Model, Signal};

/// Up to this many DOFs [`Drivetrain::max_frequency`] solves the eigenproblem; above it, it
/// bounds the frequency.
pub const EXACT_FREQUENCY_DOFS: usize = 500;

/// A spring-damper between two nodes (`None` is ground).
#[derive(Clone, Debug)]
struct SpringElement {
    from: Option<usize>,
    to: Option<usize>,
    law: CubicSpring,
    damping: f64,
}

/// A gear mesh between two DOFs.
#[derive(Clone, Debug)]
struct MeshElement {
    driver: usize,
    driven: usize,
    driver_radius: f64,
    driven_radius: f64,
    stiffness: f64,
    damping: f64,
    law: Backlash,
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
    /// Whether eq. 9 has kinks: a clearance with less stiffness inside it than outside.
    fn switches(&self) -> bool {
        self.law.half_clearance() > 0.0 && self.law.alpha() < 1.0
    }

    fn delta(&self, u: &[f64]) -> f64 {
        self.driver_radius * u[self.driver] - self.driven_radius * u[self.driven]
    }

    fn delta_dot(&self, v: &[f64]) -> f64 {
        self.driver_radius * v[self.driver] - self.driven_radius * v[self.driven]
    }

    /// The damping coefficient on a contact state (N s/m): full in contact, with the ratio
    /// alpha inside the clearance.
    fn damping_in(&self, contact: Contact) -> f64 {
        if contact.is_engaged() {
            self.damping
        } else {
            self.damping * self.law.alpha()
        }
    }

    /// The reading on the given contact state (eq. 9's branch), whatever delta says.
    fn read_in(&self, contact: Contact, u: &[f64], v: &[f64]) -> MeshReading {
        let delta = self.delta(u);
        let delta_dot = self.delta_dot(v);
        let force = self.stiffness * self.law.force_in(contact, delta)
            + self.damping_in(contact) * delta_dot;
        MeshReading {
            delta,
            delta_dot,
            contact,
            force,
        }
    }
}

/// A drivetrain ready to integrate: diagonal inertias, spring-dampers (linear or cubic) and
/// backlash meshes, and the loads.
///
/// With `x = u_from - u_to`, a spring adds `k x + cubic x^3 + c x'` to `P_from` and subtracts it
/// from `P_to`. A mesh with force `F = k f(delta) + c g delta'` (eqs. 8-9) adds
/// `driver_radius F` to `P_driver` and `-driven_radius F` to `P_driven`, so that
/// `P = F grad(delta)`: the driver feels `-driver_radius F` as a load, the driven
/// `+driven_radius F`.
#[derive(Clone, Debug)]
pub struct Drivetrain {
    dof_names: Vec<String>,
    inertia: Vec<f64>,
    springs: Vec<SpringElement>,
    mesh_names: Vec<String>,
    meshes: Vec<MeshElement>,
    /// For each mesh with a clearance, the index of its first event function.
    event_base: Vec<Option<usize>>,
    loads: Vec<(usize, Signal)>,
}

impl Drivetrain {
    /// Assembles a model.
    ///
    /// # Errors
    /// The model's validation issues ([`Model::validate`]).
    pub fn new(model: &Model) -> Result<Self, Vec<Issue>> {
        model.validate()?;
        let node = |name: &str| model.dof_index(name);
        // Validation has resolved every DOF reference; ground maps to None.
        let dof = |name: &str| node(name).unwrap_or(usize::MAX);
        let springs = model
            .springs
            .iter()
            .map(|s| SpringElement {
                from: node(&s.from),
                to: node(&s.to),
                law: CubicSpring {
                    k: s.stiffness,
                    alpha: s.cubic,
                },
                damping: s.damping,
            })
            .collect();
        let mut meshes = Vec::with_capacity(model.meshes.len());
        for (i, m) in model.meshes.iter().enumerate() {
            let law = Backlash::new(0.5 * m.backlash, m.alpha).map_err(|e| {
                vec![Issue {
                    path: format!("meshes[{i}]"),
                    expected: "a valid backlash law".into(),
                    found: e.to_string(),
                }]
            })?;
            meshes.push(MeshElement {
                driver: dof(&m.driver),
                driven: dof(&m.driven),
                driver_radius: m.driver_radius,
                driven_radius: m.driven_radius,
                stiffness: m.stiffness,
                damping: m.damping,
                law,
            });
        }
        let mut next = 0;
        let event_base = meshes
            .iter()
            .map(|m| {
                m.switches().then(|| {
                    next += 2;
                    next - 2
                })
            })
            .collect();
        Ok(Self {
            event_base,
            dof_names: model.dofs.iter().map(|d| d.name.clone()).collect(),
            inertia: model.dofs.iter().map(|d| d.inertia).collect(),
            springs,
            mesh_names: model.meshes.iter().map(|m| m.name.clone()).collect(),
            meshes,
            loads: model
                .loads
                .iter()
                .map(|l| (dof(&l.dof), l.signal.clone()))
                .collect(),
        })
    }

    /// A stepper at the model's initial state with its solver options (scheme, Newton, event
    /// location), starting at t = 0.
    ///
    /// # Errors
    /// As [`Stepper::new`].
    pub fn stepper(&self, model: &Model) -> Result<Stepper<&Self>, integrator::Error> {
        let (u0, v0) = model.initial_state();
        let mut stepper = Stepper::new(
            self,
            model.solver.newmark(),
            model.solver.newton(),
            0.0,
            &u0,
            &v0,
        )?;
        stepper.set_events(model.solver.events())?;
        Ok(stepper)
    }

    /// DOF names, in model order.
    #[must_use]
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// Mesh names, in model order.
    #[must_use]
    pub fn mesh_names(&self) -> &[String] {
        &self.mesh_names
    }

    /// The state of mesh `m` at displacements `u` and velocities `v`, its contact state from
    /// the sign of `|delta| - b`.
    ///
    /// # Panics
    /// If `m` is not a mesh index or the vectors are too short.
    #[must_use]
    pub fn mesh(&self, m: usize, u: &[f64], v: &[f64]) -> MeshReading {
        let e = &self.meshes[m];
        e.read_in(e.law.contact(e.delta(u)), u, v)
    }

    /// The state of mesh `m` on the integrator's regime (`State::regime`): at a located event
    /// the contact state is the one switched to, whatever round-off says of `|delta| - b`.
    /// Without a regime (an empty slice) it is [`Self::mesh`].
    ///
    /// # Panics
    /// As [`Self::mesh`].
    #[must_use]
    pub fn mesh_in(&self, m: usize, regime: &[bool], u: &[f64], v: &[f64]) -> MeshReading {
        self.meshes[m].read_in(self.contact(m, regime, u), u, v)
    }

    /// Mesh `m`'s contact state on a regime, or from its delta.
    fn contact(&self, m: usize, regime: &[bool], u: &[f64]) -> Contact {
        match self.event_base[m] {
            Some(e) if e + 1 < regime.len() => {
                if regime[e] {
                    Contact::Positive
                } else if regime[e + 1] {
                    Contact::Negative
                } else {
                    Contact::Free
                }
            }
            _ => {
                let mesh = &self.meshes[m];
                mesh.law.contact(mesh.delta(u))
            }
        }
    }

    /// The mesh and flank of event function `event` ([`Residual::events`]): events come in
    /// pairs, drive flank (`Contact::Positive`) then back flank, for each mesh with a clearance.
    #[must_use]
    pub fn event_owner(&self, event: usize) -> Option<(usize, Contact)> {
        let (m, _) = self
            .meshes
            .iter()
            .enumerate()
            .filter(|(_, m)| m.switches())
            .nth(event / 2)?;
        Some((
            m,
            if event.is_multiple_of(2) {
                Contact::Positive
            } else {
                Contact::Negative
            },
        ))
    }

    /// Kinetic energy `v^T M v / 2` (J).
    #[must_use]
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        0.5 * self
            .inertia
            .iter()
            .zip(v)
            .map(|(j, v)| j * v * v)
            .sum::<f64>()
    }

    /// Elastic energy (J): each spring's `k x^2 / 2 + cubic x^4 / 4` and each mesh's
    /// `stiffness` times the piecewise-quadratic potential of eq. 9
    /// ([`nonlin::Backlash::potential`]), a function of the displacements alone.
    #[must_use]
    pub fn elastic_energy(&self, u: &[f64]) -> f64 {
        let springs: f64 = self
            .springs
            .iter()
            .map(|s| s.law.potential(at(u, s.from) - at(u, s.to)))
            .sum();
        let meshes: f64 = self
            .meshes
            .iter()
            .map(|m| m.stiffness * m.law.potential(m.delta(u)))
            .sum();
        springs + meshes
    }

    /// The dampers' share of the internal force `P` on a regime (empty: the contact states
    /// from the displacements), written into `p`: `c x'` per spring and `c g delta'` per mesh,
    /// distributed as in [`Residual::internal_force`].
    ///
    /// # Panics
    /// If the slices are shorter than [`Residual::dim`].
    pub fn damping_force_in(&self, regime: &[bool], u: &[f64], v: &[f64], p: &mut [f64]) {
        self.distribute(
            p,
            |s| s.damping * (at(v, s.from) - at(v, s.to)),
            |k, m| m.damping_in(self.contact(k, regime, u)) * m.delta_dot(v),
        );
    }

    /// Writes into `p` the generalized forces of a force per spring (along `x = u_from - u_to`)
    /// and per mesh (along its line of action): `+f` on `from` and `-f` on `to`,
    /// `driver_radius F` on the driver and `-driven_radius F` on the driven gear.
    fn distribute(
        &self,
        p: &mut [f64],
        spring: impl Fn(&SpringElement) -> f64,
        mesh: impl Fn(usize, &MeshElement) -> f64,
    ) {
        p.fill(0.0);
        for s in &self.springs {
            let f = spring(s);
            if let Some(i) = s.from {
                p[i] += f;
            }
            if let Some(j) = s.to {
                p[j] -= f;
            }
        }
        for (k, m) in self.meshes.iter().enumerate() {
            let f = mesh(k, m);
            p[m.driver] += m.driver_radius * f;
            p[m.driven] -= m.driven_radius * f;
        }
    }

    /// The highest natural frequency (rad/s) with every mesh in contact, the stiffest state, and
    /// whether it is exact: for up to [`EXACT_FREQUENCY_DOFS`] DOFs the eigenvalue
    /// ([`integrator::max_frequency`] of `M` and the tangent stiffness at `u = 0`), for more
    /// Gershgorin's bound `omega_max^2 <= max_i sum_j |K_ij| / M_ii` (Golub & Van Loan,
    /// Matrix Computations, 4th ed., thm. 7.2.1, on `M^-1 K` with `M` diagonal), which needs no
    /// dense matrix and errs on the safe side. A cubic spring counts with its linear stiffness,
    /// so a hardening one raises the figure with amplitude. `None` if the eigen-solver fails.
    #[must_use]
    pub fn max_frequency(&self) -> Option<(f64, bool)> {
        let n = self.dim();
        // The drive flank engaged on every mesh that switches: slope 1 everywhere.
        let regime: Vec<bool> = (0..self.event_count()).map(|e| e % 2 == 0).collect();
        let zero = vec![0.0; n];
        if n <= EXACT_FREQUENCY_DOFS {
            let mut m = faer::Mat::zeros(n, n);
            self.mass(m.as_mut());
            let mut k = faer::Mat::zeros(n, n);
            self.add_tangent_in(&regime, &zero, &zero, 1.0, 0.0, k.as_mut());
            return integrator::max_frequency(m.as_ref(), k.as_ref()).map(|w| (w, true));
        }
        let mut rows = vec![0.0; n];
        self.add_tangent_entries_in(&regime, &zero, &zero, 1.0, 0.0, &mut |i, _, x| {
            rows[i] += x.abs();
        });
        let w2 = rows
            .iter()
            .zip(&self.inertia)
            .fold(0.0f64, |m, (r, j)| m.max(r / j));
        w2.is_finite().then(|| (w2.sqrt(), false))
    }

    /// The effective mass of mesh `m` along its line of action (kg):
    /// `1 / (r_driver^2 / J_driver + r_driven^2 / J_driven)`, the mass whose kinetic energy
    /// `m_eff delta'^2 / 2` is that of the gears' relative motion.
    ///
    /// # Panics
    /// If `m` is not a mesh index.
    #[must_use]
    pub fn effective_mass(&self, m: usize) -> f64 {
        let e = &self.meshes[m];
        let flex = e.driver_radius.powi(2) / self.inertia[e.driver]
            + e.driven_radius.powi(2) / self.inertia[e.driven];
        1.0 / flex
    }

    /// The half-clearance `b` of mesh `m` (m).
    #[must_use]
    pub fn half_clearance(&self, m: usize) -> f64 {
        self.meshes[m].law.half_clearance()
    }
}

fn at(u: &[f64], i: Option<usize>) -> f64 {
    i.map_or(0.0, |i| u[i])
}

impl Residual for Drivetrain {
    fn dim(&self) -> usize {
        self.inertia.len()
    }

    fn mass(&self, mut m: MatMut<'_, f64>) {
        m.fill(0.0);
        for (i, &j) in self.inertia.iter().enumerate() {
            m[(i, i)] = j;
        }
    }

    fn internal_force(&self, u: &[f64], v: &[f64], p: &mut [f64]) {
        self.internal_force_in(&[], u, v, p);
    }

    fn add_tangent(&self, u: &[f64], v: &[f64], cu: f64, cv: f64, s: MatMut<'_, f64>) {
        self.add_tangent_in(&[], u, v, cu, cv, s);
    }

    fn internal_force_in(&self, regime: &[bool], u: &[f64], v: &[f64], p: &mut [f64]) {
        self.distribute(
            p,
            |s| {
                let x = at(u, s.from) - at(u, s.to);
                let xd = at(v, s.from) - at(v, s.to);
                s.law.force(x) + s.damping * xd
            },
            |k, m| m.read_in(self.contact(k, regime, u), u, v).force,
        );
    }

    fn add_tangent_in(
        &self,
        regime: &[bool],
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        mut s: MatMut<'_, f64>,
    ) {
        self.add_tangent_entries_in(regime, u, v, cu, cv, &mut |i, j, x| s[(i, j)] += x);
    }

    /// Each spring couples its two nodes and each mesh its two gears: a chain's pattern is
    /// tridiagonal.
    fn tangent_pattern(&self) -> Option<Vec<(usize, usize)>> {
        let springs = self.springs.iter().filter_map(|e| e.from.zip(e.to));
        let meshes = self.meshes.iter().map(|m| (m.driver, m.driven));
        Some(springs.chain(meshes).collect())
    }

    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        self.inertia
            .iter()
            .enumerate()
            .map(|(i, &j)| (i, i, j))
            .collect()
    }

    fn add_tangent_entries_in(
        &self,
        regime: &[bool],
        u: &[f64],
        _v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        // `k` on the diagonal of both nodes and `-k` between them, along `x = u_from - u_to`.
        let mut couple = |a: Option<usize>, b: Option<usize>, ra: f64, rb: f64, k: f64| {
            if let Some(i) = a {
                add(i, i, k * ra * ra);
            }
            if let Some(j) = b {
                add(j, j, k * rb * rb);
            }
            if let (Some(i), Some(j)) = (a, b) {
                add(i, j, -k * ra * rb);
                add(j, i, -k * ra * rb);
            }
        };
        for e in &self.springs {
            let x = at(u, e.from) - at(u, e.to);
            couple(e.from, e.to, 1.0, 1.0, cu * e.law.slope(x) + cv * e.damping);
        }
        for (idx, m) in self.meshes.iter().enumerate() {
            let contact = self.contact(idx, regime, u);
            // d delta / du = (driver_radius, -driven_radius): the block k r r^T.
            let k = cu * m.stiffness * m.law.slope_in(contact) + cv * m.damping_in(contact);
            couple(
                Some(m.driver),
                Some(m.driven),
                m.driver_radius,
                m.driven_radius,
                k,
            );
        }
    }

    fn external_force(&self, t: f64, f: &mut [f64]) {
        f.fill(0.0);
        for (i, s) in &self.loads {
            f[*i] += s.eval(t);
        }
    }

    fn external_force_before(&self, t: f64, f: &mut [f64]) {
        f.fill(0.0);
        for (i, s) in &self.loads {
            f[*i] += s.eval_before(t);
        }
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.loads
            .iter()
            .filter_map(|(_, s)| s.next_breakpoint(t))
            .reduce(f64::min)
    }

    /// Linear springs and dampers and backlash meshes are linear within each contact state;
    /// a cubic spring is not.
    fn piecewise_linear(&self) -> bool {
        self.springs.iter().all(|s| s.law.alpha == 0.0)
    }

    /// Two per mesh with a clearance: `delta - b` (drive flank engaged where > 0) and
    /// `-delta - b` (back flank engaged where > 0), the branches of eq. 9's classifier.
    fn event_count(&self) -> usize {
        2 * self.meshes.iter().filter(|m| m.switches()).count()
    }

    fn events(&self, u: &[f64], _v: &[f64], g: &mut [f64]) {
        for (m, g) in self
            .meshes
            .iter()
            .filter(|m| m.switches())
            .zip(g.chunks_exact_mut(2))
        {
            let delta = m.delta(u);
            let b = m.law.half_clearance();
            g[0] = delta - b;
            g[1] = -delta - b;
        }
    }
}
