//! antisway against MuJoCo (docs/simulator.md, "Cross-check with MuJoCo"): `antisway mjcf`
//! writes the scenario's robot, friction and damping as MJCF, `antisway simulate` a run;
//! tools/mujoco_crosscheck.py replays the run's joint motion (and wind) in MuJoCo and compares
//! the body offsets, and tools/mujoco_closed_loop.py closes antisway's controller (through the C
//! ABI) around MuJoCo's swing. tools/mujoco_tables.py runs every row of the doc's two tables
//! once, on all cores; the tests here share that run:
//!
//! - `mujoco_agrees_with_antisway_on_every_row` holds each row to its tolerance (the joints
//!   follow, δ(t) agrees, the difference shrinks with MuJoCo's friction time constant, the
//!   varying friction is what the varying-friction row's difference comes from);
//! - `the_docs_say_the_mujoco_tables_numbers` looks for what the script prints in the docs
//!   (`antisway_testkit::Doc`), so a result that moves names the stale quote. Checked, in
//!   docs/simulator.md: every line of both tables (headers, separators, each whole row); the
//!   MuJoCo version ("replays a run in MuJoCo 4.1.0"); the replay's prose from its rows at the
//!   exported friction time constant (the uncontrolled peaks' largest relative difference in %,
//!   their differences in µm and antisway's peaks, the whole δ(t)'s largest |Δδ|, "that same ≈
//!   0.05 mm" as the median largest |Δδ| of the rows with the same inputs in both engines that
//!   do not diverge, the diverging fuzzy PID's peak and largest |Δδ|, the varying-friction row's
//!   "3 mm"); the closed loop's prose (the noisy sensor's 0.02 mm, the working controllers'
//!   1.5 µm, the diverging fuzzy PID's peaks to 0.02 %). In README.md's MuJoCo bullet: both
//!   engines' uncontrolled peaks, the whole δ(t)'s largest |Δδ|, the 1.5 µm and the 0.02 mm.
//!   Left out: the rows' labels (the script's own words; the fans' 10.29 N is not computed
//!   here), the script's run time, MuJoCo's time step and the exported time constant (the
//!   MJCF's), "thousands of friction events" (counted by neither script).
//!
//! Needs Python with `mujoco` and `numpy` (`.ci/run` installs them and sets
//! ANTISWAY_REQUIRE_MUJOCO=1, so CI fails without them); elsewhere a machine without them
//! skips these tests and says so on stderr.
mod common;
use antisway_testkit::{workspace_root, Doc};
use common::antisway;
use serde_json::Value;
use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::OnceLock;

/// Whether `python3 -c 'import mujoco, numpy'` works; if not, says on stderr that the test is
/// skipped, or panics when ANTISWAY_REQUIRE_MUJOCO is set.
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

/// Runs `tools/SCRIPT ARGS…` with python3, in the workspace root (so that the paths of
/// shipped files, `controllers/…`, resolve).
fn python(script: &str, args: &[&OsStr]) -> Output {
    let root = workspace_root();
    Command::new("python3")
        .arg(root.join("tools").join(script))
        .args(args)
        .current_dir(&root)
        .output()
        .unwrap_or_else(|e| panic!("run python3 tools/{script}: {e}"))
}

/// The controllers' shared library (built as this test's dev-dependency), for Python's ctypes.
fn ffi_library() -> PathBuf {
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

/// What tools/mujoco_tables.py printed (both tables in Markdown) and wrote (every row's
/// figures, `--json`).
struct Tables {
    markdown: String,
    replay: Vec<Value>,
    closed: Vec<Value>,
}

/// The one run of tools/mujoco_tables.py the tests here share.
fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let started = std::time::Instant::now();
        let dir = common::fresh_tmp("mujoco", "tables");
        let json = dir.join("rows.json");
        let lib = ffi_library();
        let out = python(
            "mujoco_tables.py",
            &[
                env!("CARGO_BIN_EXE_antisway").as_ref(),
                lib.as_os_str(),
                dir.as_os_str(),
                "--json".as_ref(),
                json.as_os_str(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!(
            "tools/mujoco_tables.py took {:.0} s",
            started.elapsed().as_secs_f64()
        );
        let rows = common::read_json(&json);
        let list = |key: &str| {
            rows[key]
                .as_array()
                .unwrap_or_else(|| panic!("no {key} rows: {rows}"))
                .clone()
        };
        let tables = Tables {
            markdown: String::from_utf8(out.stdout).unwrap(),
            replay: list("replay"),
            closed: list("closed_loop"),
        };
        assert!(
            !tables.replay.is_empty() && !tables.closed.is_empty(),
            "{rows}"
        );
        tables
    })
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A row's `simulate` arguments beyond the scenario.
fn args(row: &Value) -> Vec<&str> {
    row["simulate_args"]
        .as_array()
        .unwrap_or_else(|| panic!("no simulate_args: {row}"))
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect()
}

/// The one row of `rows` that `pick` accepts.
fn the_row<'a>(rows: &'a [Value], what: &str, pick: impl Fn(&Value) -> bool) -> &'a Value {
    let found: Vec<_> = rows.iter().filter(|r| pick(r)).collect();
    assert_eq!(found.len(), 1, "{what}: {} rows", found.len());
    found[0]
}

