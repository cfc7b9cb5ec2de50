//! The mass and effective matrices and their factorizations: dense for small systems, sparse
//! for large ones that declare their pattern ([`crate::Residual::tangent_pattern`]).
//!
//! The sparse path computes the fill-reducing ordering `P` of the symmetric matrices' pattern
//! (the union of the mass, stiffness and damping patterns) once, stores `P A P^T` in the
//! triangle that faer's numeric kernel reads (upper for the simplicial, lower for the
//! supernodal one), computes the symbolic Cholesky factorization of that permuted pattern once,
//! and refactorizes numerically (`L D L^T`) into storage allocated at construction, with no
//! permutation or copy of the matrix at each factorization. Assembly adds each entry straight
//! into its place in the permuted values: found once by a binary search within its column, then
//! read from the positions recorded for the system's sequence of entries (an element adds the
//! same entries in the same order at every assembly). Solves permute the right-hand side.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, Par, Side};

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

/// What the sparse path shares between its factorizations.
pub(crate) struct Sparse {
    /// `P A P^T` in the triangle `side`.
    pattern: Pattern,
    side: Side,
    /// The fill-reducing ordering: `fwd[new] = old`, `inv[old] = new`.
    fwd: Vec<usize>,
    inv: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// The mass matrix's values in the permuted pattern.
    mass: Vec<f64>,
    /// The mass matrix's entries `(i, j, value)`, lower triangle, original numbering.
    mass_entries: Vec<(usize, usize, f64)>,
    /// The positions of the diagonal entries in the permuted pattern, by original index.
    diagonal: Vec<usize>,
    positions: Positions,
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
        let diagonal = (0..n)
            .map(|i| pattern.position(inv[i], inv[i], side))
            .collect::<Option<Vec<_>>>()?;
        let mut values = vec![0.0; pattern.len()];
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
                diagonal,
                positions: Positions::default(),
                work: vec![0.0; n],
                mem: MemBuffer::new(req),
            })),
        })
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
    pub(crate) fn solve(&mut self, factor: &mut Factor, rhs: &mut [f64]) {
        match (&mut self.storage, factor) {
            (Storage::Dense { .. }, Factor::Dense(lu)) => lu.solve_in_place(rhs),
            (Storage::Sparse(sp), Factor::Sparse(l)) => {
                let n = rhs.len();
                let Sparse {
                    fwd,
                    inv,
                    symbolic,
                    work,
                    mem,
                    ..
                } = &mut **sp;
                for (w, &old) in work.iter_mut().zip(fwd.iter()) {
                    *w = rhs[old];
                }
                LdltRef::new(symbolic, l).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(work, n, 1),
                    Par::Seq,
                    MemStack::new(mem),
                );
                for (r, &new) in rhs.iter_mut().zip(inv.iter()) {
                    *r = work[new];
                }
            }
            _ => unreachable!("a factor of the other path"),
        }
    }
}

