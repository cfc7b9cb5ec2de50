//! The drivers that chain step attempts into a run: a single step, the fixed grid, adaptive
//! steps, halving of failed steps, and the commit that both share.

use super::ladder;
use super::newton::Cache;
use super::{Adaptive, Known, State, Stepper, TimeGrid, norm_inf};
use crate::residual::{Side, classify};
use crate::{Error, Observer, Residual, Run, RunEnd, Substep};

/// Regime switches allowed at one instant before the stepper stops locating there and lets
/// the state's signs decide (a grazing contact that would otherwise chatter).
const MAX_SWITCHES_AT_ONCE: u32 = 4;

/// Where an adaptive run is between two steps: its options and end, the step to try next, the
/// steps accepted, and what the controller remembers of the last ones. Part of a run's saved
/// state: an adaptive run resumed with it takes the steps it would have taken.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adapting {
    adaptive: Adaptive,
    /// The run's end time.
    pub t_end: f64,
    /// How close to the end counts as there (s), fixed at the run's start.
    snap: f64,
    /// The step to try next (s).
    h: f64,
    /// Accepted steps so far.
    pub k: u64,
    /// Regime switches at the current instant.
    switches_here: u32,
    /// Whether the last accepted step ended at a located event.
    after_event: bool,
}

/// What became of a converged trial step.
enum Accepted {
    /// It left its regime: a shorter step was committed to the crossing, costing these extra
    /// Newton iterations; the step to the original end is still to be taken.
    Landed(usize),
    /// It was committed whole.
    Committed,
}

