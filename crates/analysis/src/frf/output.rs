//! What a frequency response reports beside its points: the hysteresis bands where the two
//! sweeps differ, and the CSV of `clunk frf`.

use super::{BRANCH_DIFFERENCE, Band, Direction, Frf, Map, MeshResponse, Point};

/// The bands of consecutive frequencies where the up and down sweeps differ: in regime, in
/// period, or in a mesh's first-harmonic amplitude or a DOF's amplitude by more than
/// [`BRANCH_DIFFERENCE`] of the larger.
pub(super) fn bands(points: &[Point], frequencies: &[f64]) -> Vec<Band> {
    let find = |d: Direction, f: f64| {
        points
            .iter()
            .find(|p| p.direction == d && p.frequency_hz == f)
    };
    let differs = |a: &Point, b: &Point| {
        let amplitudes = |p: &Point| -> Vec<f64> {
            p.meshes
                .iter()
                .map(|m| m.delta_h1_amplitude)
                .chain(p.dofs.iter().map(|d| d.u_amplitude))
                .collect()
        };
        a.regime != b.regime
            || a.period != b.period
            || amplitudes(a)
                .iter()
                .zip(amplitudes(b))
                .any(|(x, y)| (x - y).abs() > BRANCH_DIFFERENCE * x.abs().max(y.abs()))
    };
    let flags: Vec<bool> = frequencies
        .iter()
        .map(
            |&f| match (find(Direction::Up, f), find(Direction::Down, f)) {
                (Some(a), Some(b)) => differs(a, b),
                _ => false,
            },
        )
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < flags.len() {
        if !flags[k] {
            k += 1;
            continue;
        }
        let first = k;
        while k + 1 < flags.len() && flags[k + 1] {
            k += 1;
        }
        let (lo, hi) = (frequencies[first], frequencies[k]);
        out.push(Band {
            from_hz: lo,
            to_hz: hi,
            up_jump_hz: [hi, frequencies.get(k + 1).copied().unwrap_or(hi)],
            down_jump_hz: [first.checked_sub(1).map_or(lo, |i| frequencies[i]), lo],
        });
        k += 1;
    }
    out
}

impl Frf {
    /// The CSV header: `direction,frequency_hz,regime,period,periods_to_settle,steps_per_period`,
    /// then `<dof>.u_amplitude` per DOF and the mesh columns per mesh.
    #[must_use]
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = [
            "direction",
            "frequency_hz",
            "regime",
            "period",
            "periods_to_settle",
            "steps_per_period",
        ]
        .map(str::to_owned)
        .to_vec();
        if let Some(p) = self.points.first() {
            h.extend(p.dofs.iter().map(|d| format!("{}.u_amplitude", d.name)));
            for m in &p.meshes {
                for q in MESH_COLUMNS {
                    h.push(format!("{}.{q}", m.name));
                }
            }
        }
        h
    }

    /// The CSV rows, one per point: the period is `aperiodic` for a response that did not
    /// settle, the Poincaré deltas are separated by spaces.
    #[must_use]
    pub fn rows(&self) -> Vec<Vec<String>> {
        self.points
            .iter()
            .map(|p| {
                let mut r = vec![
                    p.direction.name().to_owned(),
                    p.frequency_hz.to_string(),
                    p.regime.name().to_owned(),
                    p.period
                        .map_or_else(|| "aperiodic".to_owned(), |n| n.to_string()),
                    p.periods_to_settle.to_string(),
                    p.steps_per_period.to_string(),
                ];
                r.extend(p.dofs.iter().map(|d| d.u_amplitude.to_string()));
                for m in &p.meshes {
                    r.extend(m.cells());
                }
                r
            })
            .collect()
    }
}

/// The per-mesh CSV columns, after `<mesh>.`.
pub const MESH_COLUMNS: [&str; 9] = [
    "regime",
    "delta_min",
    "delta_max",
    "delta_rms",
    "force_max",
    "impacts_per_period",
    "delta_h1_amplitude",
    "delta_h1_phase",
    "poincare_delta",
];

impl MeshResponse {
    /// The numbers of [`MESH_COLUMNS`], between the regime and the Poincaré deltas, by name.
    #[must_use]
    pub fn numbers(&self) -> [(&'static str, f64); 7] {
        [
            ("delta_min", self.delta_min),
            ("delta_max", self.delta_max),
            ("delta_rms", self.delta_rms),
            ("force_max", self.force_max),
            ("impacts_per_period", self.impacts_per_period),
            ("delta_h1_amplitude", self.delta_h1_amplitude),
            ("delta_h1_phase", self.delta_h1_phase),
        ]
    }

    /// Its CSV cells under [`MESH_COLUMNS`]: the Poincaré deltas separated by spaces.
    #[must_use]
    pub fn cells(&self) -> Vec<String> {
        let mut r = vec![self.regime.name().to_owned()];
        r.extend(self.numbers().iter().map(|(_, x)| x.to_string()));
        r.push(
            self.poincare_delta
                .iter()
                .map(f64::to_string)
                .collect::<Vec<_>>()
                .join(" "),
        );
        r
    }
}

impl Map {
    /// The CSV header: the number's path, then [`Frf::header`].
    #[must_use]
    pub fn header(&self) -> Vec<String> {
        let mut h = vec![self.param.clone()];
        h.extend(self.responses.first().map(Frf::header).unwrap_or_default());
        h
    }

    /// The CSV rows: each response's rows after its value.
    #[must_use]
    pub fn rows(&self) -> Vec<Vec<String>> {
        self.values
            .iter()
            .zip(&self.responses)
            .flat_map(|(x, r)| {
                r.rows().into_iter().map(move |row| {
                    let mut full = vec![x.to_string()];
                    full.extend(row);
                    full
                })
            })
            .collect()
    }
}
