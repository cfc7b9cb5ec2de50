//! The energy balance of a run, step by step.

use std::ops::ControlFlow;

use integrator::{Event, Observer, Residual, Run, Side, State, Substep, same_regime};
use serde::{Deserialize, Serialize};

use crate::Drivetrain;
use crate::last_step::LastStep;

/// The energy account at one instant (J), from the start of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    /// Time (s).
    pub t: f64,
    /// `v^T M v / 2`.
    pub kinetic: f64,
    /// Springs, cubic springs and meshes ([`Drivetrain::elastic_energy`]).
    pub elastic: f64,
    /// Dissipated by the dampers since the start.
    pub dissipated: f64,
    /// Work done by the loads since the start (those of the angle among them), and by the
    /// meshes' own excitations (stiffness variation, transmission error) where there are any.
    pub external_work: f64,
    /// The balance `kinetic + elastic + dissipated - external_work - E_0`, with `E_0` the
    /// kinetic and elastic energy at the start.
    pub residual: f64,
}

/// The largest balance residual of a run and the energy it is measured against.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBalance {
    /// Largest `|residual|` seen (J).
    pub max_abs_residual: f64,
    /// When it was seen (s).
    pub t_max_residual: f64,
    /// The energy scale: the largest of `kinetic + |elastic| + dissipated` and
    /// `|external_work|` seen (J).
    pub scale: f64,
    /// `max_abs_residual / scale` (0 when nothing moved).
    pub relative: f64,
    /// The largest ratio of the stored energy (`kinetic + elastic`) to the energy supplied by
    /// the initial state and the loads (`max |E_0| + |external_work|`) seen (-).
    pub peak_stored_ratio: f64,
    /// The ratio at which the run stops as unstable ([`EnergyLedger::runaway_limit`]) (-).
    pub runaway_limit: f64,
}

/// A run whose stored energy has outgrown everything put into it: numerical instability.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Runaway {
    /// When it was detected (s).
    pub t: f64,
    /// `kinetic + elastic` then (J).
    pub stored: f64,
    /// The most energy the initial state and the loads had supplied by then,
    /// `max |E_0| + |external_work|` (J).
    pub supplied: f64,
    /// The ratio of stored to supplied energy a stable run stays within
    /// ([`EnergyLedger::runaway_limit`]).
    pub limit: f64,
}

impl std::fmt::Display for Runaway {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the state grows without bound at t = {} s: it stores {:.3e} J, more than {:.3} \
             times the {:.3e} J supplied by the initial state and the loads, which a stable run \
             stays within",
            self.t, self.stored, self.limit, self.supplied
        )
    }
}

/// How many times its scheme's bound on a stable run ([`integrator::Newmark::energy_bound`] at
/// `omega_max dt`) the stored energy may reach before the run is declared unstable. A stable
/// run stores at most what the initial state and the loads supplied times that bound (1 for
/// average acceleration, `1 / (1 - Omega^2 / 12)` for linear acceleration), give or take its
/// own errors: the trapezoidal rule's on nonlinear springs and on kinks crossed inside a step,
/// and the Newton tolerance, each small beside the energy itself. An unstable run grows
/// geometrically past any such margin. The fixtures (test
/// `every_fixture_keeps_far_from_the_runaway_limit`) and the convergence study
/// (docs/convergence.md) stay at half of it or below.
pub const RUNAWAY_MARGIN: f64 = 2.0;

/// The ratio of stored to supplied energy that stops a run whose scheme gives no bound: an
/// adaptive run of a conditionally stable scheme, or one let past its stability limit
/// ([`crate::Simulation::allow_unstable`]).
pub const RUNAWAY_FACTOR: f64 = 1e3;

/// Grid points between two evaluations of the balance (the kinetic and elastic energies, the
/// residual, the runaway check) when no output row asks for one: the work is booked at every
/// step, the balance at every [`BALANCE_EVERY`]-th grid point, at every located event, at every
/// row of the energy account, at the run's last grid point, and at the end of an advance
/// ([`EnergyLedger::settle`]). The largest residual is the largest at those points. For
/// average acceleration with located events the residual drifts smoothly between events
/// (round-off and the Newton tolerance accumulate, the trapezoidal error of a cubic spring is
/// `O(dt^3)` a step), so the points in between add only their share of one interval's drift;
/// for linear acceleration it also oscillates with the scheme's algorithmic energy at the
/// modes' frequencies, and the sampled largest can miss part of a peak.
pub const BALANCE_EVERY: u64 = 8;

