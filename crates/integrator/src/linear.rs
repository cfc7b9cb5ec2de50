//! The mass and effective matrices and their factorizations: dense for small systems, sparse
//! for large ones that declare their pattern ([`crate::Residual::tangent_pattern`]).
//!
//! The sparse path stores the lower triangle of the symmetric matrices in one compressed-column
//! pattern (the union of the mass, stiffness and damping patterns), computes the fill-reducing
//! ordering and the symbolic Cholesky factorization once, and refactorizes numerically
//! (`L D L^T`, faer's simplicial or supernodal kernels) into storage allocated at construction.
//! Assembly adds each entry straight into the pattern's values, found by a binary search within
//! its column.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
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

/// The lower triangle of a symmetric sparse matrix, by columns, rows sorted within each.
struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Pattern {
    /// The pattern of the given entries (either triangle; duplicates merged) and the diagonal.
    fn new(n: usize, entries: &[(usize, usize)]) -> Self {
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for &(i, j) in entries {
            let (r, c) = if i >= j { (i, j) } else { (j, i) };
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
        Self {
            n,
            col_ptr,
            row_idx,
        }
    }

    /// Where entry `(i, j)` (either triangle) is stored, if it is in the pattern.
    fn position(&self, i: usize, j: usize) -> Option<usize> {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        let (lo, hi) = (self.col_ptr[c], self.col_ptr[c + 1]);
        self.row_idx[lo..hi].binary_search(&r).ok().map(|k| lo + k)
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
    }
}

/// What the sparse path shares between its factorizations.
pub(crate) struct Sparse {
    pattern: Pattern,
    symbolic: SymbolicCholesky<usize>,
    /// The mass matrix's values in the pattern.
    mass: Vec<f64>,
    /// The matrix being assembled.
    values: Vec<f64>,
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
        let pattern = Pattern::new(n, &entries);
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .ok()?;
        let mut values = vec![0.0; pattern.row_idx.len()];
        for &(i, j, x) in mass {
            // A symmetric matrix lists both (i, j) and (j, i): keep the lower one.
            if i >= j {
                values[pattern.position(i, j)?] += x;
            }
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
                values,
                pattern,
                symbolic,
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
                let p = &s.pattern;
                for j in 0..p.n {
                    for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                        let (i, m) = (p.row_idx[k], s.mass[k]);
                        y[i] += m * x[j];
                        if i != j {
                            y[j] += m * x[i];
                        }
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
            (Storage::Sparse(sp), Factor::Sparse(l)) => {
                let Sparse {
                    pattern,
                    symbolic,
                    mass,
                    values,
                    mem,
                } = &mut **sp;
                for (v, m) in values.iter_mut().zip(mass.iter()) {
                    *v = c0 * m;
                }
                let mut outside = None;
                add_terms(&mut |i, j, x| {
                    if i < j {
                        return;
                    }
                    match pattern.position(i, j) {
                        Some(k) => values[k] += x,
                        None => outside = outside.or(Some(i)),
                    }
                });
                if let Some(row) = outside {
                    return Err(ZeroPivot {
                        index: row,
                        value: f64::NAN,
                    });
                }
                let mut ratio = 0.0f64;
                for j in 0..pattern.n {
                    if let Some(k) = pattern.position(j, j) {
                        ratio = ratio.max(values[k].abs() / (c0 * mass[k]).abs());
                    }
                }
                let a = SparseColMatRef::new(pattern.symbolic(), values);
                symbolic
                    .factorize_numeric_ldlt(
                        l,
                        a,
                        Side::Lower,
                        LdltRegularization::default(),
                        Par::Seq,
                        MemStack::new(mem),
                        Default::default(),
                    )
                    .map_err(|e| {
                        let faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } =
                            e;
                        ZeroPivot { index, value: 0.0 }
                    })?;
                Ok(ratio)
            }
            _ => unreachable!("a factor of the other path"),
        }
    }

    /// Overwrites `rhs` with the solution of `factor`'s matrix.
    pub(crate) fn solve(&mut self, factor: &mut Factor, rhs: &mut [f64]) {
        match (&mut self.storage, factor) {
            (Storage::Dense { .. }, Factor::Dense(lu)) => lu.solve_in_place(rhs),
            (Storage::Sparse(sp), Factor::Sparse(l)) => {
                let n = rhs.len();
                LdltRef::new(&sp.symbolic, l).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(rhs, n, 1),
                    Par::Seq,
                    MemStack::new(&mut sp.mem),
                );
            }
            _ => unreachable!("a factor of the other path"),
        }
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
}
