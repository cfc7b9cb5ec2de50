//! What `threshold` and `sweep` share: numbers in a model addressed by path, runs reduced to
//! their impact report, and criteria over it.

use std::fmt;
use std::path::Path;

use drivetrain::{MeshSummary, Model, Outputs, Simulation};
use serde::Serialize;
use serde_json::Value;

use crate::Failure;

/// One step of a parameter path: a field name, an array index, or the element of an array
/// with that `name` (`meshes[mesh1]`).
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    Field(String),
    Index(usize),
    Name(String),
}

/// The address of a number in a model file, such as `loads[0].signal.values[1]`,
/// `meshes[0].backlash` or `meshes[mesh1].backlash` (an element by its name); or of several
/// numbers linked to one value, separated by commas
/// (`meshes[0].backlash,meshes[1].backlash`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamPath {
    text: String,
    paths: Vec<Vec<Segment>>,
}

impl fmt::Display for ParamPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl std::str::FromStr for ParamPath {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        let paths = text
            .split(',')
            .map(|one| segments(one, text))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            text: text.to_owned(),
            paths,
        })
    }
}

/// The segments of one path `text` of the parameter `whole`.
fn segments(text: &str, whole: &str) -> Result<Vec<Segment>, Failure> {
    let bad = |why: &str| Failure::Path {
        param: whole.to_owned(),
        why: format!("expected a path such as loads[0].signal.values[1] ({why})"),
    };
    let mut segments = Vec::new();
    for part in text.split('.') {
        let (name, mut rest) = part
            .split_once('[')
            .map_or((part, None), |(n, r)| (n, Some(r)));
        if name.is_empty() && segments.is_empty() {
            return Err(bad("it starts with a field name"));
        }
        if !name.is_empty() {
            if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(bad(&format!("{name:?} is not a field name")));
            }
            segments.push(Segment::Field(name.to_owned()));
        }
        // Indices: `[i]` repeated; `rest` starts after each `[`.
        while let Some(r) = rest {
            let (index, after) = r
                .split_once(']')
                .ok_or_else(|| bad("an index is not closed by ]"))?;
            let named = !index.is_empty()
                && index
                    .chars()
                    .all(|c| c.is_alphanumeric() || c == '_' || c == '-');
            segments.push(match index.parse() {
                Ok(i) => Segment::Index(i),
                Err(_) if named => Segment::Name(index.to_owned()),
                Err(_) => {
                    return Err(bad(&format!("{index:?} is neither an index nor a name")));
                }
            });
            rest = match after.strip_prefix('[') {
                Some(r) => Some(r),
                None if after.is_empty() => None,
                None => return Err(bad(&format!("unexpected {after:?} after an index"))),
            };
        }
    }
    if segments.is_empty() {
        return Err(bad("it is empty"));
    }
    Ok(segments)
}

impl ParamPath {
    /// Sets the number at this path (every one of linked paths) in a model's JSON.
    ///
    /// # Errors
    /// A message naming the path and what was found where it leads, when it does not lead to
    /// a number.
    pub fn set(&self, model: &mut Value, x: f64) -> Result<(), Failure> {
        for path in &self.paths {
            self.set_one(path, model, x)?;
        }
        Ok(())
    }

