//! The steady rigid rotation a run-up's speed starts from: every DOF turning at its kinematic
//! share of the drive's speed through the gear ratios, every spring at its static deflection
//! under the mean loads; and the excitation cycle, the angle over which every periodic input
//! repeats.

use std::f64::consts::TAU;

use drivetrain::{Drivetrain, Initial, Model, Signal, Speed};
use faer::{Mat, Side as EigSide};
use integrator::{Residual, State};
use nonlin::Contact;

/// Eigenvalues of the mass-scaled stiffness below this share of the largest are rigid-body
/// motions.
const NULL: f64 = 1e-9;

/// Each DOF's speed for a unit speed of the DOF `drive` (rad/s per rad/s; m/s per rad/s for
/// a sliding DOF) in the steady rigid rotation: the motion along which no spring, clutch or
/// mesh deflects (every mesh on its drive flank, a slider stuck where its nodes turn
/// together and slipping where they do not), of least kinetic energy among those that turn
/// `drive` at unit speed, so that a body the drive does not turn through an element (a
/// gear joined by a slipping friction alone) is at rest.
///
/// # Errors
/// The reason when no such motion turns `drive` (a spring to ground holds it).
pub(super) fn shares(system: &Drivetrain, model: &Model, drive: usize) -> Result<Vec<f64>, String> {
    let n = system.dim();
    let (u0, _) = model.initial_state(system.dof_map());
    let contacts = vec![Some(Contact::Positive); system.mesh_names().len()];
    let mut share = vec![1.0; n];
    // Which sliders slip depends on the speeds, which depend on which slip: three rounds
    // settle it for any driveline whose sliders join DOFs of different ratios.
    for _ in 0..3 {
        let regime = system.regime_at(0.0, &u0, &share, &contacts);
        let lin = system.linearise(0.0, &u0, &regime);
        share = least_energy_rotation(&lin.m, &lin.k, drive).ok_or_else(|| {
            format!(
                "{} cannot turn steadily: a spring to ground holds it, so there is no rigid \
                 rotation for a drive to run at",
                system.dof_names()[drive]
            )
        })?;
    }
    Ok(share)
}

/// The null motion of `k` (scaled by the diagonal `m`) with unit speed at `drive` and the
/// least `w^T m w`; `None` when every null motion leaves `drive` at rest.
fn least_energy_rotation(m: &Mat<f64>, k: &Mat<f64>, drive: usize) -> Option<Vec<f64>> {
    let n = m.nrows();
    let s: Vec<f64> = (0..n).map(|i| 1.0 / m[(i, i)].sqrt()).collect();
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]) * s[i] * s[j]);
    let eig = a.self_adjoint_eigen(EigSide::Lower).ok()?;
    let top = (0..n).map(|i| eig.S()[i].abs()).fold(0.0f64, f64::max);
    let null: Vec<usize> = (0..n)
        .filter(|&j| eig.S()[j].abs() <= NULL * top || top == 0.0)
        .collect();
    // In y = m^(1/2) w, the null motions are the columns Y; w_d = s_d (Y c)_d = 1 with the
    // least |c| is c = r / |r|^2, r the row d of s Y.
    let r: Vec<f64> = null
        .iter()
        .map(|&j| s[drive] * eig.U()[(drive, j)])
        .collect();
    let size: f64 = r.iter().map(|x| x * x).sum();
    if size <= 1e-12 * s[drive] * s[drive] {
        return None;
    }
    let mut w = vec![0.0; n];
    for (c, &j) in r.iter().zip(&null) {
        for i in 0..n {
            w[i] += s[i] * eig.U()[(i, j)] * c / size;
        }
    }
    Some(w)
}

/// `model` with its drive `drive` at `rpm` and every other drive at its kinematic share of
/// it (`share` per DOF, `dofs` each drive's DOF), each keeping its irregularity.
pub(super) fn with_speeds(
    model: &Model,
    dofs: &[usize],
    drive: usize,
    rpm: f64,
    share: &[f64],
) -> Model {
    let mut m = model.clone();
    let base = share[dofs[drive]];
    for (d, &i) in m.drives.iter_mut().zip(dofs) {
        d.speed = Speed::Constant {
            rpm: (rpm * share[i] / base).abs(),
        };
    }
    m
}

