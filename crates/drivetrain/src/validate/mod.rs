//! The rules a model must keep before any step is taken.

mod drive;
mod driveline;
mod signal;

use std::collections::HashMap;

use crate::elements::{Record, each_record};
use crate::model::GROUND;
use crate::{Issue, Model, Scheme};

/// A model's DOFs with their names resolved once.
pub(crate) struct Dofs<'a> {
    model: &'a Model,
    index: &'a HashMap<String, usize>,
}

impl Dofs<'_> {
    /// The motion of the DOF named `name`, if it is one.
    fn motion(&self, name: &str) -> Option<crate::Motion> {
        self.index.get(name).map(|&i| self.model.dofs[i].motion)
    }
}

/// Where in the model a field is: `section[index]` and what follows, formatted only when an
/// issue is reported there (a valid model of 100,000 DOFs formats no path at all).
#[derive(Clone, Copy)]
pub(crate) struct Site(pub &'static str, pub usize, pub &'static str);

impl std::fmt::Display for Site {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}[{}]{}", self.0, self.1, self.2)
    }
}

/// Collects issues while walking a model.
pub(crate) struct Checker {
    issues: Vec<Issue>,
}

impl Checker {
    pub(crate) fn push(
        &mut self,
        path: impl Into<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) {
        self.issues.push(Issue {
            path: path.into(),
            expected: expected.into(),
            found: found.into(),
        });
    }

    pub(crate) fn positive(&mut self, path: impl FnOnce() -> String, x: f64) {
        if !(x.is_finite() && x > 0.0) {
            self.push(path(), "a finite number > 0", fmt_num(x));
        }
    }

    pub(crate) fn non_negative(&mut self, path: impl FnOnce() -> String, x: f64) {
        if !(x.is_finite() && x >= 0.0) {
            self.push(path(), "a finite number >= 0", fmt_num(x));
        }
    }

    pub(crate) fn finite(&mut self, path: impl FnOnce() -> String, x: f64) {
        if !x.is_finite() {
            self.push(path(), "a finite number", fmt_num(x));
        }
    }

    /// The name of element `index` of a section (`dofs`, `springs`, ...), unique across them
    /// all; `seen` keeps where each name was first given.
    fn name<'m>(
        &mut self,
        (section, index): (&'static str, usize),
        name: &'m str,
        seen: &mut HashMap<&'m str, (&'static str, usize)>,
    ) {
        let path = || format!("{section}[{index}].name");
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            self.push(
                path(),
                "a name of letters, digits, '_' or '-'",
                format!("{name:?}"),
            );
        } else if name == GROUND {
            self.push(
                path(),
                "a name other than the reserved \"ground\"",
                "\"ground\"",
            );
        } else if let Some((s, i)) = seen.get(name) {
            self.push(
                path(),
                format!("a unique name (\"{name}\" is already {s}[{i}].name)"),
                format!("{name:?}"),
            );
        } else {
            seen.insert(name, (section, index));
        }
    }

    /// A reference to a DOF (or, where allowed, ground).
    pub(crate) fn dof_ref(
        &mut self,
        path: impl FnOnce() -> String,
        name: &str,
        dofs: &Dofs<'_>,
        ground_ok: bool,
    ) {
        let model = dofs.model;
        if name == GROUND {
            if !ground_ok {
                self.push(path(), "the name of a DOF (not ground)", "\"ground\"");
            }
        } else if !dofs.index.contains_key(name) {
            let names: Vec<&str> = model.dofs.iter().map(|d| d.name.as_str()).collect();
            let expected = if ground_ok {
                format!("one of the DOFs {names:?} or \"ground\"")
            } else {
                format!("one of the DOFs {names:?}")
            };
            self.push(path(), expected, format!("{name:?}"));
        }
    }

    fn times(&mut self, path: &dyn std::fmt::Display, times: &[f64], values: &[f64]) {
        self.samples(path, ("times", "time", 1), times, values);
    }

    /// The sample points `xs` of a table at `path.<field>` (each a `what`, at least `least`
    /// of them), finite and strictly increasing, and its `values`, finite and one per point.
    pub(crate) fn samples(
        &mut self,
        path: &dyn std::fmt::Display,
        (field, what, least): (&str, &str, usize),
        xs: &[f64],
        values: &[f64],
    ) {
        if xs.len() < least {
            let expected = match least {
                1 => format!("at least one {what}"),
                n => format!("at least {n} {what}s"),
            };
            let found = if xs.is_empty() {
                "[]".to_owned()
            } else {
                format!("{} of them", xs.len())
            };
            self.push(format!("{path}.{field}"), expected, found);
        }
        if xs.len() != values.len() {
            self.push(
                format!("{path}.values"),
                format!("{} values, one per {what}", xs.len()),
                format!("{}", values.len()),
            );
        }
        for (i, t) in xs.iter().enumerate() {
            self.finite(|| format!("{path}.{field}[{i}]"), *t);
        }
        for (i, w) in xs.windows(2).enumerate() {
            // Non-finite points are reported by the loop above.
            if w[1] <= w[0] {
                self.push(
                    format!("{path}.{field}[{}]", i + 1),
                    format!(
                        "a {what} > {field}[{i}] = {} (strictly increasing)",
                        fmt_num(w[0])
                    ),
                    fmt_num(w[1]),
                );
            }
        }
        for (i, v) in values.iter().enumerate() {
            self.finite(|| format!("{path}.values[{i}]"), *v);
        }
    }
}

