//! What the CLI tests share: running the binary from the workspace root.
use std::process::Command;

mod tmp_path;
#[allow(unused_imports)] // not every test file that shares this module uses it
pub use tmp_path::TmpPath;

/// Runs `antisway ARGS…` in the workspace root: (success, stdout, stderr).
#[allow(dead_code)] // not every test file that shares this module uses it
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
/// not share it; removed again when the returned guard is dropped, unless the test failed
/// ([`TmpPath`]).
#[allow(dead_code)] // not every test file that shares this module uses it
pub fn fresh_tmp(file: &str, name: &str) -> TmpPath {
    TmpPath::fresh(file, name)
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

/// `text` with each line that starts with `prefix` replaced by `line` (a test's edit of a
/// shipped file); at least one must.
#[allow(dead_code)]
pub fn with_line(text: &str, prefix: &str, line: &str) -> String {
    assert!(
        text.lines().any(|l| l.starts_with(prefix)),
        "no line starts with {prefix}"
    );
    text.lines()
        .map(|l| if l.starts_with(prefix) { line } else { l })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Writes `dir/from_fis.toml`: the paper's fuzzy PID reading its rules from a copy of
/// controllers/paper_fuzzy_pid.fis beside it (a relative `fuzzy.file`); returns its path.
#[allow(dead_code)]
pub fn fuzzy_pid_from_fis(dir: &std::path::Path) -> std::path::PathBuf {
    let repo = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy(
        repo.join("controllers/paper_fuzzy_pid.fis"),
        dir.join("paper_fuzzy_pid.fis"),
    )
    .unwrap();
    let text = std::fs::read_to_string(repo.join("controllers/paper_fuzzy_pid.toml")).unwrap();
    let text = with_line(&text, "rules =", "file = \"paper_fuzzy_pid.fis\"");
    std::fs::write(dir.join("from_fis.toml"), text).unwrap();
    dir.join("from_fis.toml")
}
