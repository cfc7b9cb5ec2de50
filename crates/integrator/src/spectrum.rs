//! The highest natural frequency of a linear system, for step-size limits.

use faer::{MatRef, Side};

/// The largest circular frequency `omega_max` (rad/s) of `M x'' + K x = 0`: the square root of
/// the largest eigenvalue of `K x = omega^2 M x`, computed as that of the symmetric
/// `L^-1 K L^-T` with `M = L L^T` (Geradin & Rixen, Mechanical Vibrations, 3rd ed., sec. 5.2).
/// `None` when `M` is not symmetric positive definite, the eigen-solver fails, or the result is
/// not finite. Negative eigenvalues (an unstable `K`) give 0.
///
/// # Panics
/// If the matrices are not square of the same size.
#[must_use]
pub fn max_frequency(mass: MatRef<'_, f64>, stiffness: MatRef<'_, f64>) -> Option<f64> {
    assert!(mass.nrows() == mass.ncols() && stiffness.shape() == mass.shape());
    let n = mass.nrows();
    if n == 0 {
        return Some(0.0);
    }
    let l = mass.llt(Side::Lower).ok()?;
    // A = L^-1 K L^-T, by two triangular solves.
    let mut a = stiffness.to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.L(),
        a.as_mut(),
        faer::Par::Seq,
    );
    let mut a = a.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.L(),
        a.as_mut(),
        faer::Par::Seq,
    );
    // Symmetrize away the round-off of the solves.
    let sym = faer::Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let eig = sym.self_adjoint_eigenvalues(Side::Lower).ok()?;
    let top = eig.last().copied()?;
    top.is_finite().then(|| top.max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn two_dof_chain_by_hand() {
        // m = 1, 2; k: ground-1 = 3, 1-2 = 2. det(K - w^2 M) = 0:
        // (5 - w2)(2 - 2 w2) - 4 = 0 -> 2 w2^2 - 12 w2 + 6 = 0 -> w2 = 3 +- sqrt(6).
        let m = mat![[1.0, 0.0], [0.0, 2.0]];
        let k = mat![[5.0, -2.0], [-2.0, 2.0]];
        let w = max_frequency(m.as_ref(), k.as_ref()).unwrap();
        assert!((w * w - (3.0 + 6.0f64.sqrt())).abs() < 1e-13);
    }

    #[test]
    fn a_mass_matrix_that_is_not_positive_definite_is_refused() {
        let m = mat![[1.0, 2.0], [2.0, 1.0]];
        let k = mat![[1.0, 0.0], [0.0, 1.0]];
        assert_eq!(max_frequency(m.as_ref(), k.as_ref()), None);
    }
}
