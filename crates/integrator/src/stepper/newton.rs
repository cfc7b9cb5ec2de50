//! One step attempt: the Newton-Raphson solve of seed eqs. 3-7 into the trial vectors.

use super::{Committed, Stepper, Trial, first_non_finite, norm_inf};
use crate::Stats;
use crate::linear::{Factor, Matrices};
use crate::lu::ZeroPivot;
use crate::lu::{at_size, size};
use crate::residual::{At, Side, classify};
use crate::tangent_cache::TangentCache;
use crate::{Error, Newmark, Residual};

/// A linear step is accepted after its first Newton iteration when no diagonal entry of the
/// effective matrix outweighs the inertia's by more than this: the solve's round-off grows with
/// that ratio (about `beta Omega^2` for a mode with `Omega = omega dt`), and beyond it a second
/// iteration refines the solution (iterative refinement; Golub & Van Loan, Matrix
/// Computations, 4th ed., sec. 3.5.3).
const ONE_ITERATION_RATIO: f64 = 16.0;

/// Whether a step attempt may take and leave a factorization in the tangent cache.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Cache {
    /// A step of a usual length: worth a cache entry.
    Use,
    /// A trial length of its own (an event search): factorize aside.
    Bypass,
}

/// The largest relative residual a Newton step whose increment has reached round-off may be
/// accepted with: a floor that no iteration lowers, far below any error the step makes.
const STALL_RESIDUAL: f64 = 1e-8;

impl<R: Residual> Stepper<R> {
    /// Solves the step to `t1` into the trial vectors, leaving the committed state untouched;
    /// the load is balanced on `side` of `t1` (`Before` when `t1` is a load breakpoint).
    ///
    /// On a frozen regime of a system linear in each regime the residual is linear in the
    /// acceleration and the tangent exact, so the first Newton increment solves the step to
    /// round-off: the step is accepted after it, without a confirming iteration, unless the
    /// effective matrix is stiff enough against the inertia (`ONE_ITERATION_RATIO`) for the
    /// round-off to matter.
    pub(super) fn try_step(&mut self, t1: f64, side: Side, cache: Cache) -> Result<usize, Error> {
        // The vector loops of a small system at a constant length: unrolled, without bounds
        // checks (the same operations in the same order as the general loop).
        at_size!(self.now.u.len(), self.try_step_n(t1, side, cache))
    }

    /// [`Self::try_step`] for `N` DOFs (any number when `N` is 0).
    fn try_step_n<const N: usize>(
        &mut self,
        t1: f64,
        side: Side,
        cache: Cache,
    ) -> Result<usize, Error> {
        let Newmark { gamma, beta, .. } = self.scheme;
        let dt = t1 - self.now.t;
        let frozen = self.events.locate || self.now.regime.is_empty();
        let plan = Plan {
            t1,
            step: self.now.step + 1,
            weights: Weights::of(self.scheme, dt),
            frozen,
            cache,
        };
        let now = &self.now;
        self.trial
            .predict::<N>((&now.u, &now.v, &now.a), (gamma, beta, dt));
        if !self.prescribed.is_empty() {
            let tr = &mut self.trial;
            self.system
                .prescribed_motion(t1, side, &mut tr.u, &mut tr.v, &mut tr.a);
        }
        self.system.external_force(t1, side, &mut self.trial.f);
        let mut measures = Measures {
            residual: f64::INFINITY,
            rel_residual: f64::INFINITY,
            rel_increment: f64::INFINITY,
        };
        for iter in 1..=self.newton.max_iter {
            if self.iterate::<N>(&plan, iter, &mut measures)? {
                self.stats.iterations += iter as u64;
                self.stats.max_iterations = self.stats.max_iterations.max(iter);
                return Ok(iter);
            }
        }
        self.stats.iterations += self.newton.max_iter as u64;
        Err(Error::NotConverged {
            t: t1,
            step: plan.step,
            iter: self.newton.max_iter,
            residual: measures.residual,
            rel_residual: measures.rel_residual,
            rel_increment: measures.rel_increment,
            tol: self.newton.tol,
        })
    }