    fn set_one(&self, path: &[Segment], model: &mut Value, x: f64) -> Result<(), Failure> {
        let node = self.walk(path, model)?;
        if !node.is_number() {
            return Err(self.astray(format!("expected a number there, found {}", kind(node))));
        }
        *node = serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| self.astray(format!("expected a finite value, found {x}")))?;
        Ok(())
    }

    /// This path's failure: where it goes astray and what was expected there.
    fn astray(&self, why: String) -> Failure {
        Failure::Path {
            param: self.text.clone(),
            why,
        }
    }

    /// The node that `path` leads to in `model`.
    fn walk<'v>(&self, path: &[Segment], model: &'v mut Value) -> Result<&'v mut Value, Failure> {
        let mut node = model;
        let mut walked = String::new();
        for seg in path {
            node = match seg {
                Segment::Field(name) => {
                    if !walked.is_empty() {
                        walked.push('.');
                    }
                    walked.push_str(name);
                    match node {
                        Value::Object(map) => {
                            let hint = drivetrain::closest(name, map.keys().map(String::as_str))
                                .map(|c| format!(" (did you mean `{c}`?)"))
                                .unwrap_or_default();
                            map.get_mut(name).ok_or_else(|| {
                                self.astray(format!(
                                    "expected a field of the model at {walked}, found none{hint}"
                                ))
                            })?
                        }
                        _ => {
                            return Err(self.astray(format!(
                                "expected an object before .{name}, found {}",
                                kind(node)
                            )));
                        }
                    }
                }
                Segment::Index(i) => {
                    walked.push_str(&format!("[{i}]"));
                    match node {
                        Value::Array(items) => {
                            let len = items.len();
                            items.get_mut(*i).ok_or_else(|| {
                                self.astray(format!("expected an index below {len} at {walked}"))
                            })?
                        }
                        _ => {
                            return Err(self.astray(format!(
                                "expected an array before [{i}], found {}",
                                kind(node)
                            )));
                        }
                    }
                }
                Segment::Name(name) => {
                    walked.push_str(&format!("[{name}]"));
                    let Value::Array(items) = node else {
                        return Err(self.astray(format!(
                            "expected an array before [{name}], found {}",
                            kind(node)
                        )));
                    };
                    let names: Vec<String> = items
                        .iter()
                        .filter_map(|item| item.get("name")?.as_str().map(str::to_owned))
                        .collect();
                    let at = names.iter().position(|n| n == name).ok_or_else(|| {
                        let hint = drivetrain::closest(name, names.iter().map(String::as_str))
                            .map(|c| format!(" (did you mean `{c}`?)"))
                            .unwrap_or_default();
                        self.astray(format!(
                            "expected the name of an element at {walked}, one of {names:?}{hint}"
                        ))
                    })?;
                    &mut items[at]
                }
            };
        }
        Ok(node)
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A model file read as JSON, from which variants are made by setting numbers.
pub struct Base {
    /// The file, for messages.
    pub source: String,
    json: Value,
}

impl Base {
    /// Reads and checks the model file: it must load and validate as it is.
    ///
    /// # Errors
    /// [`Failure::Model`] naming the file, as `clunk simulate` would.
    pub fn read(path: &Path) -> Result<Self, Failure> {
        let model = drivetrain::Valid::read(path)?;
        Ok(Self::new(&model, &path.display().to_string()))
    }

    /// The base of a model already read and validated, named `source` in messages.
    #[must_use]
    pub fn new(model: &Model, source: &str) -> Self {
        let json = serde_json::to_value(model).expect("a model is always JSON");
        Self {
            source: source.to_owned(),
            json,
        }
    }

    /// The model's JSON with the numbers at `params` set to `values`.
    ///
    /// # Errors
    /// A message naming the first path that does not lead to a number.
    pub fn with(&self, params: &[ParamPath], values: &[f64]) -> Result<Value, Failure> {
        let mut json = self.json.clone();
        for (p, &x) in params.iter().zip(values) {
            p.set(&mut json, x)?;
        }
        Ok(json)
    }

    /// The model with the numbers at `params` set to `values`, validated and assembled,
    /// ready to run.
    ///
    /// # Errors
    /// A message naming the path, or the validation issues of the variant.
    pub fn variant(&self, params: &[ParamPath], values: &[f64]) -> Result<Simulation, Failure> {
        let json = self.with(params, values)?;
        let settings: Vec<String> = params
            .iter()
            .zip(values)
            .map(|(p, x)| format!("{p} = {x}"))
            .collect();
        let source = format!("{} with {}", self.source, settings.join(", "));
        let model = Model::from_json(&json.to_string(), &source)?;
        Ok(Simulation::with_source(model, &source)?)
    }
}

/// Runs a simulation with no time history and returns its impact report, one summary per
/// mesh.
///
/// # Errors
/// The run's failure, or its instability ([`drivetrain::Runaway`]).
pub fn evaluate(mut sim: Simulation) -> Result<Vec<MeshSummary>, drivetrain::RunError> {
    sim.run(Outputs::default(), ()).result?;
    Ok(sim.report().to_vec())
}

/// The impact-report quantities a criterion can test, over one mesh or all of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// Entries into contact (summed over meshes).
    Impacts,
    /// Entries into drive-flank contact (+1) (summed).
    DriveImpacts,
    /// Entries into back-flank contact (-1): the clunk of a tip-out (summed).
    BackImpacts,
    /// Exits from contact (summed).
    Separations,
    /// Largest impact velocity `|delta'|` (m/s) (largest over meshes).
    MaxImpactVelocity,
    /// Largest `|F|` (N) (largest over meshes).
    MaxForce,
    /// Impact energy (J) (summed).
    ImpactEnergy,
}

impl Metric {
    /// Every metric, in column order.
    pub const ALL: [Metric; 7] = [
        Metric::Impacts,
        Metric::DriveImpacts,
        Metric::BackImpacts,
        Metric::Separations,
        Metric::MaxImpactVelocity,
        Metric::MaxForce,
        Metric::ImpactEnergy,
    ];

