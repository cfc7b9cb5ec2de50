//! The element family: every force law between the DOFs of a drivetrain.
//!
//! An element acts along one coordinate `x = g_0 u_i + g_1 u_j` of two nodes (either may be
//! ground): a shaft's twist `u_from - u_to`, a mesh's deflection along the line of action
//! `r_driver u_driver - r_driven u_driven` (seed eq. 8). It gives a force `F(x, x', t)` along
//! that coordinate, which the assembly distributes as `P += F grad(x)` with the tangent block
//! `(cu dF/dx + cv dF/dx') grad(x) grad(x)^T`. One element kind is one file: its model-file
//! record with its rules, its assembly and its parameters (`Record`), its physics, energy
//! and columns ([`Element`]). The kinds are listed once, in the `kinds!` registry, and every
//! pass over them goes through it (`each_kind!`, `each_record!`).

mod clutch;
mod friction;
mod mesh;
mod periodic;
mod record;
mod spring;

pub use clutch::{CLUTCH, Clutch, ClutchElement, Side, Stage};
pub use friction::{FRICTION, Friction, FrictionElement};
pub use mesh::{ContactLaw, MESH, MESH_TE, Mesh, MeshElement, MeshReading};
pub use periodic::Periodic;
pub use spring::{SPRING, Spring, SpringElement};

pub(crate) use crate::model::declare_model;
pub(crate) use record::{Assembly, Record};

use std::ops::Range;

use integrator::At;

use crate::columns::Quantity;

/// The coordinate an element acts along: `x = gains[0] u[dofs[0]] + gains[1] u[dofs[1]]`
/// over its two nodes ([`Coordinate::dofs`]), ground (which does not move) contributing
/// nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordinate {
    /// The two nodes, [`GROUND_NODE`] for ground: four bytes each, so that the passes over a
    /// long chain's elements stream less.
    nodes: [u32; 2],
    /// `dx/du` at each node.
    pub gains: [f64; 2],
}

/// A coordinate's node that is ground.
const GROUND_NODE: u32 = u32::MAX;

impl Coordinate {
    /// The coordinate of `gains` on the nodes `dofs` (`None`: ground).
    ///
    /// # Panics
    /// If a DOF index does not fit in 32 bits.
    #[must_use]
    pub fn new(dofs: [Option<usize>; 2], gains: [f64; 2]) -> Self {
        let node = |d: Option<usize>| {
            d.map_or(GROUND_NODE, |i| {
                u32::try_from(i)
                    .ok()
                    .filter(|&i| i != GROUND_NODE)
                    .expect("a DOF index below 2^32 - 1")
            })
        };
        Self {
            nodes: [node(dofs[0]), node(dofs[1])],
            gains,
        }
    }

    /// The relative displacement `x = u_from - u_to` of two nodes (`None`: ground): a shaft's
    /// twist, a clutch's wind-up, a friction contact's slip.
    #[must_use]
    pub fn between(from: Option<usize>, to: Option<usize>) -> Self {
        Self::new([from, to], [1.0, -1.0])
    }

    /// The two nodes, `None` for ground.
    #[inline]
    #[must_use]
    pub fn dofs(&self) -> [Option<usize>; 2] {
        self.nodes.map(|i| (i != GROUND_NODE).then_some(i as usize))
    }

    /// `x` of the displacements `u` (or `x'` of the velocities).
    #[inline]
    #[must_use]
    pub fn of(&self, u: &[f64]) -> f64 {
        let [a, b] = self.dofs();
        let [ga, gb] = self.gains;
        match (a, b) {
            (Some(i), Some(j)) => ga * u[i] + gb * u[j],
            (Some(i), None) => ga * u[i],
            (None, Some(j)) => gb * u[j],
            (None, None) => 0.0,
        }
    }

    /// Adds the generalized force of a force `f` along the coordinate: `f grad(x)`.
    #[inline]
    pub fn distribute(&self, f: f64, p: &mut [f64]) {
        for (dof, g) in self.dofs().into_iter().zip(self.gains) {
            if let Some(i) = dof {
                p[i] += g * f;
            }
        }
    }

    /// The entries of the block `k grad(x) grad(x)^T` that [`Coordinate::write_block`]
    /// writes, in its order: the diagonal, then the coupling once.
    pub fn block_entries(&self) -> impl Iterator<Item = (usize, usize)> {
        let [a, b] = self.dofs();
        let coupling = a.zip(b);
        a.map(|i| (i, i))
            .into_iter()
            .chain(b.map(|j| (j, j)))
            .chain(coupling)
    }

