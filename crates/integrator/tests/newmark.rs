//! The stepper against closed forms and invariants of linear and nonlinear oscillators.

use faer::{Mat, mat};
use integrator::{At, Error, LinearSystem, Newmark, Newton, Residual, Side, Stepper, TimeGrid};

/// Free damped oscillator `m u'' + c u' + k u = 0`, `u(0) = u0`, `v(0) = 0`, underdamped:
/// `u = u0 e^{-zeta w t} (cos wd t + zeta / sqrt(1 - zeta^2) sin wd t)` (Chopra, eq. 2.2.4).
fn free_damped(m: f64, c: f64, k: f64, u0: f64, t: f64) -> f64 {
    let w = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = w * (1.0 - zeta * zeta).sqrt();
    u0 * (-zeta * w * t).exp()
        * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
}

fn sdof(m: f64, c: f64, k: f64) -> LinearSystem<impl Fn(f64, &mut [f64])> {
    LinearSystem::new(mat![[m]], mat![[c]], mat![[k]], |_t, f: &mut [f64]| {
        f[0] = 0.0
    })
}

/// The oscillator released from `u = 1` at rest at t = 0.
fn released(
    m: f64,
    c: f64,
    k: f64,
    scheme: Newmark,
) -> Stepper<LinearSystem<impl Fn(f64, &mut [f64])>> {
    Stepper::new(
        sdof(m, c, k),
        scheme,
        Newton::default(),
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap()
}

fn error_at(scheme: Newmark, dt: f64) -> f64 {
    let (m, c, k) = (1.0, 1.0, 20.0);
    let grid = TimeGrid::new(0.0, 2.0, dt).unwrap();
    let mut s = released(m, c, k, scheme);
    s.run(&grid, ()).unwrap();
    (s.state().u[0] - free_damped(m, c, k, 1.0, 2.0)).abs()
}

#[test]
fn both_schemes_converge_at_second_order_on_a_damped_oscillator() {
    // Newmark with gamma = 1/2 is second-order accurate (Geradin & Rixen, sec. 7.3.3):
    // halving dt divides the global error by 4, so the observed order log2(e1/e2) is 2 up to
    // the O(dt) change of the leading error term over this range (a few hundredths).
    for scheme in [Newmark::AVERAGE_ACCELERATION, Newmark::LINEAR_ACCELERATION] {
        let e: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
            .iter()
            .map(|&dt| error_at(scheme, dt))
            .collect();
        for w in e.windows(2) {
            let p = (w[0] / w[1]).log2();
            assert!((p - 2.0).abs() < 0.1, "{scheme:?}: errors {e:?}, order {p}");
        }
    }
}

#[test]
fn average_acceleration_conserves_the_energy_of_an_undamped_system() {
    // The trapezoidal rule conserves the quadratic invariant v'Mv/2 + u'Ku/2 of a linear
    // undamped system exactly (Geradin & Rixen, sec. 7.3.4), whatever dt: only round-off remains.
    let m = mat![[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]];
    let k = mat![
        [300.0, -100.0, 0.0],
        [-100.0, 250.0, -150.0],
        [0.0, -150.0, 150.0]
    ];
    let energy = |u: &[f64], v: &[f64]| {
        let mut e = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                e += 0.5 * (m[(i, j)] * v[i] * v[j] + k[(i, j)] * u[i] * u[j]);
            }
        }
        e
    };
    let sys = LinearSystem::new(
        m.clone(),
        Mat::zeros(3, 3),
        k.clone(),
        |_t, f: &mut [f64]| {
            f.fill(0.0);
        },
    );
    let (u0, v0) = ([0.1, -0.2, 0.3], [1.0, 0.0, -0.5]);
    let e0 = energy(&u0, &v0);
    // dt far beyond the highest period's stability limit of explicit schemes.
    let mut s = Stepper::new(
        sys,
        Newmark::AVERAGE_ACCELERATION,
        Newton::default(),
        0.0,
        &u0,
        &v0,
    )
    .unwrap();
    for _ in 0..10_000 {
        s.step(0.05).unwrap();
        let st = s.state();
        let drift = (energy(st.u, st.v) - e0).abs() / e0;
        assert!(
            drift < 1e-10,
            "relative energy drift {drift} at t = {}",
            st.t
        );
    }
}