impl Sparse {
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
            fwd,
            inv,
            symbolic,
            mass,
            diagonal,
            positions,
            values,
            mem,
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
        let ratio = diagonal
            .iter()
            .map(|&k| values[k].abs() / (c0 * mass[k]).abs())
            .fold(0.0, f64::max);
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
                let faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } = e;
                // The pivot's index in the original numbering. The simplicial
                // kernel counts it from one (the pivots that succeeded, plus one).
                let k = match symbolic.raw() {
                    SymbolicCholeskyRaw::Simplicial(_) => index.saturating_sub(1),
                    SymbolicCholeskyRaw::Supernodal(_) => index,
                };
                ZeroPivot {
                    index: fwd[k.min(fwd.len() - 1)],
                    value: 0.0,
                }
            })?;
        Ok(ratio)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tridiagonal SPD matrix (a chain of springs), solved by both paths.
    #[test]
    fn the_sparse_path_solves_as_the_dense_one() {
        let n = 80;
        let mass: Vec<(usize, usize, f64)> =
            (0..n).map(|i| (i, i, 1.0 + i as f64 / n as f64)).collect();
        let links: Vec<(usize, usize)> = (1..n).map(|i| (i, i - 1)).collect();
        let stiff = |add: &mut dyn FnMut(usize, usize, f64)| {
            for &(i, j) in &links {
                let k = 3.0 + (i % 7) as f64;
                add(i, i, k);
                add(j, j, k);
                add(i, j, -k);
                add(j, i, -k);
            }
        };
        let mut dense_mass = Mat::zeros(n, n);
        for &(i, j, x) in &mass {
            dense_mass[(i, j)] = x;
        }
        let mut dense = Matrices::dense(&dense_mass);
        let mut sparse = Matrices::sparse(n, &mass, &links).unwrap();
        let (mut fd, mut fs) = (dense.new_factor(), sparse.new_factor());
        let rd = dense.factor(&mut fd, 0.5, |add| stiff(add)).unwrap();
        let rs = sparse.factor(&mut fs, 0.5, |add| stiff(add)).unwrap();
        assert!((rd - rs).abs() < 1e-12 * rd);
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let (mut xd, mut xs) = (b.clone(), b.clone());
        dense.solve(&mut fd, &mut xd);
        sparse.solve(&mut fs, &mut xs);
        for (a, c) in xd.iter().zip(&xs) {
            assert!((a - c).abs() < 1e-12 * a.abs().max(1.0), "{a} {c}");
        }
        let (mut yd, mut ys) = (vec![0.0; n], vec![0.0; n]);
        dense.mass_product(&b, &mut yd);
        sparse.mass_product(&b, &mut ys);
        assert_eq!(yd, ys);
        // An entry outside the pattern is refused.
        let mut f = sparse.new_factor();
        assert!(sparse.factor(&mut f, 1.0, |add| add(5, 0, 1.0)).is_err());
    }

    /// The recorded positions serve the sequence they were recorded for, and a system that adds
    /// its entries in another order or adds others is assembled by search again: the same
    /// matrix either way. A singular matrix names its pivot in the system's own numbering.
    #[test]
    fn recorded_positions_follow_the_sequence_and_pivots_keep_their_names() {
        let n = 70;
        let mass: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 1.0)).collect();
        let links: Vec<(usize, usize)> = (1..n).map(|i| (i, i - 1)).chain([(n - 1, 0)]).collect();
        let terms = |order: &[(usize, usize)], k: f64, add: &mut dyn FnMut(usize, usize, f64)| {
            for &(i, j) in order {
                add(i, i, k);
                add(j, j, k);
                add(i, j, -k);
                add(j, i, -k);
            }
        };
        let mut sparse = Matrices::sparse(n, &mass, &links).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let solve = |m: &mut Matrices, order: &[(usize, usize)], k: f64| {
            let mut f = m.new_factor();
            m.factor(&mut f, 1.0, |add| terms(order, k, add)).unwrap();
            let mut x = b.clone();
            m.solve(&mut f, &mut x);
            x
        };
        // Recorded at the first assembly, read at the second.
        let first = solve(&mut sparse, &links, 2.0);
        assert!(sparse_positions(&sparse).recorded);
        assert_eq!(solve(&mut sparse, &links, 2.0), first);
        // Reversed: another sequence, searched and recorded anew; the same matrix.
        let reversed: Vec<_> = links.iter().rev().copied().collect();
        let again = solve(&mut sparse, &reversed, 2.0);
        for (a, c) in first.iter().zip(&again) {
            assert!((a - c).abs() <= 1e-13 * a.abs().max(1.0), "{a} {c}");
        }
        assert!(!sparse_positions(&sparse).recorded);
        assert_eq!(solve(&mut sparse, &reversed, 2.0), again);
        // An entry outside the pattern after a recording is still refused.
        let mut f = sparse.new_factor();
        assert!(sparse.factor(&mut f, 1.0, |add| add(5, 0, 1.0)).is_err());
        // The identity with a zero at DOF 17: the zero pivot is reported at 17, whatever place
        // the ordering gave it.
        let mut f = sparse.new_factor();
        let err = sparse
            .factor(&mut f, 1.0, |add| add(17, 17, -1.0))
            .unwrap_err();
        assert_eq!(err.index, 17);
    }

    fn sparse_positions(m: &Matrices) -> &Positions {
        match &m.storage {
            Storage::Sparse(s) => &s.positions,
            Storage::Dense { .. } => unreachable!("a sparse matrix"),
        }
    }
}