    /// Newton iteration `iter` of the step of `plan`: the residual, eq. 4, at the iterate, the
    /// effective matrix, eq. 6 (times beta dt^2, with the alpha weights), the increment, eq. 5,
    /// and the corrector, eq. 7; whether the step has converged, with its `measures`.
    ///
    /// A system linear in each regime has a matrix that depends on the regime and the step
    /// alone: factorized once per regime the forces follow (the frozen one, or the signs at the
    /// iterate), then reused. Modified Newton keeps the first iteration's matrix for the rest
    /// of the step. On such a system the first increment solves the step exactly when the
    /// regime holds: always on a frozen one, and without location when the signs at the new
    /// iterate are those the forces followed; the step is then accepted without a second
    /// residual.
    #[inline(always)]
    fn iterate<const N: usize>(
        &mut self,
        plan: &Plan,
        iter: usize,
        measures: &mut Measures,
    ) -> Result<bool, Error> {
        let n = size::<N>(self.now.u.len());
        let Weights { cu, cv, wm, wf } = plan.weights;
        let (system, tr, now) = (&self.system, &mut self.trial, &self.now);
        if !plan.frozen {
            tr.follow_signs(system, now, plan.t1, iter);
        }
        let at = At {
            t: plan.t1,
            regime: if plan.frozen { &now.regime } else { &tr.regime },
            history: &now.history,
        };
        system.internal_force(&at, &tr.u, &tr.v, &mut tr.p);
        self.stats.residual_evals += 1;
        let mass = (iter > 1).then_some(&self.matrices);
        negated_residual::<N>(
            (&mut tr.x, &mut tr.ma),
            (&tr.p, &tr.f, &tr.a),
            mass,
            (wm, wf),
            &self.alpha_history,
        );
        // A prescribed DOF's equation holds with its reaction: it has no increment.
        for &i in &self.prescribed {
            tr.x[i] = 0.0;
        }
        let coeffs = [wm, wf * cu, wf * cv];
        let cached = self.cache.as_mut().filter(|_| plan.cache == Cache::Use);
        let own = (&mut self.lu, &mut self.lu_note);
        let refactor = iter == 1 || !self.newton.modified;
        let (factor, note, fresh, slot) =
            select(cached, own, refactor, (at.regime, &coeffs), &mut self.stats);
        if fresh {
            let (u, v, held) = (&tr.u, &tr.v, &self.held);
            *note = effective(
                &mut self.matrices,
                factor,
                system,
                &at,
                (u, v),
                coeffs,
                held,
            )
            .map_err(|z| Error::singular_tangent(plan.t1, plan.step, iter, z))?;
            self.stats.tangent_evals += 1;
            self.stats.factorizations += 1;
        }
        let well_posed = self.linear_in_regime && *note <= ONE_ITERATION_RATIO;
        let exact = plan.frozen && well_posed;
        let tol = self.newton.tol;
        let mut residual_ok = true;
        if !exact {
            let force_scale;
            (measures.residual, force_scale) = tr.residual_scale::<N>();
            measures.rel_residual = measures.residual / force_scale;
            residual_ok = measures.residual <= tol * force_scale;
        }
        self.matrices.solve(factor, &mut tr.x);
        if fresh && let (Some(i), Some(c)) = (slot, self.cache.as_mut()) {
            c.commit(i, coeffs);
        }
        if !tr.correct::<N>(cu, cv)
            && let Some(dof) = first_non_finite(&[&tr.u[..n], &tr.v[..n], &tr.a[..n]])
        {
            return Err(Error::NonFinite {
                t: plan.t1,
                step: plan.step,
                iter,
                dof,
            });
        }
        let last = iter == self.newton.max_iter;
        Ok(
            exact || (!plan.frozen && well_posed && tr.signs_hold(system, now, plan.t1)) || {
                let (increment, disp_scale) = tr.increment::<N>(cu, &now.u);
                measures.rel_increment = increment / disp_scale;
                let residual = (residual_ok, measures.rel_residual);
                small_increment(increment, disp_scale, residual, last, tol)
            },
        )
    }
}

/// Assembles and factorizes the effective matrix `c0 M + cu K_t + cv C_t` (`coeffs`) at
/// `(u, v)` into `factor`, without the tangent's rows and columns of the DOFs `held`; the
/// largest ratio of a diagonal entry to its inertia part ([`Matrices::factor`]). Kept out of
/// line: a step that reuses its factorization, the usual one, does not carry its code.
#[inline(never)]
pub(super) fn effective<R: Residual>(
    matrices: &mut Matrices,
    factor: &mut Factor,
    system: &R,
    at: &At<'_>,
    (u, v): (&[f64], &[f64]),
    [c0, cu, cv]: [f64; 3],
    held: &[bool],
) -> Result<f64, ZeroPivot> {
    if matrices.by_values() {
        matrices.factor_values(factor, c0, |values| {
            system.tangent_values(at, u, v, cu, cv, values);
        })
    } else {
        matrices.factor(factor, c0, |add| {
            tangent(system, at, (u, v), (cu, cv), held, add);
        })
    }
}