/// A number as an issue shows it.
pub(crate) fn fmt_num(x: f64) -> String {
    format!("{x}")
}

/// The records of one element kind: each one's name, unique across the model, and its rules.
fn check_records<'m, R: Record>(
    records: &'m [R],
    c: &mut Checker,
    dofs: &Dofs<'_>,
    names: &mut HashMap<&'m str, (&'static str, usize)>,
) {
    for (i, r) in records.iter().enumerate() {
        c.name((R::SECTION, i), r.name(), names);
        r.check(i, c, dofs);
    }
}

impl Model {
    /// Checks every rule of the format: unique names, resolved references, positive inertias,
    /// radii and steps, non-negative backlash and damping, finite numbers, increasing times, a
    /// usable scheme.
    ///
    /// # Errors
    /// Every [`Issue`] found, in document order.
    pub fn validate(&self) -> Result<(), Vec<Issue>> {
        self.validate_with(&self.dof_map())
    }

    /// [`Model::validate`] with the DOF names already resolved ([`Model::dof_map`]), in time
    /// linear in the size of the model.
    ///
    /// # Errors
    /// As [`Model::validate`].
    pub fn validate_with(&self, dof_map: &HashMap<String, usize>) -> Result<(), Vec<Issue>> {
        let dofs = Dofs {
            model: self,
            index: dof_map,
        };
        let mut c = Checker { issues: Vec::new() };
        if self.name.trim().is_empty() {
            c.push("name", "a non-empty model name", "\"\"");
        }
        let mut names = HashMap::new();
        if self.dofs.is_empty() {
            c.push("dofs", "at least one DOF", "[]");
        }
        for (i, d) in self.dofs.iter().enumerate() {
            c.name(("dofs", i), &d.name, &mut names);
            c.positive(|| format!("dofs[{i}].inertia"), d.inertia);
        }
        each_record!(self, |records| check_records(
            records, &mut c, &dofs, &mut names
        ));
        c.drives(self, &dofs, &mut names);
        for (i, l) in self.loads.iter().enumerate() {
            let p = Site("loads", i, "");
            c.dof_ref(|| format!("{p}.dof"), &l.dof, &dofs, false);
            let p = Site("loads", i, ".signal");
            c.signal(&p, &l.signal, dofs.motion(&l.dof));
        }
        let mut initial_seen: HashMap<&str, usize> = HashMap::new();
        for (i, init) in self.initial.iter().enumerate() {
            let p = Site("initial", i, "");
            c.dof_ref(|| format!("{p}.dof"), &init.dof, &dofs, false);
            if let Some(first) = initial_seen.insert(&init.dof, i) {
                c.push(
                    format!("{p}.dof"),
                    format!("a DOF not already set by initial[{first}]"),
                    format!("{:?}", init.dof),
                );
            }
            c.finite(|| format!("{p}.u"), init.u);
            c.finite(|| format!("{p}.v"), init.v);
        }
        self.check_solver(&mut c);
        self.check_output(&mut c);
        if c.issues.is_empty() {
            Ok(())
        } else {
            Err(c.issues)
        }
    }

