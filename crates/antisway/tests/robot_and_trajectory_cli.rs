//! Bad robot files and trajectory CSVs through the CLI: each is refused with a message that
//! names the field (or the CSV line and column) and the fix, in a readable length.
mod common;
use common::{antisway, fresh_tmp};
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `antisway simulate paper-calm --trajectory FILE`: (success, stderr).
fn simulate_with(csv: &Path, out: &Path) -> (bool, String) {
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-calm",
        "--trajectory",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    (ok, err)
}

/// A comment line in the CSV no longer shifts the line named (it said "row 3" for line 5);
/// an extra column is refused (it was silently ignored); a time before the run and an angle
/// in degrees are refused naming the line and column.
#[test]
fn trajectory_csv_errors_name_the_file_line_and_column() {
    let d = fresh_tmp("robot_and_trajectory_cli", "csv");
    let out = d.join("out");
    for (name, text, wanted) in [
        (
            "comment.csv",
            "time,rear_pitch\n0,0\n# a comment\n\n10,NaN\n",
            "line 5, column 2 (`rear_pitch`)",
        ),
        (
            "extra.csv",
            "time,rear_pitch,extra\n0,0,5\n10,0.1,6\n",
            "the column `extra` is not read",
        ),
        (
            "negative.csv",
            "time,rear_pitch\n-5,0\n5,0.1\n",
            "line 2, column 1 (`time`): time -5 s is before the run starts",
        ),
        (
            "degrees.csv",
            "time,rear_pitch\n0,0\n10,11\n20,0\n",
            "11 degrees would be 0.1920 rad",
        ),
        ("empty.csv", "", "the file is empty"),
    ] {
        let p = write(&d, name, text);
        let (ok, err) = simulate_with(&p, &out);
        assert!(!ok, "{name} was accepted");
        assert!(err.contains(wanted), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    // A trailing comma (an empty unnamed column) is still fine.
    let p = write(&d, "trailing.csv", "time,rear_pitch,\n0,0,\n10,0.1,\n");
    let (ok, err) = simulate_with(&p, &out);
    assert!(ok, "{err}");
}

/// A robot file with a 10 MB line: the message is short (it echoed all 10 MB), and it still
/// names the key.
#[test]
fn a_robot_file_with_a_huge_line_gives_a_short_message() {
    let d = fresh_tmp("robot_and_trajectory_cli", "robot");
    let (ok, paper, _) = antisway(&["robot", "default"]);
    assert!(ok);
    let text = format!("{paper}\npad = \"{}\"\n", "y".repeat(10_000_000));
    let p = write(&d, "r.toml", &text);
    let (ok, _, err) = antisway(&["robot", "check", p.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.len() < 5000, "{} bytes", err.len());
    assert!(err.contains("unknown field `pad`"), "{err}");
    // A joint limit below the file's resolution is refused, naming it.
    let text = paper.replace("rear_pitch_min_deg = -60.0", "rear_pitch_min_deg = 1e-320");
    let p = write(&d, "tiny.toml", &text);
    let (ok, _, err) = antisway(&["robot", "check", p.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("rear_pitch_min_deg = 1e-320 is not allowed")
            && err.contains("at least 1e-9°"),
        "{err}"
    );
}
