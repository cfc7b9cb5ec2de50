//! A simulation driven piece by piece ([`Simulation::advance_to`], [`Simulation::set_input`]),
//! as a co-simulation or a controller drives it, against the same model run whole.

use std::path::PathBuf;

use drivetrain::{Model, Outputs, Simulation};

fn fixture(name: &str) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(format!("{name}.json"));
    Model::from_path(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn whole(model: &Model) -> Simulation {
    let mut sim = Simulation::new(model.clone()).unwrap();
    sim.run(Outputs::default(), ()).result.unwrap();
    sim
}

/// Communication points on the grid (every tenth step) take exactly the steps of the whole
/// run: the same state, to the bit, and the same impact report.
#[test]
fn advancing_in_pieces_on_the_grid_reproduces_the_whole_run() {
    let model = fixture("ip_tip");
    let reference = whole(&model);
    let mut sim = Simulation::new(model.clone()).unwrap();
    let (dt, t_end) = (model.solver.dt, model.solver.t_end);
    let pieces = (t_end / (10.0 * dt)).round() as u64;
    for k in 1..=pieces {
        sim.advance_to(t_end * k as f64 / pieces as f64).unwrap();
    }
    let (a, b) = (sim.state(), reference.state());
    assert_eq!((a.t, a.u, a.v, a.a), (b.t, b.u, b.v, b.a));
    assert_eq!(sim.report(), reference.report());
    assert_eq!(sim.stats().steps, reference.stats().steps);
    // Done: no step past the end, and no whole run after a piece-by-piece one.
    assert!(sim.advance_to(t_end + dt).is_err());
}

/// Points between grid points are reached by a shorter step and the grid resumes: the
/// contact history is the same (the same impacts), and the energy still balances.
#[test]
fn advancing_off_the_grid_keeps_the_grid_and_the_balance() {
    let model = fixture("ip_b1mm");
    let reference = whole(&model);
    let mut sim = Simulation::new(model.clone()).unwrap();
    let step = 3.7 * model.solver.dt;
    let mut t = 0.0;
    while t < model.solver.t_end {
        t = (t + step).min(model.solver.t_end);
        sim.advance_to(t).unwrap();
    }
    assert_eq!(sim.state().t, model.solver.t_end);
    assert_eq!(sim.report()[0].impacts, reference.report()[0].impacts);
    // Located events and the linear regimes balance to round-off, extra landings included.
    assert!(
        sim.energy().balance().relative <= 1e-10,
        "{:?}",
        sim.energy().balance()
    );
}

/// A load set from outside equals the same load in the file, to the bit; changed half-way,
/// it is accounted for in the energy balance from that point on.
#[test]
fn an_input_equals_the_same_load_in_the_file() {
    let with_load = fixture("ip_b1mm");
    let mut without = with_load.clone();
    let drivetrain::Signal::Constant { value } = without.loads[0].signal else {
        panic!("ip_b1mm's load is a constant torque");
    };
    without.loads.clear();
    let reference = whole(&with_load);
    let mut sim = Simulation::new(without.clone()).unwrap();
    let dof = sim.system().dof_index(&with_load.loads[0].dof).unwrap();
    sim.set_input(dof, value).unwrap();
    sim.advance_to(with_load.solver.t_end).unwrap();
    let (a, b) = (sim.state(), reference.state());
    assert_eq!((a.u, a.v, a.a), (b.u, b.v, b.a));
    assert_eq!(sim.report(), reference.report());

    // A tip-out through the input: the work of the loads follows the jump.
    let mut sim = Simulation::new(without).unwrap();
    sim.set_input(dof, value).unwrap();
    sim.advance_to(0.5 * with_load.solver.t_end).unwrap();
    sim.set_input(dof, -0.5 * value).unwrap();
    sim.advance_to(with_load.solver.t_end).unwrap();
    let balance = sim.energy().balance();
    assert!(balance.relative <= 1e-10, "{balance:?}");
    assert!(
        sim.report()[0]
            .episodes
            .iter()
            .any(|e| e.flank == nonlin::Contact::Negative),
        "the reversed torque lands the gears on the back flank"
    );
}
