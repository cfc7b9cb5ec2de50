//! Dense LU factorization with partial pivoting into storage allocated once.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::perm::PermRef;
use faer::{Mat, MatMut, Par};

/// A square matrix, its in-place LU factors, the row permutation and the scratch memory that
/// factorizing and solving need, all sized at construction.
pub(crate) struct DenseLu {
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    mem: MemBuffer,
}

/// A pivot that is zero, not finite, or negligible against the matrix entries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ZeroPivot {
    pub index: usize,
    pub value: f64,
}

impl DenseLu {
    pub(crate) fn new(n: usize) -> Self {
        let req = StackReq::any_of(&[
            factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
            solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq),
        ]);
        Self {
            lu: Mat::zeros(n, n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
            mem: MemBuffer::new(req),
        }
    }

    /// The matrix to fill before [`Self::factor`]; after it, the factors.
    pub(crate) fn matrix_mut(&mut self) -> MatMut<'_, f64> {
        self.lu.as_mut()
    }

    /// Factorizes the matrix in place, `P A = L U`.
    ///
    /// faer's partial-pivoting LU does not report a zero pivot, so each pivot of `U` is checked
    /// against `n eps max|A_ij|`, the backward-error scale of Gaussian elimination
    /// (Golub & Van Loan, Matrix Computations, 4th ed., sec. 3.3).
    pub(crate) fn factor(&mut self) -> Result<(), ZeroPivot> {
        let n = self.lu.nrows();
        let mut scale = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                scale = scale.max(self.lu[(i, j)].abs());
            }
        }
        factor::lu_in_place(
            self.lu.as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            Par::Seq,
            MemStack::new(&mut self.mem),
            Default::default(),
        );
        let floor = n as f64 * f64::EPSILON * scale;
        for i in 0..n {
            let value = self.lu[(i, i)];
            // A NaN pivot fails this test too.
            if value.is_nan() || value.abs() <= floor {
                return Err(ZeroPivot { index: i, value });
            }
        }
        Ok(())
    }

    /// Overwrites `rhs` with `A^-1 rhs`, using the factors of the last [`Self::factor`].
    pub(crate) fn solve_in_place(&mut self, rhs: &mut [f64]) {
        let n = self.lu.nrows();
        let perm = PermRef::new_checked(&self.perm, &self.perm_inv, n);
        let lu = self.lu.as_ref();
        solve::solve_in_place(
            lu,
            lu,
            perm,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system() {
        // A needs a row swap: its (0, 0) entry is zero. A x = b with x = (1, 2, 3).
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 1.0], [4.0, 0.0, -1.0]];
        let mut lu = DenseLu::new(3);
        for i in 0..3 {
            for j in 0..3 {
                lu.matrix_mut()[(i, j)] = a[i][j];
            }
        }
        lu.factor().unwrap();
        let mut b = [7.0, 6.0, 1.0];
        lu.solve_in_place(&mut b);
        for (x, want) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - want).abs() < 1e-14);
        }
    }

    #[test]
    fn reports_a_zero_pivot() {
        let mut lu = DenseLu::new(2);
        let mut m = lu.matrix_mut();
        m[(0, 0)] = 1.0;
        m[(0, 1)] = 2.0;
        m[(1, 0)] = 2.0;
        m[(1, 1)] = 4.0;
        let err = lu.factor().unwrap_err();
        assert_eq!(err.index, 1);
    }
}
