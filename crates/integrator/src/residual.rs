//! The interface between a mechanical system and the integrator.

use faer::{Mat, MatMut};

/// A second-order system `M u'' + P(u', u) = F(t)` (seed eq. 1), as the integrator sees it.
///
/// Every method writes into a buffer the caller owns and must not allocate: the stepper calls
/// them inside its step loop. Vectors have length [`Residual::dim`], matrices are `dim x dim`;
/// a wrong length is a programmer error and may panic.
pub trait Residual {
    /// The number of degrees of freedom `n`.
    fn dim(&self) -> usize;

    /// Writes the (constant) mass matrix `M` into `m`, every entry.
    fn mass(&self, m: MatMut<'_, f64>);

    /// Writes the internal force `P(v, u)` into `p`.
    fn internal_force(&self, u: &[f64], v: &[f64], p: &mut [f64]);

    /// Adds `cu K_t + cv C_t` into `s`, where `K_t = dP/du` and `C_t = dP/dv` at `(u, v)`.
    ///
    /// With `cu = 1`, `cv = a3` added onto `a4 M` this is the effective matrix of eq. 6.
    fn add_tangent(&self, u: &[f64], v: &[f64], cu: f64, cv: f64, s: MatMut<'_, f64>);

    /// Writes the external force `F(t)` into `f`; at a jump, the value just after it.
    fn external_force(&self, t: f64, f: &mut [f64]);

    /// Writes the left limit `F(t^-)` into `f`: the force a step ending at a jump of the load
    /// balances. Defaults to [`Residual::external_force`], right for continuous loads.
    fn external_force_before(&self, t: f64, f: &mut [f64]) {
        self.external_force(t, f);
    }

    /// The first time strictly after `t` at which `F` jumps or has a kink, if any. The stepper
    /// lands a step on each such time and restarts from the force just after it, so that no
    /// step straddles a discontinuity. Defaults to none.
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }

    /// The number of event functions: functions of the state whose sign selects a branch of a
    /// piecewise force law, so that `P` has a kink or a jump where one changes sign (a backlash
    /// flank, say). Defaults to none.
    fn event_count(&self) -> usize {
        0
    }

    /// Writes the event functions `g_i(u, v)`, `i < event_count()`, into `g`; branch `i` is
    /// active where `g_i > 0`. Defaults to writing nothing.
    fn events(&self, u: &[f64], v: &[f64], g: &mut [f64]) {
        let _ = (u, v, g);
    }

    /// The internal force on given branches: `regime[i]` says whether branch `i` is active,
    /// whatever the sign of `g_i(u, v)`. The stepper calls it when it locates events, so that
    /// within a step the force law is the smooth law of one regime. Defaults to
    /// [`Residual::internal_force`], right for systems without events.
    fn internal_force_in(&self, regime: &[bool], u: &[f64], v: &[f64], p: &mut [f64]) {
        let _ = regime;
        self.internal_force(u, v, p);
    }

    /// Whether `P` is linear in `(u, v)` within every regime, so that the tangents depend on the
    /// regime alone (linear springs and dampers, backlash laws). The stepper then keeps the
    /// factorized effective matrix of each regime it meets and reuses it while the step and the
    /// regime stay the same. Defaults to false (the tangent is assembled at every iterate).
    fn piecewise_linear(&self) -> bool {
        false
    }

    /// The tangents on given branches, as [`Residual::add_tangent`]. Defaults to it.
    fn add_tangent_in(
        &self,
        regime: &[bool],
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        s: MatMut<'_, f64>,
    ) {
        let _ = regime;
        self.add_tangent(u, v, cu, cv, s);
    }

    /// For large systems: the entries `(i, j)` where `K_t` or `C_t` may be nonzero in any
    /// regime (either triangle, or both). A system that returns a pattern and has at least 64
    /// DOFs is solved by the sparse path: a fill-reducing ordering and symbolic Cholesky
    /// factorization once, numeric `L D L^T` refactorizations into storage allocated at
    /// construction, with [`Residual::mass_entries`] and [`Residual::add_tangent_entries_in`]
    /// in place of the dense methods. The effective matrices must then be symmetric.
    /// Defaults to none: the dense path.
    fn tangent_pattern(&self) -> Option<Vec<(usize, usize)>> {
        None
    }

    /// The nonzero entries `(i, j, M_ij)` of the mass matrix, both triangles. Called once, at
    /// construction. Defaults to the nonzeros of [`Residual::mass`], which needs a dense
    /// `n x n` matrix: systems with a pattern should provide their own.
    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        let n = self.dim();
        let mut m = Mat::zeros(n, n);
        self.mass(m.as_mut());
        let mut entries = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if m[(i, j)] != 0.0 {
                    entries.push((i, j, m[(i, j)]));
                }
            }
        }
        entries
    }

    /// Adds `cu K_t + cv C_t` entry by entry, `add(i, j, value)` for every entry of both
    /// triangles (repeats add up), on given branches (an empty `regime`: the state's own, as
    /// [`Residual::add_tangent`]). The sparse path calls it when it factorizes. Defaults to
    /// going through a dense `n x n` matrix, which allocates: systems with a pattern should
    /// provide their own.
    fn add_tangent_entries_in(
        &self,
        regime: &[bool],
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        let n = self.dim();
        let mut s = Mat::zeros(n, n);
        if regime.is_empty() {
            self.add_tangent(u, v, cu, cv, s.as_mut());
        } else {
            self.add_tangent_in(regime, u, v, cu, cv, s.as_mut());
        }
        for j in 0..n {
            for i in 0..n {
                if s[(i, j)] != 0.0 {
                    add(i, j, s[(i, j)]);
                }
            }
        }
    }
}

