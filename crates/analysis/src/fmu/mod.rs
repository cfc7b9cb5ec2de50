//! A model as a Functional Mock-up Unit for co-simulation (FMI 2.0 and 3.0): its variables
//! ([`variables`]: one table that the packager writes into `modelDescription.xml` and the FMU's
//! library reads back from the model at instantiation, so that both agree on every value
//! reference), its model description ([`description`]) and the FMU file ([`package`]).
//!
//! Variables, in value-reference order from 1:
//! - outputs: every DOF's `<dof>.u`, `<dof>.v`, `<dof>.a`, every element's time-history
//!   columns (`<mesh>.delta`, `<mesh>.contact`, `<mesh>.force`) and every mesh's impact count
//!   `<mesh>.impacts`, or those named by `--output`;
//! - inputs: `<dof>.load` (N m) for each DOF given by `--input`, added to the DOF's loads from
//!   the file;
//! - parameters: the model's numbers by their model-file path (`meshes[0].backlash`), fixed
//!   (set before or during initialisation).

mod description;
mod variables;

use crate::Failure;
use drivetrain::{Drivetrain, Valid};
use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use description::description;
pub use variables::{Causality, Source, Total, Variable, variables};

/// The FMI version of an FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Version {
    /// FMI 2.0 co-simulation.
    #[serde(rename = "2.0")]
    Fmi2,
    /// FMI 3.0 co-simulation.
    #[serde(rename = "3.0")]
    Fmi3,
}

impl Version {
    /// The platform folder of the binary under `binaries/`.
    #[must_use]
    pub fn platform(self) -> &'static str {
        match self {
            Self::Fmi2 => "linux64",
            Self::Fmi3 => "x86_64-linux",
        }
    }
}

/// What an FMU of a model exposes beyond its outputs: written by the packager into
/// `resources/fmu.json` beside the model.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interface {
    /// DOFs with an input load `<dof>.load`.
    pub inputs: Vec<String>,
    /// The outputs exposed, by name; empty exposes them all.
    pub outputs: Vec<String>,
}

/// A model made ready to be an FMU: validated, its variables laid out, and the token that ties
/// a model description to it. The packager and the FMU's library both make it from the model
/// and the interface, so that they agree on every value reference and on the token.
#[derive(Clone, Debug)]
pub struct Unit {
    /// The variables, in value-reference order from 1.
    pub variables: Vec<Variable>,
    /// The model as JSON, from which parameters make variants.
    pub json: Value,
    /// The GUID (FMI 2) or instantiation token (FMI 3) of its model description ([`token`]).
    pub token: String,
}

impl Unit {
    /// The unit of `model` with `interface`.
    ///
    /// # Errors
    /// [`Failure::Model`] with the model's validation issues, [`Failure::Field`] for adaptive
    /// steps (an FMU steps on the model's grid), or
    /// an interface the model does not have.
    pub fn new(model: &Valid, interface: &Interface) -> Result<Self, Failure> {
        let system = Drivetrain::of(model).map_err(|issues| drivetrain::LoadError::Invalid {
            source_name: model.name.clone(),
            issues,
        })?;
        if model.solver.adaptive.is_some() {
            return Err(Failure::Field {
                model: model.name.clone(),
                field: "solver.adaptive".into(),
                expected: "none in an FMU (its communication steps are taken on the grid of \
                           solver.dt); remove it to package the model"
                    .into(),
            });
        }
        let variables = variables(model, &system, interface)?;
        let json = serde_json::to_value(model.model()).expect("a model is always JSON");
        let token = token(&json.to_string(), interface);
        Ok(Self {
            variables,
            json,
            token,
        })
    }
}

/// A token that ties a model description to its model: a hash of the model's JSON and the
/// interface, shaped as a GUID (FNV-1a, 128 bits from two 64-bit lanes).
#[must_use]
pub fn token(model_json: &str, interface: &Interface) -> String {
    let text = format!(
        "{model_json}\n{}",
        serde_json::to_string(interface).unwrap_or_default()
    );
    let fnv = |seed: u64| {
        text.bytes().fold(seed, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// A C identifier from a model's name, for the model identifier (the binary's file name).
#[must_use]
pub fn identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !id.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        id.insert(0, '_');
    }
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_token_changes_with_the_model_and_the_interface() {
        let i = Interface::default();
        let a = token("{\"a\":1}", &i);
        assert_eq!(a.len(), 38);
        assert_ne!(a, token("{\"a\":2}", &i));
        let j = Interface {
            inputs: vec!["d0".into()],
            outputs: vec![],
        };
        assert_ne!(a, token("{\"a\":1}", &j));
        assert_eq!(identifier("ip b1mm"), "ip_b1mm");
        assert_eq!(identifier("2gear"), "_2gear");
    }
}
