//! Errors of reading, checking and assembling a model.

use std::fmt;

/// One problem found in a model: where (`path`, e.g. `meshes[0].backlash`), what was expected and
/// what was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Issue {
    /// Field path from the document root.
    pub path: String,
    /// What the field must be.
    pub expected: String,
    /// What it is.
    pub found: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: expected {}, found {}",
            self.path, self.expected, self.found
        )
    }
}

/// Why a model could not be loaded.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read, or is not UTF-8.
    #[error("{source_name}: {message}")]
    Io {
        /// The file.
        source_name: String,
        /// What went wrong.
        message: String,
    },
    /// The text is not JSON, or not of the model's shape.
    #[error("{source_name}: {}{message}", if path.is_empty() { String::new() } else { format!("{path}: ") })]
    Parse {
        /// The file.
        source_name: String,
        /// Field path of the error (empty at the root).
        path: String,
        /// Line of the error, from 1.
        line: usize,
        /// Column of the error, from 1.
        column: usize,
        /// The parser's message, with line and column.
        message: String,
    },
    /// The model parsed but breaks the format's rules.
    #[error("{source_name}: invalid model:{}", issues.iter().map(|i| format!("\n  {i}")).collect::<String>())]
    Invalid {
        /// The file.
        source_name: String,
        /// Every problem found.
        issues: Vec<Issue>,
    },
}

/// Why a simulation could not be set up: the model (read, parsed, validated) or the
/// integrator's start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The model file could not be read, parsed or validated.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The integrator could not start from the model's initial state.
    #[error("{model}: cannot start: {source}")]
    Start {
        /// The model's name.
        model: String,
        /// Why.
        #[source]
        source: integrator::Error,
    },
}

/// Why a run stopped before its end.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A step failed (Newton, a non-finite state, a singular tangent), halving included.
    #[error("simulation failed: {0}")]
    Integrator(#[from] integrator::Error),
    /// The stored energy outgrew what was supplied: a numerical instability.
    #[error("simulation failed at step {step}: {runaway}; likely cause: {cause}")]
    Unstable {
        /// The grid point where it was detected.
        step: u64,
        /// The energies then.
        runaway: crate::Runaway,
        /// The likely cause ([`crate::stability::instability_cause`]).
        cause: String,
    },
    /// An observer of the caller's asked to stop.
    #[error("run stopped at step {step}")]
    Stopped {
        /// The grid point reached.
        step: u64,
    },
    /// A time history or energy account could not be written.
    #[error("cannot write the {what} ({source})")]
    Write {
        /// `time history` or `energy account`.
        what: &'static str,
        /// The write error.
        #[source]
        source: std::io::Error,
    },
    /// The time asked for is not ahead of the state, or past the model's end.
    #[error("cannot advance to t = {t} s from t = {now} s (the run ends at {t_end} s)")]
    Time {
        /// The time asked for (s).
        t: f64,
        /// The state's time (s).
        now: f64,
        /// The model's end time (s).
        t_end: f64,
    },
}
