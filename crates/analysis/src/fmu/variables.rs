//! The FMU's variables of a model: its outputs, inputs and parameters with their value
//! references, units and where each value lives.

use crate::Failure;
use drivetrain::columns::{self, Quantity};
use drivetrain::{Drivetrain, Model};

use super::Interface;
use crate::study::ParamPath;

/// Who a variable is to the importer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Computed by the FMU.
    Output,
    /// Set by the importer, held over each communication step.
    Input,
    /// A model number, set before or during initialisation.
    Parameter,
}

/// Where a variable's value lives.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Quantity `q` (0 u, 1 v, 2 a) of DOF `dof`.
    Dof {
        /// The DOF's index.
        dof: usize,
        /// 0 displacement, 1 velocity, 2 acceleration.
        q: usize,
    },
    /// Element column `column` of [`Drivetrain::element_values`].
    Element(usize),
    /// The reaction torque of drive `drive` ([`Drivetrain::drive_torques`]).
    Drive(usize),
    /// A running total of mesh `mesh`'s impact report.
    Report {
        /// The mesh's index.
        mesh: usize,
        /// Which total.
        total: Total,
    },
    /// The input load on DOF `dof`.
    Input(usize),
    /// The model number at this path.
    Parameter(ParamPath),
}

/// A running total of a mesh's impact report, as an FMU output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Total {
    /// Entries into contact so far.
    Impacts,
    /// Impacts onto the back flank so far: the clunks of tip-outs.
    BackImpacts,
    /// `delta'` at the latest impact (m/s).
    LastImpactVelocity,
    /// `sum 1/2 m_eff delta'^2` over the impacts so far (J).
    ImpactEnergy,
}

impl Total {
    /// Every total, in the order of the outputs.
    pub const ALL: [Self; 4] = [
        Self::Impacts,
        Self::BackImpacts,
        Self::LastImpactVelocity,
        Self::ImpactEnergy,
    ];

    /// The output's name after the mesh's, its unit, whether it counts, and what it is.
    #[must_use]
    pub fn describe(self) -> (&'static str, Option<&'static str>, bool, &'static str) {
        match self {
            Self::Impacts => ("impacts", None, true, "entries into contact so far"),
            Self::BackImpacts => (
                "back_impacts",
                None,
                true,
                "impacts onto the back flank so far",
            ),
            Self::LastImpactVelocity => (
                "last_impact_velocity",
                Some("m/s"),
                false,
                "relative velocity at the latest impact",
            ),
            Self::ImpactEnergy => (
                "impact_energy",
                Some("J"),
                false,
                "relative kinetic energy brought into contact so far",
            ),
        }
    }

    /// Its value in `summary`.
    #[must_use]
    pub fn of(self, summary: &drivetrain::MeshSummary) -> f64 {
        match self {
            Self::Impacts => summary.impacts as f64,
            Self::BackImpacts => summary.back_impacts as f64,
            Self::LastImpactVelocity => summary.last_impact_velocity,
            Self::ImpactEnergy => summary.impact_energy,
        }
    }
}

/// One variable of the FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name: the CSV's column name, `<dof>.load`, or the model-file path.
    pub name: String,
    /// Its value reference.
    pub reference: u32,
    /// Who sets it.
    pub causality: Causality,
    /// Whether it is an integer (a contact state, a count).
    pub integer: bool,
    /// Its unit (FMI unit name), if it has one.
    pub unit: Option<&'static str>,
    /// What it is.
    pub description: String,
    /// Its value in the model file (parameters) or at rest (inputs).
    pub start: Option<f64>,
    /// Where its value lives.
    pub source: Source,
    /// A parameter that may change between communication steps
    /// ([`drivetrain::Parameter::tunable`]); every other parameter is fixed.
    pub tunable: bool,
}

/// The FMI unit of a time-history quantity. DOFs are rotational (a translational DOF's
/// numbers are in m, m/s, m/s^2 under the same names).
fn unit_of(q: &Quantity) -> Option<&'static str> {
    Some(match q.name {
        "u" => "rad",
        "v" => "rad/s",
        "a" => "rad/s2",
        "delta" | "transmission_error" => "m",
        "angle" => "rad",
        "force" => "N",
        "torque" => "N.m",
        _ => return None,
    })
}

/// The FMU's variables for `model` (validated and assembled as `system`) and `interface`.
///
/// # Errors
/// A message naming an input DOF or an output that the model does not have.
pub fn variables(
    model: &Model,
    system: &Drivetrain,
    interface: &Interface,
) -> Result<Vec<Variable>, Failure> {
    let mut all = outputs(model, system, &interface.outputs)?;
    for dof in &interface.inputs {
        let Some(i) = system.dof_names().iter().position(|d| d == dof) else {
            return Err(Failure::flag(
                "--input",
                dof,
                format!(
                    "one of the model's DOFs ({})",
                    system.dof_names().join(", ")
                ),
            ));
        };
        if all.iter().any(|v| v.source == Source::Input(i)) {
            return Err(Failure::flag("--input", dof, "each DOF once, not twice"));
        }
        all.push(Variable {
            name: format!("{dof}.load"),
            reference: 0,
            causality: Causality::Input,
            integer: false,
            unit: Some("N.m"),
            description: format!("external load on {dof}, added to the file's"),
            start: Some(0.0),
            source: Source::Input(i),
            tunable: false,
        });
    }
    for p in model.parameters() {
        let parsed: ParamPath = p.path.parse().expect("the parameter paths are well formed");
        all.push(Variable {
            name: p.path,
            reference: 0,
            causality: Causality::Parameter,
            integer: false,
            unit: Some(p.unit),
            description: p.description.to_owned(),
            start: Some(p.value),
            source: Source::Parameter(parsed),
            tunable: p.tunable,
        });
    }
    for (k, v) in all.iter_mut().enumerate() {
        v.reference = u32::try_from(k + 1).map_err(|_| Failure::Field {
            model: model.name.clone(),
            field: "variables".into(),
            expected: format!("at most {} variables in an FMU", u32::MAX),
        })?;
    }
    Ok(all)
}

