//! Host and emulated board as two real processes (the built `antisway` binary), over a
//! pseudo-terminal pair and over UDP loopback, with the real plant (antisway-sim) and
//! the real fuzzy PID (antisway-control). Real-time runs: the tests take tens of
//! seconds in all and run one at a time so they do not disturb each other's timing.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::Duration;

use antisway_control::config::build_for_robot;
use antisway_control::{ControllerConfig, ControllerKind};
use antisway_sim::{builtin, Scenario};

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

const BIN: &str = env!("CARGO_BIN_EXE_antisway");

/// A child process that is killed if the test ends early.
struct Proc(Option<Child>);

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Proc {
    fn wait(mut self) -> Output {
        self.0.take().unwrap().wait_with_output().unwrap()
    }
}

/// Waits for the host, then for the board (which runs on after the host's safe stop): both
/// must end well, or the one that did not is named with its stderr.
fn both_succeed(host: Proc, board: Proc) {
    for (who, p) in [("host", host), ("board", board)] {
        let out = p.wait();
        assert!(
            out.status.success(),
            "{who} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[path = "common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

/// An empty directory of the test's own, removed when the test passes (a [`Proc`] declared
/// after it is stopped first).
fn tmp(name: &str) -> TmpPath {
    TmpPath::dir("link", name)
}

/// Starts `antisway board-sim` and returns it with the address line it printed
/// ("serial port /dev/pts/N" or "udp 127.0.0.1:PORT").
fn start_board(args: &[&str]) -> (Proc, String) {
    let mut c = Command::new(BIN)
        .arg("board-sim")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(c.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let where_ = line
        .trim()
        .strip_prefix("board-sim: ")
        .unwrap_or_else(|| panic!("board said {line:?}"))
        .to_string();
    (Proc(Some(c)), where_)
}

fn host_args(where_: &str) -> Vec<String> {
    if let Some(p) = where_.strip_prefix("serial port ") {
        vec!["--port".into(), p.into()]
    } else if let Some(a) = where_.strip_prefix("udp ") {
        vec!["--udp".into(), a.into()]
    } else {
        panic!("unknown board address {where_}")
    }
}

fn start_host(where_: &str, args: &[&str]) -> Proc {
    let c = Command::new(BIN)
        .arg("hil")
        .args(host_args(where_))
        .args(args)
        .arg("--quiet")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    Proc(Some(c))
}

fn json(p: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&t).unwrap()
}

/// CSV as rows of named fields.
fn csv_rows(p: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(p).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|x| {
            h.iter()
                .cloned()
                .zip(x.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

fn f(row: &std::collections::HashMap<String, String>, k: &str) -> f64 {
    row[k].parse().unwrap_or(f64::NAN)
}

/// The offline simulation of the same segment: paper-calm, fuzzy PID, 200 Hz, 10 s.
fn offline_offsets(rate: f64, duration: f64) -> Vec<(f64, f64, f64)> {
    let mut s = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    s.integration.control_rate = rate;
    s.duration = duration;
    let model = s.build().unwrap();
    let cfg = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
    let mut ctl = build_for_robot(
        &cfg,
        model.joint_limits(),
        1.0 / rate,
        &model.robot,
        0.0,
        None,
    )
    .unwrap();
    let r = antisway_sim::run(&model, ctl.as_mut(), true);
    r.trace
        .unwrap()
        .iter()
        .map(|x| (x.time, x.body_offset, x.forearm_pitch))
        .collect()
}

/// Runs the 10 s fuzzy-PID segment over `transport` and compares the board's δ trace
/// (the plant's true δ each tick) with the offline simulation.
fn segment_matches_offline(transport: &[&str], tag: &str) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let d = tmp(tag);
    let (blog, bsum, hsum) = (
        d.join("board.csv"),
        d.join("board.json"),
        d.join("host.json"),
    );
    let mut bargs = vec!["--rate", "200", "--duration", "10", "--wait-for-host", "10"];
    bargs.extend_from_slice(transport);
    let blog_s = blog.to_str().unwrap().to_string();
    let bsum_s = bsum.to_str().unwrap().to_string();
    bargs.extend_from_slice(&["--log", &blog_s, "--summary", &bsum_s]);
    let (board, where_) = start_board(&bargs);
    // The host stops first (9.9 s on its clock) and safe-stops the board, which runs on
    // to its 10 s of plant time.
    let host = start_host(
        &where_,
        &[
            "--rate",
            "200",
            "--controller",
            "fuzzy-pid",
            "--duration",
            "9.9",
            "--summary",
            hsum.to_str().unwrap(),
        ],
    );
    both_succeed(host, board);

    let hs = json(&hsum);
    let bs = json(&bsum);
    assert_eq!(hs["outcome"]["kind"], "completed");
    assert_eq!(bs["ticks"], 2000);
    assert_eq!(bs["rx"]["bad_frames"], 0);
    assert_eq!(hs["rx"]["bad_frames"], 0);
    // The host judged its loop first: the fuzzy PID at 200 Hz on paper-calm has 18.0 ms of
    // delay margin (the held wheel's loop; `antisway analyze` at that rate).
    let margin = hs["delay_margin_ms"].as_f64().unwrap();
    assert!((margin - 18.0).abs() < 0.1, "{margin}");

    let rows = csv_rows(&blog);
    let off = offline_offsets(200.0, 10.0);
    // Compare while the host was in charge (it stops at 9.9 s and safe-stops the board).
    let n = rows
        .iter()
        .take_while(|r| f(r, "board_time_s") < 9.85)
        .count();
    assert!(n > 1900, "{n} rows");
    let (mut worst, mut worst_pitch): (f64, f64) = (0.0, 0.0);
    for (r, (t, dl, p1)) in rows.iter().zip(&off).take(n) {
        assert!((f(r, "board_time_s") - t).abs() < 1e-6, "same time grid");
        worst = worst.max((f(r, "body_offset_m") - dl).abs());
        worst_pitch = worst_pitch.max((f(r, "forearm_pitch_rad") - p1).abs());
    }
    let peak = off.iter().take(n).fold(0.0_f64, |m, x| m.max(x.1.abs()));
    let pitch_peak = off.iter().take(n).fold(0.0_f64, |m, x| m.max(x.2.abs()));
    let late = bs["late_answers"].as_u64().unwrap();
    eprintln!(
        "{tag}: max |δ_hil − δ_offline| = {:.3e} mm over {n} ticks (offline peak {:.3} mm), \
         max |θ1_hil − θ1_offline| = {:.3e}° (offline peak {:.3}°), {late} late answers, answer latency {}",
        worst * 1e3,
        peak * 1e3,
        worst_pitch.to_degrees(),
        pitch_peak.to_degrees(),
        bs["answer_latency"]
    );
    // The controller's action, the larger signal here: θ1 within 0.01° (or 2 % of its peak).
    assert!(
        pitch_peak > 1e-3,
        "the controller must act ({pitch_peak} rad)"
    );
    let pitch_tol = if late == 0 {
        0.01_f64.to_radians()
    } else {
        0.01_f64.to_radians().max(0.02 * pitch_peak)
    };
    assert!(
        worst_pitch <= pitch_tol,
        "θ1 differs by {worst_pitch} rad > {pitch_tol} rad"
    );
    assert!(peak > 1e-5, "the segment must move the box ({peak} m)");
    // Stated tolerance: 1 µm, or 2 % of the segment's peak |δ| when some answers came
    // too late (each late answer acts one 5 ms tick later: timing jitter, the only
    // difference from the offline run).
    let tol = if late == 0 {
        1e-6
    } else {
        1e-6_f64.max(0.02 * peak)
    };
    assert!(
        worst <= tol,
        "max difference {worst} m > {tol} m with {late} late answers"
    );
}

#[test]
fn pty_segment_matches_offline_simulation() {
    segment_matches_offline(&["--pty"], "pty");
}

#[test]
fn udp_segment_matches_offline_simulation() {
    segment_matches_offline(&["--udp", "127.0.0.1:0"], "udp");
}

#[test]
fn one_percent_corruption_none_accepted_run_completes() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let d = tmp("corrupt");
    let (bsum, hlog, hsum) = (
        d.join("board.json"),
        d.join("host.csv"),
        d.join("host.json"),
    );
    let (board, where_) = start_board(&[
        "--udp",
        "127.0.0.1:0",
        "--rate",
        "200",
        "--duration",
        "4",
        "--wait-for-host",
        "10",
        "--corrupt-pct",
        "1",
        "--corrupt-rx-pct",
        "1",
        "--seed",
        "11",
        "--summary",
        bsum.to_str().unwrap(),
    ]);
    let host = start_host(
        &where_,
        &[
            "--rate",
            "200",
            "--duration",
            "3.8",
            "--log",
            hlog.to_str().unwrap(),
            "--summary",
            hsum.to_str().unwrap(),
        ],
    );
    both_succeed(host, board);
    let bs = json(&bsum);
    let hs = json(&hsum);
    let corrupted: Vec<u64> = bs["corrupted_seqs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert!(corrupted.len() >= 3, "1 % of ~760 frames: {corrupted:?}");
    // Every corrupted frame was refused: none of their sequence numbers was ever used.
    let used: std::collections::HashSet<u64> = csv_rows(&hlog)
        .iter()
        .filter_map(|r| r["telemetry_seq"].parse().ok())
        .collect();
    for s in &corrupted {
        assert!(!used.contains(s), "corrupted frame {s} was accepted");
    }
    // The log carries the gains the fuzzy PID (hil's default) used: its schedule's centre
    // gives Kp ≈ 0.326 while the swing is small.
    let kp: Vec<f64> = csv_rows(&hlog)
        .iter()
        .filter(|r| r["controlled"] == "1")
        .map(|r| r["kp"].parse().unwrap())
        .collect();
    assert!(
        !kp.is_empty() && kp.iter().all(|k| (k - 0.326).abs() < 0.05),
        "{:?}",
        &kp[..3.min(kp.len())]
    );
    let bad = hs["rx"]["bad_frames"].as_u64().unwrap();
    assert!(
        bad >= 1 && bad <= corrupted.len() as u64,
        "{bad} bad frames for {} corrupted",
        corrupted.len()
    );
    assert_eq!(hs["outcome"]["kind"], "completed");
    assert_eq!(hs["telemetry_out_of_range"], 0);
    // The other direction: commands corrupted on the board's receive side. Each one's
    // sequence number never got accepted (a gap), none was acted on.
    let rx_corrupted = bs["rx_corrupted"].as_u64().unwrap();
    assert!(rx_corrupted >= 3, "1 % of ~760 commands: {rx_corrupted}");
    assert!(bs["rx"]["bad_frames"].as_u64().unwrap() >= 1);
    let gaps = bs["rx"]["lost"].as_u64().unwrap();
    assert!(
        gaps + 1 >= rx_corrupted,
        "{gaps} command gaps for {rx_corrupted} corrupted"
    );
    assert_eq!(bs["commands_rejected"], 0);
    assert_eq!(bs["watchdog_trips"].as_array().unwrap().len(), 0);
}

#[test]
fn telemetry_gap_of_300_ms_holds_within_50_ms_then_resumes() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let d = tmp("gap");
    let (blog, hlog, hsum) = (d.join("board.csv"), d.join("host.csv"), d.join("host.json"));
    let (board, where_) = start_board(&[
        "--udp",
        "127.0.0.1:0",
        "--rate",
        "200",
        "--duration",
        "3",
        "--wait-for-host",
        "10",
        "--pause-at",
        "1.0",
        "--pause-ms",
        "300",
        "--log",
        blog.to_str().unwrap(),
    ]);
    let host = start_host(
        &where_,
        &[
            "--rate",
            "200",
            "--duration",
            "2.8",
            "--log",
            hlog.to_str().unwrap(),
            "--summary",
            hsum.to_str().unwrap(),
        ],
    );
    both_succeed(host, board);
    let hs = json(&hsum);
    let rows = csv_rows(&hlog);
    // Hold spells (runs of consecutive stale-hold cycles): start row and length (s). On a
    // loaded machine the scheduler alone can delay telemetry past the 30 ms stale time for
    // a few cycles; such spells are short. The board's 300 ms pause makes the one long
    // spell this test is about.
    let mut spells: Vec<(usize, f64)> = vec![];
    let mut start: Option<usize> = None;
    for (i, r) in rows.iter().enumerate() {
        let held = r["mode"] == "hold" && r["stale"] == "1";
        match (held, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                spells.push((a, f(r, "host_time_s") - f(&rows[a], "host_time_s")));
                start = None;
            }
            _ => {}
        }
    }
    assert!(start.is_none(), "the run ended in a hold: {spells:?}");
    let long: Vec<&(usize, f64)> = spells.iter().filter(|s| s.1 >= 0.15).collect();
    assert_eq!(long.len(), 1, "one gap, one long hold spell: {spells:?}");
    let short: Vec<&(usize, f64)> = spells.iter().filter(|s| s.1 < 0.15).collect();
    if !short.is_empty() {
        eprintln!("short hold spells from scheduling jitter (tolerated): {short:?}");
    }
    assert!(
        short.iter().all(|s| s.1 < 0.1),
        "a hold spell of 100-150 ms is neither jitter nor the gap: {spells:?}"
    );
    assert_eq!(
        hs["stale_events"].as_u64(),
        Some(spells.len() as u64),
        "the summary counts every spell: {spells:?}"
    );
    let first_hold = long[0].0;
    // When the last telemetry before the gap arrived (host clock): its cycle's time less its age.
    let before = &rows[first_hold - 1];
    let last_rx = f(before, "host_time_s") - f(before, "telemetry_age_ms") * 1e-3;
    let hold_at = f(&rows[first_hold], "host_time_s");
    let reaction = hold_at - last_rx;
    eprintln!(
        "gap: last telemetry at {last_rx:.4} s, hold commanded at {hold_at:.4} s ({:.1} ms)",
        reaction * 1e3
    );
    assert!(reaction <= 0.050, "hold after {:.1} ms", reaction * 1e3);
    assert!(
        reaction >= 0.025,
        "not before the 30 ms stale time: {:.1} ms",
        reaction * 1e3
    );
    // The hold lasts about the gap, then control resumes (and stays resumed).
    let resume = rows[first_hold..]
        .iter()
        .position(|r| r["mode"] == "run")
        .expect("resumed")
        + first_hold;
    let held_for = f(&rows[resume], "host_time_s") - hold_at;
    assert!((0.2..0.35).contains(&held_for), "held for {held_for} s");
    assert!(
        spells.iter().all(|s| s.0 <= first_hold || s.1 < 0.1),
        "no second long hold after resuming: {spells:?}"
    );
    // Bumpless: the command ramps in from zero instead of jumping.
    let w: Vec<f64> = rows[resume..resume + 5]
        .iter()
        .map(|r| f(r, "command_forearm_speed_rad_s").abs())
        .collect();
    assert!(w[0] <= w[4] + 1e-9, "ramp {w:?}");
    // The board held the joint meanwhile (by command, not by its watchdog).
    let b = csv_rows(&blog);
    assert!(b
        .iter()
        .any(|r| r["mode"] == "hold" && f(r, "board_time_s") > 1.0));
    assert!(b.iter().all(|r| r["mode"] != "safe-stop-watchdog"));
}

#[test]
fn killed_host_makes_the_board_safe_stop_within_its_watchdog_time() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let d = tmp("kill");
    let (blog, bsum, hlog) = (
        d.join("board.csv"),
        d.join("board.json"),
        d.join("host.csv"),
    );
    let (board, where_) = start_board(&[
        "--pty",
        "--rate",
        "200",
        "--duration",
        "3",
        "--wait-for-host",
        "10",
        "--watchdog-ms",
        "100",
        "--log",
        blog.to_str().unwrap(),
        "--summary",
        bsum.to_str().unwrap(),
    ]);
    let mut host = start_host(&where_, &["--rate", "200", "--log", hlog.to_str().unwrap()]);
    std::thread::sleep(Duration::from_millis(1500));
    host.0.as_mut().unwrap().kill().unwrap(); // SIGKILL: no chance to say goodbye
    let _ = host.wait();
    assert!(board.wait().status.success());
    let bs = json(&bsum);
    let trips = bs["watchdog_trips"].as_array().unwrap();
    assert_eq!(trips.len(), 1, "{bs}");
    let age = trips[0]["command_age_ms"].as_f64().unwrap();
    // Checked once per 5 ms tick: the 100 ms watchdog plus at most one tick, plus what
    // the OS scheduler adds on a loaded machine (allowed: 20 ms).
    eprintln!("watchdog tripped {age:.1} ms after the last command");
    assert!(
        (100.0..=100.0 + 5.0 + 20.0).contains(&age),
        "tripped {age} ms after the last command"
    );
    assert_eq!(bs["final_mode"], "safe-stop-watchdog");
    // From the trip on the joint is held.
    let t_trip = trips[0]["board_time_s"].as_f64().unwrap();
    let rows = csv_rows(&blog);
    let after: Vec<_> = rows
        .iter()
        .filter(|r| f(r, "board_time_s") >= t_trip)
        .collect();
    assert!(!after.is_empty());
    assert!(after
        .iter()
        .all(|r| r["mode"] == "safe-stop-watchdog" && f(r, "applied_forearm_speed_rad_s") == 0.0));
    // The host's log survived the kill (flushed every line).
    let h = csv_rows(&hlog);
    assert!(h.len() > 250, "{} host rows", h.len());
}

#[test]
fn ctrl_c_on_the_host_safe_stops_the_board_first() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let d = tmp("sigint");
    let bsum = d.join("board.json");
    let (board, where_) = start_board(&[
        "--udp",
        "127.0.0.1:0",
        "--rate",
        "200",
        "--duration",
        "2",
        "--wait-for-host",
        "10",
        "--summary",
        bsum.to_str().unwrap(),
    ]);
    let host = start_host(&where_, &["--rate", "200"]);
    std::thread::sleep(Duration::from_millis(1000));
    let pid = host.0.as_ref().unwrap().id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let h = host.wait();
    assert!(h.status.success(), "{}", String::from_utf8_lossy(&h.stderr));
    assert!(String::from_utf8_lossy(&h.stderr).contains("safe-stop"));
    assert!(board.wait().status.success());
    let bs = json(&bsum);
    assert_eq!(
        bs["final_mode"], "safe-stop-commanded",
        "the host's safe-stop, not the watchdog"
    );
    assert_eq!(bs["watchdog_trips"].as_array().unwrap().len(), 0);
}

#[test]
fn safety_monitor_safe_stops_on_a_large_offset() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // paper-calm, but the robot starts tilted by 0.05 rad: δ ≈ 25 mm at once.
    let d = tmp("safety");
    let text = builtin::scenario_text("paper-calm").unwrap();
    assert!(text.contains("initial_body_tilt = 0.0"));
    let scen = d.join("tilted.toml");
    std::fs::write(
        &scen,
        text.replace("initial_body_tilt = 0.0", "initial_body_tilt = 0.05"),
    )
    .unwrap();
    let bsum = d.join("board.json");
    let (board, where_) = start_board(&[
        "--udp",
        "127.0.0.1:0",
        "--rate",
        "200",
        "--duration",
        "1.5",
        "--wait-for-host",
        "10",
        "--scenario",
        scen.to_str().unwrap(),
        "--summary",
        bsum.to_str().unwrap(),
    ]);
    let h = start_host(
        &where_,
        &["--rate", "200", "--max-offset-mm", "5", "--duration", "1.3"],
    )
    .wait();
    assert!(!h.status.success());
    let err = String::from_utf8_lossy(&h.stderr);
    assert!(
        err.contains("safety monitor: body offset") && err.contains("beyond the limit 5.0 mm"),
        "{err}"
    );
    assert!(board.wait().status.success());
    let bs = json(&bsum);
    assert_eq!(bs["final_mode"], "safe-stop-commanded");
}