    /// Writes the block `k grad(x) grad(x)^T` as [`Coordinate::block_entries`] lists it (the
    /// values [`Coordinate::couple`] adds, the coupling once) into the front of `out`; returns
    /// how many it wrote.
    #[inline]
    pub fn write_block(&self, k: f64, out: &mut [f64]) -> usize {
        let [ga, gb] = self.gains;
        match self.dofs() {
            [Some(_), Some(_)] => {
                out[..3].copy_from_slice(&[k * ga * ga, k * gb * gb, k * ga * gb]);
                3
            }
            [Some(_), None] => {
                out[0] = k * ga * ga;
                1
            }
            [None, Some(_)] => {
                out[0] = k * gb * gb;
                1
            }
            [None, None] => 0,
        }
    }

    /// Adds the block `k grad(x) grad(x)^T`, diagonal first.
    #[inline]
    pub fn couple(&self, k: f64, add: &mut dyn FnMut(usize, usize, f64)) {
        let [a, b] = self.dofs();
        let [ga, gb] = self.gains;
        if let Some(i) = a {
            add(i, i, k * ga * ga);
        }
        if let Some(j) = b {
            add(j, j, k * gb * gb);
        }
        if let (Some(i), Some(j)) = (a, b) {
            add(i, j, k * ga * gb);
            add(j, i, k * ga * gb);
        }
    }
}

/// What an element's law is evaluated at besides `x` and `x'`: the time, the element's own
/// share of the regime and of the history variables, and where its first node is.
#[derive(Clone, Copy, Debug)]
pub struct Local<'a> {
    /// Time (s).
    pub t: f64,
    /// The branches of the element's own event functions ([`Element::event_count`] flags): the
    /// ones the state is on.
    pub regime: &'a [bool],
    /// The element's own committed history variables ([`Element::history_len`] values).
    pub history: &'a [f64],
    /// The displacement of the coordinate's first node (rad or m; 0 for ground): a mesh's
    /// driver angle, for laws periodic in it.
    pub angle: f64,
    /// Its velocity (rad/s or m/s).
    pub angle_rate: f64,
}

/// One force law along a [`Coordinate`]: what every element kind implements.
///
/// Its regime (the branches of its event functions) and its history variables are its own
/// slices of the system's, handed in through [`Local`]; it keeps no mutable state, so that a
/// rejected step needs no undo (see `integrator::Residual` on history).
pub trait Element {
    /// The coordinate it acts along.
    fn coordinate(&self) -> &Coordinate;

