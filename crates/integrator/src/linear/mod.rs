//! The mass and effective matrices and their factorizations: dense for small systems, sparse
//! for large ones that declare their pattern ([`crate::Residual::tangent_pattern`]).
//!
//! The sparse path computes the fill-reducing ordering `P` of the symmetric matrices' pattern
//! (the union of the mass, stiffness and damping patterns) once, stores `P A P^T` in the
//! triangle that faer's numeric kernel reads (upper for the simplicial, lower for the
//! supernodal one), computes the symbolic Cholesky factorization of that permuted pattern once,
//! and refactorizes numerically (`L D L^T`) into storage allocated at construction, with no
//! permutation or copy of the matrix at each factorization. Assembly adds each entry straight
//! into its place in the permuted values: for a system that writes its tangent by value
//! ([`crate::Residual::tangent_values`]), each value into the place mapped once for its entry
//! of the system's sequence; otherwise entry by entry, each found once by a binary search within
//! its column, then read from the positions recorded for the system's sequence of entries (an
//! element adds the same entries in the same order at every assembly). A simplicial factor is
//! computed and solved by [`crate::ldl`]'s kernels (faer's arithmetic, with each row's pattern
//! found once), a supernodal one by faer's. Solves permute the right-hand side.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, Par, Side};

use crate::ldl::Simplicial;
use crate::lu::{DenseLu, ZeroPivot};

/// Systems with at least this many DOFs and a declared pattern take the sparse path.
pub(crate) const SPARSE_FROM: usize = 64;

/// A factorization of one effective matrix, in the storage of its path, and what the stepper
/// noted of it.
pub(crate) enum Factor {
    Dense(DenseLu),
    /// The values of `L` and `D` for the shared symbolic factorization.
    Sparse(Vec<f64>),
}

/// A triangle of a symmetric sparse matrix, by columns, rows sorted within each, checked once.
struct Pattern(SymbolicSparseColMat<usize>);

