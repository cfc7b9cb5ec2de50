//! What the program's end-to-end tests share: the workspace root, scratch folders, running
//! `clunk`.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The workspace root, where the program runs (so that `fixtures/...` resolves).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// An empty folder `<target tmp>/<group>/<name>`, emptied first.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the program with `args` from the workspace root.
pub fn clunk(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_clunk"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

/// A JSON file (a summary, a model), parsed.
pub fn read_json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A run's standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
