//! Natural frequencies, damping ratios and mode shapes of a linear(ised) system
//! `M x'' + C x' + K x = 0`, from the complex eigenproblem of its first-order form.

use faer::{Mat, MatRef, Side, c64};

/// One vibration mode of `M x'' + C x' + K x = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// The undamped natural frequency `omega_n = |lambda|` (rad/s); 0 for a rigid-body mode.
    pub omega: f64,
    /// The damping ratio `zeta = -Re(lambda) / |lambda|` (0 for a rigid-body mode).
    pub zeta: f64,
    /// The damped frequency `Im(lambda)` (rad/s).
    pub omega_damped: f64,
    /// The displacement part of the eigenvector, scaled so that its largest component is 1
    /// (real part after that rotation: the shape exactly for proportional damping).
    pub shape: Vec<f64>,
}

/// A non-oscillating solution `x = phi e^(-rate t)` (an overdamped mode, or a free body's
/// velocity decaying through a damper to ground).
#[derive(Clone, Debug, PartialEq)]
pub struct Decay {
    /// The decay rate `-lambda` (1/s).
    pub rate: f64,
    /// The displacement part of the eigenvector, largest component 1.
    pub shape: Vec<f64>,
}

/// The modes of a system: rigid-body modes (0 rad/s) first, then the oscillating ones by
/// frequency; the non-oscillating solutions apart.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Modes {
    /// Rigid-body and oscillating modes, by frequency.
    pub modes: Vec<Mode>,
    /// Non-oscillating solutions, by rate.
    pub decays: Vec<Decay>,
}

/// Eigenvalues below this fraction of the largest undamped frequency are rigid-body ones: a
/// double zero eigenvalue of the first-order form is computed only to about
/// `sqrt(eps) omega_max` (a Jordan block), far below this, and a physical mode is far above it.
pub const RIGID_FRACTION: f64 = 1e-6;

/// The modes of `M x'' + C x' + K x = 0` with `M` symmetric positive definite and `K`, `C`
/// symmetric: the eigenvalues `lambda` of the first-order form
/// `[0 I; -M^-1 K  -M^-1 C] [x; x'] = lambda [x; x']` (Geradin & Rixen, Mechanical Vibrations,
/// 3rd ed., sec. 2.6, the state-space form of a non-proportionally damped system). A pair
/// `lambda = -zeta omega_n +- i omega_n sqrt(1 - zeta^2)` is one mode. Rigid-body modes are
/// those of the undamped problem `K phi = omega^2 M phi` with `omega^2 <= RIGID_FRACTION^2
/// omega_max^2`, reported at 0 rad/s with their undamped shape; their eigenvalues near zero are
/// left out of the first-order ones. `None` when `M` is not positive definite or an
/// eigen-solver fails.
///
/// # Panics
/// If the matrices are not square of one size.
#[must_use]
pub fn modes(m: MatRef<'_, f64>, c: MatRef<'_, f64>, k: MatRef<'_, f64>) -> Option<Modes> {
    let n = m.nrows();
    assert!(m.ncols() == n && c.shape() == (n, n) && k.shape() == (n, n));
    if n == 0 {
        return Some(Modes::default());
    }
    // Undamped problem through M = L L^T: A = L^-1 K L^-T, phi = L^-T y.
    let l = m.llt(Side::Lower).ok()?;
    let mut a = k.to_owned();
    lower_solve(l.L(), &mut a);
    let mut a = a.transpose().to_owned();
    lower_solve(l.L(), &mut a);
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let undamped = sym.self_adjoint_eigen(Side::Lower).ok()?;
    let w2: Vec<f64> = (0..n).map(|i| undamped.S()[i]).collect();
    let w2_max = w2.iter().copied().fold(0.0f64, f64::max);
    let rigid_w2 = RIGID_FRACTION.powi(2) * w2_max;
    let mut out = Modes::default();
    for (i, &w2i) in w2.iter().enumerate() {
        if w2i <= rigid_w2 || w2_max == 0.0 {
            let mut y = Mat::from_fn(n, 1, |r, _| undamped.U()[(r, i)]);
            // phi = L^-T y.
            faer::linalg::triangular_solve::solve_upper_triangular_in_place(
                l.L().transpose(),
                y.as_mut(),
                faer::Par::Seq,
            );
            let phi: Vec<f64> = (0..n).map(|r| y[(r, 0)]).collect();
            out.modes.push(Mode {
                omega: 0.0,
                zeta: 0.0,
                omega_damped: 0.0,
                shape: normalized_real(&phi),
            });
        }
    }
    // The first-order form.
    let solve_m = |b: MatRef<'_, f64>| {
        let mut x = b.to_owned();
        faer::linalg::solvers::Solve::solve_in_place(&l, x.as_mut());
        x
    };
    let mk = solve_m(k);
    let mc = solve_m(c);
    let s = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - n == i)),
        (false, true) => -mk[(i - n, j)],
        (false, false) => -mc[(i - n, j - n)],
    });
    let eig = s.eigen().ok()?;
    let w_max = w2_max.sqrt();
    let rigid = RIGID_FRACTION * w_max;
    for j in 0..2 * n {
        let lambda: c64 = eig.S()[j];
        let size = lambda.norm();
        if !size.is_finite() {
            return None;
        }
        if size <= rigid {
            continue;
        }
        let x: Vec<c64> = (0..n).map(|r| eig.U()[(r, j)]).collect();
        if lambda.im.abs() <= 1e-9 * size {
            out.decays.push(Decay {
                rate: -lambda.re,
                shape: normalized(&x),
            });
        } else if lambda.im > 0.0 {
            // A real part at round-off of the eigen-solver is no damping.
            let zeta = -lambda.re / size;
            out.modes.push(Mode {
                omega: size,
                zeta: if zeta.abs() <= 1e-12 { 0.0 } else { zeta },
                omega_damped: lambda.im,
                shape: normalized(&x),
            });
        }
    }
    out.modes.sort_by(|a, b| a.omega.total_cmp(&b.omega));
    out.decays.sort_by(|a, b| a.rate.total_cmp(&b.rate));
    Some(out)
}

