//! Sweep tables as CSV files: written through `FILE.partial`, the shards of a sweep joined
//! (`clunk merge`), and the samples of a design (`clunk sample`) read back for `sweep --samples`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use analysis::study::ParamPath;

use crate::{Error, files};

/// The samples file of `clunk sample` (`--samples`): its paths (the columns after `sample`)
/// and one row of values per sample, the samples numbered 0, 1, ... in order.
///
/// # Errors
/// [`Error::Content`] naming `--samples`, the file, and the row and column that are not what
/// they should be; a path that does not parse, as for `--param`.
pub fn read_samples(path: &Path) -> Result<(Vec<ParamPath>, Vec<Vec<f64>>), Error> {
    let bad = |why: String| Error::Content {
        flag: Some("--samples"),
        path: path.to_path_buf(),
        why,
    };
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    let header = r.headers().map_err(|e| bad(e.to_string()))?.clone();
    if header.get(0) != Some("sample") || header.len() < 2 {
        return Err(bad(
            "expected a samples file (clunk sample), whose columns are sample and the paths".into(),
        ));
    }
    let params = header
        .iter()
        .skip(1)
        .map(str::parse)
        .collect::<Result<Vec<ParamPath>, _>>()?;
    let mut values = Vec::new();
    for (i, record) in r.records().enumerate() {
        let record = record.map_err(|e| bad(format!("row {}: {e}", i + 1)))?;
        if record.get(0).and_then(|s| s.parse::<usize>().ok()) != Some(i) {
            return Err(bad(format!(
                "row {}: expected sample {i}, found {:?}",
                i + 1,
                record.get(0).unwrap_or_default()
            )));
        }
        let row = params
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let cell = record.get(j + 1).unwrap_or_default();
                cell.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        bad(format!(
                            "row {}: {p}: expected a finite number, found {cell:?}",
                            i + 1
                        ))
                    })
            })
            .collect::<Result<Vec<f64>, _>>()?;
        values.push(row);
    }
    if values.is_empty() {
        return Err(bad("expected at least one sample".into()));
    }
    Ok((params, values))
}

/// Writes `header` and `rows` to `out` through `out.partial`, renamed when complete.
///
/// # Errors
/// [`Error::Output`] for a directory, [`Error::Io`] when writing fails.
pub fn write_csv(out: &Path, header: &[String], rows: &[Vec<String>]) -> Result<(), Error> {
    files::check_output("--out", out)?;
    let partial = files::partial_path(out);
    let fail = |source| Error::Csv {
        path: partial.clone(),
        source,
    };
    let mut w = csv::Writer::from_path(&partial).map_err(fail)?;
    w.write_record(header).map_err(fail)?;
    for r in rows {
        w.write_record(r).map_err(fail)?;
    }
    w.flush().map_err(Error::io("write", &partial))?;
    drop(w);
    std::fs::rename(&partial, out).map_err(Error::moving(&partial, out))
}

/// Writes the table to `out` ([`write_csv`]), or to standard output without one.
///
/// # Errors
/// Those of [`write_csv`], or a closed standard output.
pub fn write_table(
    out: Option<&Path>,
    header: &[String],
    rows: &[Vec<String>],
) -> Result<(), Error> {
    if let Some(out) = out {
        return write_csv(out, header, rows);
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    for row in std::iter::once(header).chain(rows.iter().map(Vec::as_slice)) {
        w.write_record(row).expect("a table in memory is written");
    }
    let bytes = w.into_inner().expect("a table in memory is flushed");
    crate::print_out(&String::from_utf8_lossy(&bytes))
}

/// Joins the shards of a sweep into one table in run order, checking that no run is
/// missing or duplicated and that all shards have the same columns.
///
/// # Errors
/// [`Error::Content`] naming the shard and what was found, [`Error::Merge`] for shards that
/// do not make one sweep.
pub fn merge(shards: &[PathBuf]) -> Result<(Vec<String>, Vec<Vec<String>>), Error> {
    let mut header: Option<(csv::StringRecord, &Path)> = None;
    let mut runs: Option<usize> = None;
    let mut rows: BTreeMap<usize, (csv::StringRecord, &Path)> = BTreeMap::new();
    for path in shards {
        let bad = |why: String| Error::Content {
            flag: None,
            path: path.clone(),
            why,
        };
        let mut r =
            csv::Reader::from_path(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
        let h = r.headers().map_err(|e| bad(e.to_string()))?.clone();
        if h.get(0) != Some("run") || h.get(1) != Some("runs") {
            return Err(bad(
                "expected a sweep file, whose columns begin run,runs".into()
            ));
        }
        match &header {
            Some((first, from)) if *first != h => {
                return Err(bad(format!(
                    "expected the columns of {} ({}), found {}",
                    from.display(),
                    first.iter().collect::<Vec<_>>().join(","),
                    h.iter().collect::<Vec<_>>().join(",")
                )));
            }
            Some(_) => {}
            None => header = Some((h, path)),
        }
        for (line, record) in r.records().enumerate() {
            let record = record.map_err(|e| bad(e.to_string()))?;
            let field = |i: usize| -> Result<usize, Error> {
                record.get(i).and_then(|x| x.parse().ok()).ok_or_else(|| {
                    bad(format!(
                        "row {}: expected run and runs as integers",
                        line + 1
                    ))
                })
            };
            let (k, n) = (field(0)?, field(1)?);
            if *runs.get_or_insert(n) != n {
                return Err(bad(format!(
                    "row {}: expected runs = {} as in the other shards, found {n}",
                    line + 1,
                    runs.unwrap_or(n)
                )));
            }
            if let Some((_, other)) = rows.insert(k, (record, path)) {
                return Err(bad(format!("run {k} is also in {}", other.display())));
            }
        }
    }
    let Some((header, _)) = header else {
        return Err(Error::Merge {
            expected: "at least one shard".into(),
        });
    };
    let runs = runs.unwrap_or(0);
    let missing: Vec<usize> = (0..runs).filter(|k| !rows.contains_key(k)).collect();
    if !missing.is_empty() || rows.keys().any(|&k| k >= runs) {
        let shown: Vec<String> = missing.iter().take(10).map(ToString::to_string).collect();
        return Err(Error::Merge {
            expected: format!(
                "runs 0 to {} once each, found {} missing (runs {}{})",
                runs.saturating_sub(1),
                missing.len(),
                shown.join(", "),
                if missing.len() > 10 { ", ..." } else { "" }
            ),
        });
    }
    let header: Vec<String> = header.iter().map(str::to_owned).collect();
    let rows: Vec<Vec<String>> = rows
        .into_values()
        .map(|(r, _)| r.iter().map(str::to_owned).collect())
        .collect();
    Ok((header, rows))
}
