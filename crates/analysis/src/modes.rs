//! `clunk modes`: natural frequencies, damping ratios and mode shapes of a model linearised in
//! each contact regime: the static operating point's, and every combination of meshes engaged
//! and free (up to [`MAX_COMBINED_MESHES`] meshes; beyond, all engaged and all free), or the
//! regimes asked for.

use std::fmt::Write as _;

use drivetrain::{Drivetrain, Model, Valid};
use nonlin::Contact;
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

use crate::Failure;

/// Up to this many meshes every combination of engaged and free meshes is a regime (2^8 = 256);
/// beyond, all engaged and all free.
pub const MAX_COMBINED_MESHES: usize = 8;

/// `(name, value)` pairs written as a JSON object in their order.
#[derive(Clone, Debug, PartialEq)]
pub struct Named<T>(pub Vec<(String, T)>);

impl<T: Serialize> Serialize for Named<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// One mode of one regime.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Mode {
    /// Undamped natural frequency `|lambda| / 2 pi` (Hz); 0 for a rigid-body mode.
    pub frequency_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|`.
    pub damping_ratio: f64,
    /// Damped frequency `Im(lambda) / 2 pi` (Hz).
    pub damped_frequency_hz: f64,
    /// The shape by DOF, largest component 1.
    pub shape: Named<f64>,
}

/// A non-oscillating solution (overdamped).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Decay {
    /// Decay rate (1/s).
    pub rate_per_s: f64,
    /// The shape by DOF, largest component 1.
    pub shape: Named<f64>,
}

/// The modes of one contact regime.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Regime {
    /// `static` (the operating point under the loads at t = 0), `engaged` (every mesh on its
    /// drive flank), `free` (every mesh in its clearance), `combination`, `given` (asked
    /// for), or `initial` (a model without meshes and without a static point, at its initial
    /// displacements).
    pub kind: &'static str,
    /// Each mesh's contact state: 1 drive flank, 0 in the clearance, -1 back flank.
    pub contacts: Named<i8>,
    /// Each slider's state (a friction, a clutch's hysteresis): `stuck` (its bond in the
    /// modes; at the static point, held at its initial anchor below its breakaway level),
    /// `slid` (at the static point: slid to its sliding level under the loads and held
    /// there on its bond, in the modes too), or `sliding` (no bond, no stiffness).
    pub sliders: Named<&'static str>,
    /// The displacements linearised about (rad or m), by DOF.
    pub at: Named<f64>,
    /// Rigid-body modes (0 Hz) and oscillating modes, by frequency.
    pub modes: Vec<Mode>,
    /// Overdamped solutions, by rate.
    pub overdamped: Vec<Decay>,
}

/// The modal analysis of a model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The model's name.
    pub model: String,
    /// Why the static operating point is missing from the regimes, if it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_static: Option<String>,
    /// The regimes.
    pub regimes: Vec<Regime>,
}

/// A `--regime` specification: `mesh=+1,mesh2=0`; meshes not named are engaged on the drive
/// flank.
///
/// # Errors
/// [`Failure::Flag`] naming the mesh or value that is not recognised.
pub fn parse_regime(text: &str, meshes: &[String]) -> Result<Vec<Contact>, Failure> {
    let mut contacts = vec![Contact::Positive; meshes.len()];
    for part in text.split(',').filter(|p| !p.trim().is_empty()) {
        let bad = |expected: String| Failure::flag("--regime", text, expected);
        let (name, value) = part
            .split_once('=')
            .ok_or_else(|| bad(format!("mesh=STATE, found {part:?}")))?;
        let m = meshes
            .iter()
            .position(|n| n == name.trim())
            .ok_or_else(|| bad(format!("a mesh of the model ({meshes:?}), found {name:?}")))?;
        contacts[m] = match value.trim() {
            "1" | "+1" => Contact::Positive,
            "0" => Contact::Free,
            "-1" => Contact::Negative,
            v => return Err(bad(format!("+1, 0 or -1 for {name}, found {v:?}"))),
        };
    }
    Ok(contacts)
}

/// The modal analysis of `model` (validated, named `source` in messages) in the regimes
/// `given` (each a contact state per mesh), or by default in the static operating point's
/// regime and every combination of engaged and free meshes. The combinations are linearised at
/// the static point when there is one (a cubic spring's tangent there), else at the initial
/// displacements.
///
/// # Errors
/// [`Failure::Model`] for a model that does not validate; [`Failure::Eigen`] when an
/// eigen-solver fails.
pub fn analyse(model: &Valid, source: &str, given: &[Vec<Contact>]) -> Result<Report, Failure> {
    let system = Drivetrain::of(model).map_err(|issues| drivetrain::LoadError::Invalid {
        source_name: source.to_owned(),
        issues,
    })?;
    let (u0, v0) = model.initial_state(system.dof_map());
    let meshes = system.mesh_names().len();
    let mut regimes = Vec::new();
    let mut no_static = None;
    let mut at = u0.clone();
    if given.is_empty() {
        match static_point(model, &system, &u0) {
            Ok(eq) => {
                // Small vibrations about a point at rest hold every slider on its bond.
                let held = system.held(&eq.regime);
                let mut r = regime(&system, "static", &eq.u, &held)?;
                let slid = system.sliders(&eq.u, &eq.regime);
                for ((_, state), (_, stuck)) in r.sliders.0.iter_mut().zip(slid) {
                    if !stuck {
                        *state = "slid";
                    }
                }
                regimes.push(r);
                at = eq.u;
            }
            Err(e) => no_static = Some(missing_static(&system, &u0, &e)),
        }
    }
    let wanted: Vec<(&'static str, Vec<Contact>)> = if given.is_empty() {
        if meshes == 0 && !regimes.is_empty() {
            // Without meshes the static point's regime is the only one.
            Vec::new()
        } else {
            combinations(meshes)
        }
    } else {
        given.iter().map(|c| ("given", c.clone())).collect()
    };
    for (kind, contacts) in wanted {
        let set: Vec<Option<Contact>> = contacts.into_iter().map(Some).collect();
        let flags = system.regime_at(0.0, &at, &v0, &set);
        regimes.push(regime(&system, kind, &at, &flags)?);
    }
    Ok(Report {
        model: model.name.clone(),
        no_static,
        regimes,
    })
}

/// Why there is no static point, with the sliders that slip under the loads where the
/// search ended on a free motion.
fn missing_static(system: &Drivetrain, u0: &[f64], e: &integrator::StaticError) -> String {
    let integrator::StaticError::FreeMotion { regime, .. } = e else {
        return e.to_string();
    };
    let slipping: Vec<String> = system
        .sliders(u0, regime)
        .into_iter()
        .filter(|(_, stuck)| !stuck)
        .map(|(name, _)| name)
        .collect();
    if slipping.is_empty() {
        e.to_string()
    } else {
        format!(
            "{e}; slipping under the loads past their breakaway level: {}",
            slipping.join(", ")
        )
    }
}

/// Every mesh engaged, then the mixed combinations (up to [`MAX_COMBINED_MESHES`] meshes),
/// then every mesh free.
fn combinations(meshes: usize) -> Vec<(&'static str, Vec<Contact>)> {
    if meshes == 0 {
        return vec![("initial", Vec::new())];
    }
    let of = |bits: u32| -> Vec<Contact> {
        (0..meshes)
            .map(|m| {
                if bits >> m & 1 == 1 {
                    Contact::Free
                } else {
                    Contact::Positive
                }
            })
            .collect()
    };
    let all_free = (1u32 << meshes.min(31)) - 1;
    let mut out = vec![("engaged", of(0))];
    if meshes <= MAX_COMBINED_MESHES {
        out.extend((1..all_free).map(|b| ("combination", of(b))));
    }
    out.push(("free", vec![Contact::Free; meshes]));
    out
}

fn regime(
    system: &Drivetrain,
    kind: &'static str,
    u: &[f64],
    flags: &[bool],
) -> Result<Regime, Failure> {
    let lin = system.linearise(0.0, u, flags);
    // A driven DOF is held: its rows and columns are left out, and it is still in every
    // shape.
    let driven: Vec<usize> = system.drive_dofs().collect();
    let free: Vec<usize> = (0..u.len()).filter(|i| !driven.contains(i)).collect();
    let part = |x: &faer::Mat<f64>| {
        faer::Mat::from_fn(free.len(), free.len(), |i, j| x[(free[i], free[j])])
    };
    let (m, c, k) = (part(&lin.m), part(&lin.c), part(&lin.k));
    let found =
        integrator::modes(m.as_ref(), c.as_ref(), k.as_ref()).ok_or_else(|| Failure::Eigen {
            regime: kind.to_owned(),
        })?;
    let dofs = system.dof_names();
    let whole = |x: &[f64]| {
        let mut all = vec![0.0; dofs.len()];
        for (&i, v) in free.iter().zip(x) {
            all[i] = *v;
        }
        all
    };
    let named = |x: &[f64]| Named(dofs.iter().cloned().zip(x.iter().copied()).collect());
    let shape = |x: &[f64]| named(&whole(x));
    let tau = std::f64::consts::TAU;
    Ok(Regime {
        kind,
        contacts: Named(
            system
                .mesh_names()
                .iter()
                .cloned()
                .zip(lin.contacts.iter().map(|c| c.as_i8()))
                .collect(),
        ),
        sliders: Named(
            lin.sliders
                .iter()
                .map(|(name, stuck)| (name.clone(), if *stuck { "stuck" } else { "sliding" }))
                .collect(),
        ),
        at: named(u),
        modes: found
            .modes
            .iter()
            .map(|m| Mode {
                frequency_hz: m.omega / tau,
                damping_ratio: m.zeta,
                damped_frequency_hz: m.omega_damped / tau,
                shape: shape(&m.shape),
            })
            .collect(),
        overdamped: found
            .decays
            .iter()
            .map(|d| Decay {
                rate_per_s: d.rate,
                shape: shape(&d.shape),
            })
            .collect(),
    })
}

impl Report {
    /// The report as a readable table: per regime its contact states, then one line per mode
    /// with its frequency, damping ratio and shape.
    #[must_use]
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{}: natural frequencies by contact regime", self.model);
        if let Some(why) = &self.no_static {
            let _ = writeln!(out, "no static operating point: {why}");
        }
        for r in &self.regimes {
            let contacts: Vec<String> = r
                .contacts
                .0
                .iter()
                .map(|(m, c)| {
                    format!(
                        "{m}={}",
                        if *c > 0 {
                            "+1".to_owned()
                        } else {
                            c.to_string()
                        }
                    )
                })
                .collect();
            let _ = writeln!(
                out,
                "\n{} regime{}{}",
                r.kind,
                if contacts.is_empty() { "" } else { ": " },
                contacts.join(", ")
            );
            if !r.sliders.0.is_empty() {
                let sliders: Vec<String> = r
                    .sliders
                    .0
                    .iter()
                    .map(|(s, state)| format!("{s} {state}"))
                    .collect();
                let _ = writeln!(
                    out,
                    "  sliders: {} (a stuck or slid slider's bond is in the modes)",
                    sliders.join(", ")
                );
            }
            let _ = writeln!(
                out,
                "  {:>4}  {:>12}  {:>8}  shape",
                "mode", "f (Hz)", "zeta"
            );
            for (i, m) in r.modes.iter().enumerate() {
                let shape: Vec<String> = m
                    .shape
                    .0
                    .iter()
                    .map(|(d, x)| format!("{d} {x:+.3}"))
                    .collect();
                let _ = writeln!(
                    out,
                    "  {:>4}  {:>12.5}  {:>8.4}  {}",
                    i + 1,
                    m.frequency_hz,
                    m.damping_ratio,
                    shape.join(", ")
                );
            }
            for d in &r.overdamped {
                let _ = writeln!(out, "  overdamped: decay rate {:.5} 1/s", d.rate_per_s);
            }
        }
        out
    }
}

/// The static operating point of `model` (assembled as `system`) searched from `u0`, with
/// each load of the angle (`orders`, `angle_table`) at its mean over its period: such a load
/// turns with its shaft, and the shaft's operating point is where the mean holds it (the
/// modes leave the load's tangent out for the same reason).
fn static_point(
    model: &Model,
    system: &Drivetrain,
    u0: &[f64],
) -> Result<integrator::Equilibrium, integrator::StaticError> {
    if !model.loads.iter().any(|l| l.signal.of_angle_kind()) {
        return system.static_point(0.0, u0);
    }
    let mut mean = model.clone();
    for load in &mut mean.loads {
        if let (true, Some(value)) = (load.signal.of_angle_kind(), load.signal.periodic_mean()) {
            load.signal = drivetrain::Signal::Constant { value };
        }
    }
    match Drivetrain::new(&mean) {
        Ok(at_mean) => at_mean.static_point(0.0, u0),
        Err(_) => system.static_point(0.0, u0),
    }
}