#[test]
fn a_linear_step_takes_one_iteration_and_the_counters_say_so() {
    // The first Newton iteration solves a linear system exactly, so a piecewise-linear system
    // takes one iteration a step, with one residual each plus the start-up one. Its effective
    // matrix is assembled and factorized once (with M's factorization at start-up) and reused
    // by every other step: the grid steps differ only in their last bits.
    let grid = TimeGrid::new(0.0, 1.0, 0.01).unwrap();
    let mut s = Stepper::new(
        sdof(1.0, 1.0, 20.0),
        Newmark::default(),
        Newton::default(),
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap();
    s.run(&grid, ()).unwrap();
    let st = s.stats();
    assert_eq!(st.steps, 100);
    assert_eq!(st.iterations, 100);
    assert_eq!(st.max_iterations, 1);
    assert_eq!(st.residual_evals, 101);
    assert_eq!(st.tangent_evals, 1);
    assert_eq!(st.factorizations, 2);
    assert_eq!(st.cache_hits, 99);
    assert_eq!(s.state().t, 1.0);
    // The step is solved to round-off: the residual of eq. 4 at the end vanishes.
    let (st, m, c, k) = (s.state(), 1.0, 1.0, 20.0);
    let psi = m * st.a[0] + c * st.v[0] + k * st.u[0];
    assert!(psi.abs() < 1e-13 * (k * st.u[0]).abs().max(1e-300), "{psi}");
}

/// Duffing oscillator `u'' + u + eps u^3 = 0`, for Newton's behaviour on a smooth nonlinearity.
struct Duffing {
    eps: f64,
}

impl Residual for Duffing {
    fn dim(&self) -> usize {
        1
    }
    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        vec![(0, 0, 1.0)]
    }
    fn internal_force(&self, _at: &At<'_>, u: &[f64], _v: &[f64], p: &mut [f64]) {
        p[0] = u[0] + self.eps * u[0].powi(3);
    }
    fn add_tangent(
        &self,
        _at: &At<'_>,
        u: &[f64],
        _v: &[f64],
        cu: f64,
        _cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        add(0, 0, cu * (1.0 + 3.0 * self.eps * u[0] * u[0]));
    }
    fn external_force(&self, _t: f64, _side: Side, f: &mut [f64]) {
        f[0] = 0.0;
    }
}

/// A unit oscillator `u'' + u = 0` with two history variables: the displacement of the last
/// accepted step and the number of accepted steps. Its force is not finite at a trial that
/// moves more than `reach` from the last accepted displacement, so that long steps fail and
/// are halved: the history must follow the accepted steps only.
struct Tethered {
    reach: f64,
}

impl Residual for Tethered {
    fn dim(&self) -> usize {
        1
    }
    fn mass_entries(&self) -> Vec<(usize, usize, f64)> {
        vec![(0, 0, 1.0)]
    }
    fn internal_force(&self, at: &At<'_>, u: &[f64], _v: &[f64], p: &mut [f64]) {
        p[0] = if (u[0] - at.history[0]).abs() > self.reach {
            f64::NAN
        } else {
            u[0]
        };
    }
    fn add_tangent(
        &self,
        _at: &At<'_>,
        _u: &[f64],
        _v: &[f64],
        cu: f64,
        _cv: f64,
        add: &mut dyn FnMut(usize, usize, f64),
    ) {
        add(0, 0, cu);
    }
    fn external_force(&self, _t: f64, _side: Side, f: &mut [f64]) {
        f[0] = 0.0;
    }
    fn history_len(&self) -> usize {
        2
    }
    fn initial_history(&self, u: &[f64], _v: &[f64], h: &mut [f64]) {
        h[0] = u[0];
        h[1] = 0.0;
    }
    fn commit_history(&self, at: &At<'_>, u: &[f64], _v: &[f64], h: &mut [f64]) {
        assert_eq!(
            h, at.history,
            "commit starts from the last accepted history"
        );
        h[0] = u[0];
        h[1] += 1.0;
    }
}

