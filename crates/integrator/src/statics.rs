//! The static equilibrium `P(0, u) = F(t)` of a system whose elements switch between branches
//! (a mesh in its clearance or on a flank), by Newton's method on a branch and an active-set
//! update of the branches.

use faer::{Mat, Side as EigSide};

use crate::{At, Residual, Side, classify, dense_tangent};

/// A static equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// The displacements (rad or m).
    pub u: Vec<f64>,
    /// The branches the event functions select there (`g > 0` active).
    pub regime: Vec<bool>,
    /// Newton iterations over every branch tried.
    pub iterations: usize,
}

/// Why there is no static equilibrium.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticError {
    /// The loads have a component along a motion that no element resists, and moving along it
    /// meets no branch that would (a free body pushed by a net load).
    #[error(
        "the loads at t = {t} s drive a free motion that no element resists (a rigid-body mode \
         under a net load): there is no static equilibrium"
    )]
    FreeMotion {
        /// The time of the loads (s).
        t: f64,
        /// The branches it was on (a slider that slips under the loads among them).
        regime: Vec<bool>,
    },
    /// The branches or the Newton iterations did not settle.
    #[error("the static equilibrium at t = {t} s did not converge in {iterations} iterations")]
    NoConvergence {
        /// The time of the loads (s).
        t: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// The tangent's eigen-solver failed or a force was not finite.
    #[error("the static equilibrium at t = {t} s met a force or tangent that is not finite")]
    NotFinite {
        /// The time of the loads (s).
        t: f64,
    },
}

/// The branch updates tried before giving up.
const MAX_BRANCH_UPDATES: usize = 200;
/// Newton iterations on one branch.
const MAX_NEWTON: usize = 60;

/// The static equilibrium of `system` under its loads at `t`, at rest (`u' = 0`), searched from
/// `u0`: on the branches that the event functions select at the current point, Newton's method
/// with the tangent stiffness `K_t = dP/du`, solved through its eigen-decomposition so that a
/// singular `K_t` (a body free within a clearance) is handled: the part of the residual along a
/// null vector of `K_t` moves the point along that vector until an event function changes sign
/// (the body reaches a flank), and the branches are updated there. The point is an
/// equilibrium when the residual is below `1e-10` of the loads' and the internal forces' size
/// and the branches it selects are those it was solved on (an active-set iteration; Nocedal &
/// Wright, Numerical Optimization, 2nd ed., ch. 16.5, in the form used for contact problems).
/// The branches are read at rest ([`Residual::static_events`]: a slider holds at its anchor
/// until its bond reaches the breakaway level), and the histories are committed at every
/// branch change, so that a slider that slid to its sliding level holds there.
///
/// # Errors
/// [`StaticError`]: a free motion under a net load, no convergence, or a non-finite force.
pub fn equilibrium<R: Residual + ?Sized>(
    system: &R,
    t: f64,
    u0: &[f64],
) -> Result<Equilibrium, StaticError> {
    let n = system.dim();
    let zero = vec![0.0; n];
    let mut f = vec![0.0; n];
    system.external_force(t, Side::After, &mut f);
    let mut history = vec![0.0; system.history_len()];
    system.initial_history(u0, &zero, &mut history);
    let events = system.event_count();
    let mut g = vec![0.0; events];
    let (mut u, held) = start(system, t, u0);
    let mut regime = vec![false; events];
    // The first branches: every event function's sign seen from every branch off.
    let off = vec![false; events];
    let first = At {
        t,
        regime: &off,
        history: &history,
    };
    system.static_events(&first, &u, &mut g);
    classify(&g, &mut regime);
    let mut p = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut iterations = 0;
    let not_finite = StaticError::NotFinite { t };
    for _ in 0..MAX_BRANCH_UPDATES {
        let at = At {
            t,
            regime: &regime,
            history: &history,
        };
        let mut moved = false;
        for _ in 0..MAX_NEWTON {
            iterations += 1;
            system.internal_force(&at, &u, &zero, &mut p);
            let scale = norm(&f).max(norm(&p)).max(f64::MIN_POSITIVE);
            for i in 0..n {
                r[i] = if held.contains(&i) { 0.0 } else { f[i] - p[i] };
            }
            let size = norm(&r);
            if !size.is_finite() {
                return Err(not_finite);
            }
            if size <= 1e-10 * scale {
                break;
            }
            let mut k = dense_tangent(system, &at, &u, &zero, 1.0, 0.0);
            hold(&mut k, &held);
            let (du, free) = split_solve(&k, &r).ok_or_else(|| not_finite.clone())?;
            for i in 0..n {
                u[i] += du[i];
            }
            if norm(&free) > 1e-9 * scale {
                // Move along the free motion to the first event function that changes sign.
                let s = first_crossing(system, &at, &u, &free, &mut g).ok_or_else(|| {
                    StaticError::FreeMotion {
                        t,
                        regime: regime.clone(),
                    }
                })?;
                for i in 0..n {
                    u[i] += s * free[i];
                }
                moved = true;
                break;
            }
        }
        let on = At {
            t,
            regime: &regime,
            history: &history,
        };
        let (next, settled) = branches_at(system, &on, &u, &mut g);
        if !moved && settled {
            return Ok(Equilibrium {
                u,
                regime,
                iterations,
            });
        }
        history = committed(system, &on, &u);
        regime = next;
    }
    Err(StaticError::NoConvergence { t, iterations })
}