/// The system's tangent `cu K_t + cv C_t` at `(u, v)` into `add`, without the rows and
/// columns of the DOFs `held` (prescribed; empty when none is), which keep their inertia alone.
#[inline(always)]
fn tangent<R: Residual>(
    system: &R,
    at: &At<'_>,
    (u, v): (&[f64], &[f64]),
    (cu, cv): (f64, f64),
    held: &[bool],
    add: &mut dyn FnMut(usize, usize, f64),
) {
    if held.is_empty() {
        system.add_tangent(at, u, v, cu, cv, add);
    } else {
        system.add_tangent(at, u, v, cu, cv, &mut |i, j, x| {
            if !held[i] && !held[j] {
                add(i, j, x);
            }
        });
    }
}

/// What every Newton iteration of one step shares: the step's end and index, its weights,
/// whether its regime is frozen, and whether it may use the tangent cache.
struct Plan {
    t1: f64,
    step: u64,
    weights: Weights,
    frozen: bool,
    cache: Cache,
}

/// The last iteration's residual, relative residual and relative increment: what a step that
/// does not converge reports.
struct Measures {
    residual: f64,
    rel_residual: f64,
    rel_increment: f64,
}

impl Trial {
    /// Without location, the regime the forces of iteration `iter` follow: the signs at the
    /// iterate, which for the first iteration are the committed state's (the predictor's
    /// would cost an evaluation more, to be confirmed or corrected all the same), and after
    /// it are known where the last increment's were checked ([`Trial::signs_hold`]).
    #[inline(always)]
    fn follow_signs<R: Residual>(&mut self, system: &R, now: &Committed, t1: f64, iter: usize) {
        if iter == 1 {
            self.regime.copy_from_slice(&now.regime);
        } else if self.checked {
            self.regime.copy_from_slice(&self.check);
        } else {
            system.events(&now.at_time(t1), &self.u, &self.v, &mut self.g);
            classify(&self.g, &mut self.regime);
        }
        self.signs_at_end = false;
        self.checked = false;
    }

    /// Whether the signs at the iterate an increment reached are those the forces followed:
    /// on a system linear in each regime the increment then solved the step exactly. The
    /// signs are kept for the next iteration, and for the commit when they hold.
    #[inline(always)]
    fn signs_hold<R: Residual>(&mut self, system: &R, now: &Committed, t1: f64) -> bool {
        system.events(&now.at_time(t1), &self.u, &self.v, &mut self.g);
        classify(&self.g, &mut self.check);
        self.checked = true;
        self.signs_at_end = self.check == self.regime;
        self.signs_at_end
    }

    /// The predictor, eq. 3: zero acceleration, displacement and velocity from the committed
    /// state `(u, v, a)` over the step `dt`.
    #[inline(always)]
    fn predict<const N: usize>(
        &mut self,
        (u, v, a): (&[f64], &[f64], &[f64]),
        (gamma, beta, dt): (f64, f64, f64),
    ) {
        let n = size::<N>(u.len());
        self.a[..n].fill(0.0);
        for (((u1, v1), u0), (v0, a0)) in self.u[..n]
            .iter_mut()
            .zip(&mut self.v[..n])
            .zip(&u[..n])
            .zip(v[..n].iter().zip(&a[..n]))
        {
            *v1 = v0 + (1.0 - gamma) * dt * a0;
            *u1 = u0 + dt * v0 + (0.5 - beta) * dt * dt * a0;
        }
    }

    /// The residual's largest entry and the forces' it is measured against: the largest of
    /// `F`, `P` and `M a`.
    #[inline(always)]
    fn residual_scale<const N: usize>(&self) -> (f64, f64) {
        let n = size::<N>(self.u.len());
        let scale = norm_inf(&self.f[..n])
            .max(norm_inf(&self.p[..n]))
            .max(norm_inf(&self.ma[..n]));
        (norm_inf(&self.x[..n]), scale)
    }

    /// The corrector, eq. 7, by the acceleration increment in `x`; whether every value written
    /// is finite, checked as the values are written: `x * 0` is zero for a finite `x` and NaN
    /// otherwise (reading the vectors back after the loop would wait on the stores just made).
    #[inline(always)]
    fn correct<const N: usize>(&mut self, cu: f64, cv: f64) -> bool {
        let n = size::<N>(self.u.len());
        let mut probe = 0.0;
        for (((a, v), u), da) in self.a[..n]
            .iter_mut()
            .zip(&mut self.v[..n])
            .zip(&mut self.u[..n])
            .zip(&self.x[..n])
        {
            *a += da;
            *v += cv * da;
            *u += cu * da;
            probe += *a * 0.0 + *v * 0.0 + *u * 0.0;
        }
        probe == 0.0
    }

