//! The element family of a validated model: each section of the file made into its kind of
//! element, with every name resolved once.

use std::collections::HashMap;

use nonlin::{Backlash, CubicSpring, Slider};

use crate::elements::{
    ClutchElement, Elements, FrictionElement, Kind, MeshElement, Periodic, Side, SpringElement,
};
use crate::{ContactLaw, DEFAULT_PRESLIP, GROUND, Issue, Model, Stage};

/// The elements of `model` (validated, its DOFs resolved in `dof_index`), kind by kind, with
/// the system's event and history counts.
///
/// # Errors
/// A mesh whose backlash law the validation let through but `nonlin` refuses.
pub(crate) fn elements(
    model: &Model,
    dof_index: &HashMap<String, usize>,
) -> Result<(Elements, usize, usize), Vec<Issue>> {
    let node = |name: &str| dof_index.get(name).copied();
    // Validation has resolved every DOF reference; ground maps to None.
    let dof = |name: &str| node(name).unwrap_or(usize::MAX);
    let end = |n: &str| if n == GROUND { None } else { node(n) };
    let springs: Vec<SpringElement> = model
        .springs
        .iter()
        .map(|s| {
            SpringElement::new(
                s.name.clone(),
                end(&s.from),
                end(&s.to),
                CubicSpring {
                    k: s.stiffness,
                    alpha: s.cubic,
                },
                s.damping,
            )
        })
        .collect();
    // A slider's bond between two nodes: the stiffness given (or the default's, for its
    // breakaway level and the step), critically damped for the nodes' effective inertia.
    let bond = |given: Option<f64>, breakaway: f64, (from, to): (&str, &str)| {
        let flex: f64 = [from, to]
            .iter()
            .filter_map(|n| end(n))
            .map(|i| 1.0 / model.dofs[i].inertia)
            .sum();
        let inertia = 1.0 / flex;
        let k = given.unwrap_or_else(|| {
            let level = breakaway.max(f64::MIN_POSITIVE);
            Slider::default_stiffness(level, DEFAULT_PRESLIP, inertia, model.solver.dt)
        });
        (k, Slider::critical_damping(k, inertia))
    };
    let mut meshes = Vec::with_capacity(model.meshes.len());
    for (i, m) in model.meshes.iter().enumerate() {
        let law = Backlash::new(0.5 * m.backlash, m.alpha).map_err(|e| {
            vec![Issue {
                path: format!("meshes[{i}]"),
                expected: "a valid backlash law".into(),
                found: e.to_string(),
            }]
        })?;
        let (driver, driven) = (dof(&m.driver), dof(&m.driven));
        let damping = match (m.contact_law, m.restitution) {
            // The damping ratio of an isolated impact of the two gears on the mesh
            // stiffness, through their effective mass along the line of action.
            (ContactLaw::Restitution, Some(e)) => {
                let inertia = |i: usize| model.dofs[i].inertia;
                let m_eff = 1.0
                    / (m.driver_radius.powi(2) / inertia(driver)
                        + m.driven_radius.powi(2) / inertia(driven));
                let zeta = nonlin::damping_ratio(e).unwrap_or(0.0);
                2.0 * zeta * (m.stiffness * m_eff).sqrt()
            }
            _ => m.damping,
        };
        let mut mesh = MeshElement::new(
            m.name.clone(),
            (driver, m.driver_radius),
            (driven, m.driven_radius),
            m.stiffness,
            damping,
            law,
        );
        mesh.no_tension = m.contact_law != ContactLaw::Gated;
        mesh.variation = m.stiffness_variation.as_ref().map(Periodic::new);
        mesh.error = m.transmission_error.as_ref().map(Periodic::new);
        mesh.restitution = m
            .restitution
            .filter(|_| m.contact_law == ContactLaw::Restitution);
        meshes.push(mesh);
    }
    let clutches = model
        .clutches
        .iter()
        .map(|c| {
            let side = |stages: &[Stage]| -> Side {
                stages
                    .iter()
                    .map(|s| (s.stiffness, s.until, s.hysteresis.unwrap_or(c.hysteresis)))
                    .collect()
            };
            let drive = side(&c.stages);
            let coast = c
                .coast_stages
                .as_deref()
                .map_or_else(|| drive.clone(), side);
            let most = drive.iter().chain(&coast).fold(0.0f64, |m, s| m.max(s.2));
            let bond = bond(c.stick_stiffness, most, (&c.from, &c.to));
            ClutchElement::new(
                c.name.clone(),
                (end(&c.from), end(&c.to)),
                [drive, coast],
                bond,
                c.damping,
            )
        })
        .collect();
    let frictions = model
        .frictions
        .iter()
        .map(|f| {
            let breakaway = f.breakaway.unwrap_or(f.torque);
            let (stiffness, damping) = bond(f.stick_stiffness, breakaway, (&f.from, &f.to));
            let slider = Slider {
                level: f.torque,
                breakaway,
                stiffness,
                damping,
            };
            FrictionElement::new(f.name.clone(), end(&f.from), end(&f.to), slider, f.viscous)
        })
        .collect();
    let (mut events, mut history) = (0, 0);
    let elements = Elements {
        springs: Kind::new(springs, &mut events, &mut history),
        meshes: Kind::new(meshes, &mut events, &mut history),
        clutches: Kind::new(clutches, &mut events, &mut history),
        frictions: Kind::new(frictions, &mut events, &mut history),
    };
    Ok((elements, events, history))
}
