//! Watching one frequency's run: the samples of the last periods, the Poincaré map and its
//! periodicity, and the response over the steady period(s).

use std::collections::VecDeque;
use std::ops::ControlFlow;

use drivetrain::Drivetrain;
use integrator::{Event, Observer, Run, State, Substep};

use super::{
    Direction, DofResponse, MAX_PERIOD, MeshResponse, POINCARE_KEPT, Point, Regime, Section,
};

/// Watches a run period by period: the samples of the last [`MAX_PERIOD`] periods, the
/// Poincaré points, and whether the map has become periodic.
pub(super) struct Watch {
    steps: u64,
    tol: f64,
    omega: f64,
    phase: f64,
    dofs: usize,
    meshes: usize,
    /// The current period's rows `[t, u.., delta.., force.., contact..]`, its first row the
    /// previous period's last.
    rows: Vec<f64>,
    /// The last periods' rows, newest last.
    periods: VecDeque<Vec<f64>>,
    /// The Poincaré map's coordinates (element deflections, then velocities) at each period
    /// boundary, newest last, and each period's peak-to-peak of them.
    sections: VecDeque<Vec<f64>>,
    spans: VecDeque<Vec<f64>>,
    /// The current period's lowest and highest value of each map coordinate.
    low: Vec<f64>,
    high: Vec<f64>,
    /// The states at the period boundaries, newest last.
    states: VecDeque<Section>,
    coordinates: usize,
    buffer: Vec<f64>,
    done: u32,
    settled: Option<u32>,
}

impl Watch {
    pub(super) fn new(system: &Drivetrain, steps: u64, tol: f64, omega: f64, phase: f64) -> Self {
        let mut coordinates = 0;
        system.element_coordinates(&vec![0.0; system.dof_names().len()], &mut |_| {
            coordinates += 1
        });
        let size = coordinates + system.dof_names().len();
        Self {
            steps,
            tol,
            omega,
            phase,
            dofs: system.dof_names().len(),
            meshes: system.mesh_names().len(),
            rows: Vec::new(),
            periods: VecDeque::new(),
            sections: VecDeque::new(),
            spans: VecDeque::new(),
            low: vec![f64::INFINITY; size],
            high: vec![f64::NEG_INFINITY; size],
            states: VecDeque::new(),
            coordinates,
            buffer: Vec::with_capacity(size),
            done: 0,
            settled: None,
        }
    }

    fn width(&self) -> usize {
        1 + self.dofs + 3 * self.meshes
    }

    fn record(&mut self, system: &Drivetrain, state: &State<'_>) {
        self.rows.push(state.t);
        self.rows.extend_from_slice(state.u);
        // The mesh columns in place: every delta, then every force, then every contact state.
        let at = self.rows.len();
        self.rows.resize(at + 3 * self.meshes, 0.0);
        for m in 0..self.meshes {
            let r = system.mesh(m, state);
            self.rows[at + m] = r.delta;
            self.rows[at + self.meshes + m] = r.force;
            self.rows[at + 2 * self.meshes + m] = f64::from(r.contact.as_i8());
        }
        self.map_coordinates(system, state);
        for (i, x) in self.buffer.iter().enumerate() {
            self.low[i] = self.low[i].min(*x);
            self.high[i] = self.high[i].max(*x);
        }
    }

    fn map_coordinates(&mut self, system: &Drivetrain, state: &State<'_>) {
        let mut x = std::mem::take(&mut self.buffer);
        x.clear();
        system.element_coordinates(state.u, &mut |c| x.push(c));
        x.extend_from_slice(state.v);
        self.buffer = x;
    }

    fn section(&mut self, system: &Drivetrain, state: &State<'_>) {
        self.map_coordinates(system, state);
        self.sections.push_back(self.buffer.clone());
        if self.sections.len() > MAX_PERIOD + 1 {
            self.sections.pop_front();
        }
        self.states.push_back(Section {
            u: state.u.to_vec(),
            v: state.v.to_vec(),
        });
        if self.states.len() > POINCARE_KEPT {
            self.states.pop_front();
        }
    }

