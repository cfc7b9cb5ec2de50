//! The reference solver against closed forms: accurate to far below Newmark's errors.

use std::path::PathBuf;

use drivetrain::{Drivetrain, Model, Signal};
use reference::closed_form::Oscillator;
use reference::{Options, solve};

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn grid(t_end: f64, dt: f64) -> Vec<f64> {
    let n = (t_end / dt).round() as usize;
    (0..=n).map(|k| k as f64 * dt).collect()
}

#[test]
fn linear_sdof_matches_its_closed_form_to_1e_9() {
    let osc = Oscillator {
        m: 1.0,
        c: 1.0,
        k: 20.0,
    };
    for name in ["sdof_force1_lin", "sdof_force2_lin", "sdof_force3_lin"] {
        let model = fixture(name);
        let system = Drivetrain::new(&model).unwrap();
        let times = grid(40.0, 1e-2);
        let sol = solve(&system, 0.0, &[0.0], &[0.0], &times, &Options::default()).unwrap();
        let exact = |t: f64| match &model.loads[0].signal {
            Signal::Constant { value } => value * osc.unit_step(t),
            Signal::Harmonic {
                amplitude, omega, ..
            } => osc.harmonic(*amplitude, *omega, t),
            Signal::Steps { times, values } => osc.steps(times, values, t),
            _ => unreachable!("the SDOF fixtures load by constant, harmonic or steps"),
        };
        let scale = times.iter().map(|&t| exact(t).abs()).fold(0.0, f64::max);
        let worst = sol
            .history
            .t
            .iter()
            .zip(sol.history.displacement(0))
            .map(|(&t, u)| (u - exact(t)).abs())
            .fold(0.0, f64::max);
        assert!(
            worst / scale <= 1e-9,
            "{name}: max error {worst:e}, relative {:e}",
            worst / scale
        );
        assert_eq!(sol.history.len(), times.len());
    }
}

#[test]
fn impact_pair_contact_is_located_at_the_free_flight_time() {
    // Free flight: R1 T t^2 / (2 I1) = b at t = sqrt(2 I1 b / (R1 T)) = 1/3 s exactly.
    let model = fixture("ip_b1mm");
    let system = Drivetrain::new(&model).unwrap();
    let opts = Options {
        h_max: 1e-4,
        ..Options::default()
    };
    let sol = solve(
        &system,
        0.0,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &grid(0.5, 1e-3),
        &opts,
    )
    .unwrap();
    let first = sol.crossings[0];
    assert_eq!((first.event, first.rising), (0, true));
    assert!(
        (first.t - 1.0 / 3.0).abs() < 1e-12,
        "first contact at {}",
        first.t
    );
    // Contact then ends (the drive flank releases) before the end of the window.
    assert!(sol.crossings.iter().any(|c| c.event == 0 && !c.rising));
}