impl<T: Residual + ?Sized> Residual for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn mass(&self, m: MatMut<'_, f64>) {
        (**self).mass(m);
    }
    fn internal_force(&self, u: &[f64], v: &[f64], p: &mut [f64]) {
        (**self).internal_force(u, v, p);
    }
    fn add_tangent(&self, u: &[f64], v: &[f64], cu: f64, cv: f64, s: MatMut<'_, f64>) {
        (**self).add_tangent(u, v, cu, cv, s);
    }
    fn external_force(&self, t: f64, f: &mut [f64]) {
        (**self).external_force(t, f);
    }
    fn external_force_before(&self, t: f64, f: &mut [f64]) {
        (**self).external_force_before(t, f);
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        (**self).next_breakpoint(t)
    }
    fn event_count(&self) -> usize {
        (**self).event_count()
    }
    fn events(&self, u: &[f64], v: &[f64], g: &mut [f64]) {
        (**self).events(u, v, g);
    }
    fn internal_force_in(&self, regime: &[bool], u: &[f64], v: &[f64], p: &mut [f64]) {
        (**self).internal_force_in(regime, u, v, p);
    }
    fn add_tangent_in(
        &self,
        regime: &[bool],
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        s: MatMut<'_, f64>,
    ) {
        (**self).add_tangent_in(regime, u, v, cu, cv, s);
    }
    fn piecewise_linear(&self) -> bool {
        (**self).piecewise_linear()
    }
    fn tangent_pattern(&self) -> Option<Vec<(usize, usize)>> {
        (**self).tangent_pattern()
    }
    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        (**self).mass_entries()
    }
    fn add_tangent_entries_in(
        &self,
        regime: &[bool],
        u: &[f64],
        v: &[f64],
        cu: f64,
        cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        (**self).add_tangent_entries_in(regime, u, v, cu, cv, add);
    }
}

/// A linear system `M u'' + C u' + K u = F(t)` with dense matrices and a load function
/// `force(t, f)` that writes `F(t)` into `f`.
pub struct LinearSystem<F> {
    m: Mat<f64>,
    c: Mat<f64>,
    k: Mat<f64>,
    force: F,
}

impl<F: Fn(f64, &mut [f64])> LinearSystem<F> {
    /// A linear system from its matrices and load.
    ///
    /// # Panics
    /// If the matrices are not square and of one size.
    #[track_caller]
    pub fn new(m: Mat<f64>, c: Mat<f64>, k: Mat<f64>, force: F) -> Self {
        let n = m.nrows();
        assert!(
            [m.ncols(), c.nrows(), c.ncols(), k.nrows(), k.ncols()]
                .iter()
                .all(|&d| d == n),
            "M, C and K must all be {n} x {n}"
        );
        Self { m, c, k, force }
    }
}

impl<F: Fn(f64, &mut [f64])> Residual for LinearSystem<F> {
    fn dim(&self) -> usize {
        self.m.nrows()
    }

    fn mass(&self, mut m: MatMut<'_, f64>) {
        m.copy_from(&self.m);
    }

    fn internal_force(&self, u: &[f64], v: &[f64], p: &mut [f64]) {
        let n = self.dim();
        for (i, pi) in p.iter_mut().enumerate().take(n) {
            let mut s = 0.0;
            for j in 0..n {
                s += self.k[(i, j)] * u[j] + self.c[(i, j)] * v[j];
            }
            *pi = s;
        }
    }

    fn add_tangent(&self, _u: &[f64], _v: &[f64], cu: f64, cv: f64, mut s: MatMut<'_, f64>) {
        let n = self.dim();
        for j in 0..n {
            for i in 0..n {
                s[(i, j)] += cu * self.k[(i, j)] + cv * self.c[(i, j)];
            }
        }
    }

    fn external_force(&self, t: f64, f: &mut [f64]) {
        (self.force)(t, f);
    }

    fn piecewise_linear(&self) -> bool {
        true
    }
}
