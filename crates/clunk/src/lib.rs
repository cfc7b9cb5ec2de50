//! The analyses behind the `clunk` program, as a library that every front end shares (the
//! command line, the Python package, the FMU): a run's settings over its file and its summary,
//! numbers of a model addressed by path, runs reduced to their impact report, criteria over it,
//! threshold searches, parameter sweeps, and the impact report as a table.
//!
//! Every run goes through [`drivetrain::Simulation`]; this crate adds the studies made of many
//! runs, never numerics of its own. The program's I/O (arguments, files, plots, progress bars)
//! is in the binary, not here.

pub mod analysis;
mod failure;
pub mod files;
pub mod fmu;
pub mod frf;
pub mod modes;
pub mod report;
pub mod settings;
pub mod summary;
pub mod sweep;
pub mod threshold;

pub use failure::Failure;
