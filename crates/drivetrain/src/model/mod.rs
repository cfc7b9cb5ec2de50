//! The model file: a lumped drivetrain, its loads and how to solve it, in SI units.
//!
//! `docs/model-format.md` documents every field with its unit and default.

mod driveline;
pub(crate) mod parameters;
mod valid;

use std::collections::HashMap;
use std::path::Path;

use integrator::{Newmark, Newton};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::{LoadError, Signal};

pub use crate::elements::{Clutch, ContactLaw, Friction, Mesh, Spring, Stage};
pub use driveline::{DEFAULT_PRESLIP, Harmonic, Periodic};
pub use parameters::Parameter;
pub use valid::Valid;

/// A model file is a few kB; anything past this (64 MiB) is not one, and is refused before it
/// is read.
pub const MAX_MODEL_BYTES: u64 = 64 << 20;

/// The name of the fixed node that springs may attach to.
pub const GROUND: &str = "ground";

/// Declares [`Model`], with one section per element kind of the `kinds!` registry (in
/// `elements/mod.rs`): each a list of the kind's records, empty by default.
macro_rules! declare_model {
    (; $($field:ident: $record:ident => $element:ident, $doc:literal;)*) => {
        /// A drivetrain model as written in its JSON file.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
        #[serde(deny_unknown_fields)]
        pub struct Model {
            /// Model name, reported in the summary.
            pub name: String,
            /// Free text (default: empty).
            #[serde(default)]
            pub description: String,
            /// Degrees of freedom, each an inertia (rotation, rad) or a mass (translation, m).
            pub dofs: Vec<Dof>,
            $(
                #[doc = concat!($doc, " ([`", stringify!($record), "`]; default: none).")]
                #[serde(default, skip_serializing_if = "Vec::is_empty")]
                pub $field: Vec<$record>,
            )*
            /// External torques (or forces) (default: none).
            #[serde(default)]
            pub loads: Vec<Load>,
            /// DOFs turned at a prescribed speed (default: none).
            #[serde(default, skip_serializing_if = "Vec::is_empty")]
            pub drives: Vec<crate::Drive>,
            /// Initial displacements and velocities; DOFs not listed start at rest at 0
            /// (default: all).
            #[serde(default)]
            pub initial: Vec<Initial>,
            /// Time span, step and integration scheme.
            pub solver: Solver,
            /// What to write (default: every step).
            #[serde(default)]
            pub output: Output,
        }
    };
}
pub(crate) use declare_model;
crate::elements::kinds!(declare_model!());

/// A degree of freedom.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Dof {
    /// Unique name (letters, digits, `_`, `-`), not `ground`.
    pub name: String,
    /// Inertia (kg m^2) or mass (kg), > 0.
    pub inertia: f64,
    /// What the DOF stands for, where the checks care (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<Role>,
    /// Whether it turns (rad, N m) or slides (m, N) (default: `rotation`): the units its
    /// columns, and those of the springs and frictions on it, are labelled with.
    #[serde(default, skip_serializing_if = "Motion::is_rotation")]
    pub motion: Motion,
}

/// How a DOF moves, which decides the units of its numbers (eqs. 1-2 hold for either).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// An inertia that turns: displacement in rad, loads in N m, inertia in kg m^2.
    #[default]
    Rotation,
    /// A mass that slides: displacement in m, loads in N, mass in kg.
    Translation,
}

impl Motion {
    fn is_rotation(&self) -> bool {
        *self == Self::Rotation
    }

    /// The name as written in the model file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Rotation => "rotation",
            Self::Translation => "translation",
        }
    }
}

/// What a DOF stands for, where the plausibility checks care.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A rolling vehicle's inertia: the group of DOFs it turns with is free to turn as a
    /// rigid body by design, so no ungrounded-driveline warning is raised for it.
    Vehicle,
}

/// An external load on a DOF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// The DOF loaded.
    pub dof: String,
    /// Its history (N m or N).
    pub signal: Signal,
}

/// The initial state of one DOF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// The DOF.
    pub dof: String,
    /// Displacement (rad or m) (default: 0).
    #[serde(default)]
    pub u: f64,
    /// Velocity (rad/s or m/s) (default: 0).
    #[serde(default)]
    pub v: f64,
}

