//! The reference's own equations ([`reference::Equations`]) against the drivetrain's assembly
//! ([`drivetrain::Drivetrain`]) on random states: the same mass, internal force, tangents,
//! loads (both sides of a jump), breakpoints and event functions, each written independently,
//! so that each checks the other. The two evaluate the same formulas in different orders:
//! they agree to a few ulps of the largest term.

use std::path::PathBuf;

use drivetrain::{Drivetrain, Model};
use integrator::{At, Residual, Side, classify, dense, dense_tangent};
use proptest::prelude::*;
use reference::{Equations, ReferenceError};

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Every element and signal kind in one model: shafts to and from ground, a cubic spring, a
/// mesh with a clearance and `alpha > 0`, one without a clearance, harmonic, steps and table
/// loads, and loads of the angle (orders, and a cycle short enough that the random states
/// visit several of its periods, from a first angle below 0).
fn everything() -> Model {
    let json = serde_json::json!({
        "name": "everything",
        "dofs": [
            {"name": "a", "inertia": 0.3}, {"name": "b", "inertia": 0.7},
            {"name": "c", "inertia": 1.1}, {"name": "d", "inertia": 0.05}
        ],
        "springs": [
            {"name": "s0", "from": "ground", "to": "a", "stiffness": 50.0, "damping": 0.2},
            {"name": "s1", "from": "c", "to": "ground", "stiffness": 30.0, "cubic": -4.0e3},
            {"name": "s2", "from": "b", "to": "d", "stiffness": 80.0, "damping": 0.1, "cubic": 7.0e2}
        ],
        "meshes": [
            {"name": "m0", "driver": "a", "driven": "b", "driver_radius": 0.02,
             "driven_radius": 0.05, "stiffness": 2e6, "damping": 30.0, "backlash": 2e-4,
             "alpha": 0.3},
            {"name": "m1", "driver": "c", "driven": "b", "driver_radius": 0.04,
             "driven_radius": 0.03, "stiffness": 5e6, "damping": 10.0, "backlash": 0.0}
        ],
        "loads": [
            {"dof": "a", "signal": {"kind": "harmonic", "amplitude": 2.0, "omega": 30.0,
             "phase": 0.4, "offset": 0.5}},
            {"dof": "c", "signal": {"kind": "steps", "times": [0.1, 0.3], "values": [1.0, -2.0]}},
            {"dof": "d", "signal": {"kind": "table", "times": [0.0, 0.2, 0.5],
             "values": [0.0, 1.5, -0.5]}},
            {"dof": "a", "signal": {"kind": "constant", "value": -0.25}},
            {"dof": "b", "signal": {"kind": "orders", "offset": 0.3, "harmonics": [
                {"order": 2.0, "amplitude": 1.2, "phase": 0.7}, {"order": 0.5, "amplitude": 0.4}]}},
            {"dof": "c", "signal": {"kind": "angle_table", "period": 0.03,
             "angles": [-0.011, -0.004, 0.002, 0.012], "values": [0.8, -0.6, 0.2, 1.4]}}
        ],
        "solver": {"t_end": 1.0, "dt": 1e-3}
    });
    Model::from_json(&json.to_string(), "everything").unwrap()
}

fn models() -> Vec<Model> {
    let mut all: Vec<Model> = [
        "ip_b0",
        "ip_b1mm",
        "ip_tip",
        "sdof_force1_neg",
        "sdof_force3_pos",
        "tip_out_single_mode",
    ]
    .into_iter()
    .map(fixture)
    .collect();
    all.push(everything());
    all.push(drivetrain::examples::chain(70, 1e-4, 0.01));
    all
}

/// The entries of a matrix, column by column.
fn flat(m: &faer::Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
        .collect()
}

fn scale(x: &[f64]) -> f64 {
    x.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()))
}

/// `a == b` to `tol` of the largest entry of either.
fn agree(what: &str, a: &[f64], b: &[f64], tol: f64) -> Result<(), TestCaseError> {
    agree_to(what, a, b, tol * scale(a).max(scale(b)))
}

/// `|a - b| <= bound`, entry by entry.
fn agree_to(what: &str, a: &[f64], b: &[f64], bound: f64) -> Result<(), TestCaseError> {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        prop_assert!(
            (x - y).abs() <= bound,
            "{}[{}]: {} against {}",
            what,
            i,
            x,
            y
        );
    }
    Ok(())
}