    /// The force `F(x, x', t)` along the coordinate (N m or N).
    fn force(&self, at: &Local<'_>, x: f64, xd: f64) -> f64;

    /// `cu dF/dx + cv dF/dx'`, the coefficient of its tangent block.
    fn tangent(&self, at: &Local<'_>, x: f64, xd: f64, cu: f64, cv: f64) -> f64;

    /// The dissipative part of [`Element::force`] (the dampers'), for the energy account.
    fn damping_force(&self, at: &Local<'_>, x: f64, xd: f64) -> f64;

    /// Whether [`Element::damping_force`] is zero at every state (no damper): the energy
    /// account passes the element over. Defaults to no.
    fn undamped(&self) -> bool {
        false
    }

    /// Whether the element transmits nothing on `at`'s regime whatever the motion and the time
    /// (a mesh in a clearance with `alpha = 0`): [`Element::force`], [`Element::tangent`] and
    /// [`Element::damping_force`] are all zero there. It depends on the regime and the
    /// element's numbers alone. The passes that sum them (the internal force, the dense
    /// tangent, the energy account's damping) go past the element. Defaults to no.
    fn idle_at(&self, _at: &Local<'_>) -> bool {
        false
    }

    /// The energy stored in the element (J) at `x`.
    fn potential(&self, at: &Local<'_>, x: f64) -> f64;

    /// The rate at which the law's own dependence on time (or on its first node's angle)
    /// changes its stored energy at fixed `x`, `dV/dt` at constant `x` (W): the power a
    /// mesh's stiffness variation or transmission error feeds in. Defaults to none.
    fn excitation_power(&self, at: &Local<'_>, x: f64, xd: f64) -> f64 {
        let _ = (at, x, xd);
        0.0
    }

    /// Whether the law depends on time or its first node's angle by itself (a periodic mesh
    /// excitation), so that [`Element::excitation_power`] may be nonzero. Defaults to false.
    fn excited(&self) -> bool {
        false
    }

    /// Whether the law is linear in `(x, x')` within each regime with a tangent that depends
    /// on the regime alone (no dependence on `x`, `t` or the history).
    fn linear_in_regime(&self) -> bool;

    /// The number of event functions (kinks of the law). Defaults to none.
    fn event_count(&self) -> usize {
        0
    }

    /// Writes the event functions at `x`, `x'` into `g` (branch active where `g > 0`), as
    /// seen from the branches `at.regime` the state is on: an element with memory watches, on
    /// each branch, the condition that ends it (see `integrator::Residual::events`).
    fn events(&self, at: &Local<'_>, x: f64, xd: f64, g: &mut [f64]) {
        let _ = (at, x, xd, g);
    }

    /// The event functions at rest at `x`, as a static solve reads them
    /// ([`integrator::Residual::static_events`]); a slider's are its bond's against the
    /// breakaway level from the anchor it holds, whatever its phase. Defaults to
    /// [`Element::events`] at zero velocity.
    fn static_events(&self, at: &Local<'_>, x: f64, g: &mut [f64]) {
        self.events(at, x, 0.0, g);
    }

    /// Whether the element's slider is stuck on the regime (`None`: it has none).
    fn stuck(&self, at: &Local<'_>) -> Option<bool> {
        let _ = at;
        None
    }

    /// Writes the time derivatives of [`Element::events`] along a motion with `x'` and `x''`
    /// into `g_rate`, so that the stepper can see a kink touched and left inside one step. An
    /// element with events must give them; the default writes nothing.
    fn event_rates(&self, at: &Local<'_>, x: f64, xd: f64, xdd: f64, g_rate: &mut [f64]) {
        let _ = (at, x, xd, xdd, g_rate);
    }

    /// [`Element::events`] into `g` and [`Element::event_rates`] into `g_rate` at once, as the
    /// check at every step's end reads them: an element overrides it where the two share work
    /// (a mesh's deflection relative to its transmission error).
    fn events_and_rates(
        &self,
        at: &Local<'_>,
        (x, xd, xdd): (f64, f64, f64),
        g: &mut [f64],
        g_rate: &mut [f64],
    ) {
        self.events(at, x, xd, g);
        self.event_rates(at, x, xd, xdd, g_rate);
    }

    /// Sets the element's slider, if it has one, stuck on its bond in its regime (its
    /// [`Element::event_count`] flags): small vibrations about a point where it rests, slid
    /// there or not, do not break it away. Defaults to leaving the flags as they are.
    fn hold(&self, regime: &mut [bool]) {
        let _ = regime;
    }

    /// Sets the element's regime (its [`Element::event_count`] flags) to its stiffest branch,
    /// for the bound on the highest natural frequency. Defaults to leaving every flag off.
    fn stiffest(&self, regime: &mut [bool]) {
        let _ = regime;
    }

    /// The number of history variables. Defaults to none.
    fn history_len(&self) -> usize {
        0
    }

    /// The history variables at the initial `x`, `x'`.
    fn initial_history(&self, x: f64, xd: f64, h: &mut [f64]) {
        let _ = (x, xd, h);
    }

    /// Updates the history variables for an accepted step that reached `x`, `x'`.
    fn commit_history(&self, at: &Local<'_>, x: f64, xd: f64, h: &mut [f64]) {
        let _ = (at, x, xd, h);
    }

    /// What the law is beyond its equations of motion, for an independent solver deciding what
    /// it can write out: memory by default when it has history variables.
    fn traits(&self) -> Traits {
        Traits {
            memory: self.history_len() > 0,
            restitution: false,
        }
    }

    /// Carries the history `h` that `from` (this element in a system of the same model with
    /// other numbers: the next frequency or parameter value of a continuation) committed at
    /// `x` into this element's, re-anchoring what depends on the numbers so that the force is
    /// continuous. Defaults to keeping it.
    fn carry_history(&self, from: &Self, x: f64, h: &mut [f64])
    where
        Self: Sized,
    {
        let _ = (from, x, h);
    }

    /// Whether the force reads [`Local::angle`] and [`Local::angle_rate`] (a law periodic in the
    /// driver's angle); only then are they loaded. Defaults to no.
    fn reads_angle(&self) -> bool {
        false
    }

    /// The quantities the element adds to the time history, after its name
    /// (`<name>.<quantity>`). Defaults to none.
    fn quantities(&self) -> &'static [Quantity] {
        &[]
    }

    /// Writes the values of [`Element::quantities`], in order.
    fn values(&self, at: &Local<'_>, x: f64, xd: f64, out: &mut dyn FnMut(f64)) {
        let _ = (at, x, xd, out);
    }
}

/// The element kinds, one line each: the model file's section, its record, its element, and
/// what the section holds. This is the one list of kinds: the model file's sections
/// ([`crate::Model`]), the model's passes (validation, assembly, parameters) and the element
/// passes of the assembly all go through it, by the macros below. A new kind is its file
/// (record, rules, assembly, physics, columns, parameters: `Record` and [`Element`]) and its
/// line here.
macro_rules! kinds {
    ($then:ident!($($args:tt)*)) => {
        $crate::elements::$then! {
            $($args)*;
            springs: Spring => SpringElement, "Shafts and other springs, with dampers in parallel";
            meshes: Mesh => MeshElement, "Gear meshes with backlash";
            clutches: Clutch => ClutchElement, "Clutch dampers: staged springs with hysteresis";
            frictions: Friction => FrictionElement, "Coulomb friction with stick and slip";
        }
    };
}
pub(crate) use kinds;

/// Declares [`Elements`] from the list of kinds.
macro_rules! declare_elements {
    (; $($field:ident: $record:ident => $element:ident, $doc:literal;)*) => {
        /// The elements of a drivetrain, kind by kind (structure of arrays), each with where
        /// its events and history variables start in the system's.
        #[derive(Clone, Debug, Default)]
        pub struct Elements {
            $(
                #[doc = concat!("The elements of the model's `", stringify!($field), "` ([`", stringify!($element), "`]).")]
                pub $field: Kind<$element>,
            )*
        }

        impl Elements {
            /// The elements of `at`'s model (validated), kind by kind in the order of the
            /// list, each numbering its events and history variables on from `events` and
            /// `history`, which are advanced past them.
            pub(crate) fn assemble(
                at: &Assembly<'_>,
                events: &mut usize,
                history: &mut usize,
            ) -> Result<Self, Vec<crate::Issue>> {
                Ok(Self {
                    $( $field: Kind::new(
                        at.elements(&at.model.$field)?,
                        at.model.$field.iter().map(|r| Record::name(r).to_owned()).collect(),
                        events,
                        history,
                    ), )*
                })
            }
        }
    };
}
pub(crate) use declare_elements;
kinds!(declare_elements!());

/// Calls `$body` with `$set` bound to each kind of `$elements` in turn, in the order of the
/// model file's sections ([`kinds`]).
macro_rules! each_kind {
    ($elements:expr, |$set:ident| $body:expr) => {
        $crate::elements::kinds!(each_kind_in!($elements, $set, $body))
    };
}
pub(crate) use each_kind;

/// [`each_kind`]'s expansion over the list of kinds.
macro_rules! each_kind_in {
    ($elements:expr, $set:ident, $body:expr; $($field:ident: $record:ident => $element:ident, $doc:literal;)*) => {{
        $( {
            let $set = &$elements.$field;
            $body
        } )*
    }};
}
pub(crate) use each_kind_in;

/// Runs `$body` on the same kind of two element families in turn (`$a` the first's, `$b`
/// the second's), as [`each_kind`] does, for passes over two systems.
macro_rules! each_kind_pair {
    ($first:expr, $second:expr, |$a:ident, $b:ident| $body:expr) => {
        $crate::elements::kinds!(each_kind_pair_in!($first, $second, $a, $b, $body))
    };
}
pub(crate) use each_kind_pair;

/// [`each_kind_pair`]'s expansion over the list of kinds.
macro_rules! each_kind_pair_in {
    ($first:expr, $second:expr, $a:ident, $b:ident, $body:expr; $($field:ident: $record:ident => $element:ident, $doc:literal;)*) => {{
        $( {
            let ($a, $b) = (&$first.$field, &$second.$field);
            $body
        } )*
    }};
}
pub(crate) use each_kind_pair_in;

/// Calls `$body` with `$records` bound to each section of records of `$model` in turn
/// (`&[Spring]`, `&[Mesh]`, ...), in the order of [`kinds`].
macro_rules! each_record {
    ($model:expr, |$records:ident| $body:expr) => {
        $crate::elements::kinds!(each_record_in!($model, $records, $body))
    };
}
pub(crate) use each_record;

/// [`each_record`]'s expansion over the list of kinds.
macro_rules! each_record_in {
    ($model:expr, $records:ident, $body:expr; $($field:ident: $record:ident => $element:ident, $doc:literal;)*) => {{
        $( {
            let $records: &[$crate::elements::$record] = &$model.$field;
            $body
        } )*
    }};
}
pub(crate) use each_record_in;

/// What an element's law is beyond its equations of motion ([`Element::traits`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Traits {
    /// It has history variables: a law with memory (a slider's anchor: stick and slip,
    /// hysteresis).
    pub memory: bool,
    /// Its damping is derived from a coefficient of restitution (the `restitution` contact
    /// law), not given.
    pub restitution: bool,
}

/// The elements of one kind, with the ranges of their events and history variables in the
/// system's.
#[derive(Clone, Debug)]
pub struct Kind<E> {
    /// The elements, in model order.
    pub items: Vec<E>,
    /// Their names, beside them rather than in them: the passes stream the laws alone.
    pub names: Vec<String>,
    /// Each element's event functions and history variables, as ranges of the system's.
    pub(crate) ranges: Vec<[Range<usize>; 2]>,
    /// Whether any element reads its first node's angle ([`Element::reads_angle`]).
    angle: bool,
    /// Whether any element has event functions: the event passes skip a kind without.
    pub(crate) has_events: bool,
    /// Whether any element has history variables.
    has_history: bool,
    /// Whether any element has a damper: the energy account's dampers' pass skips a kind
    /// without.
    pub(crate) damped: bool,
}

impl<E> Default for Kind<E> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            names: Vec::new(),
            ranges: Vec::new(),
            angle: false,
            has_events: false,
            has_history: false,
            damped: false,
        }
    }
}

