//! How a command fails, and so its exit code.

/// A failed command: bad input (exit 2) or a failed run (exit 1). The message names the file,
/// the field or flag, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// Bad input or usage: exit 2.
    #[error("{0}")]
    Input(String),
    /// The simulation, or writing its output, failed: exit 1.
    #[error("{0}")]
    Run(String),
}

impl Failure {
    /// The process exit code: 2 for bad input, 1 for a failed run.
    #[must_use]
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) => 2,
            Self::Run(_) => 1,
        }
    }
}

/// A model that cannot be read or validated is bad input; one that cannot start is a failed
/// run.
impl From<drivetrain::Error> for Failure {
    fn from(e: drivetrain::Error) -> Self {
        match e {
            drivetrain::Error::Load(_) => Self::Input(e.to_string()),
            _ => Self::Run(e.to_string()),
        }
    }
}