/// The outputs: every DOF's `u`, `v`, `a`, every element's columns, every drive's reaction
/// torque and every mesh's report totals; only those named in `chosen`, when it names any.
fn outputs(
    model: &Model,
    system: &Drivetrain,
    chosen: &[String],
) -> Result<Vec<Variable>, Failure> {
    let output = |name: String, integer, unit, description, source| Variable {
        name,
        reference: 0,
        causality: Causality::Output,
        integer,
        unit,
        description,
        start: None,
        source,
        tunable: false,
    };
    let mut outputs = Vec::new();
    for (i, dof) in system.dof_names().iter().enumerate() {
        for (q, quantity) in columns::DOF.iter().enumerate() {
            let what = format!("{} of {dof}", ["angle", "speed", "acceleration"][q]);
            let name = columns::header(dof, quantity);
            outputs.push(output(
                name,
                false,
                unit_of(quantity),
                what,
                Source::Dof { dof: i, q },
            ));
        }
    }
    for (column, (name, quantity)) in system.element_columns().into_iter().enumerate() {
        let what = format!("{} ({})", quantity.name, quantity.unit);
        let source = Source::Element(column);
        outputs.push(output(
            name,
            quantity.integer,
            unit_of(&quantity),
            what,
            source,
        ));
    }
    for (d, name) in system.drive_names().iter().enumerate() {
        outputs.push(output(
            format!("{name}.torque"),
            false,
            Some("N.m"),
            format!("the torque drive {name} takes to hold its motion (N m)"),
            Source::Drive(d),
        ));
    }
    for (m, mesh) in model.meshes.iter().enumerate() {
        for total in Total::ALL {
            let (name, unit, integer, what) = total.describe();
            let source = Source::Report { mesh: m, total };
            outputs.push(output(
                format!("{}.{name}", mesh.name),
                integer,
                unit,
                what.to_owned(),
                source,
            ));
        }
    }
    if let Some(name) = chosen
        .iter()
        .find(|n| !outputs.iter().any(|v| &v.name == *n))
    {
        let names: Vec<&str> = outputs.iter().map(|v| v.name.as_str()).collect();
        return Err(Failure::flag(
            "--output",
            name,
            format!("one of the model's outputs ({})", names.join(", ")),
        ));
    }
    if !chosen.is_empty() {
        outputs.retain(|v| chosen.contains(&v.name));
    }
    Ok(outputs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> (Model, Drivetrain) {
        let model = drivetrain::examples::chain(2, 1e-4, 1e-2);
        let system = Drivetrain::new(&model).expect("valid");
        (model, system)
    }

    #[test]
    fn references_are_unique_and_every_output_is_a_column() {
        let (model, system) = pair();
        let interface = Interface {
            inputs: vec!["d0".into()],
            outputs: vec![],
        };
        let vars = variables(&model, &system, &interface).unwrap();
        let mut refs: Vec<u32> = vars.iter().map(|v| v.reference).collect();
        refs.dedup();
        assert_eq!(refs.len(), vars.len());
        assert!(vars.iter().any(|v| v.name == "d0.load"));
        let outputs = vars
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .count();
        // u, v, a per DOF, the element columns and the report's totals per mesh
        assert!(system.drive_names().is_empty());
        let expected =
            3 * 2 + system.element_columns().len() + Total::ALL.len() * model.meshes.len();
        assert_eq!(outputs, expected);
        let bad = Interface {
            inputs: vec!["flywheel".into()],
            outputs: vec![],
        };
        let e = variables(&model, &system, &bad).unwrap_err().to_string();
        assert!(e.starts_with("--input flywheel: expected one of"), "{e}");
    }

    /// A drive's reaction torque is an output, in N m, after the element columns.
    #[test]
    fn a_drive_is_an_output_of_its_reaction_torque() {
        let (mut model, _) = pair();
        model.drives.push(drivetrain::Drive {
            name: "dyno".into(),
            dof: model.dofs[0].name.clone(),
            speed: drivetrain::Speed::Constant { rpm: 1000.0 },
            irregularity: Vec::new(),
        });
        model.loads.retain(|l| l.dof != model.dofs[0].name);
        model.initial.retain(|i| i.dof != model.dofs[0].name);
        let system = Drivetrain::new(&model).expect("valid");
        let interface = Interface {
            inputs: vec![],
            outputs: vec![],
        };
        let vars = variables(&model, &system, &interface).unwrap();
        let dyno = vars
            .iter()
            .find(|v| v.name == "dyno.torque")
            .expect("an output");
        assert_eq!(
            (dyno.causality, dyno.unit, &dyno.source),
            (Causality::Output, Some("N.m"), &Source::Drive(0))
        );
    }
}
