//! Modes and frequency responses against closed forms, the linear receptance, the static
//! estimate of the impact boundary, and the independent reference on both branches of a
//! softening response.

use std::f64::consts::TAU;
use std::path::PathBuf;

use analysis::frf::{self, Direction, Regime, Spec};
use analysis::modes;
use drivetrain::{Initial, Model, Signal};

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap()
}

/// Complex numbers as pairs, for the characteristic polynomial.
#[derive(Clone, Copy, Debug)]
struct C(f64, f64);

impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
}

/// A root of the polynomial `coef[0] + coef[1] x + ...` by Newton's method from `x`.
fn polish(coef: &[f64], mut x: C) -> C {
    for _ in 0..100 {
        let (mut p, mut dp) = (C(0.0, 0.0), C(0.0, 0.0));
        for &a in coef.iter().rev() {
            dp = dp.mul(x).add(p);
            p = p.mul(x).add(C(a, 0.0));
        }
        let step = p.div(dp);
        x = C(x.0 - step.0, x.1 - step.1);
        if step.abs() <= 1e-15 * x.abs() {
            break;
        }
    }
    x
}

#[test]
fn modes_of_the_impact_pair_are_the_closed_form_ones_in_contact_and_in_free_flight() {
    let model = fixture("ip_b1mm");
    let report = modes::analyse(&valid(model.clone()), "ip_b1mm", &[]).unwrap();
    // J = 0.5 each, r = 0.01 m, mesh k = 1e8 N/m and c = 5e4 N s/m (a = k r^2, cm = c r^2 on
    // the angles), output shaft s = 10 N m/rad to ground. In contact,
    // det(lambda^2 M + lambda C + K) = 0 reduces (with p = J lambda^2 + cm lambda + a) to
    // (p - cm lambda - a)(p + cm lambda + a) + s p = 0:
    // J^2 l^4 + 2 cm J l^3 + (2 a + s) J l^2 + s cm l + s a = 0.
    let (j, a, cm, s) = (0.5, 1e8 * 1e-4, 5e4 * 1e-4, 10.0);
    let coef = [s * a, s * cm, (2.0 * a + s) * j, 2.0 * cm * j, j * j];
    // Start Newton near the in-phase mode (both gears on the shaft, J = 1) and the mesh mode
    // (relative motion, effective inertia J / 2).
    let roots = [
        polish(&coef, C(0.0, (s / (2.0 * j)).sqrt())),
        polish(&coef, C(-cm / j, (2.0 * a / j).sqrt())),
    ];
    let engaged = report.regimes.iter().find(|r| r.kind == "engaged").unwrap();
    assert_eq!(engaged.contacts.0, vec![("mesh".to_owned(), 1)]);
    assert_eq!(engaged.modes.len(), 2);
    for (mode, root) in engaged.modes.iter().zip(roots) {
        let f = root.abs() / TAU;
        let zeta = -root.0 / root.abs();
        assert!(
            (mode.frequency_hz - f).abs() <= 1e-9 * f,
            "{} against {f}",
            mode.frequency_hz
        );
        assert!(
            (mode.damping_ratio - zeta).abs() <= 1e-9,
            "{} against {zeta}",
            mode.damping_ratio
        );
        assert!((mode.damped_frequency_hz - root.1 / TAU).abs() <= 1e-9 * f);
    }
    // In the clearance (alpha = 0) the input gear is free (0 Hz) and the output gear rings on
    // its shaft alone: omega = sqrt(s / J), undamped.
    let free = report.regimes.iter().find(|r| r.kind == "free").unwrap();
    assert_eq!(free.contacts.0, vec![("mesh".to_owned(), 0)]);
    assert_eq!(free.modes[0].frequency_hz, 0.0);
    assert_eq!(free.modes[0].shape.0[0], ("gear_in".to_owned(), 1.0));
    assert!(free.modes[0].shape.0[1].1.abs() < 1e-12);
    let f = (s / j).sqrt() / TAU;
    assert!((free.modes[1].frequency_hz - f).abs() <= 1e-9 * f);
    assert_eq!(free.modes[1].damping_ratio, 0.0);
    assert!(free.modes[1].shape.0[0].1.abs() < 1e-12);
    // The constant input torque holds the drive flank: the static point is in contact, at the
    // deflection T / (r k) past the half-clearance.
    let stat = &report.regimes[0];
    assert_eq!(stat.kind, "static");
    assert_eq!(stat.contacts.0, vec![("mesh".to_owned(), 1)]);
    let delta = 0.01 * (stat.at.0[0].1 - stat.at.0[1].1);
    let expected = 0.5e-3 + 0.45 / 0.01 / 1e8;
    assert!((delta - expected).abs() <= 1e-12 * expected, "{delta}");
}

