//! A run's settings given beside the model file (command-line flags, keyword arguments of the
//! Python package), applied over the file's `solver` and `output` sections, each checked and
//! named as the front end spells it.

use drivetrain::{Issue, Model, Scheme};

/// Settings that replace the model file's: `None` (or `false`) keeps the file's.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// `solver.dt` (s).
    pub dt: Option<f64>,
    /// `solver.t_end` (s).
    pub t_end: Option<f64>,
    /// `solver.scheme`, with its own parameters below.
    pub scheme: Option<Scheme>,
    /// `solver.gamma`, with the `newmark` scheme.
    pub gamma: Option<f64>,
    /// `solver.beta`, with the `newmark` scheme.
    pub beta: Option<f64>,
    /// `solver.rho_inf`, with the `generalized_alpha` scheme.
    pub rho_inf: Option<f64>,
    /// `solver.hht_alpha`, with the `hht` scheme.
    pub hht_alpha: Option<f64>,
    /// `solver.locate_events`.
    pub locate: Option<bool>,
    /// `output.every` (grid steps between rows; 0 records no time history).
    pub every: Option<u64>,
    /// `output.events = false`: grid points only.
    pub grid_only: bool,
}

impl Overrides {
    /// Applies the settings to `model`; `name` spells a setting as the front end does (`dt`
    /// as `--dt` on the command line), for messages.
    ///
    /// # Errors
    /// The setting (its name as `path`) and what it must be: a time that is not finite and
    /// > 0. The model's own rules are checked when it is assembled.
    pub fn apply(&self, model: &mut Model, name: impl Fn(&str) -> String) -> Result<(), Issue> {
        for (key, value) in [("dt", self.dt), ("t_end", self.t_end)] {
            if let Some(x) = value
                && !(x.is_finite() && x > 0.0)
            {
                return Err(Issue {
                    path: name(key),
                    expected: "a finite time > 0 (s)".to_owned(),
                    found: x.to_string(),
                });
            }
        }
        let solver = &mut model.solver;
        if let Some(dt) = self.dt {
            solver.dt = dt;
        }
        if let Some(t_end) = self.t_end {
            solver.t_end = t_end;
        }
        if let Some(locate) = self.locate {
            solver.locate_events = locate;
        }
        if let Some(scheme) = self.scheme {
            solver.scheme = scheme;
            // The scheme's own parameters come with it; the file's for another scheme go.
            let own = |x: Option<f64>, owner: Scheme| x.filter(|_| scheme == owner);
            solver.gamma = own(self.gamma.or(solver.gamma), Scheme::Newmark);
            solver.beta = own(self.beta.or(solver.beta), Scheme::Newmark);
            solver.rho_inf = own(self.rho_inf.or(solver.rho_inf), Scheme::GeneralizedAlpha);
            solver.hht_alpha = own(self.hht_alpha.or(solver.hht_alpha), Scheme::Hht);
        }
        if let Some(every) = self.every {
            model.output.every = every;
        }
        if self.grid_only {
            model.output.events = false;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> Model {
        drivetrain::examples::chain(2, 1e-4, 1e-2)
    }

    #[test]
    fn a_bad_time_is_named_as_the_front_end_spells_it() {
        let mut model = pair();
        let flags = Overrides {
            dt: Some(0.0),
            ..Overrides::default()
        };
        let e = flags
            .apply(&mut model, |k| format!("--{}", k.replace('_', "-")))
            .unwrap_err();
        assert_eq!((e.path.as_str(), e.found.as_str()), ("--dt", "0"), "{e}");
        let keywords = Overrides {
            t_end: Some(f64::NAN),
            ..Overrides::default()
        };
        let e = keywords.apply(&mut model, str::to_owned).unwrap_err();
        assert_eq!((e.path.as_str(), e.found.as_str()), ("t_end", "NaN"), "{e}");
    }

    #[test]
    fn a_scheme_brings_its_own_parameters_and_drops_the_others() {
        let mut model = pair();
        model.solver.scheme = Scheme::Hht;
        model.solver.hht_alpha = Some(-0.1);
        let o = Overrides {
            scheme: Some(Scheme::GeneralizedAlpha),
            rho_inf: Some(0.5),
            every: Some(0),
            ..Overrides::default()
        };
        o.apply(&mut model, str::to_owned).unwrap();
        assert_eq!(model.solver.scheme, Scheme::GeneralizedAlpha);
        assert_eq!(model.solver.rho_inf, Some(0.5));
        assert_eq!(model.solver.hht_alpha, None);
        assert_eq!(model.output.every, 0);
    }
}
