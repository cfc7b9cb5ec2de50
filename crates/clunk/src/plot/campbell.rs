//! The Campbell diagram of `clunk modes --json --campbell`: each regime's natural frequencies
//! against speed, the order lines `f = k rpm / 60`, and a mark at every speed where an order
//! meets a mode.

use std::path::Path;

use plot::{Curve, PALETTE, Panel};

use crate::Error;

/// The diagram's panel. The mixed combinations of mesh states are left out, as in the
/// spectrum's marks: their modes lie between the engaged and free regimes'.
pub fn panels(path: &Path) -> Result<Vec<Panel>, Error> {
    let bad = |why: String| Error::Content {
        flag: None,
        path: path.to_path_buf(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "expected clunk modes --json --campbell output: {e}"
        ))
    })?;
    let diagram = &json["campbell"];
    let (Some(orders), Some([lo, hi])) = (
        diagram["orders"].as_array(),
        diagram["rpm"]
            .as_array()
            .and_then(|r| {
                r.iter()
                    .map(serde_json::Value::as_f64)
                    .collect::<Option<Vec<_>>>()
            })
            .and_then(|r| <[f64; 2]>::try_from(r).ok()),
    ) else {
        return Err(bad(
            "expected a \"campbell\" object with its orders and rpm (clunk modes --json --campbell)"
                .into(),
        ));
    };
    let regimes = json["regimes"].as_array().cloned().unwrap_or_default();
    let shown = |r: usize| regimes.get(r).is_some_and(|g| g["kind"] != "combination");
    let (mut curves, top) = mode_lines(&regimes, &shown, [lo, hi], max_order(orders));
    for (i, k) in orders
        .iter()
        .filter_map(serde_json::Value::as_f64)
        .enumerate()
    {
        curves.push(Curve {
            label: format!("order {k}"),
            color: PALETTE[i % PALETTE.len()],
            dashed: false,
            dots: false,
            points: vec![(lo, k * lo / 60.0), (hi, k * hi / 60.0)],
        });
    }
    let marks = diagram["crossings"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|c| {
            let r = usize::try_from(c["regime"].as_u64()?).ok()?;
            let rpm = c["rpm"].as_f64()?;
            let kind = regimes[r]["kind"].as_str()?;
            shown(r).then(|| {
                let (k, m) = (&c["order"], &c["mode"]);
                (rpm, format!("order {k} x {kind} mode {m}: {rpm:.0} rpm"))
            })
        })
        .collect();
    let name = json["model"].as_str().unwrap_or("model");
    Ok(vec![Panel {
        title: format!("{name}: Campbell diagram ({top:.0} Hz and below)"),
        x_desc: "speed of the reference shaft (rpm)".into(),
        y_desc: "frequency (Hz)".into(),
        curves,
        marks,
        ..Panel::default()
    }])
}

/// The oscillating modes of the regimes `shown` as horizontal lines over the speed range,
/// up to the highest order's reach there, and the highest frequency drawn.
fn mode_lines(
    regimes: &[serde_json::Value],
    shown: &dyn Fn(usize) -> bool,
    [lo, hi]: [f64; 2],
    highest: f64,
) -> (Vec<Curve>, f64) {
    let mut curves = Vec::new();
    let mut top: f64 = 0.0;
    for (r, regime) in regimes.iter().enumerate().filter(|(r, _)| shown(*r)) {
        let kind = regime["kind"].as_str().unwrap_or("?");
        let modes = regime["modes"].as_array().into_iter().flatten();
        for (i, f) in modes.filter_map(|m| m["frequency_hz"].as_f64()).enumerate() {
            if f > 0.0 && f * 60.0 <= hi * highest {
                top = top.max(f);
                curves.push(Curve {
                    label: format!("{kind} mode {}: {f:.1} Hz", i + 1),
                    color: PALETTE[r % PALETTE.len()],
                    dashed: true,
                    dots: false,
                    points: vec![(lo, f), (hi, f)],
                });
            }
        }
    }
    (curves, top)
}

fn max_order(orders: &[serde_json::Value]) -> f64 {
    orders
        .iter()
        .filter_map(serde_json::Value::as_f64)
        .fold(0.0, f64::max)
}