    /// The name used in criteria and CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Impacts => "impacts",
            Metric::DriveImpacts => "drive_impacts",
            Metric::BackImpacts => "back_impacts",
            Metric::Separations => "separations",
            Metric::MaxImpactVelocity => "max_impact_velocity",
            Metric::MaxForce => "max_force",
            Metric::ImpactEnergy => "impact_energy",
        }
    }

    /// Whether it counts events (an integer).
    pub fn is_count(self) -> bool {
        matches!(
            self,
            Metric::Impacts | Metric::DriveImpacts | Metric::BackImpacts | Metric::Separations
        )
    }

    /// Its unit, for plots and tables.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::Impacts | Metric::DriveImpacts | Metric::BackImpacts | Metric::Separations => {
                "-"
            }
            Metric::MaxImpactVelocity => "m/s",
            Metric::MaxForce => "N",
            Metric::ImpactEnergy => "J",
        }
    }

    /// Its value over `meshes`.
    pub fn of(self, meshes: &[&MeshSummary]) -> f64 {
        let sum = |f: fn(&MeshSummary) -> f64| meshes.iter().map(|m| f(m)).sum::<f64>();
        let max = |f: fn(&MeshSummary) -> f64| meshes.iter().map(|m| f(m)).fold(0.0, f64::max);
        match self {
            Metric::Impacts => sum(|m| m.impacts as f64),
            Metric::DriveImpacts => sum(|m| m.drive_impacts as f64),
            Metric::BackImpacts => sum(|m| m.back_impacts as f64),
            Metric::Separations => sum(|m| m.separations as f64),
            Metric::MaxImpactVelocity => max(|m| m.max_impact_velocity),
            Metric::MaxForce => max(|m| m.max_force),
            Metric::ImpactEnergy => sum(|m| m.impact_energy),
        }
    }
}

/// The meshes a criterion looks at: one by name, or all.
///
/// # Errors
/// A message listing the meshes when `name` is not one of them.
pub fn select<'a>(
    meshes: &'a [MeshSummary],
    name: Option<&str>,
) -> Result<Vec<&'a MeshSummary>, Failure> {
    match name {
        None => Ok(meshes.iter().collect()),
        Some(n) => meshes
            .iter()
            .find(|m| m.name == n)
            .map(|m| vec![m])
            .ok_or_else(|| {
                let names: Vec<&str> = meshes.iter().map(|m| m.name.as_str()).collect();
                Failure::flag("--mesh", n, format!("one of the meshes {names:?}"))
            }),
    }
}

/// A comparison of a metric with a value, written `impacts>=1`, `max_force<2e3`, ...
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Criterion {
    /// What is compared.
    pub metric: Metric,
    op: Op,
    /// The value compared with.
    pub value: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    Ge,
    Gt,
    Le,
    Lt,
}

impl Op {
    fn text(self) -> &'static str {
        match self {
            Op::Ge => ">=",
            Op::Gt => ">",
            Op::Le => "<=",
            Op::Lt => "<",
        }
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}{}", self.metric.name(), self.op.text(), self.value)
    }
}

impl std::str::FromStr for Criterion {
    type Err = Failure;

    fn from_str(text: &str) -> Result<Self, Failure> {
        let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
        let bad = || {
            Failure::flag(
                "--criterion",
                text,
                format!(
                    "METRIC OP VALUE with METRIC one of {names:?} and OP one of >=, >, <=, < \
                     (for example impacts>=1)"
                ),
            )
        };
        let at = text.find(['>', '<']).ok_or_else(bad)?;
        let (name, rest) = text.split_at(at);
        let (op, value) = [(">=", Op::Ge), ("<=", Op::Le), (">", Op::Gt), ("<", Op::Lt)]
            .iter()
            .find_map(|(s, op)| rest.strip_prefix(s).map(|v| (*op, v)))
            .ok_or_else(bad)?;
        let metric = *Metric::ALL
            .iter()
            .find(|m| m.name() == name.trim())
            .ok_or_else(bad)?;
        let value: f64 = value.trim().parse().map_err(|_| bad())?;
        if !value.is_finite() {
            return Err(bad());
        }
        Ok(Self { metric, op, value })
    }
}

impl Criterion {
    /// Whether the criterion holds for `x`.
    pub fn holds(&self, x: f64) -> bool {
        match self.op {
            Op::Ge => x >= self.value,
            Op::Gt => x > self.value,
            Op::Le => x <= self.value,
            Op::Lt => x < self.value,
        }
    }
}