/// An observer that keeps the energy account of a run ([`Energy`]) over every step the
/// integrator commits ([`Observer::substep`]), evaluating the energies and the balance at the
/// points it observes: located events, and grid points as [`BALANCE_EVERY`] says.
///
/// The work of the loads and of the dampers over a step from `u_n` to `u_{n+1}` is
/// `(u_{n+1} - u_n)^T (f_n + f_{n+1}) / 2`, with the forces evaluated as the step saw them: on
/// its contact regime, and with the load just before a breakpoint the step ends on. For average
/// acceleration this is the discrete energy identity of the scheme
/// (Geradin & Rixen, Mechanical Vibrations, 3rd ed., sec. 7.3.4: with `u_{n+1} - u_n =
/// dt (v_n + v_{n+1}) / 2` and `v_{n+1} - v_n = dt (a_n + a_{n+1}) / 2`, the kinetic energy
/// changes by `(u_{n+1} - u_n)^T M (a_n + a_{n+1}) / 2`), so the residual is zero up to
///
/// - the trapezoidal rule's error on nonlinear springs, for a cubic term exactly
///   `-cubic (x_{n+1} - x_n)^3 (x_n + x_{n+1}) / 4` per step (linear springs and meshes
///   between located events are integrated exactly),
/// - the Newton tolerance (equilibrium holds to `tol` times the force scale) and round-off,
/// - with a mesh's stiffness variation or transmission error, the trapezoidal rule's error on
///   the power they feed in (`dV/dt` at constant deflection, booked with the loads' work),
///   `O(dt^3)` a step.
///
/// For linear acceleration (`beta = 1/6`), HHT and generalized-alpha, the residual also holds
/// the scheme's own algorithmic energy (`(beta - 1/4) dt^2 a^T M a / 2` for Newmark with
/// `gamma = 1/2`; Krenk, Comput. Struct. 84, 2006), and without event location the trapezoidal
/// error of the kinks crossed inside steps.
///
/// The ledger also watches for numerical instability: when the stored energy exceeds
/// [`RUNAWAY_FACTOR`] times the energy supplied, it stops the run at that grid point and
/// reports a [`Runaway`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// The end of the last integrator step; its forces carry over unless a load breakpoint or
    /// a contact event came in between.
    last: LastStep,
    /// The loads and the damping forces at the start and at the end of a step.
    load0: Vec<f64>,
    load1: Vec<f64>,
    damp0: Vec<f64>,
    damp1: Vec<f64>,
    e0: f64,
    now: Energy,
    balance: EnergyBalance,
    supplied: f64,
    /// The ratio of stored to supplied energy that stops the run ([`Self::runaway_limit`]).
    limit: f64,
    runaway: Option<Runaway>,
    /// Whether a step was booked since the balance was last evaluated.
    stale: bool,
    /// The run's end time: its last grid point is always evaluated.
    t_end: f64,
    /// Room for the drives' reactions at a step's start and end, and the internal force they
    /// are taken from (sized at the first step; nothing to keep).
    #[serde(skip)]
    drives: [Vec<f64>; 3],
    /// A regime on which every damper was found idle ([`Drivetrain::damping_force`]): the
    /// damping force of any state on it is zero without a pass over the elements (empty when
    /// none is known).
    #[serde(skip)]
    idle_regime: Vec<bool>,
    /// Whether `damp0` and `damp1` are known to be zero.
    #[serde(skip)]
    idle: [bool; 2],
}

impl Default for EnergyLedger {
    fn default() -> Self {
        Self::new()
    }
}

impl EnergyLedger {
    /// A ledger with nothing seen yet; it learns what the run does from the run.
    #[must_use]
    pub fn new() -> Self {
        Self {
            last: LastStep::default(),
            load0: Vec::new(),
            load1: Vec::new(),
            damp0: Vec::new(),
            damp1: Vec::new(),
            e0: 0.0,
            now: Energy::default(),
            balance: EnergyBalance::default(),
            supplied: 0.0,
            limit: RUNAWAY_FACTOR,
            drives: Default::default(),
            idle_regime: Vec::new(),
            idle: [false; 2],
            runaway: None,
            stale: false,
            t_end: f64::INFINITY,
        }
    }

    /// The loads changed at the current point (an input set between two steps): the next
    /// step's work is taken from the loads as they are then, not carried from the last step.
    pub fn loads_changed(&mut self) {
        self.last.drop_carry();
    }