#[test]
fn history_variables_follow_the_accepted_steps_through_halving_and_failure() {
    let newton = Newton::default();
    let mut s = Stepper::new(
        Tethered { reach: 0.1 },
        Newmark::default(),
        newton,
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap();
    // Steps of 0.5 move the unit oscillator by up to about 0.5: each is halved until the
    // parts move less than 0.1.
    for _ in 0..8 {
        s.step(0.5).unwrap();
    }
    let st = s.stats();
    assert!(st.retries > 0, "no step was halved: {st:?}");
    let state = s.state();
    assert_eq!(state.history[0], state.u[0]);
    assert_eq!(state.history[1], st.steps as f64);
    // A step that halving cannot cure leaves state and history where they were.
    let mut tight = Stepper::new(
        Tethered { reach: 1e-9 },
        Newmark::default(),
        Newton {
            max_halvings: 2,
            ..newton
        },
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap();
    assert!(tight.step(0.5).is_err());
    let state = tight.state();
    assert_eq!(
        (state.t, state.u[0], state.history),
        (0.0, 1.0, &[1.0, 0.0][..])
    );
}

/// The Duffing oscillator with eps = 0.5 released from u = 1 at rest.
fn duffing(newton: Newton) -> Stepper<Duffing> {
    Stepper::new(
        Duffing { eps: 0.5 },
        Newmark::default(),
        newton,
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap()
}

#[test]
fn average_acceleration_conserves_the_midpoint_energy_of_a_duffing_oscillator() {
    // For a nonlinear spring the trapezoidal rule conserves energy only to O(dt^2) per period
    // with no secular drift; its error stays bounded over many periods.
    let sys = Duffing { eps: 0.5 };
    let energy = |u: f64, v: f64| 0.5 * v * v + 0.5 * u * u + 0.125 * u.powi(4);
    let mut s = Stepper::new(
        &sys,
        Newmark::default(),
        Newton::default(),
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap();
    let e0 = energy(1.0, 0.0);
    let mut worst = 0.0f64;
    for _ in 0..20_000 {
        s.step(1e-2).unwrap();
        let st = s.state();
        worst = worst.max((energy(st.u[0], st.v[0]) - e0).abs() / e0);
    }
    // Local energy error of the trapezoidal rule on a quartic potential: of order
    // (omega dt)^2 eps / 8 ~ 1e-5 here; a drifting scheme would exceed 1e-3 over 30 periods.
    assert!(worst < 1e-4, "worst relative energy error {worst}");
    assert!(
        s.stats().max_iterations <= 4,
        "Newton should converge quadratically"
    );
}

#[test]
fn non_convergence_is_an_error_that_leaves_the_state_unchanged() {
    let newton = Newton {
        max_iter: 1,
        max_halvings: 0,
        ..Newton::default()
    };
    let mut s = duffing(newton);
    let before = (s.state().u[0], s.state().v[0], s.state().a[0]);
    match s.step(0.1) {
        Err(Error::NotConverged {
            t,
            step,
            iter,
            residual,
            ..
        }) => {
            assert!((t - 0.1).abs() < 1e-15);
            assert_eq!(step, 1);
            assert_eq!(iter, 1);
            assert!(residual > 0.0 && residual.is_finite());
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let st = s.state();
    assert_eq!((st.u[0], st.v[0], st.a[0]), before);
    assert_eq!(st.t, 0.0);
    assert_eq!(s.step_index(), 0);
}

#[test]
fn a_blow_up_is_reported_as_non_finite() {
    // A huge softening cubic drives the Newton iterate to infinity in one increment.
    let sys = Duffing { eps: -1e300 };
    let mut s = Stepper::new(
        sys,
        Newmark::default(),
        Newton::default(),
        0.0,
        &[1.0],
        &[0.0],
    )
    .unwrap();
    let err = s.step(1.0).unwrap_err();
    assert!(
        matches!(
            err,
            Error::NonFinite { step: 1, .. }
                | Error::NotConverged { .. }
                | Error::SingularTangent { .. }
        ),
        "{err:?}"
    );
}

#[test]
fn singular_mass_and_bad_options_are_refused() {
    let sys = LinearSystem::new(
        mat![[0.0]],
        mat![[0.0]],
        mat![[1.0]],
        |_t, f: &mut [f64]| f[0] = 0.0,
    );
    assert!(matches!(
        Stepper::new(
            sys,
            Newmark::default(),
            Newton::default(),
            0.0,
            &[0.0],
            &[0.0]
        ),
        Err(Error::SingularMass { pivot: 0, .. })
    ));
    let bad = Newmark {
        alpha_m: 0.0,
        alpha_f: 0.0,
        gamma: 0.5,
        beta: 0.0,
    };
    assert!(matches!(
        Stepper::new(
            sdof(1.0, 0.0, 1.0),
            bad,
            Newton::default(),
            0.0,
            &[0.0],
            &[0.0]
        ),
        Err(Error::Scheme { .. })
    ));
    assert!(matches!(
        Stepper::new(
            sdof(1.0, 0.0, 1.0),
            Newmark::default(),
            Newton::default(),
            0.0,
            &[f64::NAN],
            &[0.0]
        ),
        Err(Error::InitialState { dof: 0, .. })
    ));
    let mut s = Stepper::new(
        sdof(1.0, 0.0, 1.0),
        Newmark::default(),
        Newton::default(),
        0.0,
        &[0.0],
        &[0.0],
    )
    .unwrap();
    assert!(matches!(s.step(0.0), Err(Error::TimeStep { .. })));
    assert!(matches!(s.step(f64::NAN), Err(Error::TimeStep { .. })));
}

#[test]
fn the_time_grid_lands_on_its_end() {
    let g = TimeGrid::new(0.0, 5.0, 1e-4).unwrap();
    assert_eq!(g.steps(), 50_000);
    assert_eq!(g.time(50_000), 5.0);
    assert_eq!(g.time(1), 1e-4);
    let g = TimeGrid::new(0.0, 1.0, 0.3).unwrap();
    assert_eq!(g.steps(), 4);
    assert!((g.time(3) - 0.9).abs() < 1e-15);
    assert_eq!(g.time(4), 1.0);
    assert!(TimeGrid::new(0.0, 0.0, 0.1).is_err());
    assert!(TimeGrid::new(0.0, 1.0, -0.1).is_err());
}

#[test]
fn a_failed_step_is_retried_as_two_halves() {
    // Four iterations are not enough for one step of 2 s on this Duffing oscillator, but are
    // for steps of 1 s: the step is halved once, and its halves are exactly two steps of 1 s.
    let newton = Newton {
        max_iter: 4,
        ..Newton::default()
    };
    let mut plain = duffing(Newton {
        max_halvings: 0,
        ..newton
    });
    assert!(matches!(plain.step(2.0), Err(Error::NotConverged { .. })));

    let mut halved = duffing(newton);
    halved.step(2.0).unwrap();
    let mut two = duffing(newton);
    two.step(1.0).unwrap();
    two.step(1.0).unwrap();
    let (h, w) = (halved.state(), two.state());
    assert_eq!((h.t, h.u, h.v, h.a), (w.t, w.u, w.v, w.a));
    assert_eq!(halved.stats().retries, 1);
    assert_eq!(halved.stats().steps, 2);
}

#[test]
fn exhausted_halvings_report_the_failure_and_restore_the_state() {
    // One iteration never converges (a step needs two), at any step size: every level fails.
    let newton = Newton {
        max_iter: 1,
        max_halvings: 3,
        ..Newton::default()
    };
    let mut s = duffing(newton);
    let err = s.step(0.8).unwrap_err();
    // The deepest attempt, a step of 0.8 / 2^3 from the start, is the one reported.
    assert!(
        matches!(err, Error::NotConverged { step: 1, iter: 1, t, .. } if (t - 0.1).abs() < 1e-15),
        "{err:?}"
    );
    assert_eq!(s.stats().retries, 3);
    let st = s.state();
    assert_eq!((st.t, st.u[0], st.v[0]), (0.0, 1.0, 0.0));
    assert_eq!(s.step_index(), 0);
}

/// A damped, forced 2-DOF chain, for comparing schemes step by step.
fn forced_chain() -> LinearSystem<impl Fn(f64, &mut [f64])> {
    LinearSystem::new(
        mat![[2.0, 0.0], [0.0, 1.0]],
        mat![[0.3, -0.1], [-0.1, 0.1]],
        mat![[300.0, -100.0], [-100.0, 100.0]],
        |t: f64, f: &mut [f64]| {
            f[0] = (3.0 * t).sin();
            f[1] = 0.5;
        },
    )
}

fn final_state(scheme: Newmark, steps: usize, dt: f64) -> Vec<f64> {
    let mut s = Stepper::new(
        forced_chain(),
        scheme,
        Newton::default(),
        0.0,
        &[0.01, 0.0],
        &[0.0, 0.2],
    )
    .unwrap();
    for _ in 0..steps {
        s.step(dt).unwrap();
    }
    let st = s.state();
    st.u.iter().chain(st.v).chain(st.a).copied().collect()
}

#[test]
fn generalized_alpha_with_rho_one_and_hht_with_zero_are_average_acceleration() {
    // rho_inf = 1 gives alpha_m = alpha_f = 1/2, gamma = 1/2, beta = 1/4: the residual is the
    // mean of the trapezoidal rule's at n and n+1, and the one at n vanishes, so the steps agree
    // to round-off (Chung & Hulbert 1993). HHT with alpha = 0 is the trapezoidal rule itself.
    let aa = final_state(Newmark::AVERAGE_ACCELERATION, 2000, 1e-2);
    for scheme in [
        Newmark::generalized_alpha(1.0).unwrap(),
        Newmark::hht(0.0).unwrap(),
    ] {
        let other = final_state(scheme, 2000, 1e-2);
        let scale = aa.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (x, y) in aa.iter().zip(&other) {
            assert!((x - y).abs() <= 1e-12 * scale, "{scheme:?}: {x} vs {y}");
        }
    }
}

#[test]
fn generalized_alpha_damps_an_unresolved_mode_and_keeps_second_order() {
    // A mode with omega dt = 1000: the amplification matrix tends to a triple eigenvalue
    // -rho_inf (Chung & Hulbert 1993, sec. 3), a Jordan block, so n steps leave of order
    // n^2 rho_inf^n of it: 30 steps at rho_inf = 0.5, 900 * 0.5^30 ~ 1e-6. The trapezoidal rule
    // keeps all of it.
    let stiff = || {
        LinearSystem::new(
            mat![[1.0]],
            mat![[0.0]],
            mat![[1e6]],
            |_t, f: &mut [f64]| f[0] = 0.0,
        )
    };
    let after = |scheme| {
        let mut s = Stepper::new(stiff(), scheme, Newton::default(), 0.0, &[1.0], &[0.0]).unwrap();
        for _ in 0..30 {
            s.step(1.0).unwrap();
        }
        s.state().u[0].abs()
    };
    assert!(after(Newmark::generalized_alpha(0.5).unwrap()) < 1e-4);
    assert!(after(Newmark::AVERAGE_ACCELERATION) > 0.5);
    // On the resolved damped oscillator the method stays second order.
    let scheme = Newmark::generalized_alpha(0.5).unwrap();
    let e: Vec<f64> = [1e-2, 5e-3, 2.5e-3]
        .iter()
        .map(|&dt| error_at(scheme, dt))
        .collect();
    for w in e.windows(2) {
        let p = (w[0] / w[1]).log2();
        assert!((p - 2.0).abs() < 0.1, "errors {e:?}, order {p}");
    }
}

#[test]
fn modified_newton_reaches_the_same_state_with_one_factorization_a_step() {
    let tol = 1e-12;
    let mut full = duffing(Newton {
        tol,
        ..Newton::default()
    });
    let mut modified = duffing(Newton {
        tol,
        modified: true,
        ..Newton::default()
    });
    for _ in 0..200 {
        full.step(0.05).unwrap();
        modified.step(0.05).unwrap();
    }
    let (f, m) = (full.state(), modified.state());
    // Both converge to the same root of eq. 4 at every step, to the tolerance.
    assert!((f.u[0] - m.u[0]).abs() < 1e-9, "{} {}", f.u[0], m.u[0]);
    let (sf, sm) = (full.stats(), modified.stats());
    assert_eq!(
        sm.factorizations,
        1 + 200,
        "one at the start (the mass) and one a step"
    );
    assert!(sf.factorizations > sm.factorizations);
    // Linear convergence costs iterations.
    assert!(sm.iterations > sf.iterations);
}

/// The amplification matrix `A` of the alpha family on the undamped oscillator `u'' + w^2 u = 0`
/// with `Omega = w h`, in the variables `(u, h v, h^2 a)`, written from the scheme's definition
/// (Hilber, Hughes & Taylor 1977; Chung & Hulbert 1993, sec. 3): the balance
/// `(1 - am) a1 + am a0 + (1 - af) w^2 u1 + af w^2 u0 = 0` with Newmark's
/// `u1 = u0 + h v0 + h^2 ((1/2 - beta) a0 + beta a1)` and `v1 = v0 + h ((1 - gamma) a0 + gamma a1)`.
fn amplification(s: Newmark, omega_h: f64) -> Mat<f64> {
    let o = omega_h * omega_h;
    let (am, af, g, b) = (s.alpha_m, s.alpha_f, s.gamma, s.beta);
    let d = (1.0 - am) + (1.0 - af) * b * o;
    let za = [
        -o / d,
        -(1.0 - af) * o / d,
        -(am + (1.0 - af) * o * (0.5 - b)) / d,
    ];
    let mut a = Mat::zeros(3, 3);
    for j in 0..3 {
        let e = [[1.0, 1.0, 0.5 - b], [0.0, 1.0, 1.0 - g]];
        a[(0, j)] = e[0][j] + b * za[j];
        a[(1, j)] = e[1][j] + g * za[j];
        a[(2, j)] = za[j];
    }
    a
}

/// HHT-alpha on a linear oscillator against its amplification matrix:
/// - the displacements obey the matrix's characteristic recurrence (Cayley-Hamilton),
///   `u_{n+3} = A1 u_{n+2} - A2 u_{n+1} + A3 u_n` with the trace, the sum of principal minors
///   and the determinant, to round-off;
/// - the amplitude decay per step `rho` and the phase per step `Omega_bar` measured from the run
///   are those of the matrix's principal eigenvalue pair: its algorithmic damping
///   `-ln(rho) / Omega_bar` and period elongation `Omega / Omega_bar - 1`;
/// - the matrix itself has Hilber's spectral radius `(1 + alpha) / (1 - alpha)` at
///   `Omega -> infinity`, and damps more as `|alpha|` grows, none at `alpha = 0`.
#[test]
fn hht_follows_its_amplification_matrix() {
    for alpha in [-0.05, -0.1, -1.0 / 3.0] {
        let scheme = Newmark::hht(alpha).unwrap();
        let infinite = amplification(scheme, 1e7).eigenvalues().unwrap();
        let radius = infinite.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let hilber = (1.0 + alpha) / (1.0 - alpha);
        // At alpha = -1/3 the limit is a multiple root, whose computed eigenvalues move as the
        // cube root of a perturbation: of 1 / Omega^2 = 1e-14 here, so within 1e-4.
        assert!(
            (radius - hilber).abs() < 1e-4,
            "alpha {alpha}: {radius} vs {hilber}"
        );
        for omega_h in [0.1, 0.5, 1.0] {
            let a = amplification(scheme, omega_h);
            let m = |i: usize, j: usize| a[(i, j)];
            let c1 = m(0, 0) + m(1, 1) + m(2, 2);
            let c2 = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0) + m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0)
                + m(1, 1) * m(2, 2)
                - m(1, 2) * m(2, 1);
            let c3 = a.determinant();
            let eig = a.eigenvalues().unwrap();
            let pair = eig
                .iter()
                .find(|z| z.im > 0.0)
                .expect("an oscillating pair");
            let spurious = eig.iter().map(|z| z.norm()).fold(f64::INFINITY, f64::min);
            let (rho, phase) = (pair.norm(), pair.im.atan2(pair.re));
            assert!(
                rho < 1.0 && spurious < rho / 3.0,
                "alpha {alpha}, Omega {omega_h}: {eig:?}"
            );

            // The run: unit mass, w = Omega, steps of 1 s.
            let steps = 400;
            let k = omega_h * omega_h;
            let mut s = released(1.0, 0.0, k, scheme);
            let mut u = vec![1.0];
            for _ in 0..steps {
                s.step(1.0).unwrap();
                u.push(s.state().u[0]);
            }
            for n in 0..steps - 2 {
                let r = u[n + 3] - c1 * u[n + 2] + c2 * u[n + 1] - c3 * u[n];
                assert!(
                    r.abs() <= 1e-13 * 8.0,
                    "alpha {alpha}, Omega {omega_h}, step {n}: {r}"
                );
            }
            // For u_n = C rho^n cos(n phase + phi), u_n^2 - u_{n-1} u_{n+1} =
            // C^2 rho^{2n} sin^2(phase) and u_{n+1} + rho^2 u_{n-1} = 2 rho cos(phase) u_n.
            // The spurious root has decayed below round-off by step 100 (its modulus is at most
            // a third of rho at these Omega).
            let q = |n: usize| u[n] * u[n] - u[n - 1] * u[n + 1];
            let (n0, n1) = (100, 300);
            let rho_run = (q(n1) / q(n0)).powf(0.5 / (n1 - n0) as f64);
            let cos_run = (u[n0 + 1] + rho_run * rho_run * u[n0 - 1]) / (2.0 * rho_run * u[n0]);
            assert!(
                (rho_run - rho).abs() < 1e-12,
                "alpha {alpha}, Omega {omega_h}: rho {rho_run} vs {rho}"
            );
            if u[n0].abs() > 0.1 {
                assert!(
                    (cos_run - phase.cos()).abs() < 1e-9,
                    "alpha {alpha}, Omega {omega_h}: cos {cos_run} vs {}",
                    phase.cos()
                );
            }
            let damping = -rho.ln() / phase;
            let elongation = omega_h / phase - 1.0;
            assert!(damping > 0.0 && elongation > 0.0);
            // Average acceleration at the same Omega: no damping, a smaller elongation.
            let aa = Newmark::AVERAGE_ACCELERATION
                .discrete_phase(omega_h)
                .unwrap();
            assert!(
                elongation > omega_h / aa - 1.0,
                "alpha {alpha}, Omega {omega_h}"
            );
        }
    }
}
