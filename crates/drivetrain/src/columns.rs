//! The columns of the files a run writes, with their units: the one definition that the
//! writers, the plots and the reports share.

/// One quantity of a DOF or an element in the time history: the column `<owner>.<name>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantity {
    /// The column's suffix after the owner's name.
    pub name: &'static str,
    /// Its unit, as axis labels print it.
    pub unit: &'static str,
    /// Whether its values are integers (a contact state), written without a decimal point.
    pub integer: bool,
}

impl Quantity {
    /// A real-valued quantity.
    #[must_use]
    pub const fn real(name: &'static str, unit: &'static str) -> Self {
        Self {
            name,
            unit,
            integer: false,
        }
    }

    /// An integer-valued quantity.
    #[must_use]
    pub const fn integer(name: &'static str, unit: &'static str) -> Self {
        Self {
            name,
            unit,
            integer: true,
        }
    }
}

/// The time column.
pub const TIME: Quantity = Quantity::real("t", "s");

/// Every DOF's columns: displacement, velocity, acceleration.
pub const DOF: [Quantity; 3] = [
    Quantity::real("u", "rad or m"),
    Quantity::real("v", "rad/s or m/s"),
    Quantity::real("a", "rad/s^2 or m/s^2"),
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

/// The unit of a column of a time history or an energy account by its header (`gear.u`,
/// `mesh.contact`, `kinetic`, `t`), if it is one of those this crate writes.
#[must_use]
pub fn unit(column: &str) -> Option<&'static str> {
    let suffix = column.rsplit('.').next().unwrap_or(column);
    let owned = column.contains('.');
    let found = if owned {
        DOF.iter()
            .chain(&MESH_TE)
            .chain(&FRICTION)
            .chain(&CLUTCH)
            .find(|q| q.name == suffix)
    } else {
        std::iter::once(&TIME)
            .chain(&ENERGY)
            .find(|q| q.name == suffix)
    };
    found.map(|q| q.unit)
}

/// The owner of a column (`gear` of `gear.u`) if the column is `quantity`'s.
#[must_use]
pub fn owner<'a>(column: &'a str, quantity: &Quantity) -> Option<&'a str> {
    column
        .strip_suffix(quantity.name)
        .and_then(|c| c.strip_suffix('.'))
}
