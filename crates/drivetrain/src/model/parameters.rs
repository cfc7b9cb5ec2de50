//! The numbers of a model file that describe its drivetrain, its loads and its initial state,
//! each by its path in the file with its unit and what it is: the parameters an FMU exposes
//! (`docs/model-format.md` documents the same fields). Each record lists its own numbers next
//! to its definition's file; [`Model::parameters`] walks the sections.

use super::{Dof, Initial, Load, Model, Periodic};
use crate::Signal;
use crate::elements::{Record, each_record};

/// One number of the model file.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Its path in the model file (`meshes[0].backlash`, `clutches[0].stages[1].stiffness`).
    pub path: String,
    /// Its value in the file.
    pub value: f64,
    /// Its unit, as FMI names units (`N.m/rad`; rotational DOFs: a translational DOF's
    /// numbers are in the same places in m, N and kg).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Whether it may change between two steps of a run ([`crate::Simulation::retune`]): a
    /// friction or load level, where a change is physically meaningful and leaves the
    /// assembly as it is; fixed otherwise.
    pub tunable: bool,
}

/// The numbers of one record, gathered under its path.
pub(crate) struct Gather<'a> {
    at: String,
    out: &'a mut Vec<Parameter>,
}

impl<'a> Gather<'a> {
    /// The record at `at` (`springs[2]`), its numbers into `out`.
    pub(crate) fn new(at: String, out: &'a mut Vec<Parameter>) -> Self {
        Self { at, out }
    }

    /// The number `field` of the record.
    pub(crate) fn add(&mut self, field: &str, value: f64, unit: &'static str, what: &'static str) {
        self.push(field, Some(value), unit, what, false);
    }

    /// The tunable number `field` of the record ([`Parameter::tunable`]).
    pub(crate) fn tunable(
        &mut self,
        field: &str,
        value: f64,
        unit: &'static str,
        what: &'static str,
    ) {
        self.push(field, Some(value), unit, what, true);
    }

    /// The number `field` of the record, when the file gives it.
    pub(crate) fn some(
        &mut self,
        field: &str,
        value: Option<f64>,
        unit: &'static str,
        what: &'static str,
    ) {
        self.push(field, value, unit, what, false);
    }

    /// The tunable number `field` of the record, when the file gives it.
    pub(crate) fn some_tunable(
        &mut self,
        field: &str,
        value: Option<f64>,
        unit: &'static str,
        what: &'static str,
    ) {
        self.push(field, value, unit, what, true);
    }

    /// The number `field`, fixed or `tunable`, when there is one.
    fn push(
        &mut self,
        field: &str,
        value: Option<f64>,
        unit: &'static str,
        what: &'static str,
        tunable: bool,
    ) {
        if let Some(value) = value {
            self.out.push(Parameter {
                path: format!("{}.{field}", self.at),
                value,
                unit,
                description: what,
                tunable,
            });
        }
    }

    /// The record `field` (`stages[1]`) inside this one.
    pub(crate) fn inner(&mut self, field: &str) -> Gather<'_> {
        Gather {
            at: format!("{}.{field}", self.at),
            out: self.out,
        }
    }
}

impl Model {
    /// Every number of the drivetrain, its loads and its initial state, by path, in the order
    /// of the file's sections.
    #[must_use]
    pub fn parameters(&self) -> Vec<Parameter> {
        let mut out = Vec::new();
        let at = |name: &str, i: usize| format!("{name}[{i}]");
        for (i, d) in self.dofs.iter().enumerate() {
            d.parameters(&mut Gather::new(at("dofs", i), &mut out));
        }
        each_record!(self, |records| for (i, r) in records.iter().enumerate() {
            r.parameters(&mut Gather::new(at(record_section(records), i), &mut out));
        });
        for (i, l) in self.loads.iter().enumerate() {
            l.parameters(&mut Gather::new(at("loads", i), &mut out));
        }
        for (i, d) in self.drives.iter().enumerate() {
            drive_parameters(d, &mut Gather::new(at("drives", i), &mut out));
        }
        for (i, v) in self.initial.iter().enumerate() {
            v.parameters(&mut Gather::new(at("initial", i), &mut out));
        }
        out
    }
}

impl Model {
    /// Whether `other` is this model with at most its tunable numbers changed
    /// ([`Parameter::tunable`]): the two are equal, every field and number, once each model's
    /// tunable numbers are blanked.
    #[must_use]
    pub fn differs_in_tunables_only(&self, other: &Model) -> bool {
        let blanked = |m: &Model| {
            let mut json = serde_json::to_value(m).expect("a model is always JSON");
            for p in m.parameters().iter().filter(|p| p.tunable) {
                if let Some(x) = number_at(&mut json, &p.path) {
                    *x = serde_json::Value::Null;
                }
            }
            json
        };
        blanked(self) == blanked(other)
    }
}

