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
