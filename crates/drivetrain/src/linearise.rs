//! The drivetrain linearised in one contact regime: `M`, the tangent damping `C_t` and the
//! tangent stiffness `K_t` of seed eq. 6 at a point, for natural frequencies and mode shapes;
//! and the static operating point under the loads.

use faer::Mat;
use integrator::{At, Equilibrium, Residual, State, StaticError, classify, dense, dense_tangent};
use nonlin::Contact;

use crate::Drivetrain;
use crate::elements::{Element, each_kind};

/// `M`, `C_t` and `K_t` at a point on a regime.
#[derive(Clone, Debug)]
pub struct Linearised {
    /// The mass matrix (kg m^2 or kg).
    pub m: Mat<f64>,
    /// The tangent damping `dP/du'` (N m s/rad or N s/m).
    pub c: Mat<f64>,
    /// The tangent stiffness `dP/du` (N m/rad or N/m).
    pub k: Mat<f64>,
    /// Each mesh's contact state on the regime.
    pub contacts: Vec<Contact>,
    /// Each element with a slider (a friction, a clutch's hysteresis), by name, and whether
    /// it is stuck on the regime: a stuck slider's bond is in `k` and `c`, a sliding one adds
    /// nothing.
    pub sliders: Vec<(String, bool)>,
}

impl Drivetrain {
    /// The regime at `u` with each mesh's contact state set to `contacts[m]` where it is
    /// `Some`, and every other event function's branch from its sign at `u`, seen as at the
    /// start of a run with the velocities `v`: a friction element whose nodes move apart there
    /// (a moving vehicle's rolling resistance) slides, one at rest sticks.
    ///
    /// # Panics
    /// If `contacts` is not one entry per mesh or `u`, `v` not one per DOF.
    #[must_use]
    pub fn regime_at(
        &self,
        t: f64,
        u: &[f64],
        v: &[f64],
        contacts: &[Option<Contact>],
    ) -> Vec<bool> {
        let meshes = &self.elements().meshes;
        assert_eq!(contacts.len(), meshes.items.len(), "one contact per mesh");
        let mut g = vec![0.0; self.event_count()];
        let mut history = vec![0.0; self.history_len()];
        self.initial_history(u, v, &mut history);
        let mut regime = vec![false; g.len()];
        let at = At {
            t,
            regime: &regime,
            history: &history,
        };
        self.events(&at, u, v, &mut g);
        classify(&g, &mut regime);
        for (m, contact) in contacts.iter().enumerate() {
            let flags = &mut regime[meshes.events(m)];
            if let (Some(c), [drive, back]) = (contact, flags) {
                *drive = *c == Contact::Positive;
                *back = *c == Contact::Negative;
            }
        }
        regime
    }

    /// Each mesh's contact state on `regime` at `u`.
    #[must_use]
    pub fn contacts(&self, regime: &[bool], u: &[f64]) -> Vec<Contact> {
        let meshes = &self.elements().meshes;
        (0..meshes.items.len())
            .map(|m| {
                let e = &meshes.items[m];
                e.contact(&regime[meshes.events(m)], e.coordinate().of(u))
            })
            .collect()
    }

    /// `M`, `C_t` and `K_t` at `u`, at rest, on `regime` at time `t`: a mesh in contact
    /// contributes `k` and `c` along its line of action, one in its clearance `alpha k` and
    /// `alpha c`; a cubic spring its tangent `k + 3 cubic x^2` at `u`. A load of the angle
    /// (`orders`, `angle_table`) is left out: it turns with the shaft and averages out over
    /// a revolution, so the modes are the driveline's.
    ///
    /// # Panics
    /// If `u` is not one entry per DOF or `regime` one per event function.
    #[must_use]
    pub fn linearise(&self, t: f64, u: &[f64], regime: &[bool]) -> Linearised {
        let n = self.dim();
        let zero = vec![0.0; n];
        let mut history = vec![0.0; self.history_len()];
        self.initial_history(u, &zero, &mut history);
        let at = At {
            t,
            regime,
            history: &history,
        };
        let mut k = dense_tangent(self, &at, u, &zero, 1.0, 0.0);
        self.without_angle_tangent(u, &mut |i, slope| k[(i, i)] += slope);
        Linearised {
            m: dense(n, self.mass_entries()),
            c: dense_tangent(self, &at, u, &zero, 0.0, 1.0),
            k,
            contacts: self.contacts(regime, u),
            sliders: self.sliders(u, regime),
        }
    }

    /// The first element whose own tangent stiffness `dF/dx` (its damping left out) is
    /// negative at `state` with its displacements replaced by `u`, with that tangent and its
    /// deflection `x`: a softening cubic spring past its peak force (`k + 3 cubic x^2 < 0`),
    /// where the element's force falls as it deflects further and no equilibrium is left to
    /// converge to.
    #[must_use]
    pub fn negative_tangent(&self, state: &State<'_>, u: &[f64]) -> Option<(String, f64, f64)> {
        let (at, v) = (state.at(), state.v);
        let mut found = None;
        each_kind!(self.elements(), |set| {
            for ((e, ranges), name) in set.items.iter().zip(&set.ranges).zip(&set.names) {
                let local = set.local_of(e, ranges, &at, u, v);
                let (x, xd) = (e.coordinate().of(u), e.coordinate().of(v));
                let k = e.tangent(&local, x, xd, 1.0, 0.0);
                if found.is_none() && k < 0.0 {
                    found = Some((name.clone(), k, x));
                }
            }
        });
        found
    }

    /// Each element with a slider, by name, and whether it is stuck on `regime` at `u`
    /// ([`crate::Linearised::sliders`]): the phase is the regime's, whatever the history.
    #[must_use]
    pub fn sliders(&self, u: &[f64], regime: &[bool]) -> Vec<(String, bool)> {
        let rest = vec![0.0; u.len()];
        let history = vec![0.0; self.history_len()];
        let at = &At {
            t: 0.0,
            regime,
            history: &history,
        };
        let mut out = Vec::new();
        each_kind!(self.elements(), |set| {
            for ((e, ranges), name) in set.items.iter().zip(&set.ranges).zip(&set.names) {
                if let Some(stuck) = e.stuck(&set.local_of(e, ranges, at, u, &rest)) {
                    out.push((name.clone(), stuck));
                }
            }
        });
        out
    }

    /// `regime` with every slider stuck on its bond ([`Element::hold`]): the regime of small
    /// vibrations about a point at rest.
    #[must_use]
    pub fn held(&self, regime: &[bool]) -> Vec<bool> {
        let mut held = regime.to_vec();
        each_kind!(self.elements(), |set| {
            for (k, e) in set.items.iter().enumerate() {
                e.hold(&mut held[set.events(k)]);
            }
        });
        held
    }

    /// The static operating point under the loads at `t`, searched from `u0`
    /// ([`integrator::equilibrium`]).
    ///
    /// # Errors
    /// [`StaticError`] when there is none (a free body under a net load) or it is not found.
    pub fn static_point(&self, t: f64, u0: &[f64]) -> Result<Equilibrium, StaticError> {
        integrator::equilibrium(self, t, u0)
    }
}