/// The value at `path` (as [`Model::parameters`] writes paths: `clutches[0].stages[1].until`)
/// in a model's JSON.
fn number_at<'v>(json: &'v mut serde_json::Value, path: &str) -> Option<&'v mut serde_json::Value> {
    let mut node = json;
    for part in path.split('.') {
        let (name, indices) = part.split_once('[').unwrap_or((part, ""));
        node = node.get_mut(name)?;
        for index in indices.split('[').filter(|i| !i.is_empty()) {
            node = node.get_mut(index.strip_suffix(']')?.parse::<usize>().ok()?)?;
        }
    }
    Some(node)
}

/// The section of a kind's records.
fn record_section<R: Record>(_: &[R]) -> &'static str {
    R::SECTION
}

impl Dof {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("inertia", self.inertia, "kg.m2", "inertia");
    }
}

impl Periodic {
    /// Each harmonic's amplitude (in `unit`: what the excitation is) and phase, and its
    /// frequency when it is time-periodic.
    pub(crate) fn parameters(&self, p: &mut Gather<'_>, unit: &'static str, what: &'static str) {
        for (k, h) in self.harmonics.iter().enumerate() {
            let mut h_at = p.inner(&format!("harmonics[{k}]"));
            h_at.add("amplitude", h.amplitude, unit, what);
            h_at.add("phase", h.phase, "rad", "phase of the harmonic");
            h_at.some("frequency", h.frequency, "Hz", "frequency of the harmonic");
        }
    }
}

impl Load {
    fn parameters(&self, p: &mut Gather<'_>) {
        let mut s = p.inner("signal");
        match &self.signal {
            Signal::Constant { value } => s.tunable("value", *value, "N.m", "load"),
            Signal::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                s.tunable("offset", *offset, "N.m", "mean load");
                s.tunable("amplitude", *amplitude, "N.m", "load amplitude");
                s.add("omega", *omega, "rad/s", "load circular frequency");
                s.add("phase", *phase, "rad", "load phase");
            }
            Signal::Steps { times, values } | Signal::Table { times, values } => {
                for (k, (t, v)) in times.iter().zip(values).enumerate() {
                    s.add(
                        &format!("times[{k}]"),
                        *t,
                        "s",
                        "time of a load sample or step",
                    );
                    s.tunable(&format!("values[{k}]"), *v, "N.m", "load at that time");
                }
            }
            Signal::Orders { offset, harmonics } => {
                s.tunable("offset", *offset, "N.m", "mean load of the angle");
                for (k, h) in harmonics.iter().enumerate() {
                    let mut o = s.inner(&format!("harmonics[{k}]"));
                    o.add("order", h.order, "1", "order of the load's angle");
                    o.tunable(
                        "amplitude",
                        h.amplitude,
                        "N.m",
                        "load amplitude of the order",
                    );
                    o.add("phase", h.phase, "rad", "phase of the order");
                }
            }
            Signal::AngleTable {
                period,
                angles,
                values,
            } => {
                s.add("period", *period, "rad", "cycle of the load's angle");
                for (k, (a, v)) in angles.iter().zip(values).enumerate() {
                    s.add(&format!("angles[{k}]"), *a, "rad", "angle of a load sample");
                    s.tunable(&format!("values[{k}]"), *v, "N.m", "load at that angle");
                }
            }
        }
    }
}

/// A drive's numbers: its speed and its irregularity's terms, fixed (the motion is the
/// model's, not a level a run may change).
fn drive_parameters(d: &crate::Drive, p: &mut Gather<'_>) {
    let mut s = p.inner("speed");
    match d.speed {
        crate::Speed::Constant { rpm } => s.add("rpm", rpm, "rpm", "drive speed"),
        crate::Speed::Ramp {
            from_rpm,
            to_rpm,
            duration,
        } => {
            s.add(
                "from_rpm",
                from_rpm,
                "rpm",
                "drive speed at the start of its ramp",
            );
            s.add(
                "to_rpm",
                to_rpm,
                "rpm",
                "drive speed at the end of its ramp",
            );
            s.add("duration", duration, "s", "length of the drive's ramp");
        }
    }
    for (k, h) in d.irregularity.iter().enumerate() {
        let mut o = p.inner(&format!("irregularity[{k}]"));
        o.add("order", h.order, "1", "order of the drive's irregularity");
        o.add(
            "amplitude",
            h.amplitude,
            "rad",
            "angle amplitude of the order",
        );
        o.add("phase", h.phase, "rad", "phase of the order");
    }
}

impl Initial {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("u", self.u, "rad", "initial angle");
        p.add("v", self.v, "rad/s", "initial speed");
    }
}