impl Pattern {
    /// The pattern of the given entries (either triangle; duplicates merged) and the diagonal,
    /// in the triangle `side`.
    fn new(n: usize, entries: &[(usize, usize)], side: Side) -> Self {
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for &(i, j) in entries {
            let (r, c) = oriented(i, j, side);
            cols[c].push(r);
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for mut rows in cols {
            rows.sort_unstable();
            rows.dedup();
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        Self(SymbolicSparseColMat::new_checked(
            n, n, col_ptr, None, row_idx,
        ))
    }

    /// Where entry `(i, j)` (either triangle) is stored, if it is in the pattern.
    fn position(&self, i: usize, j: usize, side: Side) -> Option<usize> {
        let (r, c) = oriented(i, j, side);
        let (lo, hi) = (self.0.col_ptr()[c], self.0.col_ptr()[c + 1]);
        self.0.row_idx()[lo..hi]
            .binary_search(&r)
            .ok()
            .map(|k| lo + k)
    }

    /// The number of stored entries.
    fn len(&self) -> usize {
        self.0.row_idx().len()
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        self.0.as_ref()
    }
}

/// `(row, column)` of the entry `(i, j)` of a symmetric matrix stored in the triangle `side`.
fn oriented(i: usize, j: usize, side: Side) -> (usize, usize) {
    match side {
        Side::Lower => (i.max(j), i.min(j)),
        Side::Upper => (i.min(j), i.max(j)),
    }
}

/// The positions in the permuted values of the entries an assembly adds, in the order the
/// system adds them, recorded at one assembly and read at the next ones while the sequence
/// repeats.
#[derive(Default)]
struct Positions {
    /// The entries `(i, j)` (lower triangle, original numbering) and their positions.
    keys: Vec<(usize, usize)>,
    slots: Vec<usize>,
    /// Whether `keys` holds a whole assembly's sequence.
    recorded: bool,
}

/// The positions in the permuted values of the entries a system writes by value, in its order
/// (the last position, past the matrix, for an entry of a held DOF's row or column), and the
/// room it writes them into.
struct Sequence {
    slots: Vec<usize>,
    values: Vec<f64>,
}

/// What the sparse path shares between its factorizations.
pub(crate) struct Sparse {
    /// `P A P^T` in the triangle `side`.
    pattern: Pattern,
    side: Side,
    /// The fill-reducing ordering: `fwd[new] = old`, `inv[old] = new`.
    fwd: Vec<usize>,
    inv: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// The numeric kernels of a simplicial factorization, with its rows' patterns found once
    /// (`None` for a supernodal one, which faer's kernels factorize and solve).
    simplicial: Option<Simplicial>,
    /// The mass matrix's values in the permuted pattern.
    mass: Vec<f64>,
    /// The mass matrix's entries `(i, j, value)`, lower triangle, original numbering.
    mass_entries: Vec<(usize, usize, f64)>,
    /// The positions of the diagonal entries in the permuted pattern, by original index.
    diagonal: Vec<usize>,
    positions: Positions,
    /// Where each value of the system's sequence of tangent entries goes
    /// ([`crate::Residual::tangent_sequence`]), when it has one.
    sequence: Option<Sequence>,
    /// The matrix being assembled.
    values: Vec<f64>,
    /// A permuted right-hand side.
    work: Vec<f64>,
    mem: MemBuffer,
}

/// The system's matrices: the mass matrix and the room to assemble and factorize effective
/// matrices `c0 M + K_t-and-C_t terms`.
pub(crate) struct Matrices {
    /// The diagonal of `M` when it is diagonal (lumped inertias), for a cheaper `M x`.
    mass_diagonal: Option<Vec<f64>>,
    storage: Storage,
}

enum Storage {
    /// `M`, column-major.
    Dense {
        n: usize,
        mass: Vec<f64>,
    },
    Sparse(Box<Sparse>),
}

impl Matrices {
    /// Dense storage of the mass matrix `mass`.
    pub(crate) fn dense(mass: &Mat<f64>) -> Self {
        let n = mass.nrows();
        let diagonal = (0..n).all(|j| (0..n).all(|i| i == j || mass[(i, j)] == 0.0));
        Self {
            mass_diagonal: diagonal.then(|| (0..n).map(|i| mass[(i, i)]).collect()),
            storage: Storage::Dense {
                n,
                mass: (0..n * n).map(|k| mass[(k % n, k / n)]).collect(),
            },
        }
    }

    /// Sparse storage: `mass` entries `(i, j, value)` and the tangent `pattern` (entries that
    /// may be nonzero in `K_t` and `C_t`); `None` when the symbolic factorization fails.
    pub(crate) fn sparse(
        n: usize,
        mass: &[(usize, usize, f64)],
        pattern: &[(usize, usize)],
    ) -> Option<Self> {
        let mut entries: Vec<(usize, usize)> = pattern.to_vec();
        entries.extend(mass.iter().map(|&(i, j, _)| (i, j)));
        let ordering = factorize_symbolic_cholesky(
            Pattern::new(n, &entries, Side::Lower).symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .ok()?;
        let (fwd, inv): (Vec<usize>, Vec<usize>) = match ordering.perm() {
            Some(p) => {
                let (fwd, inv) = p.arrays();
                (fwd.to_vec(), inv.to_vec())
            }
            None => ((0..n).collect(), (0..n).collect()),
        };
        drop(ordering);
        let permuted: Vec<(usize, usize)> =
            entries.iter().map(|&(i, j)| (inv[i], inv[j])).collect();
        // The simplicial kernel reads the upper triangle, the supernodal one the lower: store
        // the one the symbolic factorization chose, so that neither copies the matrix.
        let symbolic_of = |p: &Pattern, side| {
            factorize_symbolic_cholesky(
                p.symbolic(),
                side,
                SymmetricOrdering::Identity,
                CholeskySymbolicParams::default(),
            )
            .ok()
        };
        let mut side = Side::Upper;
        let mut pattern = Pattern::new(n, &permuted, side);
        let mut symbolic = symbolic_of(&pattern, side)?;
        if matches!(symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)) {
            side = Side::Lower;
            pattern = Pattern::new(n, &permuted, side);
            symbolic = symbolic_of(&pattern, side)?;
        }
        let simplicial = Simplicial::of(&symbolic, (pattern.0.col_ptr(), pattern.0.row_idx()));
        let diagonal = (0..n)
            .map(|i| pattern.position(inv[i], inv[i], side))
            .collect::<Option<Vec<_>>>()?;
        // One value past the matrix: where the entries of held DOFs go.
        let mut values = vec![0.0; pattern.len() + 1];
        // A symmetric matrix lists both (i, j) and (j, i): keep the lower one.
        let mass_entries: Vec<_> = mass.iter().copied().filter(|&(i, j, _)| i >= j).collect();
        for &(i, j, x) in &mass_entries {
            values[pattern.position(inv[i], inv[j], side)?] += x;
        }
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let mass_diagonal = mass.iter().all(|&(i, j, _)| i == j).then(|| {
            let mut d = vec![0.0; n];
            for &(i, _, x) in mass {
                d[i] += x;
            }
            d
        });
        Some(Self {
            mass_diagonal,
            storage: Storage::Sparse(Box::new(Sparse {
                mass: values.clone(),
                mass_entries,
                values,
                pattern,
                side,
                fwd,
                inv,
                symbolic,
                simplicial,
                diagonal,
                positions: Positions::default(),
                sequence: None,
                work: vec![0.0; n],
                mem: MemBuffer::new(req),
            })),
        })
    }

    /// On the sparse path: assembles the tangent terms from here on by value, one per entry of
    /// `sequence` in its order (either triangle; each stands for itself and its mirror), those
    /// in the row or column of a DOF `held` left out. Whether it does: not on the dense path,
    /// nor for a sequence with an entry outside the pattern.
    pub(crate) fn take_sequence(&mut self, sequence: &[(usize, usize)], held: &[bool]) -> bool {
        let Storage::Sparse(sp) = &mut self.storage else {
            return false;
        };
        let sink = sp.pattern.len();
        let held = |i: usize| held.get(i).copied().unwrap_or(false);
        let slots: Option<Vec<usize>> = sequence
            .iter()
            .map(|&(i, j)| {
                if held(i) || held(j) {
                    Some(sink)
                } else {
                    sp.pattern.position(sp.inv[i], sp.inv[j], sp.side)
                }
            })
            .collect();
        sp.sequence = slots.map(|slots| Sequence {
            values: vec![0.0; slots.len()],
            slots,
        });
        sp.sequence.is_some()
    }

    /// Whether [`Matrices::factor_values`] assembles (a sequence was taken).
    pub(crate) fn by_values(&self) -> bool {
        matches!(&self.storage, Storage::Sparse(sp) if sp.sequence.is_some())
    }

    /// As [`Matrices::factor`], with the terms written by `write` as one value per entry of
    /// the sequence of [`Matrices::take_sequence`], added into their places in its order.
    ///
    /// # Errors
    /// [`ZeroPivot`] for a singular matrix.
    ///
    /// # Panics
    /// Unless [`Matrices::by_values`].
    pub(crate) fn factor_values(
        &mut self,
        factor: &mut Factor,
        c0: f64,
        write: impl FnOnce(&mut [f64]),
    ) -> Result<f64, ZeroPivot> {
        let (Storage::Sparse(sp), Factor::Sparse(l)) = (&mut self.storage, factor) else {
            unreachable!("values assemble on the sparse path only");
        };
        let sequence = sp.sequence.as_mut().expect("a sequence taken");
        for (v, m) in sp.values.iter_mut().zip(sp.mass.iter()) {
            *v = c0 * m;
        }
        write(&mut sequence.values);
        for (&slot, x) in sequence.slots.iter().zip(&sequence.values) {
            sp.values[slot] += x;
        }
        sp.numeric(l, c0)
    }

    /// Whether the storage is sparse.
    pub(crate) fn is_sparse(&self) -> bool {
        matches!(self.storage, Storage::Sparse(_))
    }

    /// Room for one factorization.
    pub(crate) fn new_factor(&self) -> Factor {
        match &self.storage {
            Storage::Dense { n, .. } => Factor::Dense(DenseLu::new(*n)),
            Storage::Sparse(s) => Factor::Sparse(vec![0.0; s.symbolic.len_val()]),
        }
    }

    /// `y = M x`.
    pub(crate) fn mass_product(&self, x: &[f64], y: &mut [f64]) {
        if let Some(d) = &self.mass_diagonal {
            for ((yi, di), xi) in y.iter_mut().zip(d).zip(x) {
                *yi = di * xi;
            }
            return;
        }
        y.fill(0.0);
        match &self.storage {
            Storage::Dense { mass, .. } => {
                for (&xj, column) in x.iter().zip(mass.chunks_exact(y.len())) {
                    if xj != 0.0 {
                        for (yi, &m) in y.iter_mut().zip(column) {
                            *yi += m * xj;
                        }
                    }
                }
            }
            Storage::Sparse(s) => {
                for &(i, j, m) in &s.mass_entries {
                    y[i] += m * x[j];
                    if i != j {
                        y[j] += m * x[i];
                    }
                }
            }
        }
    }

    /// Assembles `c0 M` plus what `add_terms` adds (every entry, either triangle: the sparse
    /// path keeps the lower one) into `factor`'s storage and factorizes it; returns the largest
    /// ratio of a diagonal entry to its `c0 M_ii`.
    ///
    /// # Errors
    /// [`ZeroPivot`] for a singular matrix; an entry outside the pattern is reported as a zero
    /// pivot at its row with the value NaN.
    pub(crate) fn factor(
        &mut self,
        factor: &mut Factor,
        c0: f64,
        add_terms: impl FnOnce(&mut dyn FnMut(usize, usize, f64)),
    ) -> Result<f64, ZeroPivot> {
        match (&mut self.storage, factor) {
            (Storage::Dense { n, mass }, Factor::Dense(lu)) => {
                let n = *n;
                lu.set_scaled(c0, mass);
                let mut s = lu.matrix_mut();
                add_terms(&mut |i, j, x| s[(i, j)] += x);
                let ratio = (0..n)
                    .map(|i| lu.diagonal(i).abs() / (c0 * mass[i + i * n]).abs())
                    .fold(0.0, f64::max);
                lu.factor()?;
                Ok(ratio)
            }
            (Storage::Sparse(sp), Factor::Sparse(l)) => sp.factor(l, c0, add_terms),
            _ => unreachable!("a factor of the other path"),
        }
    }

    /// Overwrites `rhs` with the solution of `factor`'s matrix.
    #[inline]
    pub(crate) fn solve(&mut self, factor: &mut Factor, rhs: &mut [f64]) {
        match (&mut self.storage, factor) {
            (Storage::Dense { .. }, Factor::Dense(lu)) => lu.solve_in_place(rhs),
            (Storage::Sparse(sp), Factor::Sparse(l)) => sp.solve(l, rhs),
            _ => unreachable!("a factor of the other path"),
        }
    }
}

impl Sparse {
    /// [`Matrices::solve`] on the sparse path: the right-hand side permuted in, solved, and
    /// permuted out.
    #[inline(never)]
    fn solve(&mut self, l: &mut [f64], rhs: &mut [f64]) {
        let n = rhs.len();
        let Sparse {
            fwd,
            inv,
            symbolic,
            simplicial,
            work,
            mem,
            ..
        } = self;
        for (w, &old) in work.iter_mut().zip(fwd.iter()) {
            *w = rhs[old];
        }
        match simplicial {
            Some(kernel) => kernel.solve(l, work),
            None => LdltRef::new(symbolic, l).solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(work, n, 1),
                Par::Seq,
                MemStack::new(mem),
            ),
        }
        for (r, &new) in rhs.iter_mut().zip(inv.iter()) {
            *r = work[new];
        }
    }

    /// [`Matrices::factor`] on the sparse path: `c0 M` and the terms' lower triangle
    /// assembled into the pattern (by the positions recorded at the first assembly while the
    /// sequence of terms repeats), then the numeric LDL^T of the symbolic factorization.
    fn factor(
        &mut self,
        l: &mut [f64],
        c0: f64,
        add_terms: impl FnOnce(&mut dyn FnMut(usize, usize, f64)),
    ) -> Result<f64, ZeroPivot> {
        let Sparse {
            pattern,
            side,
            inv,
            mass,
            positions,
            values,
            ..
        } = self;
        for (v, m) in values.iter_mut().zip(mass.iter()) {
            *v = c0 * m;
        }
        let mut outside = None;
        let mut k = 0;
        let mut repeats = positions.recorded;
        add_terms(&mut |i, j, x| {
            if i < j {
                return;
            }
            if repeats && positions.keys.get(k) == Some(&(i, j)) {
                values[positions.slots[k]] += x;
                k += 1;
                return;
            }
            repeats = false;
            match pattern.position(inv[i], inv[j], *side) {
                Some(slot) => {
                    values[slot] += x;
                    if !positions.recorded {
                        positions.keys.push((i, j));
                        positions.slots.push(slot);
                    }
                }
                None => outside = outside.or(Some(i)),
            }
            k += 1;
        });
        // A sequence that changed (or did not end where the recorded one did) is
        // recorded anew at the next assembly.
        if positions.recorded && !(repeats && k == positions.keys.len()) {
            *positions = Positions::default();
        } else if outside.is_none() {
            positions.recorded = true;
        }
        if let Some(row) = outside {
            *positions = Positions::default();
            return Err(ZeroPivot {
                index: row,
                value: f64::NAN,
            });
        }
        self.numeric(l, c0)
    }

    /// The numeric `L D L^T` of the assembled values into `l`; the largest ratio of a diagonal
    /// entry to its `c0 M_ii`.
    fn numeric(&mut self, l: &mut [f64], c0: f64) -> Result<f64, ZeroPivot> {
        let Sparse {
            pattern,
            side,
            fwd,
            symbolic,
            simplicial,
            mass,
            diagonal,
            values,
            mem,
            ..
        } = self;
        let ratio = diagonal
            .iter()
            .map(|&k| values[k].abs() / (c0 * mass[k]).abs())
            .fold(0.0, f64::max);
        let values = &values[..pattern.len()];
        if let Some(kernel) = simplicial {
            let a = (pattern.0.col_ptr(), pattern.0.row_idx(), values);
            kernel.factor(a, l).map_err(|k| ZeroPivot {
                index: fwd[k],
                value: 0.0,
            })?;
            return Ok(ratio);
        }
        let a = SparseColMatRef::new(pattern.symbolic(), values);
        symbolic
            .factorize_numeric_ldlt(
                l,
                a,
                *side,
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(mem),
                Default::default(),
            )
            .map_err(|e| {
                // The pivot's index in the original numbering (a supernodal factor here: the
                // simplicial ones are the kernels' above).
                let faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } = e;
                ZeroPivot {
                    index: fwd[index.min(fwd.len() - 1)],
                    value: 0.0,
                }
            })?;
        Ok(ratio)
    }
}

#[cfg(test)]
mod tests;
