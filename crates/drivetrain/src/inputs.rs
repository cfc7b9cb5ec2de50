//! The loads a front end sets on a drivetrain between steps (a co-simulation's inputs, a
//! controller's torque), added to the model's loads or in their place, and kept in a run's
//! saved state.

use crate::{Drivetrain, SnapshotError};

/// The loads a front end set on a drivetrain between steps: the value per DOF (`None` until
/// one is set) and, per DOF, whether it replaces the model's loads there.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Inputs {
    values: Option<Vec<f64>>,
    replaced: Vec<bool>,
}

impl Drivetrain {
    /// Sets an external load on `dof` (N m or N), added to the model's loads from the next
    /// step on and held until set again (a co-simulation input).
    ///
    /// # Panics
    /// If `dof` is not a DOF index.
    pub fn set_input(&mut self, dof: usize, value: f64) {
        let n = self.inertia.len();
        self.inputs.get_or_insert_with(|| vec![0.0; n])[dof] = value;
    }

    /// The loads set from outside so far ([`Drivetrain::set_input`],
    /// [`Drivetrain::replace_loads`]): part of a run's saved state.
    #[must_use]
    pub fn inputs(&self) -> Inputs {
        Inputs {
            values: self.inputs.clone(),
            replaced: self.replaced.clone(),
        }
    }

    /// Sets the loads from outside back to `inputs` (of [`Drivetrain::inputs`] on a system of
    /// the same DOFs).
    ///
    /// # Errors
    /// Inputs of another number of DOFs.
    pub fn set_inputs(&mut self, inputs: &Inputs) -> Result<(), SnapshotError> {
        let n = self.inertia.len();
        let fits = inputs.values.as_ref().is_none_or(|v| v.len() == n)
            && (inputs.replaced.is_empty() || inputs.replaced.len() == n);
        if !fits {
            return Err(SnapshotError::Mismatch {
                why: format!("its inputs are for other than this model's {n} DOFs"),
            });
        }
        self.inputs.clone_from(&inputs.values);
        self.replaced.clone_from(&inputs.replaced);
        self.steady = self.steady_loads();
        Ok(())
    }

    /// Sets the whole external load on `dof` (N m or N) from the next step on: the model's
    /// loads on that DOF are dropped for good, and `value` is held until set again.
    ///
    /// # Panics
    /// If `dof` is not a DOF index.
    pub fn replace_loads(&mut self, dof: usize, value: f64) {
        self.set_input(dof, value);
        let n = self.inertia.len();
        self.replaced.resize(n, false);
        self.replaced[dof] = true;
        self.steady = self.steady_loads();
    }
}
