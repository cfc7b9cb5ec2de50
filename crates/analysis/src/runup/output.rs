//! A run-up's columns and rows: the order amplitudes of every signal, the rattle metrics of
//! every mesh and DOF, the ramp's bins, and the CSV.

use drivetrain::Drivetrain;
use metrics::TrackedWindow;

use super::watch::{Moments, Settled};
use super::{MESH_METRICS, Row, Runup, Spec};

/// An order's name in a column: its decimal point written `_` (`0_5` for 0.5).
fn order_name(k: f64) -> String {
    format!("{k}").replace('.', "_")
}

/// The value columns: `<signal>_order<k>` for every signal and order, then every mesh's
/// [`MESH_METRICS`], then every DOF's `a_rms`.
pub(super) fn columns(system: &Drivetrain, signals: &[String], orders: &[f64]) -> Vec<String> {
    let mut out = Vec::new();
    for s in signals {
        out.extend(
            orders
                .iter()
                .map(|&k| format!("{s}_order{}", order_name(k))),
        );
    }
    for mesh in system.mesh_names() {
        out.extend(MESH_METRICS.iter().map(|q| format!("{mesh}.{q}")));
    }
    out.extend(system.dof_names().iter().map(|d| format!("{d}.a_rms")));
    out
}

/// Where each of `orders` is among the spectrum's lines `lines`.
pub(super) fn picks(orders: &[f64], lines: &[f64]) -> Vec<usize> {
    orders
        .iter()
        .map(|k| {
            lines
                .iter()
                .position(|l| (l - k).abs() <= 1e-9 * k)
                .unwrap_or(0)
        })
        .collect()
}

/// Each signal's amplitudes at the lines `picks` of `window`, signal by signal.
pub(super) fn amplitudes(window: &TrackedWindow, picks: &[usize]) -> Vec<Vec<f64>> {
    window
        .amplitude
        .iter()
        .map(|a| picks.iter().map(|&j| a[j]).collect())
        .collect()
}

/// A row's values: the amplitudes flattened signal by signal, then the metrics, each mesh's
/// rattle index being its driven gear's acceleration RMS.
pub(super) fn values(system: &Drivetrain, amplitudes: &[Vec<f64>], moments: &Moments) -> Vec<f64> {
    let mut out: Vec<f64> = amplitudes.iter().flatten().copied().collect();
    let a_rms = moments.a_rms();
    for m in 0..moments.meshes.len() {
        out.extend_from_slice(&moments.mesh_metrics(m));
        let driven = system.elements().meshes.items[m].gears()[1].0;
        out.push(a_rms[driven]);
    }
    out.extend_from_slice(&a_rms);
    out
}

/// How a speed settled, as its row says it.
pub(super) fn settled_by(s: Option<Settled>) -> Option<&'static str> {
    s.map(|s| match s {
        Settled::Periodic => "periodic",
        Settled::Statistics => "statistics",
    })
}

/// The peak over each bin of every signal's amplitudes at every line: the tracked windows
/// (one common cycle of the orders each) binned by their mean speed.
fn binned(
    windows: &[TrackedWindow],
    (lo, hi, bins): (f64, f64, usize),
) -> Vec<Option<Vec<Vec<f64>>>> {
    let width = (hi - lo) / bins as f64;
    let mut out: Vec<Option<Vec<Vec<f64>>>> = vec![None; bins];
    for w in windows {
        let b = (((w.rpm - lo) / width).floor().max(0.0) as usize).min(bins - 1);
        match &mut out[b] {
            None => out[b] = Some(w.amplitude.clone()),
            Some(peaks) => {
                for (p, a) in peaks.iter_mut().flatten().zip(w.amplitude.iter().flatten()) {
                    *p = p.max(*a);
                }
            }
        }
    }
    out
}

