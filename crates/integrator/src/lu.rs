//! Dense LU factorization with partial pivoting into storage allocated once.
//!
//! Small systems (n <= [`SMALL`]) use a plain Doolittle elimination with row interchanges,
//! whose loops cost less than the general kernels' dispatch at that size, with fixed-size
//! copies of its loops for n <= 8 chosen by the dimension; larger ones use faer's blocked
//! in-place LU.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::perm::PermRef;
use faer::{MatMut, MatRef, Par};

/// The largest dimension factorized by the plain elimination.
const SMALL: usize = 16;

/// Calls `$f::<N>(...)` (or the method `$recv.$f::<N>(...)`) with the const `N` equal to `$n`
/// for `n <= 8` (the loops at a constant length: unrolled, without bounds checks), else
/// `$f::<0>(...)` (any length): the small LU's kernels and the Newton step's vector loops.
macro_rules! at_size {
    ($n:expr, $recv:ident . $f:ident($($arg:expr),* $(,)?)) => {
        match $n {
            1 => $recv.$f::<1>($($arg),*),
            2 => $recv.$f::<2>($($arg),*),
            3 => $recv.$f::<3>($($arg),*),
            4 => $recv.$f::<4>($($arg),*),
            5 => $recv.$f::<5>($($arg),*),
            6 => $recv.$f::<6>($($arg),*),
            7 => $recv.$f::<7>($($arg),*),
            8 => $recv.$f::<8>($($arg),*),
            _ => $recv.$f::<0>($($arg),*),
        }
    };
    ($n:expr, $f:ident($($arg:expr),* $(,)?)) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

pub(crate) use at_size;

/// A square matrix, its in-place LU factors, the row permutation and the scratch memory that
/// factorizing and solving need, all sized at construction.
pub(crate) struct DenseLu {
    n: usize,
    /// Column-major storage: the matrix, then its factors.
    a: Vec<f64>,
    /// Small: the row interchanged with row `k` at elimination step `k`. Large: faer's forward
    /// permutation.
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// Small: the reciprocals of `U`'s diagonal, so that the solve multiplies.
    inv_diag: Vec<f64>,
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
        let req = if n <= SMALL {
            StackReq::EMPTY
        } else {
            StackReq::any_of(&[
                factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
                solve::solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq),
            ])
        };
        Self {
            n,
            a: vec![0.0; n * n],
            perm: vec![0; n],
            perm_inv: vec![0; n],
            inv_diag: vec![0.0; n],
            mem: MemBuffer::new(req),
        }
    }

    /// Sets the matrix to `c0 m`, `m` an `n x n` column-major matrix.
    pub(crate) fn set_scaled(&mut self, c0: f64, m: &[f64]) {
        for (a, &x) in self.a.iter_mut().zip(m) {
            *a = c0 * x;
        }
    }

    /// Entry `(i, i)` of the matrix (of its factors after [`Self::factor`]).
    pub(crate) fn diagonal(&self, i: usize) -> f64 {
        self.a[i + i * self.n]
    }

    /// The matrix to fill before [`Self::factor`]; after it, the factors.
    pub(crate) fn matrix_mut(&mut self) -> MatMut<'_, f64> {
        MatMut::from_column_major_slice_mut(&mut self.a, self.n, self.n)
    }

    /// Factorizes the matrix in place, `P A = L U`.
    ///
    /// Neither kernel stops on a zero pivot (faer's does not report one), so each pivot of `U`
    /// is checked against `n eps max|A_ij|`, the backward-error scale of Gaussian elimination
    /// (Golub & Van Loan, Matrix Computations, 4th ed., sec. 3.3).
    pub(crate) fn factor(&mut self) -> Result<(), ZeroPivot> {
        let n = self.n;
        let scale = self
            .a
            .iter()
            .fold(0.0f64, |m, x| if x.abs() > m { x.abs() } else { m });
        if n <= SMALL {
            at_size!(n, eliminate(n, &mut self.a, &mut self.perm));
        } else {
            factor::lu_in_place(
                MatMut::from_column_major_slice_mut(&mut self.a, n, n),
                &mut self.perm,
                &mut self.perm_inv,
                Par::Seq,
                MemStack::new(&mut self.mem),
                Default::default(),
            );
        }
        let floor = n as f64 * f64::EPSILON * scale;
        for i in 0..n {
            let value = self.a[i + i * n];
            // A NaN pivot fails this test too.
            if value.is_nan() || value.abs() <= floor {
                return Err(ZeroPivot { index: i, value });
            }
            self.inv_diag[i] = 1.0 / value;
        }
        Ok(())
    }

    /// Overwrites `rhs` with `A^-1 rhs`, using the factors of the last [`Self::factor`].
    pub(crate) fn solve_in_place(&mut self, rhs: &mut [f64]) {
        let n = self.n;
        if n <= SMALL {
            let (a, perm, inv) = (&self.a, &self.perm, &self.inv_diag);
            at_size!(n, substitute(n, a, perm, inv, rhs));
            return;
        }
        let perm = PermRef::new_checked(&self.perm, &self.perm_inv, n);
        let lu = MatRef::from_column_major_slice(&self.a, n, n);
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

/// The dimension of a small kernel: the const `N` when it is not zero (the loops then have
/// fixed bounds, unrolled and free of bounds checks), else `n`.
#[inline(always)]
pub(crate) fn size<const N: usize>(n: usize) -> usize {
    if N == 0 { n } else { N }
}

/// Doolittle elimination with partial pivoting (Golub & Van Loan, alg. 3.4.1) of the `n x n`
/// column-major `a`: at step k, swap in the row with the largest |a_ik| (recorded in
/// `perm[k]`), store the multipliers below the pivot, update the trailing block. A zero column
/// is skipped (and reported by the pivot check).
#[inline]
fn eliminate<const N: usize>(n: usize, a: &mut [f64], perm: &mut [usize]) {
    let n = size::<N>(n);
    let (a, perm) = (&mut a[..n * n], &mut perm[..n]);
    for k in 0..n {
        let mut p = k;
        for i in k + 1..n {
            if a[i + k * n].abs() > a[p + k * n].abs() {
                p = i;
            }
        }
        perm[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k + j * n, p + j * n);
            }
        }
        let pivot = a[k + k * n];
        if pivot == 0.0 {
            continue;
        }
        for i in k + 1..n {
            a[i + k * n] /= pivot;
        }
        for j in k + 1..n {
            let akj = a[k + j * n];
            if akj != 0.0 {
                for i in k + 1..n {
                    a[i + j * n] -= a[i + k * n] * akj;
                }
            }
        }
    }
}

