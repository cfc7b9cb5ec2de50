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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slips_are_recognised_and_strangers_are_not() {
        let fields = ["dofs", "springs", "meshes", "loads"];
        assert_eq!(closest("mesh", fields), Some("meshes"));
        assert_eq!(closest("sprigns", fields), Some("springs"));
        assert_eq!(closest("lods", fields), Some("loads"));
        assert_eq!(closest("gearbox", fields), None);
        assert_eq!(
            closest("lash", ["name", "backlash", "alpha"]),
            Some("backlash")
        );
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }

    #[test]
    fn an_unknown_field_gets_its_nearest_name_before_the_position() {
        let m = "unknown field `backlsh`, expected one of `name`, `backlash`, `alpha` at line 3 \
                 column 9";
        assert_eq!(
            with_suggestion(m),
            "unknown field `backlsh`, expected one of `name`, `backlash`, `alpha` (did you mean \
             `backlash`?) at line 3 column 9"
        );
        assert_eq!(
            with_suggestion("trailing comma at line 3 column 9"),
            "trailing comma at line 3 column 9"
        );
    }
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

/// The candidate nearest to `word`, if it is near enough to be a slip of the keyboard: an
/// edit distance (Levenshtein) of at most a third of the word's length (at least 1), or one
/// being the other with letters added at its end (`mesh` for `meshes`), or the word being a
/// part of the candidate (`lash` of `backlash`).
#[must_use]
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .filter(|c| *c != word)
        .map(|c| {
            let part = word.len() >= 3 && c.contains(word);
            let d = if part || c.starts_with(word) || word.starts_with(c) {
                0
            } else {
                edit_distance(word, c)
            };
            (d, c)
        })
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// The Levenshtein distance between two words (insertions, deletions and substitutions).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// A parser's message with a suggestion for an unknown field or variant: serde's
/// "unknown field `mesh`, expected one of `name`, ..., `meshes`, ..." gets "(did you mean
/// `meshes`?)" before its position.
pub(crate) fn with_suggestion(message: &str) -> String {
    let unknown = ["unknown field `", "unknown variant `"];
    if !unknown.iter().any(|u| message.starts_with(u)) {
        return message.to_owned();
    }
    let quoted: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
    let Some((word, candidates)) = quoted.split_first() else {
        return message.to_owned();
    };
    let Some(best) = closest(word, candidates.iter().copied()) else {
        return message.to_owned();
    };
    match message.rfind(" at line ") {
        Some(at) => format!(
            "{} (did you mean `{best}`?){}",
            &message[..at],
            &message[at..]
        ),
        None => format!("{message} (did you mean `{best}`?)"),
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
    /// A step failed where an element's own tangent stiffness had turned negative: a
    /// softening cubic spring past its peak force, which no smaller step cures.
    #[error(
        "simulation failed at t = {t} s: the tangent stiffness of element `{element}` has turned negative \
         (dF/dx = {tangent:.4e} at x = {x:.4e}): a softening cubic spring past its peak force \
         (stiffness + 3 cubic x^2 < 0) has no equilibrium beyond it to converge to, and neither a \
         smaller dt nor more iterations cure that; check its cubic coefficient (N m/rad^3 or \
         N/m^3) against the loads it carries"
    )]
    Softened {
        /// The element's name.
        element: String,
        /// Its tangent stiffness then (N m/rad or N/m).
        tangent: f64,
        /// Its deflection then (rad or m).
        x: f64,
        /// The state's time (s): the last committed step.
        t: f64,
        /// The step failure.
        #[source]
        source: Box<integrator::Error>,
    },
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
    /// The scheme is unstable at the model's step, known before the first step
    /// ([`crate::Simulation::instability_warning`]); refused unless allowed
    /// ([`crate::Simulation::allow_unstable`]).
    #[error("run refused before its first step: {cause}")]
    UnstableScheme {
        /// Why, with the stable step.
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
