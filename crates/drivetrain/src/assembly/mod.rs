//! A validated model assembled into the system `M u'' + P(u', u, t) = F(t)` the integrator
//! solves: diagonal inertias, the element family, the loads.

use std::collections::HashMap;

use integrator::{At, Residual, Side, State, dense, dense_tangent};

use crate::elements::{Element, Elements, Traits, each_kind, each_kind_pair};
use crate::{Issue, Model, Signal, SnapshotError, Valid};

#[macro_use]
mod passes;
mod loads;
mod meshes;

pub use crate::inputs::Inputs;

/// Sets `p` to zero before the elements add into it: for a few DOFs by stores of a constant
/// length, which the loads of the element loop that follows read back at once (a call to
/// `memset` leaves them waiting on its stores).
#[inline]
fn zero(p: &mut [f64]) {
    match p {
        [a] => *a = 0.0,
        [a, b] => (*a, *b) = (0.0, 0.0),
        [a, b, c] => (*a, *b, *c) = (0.0, 0.0, 0.0),
        [a, b, c, d] => (*a, *b, *c, *d) = (0.0, 0.0, 0.0, 0.0),
        _ => p.fill(0.0),
    }
}

/// Up to this many DOFs [`Drivetrain::max_frequency`] solves the eigenproblem; above it, it
/// bounds the frequency.
pub const EXACT_FREQUENCY_DOFS: usize = 500;

/// A drivetrain ready to integrate: diagonal inertias, the elements (spring-dampers, backlash
/// meshes) and the loads.
///
/// Each element acts along its coordinate `x` (`elements::Coordinate`) with a force `F`, and
/// adds `F grad(x)` to `P`: with `x = u_from - u_to` a spring adds `F` to `P_from` and
/// subtracts it from `P_to`; a mesh adds `r_driver F` to `P_driver` and `-r_driven F` to
/// `P_driven`, so that the driver feels `-r_driver F` as a load, the driven `+r_driven F`.
#[derive(Clone, Debug)]
pub struct Drivetrain {
    dof_names: Vec<String>,
    dof_index: HashMap<String, usize>,
    pub(crate) inertia: Vec<f64>,
    elements: Elements,
    mesh_names: Vec<String>,
    event_count: usize,
    history_len: usize,
    loads: Vec<(usize, Signal)>,
    /// The loads that depend on their DOF's own angle (`orders`, `angle_table`): forces of the
    /// state, so they enter the internal force `P` as `-s(u_i)` with their tangent, and the
    /// energy ledger books their work as a load's ([`Drivetrain::angle_load_work`]).
    angle_loads: Vec<(usize, Signal)>,
    /// The drives, each with its DOF: their motion is prescribed ([`Residual::prescribed`]).
    drives: Vec<(usize, crate::Drive)>,
    /// Loads set from outside between steps (a co-simulation's inputs), per DOF; `None` until
    /// one is set.
    pub(crate) inputs: Option<Vec<f64>>,
    /// Per DOF, whether its input replaces the model's loads on it instead of adding to them;
    /// empty until one does.
    pub(crate) replaced: Vec<bool>,
    /// Whether the system declares its sparsity pattern (large systems then take the sparse
    /// path).
    declares_pattern: bool,
    /// Whether the sparse path reads the tangent by value ([`Residual::tangent_values`]).
    writes_values: bool,
    /// Whether an element feeds energy in by itself ([`Element::excited`]).
    excited: bool,
    /// The model's loads per DOF when every one is constant, summed once (the step then copies
    /// them instead of evaluating each signal).
    pub(crate) steady: Option<Vec<f64>>,
}

impl Drivetrain {
    /// Validates and assembles a model, resolving every name once through a map.
    ///
    /// # Errors
    /// The model's validation issues ([`Model::validate`]), every one with its field path.
    pub fn new(model: &Model) -> Result<Self, Vec<Issue>> {
        let dof_index = model.dof_map();
        model.validate_with(&dof_index)?;
        Self::assemble(model, &dof_index)
    }

