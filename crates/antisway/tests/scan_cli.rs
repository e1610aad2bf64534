//! `antisway scan`: one scenario key stepped through values, every controller at each.
mod common;
use common::antisway;

fn tmp(name: &str) -> common::TmpPath {
    common::fresh_tmp("scan-cli", name)
}

/// (value, controller, peak |δ| mm) rows of DIR/scan.csv.
fn rows(dir: &std::path::Path) -> Vec<(String, String, f64)> {
    common::csv_rows(&dir.join("scan.csv"))
        .into_iter()
        .map(|c| (c[0].clone(), c[1].clone(), c[2].parse().unwrap()))
        .collect()
}

/// Peak |δ| (mm) of `antisway simulate SCENARIO ARGS…` (its summary.json).
fn simulated_peak(scenario: &str, args: &[&str], out: &std::path::Path) -> f64 {
    let mut all = vec!["simulate", scenario, "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    let (ok, _, err) = antisway(&all);
    assert!(ok, "{err}");
    common::read_json(&out.join("summary.json"))["peak_offset_mm"]
        .as_f64()
        .unwrap()
}

#[test]
fn every_value_runs_every_controller_as_simulate_would() {
    let out = tmp("latency");
    let (ok, stdout, err) = antisway(&[
        "scan",
        "paper-tail",
        "--param",
        "sensor.latency=0:0.02:0.01",
        "--controller",
        "pid",
        "--controller",
        "adrc",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("3 values × 2 controllers"), "{stdout}");
    let r = rows(&out);
    assert_eq!(r.len(), 6);
    let values: Vec<&str> = r.iter().map(|x| x.0.as_str()).collect();
    assert_eq!(values, ["0.00", "0.00", "0.01", "0.01", "0.02", "0.02"]);
    // Each row is the run `simulate --set KEY=VALUE` gives.
    for (value, ctl, peak) in [&r[2], &r[5]] {
        let set = format!("sensor.latency={value}");
        let single = simulated_peak(
            "paper-tail",
            &["--controller", ctl, "--set", &set],
            &tmp(&format!("single-{ctl}-{value}")),
        );
        assert!(
            (single - peak).abs() < 1e-6,
            "{ctl} at {value}: {single} vs {peak}"
        );
    }
    // Latency hurts ADRC (its delay margin is a few ms) far more than the paper's PID.
    let peak = |v: &str, c: &str| r.iter().find(|x| x.0 == v && x.1 == c).unwrap().2;
    assert!(peak("0.02", "adrc") > 5.0 * peak("0.00", "adrc"));
    assert!(peak("0.02", "pid") < 1.5 * peak("0.00", "pid"));
    for f in ["scan.json", "scan.png", "scan.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn words_are_scanned_too() {
    let out = tmp("side");
    let (ok, _, err) = antisway(&[
        "scan",
        "paper-calm",
        "--param",
        "wind.side=\"none\",\"tail\",\"head\"",
        "--set",
        "wind.force=10.0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let r = rows(&out);
    assert_eq!(r.len(), 3);
    // Uncontrolled: the paper's three simulated peaks, tail above none above head.
    assert!(r[1].2 > r[0].2 && r[0].2 > r[2].2, "{r:?}");
}

#[test]
fn bad_scans_are_named() {
    let out = tmp("bad");
    let o = out.to_str().unwrap();
    for (param, says) in [
        ("sensor.latency", "--param sensor.latency: no `=`"),
        ("sensor.latency=0.02:0:0.01", "STOP must be ≥ START"),
        (
            "sensor.latency=-0.01:0:0.01",
            "`sensor.latency`: must be finite and ≥ 0",
        ),
        ("sensor.latenc=0,1", "unknown field `latenc`"),
    ] {
        let (ok, _, err) = antisway(&["scan", "paper-calm", "--param", param, "--out", o]);
        assert!(!ok, "{param} was accepted");
        assert!(err.contains(says), "{param}: {err}");
    }
}

/// Without --controller the scenario's own [controller] runs, edited at each value: a gain scan.
#[test]
fn the_scenarios_own_controller_is_edited_at_each_value() {
    let out = tmp("ki");
    let (ok, _, err) = antisway(&[
        "scan",
        "paper-tail",
        "--set",
        "controller.kind=\"pid\"",
        "--param",
        "controller.pid.ki=0.072,0.6,2.4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let r = rows(&out);
    assert_eq!(r.len(), 3);
    // The paper's Ki gives the paper PID's 0.710 mm; more integral action, less peak.
    assert!((r[0].2 - 0.710).abs() < 0.001, "{r:?}");
    assert!(r[0].2 > r[1].2 && r[1].2 > r[2].2, "{r:?}");
}

/// Two keys: their grid (the first key slowest), each point the run `simulate` gives with
/// both set, and one map per controller.
#[test]
fn two_keys_scan_their_grid() {
    let out = tmp("grid");
    let (ok, stdout, err) = antisway(&[
        "scan",
        "paper-tail",
        "--param",
        "sensor.latency=0,0.01",
        "--param",
        "wind.force=4.0,8.0,12.0",
        "--controller",
        "pid",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("2 × 3 values × 1 controllers"), "{stdout}");
    let text = std::fs::read_to_string(out.join("scan.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("sensor.latency,wind.force,controller,peak_offset_mm"));
    let grid: Vec<(String, String, f64)> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[0].into(), c[1].into(), c[3].parse().unwrap())
        })
        .collect();
    let points: Vec<(&str, &str)> = grid.iter().map(|g| (g.0.as_str(), g.1.as_str())).collect();
    assert_eq!(
        points,
        [
            ("0", "4.0"),
            ("0", "8.0"),
            ("0", "12.0"),
            ("0.01", "4.0"),
            ("0.01", "8.0"),
            ("0.01", "12.0")
        ]
    );
    let single = simulated_peak(
        "paper-tail",
        &[
            "--controller",
            "pid",
            "--set",
            "sensor.latency=0.01",
            "--set",
            "wind.force=8.0",
        ],
        &tmp("grid-single"),
    );
    assert!((single - grid[4].2).abs() < 1e-6);
    // More wind, more peak, at either latency.
    assert!(grid[0].2 < grid[1].2 && grid[1].2 < grid[2].2, "{grid:?}");
    assert!(out.join("scan_pid.png").exists() && out.join("scan_pid.svg").exists());
    for (params, says) in [
        (
            &["x=1", "y=1", "z=1"][..],
            "a scan steps one key, or two on a grid",
        ),
        (
            &["wind.force=1", "wind.force=2"][..],
            "names `wind.force` twice",
        ),
        // However the key is spelled (the second axis silently replaced the first).
        (
            &["wind.force=1,2", "\"wind\".force=3,4"][..],
            "names `wind.force` twice",
        ),
        // Refused before the grid is made (this one exhausted the memory first).
        (
            &["friction.static_torque=0:9999:1", "swing.damping=0:9999:1"][..],
            "100000000 grid points; a scan takes at most 10000",
        ),
        (
            &["calibration.bogus=1,2"][..],
            "[calibration] is calibrate's record",
        ),
    ] {
        let mut args = vec!["scan", "paper-tail"];
        for p in params {
            args.extend(["--param", p]);
        }
        args.extend(["--out", out.to_str().unwrap()]);
        let (ok, _, err) = antisway(&args);
        assert!(!ok && err.contains(says), "{params:?}: {err}");
    }
}

/// A controller's label cannot send a scan's map outside --out (`x/../../ESCAPED` wrote it
/// two levels up): it is written under a file name of its own, with a note.
#[test]
fn a_label_names_a_file_inside_out() {
    let root = tmp("label");
    let out = root.join("a/b");
    let (ok, _, err) = antisway(&[
        "scan",
        "paper-tail",
        "--set",
        "controller.kind=\"pid\"",
        "--set",
        "controller.label=\"x/../../ESCAPED\"",
        "--param",
        "friction.static_torque=1,2",
        "--param",
        "swing.damping=10,20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("is written as scan_x_______ESCAPED"), "{err}");
    assert!(out.join("scan_x_______ESCAPED.png").exists());
    assert!(!root.join("ESCAPED.png").exists() && !root.join("a/ESCAPED.png").exists());
}

/// A `--param controller.…` with `--controller` would change nothing (the scenario's
/// [controller] does not run), and an unwritable --out is found before the runs.
#[test]
fn edits_that_change_nothing_and_bad_outputs_are_refused_first() {
    let (ok, _, err) = antisway(&[
        "scan",
        "paper-tail",
        "--param",
        "controller.pid.kp=0.1:0.3:0.1",
        "--controller",
        "pid",
        "--out",
        tmp("ignored").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("which --controller replaces"), "{err}");
    // The output's error, not the second value's: the values had run (and failed) first.
    let (ok, _, err) = antisway(&[
        "scan",
        "paper-tail",
        "--param",
        "sensor.latency=0,-1",
        "--out",
        "/proc/antisway-scan",
    ]);
    assert!(!ok && err.contains("creating /proc/antisway-scan"), "{err}");
}

/// A scenario file that sets nothing is noted once, not once per value (the scan reads its
/// scenario again at each).
#[test]
fn an_empty_scenario_is_noted_once() {
    let dir = tmp("empty");
    std::fs::create_dir_all(&dir).unwrap();
    let empty = dir.join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let (ok, _, err) = antisway(&[
        "scan",
        empty.to_str().unwrap(),
        "--param",
        "friction.static_torque=1,2,3",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(err.matches("sets nothing").count(), 1, "{err}");
}
