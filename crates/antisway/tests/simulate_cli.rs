//! `antisway simulate --controller FILE|NAME` and `antisway reproduce --controller
//! FILE|NAME`: a controller file (such as one `antisway optimize` wrote), a shipped file or
//! a kind, resolved as a sweep spec's entries are; a controller file's own `fuzzy.file`
//! starts at the file's directory. `reproduce --set` edits every case's scenario.
mod common;
use common::{antisway, fuzzy_pid_from_fis, with_line};

fn tmp(name: &str) -> common::TmpPath {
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
}

/// `reproduce --set` runs every case of the study on the edited scenario: each run equals
/// `simulate` of that case with the same edit, summary.json and report.md say what was
/// edited, and an edit no case can take is refused naming the key.
#[test]
fn reproduce_runs_every_case_with_the_edits() {
    let root = tmp("reproduce-set");
    let out = root.join("out");
    let robot = root.join("heavy_box.toml");
    let text = std::fs::read_to_string("../../robots/paper.toml").unwrap();
    let heavier = with_line(&text, "box_mass", "box_mass = 14.0");
    std::fs::create_dir_all(&root).unwrap();
    std::fs::write(&robot, heavier).unwrap();
    let robot_set = format!("robot.file=\"{}\"", robot.display());
    let sets = ["--set", "friction.static_torque=1.5", "--set", &robot_set];
    let out_s = out.to_str().unwrap();
    let mut args = vec![
        "reproduce",
        "--controller",
        "none",
        "--controller",
        "pid",
        "--no-figures",
        "--out",
        out_s,
    ];
    args.extend(sets);
    let (ok, stdout, err) = antisway(&args);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("edited by --set friction.static_torque=1.5"),
        "{stdout}"
    );
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 10);
    for r in rows {
        assert_eq!(r["scenario_edits"][0], "friction.static_torque=1.5", "{r}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("edited by --set friction.static_torque=1.5"));
    // Each case's run is `simulate` of that scenario with the same edits, to the digit.
    for (scenario, wind, study) in [
        ("paper-tail", "tail", "simulation"),
        ("paper-prototype-fans", "fans", "prototype"),
    ] {
        for controller in ["none", "pid"] {
            let dir = root.join(format!("{scenario}-{controller}"));
            let dir_s = dir.to_str().unwrap();
            let mut sim = vec![
                "simulate",
                scenario,
                "--controller",
                controller,
                "--out",
                dir_s,
            ];
            sim.extend(sets);
            let (ok, _, err) = antisway(&sim);
            assert!(ok, "{err}");
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                    .unwrap();
            let row = rows
                .iter()
                .find(|r| r["controller"] == controller && r["wind"] == wind && r["study"] == study)
                .unwrap();
            assert_eq!(
                row["peak_offset_mm"], s["peak_offset_mm"],
                "{scenario} {controller}"
            );
            assert_eq!(
                row["std_offset_mm"], s["std_offset_mm"],
                "{scenario} {controller}"
            );
        }
    }
    // The heavier box and the stiffer wheel moved the uncontrolled calm peak off the
    // calibrated 49.31 mm.
    let calm = rows
        .iter()
        .find(|r| r["controller"] == "none" && r["wind"] == "none" && r["study"] == "simulation")
        .unwrap();
    assert!(
        (calm["peak_offset_mm"].as_f64().unwrap() - 49.31).abs() > 1.0,
        "{calm}"
    );
    for (set, named) in [
        ("friction.static_torqe=1.5", "static_torqe"),
        ("robot.payload_mass=-1", "robot.payload_mass"),
        ("robot.file=\"no_such_robot.toml\"", "no_such_robot.toml"),
    ] {
        let (ok, _, err) = antisway(&["reproduce", "--no-figures", "--out", out_s, "--set", set]);
        assert!(!ok, "{set}");
        assert!(err.contains(named) && err.contains("--set"), "{set}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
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
}

/// `--set KEY=VALUE` edits the scenario before it is read: the run is the edited one (its
/// summary echoes the value, its name says so), and a key the scenario does not have, a
/// value it refuses or a malformed option is an error naming it.
#[test]
fn set_edits_the_scenario_and_bad_edits_are_named() {
    let root = tmp("set");
    let out = root.join("a");
    let o = out.to_str().unwrap();
    let (ok, stdout, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--controller",
        "pid",
        "--set",
        "wind.force=6.0",
        "--set",
        "sensor.latency = 0.004",
        "--out",
        o,
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("(--set wind.force=6.0 --set sensor.latency = 0.004)"),
        "{stdout}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["scenario"]["wind"]["force"].as_f64(), Some(6.0));
    assert_eq!(s["scenario"]["sensor"]["latency"].as_f64(), Some(0.004));
    // The edit changed the run: the paper's 10 N gives 0.710 mm (docs/controllers.md).
    let (plain, _) = simulate("pid", &root.join("b"));
    let edited = s["peak_offset_mm"].as_f64().unwrap();
    assert!(edited < 0.8 * plain, "{edited} vs {plain}");
    for (set, says) in [
        ("sensor.latenc=0.02", "unknown field `latenc`"),
        (
            "sensor.latency=-1",
            "`sensor.latency`: must be finite and ≥ 0, got -1",
        ),
        (
            "sensor.latency",
            "--set sensor.latency: expected `.` or `=` after the key",
        ),
        (
            "name.x=1",
            "`name` in built-in scenario paper-tail is a value, not a section",
        ),
        // A value the reader refuses, by the option (it quoted line 74 of the rewritten
        // scenario, which the user never wrote).
        (
            "wind.side=\"sideways\"",
            "in built-in scenario paper-tail: --set wind.side=\"sideways\": unknown value `sideways`",
        ),
    ] {
        let (ok, _, err) = antisway(&["simulate", "paper-tail", "--set", set, "--out", o]);
        assert!(!ok, "--set {set} was accepted");
        assert!(err.contains(says), "--set {set}: {err}");
    }
    // The board emulator and the host loop read their scenario the same way (and refuse a bad
    // edit before they open a port).
    for cmd in [
        &["board-sim", "--udp", "127.0.0.1:0"][..],
        &["hil", "--udp", "127.0.0.1:9"][..],
    ] {
        let mut args = cmd.to_vec();
        args.extend(["--set", "sensor.latenc=0.02"]);
        let (ok, _, err) = antisway(&args);
        assert!(
            !ok && err.contains("unknown field `latenc`"),
            "{cmd:?}: {err}"
        );
    }
    let (ok, stdout, err) = antisway(&[
        "analyze",
        "paper-calm",
        "--set",
        "sensor.latency=0.026",
        "--out",
        o,
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("paper-calm (--set sensor.latency=0.026)"),
        "{stdout}"
    );
}

/// Several `--controller`s: one crossing each, side by side in compare.csv, each row the
/// run `simulate` gives for that controller alone, and each run's own files in DIR/LABEL/.
#[test]
fn several_controllers_are_compared_on_one_crossing() {
    let root = tmp("compare");
    let out = root.join("cmp");
    let (ok, stdout, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--controller",
        "none",
        "--controller",
        "pid",
        "--controller",
        "paper_pid.toml",
        "--controller",
        "pid",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("4 controllers on the same crossing"),
        "{stdout}"
    );
    let rows = common::csv_rows(&out.join("compare.csv"));
    let labels: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(labels, ["none", "pid", "paper_pid", "pid-2"]);
    let peak = |label: &str| -> f64 {
        rows.iter().find(|r| r[0] == label).unwrap()[2]
            .parse()
            .unwrap()
    };
    for (label, alone) in [("none", "none"), ("pid", "pid")] {
        let (single, _) = simulate(alone, &root.join(format!("alone-{label}")));
        assert!(
            (peak(label) - single).abs() < 1e-6,
            "{label}: {} vs {single}",
            peak(label)
        );
        let own = common::read_json(&out.join(label).join("summary.json"));
        assert_eq!(own["peak_offset_mm"].as_f64(), Some(single));
    }
    // The shipped paper PID file is the PID kind with the paper's gains: the same run.
    assert_eq!(peak("paper_pid"), peak("pid"));
    assert_eq!(peak("pid-2"), peak("pid"));
    assert!(peak("pid") < 0.05 * peak("none"));
    let json = common::read_json(&out.join("compare.json"));
    assert_eq!(json["runs"].as_array().unwrap().len(), 4);
    assert_eq!(json["scenario"]["name"].as_str(), Some("paper-tail"));
    for f in [
        "compare.png",
        "compare.svg",
        "pid-2/run.csv",
        "none/run.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}

/// A two-phase scenario compares whole crossings: each row is its run's whole-crossing peak.
#[test]
fn whole_crossings_are_compared_too() {
    let root = tmp("compare-whole");
    let out = root.join("cmp");
    let (ok, _, err) = antisway(&[
        "simulate",
        "full-crossing",
        "--controller",
        "pid",
        "--controller",
        "adrc",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let rows = common::csv_rows(&out.join("compare.csv"));
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let own = common::read_json(&out.join(&r[0]).join("summary.json"));
        assert!(own["phases"]["forearm_crossing"].is_object());
        let whole = own["peak_offset_mm"].as_f64().unwrap();
        let row: f64 = r[2].parse().unwrap();
        assert!((row - whole).abs() < 1e-6, "{}: {row} vs {whole}", r[0]);
    }
}

/// A parameter beyond what f64 arithmetic holds makes the state NaN: `simulate` refuses the
/// run (exit ≠ 0, the instant and what to look for named) instead of writing the last finite
/// numbers as the run's.
#[test]
fn a_run_that_goes_non_finite_is_an_error() {
    let out = tmp("non-finite");
    // A force beyond the ceiling is refused by its field before any run…
    let (ok, stdout, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--set",
        "wind.force=1e308",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok, "{stdout}");
    assert!(err.contains("`wind.force`: must be finite"), "{err}");
    // …and a combination within the ceilings whose state still overflows (the largest
    // wind on 100 s control periods) is refused when it goes non-finite.
    let (ok, stdout, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--set",
        "wind.force=1e6",
        "--set",
        "integration.control_rate=0.01",
        "--set",
        "duration=41000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok, "{stdout}");
    assert!(
        err.contains("the plant's state became NaN or infinite at t = ")
            && err.contains("wind.force=1e6"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.join("summary.json").exists());
}

/// A scenario's `[robot]` overrides make a robot that must pass a robot file's checks (they
/// were only checked for sign: a 1e300 kg box ran to a peak of 1.5e-297 mm).
#[test]
fn robot_overrides_are_checked_as_a_robot_file_is() {
    for (set, expected) in [
        ("robot.box_mass=1e300", "box_mass"),
        ("robot.box_arm_length=0.0", "box_arm_length"),
        ("robot.forearm_length=0.1", "must be at most forearm_length"),
        ("robot.gravity=1e6", "gravity"),
        ("robot.rear_wheel_mass=500.0", "cannot hang"),
    ] {
        let (ok, _, err) = antisway(&[
            "simulate",
            "paper-calm",
            "--set",
            set,
            "--set",
            "duration=0.5",
        ]);
        assert!(!ok, "{set} was accepted");
        assert!(
            err.contains("[robot] overrides") && err.contains(expected),
            "{set}: {err}"
        );
    }
}

/// A fixed-size array written with extra entries is refused, naming it (serde took the
/// first entries and dropped the rest: `error_range = [-30, 0, 30]` ran as [-30, 0]); a
/// controller's bad gain is named alone, and a rule base given twice (built-in and file) is
/// refused.
#[test]
fn extra_array_entries_and_bad_gains_are_named() {
    let dir = tmp("arrays");
    std::fs::create_dir_all(&dir).unwrap();
    let ctl = dir.join("fz.toml");
    let out = dir.join("o");
    // `simulate` of a short paper-calm with the controller file holding `text`: its stderr.
    let refused = |text: &str| {
        std::fs::write(&ctl, text).unwrap();
        let (ok, _, err) = antisway(&[
            "simulate",
            "paper-calm",
            "--set",
            "duration=0.5",
            "--controller",
            ctl.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok, "{text} was accepted");
        err
    };
    let err = refused("kind = \"fuzzy-pid\"\n[fuzzy]\nerror_range = [-30.0, 0.0, 30.0]\n");
    assert!(
        err.contains("`fuzzy.error_range` has 3 entries but takes 2"),
        "{err}"
    );
    let err =
        refused("kind = \"fuzzy-pid\"\n[fuzzy]\nrules = \"paper-classic-kd\"\nfile = \"x.fis\"\n");
    assert!(
        err.contains("`fuzzy.rules` and `fuzzy.file` are both given"),
        "{err}"
    );
    let err = refused("kind = \"pid\"\n[pid]\nki = nan\n");
    assert!(
        err.contains("`pid.ki`") && err.contains("a gain must be a finite number"),
        "{err}"
    );
    let (ok, _, err) = antisway(&[
        "simulate", "paper-calm", "--set", "duration=0.5", "--set",
        "controller = { kind = \"fuzzy-pid\", fuzzy = { correction_gains = [1.0, 1.0, 1.0, 9.0] } }",
        "--out", out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("scenario [controller]: `fuzzy.correction_gains` has 4 entries but takes 3"),
        "{err}"
    );
}

/// Commands that run the rear arm's phase only (`mjcf`, `analyze`) still refuse a bad
/// forearm phase, and `mjcf` a bad `[controller]`, which it does not use: a value given is
/// checked whether or not it is used.
#[test]
fn unused_sections_are_still_checked() {
    let out = tmp("unused");
    for (cmd, set, expected) in [
        (
            "mjcf",
            "plan.forearm_crossing = { duration = -1.0 }",
            "`plan.forearm_crossing.duration`",
        ),
        (
            "analyze",
            "plan.forearm_crossing = { duration = -1.0 }",
            "`plan.forearm_crossing.duration`",
        ),
        (
            "mjcf",
            "controller = { kind = \"foo\" }",
            "unknown value `foo`",
        ),
    ] {
        let (ok, _, err) = antisway(&[
            cmd,
            "paper-calm",
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok && err.contains(expected), "{cmd} --set {set}: {err}");
    }
}

/// A scenario file that sets nothing runs the defaults, with a note that says so (it ran
/// without a word); a file that sets something gets no such note.
#[test]
fn an_empty_scenario_file_is_noted() {
    let dir = tmp("empty-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text, noted) in [
        ("empty", "# nothing here yet\n\n", true),
        ("one", "duration = 1.0\n", false),
    ] {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.join(name);
        let args = [
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        let (ok, _, err) = antisway(&args);
        assert!(ok, "{err}");
        let said = err.contains("sets nothing") && err.contains("paper-calm");
        assert_eq!(said, noted, "{name}: {err}");
    }
}

/// Runs too short to swing (the plan's first motion is at 5 s): the claims are not checked
/// rather than held on 0/0 (a ratio of NaN held "≤ ¼"), the report has no NaN, and runs
/// shorter than the analysis interval along the crossing still report (it failed with an
/// error about an internal setting, `every`).
#[test]
fn reproduce_of_runs_too_short_to_swing_checks_no_claim() {
    for duration in ["1.0", "0.005"] {
        let out = tmp(&format!("reproduce-short-{duration}"));
        let set = format!("duration={duration}");
        let (ok, stdout, err) = antisway(&[
            "reproduce",
            "--controller",
            "none",
            "--controller",
            "pid",
            "--controller",
            "fuzzy-pid",
            "--controller",
            "feedforward-fuzzy-pid",
            "--no-figures",
            "--set",
            &set,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{duration}: {err}");
        assert!(
            !stdout.contains("[holds]") && !stdout.contains("[fails]"),
            "{stdout}"
        );
        assert!(stdout.contains("reference peak is 0"), "{stdout}");
        let report = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(!report.contains("NaN"), "{duration}: {report}");
    }
}

/// `--controller` given a directory says it is one (it said "not found"), and given a rule
/// base (.fis/.fll) says how a controller names one (it gave a TOML parse error of the rules).
#[test]
fn a_controller_that_is_a_directory_or_a_rule_base_is_named_as_such() {
    let out = tmp("controller-kinds-of-path");
    let o = out.to_str().unwrap();
    for (c, says) in [
        ("controllers", "is a directory"),
        (
            "controllers/paper_fuzzy_pid.fis",
            "is a fuzzy rule base, not a controller",
        ),
        (
            "controllers/paper_fuzzy_pid.fll",
            "file = \"paper_fuzzy_pid.fll\"",
        ),
    ] {
        let (ok, _, err) = antisway(&["simulate", "paper-tail", "--controller", c, "--out", o]);
        assert!(!ok && err.contains(says), "{c}: {err}");
    }
}

/// `reproduce --set` on what the study does not run is refused (the edits were applied to the
/// scenarios and ignored, yet the report said every case "ran … edited by" them).
#[test]
fn reproduce_refuses_edits_it_would_not_run() {
    let out = tmp("reproduce-ignored-edits");
    for (set, says) in [
        ("controller.pid.kp=99", "not a scenario's [controller]"),
        (
            "controller.kind=\"adrc\"",
            "give the controller with --controller",
        ),
        (
            "plan.forearm_crossing.forearm_pitch_peak=0.3",
            "the rear arm's crossing",
        ),
    ] {
        let (ok, _, err) = antisway(&["reproduce", "--set", set, "--out", out.to_str().unwrap()]);
        assert!(!ok && err.contains(says), "{set}: {err}");
    }
}

/// One key set twice is refused (the last one won, and both were listed as applied), however
/// the key is spelled.
#[test]
fn a_key_set_twice_is_refused() {
    let out = tmp("set-twice");
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--set",
        "friction.static_torque=1.0",
        "--set",
        "\"friction\".static_torque=2.0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("set the same key `friction.static_torque`: give each key once"),
        "{err}"
    );
}

/// A table given for a whole section replaced it and dropped the section's other keys
/// without a word (`robot={payload_mass=1}` lost the calibrated inertias): refused, naming
/// them and the dotted form. A table that keeps every key, or one for a section the file
/// does not write, is an edit like any other; a key inside a table also set is refused.
#[test]
fn a_table_that_would_drop_keys_is_refused() {
    let out = tmp("set-table");
    let o = out.to_str().unwrap();
    let (ok, _, err) = antisway(&["simulate", "--set", "robot={payload_mass=1}", "--out", o]);
    assert!(!ok, "{err}");
    assert!(
        err.contains("--set robot={payload_mass=1}: a table replaces the whole [robot]")
            && err.contains("robot.box_inertia")
            && err.contains("e.g. --set robot.payload_mass=1"),
        "{err}"
    );
    let (ok, _, err) = antisway(&[
        "simulate",
        "--set",
        "plan={rear_pitch_peak=0.19}",
        "--out",
        o,
    ]);
    assert!(!ok && err.contains("and would drop its plan."), "{err}");
    // The dotted form, and a table that keeps every key of the section, run.
    let (ok, _, err) = antisway(&["simulate", "--set", "robot.payload_mass=1", "--out", o]);
    assert!(ok, "{err}");
    let servo = "servo={time_constant=0.02, max_speed=1.0, min_angle=-1.0, max_angle=1.0}";
    let (ok, _, err) = antisway(&["simulate", "--set", servo, "--out", o]);
    assert!(ok, "{err}");
    let (ok, _, err) = antisway(&[
        "simulate",
        "--set",
        servo,
        "--set",
        "servo.max_speed=0.5",
        "--out",
        o,
    ]);
    assert!(
        !ok && err.contains("both set `servo.max_speed`, a key inside the other's table"),
        "{err}"
    );
}

/// An --out that is a file is named as such (the OS said "File exists").
#[test]
fn an_out_that_is_a_file_is_named_as_such() {
    let dir = tmp("out-is-a-file");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("taken");
    std::fs::write(&file, "").unwrap();
    let f = file.to_str().unwrap();
    for args in [
        &["simulate", "paper-tail", "--out", f][..],
        &["reproduce", "--controller", "none", "--out", f][..],
        &["analyze", "--out", f][..],
    ] {
        let (ok, _, err) = antisway(args);
        assert!(
            !ok && err.contains(&format!("--out {f}: is a file, not a directory")),
            "{args:?}: {err}"
        );
    }
}

/// A `--set` of a key the run does not read is noted, and a value of the wrong type is
/// answered in plain words (serde's "invalid type: string "x", expected f64", "wanted string
/// or table" and a 1e308 written in 309 digits were what it said).
#[test]
fn set_notes_unread_keys_and_says_wrong_types_plainly() {
    let out = common::fresh_tmp("simulate_cli", "unread");
    let o = out.to_str().unwrap();
    for (set, says) in [
        ("wind.force=5", "not used here (wind.side = \"none\""),
        (
            "plan.initial_rear_pitch=0.1",
            "not used here (it is the start pitch",
        ),
        (
            "sensor.rate_filter_time=0.01",
            "not used here (no controller of this run reads the sensor's dδ/dt",
        ),
    ] {
        let (ok, _, err) = antisway(&["simulate", "paper-calm", "--set", set, "--out", o]);
        assert!(ok, "{err}");
        assert!(err.contains(&format!("note: --set {set}: {says}")), "{err}");
    }
    // With the force given, A and ρ cancel; a gust's timing without a gust is not read.
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--set",
        "wind.area=0.3",
        "--set",
        "wind.gust_start=3",
        "--out",
        o,
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("note: --set wind.area=0.3: not used here (wind.force is given"),
        "{err}"
    );
    assert!(
        err.contains("note: --set wind.gust_start=3: not used here (wind.gust_amplitude = 0"),
        "{err}"
    );
    // ... but A matters when the speed is given.
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--set",
        "wind.speed=9",
        "--set",
        "wind.area=0.3",
        "--out",
        o,
    ]);
    assert!(!ok || !err.contains("wind.area=0.3: not used"), "{err}");
    // An edge longer than the window is refused, naming both fields.
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--set",
        "wind.edge=20",
        "--out",
        o,
    ]);
    assert!(
        !ok && err.contains("`wind.edge`: 20 s is longer than the window (wind.duration = 10 s)"),
        "{err}"
    );
    // A controller file's value its law does not read is noted.
    let ctl = out.join("tracking.toml");
    std::fs::write(&ctl, "kind = \"pid\"\n[pid]\ntracking_time = 0.2\n").unwrap();
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-calm",
        "--controller",
        ctl.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("tracking.toml: pid.tracking_time = 0.2 s is not read"),
        "{err}"
    );
    for (set, says) in [
        (
            "robot.payload_mass=\"x\"",
            "expected a number, got string \"x\"",
        ),
        (
            "seed=1e308",
            "expected a whole number ≥ 0, got floating point `1e308`",
        ),
        ("wind.side=1", "expected a word in quotes"),
    ] {
        let (ok, _, err) = antisway(&["simulate", "paper-calm", "--set", set, "--out", o]);
        assert!(!ok && err.contains(says), "{set}: {err}");
        assert!(err.len() < 300, "{set}: {err}");
    }
}

/// A controller file's errors name the controller once and the key: a `fuzzy.file` that
/// cannot be read names the key and the path tried (it gave only the OS's words), and a bad
/// gain is not prefixed "building controller `pid`: controller `pid`:".
#[test]
fn controller_file_errors_name_the_controller_once_and_the_key() {
    let dir = tmp("controller-errors");
    std::fs::create_dir_all(&dir).unwrap();
    let fuzzy = std::fs::read_to_string("../../controllers/paper_fuzzy_pid.toml").unwrap();
    let gone = dir.join("gone.toml");
    std::fs::write(&gone, with_line(&fuzzy, "rules = ", "file = \"gone.fis\"")).unwrap();
    let pid = std::fs::read_to_string("../../controllers/paper_pid.toml").unwrap();
    let nan = dir.join("nan.toml");
    std::fs::write(&nan, with_line(&pid, "kp = ", "kp = nan")).unwrap();
    for (file, says) in [
        (
            &gone,
            "controller `fuzzy-pid`: `fuzzy.file` = \"gone.fis\": ",
        ),
        (
            &gone,
            "gone.fis: no such file; give the .fis or .fll file's name",
        ),
        (&nan, "controller `pid`: `pid.kp`: "),
    ] {
        for cmd in [&["simulate", "paper-tail"][..], &["analyze"][..]] {
            let mut args = cmd.to_vec();
            args.extend(["--controller", file.to_str().unwrap(), "--out"]);
            let out = dir.join("out");
            args.push(out.to_str().unwrap());
            if cmd[0] == "analyze" {
                args.truncate(args.len() - 2);
            }
            let (ok, _, err) = antisway(&args);
            assert!(!ok && err.contains(says), "{args:?}: {err}");
            assert_eq!(err.matches("controller `").count(), 1, "{args:?}: {err}");
        }
    }
}

/// A single run into a comparison's directory replaces the comparison's table and figure (they
/// stayed, describing other runs), and a comparison replaces a single run's files.
#[test]
fn a_run_replaces_an_earlier_comparisons_files_and_back() {
    let out = tmp("replaces");
    let o = out.to_str().unwrap();
    let compare = [
        "simulate",
        "paper-calm",
        "--controller",
        "pid",
        "--controller",
        "none",
        "--out",
        o,
    ];
    let (ok, _, err) = antisway(&compare);
    assert!(ok, "{err}");
    assert!(out.join("compare.csv").is_file() && out.join("pid").is_dir());
    // A directory of the user's with the name of a label, and other files in it, is kept.
    std::fs::write(out.join("none").join("mine.txt"), "keep").unwrap();
    let (ok, _, err) = antisway(&["simulate", "paper-calm", "--out", o]);
    assert!(ok, "{err}");
    assert!(
        err.contains("note: removed a comparison's compare.csv"),
        "{err}"
    );
    assert!(
        err.contains("note: removed a comparison's run directories pid/ from"),
        "{err}"
    );
    assert!(!out.join("compare.csv").exists() && out.join("run.csv").is_file());
    assert!(!out.join("pid").exists() && out.join("none").join("mine.txt").is_file());
    let (ok, _, err) = antisway(&compare);
    assert!(ok, "{err}");
    assert!(
        err.contains("note: removed a single run's run.csv"),
        "{err}"
    );
    assert!(!out.join("run.csv").exists() && !out.join("summary.json").exists());
}

/// A binary file given as a trajectory or robot file is named as not a text file (the OS
/// said "stream did not contain valid UTF-8"), and a trajectory running past the run's end
/// says that its later rows are not run (they were dropped without a word).
#[test]
fn binary_inputs_and_long_trajectories_are_named() {
    let dir = tmp("binary-long");
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join("bin.csv");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x80, 0x81]).unwrap();
    let out = dir.join("out");
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-calm",
        "--trajectory",
        bin.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("is not a text file; a trajectory is a UTF-8 CSV file"),
        "{err}"
    );
    let (ok, _, err) = antisway(&["robot", "check", bin.to_str().unwrap()]);
    assert!(!ok && err.contains("is not a text file"), "{err}");
    let long = dir.join("long.csv");
    std::fs::write(&long, "time,rear_pitch\n0,0\n10,0.1\n20,0.1\n1000,0.1\n").unwrap();
    let (ok, said, err) = antisway(&[
        "simulate",
        "paper-calm",
        "--trajectory",
        long.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        said.contains("note: the trajectory runs to 1000 s, past the run's end at 41.050 s"),
        "{said}"
    );
}