#[test]
fn a_regime_can_be_asked_for_by_name_and_a_bad_one_is_refused() {
    let meshes = vec!["mesh".to_owned()];
    let given = modes::parse_regime("mesh=0", &meshes).unwrap();
    let report = modes::analyse(&valid(fixture("ip_b1mm")), "ip_b1mm", &[given]).unwrap();
    assert_eq!(report.regimes.len(), 1);
    assert_eq!(report.regimes[0].kind, "given");
    assert_eq!(report.regimes[0].modes[0].frequency_hz, 0.0);
    for bad in ["gear=1", "mesh=2", "mesh"] {
        let e = modes::parse_regime(bad, &meshes).unwrap_err();
        assert!(e.to_string().contains("--regime"), "{e}");
    }
}

fn spec(frequencies: Vec<f64>, directions: Vec<Direction>, tol: f64) -> Spec {
    Spec {
        load: 0,
        frequencies,
        directions,
        tol,
        max_periods: 3000,
        min_steps: 64,
    }
}

/// The frequency-response model with its harmonic load's amplitude set (N m).
fn with_amplitude(mut model: Model, a: f64) -> Model {
    if let Signal::Harmonic { amplitude, .. } = &mut model.loads[0].signal {
        *amplitude = a;
    }
    model
}

#[test]
fn the_frf_of_a_linear_pair_is_its_receptance_in_both_directions() {
    // ip_frf with the backlash closed and a well-damped output shaft (5 N m s/rad): linear,
    // with modes at 0.5 and 31.8 Hz.
    let mut model = with_amplitude(fixture("ip_frf"), 0.2);
    model.meshes[0].backlash = 0.0;
    model.springs[0].damping = 5.0;
    model.solver.dt = 2e-5;
    let freqs = frf::frequencies(2.0, 60.0, 12, true).unwrap();
    let result = frf::run(
        &valid(model.clone()),
        "linear",
        &spec(freqs.clone(), vec![Direction::Up, Direction::Down], 1e-8),
        &|| {},
    )
    .unwrap();
    assert_eq!(result.failure, None);
    assert_eq!(result.points.len(), 2 * freqs.len());
    // Error budget, relative: average acceleration lengthens the mesh mode's period by
    // (omega dt)^2 / 12 = 1.3e-6 (omega = 200 rad/s, dt = 2e-5 s), which moves the response on
    // the resonance's flank by at most that over 2 zeta = 0.1: 1.3e-5; the peak of a sampled
    // sinusoid is missed by (pi / N)^2 / 2 <= 7e-6 (N >= 833 steps per period); the transient
    // left at tol = 1e-8 is below 1e-5. Together well inside 1e-4.
    let (j, r, k, c, s, cs) = (0.5, 0.01, 1e8, 5e4, 10.0, 5.0);
    for p in &result.points {
        assert_eq!(p.period, Some(1), "{} Hz", p.frequency_hz);
        assert_eq!(p.regime, Regime::NoImpact);
        let w = TAU * p.frequency_hz;
        // H = (K - w^2 M + i w C)^-1 with the load on gear_in: by Cramer's rule on
        // [[a + i w cm - w^2 J, -(a + i w cm)], [-(a + i w cm), a + i w cm + s + i w cs - w^2 J]].
        let mesh = C(k * r * r, w * c * r * r);
        let d11 = mesh.add(C(-w * w * j, 0.0));
        let d22 = mesh.add(C(s - w * w * j, w * cs));
        let det = d11.mul(d22).add(C(-1.0, 0.0).mul(mesh.mul(mesh)));
        let h_in = d22.div(det);
        let h_out = mesh.div(det);
        let f = 0.2;
        let expect = [h_in.abs() * f, h_out.abs() * f];
        for (d, e) in p.dofs.iter().zip(expect) {
            assert!(
                (d.u_amplitude - e).abs() <= 1e-4 * e,
                "{} Hz {}: {} against {e}",
                p.frequency_hz,
                d.name,
                d.u_amplitude
            );
        }
        let delta = C(r * (h_in.0 - h_out.0), r * (h_in.1 - h_out.1));
        let m = &p.meshes[0];
        assert!((m.delta_h1_amplitude - delta.abs() * f).abs() <= 1e-4 * delta.abs() * f);
        let phase = delta.1.atan2(delta.0);
        let dphase = (m.delta_h1_phase - phase + TAU / 2.0).rem_euclid(TAU) - TAU / 2.0;
        assert!(dphase.abs() <= 1e-4, "{} against {phase}", m.delta_h1_phase);
    }
    for f in &freqs {
        let at = |d| {
            result
                .points
                .iter()
                .find(|p| p.direction == d && p.frequency_hz == *f)
                .unwrap()
        };
        let (up, down) = (at(Direction::Up), at(Direction::Down));
        for (a, b) in up.dofs.iter().zip(&down.dofs) {
            assert!((a.u_amplitude - b.u_amplitude).abs() <= 1e-6 * a.u_amplitude);
        }
    }
    assert!(result.hysteresis.is_empty(), "{:?}", result.hysteresis);
}

