//! The stepper's whole state between two steps as one value: what a checkpoint, an FMU's saved
//! state or a continuation's next point is made of (OpenSees' `Domain::commit` and
//! `sendSelf`/`recvSelf`; FMI 2.0 sec. 2.1.8, `fmi2GetFMUstate`).

use serde::{Deserialize, Serialize};

use super::{Committed, Known, Stepper, newton};
use crate::residual::{At, classify};
use crate::tangent_cache::CacheKeys;
use crate::{Error, Residual, State, Stats};

/// The dynamic state of a system, owned: time, displacements, velocities, accelerations, the
/// branch of each event function and every element's committed history. What a continuation
/// carries from one parameter value to the next ([`Stepper::set_state`]); [`State`] is its
/// borrowed view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OwnedState {
    /// Time.
    pub t: f64,
    /// Displacements.
    pub u: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Accelerations.
    pub a: Vec<f64>,
    /// The active branch of each event function.
    pub regime: Vec<bool>,
    /// The committed history variables.
    pub history: Vec<f64>,
}

impl OwnedState {
    /// The borrowed view of this state.
    #[must_use]
    pub fn view(&self) -> State<'_> {
        State {
            t: self.t,
            u: &self.u,
            v: &self.v,
            a: &self.a,
            regime: &self.regime,
            history: &self.history,
        }
    }
}

impl State<'_> {
    /// An owned copy of this state.
    #[must_use]
    pub fn to_owned_state(&self) -> OwnedState {
        OwnedState {
            t: self.t,
            u: self.u.to_vec(),
            v: self.v.to_vec(),
            a: self.a.to_vec(),
            regime: self.regime.to_vec(),
            history: self.history.to_vec(),
        }
    }
}

/// Everything a [`Stepper`] carries from one step to the next: the committed state and step
/// count, the event functions and rates known at it, the alpha-weighted residual's history, the
/// counters, and the keys of the cached factorizations (made again on restore, so that a
/// restored run reuses exactly the matrices the uninterrupted one would). Its size depends on
/// the system's dimensions alone, never on how long it has run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepperSnapshot {
    /// The committed state.
    pub state: OwnedState,
    /// Steps committed so far.
    pub step: u64,
    /// The work counters so far.
    pub stats: Stats,
    regime_before: Vec<bool>,
    g_start: Vec<f64>,
    rate_start: Vec<f64>,
    known_g: bool,
    known_rates: bool,
    alpha_history: Vec<f64>,
    cache: Option<CacheKeys>,
}

impl<R: Residual> Stepper<R> {
    /// The stepper's whole state between two steps.
    #[must_use]
    pub fn snapshot(&self) -> StepperSnapshot {
        StepperSnapshot {
            state: self.now.view().to_owned_state(),
            step: self.now.step,
            stats: self.stats,
            regime_before: self.regime_before.clone(),
            g_start: self.g_start.clone(),
            rate_start: self.rate_start.clone(),
            known_g: self.start_known.g,
            known_rates: self.start_known.rates,
            alpha_history: self.alpha_history.clone(),
            cache: self.cache.as_ref().map(|c| c.keys()),
        }
    }

    /// Puts the stepper back where `snapshot` was taken: stepping on from here gives the same
    /// numbers, to the bit, as the run the snapshot came from. The cached factorizations are
    /// made again from their keys.
    ///
    /// # Errors
    /// [`Error::Snapshot`] when the snapshot's dimensions are not this system's, or a cached
    /// matrix can no longer be factorized (a snapshot of another system); the stepper is then
    /// left as it was before the call, but for its factorization cache, which is emptied.
    pub fn restore(&mut self, snapshot: &StepperSnapshot) -> Result<(), Error> {
        let s = &snapshot.state;
        let (n, ne, nh) = (
            self.now.u.len(),
            self.now.regime.len(),
            self.now.history.len(),
        );
        let fits = [
            s.u.len(),
            s.v.len(),
            s.a.len(),
            snapshot.alpha_history.len(),
        ]
        .iter()
        .all(|&l| l == n)
            && [
                s.regime.len(),
                snapshot.regime_before.len(),
                snapshot.g_start.len(),
                snapshot.rate_start.len(),
            ]
            .iter()
            .all(|&l| l == ne)
            && s.history.len() == nh;
        if !fits {
            return Err(Error::Snapshot {
                why: format!(
                    "it holds {} DOFs, {} event functions and {} history variables where the \
                     system has {n}, {ne} and {nh}",
                    s.u.len(),
                    s.regime.len(),
                    s.history.len()
                ),
            });
        }
        if let (Some(cache), Some(keys)) = (self.cache.as_mut(), snapshot.cache.as_ref()) {
            let (system, matrices, now) = (&self.system, &mut self.matrices, &s);
            let held = &self.held;
            let rebuilt = cache.restore(keys, |regime, coeffs, factor| {
                let at = At {
                    t: now.t,
                    regime,
                    history: &now.history,
                };
                newton::effective(
                    matrices,
                    factor,
                    system,
                    &at,
                    (&now.u, &now.v),
                    *coeffs,
                    held,
                )
                .ok()
            });
            if !rebuilt {
                return Err(Error::Snapshot {
                    why: "its cached effective matrices do not fit this system".to_owned(),
                });
            }
        } else if let Some(cache) = self.cache.as_mut() {
            cache.clear();
        }
        self.now.load(s, snapshot.step);
        self.regime_before.copy_from_slice(&snapshot.regime_before);
        self.g_start.copy_from_slice(&snapshot.g_start);
        self.rate_start.copy_from_slice(&snapshot.rate_start);
        self.start_known = Known {
            g: snapshot.known_g,
            rates: snapshot.known_rates,
        };
        self.alpha_history.copy_from_slice(&snapshot.alpha_history);
        self.stats = snapshot.stats;
        self.stop = false;
        Ok(())
    }

