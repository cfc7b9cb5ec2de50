//! Watching a run-up's run: the rattle metrics over a window (`Meter`, in `rattle.rs`), the
//! signals whose orders are tracked as the run goes (`Signals`, `Tracking`), at a constant
//! speed whether the response has settled, cycle by cycle (`Settle`), and the two watches,
//! of a constant speed and of a ramp, each with the impact monitor it reads (`Monitored`).

use std::ops::ControlFlow;

use drivetrain::{Drivetrain, MeshMonitor, Speed};
use integrator::{Event, Observer, Residual, Run, Side, State, Substep};
use metrics::{OrderTracker, TrackedWindow};

pub(super) use super::rattle::{Meter, Moments};

/// Batches in a batch-means confidence interval, and Student's `t` at 97.5 % for their
/// `BATCHES - 1` degrees of freedom.
const BATCHES: usize = 10;
const STUDENT_T: f64 = 2.262;
/// The batch-means half-width, relative to the metric, within which it has settled.
const STATISTICS_TOL: f64 = 0.05;

/// The signals whose orders are cut: each element's torque or force, each drive's reaction,
/// each DOF's velocity and acceleration, read at a state.
#[derive(Clone, Debug)]
pub(super) struct Signals {
    /// Which of the element values ([`Drivetrain::element_values`]) are signals.
    picks: Vec<bool>,
    values: Vec<f64>,
    p: Vec<f64>,
    drives: Vec<f64>,
    out: Vec<f64>,
}

impl Signals {
    /// The signals' names (`<owner>.<quantity>`) and their reader.
    pub(super) fn new(system: &Drivetrain) -> (Vec<String>, Self) {
        let mut names = Vec::new();
        let picks: Vec<bool> = system
            .element_columns()
            .into_iter()
            .map(|(name, q)| {
                let pick = matches!(q.name, "torque" | "force");
                if pick {
                    names.push(name);
                }
                pick
            })
            .collect();
        names.extend(system.drive_names().iter().map(|d| format!("{d}.torque")));
        for dof in system.dof_names() {
            names.push(format!("{dof}.v"));
            names.push(format!("{dof}.a"));
        }
        let reader = Self {
            values: Vec::with_capacity(picks.len()),
            picks,
            p: vec![0.0; system.dim()],
            drives: vec![0.0; system.drive_names().len()],
            out: Vec::with_capacity(names.len()),
        };
        (names, reader)
    }

    /// Every signal at `state`, in the order of the names.
    pub(super) fn read(&mut self, system: &Drivetrain, state: &State<'_>) -> &[f64] {
        let mut values = std::mem::take(&mut self.values);
        values.clear();
        system.element_values(state, &mut |x| values.push(x));
        self.out.clear();
        self.out.extend(
            values
                .iter()
                .zip(&self.picks)
                .filter(|(_, p)| **p)
                .map(|(x, _)| *x),
        );
        self.values = values;
        system.drive_torques(state, &mut self.p, &mut self.drives);
        self.out.extend_from_slice(&self.drives);
        for (v, a) in state.v.iter().zip(state.a) {
            self.out.push(*v);
            self.out.push(*a);
        }
        &self.out
    }
}

/// The signals tracked at the orders of the reference's mean angle: the reference turns
/// `ratio` rad per rad of the mean angle of a drive at `speed`.
#[derive(Clone, Debug)]
pub(super) struct Tracking {
    signals: Signals,
    speed: Speed,
    ratio: f64,
    /// The orders (the spectrum's lines) and the window (rad of the reference).
    orders: Vec<f64>,
    window: f64,
    tracker: Option<OrderTracker>,
}

impl Tracking {
    pub(super) fn new(
        system: &Drivetrain,
        speed: Speed,
        ratio: f64,
        orders: &[f64],
        window: f64,
    ) -> Self {
        Self {
            signals: Signals::new(system).1,
            speed,
            ratio,
            orders: orders.to_vec(),
            window,
            tracker: None,
        }
    }

