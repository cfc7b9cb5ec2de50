//! What each element kind's model-file record declares of itself ([`Record`]): its section of
//! the file, its rules, the element it assembles into and its numbers; and what an element is
//! assembled from ([`Assembly`]).

use std::collections::HashMap;

use nonlin::Slider;

use super::Element;
use crate::model::parameters::Gather;
use crate::validate::{Checker, Dofs};
use crate::{DEFAULT_PRESLIP, GROUND, Issue, Model};

/// An element kind's record in the model file.
pub(crate) trait Record {
    /// The element the record assembles into.
    type Element: Element;

    /// The record's section of the model file (`springs`).
    const SECTION: &'static str;

    /// The record's name, unique across the model.
    fn name(&self) -> &str;

    /// Pushes to `c` every rule that record `i` of its section breaks, beyond its name.
    fn check(&self, i: usize, c: &mut Checker, dofs: &Dofs<'_>);

    /// The element of record `i` (validated), its nodes resolved by `at`.
    ///
    /// # Errors
    /// An issue that only the element's own law can find (a backlash law `nonlin` refuses).
    fn element(&self, i: usize, at: &Assembly<'_>) -> Result<Self::Element, Issue>;

    /// Every number of the record, with its unit and what it is, into `p` (the record's path).
    fn parameters(&self, p: &mut Gather<'_>);
}

/// What a validated model's elements are assembled from: the model, with its DOF names
/// resolved once.
pub(crate) struct Assembly<'a> {
    /// The model.
    pub model: &'a Model,
    /// Each DOF's index by name.
    pub dof_index: &'a HashMap<String, usize>,
}

impl Assembly<'_> {
    /// The index of the DOF `name` (validation has resolved every DOF reference).
    pub fn dof(&self, name: &str) -> usize {
        self.dof_index.get(name).copied().unwrap_or(usize::MAX)
    }

    /// The index of the node `name`, `None` for ground.
    pub fn end(&self, name: &str) -> Option<usize> {
        if name == GROUND {
            None
        } else {
            self.dof_index.get(name).copied()
        }
    }

    /// A slider's bond between two nodes: the stiffness given (or the default's, for its
    /// breakaway level and the step), critically damped for the nodes' effective inertia.
    pub fn bond(&self, given: Option<f64>, breakaway: f64, (from, to): (&str, &str)) -> (f64, f64) {
        let flex: f64 = [from, to]
            .iter()
            .filter_map(|n| self.end(n))
            .map(|i| 1.0 / self.model.dofs[i].inertia)
            .sum();
        let inertia = 1.0 / flex;
        let k = given.unwrap_or_else(|| {
            let level = breakaway.max(f64::MIN_POSITIVE);
            Slider::default_stiffness(level, DEFAULT_PRESLIP, inertia, self.model.solver.dt)
        });
        (k, Slider::critical_damping(k, inertia))
    }

    /// The elements of one section of records.
    ///
    /// # Errors
    /// Every issue the records' own laws find.
    pub fn elements<R: Record>(&self, records: &[R]) -> Result<Vec<R::Element>, Vec<Issue>> {
        let mut issues = Vec::new();
        let elements: Vec<R::Element> = records
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.element(i, self).map_err(|e| issues.push(e)).ok())
            .collect();
        if issues.is_empty() {
            Ok(elements)
        } else {
            Err(issues)
        }
    }
}
