//! Error metrics between a simulated series and a reference on the same time points, as the
//! seed's validation tables use them.
//!
//! The functions take plain slices and know nothing of models or integrators: they are for
//! comparing numbers, not for producing them.

mod compare;

pub use compare::{MetricsError, Mpe, mae, mpe};
