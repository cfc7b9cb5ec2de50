//! The analyses that every front end of clunk shares (the command line, the Python package,
//! the FMU): a run's settings over its file and its summary, numbers of a model addressed by
//! path, runs reduced to their impact report and criteria over it (`study`), threshold
//! searches, parameter sweeps over grids or the samples of a design of experiments (`design`:
//! Latin hypercube, Sobol, Monte Carlo and Saltelli designs over tolerances), natural frequencies per contact regime (`modes`), frequency
//! responses with continuation (`frf`), run-ups over a drive's speed range (`runup`), periodic
//! orbits by shooting with their Floquet multipliers (`orbits`), the impact report as a table, and an FMU's variables
//! and model description (`fmu`).
//!
//! Every run goes through [`drivetrain::Simulation`]; this crate adds the studies made of many
//! runs, never numerics of the integration's own. It writes no file: the front ends do (the
//! program's arguments, CSV and FMU files, plots and progress bars are in `crates/clunk`).

pub mod campbell;
pub mod design;
pub mod ensemble;
mod failure;
pub mod fmu;
pub mod frf;
pub mod grid;
pub mod modes;
pub mod orbits;
pub mod report;
pub mod runup;
pub mod settings;
pub mod study;
pub mod summary;
pub mod sweep;
pub mod threshold;

pub use failure::{Failure, NoSignChange};

/// The version of clunk: the workspace's, which the program prints for `--version` and the
/// Python package gives as `clunk.__version__`.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