fn lower_solve(l: MatRef<'_, f64>, a: &mut Mat<f64>) {
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, a.as_mut(), faer::Par::Seq);
}

/// `x` rotated and scaled so that its largest component is 1, real parts.
fn normalized(x: &[c64]) -> Vec<f64> {
    let top = x
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(c64::new(1.0, 0.0));
    x.iter().map(|&xi| (xi / top).re).collect()
}

fn normalized_real(x: &[f64]) -> Vec<f64> {
    let top = x
        .iter()
        .copied()
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(1.0);
    x.iter().map(|xi| xi / top).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn a_damped_oscillator_has_its_textbook_frequency_and_ratio() {
        // m = 2, c = 0.4, k = 50: omega_n = 5, zeta = c / (2 m omega_n) = 0.02.
        let got = modes(
            mat![[2.0]].as_ref(),
            mat![[0.4]].as_ref(),
            mat![[50.0]].as_ref(),
        )
        .unwrap();
        assert_eq!(got.modes.len(), 1);
        let mode = &got.modes[0];
        assert!((mode.omega - 5.0).abs() < 1e-12);
        assert!((mode.zeta - 0.02).abs() < 1e-12);
        assert!((mode.omega_damped - 5.0 * (1.0f64 - 0.02 * 0.02).sqrt()).abs() < 1e-12);
        assert_eq!(mode.shape, vec![1.0]);
    }

    #[test]
    fn a_free_free_pair_has_one_rigid_mode_and_one_elastic() {
        // Two unit masses joined by k = 2: omega^2 = 0 and 2 k / m = 4, shapes (1, 1), (1, -1).
        let m = mat![[1.0, 0.0], [0.0, 1.0]];
        let c = mat![[0.0, 0.0], [0.0, 0.0]];
        let k = mat![[2.0, -2.0], [-2.0, 2.0]];
        let got = modes(m.as_ref(), c.as_ref(), k.as_ref()).unwrap();
        assert_eq!(got.modes.len(), 2);
        assert_eq!(got.modes[0].omega, 0.0);
        assert!((got.modes[0].shape[0] - got.modes[0].shape[1]).abs() < 1e-12);
        assert!((got.modes[1].omega - 2.0).abs() < 1e-12);
        assert!((got.modes[1].shape[0] + got.modes[1].shape[1]).abs() < 1e-12);
        assert!(got.decays.is_empty());
    }

    #[test]
    fn an_overdamped_oscillator_decays_at_its_two_rates() {
        // m = 1, c = 5, k = 4: lambda = -1, -4.
        let got = modes(
            mat![[1.0]].as_ref(),
            mat![[5.0]].as_ref(),
            mat![[4.0]].as_ref(),
        )
        .unwrap();
        assert!(got.modes.is_empty());
        let rates: Vec<f64> = got.decays.iter().map(|d| d.rate).collect();
        assert!((rates[0] - 1.0).abs() < 1e-12 && (rates[1] - 4.0).abs() < 1e-12);
    }
}