    /// The solver's span, step, step limit, Newton settings, adaptive options and scheme.
    fn check_solver(&self, c: &mut Checker) {
        let s = &self.solver;
        c.positive(|| "solver.t_end".into(), s.t_end);
        c.positive(|| "solver.dt".into(), s.dt);
        if s.dt.is_finite() && s.t_end.is_finite() && s.dt > s.t_end {
            c.push(
                "solver.dt",
                format!("a step <= t_end = {}", fmt_num(s.t_end)),
                fmt_num(s.dt),
            );
        }
        if !(s.max_steps.is_finite() && s.max_steps >= 1.0) {
            c.push(
                "solver.max_steps",
                "a finite step limit >= 1",
                fmt_num(s.max_steps),
            );
        } else if s.dt > 0.0 && s.t_end > 0.0 && s.adaptive.is_none() {
            let steps = self.step_estimate();
            if steps > s.max_steps {
                c.push(
                    "solver.dt",
                    format!(
                        "t_end / dt <= solver.max_steps = {:e} steps (raise solver.max_steps to allow more)",
                        s.max_steps
                    ),
                    format!("dt = {} for {steps:e} steps", fmt_num(s.dt)),
                );
            }
        }
        if !(s.tol > 0.0 && s.tol < 1.0) {
            c.push("solver.tol", "a tolerance in (0, 1)", fmt_num(s.tol));
        }
        if s.max_iter == 0 {
            c.push("solver.max_iter", "at least 1 iteration", "0");
        }
        if let Some(a) = &s.adaptive {
            check_adaptive(a, s, c);
        }
        check_scheme(s, c);
    }

    /// The output's size limit against the time history the run would write.
    fn check_output(&self, c: &mut Checker) {
        let s = &self.solver;
        let o = &self.output;
        if !(o.max_bytes.is_finite() && o.max_bytes >= 0.0) {
            c.push(
                "output.max_bytes",
                "a finite size >= 0 (bytes)",
                fmt_num(o.max_bytes),
            );
        } else if s.dt > 0.0 && s.adaptive.is_none() && self.output_estimate() > o.max_bytes {
            c.push(
                "output.every",
                format!(
                    "a time history of at most output.max_bytes = {:.3e} bytes (raise output.every, or output.max_bytes to allow more)",
                    o.max_bytes
                ),
                format!("every = {} for an estimated {:.3e} bytes", o.every, self.output_estimate()),
            );
        }
    }
}

/// The adaptive step's tolerance and bounds, and a scheme whose error estimate does not vanish.
fn check_adaptive(a: &crate::model::AdaptiveOptions, s: &crate::model::Solver, c: &mut Checker) {
    if !(a.tol > 0.0 && a.tol < 1.0) {
        c.push(
            "solver.adaptive.tol",
            "a relative tolerance in (0, 1)",
            fmt_num(a.tol),
        );
    }
    c.positive(|| "solver.adaptive.dt_min".into(), a.dt_min);
    c.positive(|| "solver.adaptive.dt_max".into(), a.dt_max);
    if a.dt_max < a.dt_min {
        c.push(
            "solver.adaptive.dt_max",
            format!("a step >= dt_min = {}", fmt_num(a.dt_min)),
            fmt_num(a.dt_max),
        );
    }
    if s.scheme == Scheme::LinearAcceleration
        || (s.scheme == Scheme::Newmark && s.beta.is_some_and(|b| (b - 1.0 / 6.0).abs() <= 1e-3))
    {
        c.push(
                "solver.adaptive",
                "a scheme with beta other than 1/6 (the error estimate (beta - 1/6) dt^2 (a_{n+1} - a_n) vanishes for linear acceleration)",
                format!("scheme {:?}", s.scheme.name()),
            );
    }
}

/// Each scheme's own parameters: required with it, refused with any other, in range.
fn check_scheme(s: &crate::model::Solver, c: &mut Checker) {
    // Each scheme's own parameters: required with it, refused with any other.
    let params: [(&str, Option<f64>, Scheme); 4] = [
        ("gamma", s.gamma, Scheme::Newmark),
        ("beta", s.beta, Scheme::Newmark),
        ("rho_inf", s.rho_inf, Scheme::GeneralizedAlpha),
        ("hht_alpha", s.hht_alpha, Scheme::Hht),
    ];
    for (field, value, owner) in params {
        let path = format!("solver.{field}");
        match (value, s.scheme == owner) {
            (None, true) => c.push(
                path,
                format!("{field}, required with scheme {:?}", owner.name()),
                "nothing",
            ),
            (Some(x), false) => c.push(
                path,
                format!(
                    "no {field} with scheme {:?} (it belongs to scheme {:?})",
                    s.scheme.name(),
                    owner.name()
                ),
                fmt_num(x),
            ),
            (Some(x), true) => {
                let (ok, expected) = match field {
                    "gamma" => (x.is_finite() && x >= 0.5, "a finite gamma >= 1/2"),
                    "beta" => (x.is_finite() && x > 0.0, "a finite beta > 0"),
                    "rho_inf" => ((0.0..=1.0).contains(&x), "a spectral radius in [0, 1]"),
                    _ => ((-1.0 / 3.0..=0.0).contains(&x), "an alpha in [-1/3, 0]"),
                };
                if !ok {
                    c.push(path, expected, fmt_num(x));
                }
            }
            (None, false) => {}
        }
    }
}
