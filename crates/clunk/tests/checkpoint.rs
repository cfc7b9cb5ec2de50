//! Checkpoints of `clunk simulate`: a run killed with SIGKILL at any moment leaves its last
//! whole checkpoint, and `--resume` ends with the files of the uninterrupted run, byte for
//! byte; foreign checkpoints and bad flags exit 2 naming what is wrong.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{clunk, read_json, root, scratch, stderr};

/// The impact pair at 1 us steps for 3 s (3 million steps), a row every 200th: long enough to
/// be killed in the middle, with a history of 15,000 rows.
fn long_model(dir: &Path) -> PathBuf {
    let mut m = read_json(&root().join("fixtures/ip_b1mm.json"));
    m["solver"]["dt"] = 1e-6.into();
    m["solver"]["t_end"] = 3.0.into();
    m["output"] = serde_json::json!({"every": 200});
    let path = dir.join("long.json");
    std::fs::write(&path, m.to_string()).unwrap();
    path
}

fn args<'a>(model: &'a Path, out: &'a Path, tag: &str, dir: &Path) -> Vec<String> {
    vec![
        "simulate".into(),
        model.display().to_string(),
        "--out".into(),
        out.display().to_string(),
        "--summary".into(),
        dir.join(format!("{tag}.json")).display().to_string(),
        "--energy".into(),
        dir.join(format!("{tag}_energy.csv")).display().to_string(),
    ]
}

fn run(args: &[String]) -> std::process::Output {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    clunk(&args)
}

