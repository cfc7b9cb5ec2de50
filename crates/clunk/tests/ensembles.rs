//! `clunk sample` and `clunk sweep --samples` end to end: the designs' files, their seeds,
//! shards merged into the whole run, failed samples, and every bad input naming its flag.

mod common;

use common::{clunk, scratch, stderr};

const MODEL: &str = "fixtures/ip_b1mm.json";

/// The rows of a CSV file, header first, as cells.
fn cells(path: &std::path::Path) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap();
    r.records()
        .map(|rec| rec.unwrap().iter().map(str::to_owned).collect())
        .collect()
}

fn sample(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sample", MODEL, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    clunk(&args)
}

#[test]
fn a_design_file_holds_its_samples_stratified_and_reproducible_by_seed() {
    let dir = scratch("ensembles", "design");
    let out = dir.join("lhs.csv");
    let args = [
        "--param",
        "meshes[0].backlash=uniform(5e-4,1.5e-3)",
        "--param",
        "loads[0].signal.value=normal(0.45,0.05)",
        "--n",
        "40",
        "--seed",
        "9",
    ];
    let o = sample(&out, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = cells(&out);
    assert_eq!(
        rows[0],
        ["sample", "meshes[0].backlash", "loads[0].signal.value"]
    );
    assert_eq!(rows.len(), 41);
    // One backlash in each of the 40 equal strata of [0.5, 1.5] mm.
    let mut strata: Vec<usize> = rows[1..]
        .iter()
        .enumerate()
        .map(|(i, r)| {
            assert_eq!(r[0], i.to_string());
            let b: f64 = r[1].parse().unwrap();
            ((b - 5e-4) / 1e-3 * 40.0).floor() as usize
        })
        .collect();
    strata.sort_unstable();
    assert_eq!(strata, (0..40).collect::<Vec<_>>());
    // The same seed writes the same file; another seed another.
    let again = dir.join("again.csv");
    assert!(sample(&again, &args).status.success());
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    let mut other = args;
    other[7] = "10";
    assert!(sample(&again, &other).status.success());
    assert_ne!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    // A Saltelli design of base N has N (D + 2) rows, and a base off a power of 2 is warned of.
    let salt = dir.join("saltelli.csv");
    let o = sample(
        &salt,
        &[
            "--param",
            "meshes[0].backlash=uniform(5e-4,1.5e-3)",
            "--param",
            "loads[0].signal.value=uniform(0.3,0.6)",
            "--n",
            "12",
            "--method",
            "saltelli",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(cells(&salt).len(), 1 + 12 * 4);
    assert!(stderr(&o).contains("warning: --n 12"), "{}", stderr(&o));
}

#[test]
fn samples_run_as_a_sweep_in_shards_that_merge_into_the_whole_and_failures_stay_rows() {
    let dir = scratch("ensembles", "sweep");
    let design = dir.join("design.csv");
    // A backlash spread across zero: the samples drawn below it are invalid models.
    let o = sample(
        &design,
        &[
            "--param",
            "meshes[0].backlash=uniform(-2e-4,1.5e-3)",
            "--n",
            "12",
            "--method",
            "random",
            "--seed",
            "3",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let drawn = cells(&design);
    let negative = drawn[1..].iter().filter(|r| r[1].starts_with('-')).count();
    assert!(
        negative > 0 && negative < 12,
        "{negative} negative backlashes"
    );
    let sweep = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "sweep",
            MODEL,
            "--samples",
            design.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        clunk(&args)
    };
    let whole = dir.join("whole.csv");
    let o = sweep(&whole, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = cells(&whole);
    let status = rows[0].iter().position(|h| h == "status").unwrap();
    for (r, d) in rows[1..].iter().zip(&drawn[1..]) {
        assert_eq!((&r[0], &r[1], &r[2]), (&d[0], &"12".to_owned(), &d[1]));
        let failed = d[1].starts_with('-');
        assert_eq!(
            r[status],
            if failed { "failed" } else { "completed" },
            "{r:?}"
        );
        if failed {
            assert!(r.last().unwrap().contains("meshes[0].backlash"), "{r:?}");
        }
    }
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    assert!(sweep(&a, &["--shard", "0/2"]).status.success());
    assert!(sweep(&b, &["--shard", "1/2"]).status.success());
    let merged = dir.join("merged.csv");
    let o = clunk(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&whole).unwrap()
    );
}

#[test]
fn bad_designs_exit_2_naming_the_flag() {
    let dir = scratch("ensembles", "bad");
    let out = dir.join("s.csv");
    let b = "meshes[0].backlash=normal(1e-3,1e-4)";
    let v = "loads[0].signal.value=normal(0.45,0.05)";
    for (args, says) in [
        (vec!["--param", "meshes[0].backlash", "--n", "4"], "--param"),
        (
            vec!["--param", "meshes[0].backlash=normal(1e-3)", "--n", "4"],
            "--param",
        ),
        (
            vec!["--param", "meshes[0].backlash=uniform(2,1)", "--n", "4"],
            "lo < hi",
        ),
        (
            vec!["--param", "meshes[0].backlash=loguniform(0,1)", "--n", "4"],
            "lo > 0",
        ),
        (
            vec![
                "--param",
                "meshes[0].backlash=truncnormal(1,1,2,2)",
                "--n",
                "4",
            ],
            "lo < hi",
        ),
        (
            vec!["--param", "meshes[0].backlash=normal(1e-3,0)", "--n", "4"],
            "sd > 0",
        ),
        (
            vec![
                "--param",
                b,
                "--param",
                v,
                "--n",
                "4",
                "--correlate",
                "meshes[0].backlash,loads[0].signal.value=1",
            ],
            "--correlate",
        ),
        (
            vec![
                "--param",
                "meshes[9].backlash=normal(1e-3,1e-4)",
                "--n",
                "4",
            ],
            "--param meshes[9].backlash",
        ),
        (vec!["--param", b, "--n", "0"], "--n 0"),
        (
            vec!["--param", b, "--n", "4", "--method", "grid"],
            "--method",
        ),
    ] {
        let o = sample(&out, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?} wrote a file");
    }
}

#[test]
fn a_samples_file_that_is_not_one_exits_2_naming_samples() {
    let out = scratch("ensembles", "not_samples").join("s.csv");
    for (content, says) in [
        ("run,x\n0,1\n", "--samples"),
        (
            "sample,meshes[0].backlash\n0,1e-3\n2,2e-3\n",
            "row 2: expected sample 1",
        ),
    ] {
        std::fs::write(&out, content).unwrap();
        let o = clunk(&[
            "sweep",
            MODEL,
            "--samples",
            out.to_str().unwrap(),
            "--out",
            "x.csv",
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
}