    /// Sets the runaway limit from the scheme's bound on what a stable run stores (`None`: no
    /// bound, [`RUNAWAY_FACTOR`]).
    pub(crate) fn set_bound(&mut self, bound: Option<f64>) {
        self.limit = bound.map_or(RUNAWAY_FACTOR, |b| RUNAWAY_MARGIN * b);
    }

    /// The ratio of stored (`kinetic + elastic`) to supplied energy at which the run stops as
    /// unstable: [`RUNAWAY_MARGIN`] times the scheme's bound at the run's step, or
    /// [`RUNAWAY_FACTOR`] where it has none.
    #[must_use]
    pub fn runaway_limit(&self) -> f64 {
        self.limit
    }

    /// The instability detected, if any.
    #[must_use]
    pub fn runaway(&self) -> Option<Runaway> {
        self.runaway
    }

    /// The account at the last point seen.
    #[must_use]
    pub fn energy(&self) -> Energy {
        self.now
    }

    /// The largest residual so far.
    #[must_use]
    pub fn balance(&self) -> EnergyBalance {
        self.balance
    }

    /// Evaluates the balance at `state` (the kinetic and elastic energies, the residual, the
    /// instability check), whatever the decimation: for a row of the energy account. Breaks
    /// when the run is unstable.
    pub fn observe(&mut self, system: &Drivetrain, state: &State<'_>) -> ControlFlow<()> {
        self.update(system, state);
        if self.runaway.is_some() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    /// Evaluates the balance at `state` if a step was booked since it was last evaluated: at
    /// the end of a run or of an advance, so that [`Self::energy`] and [`Self::balance`] hold
    /// at the state reached.
    pub fn settle(&mut self, system: &Drivetrain, state: &State<'_>) {
        if self.stale {
            self.update(system, state);
        }
    }

    /// The system's numbers changed between two steps ([`crate::Simulation::retune`]),
    /// changing its stored energy by `jump` (J) at the same state: booked as work done on it,
    /// and the next step starts on new forces.
    pub(crate) fn retuned(&mut self, jump: f64) {
        self.now.external_work += jump;
        self.last.drop_carry();
        self.idle_regime.clear();
        self.stale = true;
    }

    /// The energies at an observed point, the balance and the instability check.
    fn update(&mut self, system: &Drivetrain, state: &State<'_>) {
        self.stale = false;
        let t = state.t;
        self.now.t = t;
        self.now.kinetic = system.kinetic_energy(state.v);
        self.now.elastic = system.elastic_energy(state);
        self.now.residual = self.now.kinetic + self.now.elastic + self.now.dissipated
            - self.now.external_work
            - self.e0;
        self.supplied = self
            .supplied
            .max(self.e0.abs() + self.now.external_work.abs());
        let stored = self.now.kinetic + self.now.elastic;
        let b = &mut self.balance;
        b.runaway_limit = self.limit;
        if self.supplied > 0.0 {
            b.peak_stored_ratio = b.peak_stored_ratio.max(stored / self.supplied);
        }
        if self.runaway.is_none() && self.supplied > 0.0 && stored > self.limit * self.supplied {
            self.runaway = Some(Runaway {
                t,
                stored,
                supplied: self.supplied,
                limit: self.limit,
            });
        }
        let stored = self.now.kinetic + self.now.elastic.abs() + self.now.dissipated;
        let b = &mut self.balance;
        b.scale = b.scale.max(stored).max(self.now.external_work.abs());
        if self.now.residual.abs() > b.max_abs_residual {
            b.max_abs_residual = self.now.residual.abs();
            b.t_max_residual = t;
        }
        b.relative = if b.scale > 0.0 {
            b.max_abs_residual / b.scale
        } else {
            0.0
        };
    }
}

/// The dampers' forces at `state` into `p`; whether every damper is idle there (`p` zero). A
/// regime on which the pass over the elements found them all idle is kept in `idle_regime`,
/// and a state on it is not evaluated again: idleness depends on the regime alone
/// ([`crate::elements::Element::idle_at`]). A state without a regime (one that follows the
/// signs of the event functions) is always evaluated.
#[inline]
fn damping_into(
    system: &Drivetrain,
    state: &State<'_>,
    idle_regime: &mut Vec<bool>,
    p: &mut [f64],
) -> bool {
    let known = !state.regime.is_empty();
    if known && same_regime(state.regime, idle_regime) {
        p.fill(0.0);
        return true;
    }
    let idle = !system.damping_force(state, p);
    if idle && known {
        idle_regime.clear();
        idle_regime.extend_from_slice(state.regime);
    }
    idle
}

/// The trapezoidal work `(u1 - u0)^T (f0 + f1) / 2` of a force over a step.
fn work(u0: &[f64], u1: &[f64], f0: &[f64], f1: &[f64]) -> f64 {
    let mut w = 0.0;
    for i in 0..u0.len() {
        w += (u1[i] - u0[i]) * (f0[i] + f1[i]);
    }
    0.5 * w
}

impl EnergyLedger {
    /// The drives' work over a step, `(u1 - u0) (R0 + R1) / 2` on each driven DOF with its
    /// reactions `R` at the step's ends: the trapezoidal rule, as for the loads. With `carry`
    /// the step starts where the last one ended, on the same forces, and its reactions there
    /// are those the last step ended on.
    fn drive_work(&mut self, system: &Drivetrain, step: &Substep<'_>, carry: bool) -> f64 {
        let (start, end) = (&step.start, &step.end);
        let [r0, r1, p] = &mut self.drives;
        let k = system.drive_dofs().count();
        p.resize(start.u.len(), 0.0);
        if carry && r1.len() == k {
            std::mem::swap(r0, r1);
        } else {
            r0.resize(k, 0.0);
            r1.resize(k, 0.0);
            system.drive_torques(start, p, r0);
        }
        system.drive_torques(end, p, r1);
        system
            .drive_dofs()
            .zip(r0.iter().zip(r1.iter()))
            .map(|(i, (a, b))| 0.5 * (end.u[i] - start.u[i]) * (a + b))
            .sum()
    }
}

impl Observer<Drivetrain> for EnergyLedger {
    fn initial(&mut self, system: &Drivetrain, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.t_end = run.t_end;
        let n = state.u.len();
        for x in [
            &mut self.load0,
            &mut self.load1,
            &mut self.damp0,
            &mut self.damp1,
        ] {
            x.clear();
            x.resize(n, 0.0);
        }
        self.last.reset(state);
        self.idle_regime.clear();
        self.idle = [false; 2];
        self.now = Energy::default();
        self.balance = EnergyBalance::default();
        self.supplied = 0.0;
        self.runaway = None;
        self.stale = false;
        self.e0 = system.kinetic_energy(state.v) + system.elastic_energy(state);
        self.update(system, state);
        ControlFlow::Continue(())
    }

