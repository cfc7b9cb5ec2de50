//! Models built in code, for benchmarks and scaling studies.

use crate::{
    ContactLaw, Dof, GROUND, Initial, Load, Mesh, Model, Motion, Output, Signal, Solver, Spring,
};

/// A chain of `n` inertias (0.01 kg m^2 each) joined end to end by shafts (1e3 N m/rad,
/// 0.05 N m s/rad), every tenth link a gear mesh instead (0.02 m base radii, 1e7 N/m,
/// 10 N s/m, 0.1 mm of backlash), the last inertia held to ground by a shaft, driven at the
/// first by a harmonic torque of 1 N m at 200 rad/s, from rest; steps of `dt` to `t_end` (s),
/// no time history. Its highest natural frequency is about 1.3e3 rad/s.
///
/// # Panics
/// If `n < 2`.
#[must_use]
pub fn chain(n: usize, dt: f64, t_end: f64) -> Model {
    assert!(n >= 2, "a chain needs two inertias");
    let name = |i: usize| format!("d{i}");
    let mut springs = Vec::new();
    let mut meshes = Vec::new();
    for i in 1..n {
        if i % 10 == 0 {
            meshes.push(Mesh {
                name: format!("m{i}"),
                driver: name(i - 1),
                driven: name(i),
                driver_radius: 0.02,
                driven_radius: 0.02,
                stiffness: 1e7,
                damping: 10.0,
                backlash: 1e-4,
                alpha: 0.0,
                contact_law: ContactLaw::Gated,
                restitution: None,
                stiffness_variation: None,
                transmission_error: None,
            });
        } else {
            springs.push(Spring {
                name: format!("s{i}"),
                from: name(i - 1),
                to: name(i),
                stiffness: 1e3,
                damping: 0.05,
                cubic: 0.0,
            });
        }
    }
    springs.push(Spring {
        name: "mount".into(),
        from: name(n - 1),
        to: GROUND.into(),
        stiffness: 1e3,
        damping: 0.05,
        cubic: 0.0,
    });
    let json = serde_json::json!({
        "t_end": t_end,
        "dt": dt,
        "max_steps": 1e12,
    });
    let solver: Solver = serde_json::from_value(json).expect("a valid solver section");
    Model {
        name: format!("chain_{n}"),
        description: "a chain of inertias with a backlash mesh every tenth link".into(),
        dofs: (0..n)
            .map(|i| Dof {
                name: name(i),
                inertia: 0.01,
                role: None,
                motion: Motion::Rotation,
            })
            .collect(),
        springs,
        meshes,
        clutches: Vec::new(),
        frictions: Vec::new(),
        drives: Vec::new(),
        loads: vec![Load {
            dof: name(0),
            signal: Signal::Harmonic {
                amplitude: 1.0,
                omega: 200.0,
                phase: 0.0,
                offset: 0.0,
            },
        }],
        initial: Vec::<Initial>::new(),
        solver,
        output: Output {
            every: 0,
            ..Output::default()
        },
    }
}

/// [`chain`] under a constant torque of 1 N m on the first inertia instead of the harmonic one,
/// every mesh with `backlash` (m): with 1e-4 m its 99 meshes per 1,000 DOFs rattle, almost every
/// step meeting a new combination of contact states; with 0 they are locked, a linear twin.
///
/// # Panics
/// If `n < 2`.
#[must_use]
pub fn rattling_chain(n: usize, dt: f64, t_end: f64, backlash: f64) -> Model {
    let mut model = chain(n, dt, t_end);
    model.loads[0].signal = Signal::Constant { value: 1.0 };
    for mesh in &mut model.meshes {
        mesh.backlash = backlash;
    }
    model
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Drivetrain, Outputs, Simulation};
    use integrator::{History, Stepper};

    #[test]
    fn the_tangent_by_value_assembles_what_the_entries_add() {
        // The rattling chain on the sparse path, its tangent read by value and entry by
        // entry: the same effective matrices, added in the same order, so the same history to
        // the bit, with its contact events.
        let model = rattling_chain(100, 1e-4, 0.2, 1e-4);
        let run = |by_value: bool| {
            let mut system = Drivetrain::new(&model).unwrap();
            system.write_tangent_values(by_value);
            let (u0, v0) = model.initial_state(&model.dof_map());
            let solver = &model.solver;
            let mut stepper =
                Stepper::new(system, solver.newmark(), solver.newton(), 0.0, &u0, &v0).unwrap();
            assert!(stepper.is_sparse());
            stepper.set_events(solver.events()).unwrap();
            let grid = integrator::TimeGrid::new(0.0, solver.t_end, solver.dt).unwrap();
            let mut history = History::new();
            stepper.run(&grid, &mut history).unwrap();
            (history, stepper.stats().events)
        };
        let ((a, events), (b, same_events)) = (run(true), run(false));
        assert!(events > 10, "{events} events: the chain rattles");
        assert_eq!(events, same_events);
        assert_eq!(a.t, b.t);
        assert_eq!(a.u, b.u);
        assert_eq!(a.v, b.v);
    }

    #[test]
    fn the_chain_is_valid_and_takes_the_sparse_path_at_the_same_result() {
        // 70 DOFs take the sparse path; the same model with its pattern hidden takes the dense
        // one. Both integrate the same equations: the histories agree to round-off at every
        // point, with the same contact events.
        let model = chain(70, 1e-4, 0.05);
        let mut sparse = Simulation::new(model.clone()).unwrap();
        assert!(sparse.stepper().is_sparse());
        let mut a = History::new();
        sparse.run(Outputs::default(), &mut a).result.unwrap();
        let mut system = Drivetrain::new(&model).unwrap();
        system.declare_pattern(false);
        let (u0, v0) = model.initial_state(&model.dof_map());
        let solver = &model.solver;
        let mut dense =
            Stepper::new(system, solver.newmark(), solver.newton(), 0.0, &u0, &v0).unwrap();
        assert!(!dense.is_sparse());
        dense.set_events(solver.events()).unwrap();
        let mut b = History::new();
        dense.run(&sparse.grid().unwrap(), &mut b).unwrap();
        assert_eq!(a.t, b.t, "the same event times and grid points");
        let scale = a.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0);
        for (x, y) in a.u.iter().zip(&b.u) {
            assert!((x - y).abs() <= 1e-10 * scale, "{x} {y}");
        }
        assert!(sparse.stats().events > 0);
        assert_eq!(sparse.stats().events, dense.stats().events);
    }
}
