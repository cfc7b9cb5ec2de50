//! The numeric `L D L^T` factorization and solve of a sparse symmetric matrix on a simplicial
//! symbolic factorization (faer's), with each row's pattern of `L` found once.
//!
//! The up-looking algorithm of Davis (Algorithm 849: a concise sparse Cholesky factorization
//! package, ACM TOMS 31, 2005; Direct Methods for Sparse Linear Systems, SIAM 2006, sec. 4.4):
//! row `k` of `L` solves a sparse triangular system whose pattern is the reach of column `k` of
//! the matrix in the elimination tree. That reach depends on the pattern alone, so it is walked
//! once here, with the position each entry of `L` takes, instead of at every factorization;
//! the arithmetic is faer's own simplicial kernel's, operation for operation, so the factors
//! and solves are the same to the bit (a test checks it), at a fraction of the instructions on
//! the short rows of a drivetrain's chain.

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

/// A simplicial factor's structure: `L` by columns with the diagonal `D` first in each
/// (faer's layout), and per row `k` the columns `j < k` of its entries in the order the
/// factorization visits them, with the position of `L_kj`.
pub(crate) struct Simplicial {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    reach_ptr: Vec<usize>,
    reach: Vec<(usize, usize)>,
    /// The sparse accumulator of one row.
    x: Vec<f64>,
}