impl<R: Residual> Stepper<R> {
    /// Advances the state by `dt`, returning the Newton iterations spent (on every part of the
    /// step: halves, landings on breakpoints and events).
    ///
    /// A breakpoint of the load within `1e-9 dt` of the step's end replaces that end.
    ///
    /// # Errors
    /// [`Error::TimeStep`] for a `dt` that is not positive and finite; otherwise the step's
    /// failure ([`Error::NotConverged`], [`Error::NonFinite`], [`Error::SingularTangent`]) once
    /// halving could not cure it, in which case the state is left where the failing part began.
    pub fn step(&mut self, dt: f64) -> Result<usize, Error> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::TimeStep { dt });
        }
        self.step_to(self.now.t + dt, &mut ())
    }

    /// Advances the state to `t1` (after the current time), calling `observer` at every
    /// located event and committed substep on the way, but not [`Observer::step`]; returns the
    /// Newton iterations spent. For drivers that choose their own points (a co-simulation's
    /// communication steps).
    ///
    /// # Errors
    /// As [`Stepper::step`].
    pub fn advance_to<O: Observer<R>>(
        &mut self,
        t1: f64,
        observer: &mut O,
    ) -> Result<usize, Error> {
        if !(t1.is_finite() && t1 > self.now.t) {
            return Err(Error::TimeStep {
                dt: t1 - self.now.t,
            });
        }
        self.stop = false;
        self.step_to(t1, observer)
    }

    /// What observers are told of a run that starts now and ends at `t_end`.
    pub fn run_info(&self, t_end: f64, adaptive: bool) -> Run {
        Run {
            t0: self.now.t,
            t_end,
            located: self.events.locate,
            adaptive,
        }
    }

    /// Steps from the current time over `grid` (whose `t0` should be the current time), calling
    /// `observer` on the current state, at every located event and at every grid point
    /// `k = 1..=steps`.
    ///
    /// # Errors
    /// The first step failure; the steps before it stay committed and observed.
    pub fn run<O: Observer<R>>(
        &mut self,
        grid: &TimeGrid,
        mut observer: O,
    ) -> Result<RunEnd, Error> {
        let run = self.run_info(grid.time(grid.steps()), false);
        if observer
            .initial(&self.system, &run, &self.state())
            .is_break()
        {
            return Ok(RunEnd::Stopped { step: 0 });
        }
        self.run_grid(grid, 1..=grid.steps(), observer)
    }

    /// Steps to the grid points `steps` of `grid` in turn (the state at the point before the
    /// first), calling `observer` at every located event and grid point but not
    /// [`Observer::initial`]: a part of [`Stepper::run`], which a run split into parts (with a
    /// checkpoint between them) repeats without changing a step.
    ///
    /// # Errors
    /// As [`Stepper::run`].
    pub fn run_grid<O: Observer<R>>(
        &mut self,
        grid: &TimeGrid,
        steps: std::ops::RangeInclusive<u64>,
        mut observer: O,
    ) -> Result<RunEnd, Error> {
        self.stop = false;
        for k in steps {
            self.step_to(grid.time(k), &mut observer)?;
            if self.observe_step(&mut observer, k) {
                return Ok(RunEnd::Stopped { step: k });
            }
        }
        Ok(RunEnd::Finished)
    }

    /// Steps from the current time to `t_end` with steps chosen by the local error estimate of
    /// Zienkiewicz & Xie (Earthquake Eng. Struct. Dyn. 20, 1991),
    /// `e = (beta - 1/6) dt^2 (a_{n+1} - a_n)`: a step is accepted when
    /// `|e|_inf <= tol max(|u_n|_inf, |u_{n+1}|_inf)`, and the next is
    /// `dt (tol / err)^(1/3)` times 0.9, at most 5 times and at least a fifth of the last,
    /// taken down to the ladder `dt_max 2^(-k/4)` (`ladder::next`) and within
    /// `[dt_min, dt_max]`. Load breakpoints and (with [`super::Events::locate`]) events
    /// are landed on as on a grid. `observer.step` sees every accepted step, numbered from 1;
    /// `dt0` is the first step tried.
    ///
    /// # Errors
    /// [`Error::Adaptive`] for invalid options; a step failure that persists at `dt_min`.
    pub fn run_adaptive<O: Observer<R>>(
        &mut self,
        t_end: f64,
        dt0: f64,
        adaptive: &Adaptive,
        mut observer: O,
    ) -> Result<RunEnd, Error> {
        let mut controller = self.adapting(t_end, dt0, adaptive)?;
        let run = self.run_info(t_end, true);
        if observer
            .initial(&self.system, &run, &self.state())
            .is_break()
        {
            return Ok(RunEnd::Stopped { step: 0 });
        }
        let end = self.adapt(&mut controller, f64::INFINITY, observer)?;
        Ok(end.unwrap_or(RunEnd::Finished))
    }

    /// The controller of an adaptive run from the current time to `t_end` (see
    /// [`Stepper::run_adaptive`]), before its first step.
    ///
    /// # Errors
    /// As [`Stepper::run_adaptive`].
    pub fn adapting(&self, t_end: f64, dt0: f64, adaptive: &Adaptive) -> Result<Adapting, Error> {
        let adaptive = adaptive.validate(self.scheme)?;
        if !(t_end.is_finite() && t_end > self.now.t && dt0.is_finite() && dt0 > 0.0) {
            return Err(Error::TimeStep { dt: dt0 });
        }
        Ok(Adapting {
            adaptive,
            t_end,
            snap: 1e-12 * (t_end - self.now.t),
            h: dt0.clamp(adaptive.dt_min, adaptive.dt_max),
            k: 0,
            switches_here: 0,
            after_event: false,
        })
    }

    /// Takes adaptive steps under `controller` (from [`Stepper::adapting`]) until its end, or
    /// until an accepted step ends at or after `pause` (`None`: paused there, to go on with the
    /// same controller as if never paused). [`Observer::initial`] is not called.
    ///
    /// # Errors
    /// As [`Stepper::run_adaptive`].
    pub fn adapt<O: Observer<R>>(
        &mut self,
        controller: &mut Adapting,
        pause: f64,
        mut observer: O,
    ) -> Result<Option<RunEnd>, Error> {
        self.stop = false;
        let Adapting {
            adaptive,
            t_end,
            snap,
            ..
        } = *controller;
        let weight = (self.scheme.beta - 1.0 / 6.0).abs();
        let c = controller;
        while self.now.t < t_end - snap {
            let mut t1 = (self.now.t + c.h).min(t_end);
            if t_end - t1 < adaptive.dt_min.min(snap.max(f64::MIN_POSITIVE)) {
                t1 = t_end;
            }
            let mut side = Side::After;
            if let Some(b) = self.next_breakpoint()
                && b <= t1 + 1e-9 * (t1 - self.now.t)
            {
                t1 = b;
                side = Side::Before;
            }
            let h_try = t1 - self.now.t;
            // Whether the step may still shrink: `t1 - t` rounds, so a step asked for at
            // `dt_min` may come out an ulp longer, and testing `h_try` would reject it forever.
            let may_shrink = c.h > adaptive.dt_min && h_try > adaptive.dt_min;
            match self.try_step(t1, side, Cache::Use) {
                Err(e) if e.is_step_failure() && may_shrink => {
                    self.stats.retries += 1;
                    c.h = (0.5 * h_try).max(adaptive.dt_min);
                    continue;
                }
                Err(e) => return Err(e),
                Ok(_) => {}
            }
            let err = self.local_error(weight, h_try, adaptive.tol);
            if err > 1.0 && may_shrink {
                self.stats.rejected += 1;
                self.stats.rejected_after_event += u64::from(c.after_event);
                c.h = ladder::next(h_try, err, &adaptive);
                continue;
            }
            // A step that leaves its regime ends at the crossing instead, which the observer
            // sees as an event; the next step starts from there.
            let landed = self.accept(t1, side, &mut c.switches_here, &mut observer)?;
            if let Accepted::Landed(_) = landed {
                if self.stop {
                    return Ok(Some(RunEnd::Stopped { step: c.k }));
                }
                c.after_event = true;
                continue;
            }
            c.after_event = false;
            if side == Side::Before {
                self.restart()?;
            }
            c.k += 1;
            if self.observe_step(&mut observer, c.k) {
                return Ok(Some(RunEnd::Stopped { step: c.k }));
            }
            c.h = ladder::next(h_try, err, &adaptive);
            if self.now.t >= pause && self.now.t < t_end - snap {
                return Ok(None);
            }
        }
        Ok(Some(RunEnd::Finished))
    }

    /// The local error estimate of the trial step of length `h` (Zienkiewicz & Xie 1991,
    /// `|weight dt^2 (a_{n+1} - a_n)|_inf`, `weight = |beta - 1/6|`) against `tol` times the
    /// displacement scale `max(|u_n|_inf, |u_{n+1}|_inf)`: accepted at most 1. The DOFs of
    /// prescribed motion are left out of both: their motion is exact, not integrated.
    #[inline]
    fn local_error(&self, weight: f64, h: f64, tol: f64) -> f64 {
        let (scale, change) = if self.held.is_empty() {
            let scale = norm_inf(&self.now.u).max(norm_inf(&self.trial.u));
            let change = self
                .trial
                .a
                .iter()
                .zip(&self.now.a)
                .fold(0.0f64, |m, (a1, a0)| m.max((a1 - a0).abs()));
            (scale, change)
        } else {
            let free = |i: &usize| !self.held[*i];
            let n = self.now.u.len();
            (0..n).filter(free).fold((0.0f64, 0.0f64), |(s, c), i| {
                let scale = self.now.u[i].abs().max(self.trial.u[i].abs());
                (s.max(scale), c.max((self.trial.a[i] - self.now.a[i]).abs()))
            })
        };
        change * weight * h * h / (tol * scale.max(f64::MIN_POSITIVE))
    }

    /// Shows the committed state to the observer as step `k`; whether the run should stop.
    fn observe_step<O: Observer<R>>(&mut self, observer: &mut O, k: u64) -> bool {
        observer.step(&self.system, k, &self.now.view()).is_break() || self.stop
    }

    /// Advances to `t1`, landing on every load breakpoint on the way; returns the Newton
    /// iterations spent.
    fn step_to<O: Observer<R>>(&mut self, t1: f64, observer: &mut O) -> Result<usize, Error> {
        let snap = 1e-9 * (t1 - self.now.t);
        let mut iterations = 0;
        loop {
            let (target, side) = match self.next_breakpoint() {
                Some(b) if b <= t1 + snap => (b, Side::Before),
                _ => (t1, Side::After),
            };
            iterations += self.advance(target, side, 0, observer)?;
            if side == Side::Before {
                self.restart()?;
            }
            if target >= t1 - snap {
                return Ok(iterations);
            }
        }
    }

    /// Steps to `t1` (balanced on `side` of it), landing on each located event on the way; a
    /// failed step is retried as two halves down to `max_halvings` levels (`level` counts
    /// them), and if that fails the state is restored to where the failing part began.
    fn advance<O: Observer<R>>(
        &mut self,
        t1: f64,
        side: Side,
        level: u32,
        observer: &mut O,
    ) -> Result<usize, Error> {
        let mut iterations = 0;
        let mut switches_here = 0;
        loop {
            match self.try_step(t1, side, Cache::Use) {
                Ok(it) => {
                    iterations += it;
                    match self.accept(t1, side, &mut switches_here, observer)? {
                        Accepted::Landed(extra) => iterations += extra,
                        Accepted::Committed => return Ok(iterations),
                    }
                }
                Err(e) if e.is_step_failure() && level < self.newton.max_halvings => {
                    if level == 0 {
                        self.backup.copy_from(&self.now);
                    }
                    self.stats.retries += 1;
                    let mid = 0.5 * (self.now.t + t1);
                    let halves = self
                        .advance(mid, Side::After, level + 1, observer)
                        .and_then(|first| Ok(first + self.advance(t1, side, level + 1, observer)?));
                    match halves {
                        Ok(it) => return Ok(iterations + it),
                        Err(e) => {
                            if level == 0 {
                                self.now.copy_from(&self.backup);
                                self.start_known = Known::default();
                            }
                            return Err(e);
                        }
                    }
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// With a converged trial step to `t1`: lands on the first event inside it, or commits it
    /// whole. `switches` counts the switches at the current instant: past
    /// `MAX_SWITCHES_AT_ONCE` a chattering graze is not located again, the step is committed
    /// and the state's own signs decide the regime.
    fn accept<O: Observer<R>>(
        &mut self,
        t1: f64,
        side: Side,
        switches: &mut u32,
        observer: &mut O,
    ) -> Result<Accepted, Error> {
        let locate = self.events.locate && !self.now.regime.is_empty();
        let checked = locate && *switches < MAX_SWITCHES_AT_ONCE;
        if checked {
            let t_before = self.now.t;
            if let Some(extra) = self.land_on_event(t1, observer)? {
                *switches = if self.now.t == t_before {
                    *switches + 1
                } else {
                    0
                };
                return Ok(Accepted::Landed(extra));
            }
        }
        self.commit(t1, side, observer);
        if checked {
            // The trial's end, whose event values the check evaluated, is the next step's start.
            std::mem::swap(&mut self.g_start, &mut self.g_end);
            std::mem::swap(&mut self.rate_start, &mut self.rate_end);
            self.start_known = Known {
                g: true,
                rates: self.rate_end_known,
            };
        }
        if locate && *switches >= MAX_SWITCHES_AT_ONCE {
            self.system
                .events(&self.now.at(), &self.now.u, &self.now.v, &mut self.g_end);
            classify(&self.g_end, &mut self.now.regime);
        }
        *switches = 0;
        Ok(Accepted::Committed)
    }

    /// Makes the trial step to `t1` (balanced on `side` of it) the committed state, commits
    /// the history variables and shows the step to the observer ([`Observer::substep`]).
    /// Without event location the new regime is the signs of the event functions at the end.
    pub(super) fn commit<O: Observer<R>>(&mut self, t1: f64, side: Side, observer: &mut O) {
        self.start_known = Known::default();
        let tr = &mut self.trial;
        std::mem::swap(&mut self.now.u, &mut tr.u);
        std::mem::swap(&mut self.now.v, &mut tr.v);
        std::mem::swap(&mut self.now.a, &mut tr.a);
        let t0 = std::mem::replace(&mut self.now.t, t1);
        self.now.step += 1;
        self.stats.steps += 1;
        self.regime_before.copy_from_slice(&self.now.regime);
        if !self.events.locate && !self.now.regime.is_empty() {
            if tr.signs_at_end {
                // The accepting iteration evaluated them at this state, as seen from here.
                self.g_end.copy_from_slice(&tr.g);
                self.now.regime.copy_from_slice(&tr.check);
            } else {
                self.system.events(
                    &self.now.at_time(t1),
                    &self.now.u,
                    &self.now.v,
                    &mut self.g_end,
                );
                classify(&self.g_end, &mut self.now.regime);
            }
        }
        if !self.now.history.is_empty() {
            tr.history.copy_from_slice(&self.now.history);
            self.system
                .commit_history(&self.now.at(), &self.now.u, &self.now.v, &mut tr.history);
            std::mem::swap(&mut self.now.history, &mut tr.history);
        }
        // The trial buffers now hold the state the step started from (the history there is
        // the one before this commit).
        let start = State {
            t: t0,
            u: &tr.u,
            v: &tr.v,
            a: &tr.a,
            regime: &self.regime_before,
            history: &tr.history,
        };
        observer.substep(
            &self.system,
            &Substep {
                start,
                side,
                end: self.now.view(),
                load: &tr.f,
            },
        );
        self.refresh_alpha_history();
    }
}