    /// Assembles a validated model, without validating it again.
    ///
    /// # Errors
    /// An issue that only an element's own law finds (a backlash law `nonlin` refuses).
    pub fn of(valid: &Valid) -> Result<Self, Vec<Issue>> {
        Self::assemble(valid.model(), valid.dof_index())
    }

    /// The system of `model` (validated, its DOFs resolved in `dof_index`).
    fn assemble(model: &Model, dof_index: &HashMap<String, usize>) -> Result<Self, Vec<Issue>> {
        let (mut events, mut history) = (0, 0);
        let at = crate::elements::Assembly { model, dof_index };
        let elements = Elements::assemble(&at, &mut events, &mut history)?;
        // Validation has resolved every DOF reference.
        let dof = |name: &str| dof_index.get(name).copied().unwrap_or(usize::MAX);
        let mut excited = false;
        each_kind!(elements, |set| {
            excited |= set.items.iter().any(Element::excited);
        });
        let mut system = Self {
            excited,
            steady: None,
            dof_names: model.dofs.iter().map(|d| d.name.clone()).collect(),
            inertia: model.dofs.iter().map(|d| d.inertia).collect(),
            mesh_names: model.meshes.iter().map(|m| m.name.clone()).collect(),
            elements,
            event_count: events,
            history_len: history,
            loads: model
                .loads
                .iter()
                .filter(|l| !l.signal.of_angle_kind())
                .map(|l| (dof(&l.dof), l.signal.clone()))
                .collect(),
            angle_loads: model
                .loads
                .iter()
                .filter(|l| l.signal.of_angle_kind())
                .map(|l| (dof(&l.dof), l.signal.clone()))
                .collect(),
            drives: {
                let mut drives: Vec<_> = model
                    .drives
                    .iter()
                    .map(|d| (dof(&d.dof), d.clone()))
                    .collect();
                drives.sort_by_key(|(i, _)| *i);
                drives
            },
            inputs: None,
            replaced: Vec::new(),
            declares_pattern: true,
            writes_values: true,
            dof_index: dof_index.clone(),
        };
        system.steady = system.steady_loads();
        Ok(system)
    }

