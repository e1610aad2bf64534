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