/// Eight ulps: the same terms summed in another order.
const ULPS: f64 = 8.0 * f64::EPSILON;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn the_reference_equations_agree_with_the_assembly(
        which in 0usize..8,
        seed in proptest::collection::vec(-1.0f64..1.0, 280),
        t in 0.0f64..1.0,
    ) {
        let model = &models()[which];
        let system = Drivetrain::new(model).unwrap();
        let eq = Equations::new(model).unwrap();
        let n = system.dim();
        prop_assert_eq!(eq.dim(), n);
        // States of the size of each model's clearances and deflections: a mesh's delta is
        // its radii times the angles, so angles of about 10 b / r visit every flank.
        let amp = model
            .meshes
            .iter()
            .map(|m| 5.0 * m.backlash / m.driver_radius.min(m.driven_radius))
            .fold(0.02, f64::max);
        let u: Vec<f64> = (0..n).map(|i| amp * seed[i % 140]).collect();
        let v: Vec<f64> = (0..n).map(|i| 5.0 * amp * seed[140 + i % 140]).collect();
        agree("M", &flat(&dense(n, eq.mass_entries())), &flat(&dense(n, system.mass_entries())), 0.0)?;
        // Events: the same functions in the same order.
        prop_assert_eq!(eq.event_count(), system.event_count());
        let ne = eq.event_count();
        let (mut g1, mut g2) = (vec![0.0; ne], vec![0.0; ne]);
        let (off, no_history) = (vec![false; ne], vec![0.0; system.history_len()]);
        let seen_from = At { t, regime: &off, history: &no_history };
        eq.events(&seen_from, &u, &v, &mut g1);
        system.events(&seen_from, &u, &v, &mut g2);
        agree("g", &g1, &g2, ULPS)?;
        // Their rates along a motion, which the in-step crossing check reads.
        let a: Vec<f64> = v.iter().rev().map(|x| 3.0 * x).collect();
        prop_assert!(eq.event_rates(&seen_from, &u, &v, &a, &mut g1));
        prop_assert!(system.event_rates(&seen_from, &u, &v, &a, &mut g2));
        agree("g'", &g1, &g2, ULPS)?;
        // Forces and tangents on the state's own branches.
        let mut regime = vec![false; ne];
        classify(&g1, &mut regime);
        let at = At { t, regime: &regime, history: &[] };
        let (mut p1, mut p2) = (vec![0.0; n], vec![0.0; n]);
        eq.internal_force(&at, &u, &v, &mut p1);
        system.internal_force(&at, &u, &v, &mut p2);
        // The forces sum elastic and damping terms that may nearly cancel: the rounding is a
        // few ulps of the terms, measured by the elastic and the damping parts on their own.
        let (mut elastic, mut damping) = (vec![0.0; n], vec![0.0; n]);
        let zero = vec![0.0; n];
        eq.internal_force(&at, &u, &zero, &mut elastic);
        eq.internal_force(&at, &zero, &v, &mut damping);
        let terms = scale(&elastic) + scale(&damping) + scale(&p1);
        agree_to("P", &p1, &p2, ULPS * terms)?;
        let (cu, cv) = (2.5e-7, 5e-4);
        let k1 = flat(&dense_tangent(&eq, &at, &u, &v, cu, cv));
        let k2 = flat(&dense_tangent(&system, &at, &u, &v, cu, cv));
        agree("K", &k1, &k2, ULPS)?;
        // Loads on both sides of any time, and at each breakpoint.
        prop_assert_eq!(eq.next_breakpoint(t), system.next_breakpoint(t));
        let mut times = vec![t];
        times.extend(eq.next_breakpoint(t));
        for &s in &times {
            for side in [Side::Before, Side::After] {
                let (mut f1, mut f2) = (vec![0.0; n], vec![0.0; n]);
                eq.external_force(s, side, &mut f1);
                system.external_force(s, side, &mut f2);
                agree("F", &f1, &f2, ULPS)?;
            }
        }
    }
}

#[test]
fn the_initial_state_and_event_owners_are_read_alike() {
    for model in models() {
        let system = Drivetrain::new(&model).unwrap();
        let eq = Equations::new(&model).unwrap();
        let (u0, v0) = model.initial_state(&model.dof_map());
        assert_eq!(eq.initial(), (&u0[..], &v0[..]), "{}", model.name);
        for e in 0..eq.event_count() {
            let (m, drive) = eq.event_owner(e).unwrap();
            let (mm, flank) = system.event_owner(e).unwrap();
            assert_eq!((m, drive), (mm, flank == nonlin::Contact::Positive));
        }
    }
}

/// The reference refuses the laws it has no equations for by what the elements declare of
/// themselves (memory, a derived damping), naming each.
#[test]
fn laws_with_memory_and_the_restitution_law_are_refused_by_name() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/driveline_tip_in.json");
    let model = drivetrain::Model::read(&path).unwrap();
    let Err(e @ ReferenceError::Unsupported { .. }) = Equations::new(&model) else {
        panic!("the driveline is refused")
    };
    let ReferenceError::Unsupported { refused, .. } = &e else {
        unreachable!()
    };
    assert!(
        refused.contains(&("clutch_damper".into(), "a law with memory")),
        "{e}"
    );
    assert!(
        refused.contains(&("rolling_resistance".into(), "a law with memory")),
        "{e}"
    );
    let e = e.to_string();
    assert!(e.contains("clutch_damper (a law with memory)"), "{e}");
    let mut memoryless = model.clone();
    memoryless.frictions.clear();
    let clutch = &mut memoryless.clutches[0];
    clutch.hysteresis = 0.0;
    for s in clutch.stages.iter_mut() {
        s.hysteresis = None;
    }
    for s in clutch.coast_stages.iter_mut().flatten() {
        s.hysteresis = None;
    }
    Equations::new(&memoryless).expect("memoryless: written out");
    let mut bouncing = memoryless.clone();
    bouncing.meshes[0].contact_law = drivetrain::ContactLaw::Restitution;
    bouncing.meshes[0].restitution = Some(0.6);
    bouncing.meshes[0].damping = 0.0;
    let Err(e) = Equations::new(&bouncing) else {
        panic!("the restitution law is refused")
    };
    let e = e.to_string();
    assert!(e.contains("gear2 (the restitution law)"), "{e}");
}
