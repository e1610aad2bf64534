//! `antisway tune --method margins`: PID gains designed on the linearised loop, written as a
//! controller file that `simulate` runs.
mod common;
use common::antisway;

#[test]
fn a_margin_design_is_written_and_simulated() {
    let dir = common::fresh_tmp("tune-cli", "margins");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("margin_pid.toml");
    let (ok, stdout, err) = antisway(&[
        "tune",
        "--method",
        "margins",
        "--write",
        file.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("bounds: delay margin ≥ 20 ms, modulus margin ≥ 0.5"), "{stdout}");
    assert!(stdout.contains("paper-prototype-fans"), "{stdout}");
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--controller",
        file.to_str().unwrap(),
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("run").join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(s["controller"]["label"], "pid (margin design)");
    // The designed gains beat the paper's PID (0.71 mm) in the tailwind.
    assert!(s["peak_offset_mm"].as_f64().unwrap() < 0.7, "{s}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_margin_design_refuses_bad_requests_by_name() {
    for (args, want) in [
        (vec!["--controller", "fuzzy-pid"], "--method margins"),
        (vec!["--min-modulus-margin", "2"], "--min-modulus-margin"),
        (vec!["--min-delay-margin-ms", "-5"], "--min-delay-margin-ms"),
    ] {
        let mut a = vec!["tune", "--method", "margins"];
        a.extend(args);
        let (ok, _, err) = antisway(&a);
        assert!(!ok && err.contains(want), "{a:?}: {err}");
    }
}
