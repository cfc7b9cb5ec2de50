//! Branches of periodic orbits against closed forms and the stepped sine: the impact pair of
//! `fixtures/ip_frf.json` (its grid points against `clunk frf`, its folds against the sweeps'
//! jumps, its grazing against the linear in-contact response), and a weakly hardening
//! Duffing oscillator against its first-order harmonic balance.

use std::f64::consts::TAU;

use analysis::frf;
use analysis::orbits::{self, Bifurcation, Orbits, Point};
use drivetrain::{Model, Valid};
use serde_json::json;

fn fixture(name: &str) -> Valid {
    let path = format!("{}/../../fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    Valid::new(Model::from_json(&text, name).unwrap(), name).unwrap()
}

fn spec(range: (f64, f64), grid: Vec<f64>) -> orbits::Spec {
    orbits::Spec {
        load: 0,
        range,
        grid,
        starts: vec![range.0],
        periods: 1,
        min_steps: 64,
        tol: 1e-10,
        max_points: 400,
        settle_periods: 2000,
    }
}

fn points(o: &Orbits) -> &[Point] {
    &o.branches[0].points
}

fn bifurcations(o: &Orbits, kind: Bifurcation) -> Vec<f64> {
    points(o)
        .iter()
        .filter(|p| p.bifurcation == Some(kind))
        .filter_map(|p| p.bifurcation_hz)
        .collect()
}

fn ip_frf_branch() -> Orbits {
    let grid = frf::frequencies(4.0, 34.0, 16, false).unwrap();
    orbits::run(
        &fixture("ip_frf"),
        "ip_frf",
        &spec((4.0, 34.0), grid),
        &|| {},
    )
    .unwrap()
}

fn stepped_sine(lo: f64, hi: f64, n: usize, tol: f64) -> frf::Frf {
    swept(
        lo,
        hi,
        n,
        tol,
        vec![frf::Direction::Up, frf::Direction::Down],
    )
}

fn swept(lo: f64, hi: f64, n: usize, tol: f64, directions: Vec<frf::Direction>) -> frf::Frf {
    let spec = frf::Spec {
        load: 0,
        frequencies: frf::frequencies(lo, hi, n, false).unwrap(),
        directions,
        tol,
        max_periods: 5000,
        min_steps: 64,
    };
    frf::run(&fixture("ip_frf"), "ip_frf", &spec, &|| {}).unwrap()
}

/// Every point of the stepped sine is a stable orbit of the branch at the same frequency, on
/// the same grid of steps: its mesh extremes, first harmonic and DOF amplitudes within 1e-3
/// of the mesh's peak-to-peak (or of the DOF's). The stepped sine stops once the Poincaré
/// map changes by less than `tol` of the peak-to-peak a period; what is left of a transient
/// decaying by the spectral radius `rho` a period is then at most `tol rho / (1 - rho)`,
/// 5e-5 at `tol = 1e-6` and the largest radius here, 0.985. Every stable grid point is a
/// stepped sine's too (the impacting ones the 2 Hz down sweep leaves early, a 0.1 Hz one's),
/// and the hysteresis band has its three orbits at each grid frequency.
#[test]
fn the_stepped_sine_lands_on_the_stable_grid_points_of_the_branch() {
    let branch = ip_frf_branch();
    let sine = stepped_sine(4.0, 34.0, 16, 1e-6);
    let grid: Vec<&Point> = points(&branch).iter().filter(|p| p.grid).collect();
    let distance = |o: &Point, s: &frf::Point| {
        let (m, n) = (&o.meshes[0], &s.meshes[0]);
        let p2p = n.delta_max - n.delta_min;
        let mesh = [
            m.delta_min - n.delta_min,
            m.delta_max - n.delta_max,
            m.delta_h1_amplitude - n.delta_h1_amplitude,
        ]
        .iter()
        .fold(0.0f64, |x, d| x.max(d.abs() / p2p));
        o.dofs.iter().zip(&s.dofs).fold(mesh, |x, (a, b)| {
            x.max((a.u_amplitude - b.u_amplitude).abs() / (2.0 * b.u_amplitude))
        })
    };
    for s in &sine.points {
        let best = grid
            .iter()
            .filter(|o| o.orbit.frequency_hz == s.frequency_hz)
            .map(|o| (distance(o, s), o.orbit.stable))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap_or_else(|| panic!("no grid point at {} Hz", s.frequency_hz));
        assert!(
            best.0 <= 1e-3 && best.1,
            "{} Hz ({:?}): nearest orbit {best:?}",
            s.frequency_hz,
            s.direction
        );
    }
    // The other way round: every stable grid point is a stepped sine's, the impacting ones
    // below the 2 Hz down sweep's jump reached by a down sweep at 0.1 Hz steps.
    let fine = swept(12.9, 34.0, 212, 1e-6, vec![frf::Direction::Down]);
    for o in grid.iter().filter(|o| o.orbit.stable) {
        let f = o.orbit.frequency_hz;
        let best = sine
            .points
            .iter()
            .chain(&fine.points)
            .filter(|s| (s.frequency_hz - f).abs() <= 1e-9 * f)
            .map(|s| distance(o, s))
            .fold(f64::INFINITY, f64::min);
        assert!(
            best <= 1e-3,
            "the stable orbit at {f} Hz: nearest stepped sine {best}"
        );
    }
    for f in frf::frequencies(14.0, 28.0, 8, false).unwrap() {
        let at: Vec<&&Point> = grid.iter().filter(|o| o.orbit.frequency_hz == f).collect();
        let stable = at.iter().filter(|o| o.orbit.stable).count();
        assert_eq!((at.len(), stable), (3, 2), "{f} Hz");
    }
}

/// The folds bound the hysteresis: the up sweep leaves the no-impact branch where it ends, so
/// the upper fold lies inside the up sweep's jump interval, at 2 Hz steps and at 0.25 Hz; the
/// down sweep cannot stay on the impacting branch past its lower fold, so that fold lies at
/// or below the down sweep's jump interval at either step, and inside it at 0.1 Hz.
#[test]
fn the_folds_bound_the_stepped_sines_jumps() {
    let branch = ip_frf_branch();
    let folds = bifurcations(&branch, Bifurcation::Fold);
    assert_eq!(folds.len(), 2, "{folds:?}");
    let (low, high) = (folds[0].min(folds[1]), folds[0].max(folds[1]));
    for (lo, n) in [(4.0, 16), (12.0, 89)] {
        let sine = stepped_sine(lo, 34.0, n, 1e-4);
        let band = &sine.hysteresis[0];
        let [a, b] = band.up_jump_hz;
        assert!(a < high && high < b, "upper fold {high} outside {a}..{b}");
        assert!(
            low < band.down_jump_hz[1],
            "lower fold {low} above {:?}",
            band.down_jump_hz
        );
    }
    // At 0.1 Hz steps the down sweep holds the impacting branch down to its fold: the jump
    // interval contains it. (At 0.25 Hz the basin of the impacting orbit, which narrows as
    // the unstable orbit closes in towards the fold, is missed one step early.)
    let down = swept(12.9, 34.0, 212, 1e-4, vec![frf::Direction::Down]);
    let jump = down
        .points
        .windows(2)
        .find(|w| w[0].regime != w[1].regime)
        .map(|w| (w[1].frequency_hz, w[0].frequency_hz))
        .expect("a jump");
    assert!(
        jump.0 < low && low < jump.1,
        "lower fold {low} outside {jump:?}"
    );
    // Between the folds the middle of the branch is unstable, and only there.
    for p in points(&branch) {
        let f = p.orbit.frequency_hz;
        if !(low - 1e-3..=high + 1e-3).contains(&f) {
            assert!(p.orbit.stable, "{f} Hz outside the band is unstable");
        }
    }
    assert!(points(&branch).iter().filter(|p| !p.orbit.stable).count() >= 8);
}

/// Before the teeth separate the pair moves as a linear system in contact, so the grazing
/// frequency is where the linear response's mesh deflection amplitude `X(f)` reaches the
/// mean deflection past the flank, `T0 / (r k_m)` (Comparin & Singh 1989: the no-impact to
/// single-sided boundary where the alternating mesh force equals the mean). The discrete
/// map's frequencies differ from the continuous ones by the trapezoidal rule's period error
/// `(w h)^2 / 12` at the mesh mode (3.3e-5 relative), which moves `X(f)` by at most its
/// slope times that shift.
#[test]
fn the_branch_grazes_where_the_linear_response_reaches_the_flank() {
    let branch = ip_frf_branch();
    let grazing = bifurcations(&branch, Bifurcation::Grazing);
    assert_eq!(grazing.len(), 1, "{grazing:?}");
    let (j, r, km, cm, ks, cs, t0, a) = (0.5, 0.01, 1e8, 5e4, 10.0, 1.0, 0.45, 0.2);
    let x = |f: f64| {
        let w = TAU * f;
        let z = faer::c64::new(km, w * cm);
        let i = faer::c64::new(0.0, 1.0);
        // Rows: the input gear, the output gear; delta = r (u1 - u2).
        let a11 = z * (r * r) - faer::c64::new(j * w * w, 0.0);
        let a12 = -z * (r * r);
        let a22 = z * (r * r) + faer::c64::new(ks - j * w * w, 0.0) + i * (w * cs);
        let det = a11 * a22 - a12 * a12;
        let (u1, u2) = (a22 * a / det, -a12 * a / det);
        ((u1 - u2) * r).norm()
    };
    let gap = t0 / r / km;
    // Bisection on X(f) = gap below the resonance.
    let (mut lo, mut hi) = (20.0, 31.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if x(mid) < gap { lo = mid } else { hi = mid }
    }
    let exact = 0.5 * (lo + hi);
    let wm = (2.0 * km * r * r / j).sqrt();
    let h = 1e-4;
    let shift = exact * (wm * h).powi(2) / 12.0;
    assert!(
        (grazing[0] - exact).abs() <= 4.0 * shift + 1e-4,
        "grazing at {} Hz, linear response at {exact} Hz",
        grazing[0]
    );
}

const J: f64 = 0.05; // kg m^2
const K: f64 = 2000.0; // N m/rad
const C: f64 = 0.1; // N m s/rad
const A: f64 = 0.2; // N m
const ALPHA: f64 = 2e6; // N m/rad^3

/// First-order harmonic balance of `J u'' + C u' + K u + alpha u^3 = A sin(w t)`
/// (Nayfeh & Mook, Nonlinear Oscillations, 1979, sec. 4.1): with `x = a^2`,
/// `q^2 x^3 + 2 p q x^2 + (p^2 + C^2 w^2) x - A^2 = 0`, `p = K - J w^2`, `q = 3 alpha / 4`.
fn harmonic_balance(f: f64) -> Vec<f64> {
    let w = TAU * f;
    let (p, q) = (K - J * w * w, 0.75 * ALPHA);
    let (c3, c2, c1, c0) = (q * q, 2.0 * p * q, p * p + C * C * w * w, -A * A);
    // The real roots of the cubic by its companion matrix.
    let m = faer::Mat::from_fn(3, 3, |i, j| match (i, j) {
        (0, _) => [-c2 / c3, -c1 / c3, -c0 / c3][j],
        (1, 0) | (2, 1) => 1.0,
        _ => 0.0,
    });
    let e = m.eigen().unwrap();
    (0..3)
        .map(|k| e.S()[k])
        .filter(|z| z.im.abs() <= 1e-9 * z.re.abs() && z.re > 0.0)
        .map(|z| z.re.sqrt())
        .collect()
}

/// The cubic's discriminant in `x`: negative with one real root, positive with three; its
/// sign changes at the harmonic balance's folds.
fn discriminant(f: f64) -> f64 {
    let w = TAU * f;
    let (p, q) = (K - J * w * w, 0.75 * ALPHA);
    let (a, b, c, d) = (q * q, 2.0 * p * q, p * p + C * C * w * w, -A * A);
    18.0 * a * b * c * d - 4.0 * b.powi(3) * d + b * b * c * c
        - 4.0 * a * c.powi(3)
        - 27.0 * a * a * d * d
}

/// A hardening Duffing oscillator with `alpha a^2 / K <= 0.1` over the branch: every point's
/// amplitude within 1 % of a harmonic-balance root at its frequency, and the two folds within
/// 1 % of the balance's (they agree to 1e-4 here). The third harmonic the balance leaves out is
/// `alpha a^3 / (4 (9 J w^2 - K))` against `a`, under 0.5 % here.
#[test]
fn a_weak_duffing_branch_follows_its_harmonic_balance_through_both_folds() {
    let model = json!({
        "name": "duffing",
        "dofs": [{"name": "mass", "inertia": J}],
        "springs": [{"name": "spring", "from": "mass", "to": "ground", "stiffness": K,
                     "damping": C, "cubic": ALPHA}],
        "loads": [{"dof": "mass", "signal": {"kind": "harmonic", "amplitude": A,
                   "omega": 100.0}}],
        "solver": {"t_end": 1.0, "dt": 1e-4, "tol": 1e-12}
    });
    let model = Valid::new(
        Model::from_json(&model.to_string(), "duffing").unwrap(),
        "duffing",
    )
    .unwrap();
    let o = orbits::run(&model, "duffing", &spec((28.0, 36.0), Vec::new()), &|| {}).unwrap();
    let mut peak = 0.0f64;
    for p in points(&o) {
        let (f, a) = (p.orbit.frequency_hz, p.dofs[0].u_amplitude);
        peak = peak.max(a);
        // Beside a fold the amplitude moves as the square root of the frequency's distance
        // to it, so the curve's distance is read over 1e-3 of the frequency as well: the
        // nearest root within it.
        let nearest = (-100..=100)
            .flat_map(|i| harmonic_balance(f * (1.0 + 1e-5 * f64::from(i))))
            .map(|r| (r - a).abs() / r)
            .fold(f64::INFINITY, f64::min);
        assert!(nearest <= 0.01, "{f} Hz: {a}, {nearest} from the balance");
    }
    assert!(ALPHA * peak * peak / K <= 0.1, "not weak: {peak}");
    // The balance's folds: the discriminant's sign changes on a fine scan.
    let scan: Vec<f64> = (0..=8000)
        .map(|i| 28.0 + 8.0 * f64::from(i) / 8000.0)
        .collect();
    let exact: Vec<f64> = scan
        .windows(2)
        .filter(|w| discriminant(w[0]) * discriminant(w[1]) < 0.0)
        .map(|w| 0.5 * (w[0] + w[1]))
        .collect();
    let mut folds = bifurcations(&o, Bifurcation::Fold);
    folds.sort_by(f64::total_cmp);
    assert_eq!((folds.len(), exact.len()), (2, 2), "{folds:?} {exact:?}");
    for (got, want) in folds.iter().zip(&exact) {
        assert!(
            (got - want).abs() <= 0.01 * want,
            "fold {got} against {want}"
        );
    }
}

/// A linear two-inertia driveline: its orbit's Floquet multipliers are the exponentials of
/// its own eigenvalues over the period, `exp(lambda T)` (the state matrix
/// `[0 I; -M^-1 K -M^-1 C]`'s), within the trapezoidal rule's phase error: each step
/// multiplies a mode by `(1 + lambda h / 2) / (1 - lambda h / 2)`, whose phase differs from
/// `lambda h` by `|lambda h|^3 / 12`, over the period's `N` steps.
#[test]
fn a_linear_drivelines_multipliers_are_the_exponentials_of_its_eigenvalues() {
    let (j1, j2, k1, k2, c1, c2) = (0.2, 0.05, 3000.0, 800.0, 0.8, 0.3);
    let model = json!({
        "name": "driveline",
        "dofs": [{"name": "flywheel", "inertia": j1}, {"name": "hub", "inertia": j2}],
        "springs": [
            {"name": "crank", "from": "flywheel", "to": "ground", "stiffness": k1, "damping": c1},
            {"name": "shaft", "from": "flywheel", "to": "hub", "stiffness": k2, "damping": c2}
        ],
        "loads": [{"dof": "flywheel", "signal": {"kind": "harmonic", "amplitude": 5.0,
                   "omega": 100.0}}],
        "solver": {"t_end": 1.0, "dt": 1e-4, "tol": 1e-12}
    });
    let model = Valid::new(
        Model::from_json(&model.to_string(), "line").unwrap(),
        "line",
    )
    .unwrap();
    let (f, steps) = (12.0, 2000);
    let spec = orbits::Shooting {
        load: 0,
        frequency_hz: f,
        min_steps: steps,
        periods: 1,
        tol: 1e-12,
        max_iter: 10,
    };
    let orbit = orbits::shoot(&model, "line", &spec, None).unwrap();
    let a = faer::Mat::from_fn(4, 4, |r, c| match (r, c) {
        (0, 2) | (1, 3) => 1.0,
        (2, 0) => -(k1 + k2) / j1,
        (2, 1) => k2 / j1,
        (3, 0) => k2 / j2,
        (3, 1) => -k2 / j2,
        (2, 2) => -(c1 + c2) / j1,
        (2, 3) => c2 / j1,
        (3, 2) => c2 / j2,
        (3, 3) => -c2 / j2,
        _ => 0.0,
    });
    let eig = a.eigen().unwrap();
    let (t, h) = (1.0 / f, 1.0 / f / f64::from(steps));
    for k in 0..4 {
        let lambda = eig.S()[k];
        let exact = (lambda * t).exp();
        let bound = lambda.norm().powi(3) * h * h / 12.0 * t * exact.norm() * 2.0 + 1e-12;
        let nearest = orbit
            .multipliers
            .iter()
            .map(|[re, im]| (faer::c64::new(*re, *im) - exact).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest <= bound, "{lambda}: {nearest} > {bound}");
    }
    assert!(orbit.stable);
}

/// The impact pair at a lower mean torque (0.1 N m against the 0.2 N m alternating part)
/// doubles its period on the way to chaos, as gear pairs with backlash do under a light mean
/// load (Kahraman & Singh, J. Sound Vib. 142, 1990): a multiplier of the period-1 branch leaves
/// the unit circle through -1 and comes back. Where it is outside, the stepped sine settles on
/// period 2 (or does not settle); where every multiplier is inside, on period 1. The doubled
/// branch, followed with two load periods a period from a stepped-sine start, is the stepped
/// sine's period-2 response at the same frequency, within 1e-3 of the mesh's peak-to-peak.
#[test]
fn the_lightly_loaded_pair_doubles_its_period_where_the_stepped_sine_does() {
    let mut json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!(
            "{}/../../fixtures/ip_frf.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap(),
    )
    .unwrap();
    json["loads"][0]["signal"]["offset"] = json!(0.1);
    let model = Valid::new(
        Model::from_json(&json.to_string(), "light").unwrap(),
        "light",
    )
    .unwrap();
    let once = orbits::run(&model, "light", &spec((10.0, 11.5), Vec::new()), &|| {}).unwrap();
    let pd = bifurcations(&once, Bifurcation::PeriodDoubling);
    assert_eq!(pd.len(), 2, "{pd:?}");
    let (enter, leave) = (pd[0].min(pd[1]), pd[0].max(pd[1]));
    let sine = frf::Spec {
        load: 0,
        frequencies: frf::frequencies(10.5, 11.5, 11, false).unwrap(),
        directions: vec![frf::Direction::Up],
        tol: 1e-6,
        max_periods: 3000,
        min_steps: 64,
    };
    let stepped = frf::run(&model, "light", &sine, &|| {}).unwrap();
    for p in &stepped.points {
        let inside = (enter..=leave).contains(&p.frequency_hz);
        match p.period {
            Some(1) => assert!(
                !inside,
                "period 1 at {} Hz in {enter}..{leave}",
                p.frequency_hz
            ),
            _ => assert!(inside, "period {:?} at {} Hz", p.period, p.frequency_hz),
        }
    }
    let f = 10.9;
    let doubled = orbits::Spec {
        starts: vec![f],
        periods: 2,
        ..spec((10.8, 11.0), vec![f])
    };
    let twice = orbits::run(&model, "light", &doubled, &|| {}).unwrap();
    let at = points(&twice)
        .iter()
        .find(|p| p.grid && p.orbit.frequency_hz == f)
        .expect("the grid point");
    assert!(at.orbit.stable);
    let s = stepped.points.iter().find(|p| p.frequency_hz == f).unwrap();
    assert_eq!(s.period, Some(2));
    let (m, n) = (&at.meshes[0], &s.meshes[0]);
    let p2p = n.delta_max - n.delta_min;
    for (a, b) in [(m.delta_min, n.delta_min), (m.delta_max, n.delta_max)] {
        assert!((a - b).abs() <= 1e-3 * p2p, "{a} against {b}");
    }
}
