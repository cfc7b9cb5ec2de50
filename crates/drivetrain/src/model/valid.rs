//! A model that has passed validation: what assembly and the analyses take.

use std::collections::HashMap;
use std::ops::Deref;
use std::path::Path;

use super::Model;
use crate::LoadError;

/// A model that keeps every rule of the format ([`Model::validate`]), with its DOF names
/// resolved once. Only validation makes one, so that assembly
/// ([`crate::Drivetrain::of`], [`crate::Simulation::of`]) and the analyses that take one never
/// validate it again. A variant with other numbers (a sweep's point, a frequency's run) is a
/// new model, validated as it is made.
#[derive(Clone, Debug, PartialEq)]
pub struct Valid {
    model: Model,
    dof_index: HashMap<String, usize>,
}

impl Valid {
    /// Validates `model`, named `source` (its file) in the error.
    ///
    /// # Errors
    /// [`LoadError::Invalid`] with every issue found, each with its field path.
    pub fn new(model: Model, source: &str) -> Result<Self, LoadError> {
        let dof_index = model.dof_map();
        model
            .validate_with(&dof_index)
            .map_err(|issues| LoadError::Invalid {
                source_name: source.to_owned(),
                issues,
            })?;
        Ok(Self { model, dof_index })
    }

    /// Reads, parses and validates a model file.
    ///
    /// # Errors
    /// As [`Model::read`], or [`LoadError::Invalid`] with every issue found.
    pub fn read(path: &Path) -> Result<Self, LoadError> {
        Self::new(Model::read(path)?, &path.display().to_string())
    }

    /// The model.
    #[must_use]
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The model, given up (to be changed, and validated again as a new model).
    #[must_use]
    pub fn into_model(self) -> Model {
        self.model
    }

    /// Every DOF's index by name.
    #[must_use]
    pub fn dof_index(&self) -> &HashMap<String, usize> {
        &self.dof_index
    }
}

impl Deref for Valid {
    type Target = Model;

    fn deref(&self) -> &Model {
        &self.model
    }
}