/// A named Newmark scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// gamma = 1/2, beta = 1/4.
    #[default]
    AverageAcceleration,
    /// gamma = 1/2, beta = 1/6, the seed's choice.
    LinearAcceleration,
    /// gamma and beta given in `solver.gamma`, `solver.beta`.
    Newmark,
    /// Chung & Hulbert's generalized-alpha, damping the highest frequencies to `solver.rho_inf`.
    GeneralizedAlpha,
    /// Hilber-Hughes-Taylor alpha with `solver.hht_alpha` in [-1/3, 0].
    Hht,
}

impl Scheme {
    /// Every scheme, in the order the docs list them.
    pub const ALL: [Scheme; 5] = [
        Self::AverageAcceleration,
        Self::LinearAcceleration,
        Self::Newmark,
        Self::GeneralizedAlpha,
        Self::Hht,
    ];

    /// The scheme named `name` as the model file writes it (`linear_acceleration`) or as a
    /// command line does (`linear-acceleration`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        let name = name.replace('-', "_");
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The name as written in the model file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::AverageAcceleration => "average_acceleration",
            Self::LinearAcceleration => "linear_acceleration",
            Self::Newmark => "newmark",
            Self::GeneralizedAlpha => "generalized_alpha",
            Self::Hht => "hht",
        }
    }
}

/// When the Newton iteration refactorizes the effective matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum NewtonUpdate {
    /// At every iteration (quadratic convergence).
    #[default]
    Full,
    /// At the first iteration of each step (one factorization a step, linear convergence).
    Modified,
}

/// Time span and integration options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// End time (s), > 0; the run starts at 0.
    pub t_end: f64,
    /// Time step (s), > 0.
    pub dt: f64,
    /// Newmark scheme (default: `average_acceleration`).
    #[serde(default)]
    pub scheme: Scheme,
    /// gamma, with `scheme = "newmark"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// beta, with `scheme = "newmark"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// High-frequency spectral radius in [0, 1], with `scheme = "generalized_alpha"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho_inf: Option<f64>,
    /// alpha in [-1/3, 0], with `scheme = "hht"` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hht_alpha: Option<f64>,
    /// Newton relative tolerance (-) (default: 1e-10).
    #[serde(default = "default_tol")]
    pub tol: f64,
    /// Newton iterations per step (default: 30).
    #[serde(default = "default_max_iter")]
    pub max_iter: usize,
    /// `full` Newton refactorizes the effective matrix at every iteration; `modified` at the
    /// first iteration of each step only (default: `full`). Piecewise-linear models reuse
    /// their factorizations either way.
    #[serde(default)]
    pub newton: NewtonUpdate,
    /// Locate every contact transition inside its step and switch the mesh's regime there
    /// (default: true); false switches it at the step ends only.
    #[serde(default = "default_locate")]
    pub locate_events: bool,
    /// Adaptive time stepping; `dt` is then the first step tried (default: none, fixed steps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveOptions>,
    /// The most steps `t_end / dt` may ask for before the model is refused (default: 1e9).
    #[serde(default = "default_max_steps")]
    pub max_steps: f64,
}

fn default_max_steps() -> f64 {
    1e9
}

/// Adaptive time stepping options (see `integrator::Adaptive`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveOptions {
    /// Local displacement error per step, relative to the largest |u| of the integrated DOFs
    /// (-), in (0, 1).
    pub tol: f64,
    /// The smallest step (s), > 0.
    pub dt_min: f64,
    /// The largest step (s), >= dt_min.
    pub dt_max: f64,
}

impl From<AdaptiveOptions> for integrator::Adaptive {
    fn from(a: AdaptiveOptions) -> Self {
        Self {
            tol: a.tol,
            dt_min: a.dt_min,
            dt_max: a.dt_max,
        }
    }
}

fn default_locate() -> bool {
    true
}

/// Parameters that fail [`Newmark::validate`], for a scheme whose own parameter is invalid.
const INVALID: Newmark = Newmark {
    gamma: f64::NAN,
    beta: f64::NAN,
    alpha_m: 0.0,
    alpha_f: 0.0,
};

