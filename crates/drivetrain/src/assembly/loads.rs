//! The loads of a drivetrain: signals of time summed per DOF, torques of a DOF's own angle
//! (`orders`, `angle_table`) with their work, and the drives' reactions.

use integrator::{Residual, Side, State};

use super::Drivetrain;
use crate::Signal;

impl Drivetrain {
    /// The model's loads summed per DOF, when none of them varies in time.
    pub(crate) fn steady_loads(&self) -> Option<Vec<f64>> {
        let constant = |s: &Signal| matches!(s, Signal::Constant { .. });
        self.loads.iter().all(|(_, s)| constant(s)).then(|| {
            let mut f = vec![0.0; self.inertia.len()];
            self.model_loads(0.0, Side::After, &mut f);
            f
        })
    }

    /// The angle loads that act (those on a DOF whose loads an input has not replaced),
    /// each with its value and slope at `u`.
    pub(super) fn angle_loads_at<'a>(
        &'a self,
        u: &'a [f64],
    ) -> impl Iterator<Item = (usize, (f64, f64))> + 'a {
        self.angle_loads
            .iter()
            .filter(|(i, _)| !self.replaced.get(*i).copied().unwrap_or(false))
            .filter_map(|(i, s)| s.of_angle(u[*i]).map(|x| (*i, x)))
    }

    /// Whether a drive prescribes a DOF's motion.
    #[must_use]
    pub fn driven(&self) -> bool {
        !self.drives.is_empty()
    }

    /// The driven DOFs, in the order of [`Drivetrain::drive_torques`].
    pub fn drive_dofs(&self) -> impl Iterator<Item = usize> + '_ {
        self.drives.iter().map(|(i, _)| *i)
    }

    /// The drives' names, in the order of [`Drivetrain::drive_torques`] (by DOF).
    #[must_use]
    pub fn drive_names(&self) -> Vec<&str> {
        self.drives.iter().map(|(_, d)| d.name.as_str()).collect()
    }

    /// Each drive's reaction at `state` (N m), the torque its prescribed motion takes,
    /// `J a_i + P_i(u, v) - F_i(t)` on its DOF `i` (seed eq. 1 solved for the missing torque),
    /// into `out`; `p` is room for the internal force.
    ///
    /// # Panics
    /// If `p` is shorter than [`Residual::dim`] or `out` than the drives.
    pub fn drive_torques(&self, state: &State<'_>, p: &mut [f64], out: &mut [f64]) {
        self.internal_force(&state.at(), state.u, state.v, p);
        for (r, (i, _)) in out.iter_mut().zip(&self.drives) {
            *r = self.inertia[*i] * state.a[*i] + p[*i];
        }
        // Loads on a driven DOF are refused by validation; an input set from outside on one
        // is taken off its reaction.
        if let Some(inputs) = &self.inputs {
            for (r, (i, _)) in out.iter_mut().zip(&self.drives) {
                *r -= inputs[*i];
            }
        }
    }

    /// Whether a load depends on its DOF's angle (`orders`, `angle_table`).
    #[must_use]
    pub fn angle_loaded(&self) -> bool {
        !self.angle_loads.is_empty()
    }

    /// The work of the angle loads over a step from `u0` to `u1` (J), by the trapezoidal rule
    /// as the step balanced them: with average acceleration, the discrete energy identity
    /// (see [`crate::EnergyLedger`]) then holds for them exactly.
    #[must_use]
    pub fn angle_load_work(&self, u0: &[f64], u1: &[f64]) -> f64 {
        let at0 = self.angle_loads_at(u0);
        let at1 = self.angle_loads_at(u1);
        0.5 * at0
            .zip(at1)
            .map(|((i, (s0, _)), (_, (s1, _)))| (u1[i] - u0[i]) * (s0 + s1))
            .sum::<f64>()
    }

    /// Takes the angle loads' tangent `-ds/du` back out of the stiffness `k` at `u`: the
    /// modes are the driveline's, and a torque periodic in the angle averages out over a
    /// revolution.
    pub(crate) fn without_angle_tangent(&self, u: &[f64], k: &mut dyn FnMut(usize, f64)) {
        for (i, (_, slope)) in self.angle_loads_at(u) {
            k(i, slope);
        }
    }

    pub(super) fn loads_into(&self, t: f64, side: Side, f: &mut [f64]) {
        match &self.steady {
            Some(steady) => f.copy_from_slice(steady),
            None => self.model_loads(t, side, f),
        }
        if let Some(inputs) = &self.inputs {
            for (fi, x) in f.iter_mut().zip(inputs) {
                *fi += x;
            }
        }
    }

    /// The model's own loads at `t` into `f` (those not replaced by an input), each signal
    /// evaluated.
    fn model_loads(&self, t: f64, side: Side, f: &mut [f64]) {
        f.fill(0.0);
        for (i, s) in &self.loads {
            if self.replaced.get(*i).copied().unwrap_or(false) {
                continue;
            }
            f[*i] += match side {
                Side::After => s.eval(t),
                Side::Before => s.eval_before(t),
            };
        }
    }
}