    /// The smallest `n` for which the newest Poincaré point repeats the one `n` periods back
    /// within the tolerance, relative to each coordinate's peak-to-peak over those periods
    /// (floored at `1e-6` of its value and of the largest peak-to-peak of its group).
    fn period(&self) -> Option<u32> {
        let k = self.sections.len() - 1;
        let newest = &self.sections[k];
        let group_floor = |range: std::ops::Range<usize>, spans: &[&Vec<f64>]| {
            1e-6 * spans
                .iter()
                .flat_map(|s| s[range.clone()].iter().copied())
                .fold(0.0f64, f64::max)
        };
        let distance = |n: usize| {
            let back = &self.sections[k - n];
            let spans: Vec<&Vec<f64>> = self.spans.iter().rev().take(n).collect();
            let floors = [
                group_floor(0..self.coordinates, &spans),
                group_floor(self.coordinates..newest.len(), &spans),
            ];
            (0..newest.len())
                .map(|j| {
                    let span = spans.iter().map(|s| s[j]).fold(0.0f64, f64::max);
                    let floor = floors[usize::from(j >= self.coordinates)];
                    let scale = span
                        .max(1e-6 * newest[j].abs())
                        .max(floor)
                        .max(f64::MIN_POSITIVE);
                    (newest[j] - back[j]).abs() / scale
                })
                .fold(0.0f64, f64::max)
        };
        let d: Vec<f64> = (1..=MAX_PERIOD.min(k)).map(distance).collect();
        let n = d.iter().position(|&x| x <= self.tol)? + 1;
        // A period-n orbit must be clearly not of a period dividing n; a transient that has
        // nearly died out can pass at n before it passes at 1.
        let distinct = (1..n)
            .filter(|m| n % m == 0)
            .all(|m| d[m - 1] > 100.0 * self.tol);
        distinct.then_some(n as u32)
    }

    /// The point over the steady period(s), or the last ones for a response that did not
    /// settle.
    pub(super) fn point(
        &self,
        system: &Drivetrain,
        direction: Direction,
        f: f64,
        limit: u32,
    ) -> Point {
        let n = self
            .settled
            .map_or(self.periods.len().min(MAX_PERIOD), |n| n as usize)
            .max(1);
        let w = self.width();
        let mut rows: Vec<&[f64]> = Vec::new();
        for (i, period) in self.periods.iter().rev().take(n).rev().enumerate() {
            let skip = usize::from(i > 0);
            rows.extend(period.chunks_exact(w).skip(skip));
        }
        let (t0, t1) = (rows[0][0], rows[rows.len() - 1][0]);
        let span = (t1 - t0).max(f64::MIN_POSITIVE);
        let dofs = (0..self.dofs)
            .map(|i| {
                let (u0, u1) = (rows[0][1 + i], rows[rows.len() - 1][1 + i]);
                let drift = |r: &[f64]| r[1 + i] - u0 - (u1 - u0) * (r[0] - t0) / span;
                let (lo, hi) = bounds(rows.iter().map(|r| drift(r)));
                DofResponse {
                    name: system.dof_names()[i].clone(),
                    u_amplitude: 0.5 * (hi - lo),
                }
            })
            .collect();
        let kept = self.settled.map_or(self.states.len(), |n| n as usize);
        let poincare: Vec<Section> = self.states.iter().rev().take(kept).rev().cloned().collect();
        let meshes: Vec<MeshResponse> = (0..self.meshes)
            .map(|m| self.mesh_response(system, m, &rows, n, &poincare))
            .collect();
        Point {
            direction,
            frequency_hz: f,
            regime: meshes
                .iter()
                .map(|m| m.regime)
                .max()
                .unwrap_or(Regime::NoImpact),
            period: self.settled,
            periods_to_settle: if self.settled.is_some() {
                self.done
            } else {
                limit
            },
            steps_per_period: self.steps,
            dofs,
            meshes,
            poincare,
        }
    }

