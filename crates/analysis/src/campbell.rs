//! `clunk modes --campbell`: the Campbell diagram of a modal report, each contact regime's
//! natural frequencies against a reference shaft's speed, with the order lines
//! `f = k rpm / 60` and the speeds where they cross.
//!
//! The natural frequencies of a lumped driveline do not depend on its speed (no gyroscopic or
//! centrifugal terms), so each mode is a horizontal line and an order `k` excites it at
//! `rpm = 60 f / k`: the resonance speeds a run-up passes through (W. Campbell, Trans. ASME
//! 46, 1924, for turbine disks; the interference diagram of every order tracker). Rigid-body
//! modes (0 Hz) cross no order line and are left out.

use serde::Serialize;

use crate::Failure;
use crate::modes::Report;

/// Where an order line crosses a mode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Crossing {
    /// The order `k` (per revolution of the reference).
    pub order: f64,
    /// The regime, its index in the report's `regimes`.
    pub regime: usize,
    /// The mode, numbered as `clunk modes` numbers it in its regime (from 1, rigid-body modes
    /// first).
    pub mode: usize,
    /// Its undamped natural frequency (Hz).
    pub frequency_hz: f64,
    /// The speed at which the order reaches it, `60 f / k` (rpm).
    pub rpm: f64,
}

/// A Campbell diagram over a range of speeds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Campbell {
    /// The orders drawn.
    pub orders: Vec<f64>,
    /// The speed range (rpm), low and high.
    pub rpm: [f64; 2],
    /// Every crossing inside the range, by speed.
    pub crossings: Vec<Crossing>,
}

/// `--orders 2,4,0.5`: orders > 0.
///
/// # Errors
/// [`Failure::Flag`] naming `--orders` and the entry that is not an order.
pub fn parse_orders(text: &str) -> Result<Vec<f64>, Failure> {
    text.split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|k| k.is_finite() && *k > 0.0)
                .ok_or_else(|| Failure::flag("--orders", text, "orders > 0, as 2,4,0.5"))
        })
        .collect()
}

/// `--rpm LO:HI`: `0 <= LO < HI`, finite.
///
/// # Errors
/// [`Failure::Flag`] naming `--rpm`.
pub fn parse_range(text: &str) -> Result<[f64; 2], Failure> {
    let bad = || Failure::flag("--rpm", text, "LO:HI (rpm), 0 <= LO < HI");
    let (lo, hi) = text.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return Err(bad());
    }
    Ok([lo, hi])
}

/// The Campbell diagram of `report` for `orders` over `rpm`: every crossing of an order line
/// with an oscillating mode of a regime inside the range, by speed.
#[must_use]
pub fn campbell(report: &Report, orders: &[f64], rpm: [f64; 2]) -> Campbell {
    let mut crossings = Vec::new();
    for (regime, r) in report.regimes.iter().enumerate() {
        for (i, m) in r.modes.iter().enumerate() {
            if m.frequency_hz <= 0.0 {
                continue;
            }
            for &order in orders {
                let at = 60.0 * m.frequency_hz / order;
                if (rpm[0]..=rpm[1]).contains(&at) {
                    crossings.push(Crossing {
                        order,
                        regime,
                        mode: i + 1,
                        frequency_hz: m.frequency_hz,
                        rpm: at,
                    });
                }
            }
        }
    }
    crossings.sort_by(|a, b| a.rpm.total_cmp(&b.rpm));
    Campbell {
        orders: orders.to_vec(),
        rpm,
        crossings,
    }
}

impl Campbell {
    /// The crossings as a readable table.
    #[must_use]
    pub fn table(&self, report: &Report) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let orders: Vec<String> = self.orders.iter().map(f64::to_string).collect();
        let _ = writeln!(
            out,
            "\nCampbell diagram: orders {} from {} to {} rpm, {} crossings",
            orders.join(", "),
            self.rpm[0],
            self.rpm[1],
            self.crossings.len()
        );
        let _ = writeln!(
            out,
            "  {:>6}  {:>10}  {:>12}  regime, mode",
            "order", "rpm", "f (Hz)"
        );
        for c in &self.crossings {
            let _ = writeln!(
                out,
                "  {:>6}  {:>10.1}  {:>12.5}  {} {}, mode {}",
                c.order, c.rpm, c.frequency_hz, c.regime, report.regimes[c.regime].kind, c.mode
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_and_ranges_are_read_or_refused_naming_their_flag() {
        assert_eq!(parse_orders("2, 4,0.5").unwrap(), vec![2.0, 4.0, 0.5]);
        for bad in ["0", "2,-1", "two", "2,,4"] {
            let e = parse_orders(bad).unwrap_err().to_string();
            assert!(e.starts_with("--orders"), "{e}");
        }
        assert_eq!(parse_range("600:6000").unwrap(), [600.0, 6000.0]);
        for bad in ["600", "600:600", "-1:10", "a:b", "10:inf"] {
            let e = parse_range(bad).unwrap_err().to_string();
            assert!(e.starts_with("--rpm"), "{e}");
        }
    }
}