    /// Starts tracking (or goes on) with the sample at `state`.
    pub(super) fn push(&mut self, system: &Drivetrain, state: &State<'_>) {
        let angle = self.ratio * self.speed.mean(state.t, Side::After).0;
        let x = self.signals.read(system, state);
        self.tracker
            .get_or_insert_with(|| OrderTracker::new(&self.orders, self.window, x.len()))
            .push(state.t, angle, x);
    }

    /// The windows tracked, the last one closed if the angle has reached its end to
    /// round-off (a measured window that ends on the grid's last point).
    pub(super) fn finish(mut self) -> Vec<TrackedWindow> {
        self.tracker.as_mut().map_or_else(Vec::new, |t| {
            t.finish(1e-9);
            t.windows().to_vec()
        })
    }
}

/// How a constant speed's response settled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Settled {
    /// The state repeats from one cycle to the next within the tolerance.
    Periodic,
    /// The rattle metrics' batch means are steady within [`STATISTICS_TOL`].
    Statistics,
}

/// Whether the response at a constant speed has settled, judged at each cycle's end.
#[derive(Clone, Debug)]
pub(super) struct Settle {
    tol: f64,
    periodic: bool,
    cycle_s: f64,
    /// Each DOF's share of the drive's mean angle, and the drive's speed: the state is taken
    /// relative to the rigid rotation.
    share: Vec<f64>,
    speed: Speed,
    low: Vec<f64>,
    high: Vec<f64>,
    last: Option<Vec<f64>>,
    buffer: Vec<f64>,
    /// Every cycle's moments so far.
    cycles: Vec<Moments>,
}

impl Settle {
    pub(super) fn new(plan: &Plan, share: &[f64]) -> Self {
        let size = 2 * share.len();
        Self {
            tol: plan.tol,
            periodic: plan.periodic,
            cycle_s: plan.cycle_s,
            share: share.to_vec(),
            speed: plan.speed.clone(),
            low: vec![f64::INFINITY; size],
            high: vec![f64::NEG_INFINITY; size],
            last: None,
            buffer: Vec::with_capacity(size),
            cycles: Vec::new(),
        }
    }

    /// The state relative to the rigid rotation: each displacement less its share of the
    /// drive's mean angle, then every velocity.
    fn relative(&mut self, state: &State<'_>) {
        let phi = self.speed.mean(state.t, Side::After).0;
        self.buffer.clear();
        self.buffer
            .extend(state.u.iter().zip(&self.share).map(|(u, s)| u - s * phi));
        self.buffer.extend_from_slice(state.v);
    }

    pub(super) fn add(&mut self, state: &State<'_>) {
        self.relative(state);
        for (i, x) in self.buffer.iter().enumerate() {
            self.low[i] = self.low[i].min(*x);
            self.high[i] = self.high[i].max(*x);
        }
    }

    /// Ends a cycle at `state` with its moments: whether the response has settled.
    pub(super) fn cycle_end(&mut self, state: &State<'_>, moments: Moments) -> Option<Settled> {
        self.relative(state);
        let periodic = self.periodic && self.repeats();
        self.last = Some(self.buffer.clone());
        self.low.fill(f64::INFINITY);
        self.high.fill(f64::NEG_INFINITY);
        self.cycles.push(moments);
        // A response without impacts under periodic inputs is periodic once it has settled:
        // its statistics would pass while a lightly damped transient still decays.
        let impacts = self
            .cycles
            .last()
            .is_some_and(|m| m.meshes.iter().any(|x| x[0] > 0.0));
        if periodic {
            Some(Settled::Periodic)
        } else if (!self.periodic || impacts) && self.steady() {
            Some(Settled::Statistics)
        } else {
            None
        }
    }

    /// Whether every coordinate changed since the last cycle's end by less than `tol` of its
    /// range over the cycle, the range floored at `1e-6` of the largest of its group
    /// (displacements, velocities) and at `1e-12` of its value (a rotation without ripple).
    fn repeats(&self) -> bool {
        let Some(last) = &self.last else {
            return false;
        };
        let range = |i: usize| (self.high[i] - self.low[i]).max(0.0);
        let n = self.buffer.len();
        let half = n / 2;
        let group = |r: std::ops::Range<usize>| r.map(range).fold(0.0f64, f64::max);
        let (g0, g1) = (group(0..half), group(half..n));
        (0..n).all(|i| {
            let g = if i < half { g0 } else { g1 };
            let floor = range(i).max(1e-6 * g).max(1e-12 * self.buffer[i].abs());
            (self.buffer[i] - last[i]).abs() <= self.tol * floor
        })
    }

