//! Why a project task failed.

use std::path::PathBuf;

/// A task's failure, with what failed and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or folder that cannot be read or written.
    #[error("{}: {source}{hint}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
        /// What to do about it, or empty.
        hint: &'static str,
    },
    /// A fixture that does not load, or a model that does not start.
    #[error(transparent)]
    Model(#[from] drivetrain::Error),
    /// A model that does not validate.
    #[error(transparent)]
    Load(#[from] drivetrain::LoadError),
    /// A run of the engine that failed.
    #[error(transparent)]
    Run(#[from] drivetrain::RunError),
    /// A time grid that cannot be made.
    #[error(transparent)]
    Integrator(#[from] integrator::Error),
    /// A reference run that failed.
    #[error("reference: {0}")]
    Reference(#[from] reference::ReferenceError),
    /// An error metric of series that cannot be compared.
    #[error("{}{source}", name.as_ref().map_or_else(String::new, |n| format!("{n}: ")))]
    Metric {
        /// The series, when the message names it.
        name: Option<String>,
        /// Why.
        #[source]
        source: metrics::MetricsError,
    },
    /// The reference and Newmark histories on other time grids.
    #[error("reference and Newmark grids differ")]
    Grids,
    /// A case of the plan that no worker ran.
    #[error("{case}: not run")]
    NotRun {
        /// The case.
        case: String,
    },
    /// A fixture the study needs that is not in the plan.
    #[error("fixture {name} is missing")]
    Missing {
        /// The fixture.
        name: &'static str,
    },
    /// JSON that cannot be written or read.
    #[error("{}{source}", path.as_ref().map_or_else(String::new, |p| format!("{}: ", p.display())))]
    Json {
        /// The file, when one is concerned.
        path: Option<PathBuf>,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// A criterion estimate without its median.
    #[error("{}: no median", path.display())]
    NoMedian {
        /// The estimates file.
        path: PathBuf,
    },
    /// A figure that cannot be drawn.
    #[error(transparent)]
    Plot(#[from] plot::Error),
}

impl From<metrics::MetricsError> for Error {
    fn from(source: metrics::MetricsError) -> Self {
        Self::Metric { name: None, source }
    }
}

/// The file error of `path`, with no hint.
pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Error {
    let path = path.into();
    move |source| Error::Io {
        path,
        source,
        hint: "",
    }
}
