//! The study on reduced cases: orders, located events, mesh events.

use super::*;

fn reduced(root: &Path, name: &str, t_end: f64, dts: &[f64]) -> CasePlan {
    let mut model = Model::from_path(&root.join("fixtures").join(format!("{name}.json"))).unwrap();
    model.solver.t_end = t_end;
    CasePlan {
        name: name.into(),
        model,
        dts: dts.to_vec(),
    }
}

#[test]
fn the_smooth_cases_converge_at_second_order_through_the_study() {
    // Newmark with gamma = 1/2 is second order (Geradin & Rixen sec. 7.3.3): halving dt
    // divides the error by 4 once omega dt << 1 (here omega dt <= 0.09 for the SDOF,
    // <= 0.2 for the impact pair's mesh mode), up to the O(dt) change of the leading term.
    let root = crate::root();
    let plans = [
        reduced(&root, "sdof_force1_pos", 10.0, &[0.02, 0.01, 0.005]),
        reduced(&root, "sdof_force2_neg", 10.0, &[0.02, 0.01, 0.005]),
        reduced(&root, "sdof_force1_lin", 10.0, &[0.02, 0.01, 0.005]),
        reduced(&root, "ip_b0", 0.5, &[1e-3, 5e-4, 2.5e-4]),
    ];
    for plan in &plans {
        let result = run_case(plan, || {}).unwrap();
        assert_eq!(
            result.runs.len(),
            variants(&plan.model).len() * plan.dts.len()
        );
        assert!(result.runs.iter().all(|r| r.failure.is_none()));
        for o in &result.orders {
            let p =
                o.u.unwrap_or_else(|| panic!("{}: no order measured", plan.name));
            assert!(
                (p - 2.0).abs() <= 0.2,
                "{} {}: order {p} between {} and {}",
                plan.name,
                o.scheme,
                o.dt_coarse,
                o.dt_fine
            );
        }
        // Errors fall monotonically with dt.
        for scheme in SCHEMES {
            let e: Vec<f64> = result
                .runs
                .iter()
                .filter(|r| r.scheme == scheme.name())
                .map(|r| r.u_error().unwrap().0)
                .collect();
            assert!(e.windows(2).all(|w| w[1] < w[0]), "{}: {e:?}", plan.name);
        }
    }
    // The linear case checks the reference against its closed form.
    let lin = run_case(&plans[2], || {}).unwrap();
    let check = lin
        .reference_checks
        .iter()
        .find(|c| c.what.contains("u_exact"))
        .unwrap();
    assert!(check.difference <= 1e-9, "{check:?}");
}

#[test]
fn located_events_keep_second_order_through_impacts() {
    // ip_b1mm to 1 s (two impacts): with events located every step integrates one smooth
    // regime, so the error falls as dt^2 (within 0.3, the margin of the first pair of steps
    // below 1e-3 s in the full study); switched at step ends it does not.
    let root = crate::root();
    let plan = reduced(&root, "ip_b1mm", 1.0, &[1e-3, 5e-4, 2.5e-4]);
    let result = run_case(&plan, || {}).unwrap();
    let located: Vec<f64> = result
        .orders
        .iter()
        .filter(|o| o.located && o.scheme == Scheme::AverageAcceleration.name())
        .map(|o| o.u.unwrap())
        .collect();
    assert_eq!(located.len(), 2);
    assert!(
        located.iter().all(|p| (p - 2.0).abs() <= 0.3),
        "located orders {located:?}"
    );
}

#[test]
fn mesh_events_are_compared_with_the_located_crossings() {
    // ip_b1mm to 0.5 s: one contact episode. Plain runs see it at the first grid point in
    // contact, less than a step after the exact crossing at 1/3 s; located runs at the
    // crossing itself. All see one impact.
    let root = crate::root();
    let plan = reduced(&root, "ip_b1mm", 0.5, &[1e-3]);
    let result = run_case(&plan, || {}).unwrap();
    for run in &result.runs {
        let ev = &run.events[0];
        let reference = ev.first_contact_reference.unwrap();
        assert!((reference - 1.0 / 3.0).abs() < 1e-12);
        let err = ev.first_contact_error.unwrap();
        if run.located {
            assert!(err.abs() <= 1e-9, "located first contact error {err}");
        } else {
            assert!((0.0..=run.dt).contains(&err), "first contact error {err}");
        }
        assert_eq!((ev.impacts, ev.impacts_reference), (1, 1));
    }
}

#[test]
fn runs_past_the_stability_limit_are_let_go_ahead_and_marked() {
    // omega = sqrt(20) = 4.47 rad/s: linear acceleration is unstable at dt = 1 s (omega dt =
    // 4.47 > 2 sqrt(3)) and stable at 0.5 s; average acceleration is stable at both.
    let root = crate::root();
    let plan = reduced(&root, "sdof_force1_lin", 10.0, &[1.0, 0.5]);
    let result = run_case(&plan, || {}).unwrap();
    let marked: Vec<(&str, f64)> = result
        .runs
        .iter()
        .filter(|r| r.unstable)
        .map(|r| (r.scheme, r.dt))
        .collect();
    assert_eq!(marked, [("linear_acceleration", 1.0)]);
    for r in result.runs.iter().filter(|r| !r.unstable) {
        assert!(r.failure.is_none(), "{:?}", r.failure);
        assert!(
            r.runaway_share > 0.0 && r.runaway_share < 1.0,
            "{}",
            r.runaway_share
        );
    }
}
