//! Invariants of the Newmark family on random linear systems, and its analytic oracles
//! (`Newmark::discrete_phase`, `Newmark::stability_limit`) against the stepper.

use faer::Mat;
use integrator::{LinearSystem, Newmark, Newton, Stepper, max_frequency};
use proptest::prelude::*;

/// A random symmetric positive definite matrix `A A^T + shift I` from `n^2` entries in [-1, 1].
fn spd(n: usize, entries: &[f64], shift: f64) -> Mat<f64> {
    let a = Mat::from_fn(n, n, |i, j| entries[i * n + j]);
    let mut s = &a * a.transpose();
    for i in 0..n {
        s[(i, i)] += shift;
    }
    s
}

fn quad(m: &Mat<f64>, x: &[f64]) -> f64 {
    let n = x.len();
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += x[i] * m[(i, j)] * x[j];
        }
    }
    s
}

/// A random undamped, unforced system with its initial state.
#[derive(Debug)]
struct Free {
    m: Mat<f64>,
    k: Mat<f64>,
    u0: Vec<f64>,
    v0: Vec<f64>,
}

fn free_system() -> impl Strategy<Value = Free> {
    (1usize..=8).prop_flat_map(|n| {
        (
            prop::collection::vec(-1.0..1.0f64, n * n),
            prop::collection::vec(-1.0..1.0f64, n * n),
            prop::collection::vec(-1.0..1.0f64, n),
            prop::collection::vec(-1.0..1.0f64, n),
            0.1..10.0f64,
        )
            .prop_map(move |(a, b, u0, v0, stiff)| Free {
                m: spd(n, &a, 0.1),
                k: spd(n, &b, 0.1) * stiff,
                u0,
                v0,
            })
    })
}

fn stepper(sys: &Free, scheme: Newmark) -> Stepper<LinearSystem<impl Fn(f64, &mut [f64])>> {
    let n = sys.m.nrows();
    let system = LinearSystem::new(
        sys.m.clone(),
        Mat::zeros(n, n),
        sys.k.clone(),
        |_t: f64, f: &mut [f64]| f.fill(0.0),
    );
    let newton = Newton {
        tol: 1e-12,
        ..Newton::default()
    };
    Stepper::new(system, scheme, newton, 0.0, &sys.u0, &sys.v0).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Average acceleration conserves `v^T M v / 2 + u^T K u / 2` exactly on a linear undamped
    /// system (Geradin & Rixen sec. 7.3.4), at any step: only round-off remains. Each step
    /// solves `S da = -psi` with `S = M + beta dt^2 K`, whose solution carries a relative error
    /// of about `n eps kappa(S)` (Golub & Van Loan, Matrix Computations, 4th ed., sec. 3.5),
    /// and updates `u` and `v` by increments (eq. 7) that are up to `Omega = omega_max dt` and
    /// `beta Omega^2` times the state, each rounded to an ulp of itself. Over `N` steps the
    /// energy drifts by at most `N eps (n kappa(S) + 1 + Omega + beta Omega^2)`, relative.
    #[test]
    fn average_acceleration_conserves_energy(sys in free_system(), omega_dt in 0.01..100.0f64) {
        let w = max_frequency(sys.m.as_ref(), sys.k.as_ref()).unwrap();
        let dt = omega_dt / w;
        let mut s = stepper(&sys, Newmark::AVERAGE_ACCELERATION);
        let energy = |u: &[f64], v: &[f64]| 0.5 * quad(&sys.m, v) + 0.5 * quad(&sys.k, u);
        let e0 = energy(&sys.u0, &sys.v0);
        prop_assume!(e0 > 1e-12, "a state at rest has no energy to conserve");
        let steps = 10_000;
        for _ in 0..steps {
            s.step(dt).unwrap();
        }
        let st = s.state();
        let drift = (energy(st.u, st.v) - e0).abs() / e0;
        let n = sys.m.nrows();
        let effective = &sys.m + Mat::<f64>::from_fn(n, n, |i, j| 0.25 * dt * dt * sys.k[(i, j)]);
        let eig = effective.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        let kappa = eig.iter().fold(0.0f64, |m, x| m.max(x.abs()))
            / eig.iter().fold(f64::INFINITY, |m, x| m.min(x.abs()));
        let increments = 1.0 + omega_dt + 0.25 * omega_dt * omega_dt;
        let bound = steps as f64 * f64::EPSILON * (n as f64 * kappa + increments);
        prop_assert!(
            drift <= bound,
            "relative drift {drift:e} > {bound:e} at omega_max dt = {omega_dt}, kappa(S) = {kappa:e}"
        );
    }

    /// Linear acceleration conserves the modified energy
    /// `Q = v^T M v / 2 + u^T K u / 2 + (beta - 1/4) dt^2 a^T M a / 2` (Krenk, Comput. Struct. 84,
    /// 2006), which with `a = -M^-1 K u` bounds the energy for `Omega = omega_max dt < 2 sqrt(3)`:
    /// `E <= Q / (1 - Omega^2 / 12)`.
    #[test]
    fn linear_acceleration_stays_bounded_below_its_limit(
        sys in free_system(),
        fraction in 0.05..0.98f64,
    ) {
        let scheme = Newmark::LINEAR_ACCELERATION;
        let limit = scheme.stability_limit().unwrap();
        let w = max_frequency(sys.m.as_ref(), sys.k.as_ref()).unwrap();
        let omega_dt = fraction * limit;
        let dt = omega_dt / w;
        let mut s = stepper(&sys, scheme);
        let energy = |u: &[f64], v: &[f64]| 0.5 * quad(&sys.m, v) + 0.5 * quad(&sys.k, u);
        let q = |u: &[f64], v: &[f64], a: &[f64]| {
            energy(u, v) + 0.5 * (scheme.beta - 0.25) * dt * dt * quad(&sys.m, a)
        };
        let st = s.state();
        let q0 = q(st.u, st.v, st.a);
        prop_assume!(q0 > 1e-12, "a state at rest has no energy to bound");
        let bound = q0 / (1.0 - omega_dt * omega_dt / 12.0);
        for _ in 0..10_000 {
            s.step(dt).unwrap();
            let st = s.state();
            prop_assert!(energy(st.u, st.v) <= bound * (1.0 + 1e-9));
        }
        let st = s.state();
        let drift = (q(st.u, st.v, st.a) - q0).abs() / q0;
        prop_assert!(drift <= 1e-10, "modified energy drift {drift:e}");
    }
}