/// The rattle regime of the backlash pair under `T_m + T_a sin(w t)` at 0.05 Hz, a tenth of
/// its lowest mode: quasi-static.
fn quasi_static_regime(t_a: f64) -> Regime {
    let mut model = with_amplitude(fixture("ip_frf"), t_a);
    model.solver.dt = 1e-3;
    let result = frf::run(
        &valid(model.clone()),
        "quasi-static",
        &spec(vec![0.05], vec![Direction::Up], 1e-6),
        &|| {},
    )
    .unwrap();
    assert_eq!(result.failure, None);
    assert_eq!(result.points[0].period, Some(1));
    result.points[0].regime
}

#[test]
fn quasi_static_excitation_impacts_only_once_the_alternating_torque_exceeds_the_mean() {
    // Statically the mesh force (T_m + T_a sin) / r changes sign, and the gears part, exactly
    // when T_a > T_m.
    let t_m = 0.45;
    assert_eq!(quasi_static_regime(0.9 * t_m), Regime::NoImpact);
    assert_ne!(quasi_static_regime(1.1 * t_m), Regime::NoImpact);
    assert_eq!(quasi_static_regime(3.0 * t_m), Regime::DoubleSided);
    // The boundary by bisection: the quasi-static response is the static one amplified by
    // 1 / (1 - (f / f_1)^2) = 1.01 at f / f_1 = 0.1, so the boundary lies within 2 % of T_m.
    let (mut lo, mut hi) = (0.9 * t_m, 1.1 * t_m);
    for _ in 0..6 {
        let mid = 0.5 * (lo + hi);
        if quasi_static_regime(mid) == Regime::NoImpact {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(
        (0.5 * (lo + hi) - t_m).abs() <= 0.02 * t_m,
        "boundary in [{lo}, {hi}] N m"
    );
}

#[test]
fn a_softening_pair_has_two_steady_branches_over_a_band() {
    // ip_frf: mean mesh force 45 N, alternating 20 N at the input gear, clearance 1 mm,
    // zeta = 0.05 in the mesh mode (31.8 Hz); the gears part near resonance and the free
    // flight softens the mesh (the Kahraman & Singh 1990 jump of a spur pair with backlash).
    let model = fixture("ip_frf");
    let freqs = frf::frequencies(20.0, 40.0, 21, false).unwrap();
    let result = frf::run(
        &valid(model.clone()),
        "ip_frf",
        &spec(freqs, vec![Direction::Up, Direction::Down], 1e-4),
        &|| {},
    )
    .unwrap();
    assert_eq!(result.failure, None);
    let band = result
        .hysteresis
        .iter()
        .max_by(|a, b| (a.to_hz - a.from_hz).total_cmp(&(b.to_hz - b.from_hz)))
        .expect("a hysteresis band");
    assert!(band.to_hz - band.from_hz >= 4.0, "{band:?}");
    // Inside the band the up sweep is still in contact, the down sweep impacting.
    for f in [band.from_hz + 1.0, band.to_hz - 1.0] {
        let at = |d| {
            result
                .points
                .iter()
                .find(|p| p.direction == d && p.frequency_hz == f)
                .unwrap()
        };
        let (up, down) = (at(Direction::Up), at(Direction::Down));
        assert_eq!(up.regime, Regime::NoImpact, "{f} Hz");
        assert_eq!(down.regime, Regime::SingleSided, "{f} Hz");
        assert_eq!((up.period, down.period), (Some(1), Some(1)));
        let (a_up, a_down) = (
            up.meshes[0].delta_h1_amplitude,
            down.meshes[0].delta_h1_amplitude,
        );
        assert!(a_down > 1.5 * a_up, "{f} Hz: {a_down} against {a_up}");
        for branch in [up, down] {
            reference_stays_on(&model, branch);
        }
    }
}

/// The independent reference (its own equations, DOP853), started from the branch's Poincaré
/// state and run for 40 periods, stays on the branch: the same regime, and the same
/// peak-to-peak of delta over its last period within 1 % (the Newmark orbit's error is about
/// (omega dt)^2 / 12 / (2 zeta) = 3e-4 of the response).
fn reference_stays_on(model: &Model, branch: &frf::Point) {
    let mut m = model.clone();
    let w = TAU * branch.frequency_hz;
    if let Signal::Harmonic { omega, .. } = &mut m.loads[0].signal {
        *omega = w;
    }
    let start = &branch.poincare[0];
    m.initial = m
        .dofs
        .iter()
        .enumerate()
        .map(|(i, d)| Initial {
            dof: d.name.clone(),
            u: start.u[i],
            v: start.v[i],
        })
        .collect();
    let period = 1.0 / branch.frequency_hz;
    let per = 400;
    let times: Vec<f64> = (1..=40 * per)
        .map(|k| k as f64 * period / f64::from(per))
        .collect();
    let eq = reference::Equations::new(&m).unwrap();
    let opts = reference::Options {
        rtol: 1e-10,
        atol: 1e-14,
        h_max: period / 200.0,
        ..reference::Options::default()
    };
    let sol = reference::solve(&eq, 0.0, &start.u, &start.v, &times, &opts).unwrap();
    let last = (39 * per) as usize..(40 * per) as usize;
    let deltas: Vec<f64> = last
        .clone()
        .map(|k| eq.delta(0, sol.history.state(k).u))
        .collect();
    let ptp = deltas.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - deltas.iter().copied().fold(f64::INFINITY, f64::min);
    let mesh = &branch.meshes[0];
    let expected = mesh.delta_max - mesh.delta_min;
    assert!(
        (ptp - expected).abs() <= 0.01 * expected,
        "{} Hz: reference peak-to-peak {ptp} against the branch's {expected}",
        branch.frequency_hz
    );
    let t_last = times[last.start];
    let impacts = sol
        .crossings
        .iter()
        .filter(|c| c.rising && c.t >= t_last)
        .count();
    assert_eq!(
        impacts > 0,
        branch.regime != Regime::NoImpact,
        "{} Hz: {impacts} impacts in the reference's last period",
        branch.frequency_hz
    );
}

#[test]
fn the_free_ringing_of_a_linear_pair_peaks_at_its_natural_frequencies() {
    // ip_b1mm with the backlash closed and no damping, released with the input gear spinning:
    // both modes ring for ever. delta carries only the mesh mode (the in-phase mode does not
    // deflect the mesh), gear_out.u mostly the in-phase one.
    let mut model = fixture("ip_b1mm");
    model.meshes[0].backlash = 0.0;
    model.meshes[0].damping = 0.0;
    model.loads.clear();
    model.initial = vec![Initial {
        dof: "gear_in".into(),
        u: 0.0,
        v: 1.0,
    }];
    model.solver.t_end = 20.0;
    let report = modes::analyse(&valid(model.clone()), "ringing", &[]).unwrap();
    let f: Vec<f64> = report.regimes[0]
        .modes
        .iter()
        .map(|m| m.frequency_hz)
        .collect();
    let mut sim = drivetrain::Simulation::new(model).unwrap();
    let mut history = integrator::History::new();
    sim.integrate(&mut history).unwrap();
    let n = history.t.len();
    let delta: Vec<f64> = (0..n)
        .map(|k| sim.system().delta(0, history.state(k).u))
        .collect();
    let out: Vec<f64> = (0..n).map(|k| history.state(k).u[1]).collect();
    for (series, mode) in [(&delta, f[1]), (&out, f[0])] {
        let s = metrics::amplitude_spectrum(&history.t, series).unwrap();
        let peak = (1..s.amplitude.len())
            .max_by(|&a, &b| s.amplitude[a].total_cmp(&s.amplitude[b]))
            .unwrap();
        // Newmark's period error, (omega dt)^2 / 12 <= 3.3e-5 of the frequency, is far inside
        // the resolution 1 / 20 s.
        assert!(
            (s.frequency[peak] - mode).abs() <= s.resolution,
            "peak at {} Hz, mode at {mode} Hz (resolution {} Hz)",
            s.frequency[peak],
            s.resolution
        );
    }
}

fn clunk(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap()
}

#[test]
fn the_commands_write_their_tables_and_figures() {
    let dir = std::env::temp_dir().join(format!("clunk-frequency-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = |name: &str| dir.join(name).display().to_string();
    let json = clunk(&["modes", "fixtures/ip_b1mm.json", "--json"]);
    assert!(json.status.success());
    std::fs::write(path("modes.json"), &json.stdout).unwrap();
    let parsed: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(parsed["regimes"][0]["kind"], "static");
    assert_eq!(parsed["regimes"][0]["contacts"]["mesh"], 1);
    let table = clunk(&["modes", "fixtures/ip_b1mm.json"]);
    assert!(String::from_utf8_lossy(&table.stdout).contains("31.83"));
    let frf = clunk(&[
        "frf",
        "fixtures/ip_frf.json",
        "--load",
        "0",
        "--freq",
        "25:35:3",
        "--out",
        &path("frf.csv"),
        "--json",
        &path("frf.json"),
    ]);
    assert!(
        frf.status.success(),
        "{}",
        String::from_utf8_lossy(&frf.stderr)
    );
    let csv = std::fs::read_to_string(path("frf.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "direction,frequency_hz,regime,period,periods_to_settle,steps_per_period,\
         gear_in.u_amplitude,gear_out.u_amplitude,mesh.regime,mesh.delta_min"
    ));
    assert_eq!(csv.lines().count(), 1 + 6);
    for kind in ["frf", "bifurcation"] {
        let out = path(&format!("{kind}.svg"));
        let plot = clunk(&["plot", &path("frf.csv"), "--kind", kind, "--out", &out]);
        assert!(
            plot.status.success(),
            "{}",
            String::from_utf8_lossy(&plot.stderr)
        );
        assert!(std::fs::read_to_string(&out).unwrap().contains("<svg"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn spectra_mark_each_regime_and_draw_in_db_on_log_axes_over_a_window() {
    let dir = std::env::temp_dir().join(format!("clunk-spectrum-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = |name: &str| dir.join(name).display().to_string();
    let json = clunk(&["modes", "fixtures/ip_b1mm.json", "--json"]);
    assert!(json.status.success());
    std::fs::write(path("modes.json"), &json.stdout).unwrap();
    let sim = clunk(&[
        "simulate",
        "fixtures/ip_tip.json",
        "--out",
        &path("tip.csv"),
        "--t-end",
        "1",
    ]);
    assert!(sim.status.success());
    let spectrum = clunk(&[
        "plot",
        &path("tip.csv"),
        "--kind",
        "spectrum",
        "--modes",
        &path("modes.json"),
        "--out",
        &path("spectrum.svg"),
    ]);
    assert!(
        spectrum.status.success(),
        "{}",
        String::from_utf8_lossy(&spectrum.stderr)
    );
    let svg = std::fs::read_to_string(path("spectrum.svg")).unwrap();
    // Each regime's mesh mode, numbered as clunk modes numbers it (the shaft's 0.5 Hz mode 1).
    for label in ["static 2: 31.8350 Hz", "engaged 2: 31.8350 Hz"] {
        assert!(svg.contains(label), "{label} is marked");
    }
    // In dB re 1 N on logarithmic axes, over a window of the rows.
    let db = clunk(&[
        "plot",
        &path("tip.csv"),
        "--kind",
        "spectrum",
        "--db",
        "--log-x",
        "--window",
        "0.5:1",
        "--out",
        &path("db.svg"),
    ]);
    assert!(
        db.status.success(),
        "{}",
        String::from_utf8_lossy(&db.stderr)
    );
    let svg = std::fs::read_to_string(path("db.svg")).unwrap();
    assert!(
        svg.contains("mesh.force (dB re 1 N)"),
        "the axis says dB re 1 N"
    );
    // 0.5 s of rows at dt = 1e-4 s, both ends in: 5001 grid rows, a resolution of
    // 1 / (5001 dt) = 1.9996 Hz.
    assert!(
        svg.contains("resolution 1.9996 Hz, 5001 grid rows"),
        "the window's rows"
    );
    for (args, flag) in [
        (&["--window", "3:4"][..], "--window 3:4"),
        (&["--window", "1:0.5"][..], "--window 1:0.5"),
        (&["--kind", "contact", "--db"][..], "--db"),
    ] {
        let refused = clunk(
            &[
                &["plot", &path("tip.csv"), "--out", &path("x.svg")][..],
                args,
            ]
            .concat(),
        );
        assert_eq!(refused.status.code(), Some(2));
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(err.contains(&format!("error: {flag}")), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn frf_and_modes_refuse_bad_input_naming_the_flag_or_field() {
    // Exit 2 with the flag or field named.
    for (args, expected) in [
        (
            vec![
                "frf",
                "fixtures/ip_b1mm.json",
                "--load",
                "0",
                "--freq",
                "1:2:3",
            ],
            "loads[0].signal: expected a harmonic signal",
        ),
        (
            vec![
                "frf",
                "fixtures/ip_frf.json",
                "--load",
                "3",
                "--freq",
                "1:2:3",
            ],
            "--load 3",
        ),
        (
            vec![
                "frf",
                "fixtures/ip_frf.json",
                "--load",
                "0",
                "--freq",
                "2:1:3",
            ],
            "--freq",
        ),
        (
            vec!["modes", "fixtures/ip_b1mm.json", "--regime", "wheel=1"],
            "--regime wheel=1",
        ),
    ] {
        let out = clunk(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

/// A model validated, as the analyses take it.
fn valid(model: drivetrain::Model) -> drivetrain::Valid {
    drivetrain::Valid::new(model, "test").unwrap_or_else(|e| panic!("{e}"))
}
