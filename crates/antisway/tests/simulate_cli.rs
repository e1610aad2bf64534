//! `antisway simulate --controller FILE|NAME` and `antisway reproduce --controller
//! FILE|NAME`: a controller file (such as one `antisway optimize` wrote), a shipped file or
//! a kind, resolved as a sweep spec's entries are; a controller file's own `fuzzy.file`
//! starts at the file's directory.
use std::path::PathBuf;
mod common;
use common::antisway;

fn tmp(name: &str) -> PathBuf {
    common::fresh_tmp("simulate-cli", name)
}

/// (peak |δ| in mm, controller label) of `antisway simulate paper-tail --controller C`.
fn simulate(controller: &str, out: &std::path::Path) -> (f64, Option<String>) {
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--controller",
        controller,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let label = s["controller"]["label"].as_str().map(String::from);
    (s["peak_offset_mm"].as_f64().unwrap(), label)
}

/// Writes `dir/from_fis.toml`: the paper's fuzzy PID reading its rules from the .fis file
/// beside it (a relative `fuzzy.file`).
fn fuzzy_pid_from_fis(dir: &std::path::Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::copy(
        "../../controllers/paper_fuzzy_pid.fis",
        dir.join("paper_fuzzy_pid.fis"),
    )
    .unwrap();
    let text = std::fs::read_to_string("../../controllers/paper_fuzzy_pid.toml").unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("rules =") {
                "file = \"paper_fuzzy_pid.fis\"".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(text.contains("file = \"paper_fuzzy_pid.fis\""));
    std::fs::write(dir.join("from_fis.toml"), text).unwrap();
    dir.join("from_fis.toml")
}

#[test]
fn a_controller_file_runs_like_its_kind() {
    let root = tmp("files");
    let file = fuzzy_pid_from_fis(&root.join("ctl"));
    let (from_file, label) = simulate(file.to_str().unwrap(), &root.join("a"));
    let (kind, _) = simulate("fuzzy-pid", &root.join("b"));
    assert_eq!(from_file, kind);
    assert_eq!(label.as_deref(), Some("fuzzy-pid"));
    // A shipped file by name, and the tuned file `antisway optimize` made.
    let (shipped, _) = simulate("paper_pid", &root.join("c"));
    let (pid, _) = simulate("pid", &root.join("d"));
    assert_eq!(shipped, pid);
    let (tuned, label) = simulate("sweeps/tuned/tuned_fuzzy_pid.toml", &root.join("e"));
    assert_eq!(label.as_deref(), Some("tuned-fuzzy-pid"));
    assert!(tuned < 5.0, "tuned fuzzy PID peak {tuned} mm");
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn an_unknown_controller_names_the_option() {
    let (ok, _, err) = antisway(&["simulate", "paper-tail", "--controller", "no_such.toml"]);
    assert!(!ok);
    assert!(
        err.contains("--controller") && err.contains("no_such.toml"),
        "{err}"
    );
}

/// `reproduce` takes names and files alike; each file's fuzzy file is found from its own
/// directory (not from the first controller's, which is none here).
#[test]
fn reproduce_takes_names_and_files() {
    let root = tmp("reproduce");
    let file = fuzzy_pid_from_fis(&root.join("ctl"));
    let out = root.join("out");
    let (ok, _, err) = antisway(&[
        "reproduce",
        "--controller",
        "none",
        "--controller",
        "paper_pid",
        "--controller",
        file.to_str().unwrap(),
        "--no-figures",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    // Three controllers × the five cases of the paper.
    assert_eq!(rows.len(), 15);
    let peak = |controller: &str, wind: &str| {
        rows.iter()
            .find(|r| {
                r["controller"] == controller && r["wind"] == wind && r["study"] == "simulation"
            })
            .and_then(|r| r["peak_offset_mm"].as_f64())
            .unwrap()
    };
    // The .fis controller is the paper's fuzzy PID: its calm peak is below PID's (0.079 vs
    // 0.085 mm in docs/controllers.md), the uncontrolled one is the calibrated 49.31 mm.
    assert!(peak("fuzzy-pid", "none") < peak("pid", "none"));
    assert!((peak("none", "none") - 49.31).abs() < 0.01);
    let _ = std::fs::remove_dir_all(root);
}

/// run.csv ends with the gains each instant used: the fuzzy PID's move with its schedule (and
/// Kd goes negative in the tailwind), the PID's are its own; `none` has no such columns.
#[test]
fn run_csv_has_the_gains_used() {
    let root = tmp("gains");
    let columns = |controller: &str| -> (Vec<String>, Vec<Vec<String>>) {
        let out = root.join(controller);
        simulate(controller, &out);
        let text = std::fs::read_to_string(out.join("run.csv")).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        (header, rows)
    };
    let (h, rows) = columns("fuzzy-pid");
    assert_eq!(&h[h.len() - 3..], ["kp", "ki", "kd"]);
    let kd: Vec<f64> = rows
        .iter()
        .map(|r| r[h.len() - 1].parse().unwrap())
        .collect();
    assert_eq!(kd.len(), 41051);
    assert!(kd[0] > 0.0 && kd.iter().any(|&k| k < 0.0));
    let (h, rows) = columns("pid");
    let kp: Vec<f64> = rows
        .iter()
        .map(|r| r[h.len() - 3].parse().unwrap())
        .collect();
    assert!(kp.iter().all(|&k| k == 0.3), "{:?}", &kp[..3]);
    let (h, _) = columns("none");
    assert_eq!(h.last().map(String::as_str), Some("contact"));
    let _ = std::fs::remove_dir_all(root);
}
