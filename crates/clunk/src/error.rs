//! How a command of the program fails: the analysis's own failures, and the files, flags and
//! runs of the program's; each mapped once to the exit code (2 for bad input, 1 for a failed
//! run).

use std::path::PathBuf;

use analysis::Failure;

/// A failed command. Each message names the file, the field or flag, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An analysis's failure: its flag, field, model or run.
    #[error(transparent)]
    Analysis(#[from] Failure),
    /// An output path that cannot name a file: exit 2.
    #[error("{flag} {}: expected {expected}", path.display())]
    Output {
        /// The option that names it.
        flag: &'static str,
        /// The path given.
        path: PathBuf,
        /// What it must be, and what was found.
        expected: String,
    },
    /// A file read as input whose content is not what the command takes: exit 2.
    #[error("{}{}: {why}", flag.map_or_else(String::new, |f| format!("{f} ")), path.display())]
    Content {
        /// The option that names the file, where one does.
        flag: Option<&'static str>,
        /// The file.
        path: PathBuf,
        /// What was expected of it and what was found.
        why: String,
    },
    /// Shards that do not make one whole sweep: exit 2.
    #[error("merge: expected {expected}")]
    Merge {
        /// What the shards must make, and what was found.
        expected: String,
    },
    /// A file given as input that cannot be read: exit 2.
    #[error("{flag} {}: cannot read it: {source}", path.display())]
    Unreadable {
        /// The option that names it.
        flag: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A checkpoint that cannot be resumed from: exit 2.
    #[error("--resume {}: {source}", path.display())]
    Resume {
        /// The checkpoint file.
        path: PathBuf,
        /// Why it is refused.
        source: drivetrain::SnapshotError,
    },
    /// A checkpoint of a run at its end, with nothing left to run: exit 2.
    #[error("--resume {}: the checkpoint is of a run at its end, with nothing left to run", path.display())]
    Ended {
        /// The checkpoint file.
        path: PathBuf,
    },
    /// A file the command writes or reads back that the system refuses: exit 1.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// `write`, `create`, `open`, `read`, `cut back`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A complete file that cannot take its name: exit 1.
    #[error("cannot move {} to {}: {source}", from.display(), to.display())]
    Move {
        /// Where it was written.
        from: PathBuf,
        /// Its name.
        to: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The program cannot find its own file, beside which the FMU library lies: exit 1.
    #[error("cannot locate this program: {0}")]
    Locate(std::io::Error),
    /// Standard output refused the result: exit 1.
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    /// A table that cannot be written as CSV: exit 1.
    #[error("cannot write {}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// An FMU's zip archive that cannot be written: exit 1.
    #[error("cannot write {}: {source}", path.display())]
    Zip {
        /// The file.
        path: PathBuf,
        /// Why.
        source: zip::result::ZipError,
    },
    /// The FMU's shared library cannot be read: exit 2.
    #[error(
        "cannot read the FMU library {}: {source} (build it with `cargo build --release -p \
         clunk-fmi`, or give --library)",
        path.display()
    )]
    Library {
        /// The library.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A figure that cannot be drawn or written: exit 1.
    #[error(transparent)]
    Plot(#[from] ::plot::Error),
    /// The run stopped before its end; the message says where, why, and where its rows are
    /// kept: exit 1.
    #[error("{0}")]
    Stopped(String),
    /// A sweep of a frequency response that stopped at a frequency: exit 1.
    #[error("{why}{}", at.as_ref().map_or_else(String::new, |a| format!(" at {a}")))]
    Sweep {
        /// Where and why it stopped.
        why: String,
        /// The parameter value of a map, where there is one.
        at: Option<String>,
    },
}

impl Error {
    /// The process exit code: 2 for bad input, 1 for a failed run.
    #[must_use]
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Analysis(f) => f.exit_code(),
            Self::Output { .. }
            | Self::Content { .. }
            | Self::Merge { .. }
            | Self::Library { .. }
            | Self::Unreadable { .. }
            | Self::Resume { .. }
            | Self::Ended { .. } => 2,
            Self::Io { .. }
            | Self::Move { .. }
            | Self::Locate(_)
            | Self::Stdout(_)
            | Self::Csv { .. }
            | Self::Zip { .. }
            | Self::Plot(_)
            | Self::Stopped(_)
            | Self::Sweep { .. } => 1,
        }
    }

    /// A file the system refuses to `action`.
    pub fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io {
            action,
            path,
            source,
        }
    }

    /// A complete file `from` that cannot be renamed `to`.
    pub fn moving(
        from: impl Into<PathBuf>,
        to: impl Into<PathBuf>,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let (from, to) = (from.into(), to.into());
        move |source| Self::Move { from, to, source }
    }
}

/// A model that cannot be read or validated is bad input; one that cannot start is a failed
/// run.
impl From<drivetrain::Error> for Error {
    fn from(e: drivetrain::Error) -> Self {
        Self::Analysis(e.into())
    }
}

impl From<drivetrain::LoadError> for Error {
    fn from(e: drivetrain::LoadError) -> Self {
        Self::Analysis(e.into())
    }
}
