//! `antisway statics` and `antisway robot check`: outputs agree with the library, bad input
//! exits non-zero with a message naming the problem.
use antisway_model::{Loads, Robot};
mod common;
use common::antisway;

fn json(args: &[&str]) -> serde_json::Value {
    let (ok, out, err) = antisway(args);
    assert!(ok, "{err}");
    serde_json::from_str(&out).expect("JSON output")
}

#[test]
fn statics_json_matches_the_library() {
    let v = json(&[
        "statics",
        "--forearm-pitch",
        "-5",
        "--rear-pitch",
        "25",
        "--wind-force",
        "7",
        "--friction-torque",
        "0.5",
        "--robot",
        "robots/paper.toml",
        "--json",
    ]);
    let e = Robot::paper()
        .static_equilibrium(
            (-5f64).to_radians(),
            25f64.to_radians(),
            Loads {
                wind_force: 7.0,
                friction_torque: 0.5,
                ..Loads::NONE
            },
        )
        .unwrap();
    assert_eq!(v["body_offset_m"].as_f64().unwrap(), e.body_offset);
    assert_eq!(
        v["l8_box_distance_m"].as_f64().unwrap(),
        e.geometry.box_distance
    );
    let check = v["eq9_bracketing_body_offset_m"].as_f64().unwrap();
    assert!((check - e.body_offset).abs() < 1e-12);
}

#[test]
fn solve_forearm_gives_zero_offset() {
    let v = json(&[
        "statics",
        "--solve-forearm",
        "--rear-pitch",
        "30",
        "--wind-force",
        "-10",
        "--json",
    ]);
    assert!(v["check_body_offset_m"].as_f64().unwrap().abs() < 1e-12);
    let t1 = v["forearm_pitch_rad"].as_f64().unwrap();
    let lib = Robot::paper()
        .forearm_pitch_for_zero_offset(30f64.to_radians(), Loads::wind(-10.0), 0.0)
        .unwrap();
    assert!((t1 - lib).abs() < 1e-12);
}

#[test]
fn wind_speed_uses_eq12_with_the_box_area() {
    let v = json(&[
        "statics",
        "--forearm-pitch",
        "0",
        "--rear-pitch",
        "0",
        "--wind-speed",
        "10",
        "--json",
    ]);
    let f = v["wind_force_n"].as_f64().unwrap();
    assert!((f - 0.5 * 1.225 * 0.168 * 100.0).abs() < 1e-12, "{f}");
}

#[test]
fn sweep_prints_one_row_per_step() {
    let (ok, out, err) = antisway(&[
        "statics",
        "--forearm-pitch",
        "0",
        "--rear-sweep",
        "0:40:10",
        "--wind-force",
        "-10,0,10",
    ]);
    assert!(ok, "{err}");
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 6, "{out}"); // header + 5 rows
    assert!(
        rows[1].starts_with("| 0 | -39.30 | 0.00 | 39.30 |"),
        "{out}"
    );
}