impl<E: Element> Kind<E> {
    /// The elements and their names with their offsets counted on from `events` and
    /// `history`, which are advanced past them.
    pub(crate) fn new(
        items: Vec<E>,
        names: Vec<String>,
        events: &mut usize,
        history: &mut usize,
    ) -> Self {
        let mut ranges = Vec::with_capacity(items.len());
        for e in &items {
            let (r, h) = (*events, *history);
            *events += e.event_count();
            *history += e.history_len();
            ranges.push([r..*events, h..*history]);
        }
        let angle = items.iter().any(Element::reads_angle);
        let has_events = items.iter().any(|e| e.event_count() > 0);
        let has_history = items.iter().any(|e| e.history_len() > 0);
        let damped = items.iter().any(|e| !e.undamped());
        Self {
            items,
            names,
            ranges,
            angle,
            has_events,
            has_history,
            damped,
        }
    }

    /// Element `k`'s event functions, as a range of the system's.
    #[inline]
    #[must_use]
    pub fn events(&self, k: usize) -> Range<usize> {
        self.ranges[k][0].clone()
    }

    /// Element `k`'s history variables, as a range of the system's.
    #[inline]
    #[must_use]
    pub fn history(&self, k: usize) -> Range<usize> {
        self.ranges[k][1].clone()
    }