    /// The displacement increment of the last correction (`cu` times the acceleration's) and
    /// the scale it is measured against: the largest `|u_{n+1}|` or `|u_{n+1} - u_n|`.
    #[inline(always)]
    fn increment<const N: usize>(&self, cu: f64, u0: &[f64]) -> (f64, f64) {
        let n = size::<N>(u0.len());
        let increment = cu * norm_inf(&self.x[..n]);
        let disp_scale = self.u[..n]
            .iter()
            .zip(&u0[..n])
            .fold(0.0f64, |m, (un1, un)| {
                m.max(un1.abs()).max((un1 - un).abs())
            });
        (increment, disp_scale)
    }
}

/// The residual, eq. 4, negated into `x` (with `M a` into `ma`), with the alpha weights
/// `(wm, wf)`: `(1 - alpha_m) M a + (1 - alpha_f) (P - F) + history`. Without `mass` (the first
/// iteration) the acceleration is the predictor's zero, and so is its inertia force. A
/// non-finite residual carries through the solve into the state, where it is caught.
#[inline(always)]
fn negated_residual<const N: usize>(
    (x, ma): (&mut [f64], &mut [f64]),
    (p, f, a): (&[f64], &[f64], &[f64]),
    mass: Option<&Matrices>,
    (wm, wf): (f64, f64),
    alpha_history: &[f64],
) {
    let n = size::<N>(x.len());
    let forces = p[..n].iter().zip(&f[..n]).zip(&alpha_history[..n]);
    match mass {
        None => {
            ma[..n].fill(0.0);
            for (x, ((p, f), h)) in x[..n].iter_mut().zip(forces) {
                *x = -(wf * (p - f) + h);
            }
        }
        Some(m) => {
            m.mass_product(a, ma);
            for ((x, ma), ((p, f), h)) in x[..n].iter_mut().zip(&ma[..n]).zip(forces) {
                *x = -(wm * ma + wf * (p - f) + h);
            }
        }
    }
}

/// The factorization a Newton iteration solves with, with its note (the stiffness ratio of
/// [`ONE_ITERATION_RATIO`]), whether it is to be made afresh, and its slot in the cache:
/// from `cached` (a frozen regime's step of a usual length) the entry of the regime and
/// coefficients, or a slot for them; otherwise the stepper's `own`, made again when
/// `refactor`.
#[inline(always)]
fn select<'a>(
    cached: Option<&'a mut TangentCache>,
    own: (&'a mut Factor, &'a mut f64),
    refactor: bool,
    (regime, coeffs): (&[bool], &[f64; 3]),
    stats: &mut Stats,
) -> (&'a mut Factor, &'a mut f64, bool, Option<usize>) {
    match cached {
        Some(c) => match c.find(regime, coeffs) {
            Some(i) => {
                stats.cache_hits += 1;
                let (f, note) = c.entry(i);
                (f, note, false, Some(i))
            }
            None => {
                let i = c.slot(regime);
                let (f, note) = c.entry(i);
                (f, note, true, Some(i))
            }
        },
        None => (own.0, own.1, refactor, None),
    }
}

/// The step's weights: the displacement and velocity change per unit acceleration change
/// (`cu = beta dt^2`, `cv = gamma dt`: eq. 7 times beta dt^2) and the alpha weights of the
/// inertia and the forces (`wm = 1 - alpha_m`, `wf = 1 - alpha_f`).
#[derive(Clone, Copy)]
struct Weights {
    cu: f64,
    cv: f64,
    wm: f64,
    wf: f64,
}

impl Weights {
    #[inline(always)]
    fn of(scheme: Newmark, dt: f64) -> Self {
        Self {
            cu: scheme.beta * dt * dt,
            cv: scheme.gamma * dt,
            wm: 1.0 - scheme.alpha_m,
            wf: 1.0 - scheme.alpha_f,
        }
    }
}

/// Whether a Newton iteration has converged on its displacement `increment` (against
/// `disp_scale`) with the residual test's outcome and relative residual; on the `last`
/// iteration a stalled increment is accepted too. An increment at the round-off of `u` cannot
/// lower the residual further: an element's own cancellation (a stiff bond's `k_s (x - z)` far
/// from the origin) sets a floor under it. At the last iteration such a step is accepted with
/// its residual still within `STALL_RESIDUAL` of the forces, where it would otherwise fail;
/// every step that converges before that is left as it was.
#[inline(always)]
fn small_increment(
    increment: f64,
    disp_scale: f64,
    (residual_ok, rel_residual): (bool, f64),
    last: bool,
    tol: f64,
) -> bool {
    let stalled =
        last && increment <= 4.0 * f64::EPSILON * disp_scale && rel_residual <= STALL_RESIDUAL;
    (residual_ok || stalled) && increment <= tol * disp_scale
}
