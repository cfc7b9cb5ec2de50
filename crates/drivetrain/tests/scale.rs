//! Set-up is linear in the size of the model: a chain of 100,000 DOFs validates, assembles
//! and takes its first step. (Its cost per DOF is measured in `cargo bench --bench chain`,
//! group `setup`, and reported in docs/performance.md; no wall-clock bound here.)

use drivetrain::Simulation;
use drivetrain::examples::chain;

#[test]
fn a_100000_dof_chain_sets_up_and_steps() {
    let n = 100_000;
    let dt = 1e-4;
    let mut sim = Simulation::new(chain(n, dt, 10.0 * dt)).expect("a valid chain");
    assert!(sim.stepper().is_sparse());
    sim.advance_to(dt).expect("the first step");
    let state = sim.state();
    assert_eq!((state.t, state.u.len()), (dt, n));
    // The driven end has moved; every DOF is finite.
    assert!(state.u[0] > 0.0);
    assert!(
        state
            .u
            .iter()
            .chain(state.v)
            .chain(state.a)
            .all(|x| x.is_finite())
    );
    assert_eq!(sim.report().len(), (n - 1) / 10);
}