/// Overwrites `rhs` with the solution of the factors of [`eliminate`]: the row interchanges,
/// `L y = P b` (unit lower), then `U x = y` with `U`'s reciprocal diagonal `inv`.
#[inline]
fn substitute<const N: usize>(n: usize, a: &[f64], perm: &[usize], inv: &[f64], rhs: &mut [f64]) {
    let n = size::<N>(n);
    let (a, perm, inv, rhs) = (&a[..n * n], &perm[..n], &inv[..n], &mut rhs[..n]);
    for k in 0..n {
        rhs.swap(k, perm[k]);
    }
    for j in 0..n {
        let yj = rhs[j];
        if yj != 0.0 {
            for i in j + 1..n {
                rhs[i] -= a[i + j * n] * yj;
            }
        }
    }
    for j in (0..n).rev() {
        rhs[j] *= inv[j];
        let xj = rhs[j];
        if xj != 0.0 {
            for i in 0..j {
                rhs[i] -= a[i + j * n] * xj;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn filled(n: usize, a: &[f64]) -> DenseLu {
        let mut lu = DenseLu::new(n);
        let mut m = lu.matrix_mut();
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] = a[i + j * n];
            }
        }
        lu
    }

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
        // And through faer's kernel, above the small size: a zero last column.
        let n = SMALL + 2;
        let mut a = vec![0.0; n * n];
        for i in 0..n - 1 {
            a[i + i * n] = 1.0;
        }
        assert_eq!(filled(n, &a).factor().unwrap_err().index, n - 1);
    }

    proptest! {
        /// The fixed-size loops are the general ones with constant bounds: the same factors
        /// and solutions, bit for bit.
        #[test]
        fn fixed_size_kernels_equal_the_general_one(
            n in 1usize..=8,
            entries in proptest::collection::vec(-1.0..1.0f64, 64),
            b in proptest::collection::vec(-1.0..1.0f64, 8),
        ) {
            let (mut a0, mut p0) = (entries[..n * n].to_vec(), vec![0; n]);
            let (mut a1, mut p1) = (a0.clone(), p0.clone());
            eliminate::<0>(n, &mut a0, &mut p0);
            at_size!(n, eliminate(n, &mut a1, &mut p1));
            prop_assert_eq!(&a0, &a1);
            prop_assert_eq!(&p0, &p1);
            let inv: Vec<f64> = (0..n).map(|i| 1.0 / a0[i + i * n]).collect();
            let (mut x0, mut x1) = (b[..n].to_vec(), b[..n].to_vec());
            substitute::<0>(n, &a0, &p0, &inv, &mut x0);
            at_size!(n, substitute(n, &a1, &p1, &inv, &mut x1));
            prop_assert_eq!(x0, x1);
        }

        #[test]
        fn both_kernels_solve_to_the_conditioning(
            n in 1usize..24,
            entries in proptest::collection::vec(-1.0..1.0f64, 24 * 24),
            x in proptest::collection::vec(-1.0..1.0f64, 24),
            shift in 0usize..24,
        ) {
            // A diagonally dominant matrix (condition number below 3n), so that the solution's
            // error is bounded by a small multiple of n eps (Golub & Van Loan, sec. 3.3), with
            // its rows shifted cyclically: its dominant entries then lie off the diagonal, and
            // only partial pivoting (row swaps) reaches that bound. A permutation changes no
            // condition number.
            let mut d: Vec<f64> = entries[..n * n].to_vec();
            for i in 0..n {
                d[i + i * n] += 2.0 * n as f64 * if d[i + i * n] < 0.0 { -1.0 } else { 1.0 };
            }
            let s = shift % n;
            let mut a = vec![0.0; n * n];
            for j in 0..n {
                for i in 0..n {
                    a[i + j * n] = d[(i + s) % n + j * n];
                }
            }
            let x = &x[..n];
            let mut b = vec![0.0; n];
            for j in 0..n {
                for i in 0..n {
                    b[i] += a[i + j * n] * x[j];
                }
            }
            let mut lu = filled(n, &a);
            lu.factor().unwrap();
            lu.solve_in_place(&mut b);
            for (got, want) in b.iter().zip(x) {
                prop_assert!((got - want).abs() <= 100.0 * n as f64 * f64::EPSILON);
            }
        }
    }
}
