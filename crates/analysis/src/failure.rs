//! How an analysis fails, and so the exit code and the Python exception of the front ends.

/// A failed analysis: bad input (exit 2) or a failed run (exit 1), with the flag, the field
/// or the file it is about, and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// A flag whose value is not what it takes: exit 2.
    #[error("{flag} {value}: expected {expected}")]
    Flag {
        /// The flag, as the command line spells it (`--freq`).
        flag: String,
        /// Its value as given.
        value: String,
        /// What it takes.
        expected: String,
    },
    /// A field of the model that the analysis cannot take: exit 2.
    #[error("{model}: {field}: expected {expected}")]
    Field {
        /// The model's file or name.
        model: String,
        /// The field's path (`loads[0].signal`).
        field: String,
        /// What the analysis needs there.
        expected: String,
    },
    /// A model path (`--param`) that does not lead to a number: exit 2.
    #[error("--param {param}: {why}")]
    Path {
        /// The path as given.
        param: String,
        /// Where it goes astray and what was expected there.
        why: String,
    },
    /// A model that cannot be read or validated (exit 2) or started (exit 1).
    #[error(transparent)]
    Model(#[from] drivetrain::Error),
    /// A step that failed, halving included: exit 1.
    #[error("simulation failed: {0}")]
    Step(integrator::Error),
    /// A run that cannot go on from another's state: exit 1.
    #[error(transparent)]
    Continuation(#[from] drivetrain::SnapshotError),
    /// A search's run that failed, so that its criterion cannot be decided there: exit 1.
    #[error(
        "{model}: the run at {param} = {value} failed ({source}), so the criterion cannot be \
         decided there"
    )]
    Undecided {
        /// The model.
        model: String,
        /// The parameter searched.
        param: String,
        /// Its value in the failed run.
        value: f64,
        /// Why the run stopped.
        source: Box<drivetrain::RunError>,
    },
    /// Shooting found no periodic orbit: its Newton iterations left this residual: exit 1.
    #[error(
        "no periodic orbit at {frequency_hz} Hz: the shooting residual is {residual:.3e} of the \
         state after {iterations} Newton iterations"
    )]
    NoOrbit {
        /// The frequency (Hz).
        frequency_hz: f64,
        /// The residual left, relative to the state.
        residual: f64,
        /// The iterations taken.
        iterations: u32,
    },
    /// A continuation step that was not taken: exit 1 (a branch records it and goes on with a
    /// shorter step).
    #[error("the step to {frequency_hz} Hz was not taken: {why}")]
    Untaken {
        /// The frequency reached (Hz).
        frequency_hz: f64,
        /// Why.
        why: String,
    },
    /// The threads of a parallel study cannot start: exit 1.
    #[error("cannot start {jobs} threads: {why}")]
    Threads {
        /// How many were asked for.
        jobs: usize,
        /// The thread pool's message.
        why: String,
    },
    /// The eigen-solver failed in a contact regime: exit 1.
    #[error("the eigen-solver failed in the {regime} regime")]
    Eigen {
        /// The regime, by its meshes' contact states.
        regime: String,
    },
    /// A search whose criterion is the same at both ends of its range: exit 2.
    #[error(transparent)]
    NoSignChange(Box<NoSignChange>),
}

impl Failure {
    /// The process exit code: 2 for bad input, 1 for a failed run.
    #[must_use]
    pub fn exit_code(&self) -> u8 {
        if self.is_input() { 2 } else { 1 }
    }

    /// Whether the failure is the input's (a flag, a field, a model that does not validate)
    /// rather than a run's.
    #[must_use]
    pub fn is_input(&self) -> bool {
        match self {
            Self::Flag { .. } | Self::Field { .. } | Self::Path { .. } => true,
            Self::NoSignChange(_) => true,
            Self::Model(e) => matches!(e, drivetrain::Error::Load(_)),
            Self::Step(_)
            | Self::Continuation(_)
            | Self::Undecided { .. }
            | Self::NoOrbit { .. }
            | Self::Untaken { .. }
            | Self::Threads { .. }
            | Self::Eigen { .. } => false,
        }
    }

    /// A flag's failure.
    pub fn flag(flag: &'static str, value: impl ToString, expected: impl Into<String>) -> Self {
        Self::Flag {
            flag: flag.to_owned(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

impl From<drivetrain::LoadError> for Failure {
    fn from(e: drivetrain::LoadError) -> Self {
        Self::Model(e.into())
    }
}

/// A threshold search whose criterion is the same at both ends of its range.
#[derive(Debug, thiserror::Error)]
#[error(
    "{model}: {criterion} is {holds} at both ends of --range ({param} = {lo}: {metric} = \
     {at_lo}; {hi}: {metric} = {at_hi}), so there is no threshold to bisect in it: widen the \
     range or change the criterion"
)]
pub struct NoSignChange {
    /// The model.
    pub model: String,
    /// The criterion.
    pub criterion: String,
    /// `true` or `false`, as the criterion is at both ends.
    pub holds: bool,
    /// The parameter searched.
    pub param: String,
    /// The range's lower end.
    pub lo: f64,
    /// The range's upper end.
    pub hi: f64,
    /// The criterion's metric.
    pub metric: &'static str,
    /// The metric at `lo`.
    pub at_lo: f64,
    /// The metric at `hi`.
    pub at_hi: f64,
}