fn default_tol() -> f64 {
    Newton::default().tol
}

fn default_max_iter() -> usize {
    Newton::default().max_iter
}

impl Solver {
    /// The Newmark parameters of the scheme (unchecked: see [`Model::validate`]).
    #[must_use]
    pub fn newmark(&self) -> Newmark {
        match self.scheme {
            Scheme::AverageAcceleration => Newmark::AVERAGE_ACCELERATION,
            Scheme::LinearAcceleration => Newmark::LINEAR_ACCELERATION,
            Scheme::Newmark => Newmark {
                gamma: self.gamma.unwrap_or(f64::NAN),
                beta: self.beta.unwrap_or(f64::NAN),
                alpha_m: 0.0,
                alpha_f: 0.0,
            },
            Scheme::GeneralizedAlpha => {
                Newmark::generalized_alpha(self.rho_inf.unwrap_or(f64::NAN)).unwrap_or(INVALID)
            }
            Scheme::Hht => Newmark::hht(self.hht_alpha.unwrap_or(f64::NAN)).unwrap_or(INVALID),
        }
    }

    /// The event options of the integrator.
    #[must_use]
    pub fn events(&self) -> integrator::Events {
        integrator::Events {
            locate: self.locate_events,
            ..integrator::Events::default()
        }
    }

    /// The Newton options.
    #[must_use]
    pub fn newton(&self) -> Newton {
        Newton {
            tol: self.tol,
            max_iter: self.max_iter,
            modified: self.newton == NewtonUpdate::Modified,
            ..Newton::default()
        }
    }
}

/// Output options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Write every `every`-th grid point (and the last); 0 writes no time history (default: 1).
    #[serde(default = "default_every")]
    pub every: u64,
    /// The largest time history, estimated before the run, that may be written (bytes)
    /// (default: 4 GiB).
    #[serde(default = "default_max_bytes")]
    pub max_bytes: f64,
    /// Write a row at every located contact event too, between the grid points (default:
    /// true); false keeps the time history uniformly sampled (for an FFT).
    #[serde(default = "default_locate")]
    pub events: bool,
}

fn default_every() -> u64 {
    1
}

fn default_max_bytes() -> f64 {
    4.0 * 1024.0 * 1024.0 * 1024.0
}

/// Bytes of one CSV value in the estimate of a time history's size: a shortest round-trip f64
/// with its separator is at most 25 characters, typically about 20.
pub const BYTES_PER_VALUE: f64 = 20.0;

impl Default for Output {
    fn default() -> Self {
        Self {
            every: default_every(),
            max_bytes: default_max_bytes(),
            events: true,
        }
    }
}

impl Model {
    /// The JSON Schema (draft 2020-12) of the model file, generated from the records
    /// themselves: their fields, defaults, enumerations and doc comments. An editor given it
    /// checks and completes a model as it is written; validation ([`Model::validate`]) still
    /// has the last word on values.
    #[must_use]
    pub fn schema() -> serde_json::Value {
        serde_json::to_value(schemars::schema_for!(Model)).expect("a schema is always JSON")
    }

    /// The grid steps that `t_end / dt` asks for.
    #[must_use]
    pub fn step_estimate(&self) -> f64 {
        (self.solver.t_end / self.solver.dt).ceil()
    }

    /// The size of the time history (bytes) estimated before the run: rows times columns times
    /// [`BYTES_PER_VALUE`].
    #[must_use]
    pub fn output_estimate(&self) -> f64 {
        if self.output.every == 0 {
            return 0.0;
        }
        let rows = self.step_estimate() / self.output.every as f64 + 1.0;
        let columns = 1 + 3 * self.dofs.len() + 3 * self.meshes.len();
        rows * columns as f64 * BYTES_PER_VALUE
    }
}

