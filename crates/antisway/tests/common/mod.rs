//! What the CLI tests share: running the binary from the workspace root.
use std::process::Command;

/// Runs `antisway ARGS…` in the workspace root: (success, stdout, stderr).
pub fn antisway(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_antisway"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("run antisway");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh (removed if it exists, not created) directory in the system's temporary one,
/// named after the test file, this process and `name`, so that parallel tests and runs do
/// not share it.
#[allow(dead_code)] // not every test file that shares this module uses it
pub fn fresh_tmp(file: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("antisway-{file}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The JSON file at `path` (summary.json, compare.json, …).
#[allow(dead_code)] // not every test file that shares this module uses it
pub fn read_json(path: &std::path::Path) -> serde_json::Value {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The data rows of the CSV file at `path` (the header skipped), split at commas.
#[allow(dead_code)]
pub fn csv_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}
