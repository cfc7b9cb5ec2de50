//! The columns of the files a run writes, with their units: the one definition that the
//! writers, the plots and the reports share.

use crate::{GROUND, Model, Motion};

/// One quantity of a DOF or an element in the time history: the column `<owner>.<name>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantity {
    /// The column's suffix after the owner's name.
    pub name: &'static str,
    /// Its unit, as axis labels print it, where its owner turns (or wherever it is).
    pub unit: &'static str,
    /// Its unit where its owner slides ([`Motion::Translation`]).
    pub sliding: &'static str,
    /// Whether its values are integers (a contact state), written without a decimal point.
    pub integer: bool,
}

impl Quantity {
    /// A real-valued quantity, in one unit however its owner moves.
    #[must_use]
    pub const fn real(name: &'static str, unit: &'static str) -> Self {
        Self::moving(name, unit, unit)
    }

    /// A real-valued quantity in `turning` units on a DOF that turns, in `sliding` units on
    /// one that slides.
    #[must_use]
    pub const fn moving(name: &'static str, turning: &'static str, sliding: &'static str) -> Self {
        Self {
            name,
            unit: turning,
            sliding,
            integer: false,
        }
    }

    /// An integer-valued quantity.
    #[must_use]
    pub const fn integer(name: &'static str, unit: &'static str) -> Self {
        Self {
            name,
            unit,
            sliding: unit,
            integer: true,
        }
    }

    /// Its unit on an owner that moves as `motion`.
    #[must_use]
    pub const fn unit_in(&self, motion: Motion) -> &'static str {
        match motion {
            Motion::Rotation => self.unit,
            Motion::Translation => self.sliding,
        }
    }
}

/// The time column.
pub const TIME: Quantity = Quantity::real("t", "s");

/// Every DOF's columns: displacement, velocity, acceleration.
pub const DOF: [Quantity; 3] = [
    Quantity::moving("u", "rad", "m"),
    Quantity::moving("v", "rad/s", "m/s"),
    Quantity::moving("a", "rad/s^2", "m/s^2"),
];

pub use crate::elements::{CLUTCH, FRICTION, MESH, MESH_TE, SPRING};

/// A DOF's displacement column (`<dof>.u`).
pub const DISPLACEMENT: Quantity = DOF[0];
/// A mesh's deflection column (`<mesh>.delta`).
pub const DELTA: Quantity = MESH[0];
/// A mesh's contact-state column (`<mesh>.contact`).
pub const CONTACT: Quantity = MESH[1];
/// A mesh's force column (`<mesh>.force`).
pub const FORCE: Quantity = MESH[2];
/// A spring-damper's torque column (`<spring>.torque`).
pub const TORQUE: Quantity = SPRING[0];

/// The energy account's columns after `t` (J).
pub const ENERGY: [Quantity; 5] = [
    Quantity::real("kinetic", "J"),
    Quantity::real("elastic", "J"),
    Quantity::real("dissipated", "J"),
    Quantity::real("external_work", "J"),
    Quantity::real("residual", "J"),
];

/// The header of a column: `<owner>.<quantity>`.
#[must_use]
pub fn header(owner: &str, q: &Quantity) -> String {
    format!("{owner}.{}", q.name)
}

/// The quantity of a column of a time history or an energy account by its header (`gear.u`,
/// `mesh.contact`, `kinetic`, `t`), if it is one of those this crate writes.
fn quantity(column: &str) -> Option<&'static Quantity> {
    let suffix = column.rsplit('.').next().unwrap_or(column);
    if column.contains('.') {
        DOF.iter()
            .chain(&MESH_TE)
            .chain(&FRICTION)
            .chain(&CLUTCH)
            .find(|q| q.name == suffix)
    } else {
        std::iter::once(&TIME)
            .chain(&ENERGY)
            .find(|q| q.name == suffix)
    }
}

/// The unit of a column of a time history or an energy account by its header (`gear.u`,
/// `mesh.contact`, `kinetic`, `t`), if it is one of those this crate writes, its owner taken
/// to turn (see [`unit_in`] for a model's own units).
#[must_use]
pub fn unit(column: &str) -> Option<&'static str> {
    quantity(column).map(|q| q.unit)
}

/// The unit of a column of `model`'s time history: as [`unit`], in m, m/s, m/s^2 and N on a
/// DOF that slides and on the springs and frictions between such DOFs.
#[must_use]
pub fn unit_in(model: &Model, column: &str) -> Option<&'static str> {
    let q = quantity(column)?;
    let owner = column.rsplit_once('.').map_or("", |(owner, _)| owner);
    Some(q.unit_in(motion_of(model, owner)))
}

/// How the owner of a column moves: a DOF's own motion; an element's, that of the DOFs it
/// joins (validation makes them agree); rotation for a mesh (its columns do not depend on it)
/// and for what is not in the model.
fn motion_of(model: &Model, owner: &str) -> Motion {
    let spring = || model.springs.iter().find(|s| s.name == owner);
    let friction = || model.frictions.iter().find(|f| f.name == owner);
    dof_motion(model, owner)
        .or_else(|| spring().and_then(|s| joined(model, &s.from, &s.to)))
        .or_else(|| friction().and_then(|f| joined(model, &f.from, &f.to)))
        .unwrap_or_default()
}

/// How the record that a model path is in moves (`dofs[1].inertia`, `springs[0].stiffness`,
/// `loads[2].signal.value`): as [`unit_in`] takes its owner's, rotation where that does not
/// apply.
#[must_use]
pub fn motion_at(model: &Model, path: &str) -> Motion {
    let Some((section, rest)) = path.split_once('[') else {
        return Motion::Rotation;
    };
    let Some(i) = rest.split(']').next().and_then(|i| i.parse::<usize>().ok()) else {
        return Motion::Rotation;
    };
    let found = match section {
        "dofs" => model.dofs.get(i).map(|d| d.motion),
        "springs" => model
            .springs
            .get(i)
            .and_then(|s| joined(model, &s.from, &s.to)),
        "frictions" => model
            .frictions
            .get(i)
            .and_then(|f| joined(model, &f.from, &f.to)),
        "clutches" => model
            .clutches
            .get(i)
            .and_then(|c| joined(model, &c.from, &c.to)),
        "loads" => model.loads.get(i).and_then(|l| dof_motion(model, &l.dof)),
        "initial" => model.initial.get(i).and_then(|v| dof_motion(model, &v.dof)),
        _ => None,
    };
    found.unwrap_or_default()
}

fn dof_motion(model: &Model, name: &str) -> Option<Motion> {
    model.dofs.iter().find(|d| d.name == name).map(|d| d.motion)
}

/// The motion of the DOFs an element joins, read from the one that is not ground.
fn joined(model: &Model, from: &str, to: &str) -> Option<Motion> {
    dof_motion(model, if from == GROUND { to } else { from })
}

/// The owner of a column (`gear` of `gear.u`) if the column is `quantity`'s.
#[must_use]
pub fn owner<'a>(column: &'a str, quantity: &Quantity) -> Option<&'a str> {
    column
        .strip_suffix(quantity.name)
        .and_then(|c| c.strip_suffix('.'))
}