/// The NaN or infinity that a JSON writer (Python's `json`, JavaScript's) put at `line` and
/// `column` (from 1) of `text`, where a number should be.
fn non_finite(text: &str, line: usize, column: usize) -> Option<&'static str> {
    let at = text.lines().nth(line.checked_sub(1)?)?;
    // The parser stops at the `-` of `-Infinity` or just after it.
    let from = column.saturating_sub(2);
    let rest: String = at.chars().skip(from).take(10).collect();
    let rest = rest.trim_start_matches(|c: char| c != '-' && !c.is_ascii_alphabetic());
    ["NaN", "-Infinity", "Infinity", "-inf", "inf"]
        .into_iter()
        .find(|t| rest.starts_with(t))
}

impl Model {
    /// Parses a model from JSON text; `source` names it in errors (a file path, say).
    ///
    /// # Errors
    /// [`LoadError::Parse`] with the field path of the first syntax or type error; the model
    /// is not validated (see [`Model::validate`]).
    pub fn from_json(text: &str, source: &str) -> Result<Self, LoadError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            // A syntax error between fields is a place in the text: its path is what the parser
            // had reached (`solver.?`), so it is given by line and column alone.
            let syntax = (inner.is_syntax() || inner.is_eof()) && path.contains('?');
            LoadError::Parse {
                source_name: source.to_owned(),
                path: if path == "." || syntax {
                    String::new()
                } else {
                    path
                },
                line: inner.line(),
                column: inner.column(),
                message: match non_finite(text, inner.line(), inner.column()) {
                    // A text, not a value: serde's "expected value" would not say why.
                    Some(token) => format!(
                        "expected a finite number, found {token}: JSON has no NaN or infinity \
                         (write a finite number){}",
                        if source.starts_with('<') {
                            String::new()
                        } else {
                            format!(" at line {} column {}", inner.line(), inner.column())
                        }
                    ),
                    None if syntax => format!("invalid JSON: {inner}"),
                    None => crate::error::with_suggestion(&inner.to_string()),
                },
            }
        })
    }

    /// Reads and parses a model file, without validating it (see [`Model::validate`]), so that
    /// a caller may override fields first. Files over [`MAX_MODEL_BYTES`] are refused before
    /// they are read.
    ///
    /// # Errors
    /// [`LoadError::Io`] when the file cannot be read, is too large or is not UTF-8;
    /// [`LoadError::Parse`].
    pub fn read(path: &Path) -> Result<Self, LoadError> {
        let source = path.display().to_string();
        let io = |message: String| LoadError::Io {
            source_name: source.clone(),
            message,
        };
        let size = std::fs::metadata(path)
            .map_err(|e| io(format!("cannot read the model: {e}")))?
            .len();
        if size > MAX_MODEL_BYTES {
            return Err(io(format!(
                "expected a model file of at most {} MiB, found {:.1} MiB",
                MAX_MODEL_BYTES >> 20,
                size as f64 / f64::from(1u32 << 20)
            )));
        }
        let bytes = std::fs::read(path).map_err(|e| io(format!("cannot read the model: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            io(format!(
                "expected UTF-8 JSON text, found an invalid byte at offset {}",
                e.utf8_error().valid_up_to()
            ))
        })?;
        Self::from_json(&text, &source)
    }

    /// Reads, parses and validates a model file.
    ///
    /// # Errors
    /// As [`Model::read`], or [`LoadError::Invalid`] with every problem found.
    pub fn from_path(path: &Path) -> Result<Self, LoadError> {
        Valid::read(path).map(Valid::into_model)
    }

    /// Every DOF's index by name, built once (the first of a repeated name wins; validation
    /// refuses repeats).
    #[must_use]
    pub fn dof_map(&self) -> HashMap<String, usize> {
        let mut map = HashMap::with_capacity(self.dofs.len());
        for (i, d) in self.dofs.iter().enumerate() {
            map.entry(d.name.clone()).or_insert(i);
        }
        map
    }

    /// The initial displacements and velocities, in DOF order, with the names resolved
    /// through `dof_map` ([`Model::dof_map`]).
    #[must_use]
    pub fn initial_state(&self, dof_map: &HashMap<String, usize>) -> (Vec<f64>, Vec<f64>) {
        let n = self.dofs.len();
        let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
        for init in &self.initial {
            if let Some(&i) = dof_map.get(&init.dof) {
                u[i] = init.u;
                v[i] = init.v;
            }
        }
        (u, v)
    }
}
