//! The rattle metrics of a window of a run: the sums a window's metrics are made of, step by
//! step and from the impact monitor's totals, and the metrics from them.

use drivetrain::{Drivetrain, MeshMonitor};
use integrator::{Residual, State};

/// What a window's rattle metrics are made of: per mesh `[impacts per s, impact energy per
/// s (W), contact fraction, mean force (N), mean square force (N^2)]`, then per DOF the
/// mean square acceleration. Windows of equal length average into their union's.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Moments {
    /// Per mesh.
    pub meshes: Vec<[f64; 5]>,
    /// Per DOF ((rad/s^2)^2 or (m/s^2)^2).
    pub a_sq: Vec<f64>,
}

impl Moments {
    /// The mean of windows of equal length: the moments of their union.
    pub(super) fn mean(windows: &[Moments]) -> Self {
        let n = windows.len().max(1) as f64;
        let first = &windows[0];
        let mut out = Moments {
            meshes: vec![[0.0; 5]; first.meshes.len()],
            a_sq: vec![0.0; first.a_sq.len()],
        };
        for w in windows {
            for (o, m) in out.meshes.iter_mut().zip(&w.meshes) {
                for q in 0..5 {
                    o[q] += m[q] / n;
                }
            }
            for (o, a) in out.a_sq.iter_mut().zip(&w.a_sq) {
                *o += a / n;
            }
        }
        out
    }

    /// The rattle metrics: per mesh [`super::MESH_METRICS`] but the rattle index
    /// (`impacts_per_s`, `impact_energy_per_s`, `contact_fraction`, `force_rms`, `force_std`).
    pub(super) fn mesh_metrics(&self, m: usize) -> [f64; 5] {
        let [rate, power, contact, mean, sq] = self.meshes[m];
        [
            rate,
            power,
            contact,
            sq.sqrt(),
            (sq - mean * mean).max(0.0).sqrt(),
        ]
    }

    /// Each DOF's acceleration RMS (rad/s^2 or m/s^2).
    pub(super) fn a_rms(&self) -> Vec<f64> {
        self.a_sq.iter().map(|x| x.sqrt()).collect()
    }
}

/// The sums a window's metrics are made of, from its start.
#[derive(Clone, Debug)]
pub(super) struct Meter {
    t0: f64,
    count: u64,
    force: Vec<f64>,
    force_sq: Vec<f64>,
    accel_sq: Vec<f64>,
    /// The impact monitor's totals at the start: impacts, impact energy (J), time on a flank.
    start: Vec<(u64, f64, f64)>,
}

fn totals(monitor: &MeshMonitor) -> Vec<(u64, f64, f64)> {
    monitor
        .summaries()
        .iter()
        .map(|s| {
            let on = s.time_in_state.drive_flank + s.time_in_state.back_flank;
            (s.impacts, s.impact_energy, on)
        })
        .collect()
}

impl Meter {
    pub(super) fn open(t0: f64, system: &Drivetrain, monitor: &MeshMonitor) -> Self {
        let meshes = system.mesh_names().len();
        Self {
            t0,
            count: 0,
            force: vec![0.0; meshes],
            force_sq: vec![0.0; meshes],
            accel_sq: vec![0.0; system.dim()],
            start: totals(monitor),
        }
    }

    /// Adds one grid point: the RMS are over the grid's equal steps.
    pub(super) fn add(&mut self, system: &Drivetrain, state: &State<'_>) {
        self.count += 1;
        for m in 0..self.force.len() {
            let f = system.mesh(m, state).force;
            self.force[m] += f;
            self.force_sq[m] += f * f;
        }
        for (s, a) in self.accel_sq.iter_mut().zip(state.a) {
            *s += a * a;
        }
    }

    /// The moments from the start to `t`.
    pub(super) fn close(&self, t: f64, monitor: &MeshMonitor) -> Moments {
        let span = (t - self.t0).max(f64::MIN_POSITIVE);
        let n = (self.count as f64).max(1.0);
        let now = totals(monitor);
        let meshes = (0..self.force.len())
            .map(|m| {
                let (i0, e0, c0) = self.start.get(m).copied().unwrap_or((0, 0.0, 0.0));
                let (i1, e1, c1) = now[m];
                [
                    (i1 - i0) as f64 / span,
                    (e1 - e0) / span,
                    ((c1 - c0) / span).clamp(0.0, 1.0),
                    self.force[m] / n,
                    self.force_sq[m] / n,
                ]
            })
            .collect();
        let a_sq = self.accel_sq.iter().map(|s| s / n).collect();
        Moments { meshes, a_sq }
    }
}