/// The initial state of the steady rigid rotation of `model` (its drives at constant
/// speeds; `share` per DOF for the drive `drive`, turning at `omega` rad/s): every free DOF
/// at its share of the speed, and its angle at the static equilibrium under the mean loads
/// (each periodic load at its mean, the drag of the dampers at the rotation's speeds among
/// them), the drives held at their angles at t = 0. Where that equilibrium is not found (a
/// body free in a clearance under no load), the model's own initial angles.
pub(super) fn steady_start(model: &Model, share: &[f64], omega: f64) -> Vec<Initial> {
    let Ok(system) = Drivetrain::new(model) else {
        return model.initial.clone();
    };
    let n = system.dim();
    let (u0, _) = model.initial_state(system.dof_map());
    let v: Vec<f64> = share.iter().map(|s| s * omega).collect();
    let driven: Vec<bool> = (0..n).map(|i| system.prescribed().contains(&i)).collect();
    let mut loads = model.clone();
    for load in &mut loads.loads {
        if let Some(value) = load.signal.periodic_mean() {
            load.signal = Signal::Constant { value };
        }
    }
    // The dampers' drag at the rotation's speeds, a mean load that a free DOF's mesh or
    // spring carries (a loose gear's oil drag holds it on a flank).
    let contacts = vec![None; system.mesh_names().len()];
    let regime = system.regime_at(0.0, &u0, &v, &contacts);
    let mut history = vec![0.0; system.history_len()];
    system.initial_history(&u0, &v, &mut history);
    let zero = vec![0.0; n];
    let state = State {
        t: 0.0,
        u: &u0,
        v: &v,
        a: &zero,
        regime: &regime,
        history: &history,
    };
    let mut drag = vec![0.0; n];
    system.damping_force(&state, &mut drag);
    for (i, name) in system.dof_names().iter().enumerate() {
        if !driven[i] && drag[i] != 0.0 {
            loads.loads.push(drivetrain::Load {
                dof: name.clone(),
                signal: Signal::Constant { value: -drag[i] },
            });
        }
    }
    let u = Drivetrain::new(&loads)
        .ok()
        .and_then(|s| s.static_point(0.0, &u0).ok())
        .map_or(u0, |eq| eq.u);
    system
        .dof_names()
        .iter()
        .enumerate()
        .filter(|&(i, _)| !driven[i])
        .map(|(i, name)| Initial {
            dof: name.clone(),
            u: u[i],
            v: v[i],
        })
        .collect()
}

/// The excitation's cycle: the revolutions of the reference over which the requested orders
/// and every periodic input of the model repeat together, and whether the whole response can
/// be periodic in it (no input periodic in time, none aperiodic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Cycle {
    /// Revolutions of the reference per cycle.
    pub revolutions: u32,
    /// Whether every input repeats over the cycle.
    pub periodic: bool,
}

/// The cycle of `orders` (per revolution of the DOF `reference`) and of `model`'s own
/// periodic inputs, seen through the kinematic shares `share`: a drive's irregularity is in
/// orders of its own revolution, a load of the angle in its DOF's, a mesh's angle-periodic
/// stiffness variation or transmission error in its driver's tooth passes.
///
/// # Errors
/// The orders' own reason when the requested orders have no common cycle.
pub(super) fn cycle(
    model: &Model,
    system: &Drivetrain,
    share: &[f64],
    reference: usize,
    orders: &[f64],
) -> Result<Cycle, metrics::orders::OrderError> {
    let requested = metrics::orders::common_revolutions(orders)?;
    let ratio = |dof: &str| {
        system
            .dof_index(dof)
            .map_or(0.0, |i| share[i] / share[reference])
            .abs()
    };
    let mut all = orders.to_vec();
    let mut periodic = true;
    for d in &model.drives {
        all.extend(d.irregularity.iter().map(|h| h.order * ratio(&d.dof)));
    }
    for load in &model.loads {
        match &load.signal {
            Signal::Constant { .. } => {}
            Signal::Orders { harmonics, .. } => {
                all.extend(harmonics.iter().map(|h| h.order * ratio(&load.dof)));
            }
            Signal::AngleTable { period, .. } => all.push(TAU / period * ratio(&load.dof)),
            Signal::Harmonic { .. } | Signal::Steps { .. } | Signal::Table { .. } => {
                periodic = false;
            }
        }
    }
    for mesh in &model.meshes {
        for p in [&mesh.stiffness_variation, &mesh.transmission_error]
            .into_iter()
            .flatten()
        {
            match p.teeth {
                Some(z) => all.extend(
                    p.harmonics
                        .iter()
                        .map(|h| h.order.unwrap_or(1.0) * z * ratio(&mesh.driver)),
                ),
                None => periodic = false,
            }
        }
    }
    all.retain(|k| *k > 0.0);
    Ok(match metrics::orders::common_revolutions(&all) {
        Ok(revolutions) => Cycle {
            revolutions,
            periodic,
        },
        Err(_) => Cycle {
            revolutions: requested,
            periodic: false,
        },
    })
}
