//! The CSV files `clunk plot` reads, and the units their columns are labelled with.

use std::path::Path;

use analysis::Failure;
use analysis::study::Metric;
use drivetrain::{Model, Motion, columns};

use crate::Error;

/// A CSV file opened, with its header read: the reader at the first row, and the names.
pub fn open(path: &Path) -> Result<(csv::Reader<std::fs::File>, Vec<String>), Error> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| unreadable(path, format!("cannot read it: {e}")))?;
    let names = r
        .headers()
        .map_err(|e| unreadable(path, e.to_string()))?
        .iter()
        .map(str::to_owned)
        .collect();
    Ok((r, names))
}

/// What is wrong with the CSV file `path`.
pub fn unreadable(path: &Path, why: String) -> Error {
    Error::Content {
        flag: None,
        path: path.to_path_buf(),
        why,
    }
}

/// A CSV file's columns by name, as numbers (`NaN` where a cell is empty or text).
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
    /// The model that wrote it (`--model`), for its own units; without it a DOF is taken to
    /// turn.
    model: Option<Model>,
}

impl Table {
    /// A table of `columns` named `names`, every DOF taken to turn.
    pub fn new(names: Vec<String>, columns: Vec<Vec<f64>>) -> Self {
        Self {
            names,
            columns,
            model: None,
        }
    }

    /// Reads a CSV file clunk wrote: its header and its cells as numbers.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let (mut r, names) = open(path)?;
        let mut columns = vec![Vec::new(); names.len()];
        for (line, record) in r.records().enumerate() {
            let record = record.map_err(|e| unreadable(path, format!("row {}: {e}", line + 1)))?;
            for (c, cell) in columns.iter_mut().zip(record.iter()) {
                c.push(cell.parse().unwrap_or(f64::NAN));
            }
        }
        if columns.first().is_none_or(Vec::is_empty) {
            return Err(unreadable(
                path,
                "expected a header and at least one row".into(),
            ));
        }
        Ok(Self::new(names, columns))
    }

    /// The rows with `t0 <= t <= t1` alone.
    pub fn window(&mut self, t0: f64, t1: f64, path: &Path, text: &str) -> Result<(), Error> {
        let t = self.require("t", path)?.to_vec();
        let keep: Vec<bool> = t.iter().map(|t| (t0..=t1).contains(t)).collect();
        if !keep.iter().any(|k| *k) {
            let (first, last) = (t[0], t[t.len() - 1]);
            return Err(Failure::flag(
                "--window",
                text,
                format!(
                    "T0:T1 (s) overlapping the rows of {}, which span t = {first} to {last} s",
                    path.display()
                ),
            )
            .into());
        }
        for c in &mut self.columns {
            let mut k = keep.iter();
            c.retain(|_| *k.next().unwrap_or(&false));
        }
        Ok(())
    }

    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i][..])
    }

    pub fn require(&self, name: &str, path: &Path) -> Result<&[f64], Error> {
        self.get(name).ok_or_else(|| Error::Content {
            flag: None,
            path: path.to_path_buf(),
            why: format!("expected a column {name:?}, found {:?}", self.names),
        })
    }

    /// The columns of a quantity (`<owner>.u`, `<owner>.delta`, ...), in file order.
    pub fn ending(&self, quantity: &columns::Quantity) -> Vec<&str> {
        self.names
            .iter()
            .filter(|n| columns::owner(n, quantity).is_some())
            .map(String::as_str)
            .collect()
    }

    /// Labels the columns in the units of `model` (`--model`), after checking that it holds
    /// every DOF the file has columns of.
    pub fn units_of(&mut self, model_path: &Path, path: &Path) -> Result<(), Error> {
        let model = drivetrain::Valid::read(model_path)?.into_model();
        let dofs: Vec<&str> = self
            .ending(&columns::DISPLACEMENT)
            .into_iter()
            .filter_map(|c| columns::owner(c, &columns::DISPLACEMENT))
            .collect();
        if let Some(missing) = dofs
            .iter()
            .find(|d| !model.dofs.iter().any(|m| m.name == **d))
        {
            return Err(Failure::flag(
                "--model",
                model_path.display(),
                format!(
                    "the model that wrote {}, with a DOF {missing:?} as its columns have",
                    path.display()
                ),
            )
            .into());
        }
        self.model = Some(model);
        Ok(())
    }

    /// The axis description of a model number by its path ([`describe_param`]).
    pub fn describe_param(&self, path: &str) -> String {
        describe_param(path, self.model.as_ref())
    }

    /// The axis description of a column, with its unit: the model's (`--model`) or, without
    /// one, a turning DOF's.
    pub fn describe(&self, column: &str) -> String {
        let unit = match &self.model {
            Some(model) => columns::unit_in(model, column),
            None => columns::unit(column),
        };
        let unit = unit.unwrap_or_else(|| match column {
            "first_contact_time" => "s",
            _ => Metric::ALL
                .iter()
                .find(|m| m.name() == column)
                .map_or("-", |m| m.unit()),
        });
        format!("{column} ({unit})")
    }
}

/// The axis description of a model number by its path (`loads[0].signal.values[1]`), with the
/// unit of the field it ends in (docs/model-format.md): in `model`'s own units, or a turning
/// DOF's without one.
pub fn describe_param(path: &str, model: Option<&Model>) -> String {
    let motion = model.map_or(Motion::Rotation, |m| columns::motion_at(m, path));
    let pick = |turning, sliding| match motion {
        Motion::Rotation => turning,
        Motion::Translation => sliding,
    };
    let mesh = path.starts_with("meshes[");
    let field = path
        .rsplit('.')
        .next()
        .unwrap_or(path)
        .split('[')
        .next()
        .unwrap_or_default();
    let unit = match field {
        "inertia" => pick("kg m^2", "kg"),
        "stiffness" if mesh => "N/m",
        "stiffness" | "stick_stiffness" => pick("N m/rad", "N/m"),
        "damping" if mesh => "N s/m",
        "damping" | "viscous" => pick("N m s/rad", "N s/m"),
        "cubic" => pick("N m/rad^3", "N/m^3"),
        "backlash" | "driver_radius" | "driven_radius" => "m",
        "amplitude" if path.contains(".transmission_error.") => "m",
        "amplitude" if path.contains(".stiffness_variation.") => "-",
        "value" | "values" | "amplitude" | "offset" | "torque" | "breakaway" | "hysteresis" => {
            pick("N m", "N")
        }
        "omega" => "rad/s",
        "frequency" => "Hz",
        "phase" | "until" => "rad",
        "times" | "t_end" | "dt" => "s",
        "u" => pick("rad", "m"),
        "v" => pick("rad/s", "m/s"),
        _ => "-",
    };
    format!("{path} ({unit})")
}