    /// Whether the rattle metrics are steady by the method of batch means (Law, Simulation
    /// Modeling and Analysis, 5th ed., sec. 9.5.3): the second half of the cycles so far (the
    /// first is the warm-up) in [`BATCHES`] batches of whole cycles; every metric's 95 %
    /// confidence half-width within [`STATISTICS_TOL`] of its mean, and the means of the
    /// window's two halves within twice that of each other (no drift). Each has an absolute
    /// floor for metrics near zero: one impact over the window, one such impact's energy, a
    /// contact fraction of 0.01, `1e-3` of the largest force or acceleration RMS.
    fn steady(&self) -> bool {
        let per = self.cycles.len() / (2 * BATCHES);
        if per == 0 {
            return false;
        }
        let window = &self.cycles[self.cycles.len() - per * BATCHES..];
        let batches: Vec<Moments> = window.chunks(per).map(Moments::mean).collect();
        let whole = Moments::mean(&batches);
        let span = self.cycle_s * (per * BATCHES) as f64;
        let force_scale = (0..whole.meshes.len())
            .map(|m| whole.mesh_metrics(m)[3])
            .fold(0.0f64, f64::max);
        let accel_scale = whole.a_rms().into_iter().fold(0.0f64, f64::max);
        let ok = |f: &dyn Fn(&Moments) -> f64, floor: f64| {
            let xs: Vec<f64> = batches.iter().map(f).collect();
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            let h = xs.len() / 2;
            let first = xs[..h].iter().sum::<f64>() / h as f64;
            let second = xs[h..].iter().sum::<f64>() / (xs.len() - h) as f64;
            let allowed = STATISTICS_TOL * mean.abs() + floor + f64::MIN_POSITIVE;
            STUDENT_T * sd / n.sqrt() <= allowed && (second - first).abs() <= 2.0 * allowed
        };
        let meshes = (0..whole.meshes.len()).all(|m| {
            let [rate, power, ..] = whole.mesh_metrics(m);
            let one_impact = 1.0 / span;
            let per_impact = if rate > 0.0 { power / rate } else { 0.0 };
            let floors = [
                one_impact,
                one_impact * per_impact,
                0.01,
                1e-3 * force_scale,
                1e-3 * force_scale,
            ];
            (0..5).all(|q| ok(&|x: &Moments| x.mesh_metrics(m)[q], floors[q]))
        });
        meshes
            && (0..whole.a_sq.len())
                .all(|i| ok(&|x: &Moments| x.a_sq[i].sqrt(), 1e-3 * accel_scale))
    }
}

/// Watches a run at one constant speed: settling cycle by cycle, then measuring over
/// `measure_cycles` whole cycles, then stopping the run.
pub(super) struct SteadyWatch {
    settle: Settle,
    /// The current cycle's sums while settling.
    batch: Option<Meter>,
    /// The measured window's sums.
    window: Option<Meter>,
    tracking: Tracking,
    steps_per_cycle: u64,
    settle_cycles: u64,
    measure_cycles: u64,
    cycle: u64,
    measuring_from: Option<u64>,
    settled: Option<Settled>,
    metrics: Option<Moments>,
}

/// The numbers a [`SteadyWatch`] is made with.
pub(super) struct Plan {
    /// The drive's speed.
    pub speed: Speed,
    /// The reference's angle per drive angle.
    pub ratio: f64,
    /// Grid steps per excitation cycle.
    pub steps_per_cycle: u64,
    /// Cycles at most before measuring anyway (`--settle-max`); 0 measures from the start.
    pub settle_cycles: u64,
    /// Cycles measured.
    pub measure_cycles: u64,
    /// The orders tracked (the spectrum's lines).
    pub orders: Vec<f64>,
    /// The periodicity tolerance (`--settle-tol`).
    pub tol: f64,
    /// Whether the response can be periodic in the cycle.
    pub periodic: bool,
    /// The cycle (s).
    pub cycle_s: f64,
    /// Each DOF's speed per unit speed of the drive.
    pub share: Vec<f64>,
}