/// The summary without the wall time, which no two runs share.
fn summary(path: &Path) -> serde_json::Value {
    let mut s = read_json(path);
    s.as_object_mut().unwrap().remove("wall_time_s");
    s
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_files_byte_for_byte() {
    let dir = scratch("checkpoint", "killed");
    let model = long_model(&dir);
    let full = dir.join("full.csv");
    let o = run(&args(&model, &full, "full", &dir));
    assert!(o.status.success(), "{}", stderr(&o));

    let out = dir.join("run.csv");
    let checkpoint = dir.join("run.ckpt");
    let mut killed = args(&model, &out, "run", &dir);
    killed.extend([
        "--checkpoint".into(),
        checkpoint.display().to_string(),
        "--checkpoint-every".into(),
        "0.2".into(),
    ]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args(&killed)
        .current_dir(root())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while !checkpoint.exists() && child.try_wait().unwrap().is_none() {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no checkpoint after 120 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // SIGKILL: no destructor, no flush, no rename; on a machine fast enough the run may have
    // ended already, and its complete file is then cut back.
    let _ = child.kill();
    child.wait().unwrap();
    assert!(checkpoint.exists());
    assert!(!dir.join("run.ckpt.partial").exists() || checkpoint.exists());

    let mut resumed = args(&model, &out, "run", &dir);
    resumed.extend(["--resume".into(), checkpoint.display().to_string()]);
    let o = run(&resumed);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(&full).unwrap(),
        "the resumed history"
    );
    assert_eq!(
        std::fs::read(dir.join("run_energy.csv")).unwrap(),
        std::fs::read(dir.join("full_energy.csv")).unwrap(),
        "the resumed energy account"
    );
    assert_eq!(
        summary(&dir.join("run.json")),
        summary(&dir.join("full.json"))
    );

    // Into a new file: the header and the rows after the checkpoint, as the uninterrupted
    // run wrote them.
    let fresh = dir.join("after.csv");
    let o = run(&[
        "simulate".into(),
        model.display().to_string(),
        "--out".into(),
        fresh.display().to_string(),
        "--resume".into(),
        checkpoint.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (all, after) = (
        std::fs::read_to_string(&full).unwrap(),
        std::fs::read_to_string(&fresh).unwrap(),
    );
    let (all, after): (Vec<&str>, Vec<&str>) = (all.lines().collect(), after.lines().collect());
    assert_eq!(all[0], after[0], "the header");
    assert!(after.len() > 1 && after.len() < all.len());
    assert_eq!(&all[all.len() - (after.len() - 1)..], &after[1..]);
}

#[test]
fn checkpoints_change_no_row_of_the_run() {
    let dir = scratch("checkpoint", "unchanged");
    let plain = dir.join("plain.csv");
    let o = run(&args(
        Path::new("fixtures/ip_tip.json"),
        &plain,
        "plain",
        &dir,
    ));
    assert!(o.status.success(), "{}", stderr(&o));
    let with = dir.join("with.csv");
    let mut a = args(Path::new("fixtures/ip_tip.json"), &with, "with", &dir);
    a.extend([
        "--checkpoint".into(),
        dir.join("c.ckpt").display().to_string(),
        "--checkpoint-every".into(),
        "0.01".into(),
    ]);
    let o = run(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&with).unwrap()
    );
    assert_eq!(
        summary(&dir.join("plain.json")),
        summary(&dir.join("with.json"))
    );
}

/// A checkpoint of ip_b1mm at 1 s in `dir`, by its path.
fn b1mm_checkpoint(dir: &Path) -> String {
    let c = dir.join("b1mm.ckpt").display().to_string();
    let o = clunk(&[
        "simulate",
        "fixtures/ip_b1mm.json",
        "--out",
        "/dev/null",
        "--checkpoint",
        &c,
        "--checkpoint-every",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    c
}

/// Runs `args`, which must exit 2 with each of `says` in the message.
fn refused(args: &[&str], says: &[&str]) {
    let o = clunk(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    for s in says {
        assert!(stderr(&o).contains(s), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn foreign_checkpoints_exit_2_saying_what_is_wrong() {
    let dir = scratch("checkpoint", "foreign");
    let c = b1mm_checkpoint(&dir);
    refused(
        &[
            "simulate",
            "fixtures/ip_b0.json",
            "--out",
            "/dev/null",
            "--resume",
            &c,
        ],
        &["--resume", &c, "ip_b1mm", "ip_b0"],
    );
    refused(
        &[
            "simulate",
            "fixtures/ip_b1mm.json",
            "--dt",
            "2e-4",
            "--out",
            "/dev/null",
            "--resume",
            &c,
        ],
        &["--resume", "the same name with other numbers"],
    );
    let garbage = dir.join("garbage.ckpt");
    std::fs::write(&garbage, "t,gear_in.u\n").unwrap();
    refused(
        &[
            "simulate",
            "fixtures/ip_b1mm.json",
            "--resume",
            &garbage.display().to_string(),
        ],
        &["--resume", "not a clunk checkpoint"],
    );
    refused(
        &[
            "simulate",
            "fixtures/ip_b1mm.json",
            "--resume",
            &dir.join("none").display().to_string(),
        ],
        &["--resume", "cannot read it"],
    );
}

#[test]
fn bad_checkpoint_flags_and_outputs_exit_2_saying_what_is_wrong() {
    let dir = scratch("checkpoint", "flags");
    let c = b1mm_checkpoint(&dir);
    refused(
        &[
            "simulate",
            "fixtures/ip_b1mm.json",
            "--checkpoint",
            &c,
            "--checkpoint-every",
            "-1",
        ],
        &["--checkpoint-every -1", "positive"],
    );
    refused(
        &["simulate", "fixtures/ip_b1mm.json", "--checkpoint", &c],
        &["--checkpoint-every"],
    );
    // An --out file that is not the checkpointed run's output: too short.
    let short = dir.join("short.csv");
    std::fs::write(&short, "t,gear_in.u\n0,0\n").unwrap();
    refused(
        &[
            "simulate",
            "fixtures/ip_b1mm.json",
            "--out",
            &short.display().to_string(),
            "--resume",
            &c,
        ],
        &[
            "--out",
            "fewer than",
            "not the output of the run checkpointed",
        ],
    );
    // Refused before anything moved: the earlier file is as it was.
    assert_eq!(
        std::fs::read_to_string(&short).unwrap(),
        "t,gear_in.u\n0,0\n"
    );
    assert!(!dir.join("short.csv.partial").exists());
}
