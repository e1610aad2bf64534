//! antisway's swing against MuJoCo's: `antisway mjcf` writes the scenario's robot, friction
//! and damping as MJCF, `antisway simulate` a run, and tools/mujoco_crosscheck.py replays the
//! run's joint motion (and wind) in MuJoCo and compares the body offsets (docs/simulator.md,
//! "Cross-check with MuJoCo").
//!
//! Needs Python with `mujoco` and `numpy` (`.ci/run` installs them and sets
//! ANTISWAY_REQUIRE_MUJOCO=1, so CI fails without them); elsewhere a machine without them
//! skips these tests and says so on stderr.
mod common;
use common::antisway;
use std::process::Command;

fn mujoco_available() -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import mujoco, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var_os("ANTISWAY_REQUIRE_MUJOCO").is_none(),
            "ANTISWAY_REQUIRE_MUJOCO is set but `python3 -c 'import mujoco, numpy'` fails: pip install mujoco numpy"
        );
        eprintln!("skipped: python3 cannot import mujoco and numpy (pip install mujoco numpy)");
    }
    ok
}

/// Runs `tools/SCRIPT ARGS…` with python3.
fn python(script: &str, args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new("python3")
        .arg(format!(
            "{}/../../tools/{script}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .args(args)
        .output()
        .unwrap()
}

/// (antisway's peak |δ|, MuJoCo's), mm, of the run replayed in MuJoCo; checks that the
/// joints followed (to 1e-5 rad) and that δ(t) agreed all along (largest
/// difference below 0.1 mm, RMS below 0.03 mm).
fn crosscheck(scenario: &str, extra: &[&str], tag: &str) -> (f64, f64) {
    let dir = common::fresh_tmp("mujoco", tag);
    let xml = dir.join("robot.xml");
    let run = dir.join("run");
    let (ok, _, err) = antisway(&["mjcf", scenario, "--out", xml.to_str().unwrap()]);
    assert!(ok, "{err}");
    let mut args = vec!["simulate", scenario, "--out", run.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (ok, _, err) = antisway(&args);
    assert!(ok, "{err}");
    let json = dir.join("check.json");
    let csv = run.join("run.csv");
    let out = python(
        "mujoco_crosscheck.py",
        &[
            xml.as_os_str(),
            csv.as_os_str(),
            "--json".as_ref(),
            json.as_os_str(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j = common::read_json(&json);
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    assert!(f(&j["worst_joint_tracking_error_rad"]) < 1e-5, "{j}");
    let (worst, rms) = (f(&j["max_abs_difference_mm"]), f(&j["rms_difference_mm"]));
    assert!(
        worst < 0.1 && rms < 0.03,
        "{scenario} {extra:?}: difference max {worst}, rms {rms} mm"
    );
    (
        f(&j["peak_offset_mm"]["antisway"]),
        f(&j["peak_offset_mm"]["mujoco"]),
    )
}

#[test]
fn mujoco_swings_the_uncontrolled_paper_robot_as_antisway_does() {
    if !mujoco_available() {
        return;
    }
    let (ours, theirs) = crosscheck("paper-calm", &[], "calm");
    // The paper's 49.31 mm (calibrated), and MuJoCo within 0.1 mm of it all along.
    assert!((ours - 49.31).abs() < 0.01, "{ours}");
    assert!((theirs - ours).abs() < 0.05, "peaks {ours} vs {theirs} mm");
}

#[test]
fn mujoco_follows_the_swing_under_the_pids_moving_forearm() {
    if !mujoco_available() {
        return;
    }
    let (ours, _) = crosscheck("paper-calm", &["--controller", "pid"], "pid");
    assert!(ours < 0.2, "{ours}");
}

#[test]
fn mujoco_swings_under_the_tailwind_as_antisway_does() {
    if !mujoco_available() {
        return;
    }
    // The wind's calibrated lever (the site wind_point) and force (run.csv) in MuJoCo.
    let (ours, theirs) = crosscheck("paper-tail", &[], "tail");
    assert!((ours - 58.60).abs() < 0.01, "{ours}");
    assert!((theirs - ours).abs() < 0.05, "peaks {ours} vs {theirs} mm");
}

#[test]
fn a_windy_run_needs_the_wind_point() {
    if !mujoco_available() {
        return;
    }
    let dir = common::fresh_tmp("mujoco", "wind");
    let xml = dir.join("r.xml");
    let (ok, stdout, _) = antisway(&["mjcf", "paper-tail", "--out", xml.to_str().unwrap()]);
    assert!(ok && stdout.contains("MJCF has no wind"), "{stdout}");
    // The same model without its wind site cannot replay a windy run: said, not guessed.
    let text = std::fs::read_to_string(&xml).unwrap();
    let cut: String = text
        .lines()
        .filter(|l| !l.contains("wind_point"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(cut, text);
    std::fs::write(&xml, cut).unwrap();
    let (ok, _, err) = antisway(&[
        "simulate",
        "paper-tail",
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let csv = dir.join("run/run.csv");
    let out = python("mujoco_crosscheck.py", &[xml.as_os_str(), csv.as_os_str()]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no site wind_point"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The controllers' shared library (built as this test's dev-dependency), for Python's ctypes.
fn ffi_library() -> std::path::PathBuf {
    let deps = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    for dir in [deps.clone(), deps.parent().unwrap().to_path_buf()] {
        let p = dir.join("libantisway_ffi.so");
        if p.exists() {
            return p;
        }
    }
    panic!("no libantisway_ffi.so beside {}", deps.display());
}

/// antisway's controller, built through the C ABI, closing the loop around MuJoCo's swing
/// (tools/mujoco_closed_loop.py) gives antisway's closed-loop run.
#[test]
fn the_controllers_close_the_loop_around_mujoco_as_around_antisway() {
    if !mujoco_available() {
        return;
    }
    let dir = common::fresh_tmp("mujoco", "closed");
    let xml = dir.join("tail.xml");
    let (ok, _, err) = antisway(&["mjcf", "paper-tail", "--out", xml.to_str().unwrap()]);
    assert!(ok, "{err}");
    // (controller, scenario edits, largest |Δδ| allowed in mm): ideal sensor, and a noisy,
    // biased one (thousands of friction events; MuJoCo sees antisway's sensor errors).
    let noisy = [
        "--set",
        "sensor.noise_std=0.0005",
        "--set",
        "sensor.bias=0.0003",
    ];
    for (file, sets, tol) in [
        ("controllers/paper_pid.toml", &[][..], 0.01),
        ("controllers/adrc.toml", &[][..], 0.01),
        ("controllers/paper_pid.toml", &noisy[..], 0.05),
    ] {
        let run = dir.join(format!("{}-{}", file.replace('/', "-"), sets.len()));
        let mut args = vec![
            "simulate",
            "paper-tail",
            "--controller",
            file,
            "--out",
            run.to_str().unwrap(),
        ];
        args.extend_from_slice(sets);
        let (ok, _, err) = antisway(&args);
        assert!(ok, "{err}");
        let json = run.join("closed.json");
        let controller = format!("{}/../../{file}", env!("CARGO_MANIFEST_DIR"));
        let lib = ffi_library();
        let out = python(
            "mujoco_closed_loop.py",
            &[
                xml.as_os_str(),
                run.as_os_str(),
                controller.as_ref(),
                "--lib".as_ref(),
                lib.as_os_str(),
                "--json".as_ref(),
                json.as_os_str(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let j = common::read_json(&json);
        let f = |v: &serde_json::Value| v.as_f64().unwrap();
        let (ours, theirs) = (
            f(&j["peak_offset_mm"]["antisway"]),
            f(&j["peak_offset_mm"]["mujoco_closed_loop"]),
        );
        assert!(
            (ours - theirs).abs() < tol,
            "{file} {sets:?}: {ours} vs {theirs} mm"
        );
        assert!(f(&j["max_abs_difference_mm"]) < tol, "{file} {sets:?}: {j}");
        assert_eq!(j["controller_faults"].as_u64(), Some(0), "{file}");
    }
}
