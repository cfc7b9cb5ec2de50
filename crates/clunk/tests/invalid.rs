//! Every malformed model in fixtures/invalid/ is refused with exit code 2 and a message that
//! names the file, the field path and what was expected (kept beside each file, in
//! `<name>.expected`); none makes the program panic.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn refuse(model: &str) -> String {
    // Nothing may be written for an invalid model; a scratch path, not a device, so that a
    // model wrongly accepted cannot fill anything but the target directory.
    let csv = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("invalid_out.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args(["simulate", model, "--out", csv.to_str().unwrap()])
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{model}: {err}");
    assert!(!err.contains("panicked"), "{model}: {err}");
    assert!(
        err.starts_with(&format!("error: {model}: ")),
        "{model}: {err}"
    );
    assert!(
        !csv.exists() && !csv.with_extension("csv.partial").exists(),
        "{model} wrote output"
    );
    err
}

#[test]
fn every_invalid_fixture_is_refused_with_its_message() {
    let dir = root().join("fixtures/invalid");
    let mut models: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    models.sort();
    assert!(models.len() >= 30, "{} invalid fixtures", models.len());
    let mut mismatches = Vec::new();
    for path in models {
        let expected = std::fs::read_to_string(path.with_extension("expected"))
            .unwrap_or_else(|e| panic!("{}: no .expected beside it: {e}", path.display()));
        let name = format!(
            "fixtures/invalid/{}",
            path.file_name().unwrap().to_string_lossy()
        );
        let err = refuse(&name);
        if !err.contains(expected.trim_end()) {
            mismatches.push(format!(
                "{name}:\n  wanted: {}\n  got:    {err}",
                expected.trim_end()
            ));
        }
    }
    assert!(mismatches.is_empty(), "{}", mismatches.join("\n"));
}

#[test]
fn a_100_mb_file_is_refused_before_it_is_read() {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("huge_model.json");
    let mut text = String::from("{\"name\": \"");
    text.push_str(&"a".repeat(100 << 20));
    text.push_str("\"}");
    std::fs::write(&path, text).unwrap();
    let model = path.to_str().unwrap();
    let err = refuse(model);
    assert!(
        err.contains("expected a model file of at most 64 MiB, found 100.0 MiB"),
        "{err}"
    );
    std::fs::remove_file(&path).unwrap();
}