    /// Continues from `state` (of another run of a system of the same dimensions: the last
    /// point of a continuation) at time `t`, as a new start: the displacements, velocities,
    /// regime and history are taken, the acceleration is made consistent with the forces at
    /// `t` (as at a load breakpoint), the step count and counters are kept. For schemes whose
    /// step depends on the last acceleration only through the forces (every Newmark and
    /// alpha scheme here), this is the state a run would have reached there.
    ///
    /// # Errors
    /// [`Error::Snapshot`] for a state of other dimensions; [`Error::InitialState`] when the
    /// state or the acceleration is not finite.
    pub fn set_state(&mut self, t: f64, state: &State<'_>) -> Result<(), Error> {
        let (n, ne, nh) = (
            self.now.u.len(),
            self.now.regime.len(),
            self.now.history.len(),
        );
        if state.u.len() != n
            || state.v.len() != n
            || state.regime.len() != ne
            || state.history.len() != nh
        {
            return Err(Error::Snapshot {
                why: format!(
                    "the state holds {} DOFs, {} event functions and {} history variables where \
                     the system has {n}, {ne} and {nh}",
                    state.u.len(),
                    state.regime.len(),
                    state.history.len()
                ),
            });
        }
        if let Some(dof) = super::first_non_finite(&[state.u, state.v, state.history]) {
            return Err(Error::InitialState { t, dof });
        }
        self.now.t = t;
        self.now.u.copy_from_slice(state.u);
        self.now.v.copy_from_slice(state.v);
        self.now.history.copy_from_slice(state.history);
        self.now.regime.copy_from_slice(state.regime);
        if ne > 0 && !self.events.locate {
            // Without location the regime is the signs at the state, as after any step.
            let at = At {
                t,
                regime: state.regime,
                history: state.history,
            };
            self.system.events(&at, state.u, state.v, &mut self.g_start);
            classify(&self.g_start, &mut self.now.regime);
        }
        self.regime_before.copy_from_slice(&self.now.regime);
        self.start_known = Known::default();
        self.restart_acceleration()
            .map_err(|dof| Error::InitialState { t, dof })
    }
}

impl<R: Residual> Stepper<R> {
    /// Goes on at the committed time with `system` in place of the stepper's (the same model
    /// with other numbers between two steps: a friction level or a load changed by an FMU's
    /// master) from `state` (the committed one, its history carried over to `system`'s
    /// numbers): as [`Stepper::set_state`], the acceleration made consistent with the new
    /// forces; every cached factorization is dropped. Returns the system replaced.
    ///
    /// # Errors
    /// [`Error::Snapshot`] for a system of other dimensions or another mass matrix (its
    /// factorization is kept); as [`Stepper::set_state`]. The stepper is left as it was.
    pub fn replace_system(&mut self, system: R, state: &State<'_>) -> Result<R, Error> {
        let same = system.dim() == self.system.dim()
            && system.event_count() == self.system.event_count()
            && system.history_len() == self.system.history_len()
            && system.mass_entries() == self.system.mass_entries()
            && system.linear_in_regime() == self.linear_in_regime;
        if !same {
            return Err(Error::Snapshot {
                why: "the replacing system has other dimensions, events, history or masses".into(),
            });
        }
        let t = self.now.t;
        let old = std::mem::replace(&mut self.system, system);
        self.breakpoint = None;
        self.backup.copy_from(&self.now);
        if let Err(e) = self.set_state(t, state) {
            self.system = old;
            self.now.copy_from(&self.backup);
            self.regime_before.copy_from_slice(&self.now.regime);
            self.refresh_alpha_history();
            return Err(e);
        }
        self.lu_note = f64::INFINITY;
        self.set_tangent_cache(self.cache.is_some());
        Ok(old)
    }
}

impl Committed {
    /// Takes `state` and the step count `step` (of the same lengths as this state's buffers).
    fn load(&mut self, state: &OwnedState, step: u64) {
        self.t = state.t;
        self.step = step;
        self.u.copy_from_slice(&state.u);
        self.v.copy_from_slice(&state.v);
        self.a.copy_from_slice(&state.a);
        self.regime.copy_from_slice(&state.regime);
        self.history.copy_from_slice(&state.history);
    }
}
