//! Comparing simulated time histories with references: the error metrics of the seed's
//! validation tables, resampling onto common time points, phase portraits, and contact events
//! read off a contact-state series, amplitude spectra, order cuts against a shaft's angle, from a record or as a run goes.
//!
//! The functions take plain slices and know nothing of models or integrators: they are for
//! comparing and summarizing numbers, not for producing them.

mod compare;
mod contact;
pub mod orders;
mod phase;
pub mod resample;
mod spectrum;
pub mod tracker;

pub use compare::{MetricsError, Mpe, mae, max_abs, mpe, nrmse, rmse};
pub use contact::{ContactEvents, Transition};
pub use orders::{OrderError, OrderWindow, common_revolutions, order_cut};
pub use phase::PhasePortrait;
pub use spectrum::{Spectrum, SpectrumError, amplitude_spectrum, grid_rows};
pub use tracker::{OrderTracker, TrackedWindow};