/// Where the search starts: `u0` with the DOFs of prescribed motion where it puts them at `t`,
/// and those DOFs, which the search holds there.
fn start<R: Residual + ?Sized>(system: &R, t: f64, u0: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut u = u0.to_vec();
    let (mut v, mut a) = (vec![0.0; u.len()], vec![0.0; u.len()]);
    system.prescribed_motion(t, Side::After, &mut u, &mut v, &mut a);
    (u, system.prescribed())
}

/// `k` with the rows and columns of the DOFs `held` (prescribed) made the identity's: their
/// displacements stay.
fn hold(k: &mut Mat<f64>, held: &[usize]) {
    for &i in held {
        for j in 0..k.nrows() {
            (k[(i, j)], k[(j, i)]) = (0.0, 0.0);
        }
        k[(i, i)] = 1.0;
    }
}

/// The histories committed at `u` at rest on `at`'s branches: they follow the point to a
/// branch change (a sliding slider's anchor trails it), so that the next branch is judged from
/// where the loads brought it.
fn committed<R: Residual + ?Sized>(system: &R, at: &At<'_>, u: &[f64]) -> Vec<f64> {
    let mut history = at.history.to_vec();
    system.commit_history(at, u, &vec![0.0; u.len()], &mut history);
    history
}

/// The solution of the symmetric part of `K_t du = r` through its eigen-decomposition, split:
/// `du` on the modes with stiffness, and the residual's part along the null modes (a body free
/// within a clearance) as a free motion; `None` when the eigen-solver fails.
fn split_solve(k: &Mat<f64>, r: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = r.len();
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]));
    let eig = sym.self_adjoint_eigen(EigSide::Lower).ok()?;
    let top = (0..n).map(|i| eig.S()[i].abs()).fold(0.0f64, f64::max);
    let mut du = vec![0.0; n];
    let mut free = vec![0.0; n];
    for m in 0..n {
        let lam = eig.S()[m];
        let phi = eig.U().col(m);
        let along: f64 = (0..n).map(|i| phi[i] * r[i]).sum();
        let target = if lam.abs() <= 1e-10 * top || top == 0.0 {
            (&mut free, along)
        } else {
            (&mut du, along / lam)
        };
        for i in 0..n {
            target.0[i] += phi[i] * target.1;
        }
    }
    Some((du, free))
}

/// The branches the event functions select at `u` (seen from `on`'s), and whether they are
/// `on`'s: a point on a kink (`g = 0` to round-off) belongs to both branches.
fn branches_at<R: Residual + ?Sized>(
    system: &R,
    on: &At<'_>,
    u: &[f64],
    g: &mut [f64],
) -> (Vec<bool>, bool) {
    let mut next = vec![false; g.len()];
    system.static_events(on, u, g);
    classify(g, &mut next);
    let g_scale = g
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    let settled = (0..g.len()).all(|e| next[e] == on.regime[e] || g[e].abs() <= 1e-12 * g_scale);
    (next, settled)
}

/// The smallest step `s > 0` along `d` from `u` at which an event function changes sign
/// (a little past it, so that the branch changes), with the event functions taken as affine
/// along `d`.
fn first_crossing<R: Residual + ?Sized>(
    system: &R,
    at: &At<'_>,
    u: &[f64],
    d: &[f64],
    g: &mut [f64],
) -> Option<f64> {
    let n = u.len();
    system.static_events(at, u, g);
    let g0 = g.to_vec();
    let ahead: Vec<f64> = (0..n).map(|i| u[i] + d[i]).collect();
    system.static_events(at, &ahead, g);
    let mut best: Option<f64> = None;
    for (a, b) in g0.iter().zip(g.iter()) {
        let rate = b - a;
        if rate == 0.0 {
            continue;
        }
        let s = -a / rate;
        if s > 0.0 && best.is_none_or(|x| s < x) {
            best = Some(s);
        }
    }
    best.map(|s| s * (1.0 + 1e-9) + 1e-12)
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    use crate::LinearSystem;

    #[test]
    fn a_linear_chain_settles_at_k_inverse_f() {
        // Ground - k=3 - mass 1 - k=2 - mass 2, loads (0, 4): u2 - u1 = 2, u1 = 4/3.
        let k = mat![[5.0, -2.0], [-2.0, 2.0]];
        let system = LinearSystem::new(
            mat![[1.0, 0.0], [0.0, 1.0]],
            mat![[0.0, 0.0], [0.0, 0.0]],
            k,
            |_t: f64, f: &mut [f64]| {
                f[0] = 0.0;
                f[1] = 4.0;
            },
        );
        let eq = equilibrium(&system, 0.0, &[0.0, 0.0]).unwrap();
        assert!((eq.u[0] - 4.0 / 3.0).abs() < 1e-12);
        assert!((eq.u[1] - 10.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_free_body_under_a_net_load_has_no_equilibrium() {
        let system = LinearSystem::new(
            mat![[1.0]],
            mat![[0.0]],
            mat![[0.0]],
            |_t: f64, f: &mut [f64]| f[0] = 1.0,
        );
        assert_eq!(
            equilibrium(&system, 0.0, &[0.0]),
            Err(StaticError::FreeMotion {
                t: 0.0,
                regime: Vec::new()
            })
        );
    }
}
