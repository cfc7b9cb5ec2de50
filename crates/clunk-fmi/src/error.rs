//! Why an FMI call failed: one error type for the whole library, whose message the FMI
//! functions hand to the importer's logger with the call's status.

use std::path::PathBuf;

use drivetrain::{RunError, SnapshotError};

/// An FMU call's failure, with what the importer needs to act on it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The importer gave no resource location.
    #[error("no resource location was given")]
    NoLocation,
    /// A resource location that is not a local file URI, or not UTF-8.
    #[error("{location}: expected {expected}")]
    Location {
        /// The location given.
        location: String,
        /// `a local file URI` or `a UTF-8 path`.
        expected: &'static str,
    },
    /// A resource file that cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The FMU's interface file that does not parse.
    #[error("{}: {source}", path.display())]
    Interface {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// The model that does not load, validate or start (with the parameters set).
    #[error(transparent)]
    Model(#[from] drivetrain::Error),
    /// The model's variables as the FMU's interface asks for them.
    #[error(transparent)]
    Variables(analysis::Failure),
    /// A parameter's path that does not lead to a number of the model.
    #[error("{param}: {why}")]
    Parameter {
        /// The parameter, by its model path.
        param: String,
        /// Where the path goes astray.
        why: String,
    },
    /// The GUID or instantiation token of another model.
    #[error(
        "{model}: the {what} {found} is not this FMU's ({expected}): the model description and \
         the resources are of different models"
    )]
    Token {
        /// The model's name.
        model: String,
        /// `GUID` or `instantiation token`.
        what: &'static str,
        /// The token given.
        found: String,
        /// This FMU's.
        expected: String,
    },
    /// A value reference of no variable.
    #[error("no variable has the value reference {reference}")]
    Reference {
        /// The reference given.
        reference: u32,
    },
    /// A variable asked for as a type it is not.
    #[error("the variable {reference} is {found}, not {expected}")]
    Type {
        /// The reference.
        reference: u32,
        /// `an Integer` or `a Real`.
        found: &'static str,
        /// What it was asked for as.
        expected: &'static str,
    },
    /// A variable of a type this FMU has none of.
    #[error("the variable {reference} is not a {kind}: this FMU has none")]
    NoneOfType {
        /// The reference.
        reference: u32,
        /// `Boolean`, `String`.
        kind: &'static str,
    },
    /// A value that is not finite.
    #[error("{name}: expected a finite value, found {value}")]
    NotFinite {
        /// The variable.
        name: String,
        /// The value given.
        value: f64,
    },
    /// An output set by the importer.
    #[error("{name} is an output: it cannot be set")]
    Output {
        /// The variable (or its reference).
        name: String,
    },
    /// A fixed parameter set once initialisation ended.
    #[error(
        "{name} is a fixed parameter: it can be set only before initialisation ends (the \
         tunable ones, friction and load levels, also between communication steps)"
    )]
    Fixed {
        /// The parameter.
        name: String,
    },
    /// A tunable parameter whose new value the running simulation cannot take.
    #[error("{name}: the running model cannot take the value: {source}")]
    Retune {
        /// The parameter.
        name: String,
        /// Why.
        source: drivetrain::SnapshotError,
    },
    /// A null array or pointer where the standard asks for one.
    #[error("{what} is null")]
    Null {
        /// What was null.
        what: &'static str,
    },
    /// A step asked of an instance that is not running.
    #[error("{model}: a step needs an initialised, running instance")]
    NotRunning {
        /// The model's name.
        model: String,
    },
    /// A step that does not start where the state is.
    #[error("{model}: a step of {h} s from t = {t} s, where the state is at t = {now} s")]
    StepOrder {
        /// The model's name.
        model: String,
        /// The step's start (s).
        t: f64,
        /// Its length (s).
        h: f64,
        /// The state's time (s).
        now: f64,
    },
    /// A step past the end, or a run that failed on the way (at `t`, when it got there).
    #[error("{model}: {source}{}", at.map_or_else(String::new, |t| format!(" at t = {t} s")))]
    Run {
        /// The model's name.
        model: String,
        /// The time reached, for a failure on the way.
        at: Option<f64>,
        /// Why.
        #[source]
        source: RunError,
    },
    /// A saved state of another FMU.
    #[error("{model}: the state is of another FMU (token {found}, this FMU's {expected})")]
    ForeignState {
        /// The model's name.
        model: String,
        /// The state's token.
        found: String,
        /// This FMU's.
        expected: String,
    },
    /// A saved state whose simulation cannot be restored.
    #[error("{model}: the state cannot be set: {source}")]
    Restore {
        /// The model's name.
        model: String,
        /// Why.
        #[source]
        source: SnapshotError,
    },
    /// Bytes that are not a saved state.
    #[error("the bytes are not a saved state of a clunk FMU ({why})")]
    NotAState {
        /// What the decoder found.
        why: String,
    },
    /// A serialisation buffer of another size than the state's.
    #[error("a buffer of {size} bytes for a state of {needed} (as the size function says)")]
    Buffer {
        /// The buffer's size.
        size: usize,
        /// The state's.
        needed: usize,
    },
    /// A function of a capability the model description declares absent.
    #[error("{function}: {why} (see the model description)")]
    Unsupported {
        /// The function.
        function: &'static str,
        /// What is absent.
        why: &'static str,
    },
    /// An instantiation this FMU does not offer.
    #[error("{name}: this FMU is for co-simulation only (fmuType {kind})")]
    CoSimulationOnly {
        /// The instance's name.
        name: String,
        /// The type asked for.
        kind: i32,
    },
    /// A call that panicked inside the FMU (a bug: reported, never a crash of the host).
    #[error("{name}: {what} panicked")]
    Panicked {
        /// The instance's name.
        name: String,
        /// The call.
        what: &'static str,
    },
    /// A call's failure, named by the function.
    #[error("{function}: {source}")]
    In {
        /// The FMI function.
        function: &'static str,
        /// Why.
        #[source]
        source: Box<Error>,
    },
    /// The independent variable `time` asked for as an Int32, or set.
    #[error("time (value reference 0) {why}")]
    Time {
        /// `is a Float64, not an Int32` or `cannot be set`.
        why: &'static str,
    },
    /// FMI 3 arrays whose lengths disagree.
    #[error("{values} values for {references} value references: every variable is a scalar")]
    Lengths {
        /// References given.
        references: usize,
        /// Values given.
        values: usize,
    },
}

impl Error {
    /// This error as the failure of FMI function `function`.
    #[must_use]
    pub fn in_function(self, function: &'static str) -> Self {
        Self::In {
            function,
            source: Box::new(self),
        }
    }
}