impl Simplicial {
    /// The kernels of `symbolic`'s factor of a matrix of the pattern `a` (its upper triangle
    /// by columns), if that factor is simplicial.
    pub(crate) fn of(symbolic: &SymbolicCholesky<usize>, a: (&[usize], &[usize])) -> Option<Self> {
        match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(l) => Some(Self::new(a, (l.col_ptr(), l.row_idx()))),
            SymbolicCholeskyRaw::Supernodal(_) => None,
        }
    }

    /// The structure of the factor of the matrix whose upper triangle's pattern is
    /// `(a_col_ptr, a_row_idx)` (by columns), from the pattern of its factor `L`
    /// (`l_col_ptr`, `l_row_idx`: by columns, diagonal first, rows increasing).
    pub(crate) fn new(
        (a_col_ptr, a_row_idx): (&[usize], &[usize]),
        (l_col_ptr, l_row_idx): (&[usize], &[usize]),
    ) -> Self {
        let n = a_col_ptr.len() - 1;
        // The elimination tree: the parent of `j` is the first row below the diagonal in
        // column `j` of `L`.
        let parent: Vec<Option<usize>> = (0..n)
            .map(|j| (l_col_ptr[j] + 1 < l_col_ptr[j + 1]).then(|| l_row_idx[l_col_ptr[j] + 1]))
            .collect();
        let mut next = l_col_ptr[..n].to_vec();
        let mut visited = vec![usize::MAX; n];
        let mut reach_ptr = Vec::with_capacity(n + 1);
        let mut reach = Vec::new();
        let mut stack = vec![0; n];
        reach_ptr.push(0);
        for k in 0..n {
            // The reach of column k's entries above the diagonal, each path from the entry up
            // the tree until a node seen, later paths first (faer's `ereach`).
            let mut top = n;
            visited[k] = k;
            for &start in &a_row_idx[a_col_ptr[k]..a_col_ptr[k + 1]] {
                if start >= k {
                    continue;
                }
                let (mut i, mut len) = (start, 0);
                while visited[i] != k {
                    stack[len] = i;
                    len += 1;
                    visited[i] = k;
                    i = parent[i].expect("a node below k in the tree has a parent");
                }
                stack.copy_within(..len, top - len);
                top -= len;
            }
            for &j in &stack[top..] {
                next[j] += 1;
                reach.push((j, next[j]));
            }
            reach_ptr.push(reach.len());
        }
        Self {
            col_ptr: l_col_ptr.to_vec(),
            row_idx: l_row_idx.to_vec(),
            reach_ptr,
            reach,
            x: vec![0.0; n],
        }
    }

    /// Factorizes the matrix with the upper triangle `(a_col_ptr, a_row_idx, a_values)` (the
    /// pattern given at construction) into `l`.
    ///
    /// # Errors
    /// The index of the first pivot that is zero or not finite.
    pub(crate) fn factor(
        &mut self,
        (a_col_ptr, a_row_idx, a_values): (&[usize], &[usize], &[f64]),
        l: &mut [f64],
    ) -> Result<(), usize> {
        let Self {
            col_ptr,
            row_idx,
            reach_ptr,
            reach,
            x,
        } = self;
        for k in 0..x.len() {
            let (lo, hi) = (a_col_ptr[k], a_col_ptr[k + 1]);
            for (&i, &a) in a_row_idx[lo..hi].iter().zip(&a_values[lo..hi]) {
                x[i] += a;
            }
            let mut d = x[k];
            x[k] = 0.0;
            for &(j, at) in &reach[reach_ptr[k]..reach_ptr[k + 1]] {
                let start = col_ptr[j];
                let xj = x[j];
                x[j] = 0.0;
                let lkj = xj * l[start].recip();
                for p in start + 1..at {
                    x[row_idx[p]] -= l[p] * xj;
                }
                d -= lkj * xj;
                l[at] = lkj;
            }
            if d == 0.0 || !d.is_finite() {
                x.fill(0.0);
                return Err(k);
            }
            l[col_ptr[k]] = d;
        }
        Ok(())
    }

    /// Overwrites `x` with the solution of `L D L^T x = x`, `l` the factor's values.
    pub(crate) fn solve(&self, l: &[f64], x: &mut [f64]) {
        let n = x.len();
        let (col_ptr, row_idx) = (&self.col_ptr[..=n], &self.row_idx[..l.len()]);
        for j in 0..n {
            let xj = x[j];
            for p in col_ptr[j] + 1..col_ptr[j + 1] {
                x[row_idx[p]] -= l[p] * xj;
            }
        }
        for j in (0..n).rev() {
            let mut acc = 0.0;
            for p in (col_ptr[j] + 1..col_ptr[j + 1]).rev() {
                acc += l[p] * x[row_idx[p]];
            }
            x[j] = x[j] * l[col_ptr[j]].recip() - acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Simplicial;
    use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
    use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, LdltRef, SymbolicCholeskyRaw, SymmetricOrdering,
        factorize_symbolic_cholesky,
    };
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
    use faer::{Conj, MatMut, Par, Side};

    /// A random symmetric, diagonally dominant sparse matrix's upper triangle by columns:
    /// chains, trees and random couplings, as the sparse path meets them.
    fn matrix(n: usize, next: &mut impl FnMut() -> f64) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let mut cols: Vec<Vec<(usize, f64)>> = (0..n).map(|j| vec![(j, 0.0)]).collect();
        for j in 1..n {
            let couplings = 1 + (3.0 * next().abs()) as usize;
            for _ in 0..couplings {
                let i = ((next().abs() * j as f64) as usize).min(j - 1);
                if cols[j].iter().all(|(r, _)| *r != i) {
                    cols[j].push((i, next()));
                }
            }
        }
        let mut diagonal = vec![1.0; n];
        for (j, col) in cols.iter().enumerate() {
            for &(i, a) in &col[1..] {
                diagonal[i] += a.abs();
                diagonal[j] += a.abs();
            }
        }
        let (mut col_ptr, mut row_idx, mut values) = (vec![0], Vec::new(), Vec::new());
        for (j, mut col) in cols.into_iter().enumerate() {
            col[0].1 = diagonal[j] * (1.0 + next().abs());
            col.sort_by_key(|(i, _)| *i);
            row_idx.extend(col.iter().map(|(i, _)| *i));
            values.extend(col.iter().map(|(_, a)| *a));
            col_ptr.push(row_idx.len());
        }
        (col_ptr, row_idx, values)
    }

    #[test]
    fn the_kernels_factor_and_solve_as_faers_own_to_the_bit() {
        let mut next = crate::uniform(0x9e37_79b9_7f4a_7c15);
        let mut compared = 0;
        for case in 0..60 {
            let n = 2 + (case * 7) % 150;
            let (col_ptr, row_idx, values) = matrix(n, &mut next);
            let pattern =
                SymbolicSparseColMat::new_checked(n, n, col_ptr.clone(), None, row_idx.clone());
            let symbolic = factorize_symbolic_cholesky(
                pattern.as_ref(),
                Side::Upper,
                SymmetricOrdering::Identity,
                CholeskySymbolicParams::default(),
            )
            .unwrap();
            let SymbolicCholeskyRaw::Simplicial(l_pattern) = symbolic.raw() else {
                continue;
            };
            let mut mem = MemBuffer::new(StackReq::any_of(&[
                symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
                symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
            ]));
            let mut theirs = vec![0.0; symbolic.len_val()];
            symbolic
                .factorize_numeric_ldlt(
                    &mut theirs,
                    SparseColMatRef::new(pattern.as_ref(), &values),
                    Side::Upper,
                    LdltRegularization::default(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                    Default::default(),
                )
                .unwrap();
            let mut kernel = Simplicial::new(
                (&col_ptr, &row_idx),
                (l_pattern.col_ptr(), l_pattern.row_idx()),
            );
            let mut ours = vec![0.0; theirs.len()];
            kernel
                .factor((&col_ptr, &row_idx, &values), &mut ours)
                .unwrap();
            assert_eq!(ours, theirs, "the factor of case {case} ({n} DOFs)");
            let rhs: Vec<f64> = (0..n).map(|_| next()).collect();
            let mut by_faer = rhs.clone();
            LdltRef::new(&symbolic, &theirs).solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(&mut by_faer, n, 1),
                Par::Seq,
                MemStack::new(&mut mem),
            );
            let mut by_kernel = rhs;
            kernel.solve(&ours, &mut by_kernel);
            assert_eq!(by_kernel, by_faer, "the solve of case {case}");
            compared += 1;
        }
        assert!(compared > 40, "{compared} simplicial cases");
    }

    #[test]
    fn a_zero_pivot_is_named_and_the_kernel_stays_usable() {
        // [[1, 1], [1, 1]] is singular: the second pivot is zero.
        let (col_ptr, row_idx) = (vec![0, 1, 3], vec![0, 0, 1]);
        let mut kernel = Simplicial::new((&col_ptr, &row_idx), (&[0, 2, 3], &[0, 1, 1]));
        let mut l = vec![0.0; 3];
        assert_eq!(
            kernel.factor((&col_ptr, &row_idx, &[1.0, 1.0, 1.0]), &mut l),
            Err(1)
        );
        kernel
            .factor((&col_ptr, &row_idx, &[2.0, 1.0, 2.0]), &mut l)
            .unwrap();
        let mut x = vec![3.0, 3.0];
        kernel.solve(&l, &mut x);
        assert_eq!(x, vec![1.0, 1.0]);
    }
}
