//! The energy ledger on the canonical fixtures.

use std::path::PathBuf;

use drivetrain::{EnergyBalance, Model, Outputs, Simulation};

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn balance(name: &str, locate: bool) -> EnergyBalance {
    let mut model = fixture(name);
    model.solver.locate_events = locate;
    let mut sim = Simulation::new(model).unwrap();
    sim.run(Outputs::default(), ()).result.unwrap();
    assert!(sim.energy().runaway().is_none());
    sim.energy().balance()
}

/// Linear springs and dampers, backlash meshes between located events and load steps landed on
/// balance exactly under average acceleration: only round-off (and the Newton tolerance,
/// 1e-10 of the forces) is left.
#[test]
fn piecewise_linear_fixtures_balance_to_round_off() {
    for name in [
        "ip_b0",
        "ip_b1mm",
        "ip_tip",
        "sdof_force1_lin",
        "sdof_force2_lin",
        "sdof_force3_lin",
    ] {
        let b = balance(name, true);
        assert!(b.scale > 0.0);
        assert!(b.relative <= 1e-10, "{name}: {b:?}");
    }
}

/// Without event location the kinks of eq. 9 fall inside steps, where the trapezoidal rule is
/// not exact: the ledger shows the error location removes.
#[test]
fn unlocated_impacts_leave_a_visible_residual() {
    for name in ["ip_b1mm", "ip_tip"] {
        let (located, plain) = (balance(name, true), balance(name, false));
        // A kink crossed inside a step costs the trapezoidal rule up to `k (v dt)^2 / 2` of
        // the mesh's energy (the force jumps in slope across the flank), of order 1e-4 of the
        // impact energy at v = 0.05 m/s, dt = 1e-4 s, k = 1e8 N/m; located runs keep
        // round-off, 1e-10 or less: three orders of magnitude is the least the gap can be.
        assert!(
            plain.relative > 1e3 * located.relative.max(1e-14),
            "{name}: {plain:?}"
        );
        // Still small: the kinks are crossed within one step of 1e-4 s.
        assert!(plain.relative < 1e-3, "{name}: {plain:?}");
    }
}

/// A stiffening spring takes linear acceleration past its limit mid-run, where no check
/// before the first step can see it (omega_max is the linear stiffness's, omega dt = 0.22): the
/// tangent `20 + 3e4 u^2` N/m at the exact solution's peak u = 0.31 m gives omega dt = 2.7, the
/// discrete overshoot takes it past 2 sqrt(3), and the stored energy outgrows twice the bound
/// at the linear omega dt times what was supplied: the run stops as unstable long before
/// anything overflows (at dt = 0.03 s the same run is stable and stores at most 1.16 times
/// what it was given).
#[test]
fn a_run_that_stiffens_past_its_limit_stops_as_unstable() {
    let mut model = fixture("sdof_force1_pos");
    model.springs[0].cubic = 1e4;
    model.springs[0].damping = 0.0;
    model.solver.scheme = drivetrain::Scheme::LinearAcceleration;
    model.solver.dt = 0.05;
    let mut sim = Simulation::new(model).unwrap();
    assert_eq!(sim.instability_warning(), None);
    let out = sim.run(Outputs::default(), ());
    let Err(drivetrain::RunError::Unstable { runaway, .. }) = out.result else {
        panic!("{:?}", out.result);
    };
    let w = (20.0f64).sqrt() * 0.05;
    let bound = 1.0 / (1.0 - w * w / 12.0);
    assert!((runaway.limit - 2.0 * bound).abs() < 1e-12, "{runaway:?}");
    assert!(runaway.stored > runaway.limit * runaway.supplied);
    assert!(
        runaway.stored < 10.0 * runaway.limit * runaway.supplied,
        "{runaway:?}"
    );
}

/// Every fixture stores at most what a stable run of its scheme can store for what it was
/// given (the scheme's bound B, half the runaway limit), to within the errors a stable run
/// makes (the trapezoidal rule's on cubic springs and mesh excitations, the Newton
/// tolerance): a thousandth here. The runaway check at 2 B is never near.
#[test]
fn every_fixture_keeps_far_from_the_runaway_limit() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".json").map(str::to_owned)
        })
        .collect();
    names.sort();
    assert!(names.len() >= 15, "{names:?}");
    for name in names {
        let mut sim = Simulation::new(fixture(&name)).unwrap();
        sim.run(Outputs::default(), ()).result.unwrap();
        let b = sim.energy().balance();
        let bound = b.runaway_limit / drivetrain::RUNAWAY_MARGIN;
        assert!(b.peak_stored_ratio > 0.5, "{name}: {b:?}");
        assert!(b.peak_stored_ratio <= bound * (1.0 + 1e-3), "{name}: {b:?}");
    }
}

/// sdof_force1_neg's softening spring (20 N/m, cubic -0.1 N/m^3) peaks at 108.9 N (at
/// x = sqrt(20 / 0.3) = 8.165 m): 150 N pulls it past its peak, its tangent turns negative
/// and the state runs off (in finite time, for a cubic). Whether Newton gives up first (three
/// iterations allowed) or the energy check stops the run, the failure names the spring and its
/// negative tangent instead of advising a smaller step; under 80 N it holds.
#[test]
fn a_softening_spring_past_its_peak_is_named() {
    let mut model = fixture("sdof_force1_neg");
    model.loads[0].signal = drivetrain::Signal::Constant { value: 150.0 };
    let mut sim = Simulation::new(model.clone()).unwrap();
    let out = sim.run(Outputs::default(), ());
    let Err(drivetrain::RunError::Unstable { cause, .. }) = &out.result else {
        panic!("{:?}", out.result);
    };
    assert!(
        cause.contains("element `spring` has turned negative"),
        "{cause}"
    );
    model.solver.max_iter = 3;
    let mut sim = Simulation::new(model).unwrap();
    let out = sim.run(Outputs::default(), ());
    let Err(drivetrain::RunError::Softened {
        element,
        tangent,
        x,
        ..
    }) = &out.result
    else {
        panic!("{:?}", out.result);
    };
    assert_eq!(element, "spring");
    assert!(
        (tangent - (20.0 - 0.3 * x * x)).abs() <= 1e-9 * tangent.abs(),
        "{tangent} {x}"
    );
    assert!(*tangent < 0.0 && x.abs() > (20.0f64 / 0.3).sqrt());
    let mut held = Simulation::new(fixture("sdof_force1_neg")).unwrap();
    held.run(Outputs::default(), ()).result.unwrap();
}