/// The replay row of `scenario` with `extra` arguments at the exported friction time constant.
fn exported<'a>(rows: &'a [Value], scenario: &str, extra: &[&str]) -> &'a Value {
    the_row(rows, &format!("{scenario} {extra:?}"), |r| {
        r["scenario"] == scenario && args(r) == extra && r["friction_time_constant_s"].is_null()
    })
}

fn diverges(row: &Value) -> bool {
    row["label"].as_str().unwrap().contains("(diverges")
}

/// |MuJoCo's peak − antisway's| / antisway's, in %.
fn peak_difference_percent(row: &Value, theirs: &str) -> f64 {
    let p = &row["figures"]["peak_offset_mm"];
    (f(&p[theirs]) - f(&p["antisway"])).abs() / f(&p["antisway"]) * 100.0
}

fn largest_difference_mm(row: &Value) -> f64 {
    f(&row["figures"]["max_abs_difference_mm"])
}

fn max(xs: impl IntoIterator<Item = f64>) -> f64 {
    xs.into_iter().fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn mujoco_agrees_with_antisway_on_every_row() {
    if !mujoco_available() {
        return;
    }
    let Tables { replay, closed, .. } = tables();
    let tracking = |r: &Value| f(&r["figures"]["worst_joint_tracking_error_rad"]);
    let rms = |r: &Value| f(&r["figures"]["rms_difference_mm"]);
    let peaks = |r: &Value, theirs: &str| {
        let p = &r["figures"]["peak_offset_mm"];
        (f(&p["antisway"]), f(&p[theirs]))
    };

    // The replay: MuJoCo's joints follow antisway's, and with the same inputs (the exported
    // friction time constant, friction the same all along the line) δ(t) agrees.
    let varying = exported(replay, "paper-prototype-calm", &[]);
    for r in replay {
        let label = &r["label"];
        if diverges(r) {
            // θ1 runs to its stop, the swing to 0.29 m: still the same run.
            assert!(tracking(r) < 1e-3, "{label}: {r}");
            assert!(peak_difference_percent(r, "mujoco") < 0.1, "{label}: {r}");
            assert!(largest_difference_mm(r) < 0.5, "{label}: {r}");
            continue;
        }
        assert!(tracking(r) < 5e-5, "{label}: joints {} rad", tracking(r));
        if r["friction_time_constant_s"].is_null() && r != varying {
            assert!(
                largest_difference_mm(r) < 0.1 && rms(r) < 0.03,
                "{label}: difference max {} mm, rms {} mm",
                largest_difference_mm(r),
                rms(r)
            );
        }
    }
    // MuJoCo's smoothed static friction: the shorter its time constant, the closer.
    let calm: Vec<f64> = replay
        .iter()
        .filter(|r| r["scenario"] == "paper-calm" && args(r).is_empty())
        .map(largest_difference_mm)
        .collect();
    assert_eq!(calm.len(), 3, "{calm:?}");
    assert!(calm[0] > calm[1] && calm[1] > calm[2], "{calm:?}");
    // The varying friction (MuJoCo has only its mean) is what that row's difference is.
    let constant = exported(
        replay,
        "paper-prototype-calm",
        &["--set", "friction.variation=0"],
    );
    assert!(
        largest_difference_mm(varying) > 10.0 * largest_difference_mm(constant),
        "{varying} {constant}"
    );
    // The uncontrolled peaks: antisway's calibration (docs/simulator.md's table) and MuJoCo's.
    for (scenario, calibrated) in [("paper-calm", 49.31), ("paper-tail", 58.60)] {
        let (ours, theirs) = peaks(exported(replay, scenario, &[]), "mujoco");
        assert!((ours - calibrated).abs() < 0.01, "{scenario}: {ours} mm");
        assert!(
            (theirs - ours).abs() < 0.05,
            "{scenario}: {ours} vs {theirs} mm"
        );
    }
    let (pid, _) = peaks(
        exported(replay, "paper-calm", &["--controller", "pid"]),
        "mujoco",
    );
    assert!(pid < 0.2, "{pid}");

    // The closed loop: antisway's controllers through the C ABI around MuJoCo's swing give
    // antisway's run, to 0.01 mm with an ideal sensor and 0.05 mm with a noisy, biased one
    // (MuJoCo sees antisway's sensor errors).
    for r in closed {
        let label = &r["label"];
        let (ours, theirs) = peaks(r, "mujoco_closed_loop");
        if diverges(r) {
            assert!(
                peak_difference_percent(r, "mujoco_closed_loop") < 0.1,
                "{label}: {r}"
            );
            continue;
        }
        let noisy = args(r).iter().any(|a| a.starts_with("sensor."));
        let tol = if noisy { 0.05 } else { 0.01 };
        assert!(
            (ours - theirs).abs() < tol,
            "{label}: {ours} vs {theirs} mm"
        );
        assert!(largest_difference_mm(r) < tol, "{label}: {r}");
        assert!(tracking(r) < 2e-4, "{label}: joints {} rad", tracking(r));
        assert_eq!(
            r["figures"]["controller_faults"].as_u64(),
            Some(0),
            "{label}: {r}"
        );
    }
}

#[test]
fn the_docs_say_the_mujoco_tables_numbers() {
    if !mujoco_available() {
        return;
    }
    let Tables {
        markdown,
        replay,
        closed,
    } = tables();
    let (replay, closed) = (replay.as_slice(), closed.as_slice());
    let lines: Vec<&str> = markdown.lines().filter(|l| l.starts_with('|')).collect();
    // A header and a separator for each table, and a line a row.
    assert_eq!(lines.len(), 4 + replay.len() + closed.len(), "{markdown}");

    let mut sim = Doc::open("docs/simulator.md");
    for line in &lines {
        sim.says(line);
    }

    let versions: Vec<&Value> = replay
        .iter()
        .chain(closed)
        .map(|r| &r["figures"]["mujoco_version"])
        .collect();
    assert!(versions.iter().all(|v| *v == versions[0]), "{versions:?}");
    let version = versions[0].as_str().unwrap();
    sim.says(&format!("replays a run in MuJoCo {version}:"));

    // The replay: the uncontrolled paper robot without wind, in the tailwind and the headwind.
    let uncontrolled = ["paper-calm", "paper-tail", "paper-head"].map(|s| exported(replay, s, &[]));
    let peaks = uncontrolled.map(|r| {
        let p = &r["figures"]["peak_offset_mm"];
        (f(&p["antisway"]), f(&p["mujoco"]))
    });
    let percent = max(uncontrolled.map(|r| peak_difference_percent(r, "mujoco")));
    let microns = peaks.map(|(ours, theirs)| format!("{:.0}", (theirs - ours) * 1000.0));
    let ours_2 = peaks.map(|(ours, _)| format!("{ours:.2}"));
    let whole = max(uncontrolled.map(largest_difference_mm));
    sim.says(&format!(
        "gives antisway's uncontrolled peaks to {percent:.2} % ({}, {} and {} µm of {}, {} and {} mm: \
         no wind, tailwind, headwind) and the whole δ(t) to {whole:.2} mm.",
        microns[0], microns[1], microns[2], ours_2[0], ours_2[1], ours_2[2]
    ));

    // Same inputs in both engines: the exported time constant, and not the row whose friction
    // varies along the line (MuJoCo's is its mean).
    let varying = exported(replay, "paper-prototype-calm", &[]);
    let mut same_inputs: Vec<f64> = replay
        .iter()
        .filter(|r| r["friction_time_constant_s"].is_null() && *r != varying && !diverges(r))
        .map(largest_difference_mm)
        .collect();
    same_inputs.sort_by(f64::total_cmp);
    let n = same_inputs.len();
    let median = (same_inputs[(n - 1) / 2] + same_inputs[n / 2]) / 2.0;
    sim.says(&format!(
        "Where both engines have the same inputs what is left is that same ≈ {median:.2} mm"
    ));

    let fuzzy = exported(replay, "paper-tail", &["--controller", "fuzzy-pid"]);
    assert!(diverges(fuzzy), "{fuzzy}");
    sim.says(&format!(
        "the box {:.0} mm out, agrees to {:.2} mm.",
        f(&fuzzy["figures"]["peak_offset_mm"]["antisway"]),
        largest_difference_mm(fuzzy)
    ));
    sim.says(&format!(
        "hence the {:.0} mm in that row.",
        largest_difference_mm(varying)
    ));

    // The closed loop: the noisy sensor's rows, the working controllers, the diverging one.
    let noisy = max(closed
        .iter()
        .filter(|r| args(r).iter().any(|a| a.starts_with("sensor.")))
        .map(largest_difference_mm));
    let working = max(closed
        .iter()
        .filter(|r| args(r).is_empty() && !diverges(r))
        .map(largest_difference_mm));
    let diverging = the_row(closed, "the diverging controller", diverges);
    sim.says(&format!("and still agree to {noisy:.2} mm."));
    sim.says(&format!(
        "every working controller's δ(t) agrees to {:.1} µm, and the paper's fuzzy PID diverges \
         in MuJoCo exactly as in antisway (its peak to {:.2} %).",
        working * 1000.0,
        peak_difference_percent(diverging, "mujoco_closed_loop")
    ));
    sim.finish();

    let mut readme = Doc::open("README.md");
    let theirs_3 = format!("{:.3} / {:.3} / {:.3}", peaks[0].1, peaks[1].1, peaks[2].1);
    let ours_3 = format!("{:.3} / {:.3} / {:.3}", peaks[0].0, peaks[1].0, peaks[2].0);
    readme.says(&format!(
        "swings the uncontrolled paper robot to {theirs_3} mm against antisway's {ours_3} mm and \
         follows its whole δ(t) to {whole:.2} mm"
    ));
    readme.says(&format!(
        "every working one agrees to {:.1} µm ({noisy:.2} mm with a noisy sensor,",
        working * 1000.0
    ));
    readme.finish();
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
