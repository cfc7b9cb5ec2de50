//! Lumped torsional drivetrains: the model file, its validation, its assembly into the system
//! `M u'' + P(u', u, t) = F(t)` that [`integrator`] solves, and the [`Simulation`] that runs it.
//!
//! A model is a set of DOFs (inertias) joined by elements (spring-dampers, linear or cubic,
//! and gear meshes with backlash, seed eqs. 8-9) and loaded by signals (constant, harmonic,
//! steps, tables), read from JSON with every quantity in SI units. [`Model`] is the file,
//! [`Drivetrain`] the assembled system, [`elements`] the element family, [`Simulation`] the one
//! path from a model to a finished run, which every front end (the program, the study, the
//! tests) goes through; [`MeshMonitor`] (the impact report) and [`EnergyLedger`] (the energy
//! balance) are the observers it attaches. This crate is for describing, assembling and running
//! drivetrains; the integration scheme is [`integrator`]'s, the comparison of results the
//! metrics crate's.
//!
//! ```
//! use drivetrain::{Model, Outputs, Simulation};
//!
//! let model = Model::from_json(r#"{
//!     "name": "pair",
//!     "dofs": [{"name": "gear_in", "inertia": 1e-3}, {"name": "gear_out", "inertia": 2e-3}],
//!     "meshes": [{"name": "mesh", "driver": "gear_in", "driven": "gear_out",
//!                 "driver_radius": 0.02, "driven_radius": 0.04,
//!                 "stiffness": 1e7, "backlash": 1e-4}],
//!     "loads": [{"dof": "gear_in", "signal": {"kind": "constant", "value": 0.1}}],
//!     "solver": {"t_end": 0.05, "dt": 1e-5}
//! }"#, "example")?;
//! let mut sim = Simulation::new(model)?;
//! sim.run(Outputs::default(), ()).result?;
//! // From rest, the driver crosses half the clearance before the first impact.
//! assert!(sim.report()[0].impacts >= 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod assembly;
pub mod columns;
mod drive;
pub mod elements;
mod energy;
mod error;
pub mod examples;
mod inputs;
mod last_step;
mod linearise;
mod model;
mod monitor;
mod output;
pub mod plausibility;
mod signal;
mod simulation;
mod snapshot;
pub mod stability;
mod validate;

pub use assembly::{Drivetrain, EXACT_FREQUENCY_DOFS, Inputs};
pub use drive::{Drive, Speed};
pub use elements::{MeshReading, Traits};
pub use energy::{
    BALANCE_EVERY, Energy, EnergyBalance, EnergyLedger, RUNAWAY_FACTOR, RUNAWAY_MARGIN, Runaway,
};
pub use error::{Error, Issue, LoadError, RunError, closest};
pub use linearise::Linearised;
pub use model::{
    AdaptiveOptions, Clutch, ContactLaw, DEFAULT_PRESLIP, Dof, Friction, GROUND, Harmonic, Initial,
    Load, MAX_MODEL_BYTES, Mesh, Model, Motion, NewtonUpdate, Output, Parameter, Periodic, Role,
    Scheme, Solver, Spring, Stage, Valid,
};
pub use monitor::{
    ContactChange, Episode, MeshMonitor, MeshRecord, MeshSummary, MonitorState, StateTimes,
};
pub use output::{Columns, Csv, CsvWriter, EnergyWriter, HistoryWriter, Sink};
pub use signal::{Order, Signal};
pub use simulation::{Checkpoints, Outcome, Outputs, Simulation};
pub use snapshot::{Checkpoint, SNAPSHOT_FORMAT, Snapshot, SnapshotError, Written};
pub use stability::Stability;