    /// DOF names, in model order.
    #[must_use]
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// The index of a DOF by name.
    #[must_use]
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dof_index.get(name).copied()
    }

    /// Every DOF's index by name, resolved once at assembly.
    #[must_use]
    pub fn dof_map(&self) -> &HashMap<String, usize> {
        &self.dof_index
    }

    /// Mesh names, in model order.
    #[must_use]
    pub fn mesh_names(&self) -> &[String] {
        &self.mesh_names
    }

    /// The elements, kind by kind.
    #[must_use]
    pub fn elements(&self) -> &Elements {
        &self.elements
    }

    /// Whether the system declares its sparsity pattern (the default), so that large systems
    /// take the sparse path; off, every size takes the dense one (for comparisons).
    pub fn declare_pattern(&mut self, on: bool) {
        self.declares_pattern = on;
    }

    /// Whether the sparse path reads the tangent by value (the default); off, it assembles
    /// entry by entry through [`Residual::add_tangent`] (for comparisons).
    pub fn write_tangent_values(&mut self, on: bool) {
        self.writes_values = on;
    }

    /// Carries `history`, committed by `from` (the same model's drivetrain with other numbers:
    /// the last point of a continuation) at the displacements and velocities `u`, `v`, into
    /// this system's: every element re-anchors what depends on its numbers
    /// ([`Element::carry_history`]), so that forces are continuous where the step changed.
    ///
    /// # Errors
    /// A system of another structure (other element counts or history lengths).
    pub fn carry_history(
        &self,
        from: &Drivetrain,
        u: &[f64],
        history: &mut [f64],
    ) -> Result<(), SnapshotError> {
        let mut same = self.history_len == from.history_len
            && history.len() == self.history_len
            && u.len() == self.inertia.len();
        each_kind_pair!(self.elements, from.elements, |mine, theirs| {
            same &= mine.items.len() == theirs.items.len();
        });
        if !same {
            return Err(SnapshotError::Mismatch {
                why: "the state is of a drivetrain of another structure".to_owned(),
            });
        }
        each_kind_pair!(self.elements, from.elements, |mine, theirs| {
            for (k, (e, f)) in mine.items.iter().zip(&theirs.items).enumerate() {
                let r = mine.history(k);
                if !r.is_empty() {
                    e.carry_history(f, e.coordinate().of(u), &mut history[r]);
                }
            }
        });
        Ok(())
    }

    /// Every element's name and what its law is beyond its equations ([`Element::traits`]), in
    /// the kinds' order.
    #[must_use]
    pub fn element_traits(&self) -> Vec<(&str, Traits)> {
        let mut out = Vec::new();
        each_kind!(self.elements, |set| {
            let names = set.names.iter().map(String::as_str);
            out.extend(names.zip(set.items.iter().map(Element::traits)));
        });
        out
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

    /// Elastic energy (J): the sum of every element's stored energy (a spring's
    /// `k x^2 / 2 + cubic x^4 / 4`, a mesh's `k` times the potential of eq. 9), kind by kind.
    #[must_use]
    pub fn elastic_energy(&self, state: &State<'_>) -> f64 {
        let mut total = 0.0;
        let at = state.at();
        each_kind!(self.elements, |set| {
            let mut kind = 0.0;
            for (e, ranges) in set.items.iter().zip(&set.ranges) {
                let local = set.local_of(e, ranges, &at, state.u, state.v);
                kind += e.potential(&local, e.coordinate().of(state.u));
            }
            total += kind;
        });
        total
    }

    /// Whether any element feeds energy in by itself (a mesh's stiffness variation or
    /// transmission error).
    #[must_use]
    pub fn excited(&self) -> bool {
        self.excited
    }

    /// The power the elements' own excitations feed in at `state` (W): the sum of
    /// `dV/dt` at constant deflection over the excited elements.
    #[must_use]
    pub fn excitation_power(&self, state: &State<'_>) -> f64 {
        let mut total = 0.0;
        let (at, u, v) = (state.at(), state.u, state.v);
        each_element!(self, &at, u, v, |e, c, local| {
            if e.excited() {
                total += e.excitation_power(&local, c.of(u), c.of(v));
            }
        });
        total
    }

    /// The dampers' share of the internal force `P` at `state` on its regime, written into
    /// `p`, distributed as [`Residual::internal_force`]; whether any damper acts there. None
    /// does when every element with a damper is idle on the regime
    /// ([`crate::elements::Element::idle_at`]), and then on every state of that regime.
    ///
    /// # Panics
    /// If the slices are shorter than [`Residual::dim`].
    pub fn damping_force(&self, state: &State<'_>, p: &mut [f64]) -> bool {
        zero(p);
        let (at, u, v) = (state.at(), state.u, state.v);
        let mut acts = false;
        each_damped_element!(self, &at, u, v, |e, c, local| {
            c.distribute(e.damping_force(&local, c.of(u), c.of(v)), p);
            acts = true;
        });
        acts
    }

    /// Writes the values of every element's time-history quantities at `state`, element by
    /// element in model order.
    pub fn element_values(&self, state: &State<'_>, out: &mut dyn FnMut(f64)) {
        let (at, u, v) = (state.at(), state.u, state.v);
        each_element!(self, &at, u, v, |e, c, local| {
            if !e.quantities().is_empty() {
                e.values(&local, c.of(u), c.of(v), out);
            }
        });
    }

    /// Every element's coordinate `x` at `u` (its deflection: a shaft's twist, a mesh's
    /// `delta`), element by element in model order.
    pub fn element_coordinates(&self, u: &[f64], out: &mut dyn FnMut(f64)) {
        each_kind!(self.elements, |set| {
            for e in &set.items {
                out(e.coordinate().of(u));
            }
        });
    }

    /// The headers of every element's time-history columns, `<element>.<quantity>`, with the
    /// quantity, in the order of [`Drivetrain::element_values`].
    #[must_use]
    pub fn element_columns(&self) -> Vec<(String, crate::columns::Quantity)> {
        let mut columns = Vec::new();
        each_kind!(self.elements, |set| {
            for (e, name) in set.items.iter().zip(&set.names) {
                for q in e.quantities() {
                    columns.push((crate::columns::header(name, q), *q));
                }
            }
        });
        columns
    }

    /// Every element on its stiffest branch: the drive flank of every mesh that switches.
    #[must_use]
    pub fn stiffest_regime(&self) -> Vec<bool> {
        let mut regime = vec![false; self.event_count];
        each_kind!(self.elements, |set| {
            for (k, e) in set.items.iter().enumerate() {
                e.stiffest(&mut regime[set.events(k)]);
            }
        });
        regime
    }

    /// The highest natural frequency (rad/s) with every element on its stiffest branch (every
    /// mesh in contact), and whether it is exact: for up to [`EXACT_FREQUENCY_DOFS`] DOFs the
    /// eigenvalue ([`integrator::max_frequency`] of `M` and the tangent stiffness at `u = 0`),
    /// for more Gershgorin's bound `omega_max^2 <= max_i sum_j |K_ij| / M_ii` (Golub & Van
    /// Loan, Matrix Computations, 4th ed., thm. 7.2.1, on `M^-1 K` with `M` diagonal), which
    /// needs no dense matrix and errs on the safe side. A cubic spring counts with its linear
    /// stiffness, so a hardening one raises the figure with amplitude. `None` if the
    /// eigen-solver fails.
    #[must_use]
    pub fn max_frequency(&self) -> Option<(f64, bool)> {
        let n = self.dim();
        let regime = self.stiffest_regime();
        let zero = vec![0.0; n];
        let history = vec![0.0; self.history_len];
        let at = At {
            t: 0.0,
            regime: &regime,
            history: &history,
        };
        if n <= EXACT_FREQUENCY_DOFS {
            let m = dense(n, self.mass_entries());
            let k = dense_tangent(self, &at, &zero, &zero, 1.0, 0.0);
            return integrator::max_frequency(m.as_ref(), k.as_ref()).map(|w| (w, true));
        }
        let mut rows = vec![0.0; n];
        self.add_tangent(&at, &zero, &zero, 1.0, 0.0, &mut |i, _, x| {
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
        let [(i, ri), (j, rj)] = self.elements.meshes.items[m].gears();
        let flex = ri.powi(2) / self.inertia[i] + rj.powi(2) / self.inertia[j];
        1.0 / flex
    }

    /// The half-clearance `b` of mesh `m` (m).
    #[must_use]
    pub fn half_clearance(&self, m: usize) -> f64 {
        self.elements.meshes.items[m].half_clearance()
    }
}

impl Residual for Drivetrain {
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
        zero(p);
        each_active_element!(self, at, u, v, |e, c, local| {
            c.distribute(e.force(&local, c.of(u), c.of(v)), p);
        });
        if !self.angle_loads.is_empty() {
            for (i, (s, _)) in self.angle_loads_at(u) {
                p[i] -= s;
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
        each_active_element!(self, at, u, v, |e, c, local| {
            c.couple(e.tangent(&local, c.of(u), c.of(v), cu, cv), add);
        });
        if !self.angle_loads.is_empty() {
            for (i, (_, slope)) in self.angle_loads_at(u) {
                add(i, i, -cu * slope);
            }
        }
    }

    fn external_force(&self, t: f64, side: Side, f: &mut [f64]) {
        self.loads_into(t, side, f);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let loads = self.loads.iter().filter_map(|(_, s)| s.next_breakpoint(t));
        let ramps = self.drives.iter().filter_map(|(_, d)| d.speed.next_kink(t));
        loads.chain(ramps).reduce(f64::min)
    }

    fn prescribed(&self) -> Vec<usize> {
        self.drives.iter().map(|(i, _)| *i).collect()
    }

    fn prescribed_motion(&self, t: f64, side: Side, u: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        for (i, d) in &self.drives {
            (u[*i], v[*i], a[*i]) = d.motion(t, side);
        }
    }

    fn event_count(&self) -> usize {
        self.event_count
    }

    fn events(&self, at: &At<'_>, u: &[f64], v: &[f64], g: &mut [f64]) {
        each_event_element!(self, at, u, v, |e, c, local, r| {
            e.events(&local, c.of(u), c.of(v), &mut g[r]);
        });
    }

    fn static_events(&self, at: &At<'_>, u: &[f64], g: &mut [f64]) {
        let rest = vec![0.0; u.len()];
        each_event_element!(self, at, u, &rest, |e, c, local, r| {
            e.static_events(&local, c.of(u), &mut g[r]);
        });
    }

    fn event_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        g_rate: &mut [f64],
    ) -> bool {
        each_event_element!(self, at, u, v, |e, c, local, r| {
            e.event_rates(&local, c.of(u), c.of(v), c.of(a), &mut g_rate[r]);
        });
        true
    }

    fn events_and_rates(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        g: &mut [f64],
        g_rate: &mut [f64],
    ) -> bool {
        each_event_element!(self, at, u, v, |e, c, local, r| {
            let motion = (c.of(u), c.of(v), c.of(a));
            e.events_and_rates(&local, motion, &mut g[r.clone()], &mut g_rate[r]);
        });
        true
    }

    fn history_len(&self) -> usize {
        self.history_len
    }

    fn initial_history(&self, u: &[f64], v: &[f64], h: &mut [f64]) {
        each_kind!(self.elements, |set| {
            for (k, e) in set.items.iter().enumerate() {
                let r = set.history(k);
                if !r.is_empty() {
                    let c = e.coordinate();
                    e.initial_history(c.of(u), c.of(v), &mut h[r]);
                }
            }
        });
    }

    fn commit_history(&self, at: &At<'_>, u: &[f64], v: &[f64], h: &mut [f64]) {
        each_kind!(self.elements, |set| {
            for (k, e) in set.items.iter().enumerate() {
                let r = set.history(k);
                if !r.is_empty() {
                    let c = e.coordinate();
                    let local = set.local(k, at, u, v);
                    e.commit_history(&local, c.of(u), c.of(v), &mut h[r]);
                }
            }
        });
    }

    /// Linear springs and dampers and backlash meshes are linear within each contact state;
    /// a cubic spring and a load of the angle are not.
    fn linear_in_regime(&self) -> bool {
        let mut linear = self.angle_loads.is_empty();
        each_kind!(self.elements, |set| {
            linear &= set.items.iter().all(Element::linear_in_regime);
        });
        linear
    }

    /// Each element's block, diagonal then coupling, as `tangent_values` writes it; none where
    /// a load of the angle adds its slope (only where it has one: no fixed sequence).
    fn tangent_sequence(&self) -> Option<Vec<(usize, usize)>> {
        if !(self.declares_pattern && self.writes_values && self.angle_loads.is_empty()) {
            return None;
        }
        let mut sequence = Vec::new();
        each_kind!(self.elements, |set| {
            for e in &set.items {
                sequence.extend(e.coordinate().block_entries());
            }
        });
        Some(sequence)
    }

    fn tangent_values(
        &self,
        at: &At<'_>,
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        values: &mut [f64],
    ) {
        let mut k = 0;
        each_element!(self, at, u, v, |e, c, local| {
            let stiffness = e.tangent(&local, c.of(u), c.of(v), cu, cv);
            k += c.write_block(stiffness, &mut values[k..]);
        });
    }

    /// Each element couples its two nodes: a chain's pattern is tridiagonal.
    fn tangent_pattern(&self) -> Option<Vec<(usize, usize)>> {
        if !self.declares_pattern {
            return None;
        }
        let mut pattern = Vec::new();
        each_kind!(self.elements, |set| {
            pattern.extend(set.items.iter().filter_map(|e| {
                let [a, b] = e.coordinate().dofs();
                a.zip(b)
            }));
        });
        Some(pattern)
    }
}
