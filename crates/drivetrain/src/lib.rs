//! Lumped torsional drivetrains: the model file, its validation, and its assembly into the
//! system `M u'' + P(u', u) = F(t)` that [`integrator`] solves.
//!
//! A model is a set of DOFs (inertias), spring-dampers between them or to ground (shafts,
//! linear or cubic), gear meshes with backlash (seed eqs. 8-9) and loads (constant, harmonic,
//! steps, tables), read from JSON with every quantity in SI units. [`Model`] is the file,
//! [`Drivetrain`] the assembled system, [`MeshMonitor`] an observer of contact events, [`EnergyLedger`] one of the energy balance. This crate
//! is for describing and assembling drivetrains; it neither integrates (that is [`integrator`])
//! nor compares results (that is the metrics crate).
//!
//! ```
//! use drivetrain::{Drivetrain, Model};
//! use integrator::TimeGrid;
//!
//! let model = Model::from_json(r#"{
//!     "name": "one_shaft",
//!     "dofs": [{"name": "rotor", "inertia": 0.5}],
//!     "springs": [{"name": "shaft", "from": "rotor", "to": "ground", "stiffness": 10.0}],
//!     "loads": [{"dof": "rotor", "signal": {"kind": "constant", "value": 1.0}}],
//!     "solver": {"t_end": 1.0, "dt": 1e-3}
//! }"#, "example")?;
//! let system = Drivetrain::new(&model).expect("valid model");
//! let mut stepper = system.stepper(&model)?;
//! stepper.run(&TimeGrid::new(0.0, model.solver.t_end, model.solver.dt)?, ())?;
//! // Undamped step response: u = (T/k) (1 - cos(w t)), w = sqrt(k/J).
//! let w = (10.0f64 / 0.5).sqrt();
//! assert!((stepper.state().u[0] - 0.1 * (1.0 - w.cos())).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod assembly;
mod energy;
mod error;
pub mod examples;
mod last_step;
mod model;
mod monitor;
mod output;
mod signal;
mod validate;

pub use assembly::{Drivetrain, EXACT_FREQUENCY_DOFS, MeshReading};
pub use energy::{Energy, EnergyBalance, EnergyLedger, RUNAWAY_FACTOR, Runaway};
pub use error::{Issue, LoadError};
pub use model::{
    AdaptiveOptions, Dof, GROUND, Initial, Load, MAX_MODEL_BYTES, Mesh, Model, NewtonUpdate,
    Output, Scheme, Solver, Spring,
};
pub use monitor::{ContactChange, Episode, MeshMonitor, MeshSummary, StateTimes};
pub use output::{CsvWriter, EnergyWriter};
pub use signal::Signal;
