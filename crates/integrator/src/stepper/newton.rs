//! One step attempt: the Newton-Raphson solve of seed eqs. 3-7 into the trial vectors.

use super::{Stepper, first_non_finite, norm_inf};
use crate::lu::size;
use crate::residual::{At, Side, classify};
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
        match self.now.u.len() {
            1 => self.try_step_n::<1>(t1, side, cache),
            2 => self.try_step_n::<2>(t1, side, cache),
            3 => self.try_step_n::<3>(t1, side, cache),
            4 => self.try_step_n::<4>(t1, side, cache),
            _ => self.try_step_n::<0>(t1, side, cache),
        }
    }

    /// [`Self::try_step`] for `N` DOFs (any number when `N` is 0).
    fn try_step_n<const N: usize>(
        &mut self,
        t1: f64,
        side: Side,
        cache: Cache,
    ) -> Result<usize, Error> {
        let n = size::<N>(self.now.u.len());
        let Newmark {
            gamma,
            beta,
            alpha_m,
            alpha_f,
        } = self.scheme;
        let dt = t1 - self.now.t;
        let step = self.now.step + 1;
        let tol = self.newton.tol;
        // Displacement and velocity change per unit acceleration change (eq. 7 times beta dt^2).
        let cu = beta * dt * dt;
        let cv = gamma * dt;
        let located = self.events.locate;
        let frozen = located || self.now.regime.is_empty();
        let linear = frozen && self.linear_in_regime;
        let system = &self.system;
        let tr = &mut self.trial;
        let now = &self.now;
        // Predictor, eq. 3.
        tr.a[..n].fill(0.0);
        for (((u1, v1), u0), (v0, a0)) in tr.u[..n]
            .iter_mut()
            .zip(&mut tr.v[..n])
            .zip(&now.u[..n])
            .zip(now.v[..n].iter().zip(&now.a[..n]))
        {
            *v1 = v0 + (1.0 - gamma) * dt * a0;
            *u1 = u0 + dt * v0 + (0.5 - beta) * dt * dt * a0;
        }
        system.external_force(t1, side, &mut tr.f);
        let (wm, wf) = (1.0 - alpha_m, 1.0 - alpha_f);
        let mut rel_residual = f64::INFINITY;
        let mut rel_increment = f64::INFINITY;
        let mut residual = f64::INFINITY;
        for iter in 1..=self.newton.max_iter {
            // The regime the forces follow: the frozen one, or the signs at the iterate.
            if !frozen {
                system.events(&now.at_time(t1), &tr.u, &tr.v, &mut tr.g);
                classify(&tr.g, &mut tr.regime);
            }
            let at = At {
                t: t1,
                regime: if frozen { &now.regime } else { &tr.regime },
                history: &now.history,
            };
            // Residual, eq. 4.
            system.internal_force(&at, &tr.u, &tr.v, &mut tr.p);
            self.stats.residual_evals += 1;
            // With the alpha weights: (1 - alpha_m) M a + (1 - alpha_f) (P - F) + history. The
            // predictor's acceleration is zero, so is its inertia force. A non-finite residual
            // carries through the solve into the state, where it is caught.
            let forces = tr.p[..n]
                .iter()
                .zip(&tr.f[..n])
                .zip(&self.alpha_history[..n]);
            if iter == 1 {
                tr.ma[..n].fill(0.0);
                for (x, ((p, f), h)) in tr.x[..n].iter_mut().zip(forces) {
                    *x = -(wf * (p - f) + h);
                }
            } else {
                self.matrices.mass_product(&tr.a, &mut tr.ma);
                for ((x, ma), ((p, f), h)) in tr.x[..n].iter_mut().zip(&tr.ma[..n]).zip(forces) {
                    *x = -(wm * ma + wf * (p - f) + h);
                }
            }
            // Effective matrix, eq. 6 (times beta dt^2, with the alpha weights), and increment,
            // eq. 5. On a frozen regime a system linear in each regime has a matrix that
            // depends on the regime and the step alone: factorized once, then reused. Modified
            // Newton keeps the first iteration's matrix for the rest of the step.
            let coeffs = [wm, wf * cu, wf * cv];
            let cached = self
                .cache
                .as_mut()
                .filter(|_| frozen && cache == Cache::Use);
            let (factor, note, fresh, slot) = match cached {
                Some(c) => match c.find(&now.regime, &coeffs) {
                    Some(i) => {
                        self.stats.cache_hits += 1;
                        let (f, note) = c.entry(i);
                        (f, note, false, Some(i))
                    }
                    None => {
                        let i = c.slot(&now.regime);
                        let (f, note) = c.entry(i);
                        (f, note, true, Some(i))
                    }
                },
                None => (
                    &mut self.lu,
                    &mut self.lu_note,
                    iter == 1 || !self.newton.modified,
                    None,
                ),
            };
            if fresh {
                let (u, v) = (&tr.u, &tr.v);
                *note = self
                    .matrices
                    .factor(factor, wm, |add| {
                        system.add_tangent(&at, u, v, wf * cu, wf * cv, add);
                    })
                    .map_err(|z| Error::SingularTangent {
                        t: t1,
                        step,
                        iter,
                        pivot: z.index,
                        value: z.value,
                    })?;
                self.stats.tangent_evals += 1;
                self.stats.factorizations += 1;
            }
            let exact = linear && *note <= ONE_ITERATION_RATIO;
            let mut residual_ok = true;
            if !exact {
                residual = norm_inf(&tr.x[..n]);
                let force_scale = norm_inf(&tr.f[..n])
                    .max(norm_inf(&tr.p[..n]))
                    .max(norm_inf(&tr.ma[..n]));
                rel_residual = residual / force_scale;
                residual_ok = residual <= tol * force_scale;
            }
            self.matrices.solve(factor, &mut tr.x);
            if fresh && let (Some(i), Some(c)) = (slot, self.cache.as_mut()) {
                c.commit(i, coeffs);
            }
            // Corrector, eq. 7, with the finiteness check on the values as they are written:
            // `x * 0` is zero for a finite `x` and NaN otherwise (reading the vectors back
            // after the loop would wait on the stores just made).
            let mut probe = 0.0;
            for (((a, v), u), da) in tr.a[..n]
                .iter_mut()
                .zip(&mut tr.v[..n])
                .zip(&mut tr.u[..n])
                .zip(&tr.x[..n])
            {
                *a += da;
                *v += cv * da;
                *u += cu * da;
                probe += *a * 0.0 + *v * 0.0 + *u * 0.0;
            }
            if probe != 0.0
                && let Some(dof) = first_non_finite(&[&tr.u[..n], &tr.v[..n], &tr.a[..n]])
            {
                return Err(Error::NonFinite {
                    t: t1,
                    step,
                    iter,
                    dof,
                });
            }
            let converged = exact || {
                let increment = cu * norm_inf(&tr.x[..n]);
                let disp_scale = tr.u[..n]
                    .iter()
                    .zip(&now.u[..n])
                    .fold(0.0f64, |m, (un1, un)| {
                        m.max(un1.abs()).max((un1 - un).abs())
                    });
                rel_increment = increment / disp_scale;
                // An increment at the round-off of `u` cannot lower the residual further: an
                // element's own cancellation (a stiff bond's `k_s (x - z)` far from the
                // origin) sets a floor under it. At the last iteration such a step is accepted
                // with its residual still within `STALL_RESIDUAL` of the forces, where it would
                // otherwise fail; every step that converges before that is left as it was.
                let stalled = iter == self.newton.max_iter
                    && increment <= 4.0 * f64::EPSILON * disp_scale
                    && rel_residual <= STALL_RESIDUAL;
                (residual_ok || stalled) && increment <= tol * disp_scale
            };
            if converged {
                self.stats.iterations += iter as u64;
                self.stats.max_iterations = self.stats.max_iterations.max(iter);
                return Ok(iter);
            }
        }
        self.stats.iterations += self.newton.max_iter as u64;
        Err(Error::NotConverged {
            t: t1,
            step,
            iter: self.newton.max_iter,
            residual,
            rel_residual,
            rel_increment,
            tol,
        })
    }
}