impl SteadyWatch {
    pub(super) fn new(system: &Drivetrain, plan: &Plan) -> Self {
        // The measured window, in the reference's angle.
        let window = plan.cycle_s
            * plan.measure_cycles.max(1) as f64
            * plan.ratio
            * plan.speed.mean(0.0, Side::After).1;
        Self {
            settle: Settle::new(plan, &plan.share),
            batch: None,
            window: None,
            tracking: Tracking::new(system, plan.speed.clone(), plan.ratio, &plan.orders, window),
            steps_per_cycle: plan.steps_per_cycle,
            settle_cycles: plan.settle_cycles,
            measure_cycles: plan.measure_cycles,
            cycle: 0,
            measuring_from: None,
            settled: None,
            metrics: None,
        }
    }

    /// What the run did.
    pub(super) fn finish(self) -> Steady {
        Steady {
            settled: self.settled,
            cycles_to_settle: self.measuring_from.unwrap_or(self.cycle),
            metrics: self.metrics,
            windows: self.tracking.finish(),
        }
    }

    fn measure_from(&mut self, system: &Drivetrain, monitor: &MeshMonitor, state: &State<'_>) {
        self.measuring_from = Some(self.cycle);
        self.window = Some(Meter::open(state.t, system, monitor));
        self.tracking.push(system, state);
    }
}

/// What a constant speed's run did.
pub(super) struct Steady {
    /// How it settled, if it did before `--settle-max`.
    pub settled: Option<Settled>,
    /// The cycles integrated before measuring.
    pub cycles_to_settle: u64,
    /// The metrics over the measured window, if the run got to its end.
    pub metrics: Option<Moments>,
    /// The signals' order content over the measured window.
    pub windows: Vec<TrackedWindow>,
}

impl Sampler for SteadyWatch {
    fn start(&mut self, system: &Drivetrain, monitor: &MeshMonitor, state: &State<'_>) {
        if self.settle_cycles == 0 {
            self.measure_from(system, monitor, state);
        } else {
            self.batch = Some(Meter::open(state.t, system, monitor));
            self.settle.add(state);
        }
    }

    fn sample(
        &mut self,
        system: &Drivetrain,
        monitor: &MeshMonitor,
        step: u64,
        state: &State<'_>,
    ) -> ControlFlow<()> {
        if let Some(window) = &mut self.window {
            window.add(system, state);
            self.tracking.push(system, state);
        } else if let Some(batch) = &mut self.batch {
            batch.add(system, state);
            self.settle.add(state);
        }
        if !step.is_multiple_of(self.steps_per_cycle) {
            return ControlFlow::Continue(());
        }
        self.cycle += 1;
        if let Some(from) = self.measuring_from {
            if self.cycle - from >= self.measure_cycles {
                self.metrics = self.window.as_ref().map(|w| w.close(state.t, monitor));
                return ControlFlow::Break(());
            }
            return ControlFlow::Continue(());
        }
        let batch = self
            .batch
            .replace(Meter::open(state.t, system, monitor))
            .map(|m| m.close(state.t, monitor));
        if let Some(metrics) = batch {
            self.settled = self.settle.cycle_end(state, metrics);
        }
        if self.settled.is_some() || self.cycle >= self.settle_cycles {
            self.batch = None;
            self.measure_from(system, monitor, state);
            if self.measure_cycles == 0 {
                return ControlFlow::Break(());
            }
        }
        ControlFlow::Continue(())
    }
}

/// Watches a ramp: every signal recorded for the order cut, and the rattle metrics of each
/// bin of the reference's mean speed, a bin's window being the time the speed spends in it.
pub(super) struct RampWatch {
    tracking: Tracking,
    speed: Speed,
    ratio: f64,
    /// The bins' lowest edge and width (rpm), and their number.
    lo: f64,
    width: f64,
    count: usize,
    current: Option<(usize, Meter)>,
    /// Each bin's metrics, once the speed has left it.
    pub bins: Vec<Option<Moments>>,
}