    fn mesh_response(
        &self,
        system: &Drivetrain,
        m: usize,
        rows: &[&[f64]],
        periods: usize,
        poincare: &[Section],
    ) -> MeshResponse {
        let base = 1 + self.dofs;
        let delta = |r: &[f64]| r[base + m];
        let force = |r: &[f64]| r[base + self.meshes + m];
        let contact = |r: &[f64]| r[base + 2 * self.meshes + m];
        let (lo, hi) = bounds(rows.iter().map(|r| delta(r)));
        // Trapezoidal means over the (unevenly sampled, at events) window.
        let (mut area, mut square, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
        let (mut drive, mut back) = (0, 0);
        for pair in rows.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let h = b[0] - a[0];
            let (da, db) = (delta(a), delta(b));
            area += 0.5 * h * (da + db);
            square += 0.5 * h * (da * da + db * db);
            let x = |r: &[f64]| self.omega * r[0] + self.phase;
            s += 0.5 * h * (da * x(a).sin() + db * x(b).sin());
            c += 0.5 * h * (da * x(a).cos() + db * x(b).cos());
            if contact(a) == 0.0 {
                if contact(b) > 0.0 {
                    drive += 1;
                } else if contact(b) < 0.0 {
                    back += 1;
                }
            }
        }
        let span = rows[rows.len() - 1][0] - rows[0][0];
        let mean = area / span;
        let (s, c) = (2.0 * s / span, 2.0 * c / span);
        MeshResponse {
            name: system.mesh_names()[m].clone(),
            regime: Regime::of(drive, back),
            delta_min: lo,
            delta_max: hi,
            delta_rms: (square / span - mean * mean).max(0.0).sqrt(),
            force_max: rows.iter().fold(0.0f64, |x, r| x.max(force(r).abs())),
            impacts_per_period: f64::from(drive + back) / periods as f64,
            delta_h1_amplitude: s.hypot(c),
            delta_h1_phase: c.atan2(s),
            poincare_delta: poincare.iter().map(|p| system.delta(m, &p.u)).collect(),
        }
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    })
}

impl Observer<Drivetrain> for &mut Watch {
    fn initial(&mut self, system: &Drivetrain, _run: &Run, state: &State<'_>) -> ControlFlow<()> {
        self.record(system, state);
        self.section(system, state);
        ControlFlow::Continue(())
    }

    fn substep(&mut self, system: &Drivetrain, step: &Substep<'_>) {
        self.record(system, &step.end);
    }

    fn event(&mut self, system: &Drivetrain, _event: &Event, state: &State<'_>) -> ControlFlow<()> {
        self.record(system, state);
        ControlFlow::Continue(())
    }

    fn step(&mut self, system: &Drivetrain, step: u64, state: &State<'_>) -> ControlFlow<()> {
        if !step.is_multiple_of(self.steps) {
            return ControlFlow::Continue(());
        }
        self.done += 1;
        let w = self.width();
        let last = self.rows[self.rows.len() - w..].to_vec();
        self.periods
            .push_back(std::mem::replace(&mut self.rows, last));
        if self.periods.len() > MAX_PERIOD {
            self.periods.pop_front();
        }
        let span: Vec<f64> = self
            .high
            .iter()
            .zip(&self.low)
            .map(|(h, l)| h - l)
            .collect();
        self.spans.push_back(span);
        if self.spans.len() > MAX_PERIOD {
            self.spans.pop_front();
        }
        self.low.fill(f64::INFINITY);
        self.high.fill(f64::NEG_INFINITY);
        self.section(system, state);
        match self.period() {
            Some(n) => {
                self.settled = Some(n);
                ControlFlow::Break(())
            }
            None => ControlFlow::Continue(()),
        }
    }
}