/// The impact-report totals of one run, for a sweep's CSV and a threshold's runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Totals {
    /// [`Metric::Impacts`].
    pub impacts: f64,
    /// [`Metric::DriveImpacts`].
    pub drive_impacts: f64,
    /// [`Metric::BackImpacts`].
    pub back_impacts: f64,
    /// [`Metric::Separations`].
    pub separations: f64,
    /// [`Metric::MaxImpactVelocity`] (m/s).
    pub max_impact_velocity: f64,
    /// [`Metric::MaxForce`] (N).
    pub max_force: f64,
    /// [`Metric::ImpactEnergy`] (J).
    pub impact_energy: f64,
    /// The earliest first contact (s), if any.
    pub first_contact_time: Option<f64>,
}

impl Totals {
    /// The totals over `meshes`.
    pub fn of(meshes: &[&MeshSummary]) -> Self {
        Self {
            impacts: Metric::Impacts.of(meshes),
            drive_impacts: Metric::DriveImpacts.of(meshes),
            back_impacts: Metric::BackImpacts.of(meshes),
            separations: Metric::Separations.of(meshes),
            max_impact_velocity: Metric::MaxImpactVelocity.of(meshes),
            max_force: Metric::MaxForce.of(meshes),
            impact_energy: Metric::ImpactEnergy.of(meshes),
            first_contact_time: meshes
                .iter()
                .filter_map(|m| m.first_contact_time)
                .reduce(f64::min),
        }
    }

    /// The value of a metric.
    pub fn get(&self, metric: Metric) -> f64 {
        match metric {
            Metric::Impacts => self.impacts,
            Metric::DriveImpacts => self.drive_impacts,
            Metric::BackImpacts => self.back_impacts,
            Metric::Separations => self.separations,
            Metric::MaxImpactVelocity => self.max_impact_velocity,
            Metric::MaxForce => self.max_force,
            Metric::ImpactEnergy => self.impact_energy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_and_set_numbers() {
        let p: ParamPath = "loads[0].signal.values[1]".parse().unwrap();
        let mut v: Value = serde_json::json!({"loads": [{"signal": {"values": [1.0, 2.0]}}]});
        p.set(&mut v, -0.3).unwrap();
        assert_eq!(v["loads"][0]["signal"]["values"][1], -0.3);
        let m: ParamPath = "matrix[1][0]".parse().unwrap();
        let mut w = serde_json::json!({"matrix": [[1.0], [2.0]]});
        m.set(&mut w, 5.0).unwrap();
        assert_eq!(w["matrix"][1][0], 5.0);
        for bad in ["", "[0]", "a[", "a[x y]", "a[]", "a[0]b", "a b", "a,"] {
            assert!(bad.parse::<ParamPath>().is_err(), "{bad}");
        }
        // An element by its name, and two numbers linked to one value.
        let mut meshes = serde_json::json!({"meshes": [
            {"name": "first", "backlash": 1e-3},
            {"name": "second", "backlash": 2e-3}
        ]});
        let linked: ParamPath = "meshes[second].backlash,meshes[0].backlash"
            .parse()
            .unwrap();
        linked.set(&mut meshes, 5e-4).unwrap();
        assert_eq!(meshes["meshes"][0]["backlash"], 5e-4);
        assert_eq!(meshes["meshes"][1]["backlash"], 5e-4);
        let e = "meshes[secnd].backlash"
            .parse::<ParamPath>()
            .unwrap()
            .set(&mut meshes, 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(r#"one of ["first", "second"] (did you mean `second`?)"#),
            "{e}"
        );
        let e = "mesh[0].backlash"
            .parse::<ParamPath>()
            .unwrap()
            .set(&mut meshes, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("found none (did you mean `meshes`?)"), "{e}");
        let e = "loads[3].signal"
            .parse::<ParamPath>()
            .unwrap()
            .set(&mut v, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected an index below 1 at loads[3]"), "{e}");
        let e = "loads[0].signal"
            .parse::<ParamPath>()
            .unwrap()
            .set(&mut v, 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("expected a number there, found an object"),
            "{e}"
        );
        let e = "loads[0].sgnal"
            .parse::<ParamPath>()
            .unwrap()
            .set(&mut v, 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("expected a field of the model at loads[0].sgnal"),
            "{e}"
        );
    }

    #[test]
    fn criteria_parse_and_compare() {
        let c: Criterion = "impacts>=1".parse().unwrap();
        assert_eq!(c.metric, Metric::Impacts);
        assert!(c.holds(1.0) && !c.holds(0.0));
        let c: Criterion = "max_force < 2e3".parse().unwrap();
        assert!(c.holds(1999.0) && !c.holds(2000.0));
        assert_eq!(c.to_string(), "max_force<2000");
        for bad in [
            "impacts",
            "impact>=1",
            "impacts=>1",
            "impacts>=x",
            "impacts>=inf",
        ] {
            assert!(bad.parse::<Criterion>().is_err(), "{bad}");
        }
    }
}