    /// Element `k`'s share of the system's regime and history at `at`, with its first node's
    /// displacement and velocity from `u`, `v` when an element of the kind reads them (zero
    /// otherwise: a model pays for them only when it has a law periodic in an angle).
    #[inline]
    pub(crate) fn local<'a>(&self, k: usize, at: &At<'a>, u: &[f64], v: &[f64]) -> Local<'a> {
        self.local_of(&self.items[k], &self.ranges[k], at, u, v)
    }

    /// [`Kind::local`] for element `e` with its `ranges`, as the loops over
    /// `items.iter().zip(&ranges)` hold them.
    #[inline(always)]
    pub(crate) fn local_of<'a>(
        &self,
        e: &E,
        [r, h]: &[Range<usize>; 2],
        at: &At<'a>,
        u: &[f64],
        v: &[f64],
    ) -> Local<'a> {
        let first = if self.angle {
            e.coordinate().dofs()[0]
        } else {
            None
        };
        // A kind without events or history leaves its elements' empty ranges unread: the
        // passes over a long chain of shafts then stream the elements alone.
        Local {
            t: at.t,
            regime: if self.has_events {
                &at.regime[r.clone()]
            } else {
                &[]
            },
            history: if self.has_history {
                &at.history[h.clone()]
            } else {
                &[]
            },
            angle: first.map_or(0.0, |i| u[i]),
            angle_rate: first.map_or(0.0, |i| v[i]),
        }
    }
}