#[test]
fn board_of_another_protocol_version_is_refused_clearly() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (board, where_) = start_board(&[
        "--udp",
        "127.0.0.1:0",
        "--rate",
        "200",
        "--wait-for-host",
        "3",
        "--protocol-version",
        "7",
    ]);
    let h = start_host(&where_, &["--rate", "200", "--duration", "2"]).wait();
    assert!(!h.status.success());
    let err = String::from_utf8_lossy(&h.stderr);
    assert!(
        err.contains("protocol version 7") && err.contains("refusing"),
        "{err}"
    );
    drop(board);
}

#[test]
fn bad_arguments_are_named() {
    let o = Command::new(BIN)
        .args(["hil", "--udp", "127.0.0.1:9", "--rate", "5000"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--rate 5000"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = Command::new(BIN)
        .args(["board-sim", "--pty", "--corrupt-pct", "150"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--corrupt-pct 150"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Each timing/safety flag is named with its range (a 0 ms watchdog used to be
    // accepted and safe-stopped the board on its first tick).
    for (args, want) in [
        (
            &["board-sim", "--pty", "--watchdog-ms", "0"][..],
            "--watchdog-ms 0: must be longer than one telemetry period",
        ),
        (
            &["hil", "--udp", "127.0.0.1:9", "--max-offset-mm=-1"][..],
            "--max-offset-mm -1",
        ),
        (
            &["hil", "--udp", "127.0.0.1:9", "--link-lost-ms", "0"][..],
            "--link-lost-ms 0 must exceed --stale-ms 30",
        ),
        (
            &["hil", "--udp", "127.0.0.1:9", "--max-swing-deg", "500"][..],
            "--max-swing-deg 500: must be within (0, 90)",
        ),
        // A negative number reaches the check (it was clap's "unexpected argument '-1'").
        (
            &["hil", "--udp", "127.0.0.1:9", "--duration", "-1"][..],
            "--duration -1: must be a positive number of seconds",
        ),
        // Baud 0 hangs a serial line up; zero times were raised to 1 ms silently.
        (
            &["hil", "--port", "/dev/null", "--baud", "0"][..],
            "--baud 0: must be a positive baud rate",
        ),
        (
            &["board-sim", "--pty", "--baud", "0"][..],
            "--baud 0: must be a positive baud rate",
        ),
        (
            &["pil", "--port", "/dev/null", "--baud", "0"][..],
            "--baud 0: must be a positive baud rate",
        ),
        (
            &["pil", "--port", "/dev/null", "--timeout-ms", "0"][..],
            "--timeout-ms 0: the board needs a positive time",
        ),
        (
            &["pil", "--port", "/dev/null", "--retry-ms", "0"][..],
            "--retry-ms 0: must be a positive interval",
        ),
        (
            &[
                "pil",
                "--port",
                "/dev/null",
                "--retry-ms",
                "5000",
                "--timeout-ms",
                "100",
            ][..],
            "--retry-ms 5000 is not shorter than --timeout-ms 100",
        ),
        // --pause-ms alone used to be ignored.
        (
            &["board-sim", "--pty", "--pause-ms", "100"][..],
            "--pause-at",
        ),
    ] {
        let o = Command::new(BIN).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
    }
    let o = Command::new(BIN)
        .args(["hil", "--rate", "100"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--port PATH or --udp ADDR"));
}
