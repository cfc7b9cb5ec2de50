//! What `clunk orbits` writes: the JSON of the branches, each point under the names `clunk
//! frf`'s CSV uses, and the CSV, one row per point.

use serde_json::{Map, Value, json};

use super::{Orbits, Point};
use crate::frf::MESH_COLUMNS;

impl Point {
    /// The largest multiplier's modulus.
    #[must_use]
    pub fn spectral_radius(&self) -> f64 {
        self.orbit
            .multipliers
            .iter()
            .map(|[re, im]| re.hypot(*im))
            .fold(0.0, f64::max)
    }

    /// The point as JSON: its orbit, stability and bifurcation, then the responses flat under
    /// `<dof>.u_amplitude` and `<mesh>.<quantity>`.
    #[must_use]
    pub fn json(&self) -> Value {
        let o = &self.orbit;
        let mut m = Map::new();
        m.insert("frequency_hz".into(), json!(o.frequency_hz));
        m.insert("grid".into(), json!(self.grid));
        m.insert("stable".into(), json!(o.stable));
        m.insert("multipliers".into(), json!(o.multipliers));
        m.insert("state".into(), json!({"dofs": o.dofs, "u": o.u, "v": o.v}));
        m.insert(
            "bifurcation".into(),
            json!(self.bifurcation.map(|b| b.name())),
        );
        m.insert("bifurcation_hz".into(), json!(self.bifurcation_hz));
        m.insert("regime".into(), json!(self.regime.name()));
        m.insert("iterations".into(), json!(o.iterations));
        m.insert("residual".into(), json!(o.residual));
        m.insert("events".into(), json!(o.events));
        for d in &self.dofs {
            m.insert(format!("{}.u_amplitude", d.name), json!(d.u_amplitude));
        }
        for r in &self.meshes {
            m.insert(format!("{}.regime", r.name), json!(r.regime.name()));
            for (q, x) in r.numbers() {
                m.insert(format!("{}.{q}", r.name), json!(x));
            }
            m.insert(
                format!("{}.poincare_delta", r.name),
                json!(r.poincare_delta),
            );
        }
        Value::Object(m)
    }
}

impl Orbits {
    /// The JSON: `{"model", "load", "periods", "branches": [{"start_hz", "ended",
    /// "points": [...]}]}`.
    #[must_use]
    pub fn json(&self) -> Value {
        json!({
            "model": self.model,
            "load": self.load,
            "periods": self.periods,
            "branches": self.branches.iter().map(|b| json!({
                "start_hz": b.start_hz,
                "ended": b.ended,
                "points": b.points.iter().map(Point::json).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        })
    }

    /// The CSV header: `branch,point,frequency_hz,grid,stable,spectral_radius,bifurcation,
    /// bifurcation_hz,regime`, then `<dof>.u_amplitude` per DOF and `clunk frf`'s mesh columns
    /// per mesh.
    #[must_use]
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = [
            "branch",
            "point",
            "frequency_hz",
            "grid",
            "stable",
            "spectral_radius",
            "bifurcation",
            "bifurcation_hz",
            "regime",
        ]
        .map(str::to_owned)
        .to_vec();
        if let Some(p) = self.branches.iter().flat_map(|b| &b.points).next() {
            h.extend(p.dofs.iter().map(|d| format!("{}.u_amplitude", d.name)));
            for m in &p.meshes {
                h.extend(MESH_COLUMNS.iter().map(|q| format!("{}.{q}", m.name)));
            }
        }
        h
    }

    /// The CSV rows, one per point, branch by branch in the order of the arclength.
    #[must_use]
    pub fn rows(&self) -> Vec<Vec<String>> {
        let mut rows = Vec::new();
        for (b, branch) in self.branches.iter().enumerate() {
            for (k, p) in branch.points.iter().enumerate() {
                let mut r = vec![
                    b.to_string(),
                    k.to_string(),
                    p.orbit.frequency_hz.to_string(),
                    p.grid.to_string(),
                    p.orbit.stable.to_string(),
                    p.spectral_radius().to_string(),
                    p.bifurcation.map_or("", |x| x.name()).to_owned(),
                    p.bifurcation_hz.map_or_else(String::new, |f| f.to_string()),
                    p.regime.name().to_owned(),
                ];
                r.extend(p.dofs.iter().map(|d| d.u_amplitude.to_string()));
                for m in &p.meshes {
                    r.extend(m.cells());
                }
                rows.push(r);
            }
        }
        rows
    }
}
