//! How a call of the Python package fails, and the one map from its failures to Python's
//! exceptions: what the model, a keyword argument or a saved state gets wrong is a
//! `clunk.ModelError` carrying the field path (or the argument), what was expected and what
//! was found; a run that fails part way is a `clunk.SimulationError`.

use analysis::Failure;
use drivetrain::{Issue, LoadError, RunError, SnapshotError};
use pyo3::prelude::*;

use crate::{ModelError, SimulationError};

/// A failed call.
#[derive(Debug, thiserror::Error)]
pub(crate) enum Error {
    /// A model that cannot be read, parsed or validated.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// A model that cannot be read or validated, or whose run cannot start.
    #[error(transparent)]
    Setup(#[from] drivetrain::Error),
    /// An analysis's failure.
    #[error(transparent)]
    Analysis(#[from] Failure),
    /// A keyword argument that breaks its rule, as an issue with the argument as its path.
    #[error("{0}")]
    Argument(Issue),
    /// A snapshot or a pickle (`what`) that does not fit the simulation.
    #[error("{what}: {source}")]
    Saved {
        /// `snapshot` or `pickle`.
        what: &'static str,
        /// Why it is refused.
        source: SnapshotError,
    },
    /// A run that stopped part way.
    #[error("{model}: {source} at t = {t} s")]
    Run {
        /// The model's name.
        model: String,
        /// Where the state is (s).
        t: f64,
        /// Why it stopped.
        source: RunError,
    },
    /// A load set from outside that the simulation refuses.
    #[error(transparent)]
    Input(RunError),
}

impl Error {
    /// A keyword argument `path` that is not what it must be.
    pub(crate) fn argument(
        path: &str,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        Self::Argument(Issue {
            path: path.to_owned(),
            expected: expected.into(),
            found: found.into(),
        })
    }

    /// The exception of this failure.
    pub(crate) fn into_py(self, py: Python<'_>) -> PyErr {
        let message = self.to_string();
        match self {
            Self::Load(e) => model_error(py, message, &issues(&e)),
            Self::Setup(drivetrain::Error::Load(e)) => model_error(py, message, &issues(&e)),
            Self::Setup(_) | Self::Run { .. } | Self::Input(_) => SimulationError::new_err(message),
            Self::Argument(issue) => model_error(py, message, &[issue]),
            Self::Saved { .. } => model_error(py, message, &[]),
            Self::Analysis(f) => failure(py, f),
        }
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        Python::attach(|py| e.into_py(py))
    }
}

/// A `ModelError` carrying `issues`, the first one's fields as `path`, `expected`, `found`.
pub(crate) fn model_error(py: Python<'_>, message: String, issues: &[Issue]) -> PyErr {
    let err = ModelError::new_err(message);
    let value = err.value(py);
    let first = issues.first();
    let fields = [
        ("path", first.map(|i| i.path.clone())),
        ("expected", first.map(|i| i.expected.clone())),
        ("found", first.map(|i| i.found.clone())),
    ];
    let set = || -> PyResult<()> {
        for (name, x) in fields {
            value.setattr(name, x)?;
        }
        let list: Vec<(String, String, String)> = issues
            .iter()
            .map(|i| (i.path.clone(), i.expected.clone(), i.found.clone()))
            .collect();
        value.setattr("issues", list)
    };
    match set() {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// The issues of a model that cannot be read, parsed or validated, each with its field path.
fn issues(e: &LoadError) -> Vec<Issue> {
    match e {
        LoadError::Invalid { issues, .. } => issues.clone(),
        LoadError::Parse {
            source_name,
            path,
            line,
            column,
            message,
        } => vec![Issue {
            path: path.clone(),
            expected: "a model of the format (docs/model-format.md)".to_owned(),
            // A dict's text is the package's own: its lines and columns say nothing.
            found: if source_name.starts_with('<') {
                message.clone()
            } else {
                format!("{message} (line {line}, column {column})")
            },
        }],
        LoadError::Io { message, .. } => vec![Issue {
            path: String::new(),
            expected: "a readable model file".to_owned(),
            found: message.clone(),
        }],
        _ => Vec::new(),
    }
}

/// An analysis's failure as its exception: a model that does not load as `ModelError` with
/// its issues, a keyword argument or a field as `ModelError` naming it, a failed run as
/// `SimulationError`.
fn failure(py: Python<'_>, f: Failure) -> PyErr {
    let f = match f {
        Failure::Model(e) => return Error::Setup(e).into_py(py),
        f => f,
    };
    let issue = match &f {
        Failure::Flag {
            flag,
            value,
            expected,
        } => Issue {
            path: flag.trim_start_matches("--").replace('-', "_"),
            expected: expected.clone(),
            found: value.clone(),
        },
        Failure::Field {
            field, expected, ..
        } => Issue {
            path: field.clone(),
            expected: expected.clone(),
            found: String::new(),
        },
        Failure::Path { param, why } => Issue {
            path: param.clone(),
            expected: why.clone(),
            found: String::new(),
        },
        _ if f.is_input() => return model_error(py, f.to_string(), &[]),
        _ => return SimulationError::new_err(f.to_string()),
    };
    model_error(py, f.to_string(), &[issue])
}

/// An analysis's failure named after the keyword argument it is about instead of the flag
/// of the command line: `--settle-tol` is `settle_tol`, `--param` is `params` (as
/// `clunk.ensemble` and `clunk.runup` take them).
pub(crate) fn keyword(f: Failure) -> Error {
    let name = |flag: &str| match flag {
        "--param" => "params".to_owned(),
        other => other.trim_start_matches("--").replace('-', "_"),
    };
    match f {
        Failure::Flag {
            flag,
            value,
            expected,
        } => Error::argument(&name(&flag), expected, value),
        Failure::Path { param, why } => Error::argument("params", why, param),
        f => Error::Analysis(f),
    }
}