/// The rows of a ramp, one per bin of the reference's speed, by speed: each bin's metrics,
/// the peak of each order over its windows, and its spectrum.
pub(super) fn ramp_rows(
    system: &Drivetrain,
    (bins_metrics, windows): (Vec<Option<Moments>>, Vec<TrackedWindow>),
    spec: &Spec,
    lines: &[f64],
    (lo, hi, bins): (f64, f64, usize),
    (settled, cycles_to_settle): (Option<Settled>, u64),
) -> Vec<Row> {
    let (low, high) = (lo.min(hi), lo.max(hi));
    let peaks = binned(&windows, (low, high, bins));
    let picks = picks(&spec.orders, lines);
    let width = (high - low) / bins as f64;
    (0..bins)
        .map(|b| {
            let mut row = Row {
                rpm: low + (b as f64 + 0.5) * width,
                settled: settled.is_some(),
                settled_by: settled_by(settled),
                cycles_to_settle,
                failure: None,
                values: Vec::new(),
                spectra: Vec::new(),
            };
            match (&peaks[b], &bins_metrics[b]) {
                (Some(spectra), Some(metrics)) => {
                    let a: Vec<Vec<f64>> = spectra
                        .iter()
                        .map(|s| picks.iter().map(|&j| s[j]).collect())
                        .collect();
                    row.values = values(system, &a, metrics);
                    row.spectra = spectra.clone();
                }
                _ => {
                    row.failure = Some(
                        "no whole cycle of the orders falls in this bin: fewer --bins or a \
                         longer ramp"
                            .into(),
                    );
                }
            }
            row
        })
        .collect()
}

/// The rows of a ramp that has none to show: every bin's with `why`.
pub(super) fn failed_rows((lo, hi, bins): (f64, f64, usize), why: &str) -> Vec<Row> {
    let (low, high) = (lo.min(hi), lo.max(hi));
    let width = (high - low) / bins as f64;
    (0..bins)
        .map(|b| Row {
            rpm: low + (b as f64 + 0.5) * width,
            settled: false,
            settled_by: None,
            cycles_to_settle: 0,
            failure: Some(why.to_owned()),
            values: Vec::new(),
            spectra: Vec::new(),
        })
        .collect()
}

/// A ramp that stopped in bin `reached`: that bin (its values are over the part it ran) and
/// every bin beyond it, in the ramp's direction (`down`: decreasing speed), say why.
pub(super) fn mark_stopped(rows: &mut [Row], reached: usize, down: bool, why: &str) {
    for (b, row) in rows.iter_mut().enumerate() {
        let beyond = if down { b <= reached } else { b >= reached };
        if beyond {
            row.failure = Some(why.to_owned());
        }
    }
}

fn number(x: f64) -> String {
    ryu::Buffer::new().format(x).to_owned()
}

impl Runup {
    /// The CSV header: `rpm`, `settled`, `settled_by`, `cycles_to_settle`, the value columns,
    /// and `failure`.
    #[must_use]
    pub fn header(&self) -> Vec<String> {
        let mut h: Vec<String> = ["rpm", "settled", "settled_by", "cycles_to_settle"]
            .map(String::from)
            .to_vec();
        h.extend(self.columns.iter().cloned());
        h.push("failure".into());
        h
    }

    /// The CSV rows: a failed speed's value cells empty and its reason last.
    #[must_use]
    pub fn rows(&self) -> Vec<Vec<String>> {
        self.rows
            .iter()
            .map(|r| {
                let mut cells = vec![
                    number(r.rpm),
                    r.settled.to_string(),
                    r.settled_by.unwrap_or("").to_owned(),
                    r.cycles_to_settle.to_string(),
                ];
                if r.values.len() == self.columns.len() {
                    cells.extend(r.values.iter().map(|&x| number(x)));
                } else {
                    cells.extend(std::iter::repeat_n(String::new(), self.columns.len()));
                }
                cells.push(r.failure.clone().unwrap_or_default());
                cells
            })
            .collect()
    }

    /// The number of rows whose run failed.
    #[must_use]
    pub fn failures(&self) -> usize {
        self.rows.iter().filter(|r| r.failure.is_some()).count()
    }
}
