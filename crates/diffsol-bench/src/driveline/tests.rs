//! The driveline model against the engine, and the benchmarked settings at their accuracy.

use super::*;
use crate::{Stepping, assert_settings_reach, clunk_run};
use std::path::PathBuf;

fn tip_in() -> (Model, Driveline) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/driveline_tip_in.json");
    let model = Model::from_path(&path).expect("fixture");
    let line = Driveline::new(&model);
    (model, line)
}

/// The engine's fixed steps converge to diffsol's model of the same file at the order of
/// the average-acceleration rule: halving the step divides the largest mesh-deflection
/// error by 4 (within 20 %, the asymptotic ratio less the first neglected term at
/// `omega dt` = 0.12 on the stiffest mesh and the located switches' own error). Two models
/// that differed in any law would meet a floor instead.
#[test]
fn the_engine_converges_to_the_diffsol_model_at_second_order() {
    let (model, line) = tip_in();
    let dt = model.solver.dt;
    let error = |dt: f64| max_delta_error(&line, &clunk_run(&model, Stepping::Fixed(dt), true));
    let (coarse, fine) = (error(dt), error(dt / 2.0));
    let ratio = coarse / fine;
    assert!(
        (3.2..=4.8).contains(&ratio),
        "{coarse:e} m, {fine:e} m: ratio {ratio}"
    );
}

/// Each benchmarked setting reaches the accuracy, and a tenfold looser one of clunk's does
/// not.
#[test]
fn each_setting_reaches_the_accuracy() {
    let (model, line) = tip_in();
    assert_settings_reach(
        &SETTINGS,
        TARGET,
        SETTINGS[0].1 * 10.0,
        |solver, tol| match solver {
            None => clunk_run(&model, Stepping::Adaptive(tol), true),
            Some(m) => driveline_run(&line, m, tol, true),
        },
        |run| max_delta_error(&line, run),
    );
}