/// Free vibration of `u'' + omega^2 u = 0` from `u = 1`: Newmark with `gamma = 1/2` gives
/// `u_n = A cos(n Omega_bar) + B sin(n Omega_bar)`, so `u_{n+1} + u_{n-1} = 2 cos(Omega_bar) u_n`
/// at every step, and the discrete period is `2 pi / Omega_bar` steps.
#[test]
fn period_elongation_matches_the_oracle_for_both_schemes() {
    let omega = 2.0 * std::f64::consts::PI;
    for scheme in [Newmark::AVERAGE_ACCELERATION, Newmark::LINEAR_ACCELERATION] {
        for dt_over_t in [0.05, 0.1, 0.2] {
            let dt = dt_over_t; // T = 1 s
            let phase = scheme.discrete_phase(omega * dt).unwrap();
            let system = LinearSystem::new(
                faer::mat![[1.0]],
                faer::mat![[0.0]],
                faer::mat![[omega * omega]],
                |_t: f64, f: &mut [f64]| f[0] = 0.0,
            );
            let newton = Newton {
                tol: 1e-12,
                ..Newton::default()
            };
            let mut s = Stepper::new(system, scheme, newton, 0.0, &[1.0], &[0.0]).unwrap();
            let mut u = vec![1.0];
            for _ in 0..200 {
                s.step(dt).unwrap();
                u.push(s.state().u[0]);
            }
            for w in u.windows(3) {
                if w[1].abs() > 0.1 {
                    let c = (w[0] + w[2]) / (2.0 * w[1]);
                    assert!(
                        (c - phase.cos()).abs() < 1e-11,
                        "{scheme:?} dt/T {dt_over_t}"
                    );
                }
            }
            // The closed form itself: u_n = cos(n Omega_bar) + B sin(n Omega_bar).
            let b = (u[1] - phase.cos()) / phase.sin();
            for (n, un) in u.iter().enumerate() {
                let x = n as f64 * phase;
                assert!((un - (x.cos() + b * x.sin())).abs() < 1e-9);
            }
            // The period lengthens, to leading order by Omega^2 (beta / 2 - 1 / 24) (expand both
            // sides of the oracle): Omega^2 / 12 for average acceleration (Geradin & Rixen
            // sec. 7.3.3), Omega^2 / 24 for linear acceleration; within 20 % up to dt/T = 0.2.
            let elongation = omega * dt / phase - 1.0;
            let leading = (omega * dt).powi(2) * (scheme.beta / 2.0 - 1.0 / 24.0);
            assert!(elongation > 0.0);
            assert!(
                (elongation - leading).abs() < 0.2 * leading,
                "{scheme:?} dt/T {dt_over_t}: elongation {elongation} against {leading}"
            );
        }
    }
}

/// Just below `Omega = 2 sqrt(3)` linear acceleration is bounded; just above it grows
/// geometrically, by the spectral radius of its amplification matrix per step.
#[test]
fn linear_acceleration_grows_just_above_its_limit() {
    let scheme = Newmark::LINEAR_ACCELERATION;
    let limit = scheme.stability_limit().unwrap();
    assert!((limit - 2.0 * 3.0f64.sqrt()).abs() < 1e-15);
    assert_eq!(Newmark::AVERAGE_ACCELERATION.stability_limit(), None);
    assert_eq!(scheme.discrete_phase(1.01 * limit), None);
    let run = |omega_dt: f64| {
        let system = LinearSystem::new(
            faer::mat![[1.0]],
            faer::mat![[0.0]],
            faer::mat![[1.0]],
            |_t: f64, f: &mut [f64]| f[0] = 0.0,
        );
        let mut s = Stepper::new(system, scheme, Newton::default(), 0.0, &[1.0], &[0.0]).unwrap();
        let mut peak = 0.0f64;
        for _ in 0..2000 {
            s.step(omega_dt).unwrap();
            peak = peak.max(s.state().u[0].abs());
        }
        peak
    };
    // Below: |u| <= sqrt(2 Q / (1 - Omega^2 / 12)) / omega with Q = 1/2 (beta - 1/4 term
    // included), about 4.5 at 0.99 of the limit.
    let below = run(0.99 * limit);
    let q0 = 0.5 + 0.5 * (scheme.beta - 0.25) * (0.99 * limit).powi(2);
    assert!(below <= (2.0 * q0 / (1.0 - 0.99f64.powi(2))).sqrt() * (1.0 + 1e-9));
    // Above: the characteristic polynomial lambda^2 - 2 A lambda + 1 with A < -1 has a root of
    // modulus |A| + sqrt(A^2 - 1) > 1.
    let w2 = (1.01 * limit).powi(2);
    let a = 1.0 - w2 / (2.0 * (1.0 + scheme.beta * w2));
    let rho = a.abs() + (a * a - 1.0).sqrt();
    let above = run(1.01 * limit);
    assert!(above > 0.01 * rho.powi(2000), "peak {above:e}, rho {rho}");
}