#[test]
fn out_of_domain_input_fails_with_a_message() {
    for (args, needle) in [
        (
            vec!["statics", "--forearm-pitch", "90", "--rear-pitch", "0"],
            "forearm_pitch",
        ),
        (vec!["statics", "--rear-pitch", "0"], "--forearm-pitch"),
        (
            vec!["statics", "--forearm-pitch", "0", "--rear-pitch", "NaN"],
            "--rear-pitch",
        ),
        (
            vec![
                "statics",
                "--forearm-pitch",
                "0",
                "--rear-pitch",
                "0",
                "--friction-torque",
                "1000",
            ],
            "no rest pose",
        ),
        (
            vec![
                "statics",
                "--solve-forearm",
                "--rear-pitch",
                "50",
                "--wind-force",
                "100",
            ],
            "zero body offset",
        ),
        (
            vec!["statics", "--forearm-pitch", "0", "--rear-sweep", "0:40"],
            "FROM:TO:STEP",
        ),
        (
            vec![
                "statics",
                "--forearm-pitch",
                "0",
                "--rear-pitch",
                "0",
                "--wind-force",
                "1,2",
            ],
            "--rear-sweep",
        ),
    ] {
        let (ok, _, err) = antisway(&args);
        assert!(!ok, "{args:?} should fail");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn robot_check_accepts_the_paper_file_and_names_bad_fields() {
    let (ok, out, err) = antisway(&["robot", "check", "robots/paper.toml"]);
    assert!(ok, "{err}");
    assert!(
        out.contains("valid robot") && out.contains("122.833200"),
        "{out}"
    );
    let dir = common::fresh_tmp("statics-cli", "robot-check");
    std::fs::create_dir_all(&dir).unwrap();
    let paper = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/paper.toml"
    ))
    .unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        paper.replace("line_radius = 0.01", "line_radius = -0.01"),
    )
    .unwrap();
    let (ok, _, err) = antisway(&["robot", "check", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("line_radius") && err.contains("positive"),
        "{err}"
    );
    std::fs::write(&bad, paper.replace("box_mass = 11.5", "")).unwrap();
    let (ok, _, err) = antisway(&["robot", "check", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("missing field `box_mass`"), "{err}");
}

/// Options only one mode reads are refused in the others (they were dropped unchecked:
/// `--air-density -5` passed beside a --wind-force), and a robot whose joint limits exclude
/// 0° is checked and solved at its limits (it was refused with "forearm_pitch = 0° is outside
/// the joint limits", values the user never gave).
#[test]
fn options_without_their_mode_are_refused_and_limits_off_zero_work() {
    for (args, says) in [
        (
            &[
                "statics",
                "--forearm-pitch",
                "0",
                "--rear-pitch",
                "5",
                "--air-density",
                "-5",
            ][..],
            "--air-density: only --wind-speed uses it",
        ),
        (
            &[
                "statics",
                "--forearm-pitch",
                "0",
                "--rear-pitch",
                "5",
                "--initial-guess",
                "3",
            ][..],
            "--initial-guess: only --solve-forearm uses it",
        ),
    ] {
        let (ok, _, err) = antisway(args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
    }
    let dir = common::fresh_tmp("statics-cli", "limits");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("limits.toml");
    let text = std::fs::read_to_string("../../robots/paper.toml").unwrap();
    std::fs::write(
        &file,
        common::with_line(
            &text,
            "forearm_pitch_min_deg",
            "forearm_pitch_min_deg = 10.0",
        ),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let (ok, out, err) = antisway(&["robot", "check", f]);
    assert!(ok, "{err}");
    assert!(out.contains("\"symmetric\" below is θ1 = 10.0°"), "{out}");
    let (ok, _, err) = antisway(&[
        "statics",
        "--robot",
        f,
        "--forearm-pitch",
        "20",
        "--rear-pitch",
        "5",
    ]);
    assert!(ok, "{err}");
    // A wind lever moves the wind off the box centre, where the paper's Eq. 11 has it: its
    // route is not shown beside (it was, as if comparable), and the lever is a length.
    let (ok, out, err) = antisway(&[
        "statics",
        "--forearm-pitch",
        "0",
        "--rear-pitch",
        "10",
        "--wind-force",
        "10",
        "--wind-lever",
        "0.2",
    ]);
    assert!(
        ok && out.contains("not shown: Eq. 11 has the wind at the box centre"),
        "{out}{err}"
    );
    let (ok, _, err) = antisway(&[
        "statics",
        "--forearm-pitch",
        "0",
        "--rear-pitch",
        "10",
        "--wind-lever=-1000",
    ]);
    assert!(!ok && err.contains("--wind-lever -1000 m"), "{err}");
    // Huge values in e-notation (they printed 309 digits).
    let (ok, _, err) = antisway(&["statics", "--forearm-pitch", "1e308", "--rear-pitch", "5"]);
    assert!(
        !ok && err.contains("forearm_pitch = 1.000e308°") && err.len() < 300,
        "{err}"
    );
    let (ok, _, err) = antisway(&["calibrate", "--zeta", "1e-320", "--dry-run"]);
    assert!(
        !ok && err
            .contains("--zeta 1e-320: the swing mode's damping ratio must be within [0.001, 1)"),
        "{err}"
    );
}