impl RampWatch {
    /// `count` bins from `lo` to `hi` rpm of the reference, whose angle is `ratio` times the
    /// mean angle of a drive at `speed`.
    pub(super) fn new(
        system: &Drivetrain,
        speed: Speed,
        ratio: f64,
        (lo, hi, count): (f64, f64, usize),
        (orders, window): (&[f64], f64),
    ) -> Self {
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        Self {
            tracking: Tracking::new(system, speed.clone(), ratio, orders, window),
            speed,
            ratio,
            lo,
            width: (hi - lo) / count as f64,
            count,
            current: None,
            bins: vec![None; count],
        }
    }

    /// The bin of the speed at `t`.
    pub(super) fn bin(&self, t: f64) -> usize {
        let rpm = self.ratio * self.speed.mean(t, Side::After).1 * 30.0 / std::f64::consts::PI;
        let k = ((rpm - self.lo) / self.width).floor();
        (k.max(0.0) as usize).min(self.count - 1)
    }

    fn add(&mut self, system: &Drivetrain, monitor: &MeshMonitor, state: &State<'_>) {
        self.tracking.push(system, state);
        let bin = self.bin(state.t);
        if self.current.as_ref().is_some_and(|(b, _)| *b != bin) {
            self.close(state.t, monitor);
        }
        let current = self
            .current
            .get_or_insert_with(|| (bin, Meter::open(state.t, system, monitor)));
        current.1.add(system, state);
    }

    /// Closes the bin the speed is in at `t` (the run's end).
    pub(super) fn close(&mut self, t: f64, monitor: &MeshMonitor) {
        if let Some((b, meter)) = self.current.take() {
            self.bins[b] = Some(meter.close(t, monitor));
        }
    }

    /// The bins' metrics and the windows tracked.
    pub(super) fn finish(self) -> (Vec<Option<Moments>>, Vec<TrackedWindow>) {
        (self.bins, self.tracking.finish())
    }
}

impl Sampler for RampWatch {
    fn start(&mut self, system: &Drivetrain, monitor: &MeshMonitor, state: &State<'_>) {
        self.add(system, monitor, state);
    }

    fn sample(
        &mut self,
        system: &Drivetrain,
        monitor: &MeshMonitor,
        _step: u64,
        state: &State<'_>,
    ) -> ControlFlow<()> {
        self.add(system, monitor, state);
        ControlFlow::Continue(())
    }
}

/// A watch of a run-up's run, which reads the impact monitor's totals as it goes: the initial
/// state and every grid point, with the monitor that has seen the run up to there.
pub(super) trait Sampler {
    /// The initial state.
    fn start(&mut self, system: &Drivetrain, monitor: &MeshMonitor, state: &State<'_>);
    /// A grid point; `Break` stops the run.
    fn sample(
        &mut self,
        system: &Drivetrain,
        monitor: &MeshMonitor,
        step: u64,
        state: &State<'_>,
    ) -> ControlFlow<()>;
}

/// A [`Sampler`] with the impact monitor it reads, which sees every part of the run first.
pub(super) struct Monitored<W> {
    /// The impact monitor.
    pub monitor: MeshMonitor,
    /// The watch.
    pub watch: W,
}

impl<W> Monitored<W> {
    pub(super) fn new(watch: W) -> Self {
        Self {
            monitor: MeshMonitor::new(),
            watch,
        }
    }
}

impl<W: Sampler> Observer<Drivetrain> for Monitored<W> {
    fn initial(&mut self, system: &Drivetrain, run: &Run, state: &State<'_>) -> ControlFlow<()> {
        let flow = self.monitor.initial(system, run, state);
        self.watch.start(system, &self.monitor, state);
        flow
    }

    fn substep(&mut self, system: &Drivetrain, step: &Substep<'_>) {
        self.monitor.substep(system, step);
    }

    fn event(&mut self, system: &Drivetrain, event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.monitor.event(system, event, state)
    }

    fn step(&mut self, system: &Drivetrain, step: u64, state: &State<'_>) -> ControlFlow<()> {
        let _ = self.monitor.step(system, step, state);
        self.watch.sample(system, &self.monitor, step, state)
    }
}
