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
    assert!(
        stdout.contains("bounds: delay margin ≥ 20 ms, modulus margin ≥ 0.5"),
        "{stdout}"
    );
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
}

/// `--scenario` picks the plant to design on, and the simulated check is that scenario's
/// crossing alone.
#[test]
fn a_margin_design_takes_the_scenario_it_is_given() {
    let (ok, stdout, err) = antisway(&["tune", "--method", "margins", "--scenario", "paper-head"]);
    assert!(ok, "{err}");
    assert!(stdout.contains("margin design on `paper-head`"), "{stdout}");
    let checks: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.contains("simulated peak"))
        .skip(1)
        .collect();
    assert_eq!(checks.len(), 1, "{stdout}");
    assert!(checks[0].trim_start().starts_with("paper-head"), "{stdout}");
    let (ok, _, err) = antisway(&["tune", "--method", "margins", "--scenario", "no-such"]);
    assert!(!ok && err.contains("no-such"), "{err}");
}

#[test]
fn a_margin_design_refuses_bad_requests_by_name() {
    for (args, want) in [
        (vec!["--controller", "fuzzy-pid"], "--method margins"),
        (vec!["--min-modulus-margin", "2"], "--min-modulus-margin"),
        (vec!["--min-delay-margin-ms", "-5"], "--min-delay-margin-ms"),
        // A bound beyond a second is a unit slip (1e308 printed its 309 digits).
        (
            vec!["--min-delay-margin-ms", "1e308"],
            "minimum delay margin 1e308 ms: at most 1000 ms",
        ),
    ] {
        let mut a = vec!["tune", "--method", "margins"];
        a.extend(args);
        let (ok, _, err) = antisway(&a);
        assert!(!ok && err.contains(want), "{a:?}: {err}");
    }
}

/// Options the method does not read are refused by name (ultimate-gain dropped
/// --controller and the margin bounds without a word; optimize dropped --scenario), and a
/// --write that cannot be written is refused before any work.
#[test]
fn options_the_method_does_not_use_are_refused() {
    for (args, want) in [
        (
            vec!["--controller", "pid"],
            "--controller: --method ultimate-gain does not use it",
        ),
        (
            vec!["--min-delay-margin-ms", "-5"],
            "--min-delay-margin-ms: --method ultimate-gain does not use it",
        ),
        (
            vec!["--method", "optimize", "--scenario", "paper-tail"],
            "--scenario: --method optimize does not use it",
        ),
        (
            vec!["--method", "optimize", "--min-modulus-margin", "0.4"],
            "--min-modulus-margin: --method optimize does not use it",
        ),
        (
            vec!["--method", "optimize", "--write", "/tmp"],
            "--write /tmp: is a directory",
        ),
        (
            vec!["--method", "margins", "--write", "/no/such/dir/x.toml"],
            "the directory /no/such/dir does not exist",
        ),
    ] {
        let mut a = vec!["tune"];
        a.extend(args);
        let (ok, _, err) = antisway(&a);
        assert!(!ok && err.contains(want), "{a:?}: {err}");
    }
}