    /// The forces at the step's start and end on the regimes they followed there.
    fn substep(&mut self, system: &Drivetrain, step: &Substep<'_>) {
        let (start, end) = (&step.start, &step.end);
        let carry = self.last.continues(step);
        if carry {
            std::mem::swap(&mut self.load0, &mut self.load1);
            std::mem::swap(&mut self.damp0, &mut self.damp1);
            self.idle.swap(0, 1);
        } else {
            system.external_force(start.t, Side::After, &mut self.load0);
            self.idle[0] = damping_into(system, start, &mut self.idle_regime, &mut self.damp0);
        }
        self.load1.copy_from_slice(step.load);
        self.idle[1] = damping_into(system, end, &mut self.idle_regime, &mut self.damp1);
        self.now.external_work += work(start.u, end.u, &self.load0, &self.load1);
        if system.angle_loaded() {
            self.now.external_work += system.angle_load_work(start.u, end.u);
        }
        if system.driven() {
            self.now.external_work += self.drive_work(system, step, carry);
        }
        if system.excited() {
            // The excitations' power by the trapezoidal rule: exact for a power linear over the
            // step, `O(dt^3)` a step otherwise.
            let power = system.excitation_power(start) + system.excitation_power(end);
            self.now.external_work += 0.5 * (end.t - start.t) * power;
        }
        if self.idle != [true; 2] {
            self.now.dissipated += work(start.u, end.u, &self.damp0, &self.damp1);
        }
        // After a load breakpoint the next step starts from the load just after it.
        self.last.advance(step, step.side == Side::After);
        self.stale = true;
    }

    fn step(&mut self, system: &Drivetrain, step: u64, state: &State<'_>) -> ControlFlow<()> {
        if step.is_multiple_of(BALANCE_EVERY) || state.t >= self.t_end {
            self.observe(system, state)
        } else {
            ControlFlow::Continue(())
        }
    }

    fn event(&mut self, system: &Drivetrain, _event: &Event, state: &State<'_>) -> ControlFlow<()> {
        // The damping switches with the contact state: the next step starts on new forces.
        self.last.drop_carry();
        self.update(system, state);
        ControlFlow::Continue(())
    }
}
