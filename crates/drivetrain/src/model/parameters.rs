//! The numbers of a model file that describe its drivetrain, its loads and its initial state,
//! each by its path in the file with its unit and what it is: the parameters an FMU exposes
//! (`docs/model-format.md` documents the same fields). Each record lists its own numbers next
//! to its definition's file; [`Model::parameters`] walks the sections.

use super::{Clutch, Dof, Friction, Initial, Load, Mesh, Model, Periodic, Spring, Stage};
use crate::Signal;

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
        self.out.push(Parameter {
            path: format!("{}.{field}", self.at),
            value,
            unit,
            description: what,
        });
    }

    /// The number `field` of the record, when the file gives it.
    pub(crate) fn some(
        &mut self,
        field: &str,
        value: Option<f64>,
        unit: &'static str,
        what: &'static str,
    ) {
        if let Some(x) = value {
            self.add(field, x, unit, what);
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
        for (i, s) in self.springs.iter().enumerate() {
            s.parameters(&mut Gather::new(at("springs", i), &mut out));
        }
        for (i, m) in self.meshes.iter().enumerate() {
            m.parameters(&mut Gather::new(at("meshes", i), &mut out));
        }
        for (i, c) in self.clutches.iter().enumerate() {
            c.parameters(&mut Gather::new(at("clutches", i), &mut out));
        }
        for (i, f) in self.frictions.iter().enumerate() {
            f.parameters(&mut Gather::new(at("frictions", i), &mut out));
        }
        for (i, l) in self.loads.iter().enumerate() {
            l.parameters(&mut Gather::new(at("loads", i), &mut out));
        }
        for (i, v) in self.initial.iter().enumerate() {
            v.parameters(&mut Gather::new(at("initial", i), &mut out));
        }
        out
    }
}

impl Dof {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("inertia", self.inertia, "kg.m2", "inertia");
    }
}

impl Spring {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("stiffness", self.stiffness, "N.m/rad", "stiffness");
        p.add("damping", self.damping, "N.m.s/rad", "viscous damping");
        p.add("cubic", self.cubic, "N.m/rad3", "cubic stiffness");
    }
}

impl Mesh {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add(
            "driver_radius",
            self.driver_radius,
            "m",
            "driver's base radius",
        );
        p.add(
            "driven_radius",
            self.driven_radius,
            "m",
            "driven gear's base radius",
        );
        p.add("stiffness", self.stiffness, "N/m", "mesh stiffness");
        p.add("damping", self.damping, "N.s/m", "mesh damping");
        p.add(
            "backlash",
            self.backlash,
            "m",
            "backlash (full clearance 2b)",
        );
        p.add(
            "alpha",
            self.alpha,
            "1",
            "stiffness ratio inside the clearance",
        );
        p.some(
            "restitution",
            self.restitution,
            "1",
            "coefficient of restitution of the contact",
        );
        if let Some(v) = &self.stiffness_variation {
            v.parameters(
                &mut p.inner("stiffness_variation"),
                "1",
                "relative stiffness variation",
            );
        }
        if let Some(e) = &self.transmission_error {
            e.parameters(
                &mut p.inner("transmission_error"),
                "m",
                "transmission error",
            );
        }
    }
}

impl Periodic {
    /// Each harmonic's amplitude (in `unit`: what the excitation is) and phase, and its
    /// frequency when it is time-periodic.
    fn parameters(&self, p: &mut Gather<'_>, unit: &'static str, what: &'static str) {
        for (k, h) in self.harmonics.iter().enumerate() {
            let mut h_at = p.inner(&format!("harmonics[{k}]"));
            h_at.add("amplitude", h.amplitude, unit, what);
            h_at.add("phase", h.phase, "rad", "phase of the harmonic");
            h_at.some("frequency", h.frequency, "Hz", "frequency of the harmonic");
        }
    }
}

impl Clutch {
    fn parameters(&self, p: &mut Gather<'_>) {
        for (k, s) in self.stages.iter().enumerate() {
            s.parameters(&mut p.inner(&format!("stages[{k}]")));
        }
        for (k, s) in self.coast_stages.iter().flatten().enumerate() {
            s.parameters(&mut p.inner(&format!("coast_stages[{k}]")));
        }
        p.add(
            "hysteresis",
            self.hysteresis,
            "N.m",
            "hysteresis torque of every stage",
        );
        p.add("damping", self.damping, "N.m.s/rad", "viscous damping");
        p.some(
            "stick_stiffness",
            self.stick_stiffness,
            "N.m/rad",
            "hysteresis slider's bond while it sticks",
        );
    }
}

impl Stage {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("stiffness", self.stiffness, "N.m/rad", "stage stiffness");
        p.some("until", self.until, "rad", "wind-up where the stage ends");
        p.some(
            "hysteresis",
            self.hysteresis,
            "N.m",
            "the stage's hysteresis torque",
        );
    }
}

impl Friction {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add(
            "torque",
            self.torque,
            "N.m",
            "sliding (Coulomb) friction torque",
        );
        p.add("viscous", self.viscous, "N.m.s/rad", "viscous drag");
        p.some(
            "breakaway",
            self.breakaway,
            "N.m",
            "static (breakaway) friction torque",
        );
        p.some(
            "stick_stiffness",
            self.stick_stiffness,
            "N.m/rad",
            "bond stiffness while it sticks",
        );
    }
}

impl Load {
    fn parameters(&self, p: &mut Gather<'_>) {
        let mut s = p.inner("signal");
        match &self.signal {
            Signal::Constant { value } => s.add("value", *value, "N.m", "load"),
            Signal::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                s.add("offset", *offset, "N.m", "mean load");
                s.add("amplitude", *amplitude, "N.m", "load amplitude");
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
                    s.add(&format!("values[{k}]"), *v, "N.m", "load at that time");
                }
            }
        }
    }
}

impl Initial {
    fn parameters(&self, p: &mut Gather<'_>) {
        p.add("u", self.u, "rad", "initial angle");
        p.add("v", self.v, "rad/s", "initial speed");
    }
}
