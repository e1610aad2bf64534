//! Processor in the loop on the emulated board: `antisway pil --qemu` starts firmware/board-m4's
//! `pil` with the paper's PID on QEMU's `mps2-an386` (a Cortex-M4F), runs the robot here and
//! steps the crossing in lockstep over the board's UART (a pseudo-terminal QEMU opens): the run
//! is the offline simulation's to the bit.
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target; without them the test says
//! so and passes, unless ANTISWAY_REQUIRE_QEMU is set (as .ci/run does).
mod common;
#[path = "../../antisway-ffi/tests/common/emulated_board.rs"]
mod emulated_board;

use std::path::PathBuf;
use std::process::Command;

use common::{antisway, csv_rows, fresh_tmp, read_json};
use emulated_board::{missing, missing_c, skip};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Builds firmware/board-m4's `pil`, where `--qemu` looks for it by default.
fn build_rust_firmware() {
    let firmware = repo().join("firmware/board-m4");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let built = Command::new(cargo)
        .current_dir(&firmware)
        .args(["build", "--release", "--quiet", "--bin", "pil"])
        .status()
        .unwrap();
    assert!(built.success());
}

/// Builds the C program at `source` (relative to the repository) for the board with
/// firmware/c-m4/run.sh; its ELF's path.
fn build_c(source: &str) -> String {
    let built = Command::new(repo().join("firmware/c-m4/run.sh"))
        .args(["--build", source])
        .current_dir(repo())
        .output()
        .unwrap();
    assert!(
        built.status.success(),
        "{}",
        String::from_utf8_lossy(&built.stderr)
    );
    String::from_utf8(built.stdout).unwrap().trim().to_string()
}

#[test]
fn the_board_in_the_loop_gives_the_offline_run_to_the_bit() {
    if skip(missing()) {
        return;
    }
    build_rust_firmware();
    // 4 s of paper-tail with its 10 N wind from 1 s: the controller has three seconds of work
    // (each control instant is a round trip through QEMU's byte-at-a-time UART, ~5 ms).
    let scenario = [
        "paper-tail",
        "--set",
        "duration=4.0",
        "--set",
        "wind.start=1.0",
    ];
    // `--qemu` starts the firmware with this scenario's period and joint limits (what
    // `--board-args` prints) and the controller `--controller` names.
    let (ok, config, err) = antisway(&[&["pil"], &scenario[..], &["--board-args"]].concat());
    assert!(ok, "{err}");
    assert_eq!(
        config.trim(),
        "0.001 1.0 -1.0471975511965976 1.0471975511965976"
    );
    let out = fresh_tmp("pil_board", "board");
    let out_s = out.display().to_string();
    let (ok, said, err) = antisway(
        &[
            &["pil"],
            &scenario[..],
            &["--qemu", "--controller", "controllers/paper_pid.toml"],
            &["--out", &out_s],
        ]
        .concat(),
    );
    assert!(ok, "{said}\n{err}");
    assert!(said.contains("4000 steps answered"), "{said}");
    assert!(said.contains("δ and ω identical to the bit"), "{said}");
    // The board's own account, echoed on stderr: it stepped every instant and was stopped.
    assert!(
        err.contains("board: pil: 4000 steps, safe-stop: done"),
        "{err}"
    );
    // And the written run is `simulate`'s: the same summary numbers, the same rows.
    let sim = fresh_tmp("pil_board", "simulated");
    let sim_s = sim.display().to_string();
    let (ok, _, err) = antisway(
        &[
            &["simulate"],
            &scenario[..],
            &[
                "--controller",
                "controllers/paper_pid.toml",
                "--out",
                &sim_s,
            ],
        ]
        .concat(),
    );
    assert!(ok, "{err}");
    let (a, b) = (
        read_json(&out.join("summary.json")),
        read_json(&sim.join("summary.json")),
    );
    for key in [
        "peak_offset_mm",
        "min_offset_mm",
        "max_offset_mm",
        "std_offset_mm",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    // The wind swings the robot (0.29 mm under the PID), so the board had work to do.
    assert!(a["peak_offset_mm"].as_f64().unwrap() > 0.1);
    let (ra, rb) = (
        csv_rows(&out.join("run.csv")),
        csv_rows(&sim.join("run.csv")),
    );
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        // simulate's rows end with the PID's gains, which the board does not report.
        assert_eq!(x[..10], y[..10]);
    }
}

/// The board's side in C (firmware/c-m4/pil.c on the library's C functions, newlib): the
/// tabulated feedforward fuzzy PID, which inverts the robot's statics, steers the same
/// segment of a robot carrying 3 kg on its box to the simulation's bits (the board builds
/// it for the scenario's robot, which `--qemu` hands over).
#[test]
fn the_c_board_in_the_loop_gives_the_offline_run_to_the_bit() {
    if skip(missing_c()) {
        return;
    }
    let elf = build_c("firmware/c-m4/pil.c");
    let out = fresh_tmp("pil_board", "c-board");
    let out_s = out.display().to_string();
    let (ok, said, err) = antisway(&[
        "pil",
        "paper-tail",
        "--set",
        "duration=2.0",
        "--set",
        "wind.start=1.0",
        "--set",
        "robot.payload_mass=3.0",
        "--qemu",
        "--firmware",
        &elf,
        "--controller",
        "controllers/feedforward_fuzzy_pid_table.toml",
        "--out",
        &out_s,
    ]);
    assert!(ok, "{said}\n{err}");
    assert!(said.contains("2000 steps answered"), "{said}");
    assert!(said.contains("δ and ω identical to the bit"), "{said}");
    assert!(
        err.contains("board: pil: 2000 steps, safe-stop: done"),
        "{err}"
    );
}

/// The board builds any controller from the files `--qemu` hands it — here a copy of the
/// paper's fuzzy PID that reads its rules from a `.fis` beside it (no firmware has it
/// compiled in) — and without `--controller` it runs the scenario's own controller.
#[test]
fn the_board_runs_any_controller_file_and_the_scenarios_own() {
    if skip(missing()) {
        return;
    }
    build_rust_firmware();
    let dir = fresh_tmp("pil_board", "any");
    let file = common::fuzzy_pid_from_fis(&dir);
    let out = dir.join("out").display().to_string();
    let (ok, said, err) = antisway(&[
        "pil",
        "paper-tail",
        "--set",
        "duration=1.5",
        "--set",
        "wind.start=0.5",
        "--qemu",
        "--controller",
        file.to_str().unwrap(),
        "--out",
        &out,
    ]);
    assert!(ok, "{said}\n{err}");
    assert!(said.contains("1500 steps answered"), "{said}");
    assert!(
        said.contains("simulation of fuzzy-pid here") && said.contains("identical to the bit"),
        "{said}"
    );
    let (ok, said, err) = antisway(&[
        "pil",
        "paper-tail",
        "--set",
        "duration=1.0",
        "--set",
        "wind.start=0.2",
        "--set",
        "controller.kind=\"pid\"",
        "--qemu",
        "--out",
        &out,
    ]);
    assert!(ok, "{said}\n{err}");
    assert!(
        said.contains("simulation of pid here") && said.contains("identical to the bit"),
        "{said}"
    );
    // A fuzzy file the controller names but nobody can read stops the run before the board
    // starts, naming it.
    let broken = dir.join("broken.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&broken, text.replace("paper_fuzzy_pid.fis", "gone.fis")).unwrap();
    let (ok, _, err) = antisway(&[
        "pil",
        "paper-tail",
        "--qemu",
        "--controller",
        broken.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("fuzzy.file") && err.contains("gone.fis"),
        "{err}"
    );
}

/// `--firmware` names the ELF `--qemu` runs; without `--qemu` it is refused (it would mean
/// nothing), and a missing ELF says how to build one.
#[test]
fn the_firmware_option_goes_with_qemu() {
    let (ok, _, err) = antisway(&["pil", "paper-tail", "--firmware", "x.elf"]);
    assert!(!ok);
    assert!(err.contains("--qemu"), "{err}");
    let (ok, _, err) = antisway(&[
        "pil",
        "--qemu",
        "paper-tail",
        "--firmware",
        "/nonexistent.elf",
        "--controller",
        "controllers/paper_pid.toml",
    ]);
    assert!(!ok);
    assert!(
        err.contains("--firmware /nonexistent.elf: no firmware there") && err.contains("--bin pil"),
        "{err}"
    );
}

/// `--qemu` says hello once the firmware prints that it is waiting for the host (building a
/// tabulated controller takes the board longer than the hello's timeout on a loaded host); a
/// firmware that ends before that is reported as such, not as a board that did not answer.
#[test]
fn a_firmware_that_ends_before_it_listens_is_said() {
    if skip(missing_c()) {
        return;
    }
    // Not a pil firmware: the C closed-loop program stops at pil's arguments.
    let elf = build_c("crates/antisway-ffi/tests/c/closed_loop.c");
    let out = fresh_tmp("pil_board", "ends");
    let (ok, _, err) = antisway(&[
        "pil",
        "paper-tail",
        "--set",
        "duration=1.0",
        "--qemu",
        "--firmware",
        &elf,
        "--out",
        &out.display().to_string(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("the board's firmware ended (exit status: 2) before it listened for the host"),
        "{err}"
    );
    assert!(!err.contains("did not answer"), "{err}");
    // (The output directory is made before the board starts; nothing is written in it.)
    let written = std::fs::read_dir(&*out).map(|d| d.count()).unwrap_or(0);
    assert_eq!(written, 0, "nothing is written");
}

/// Ctrl-C during a `--qemu` run stops the emulator and removes the board's temporary files
/// (the signal used to end the command with QEMU still running and the directory left).
#[test]
fn an_interrupted_run_leaves_no_emulator_and_no_files() {
    if skip(missing()) {
        return;
    }
    build_rust_firmware();
    use std::io::{BufRead, BufReader};
    use std::time::Duration;
    let out = fresh_tmp("pil_board", "interrupted");
    let mut pil = Command::new(env!("CARGO_BIN_EXE_antisway"))
        .args(["pil", "paper-tail", "--qemu", "--out"])
        .arg(&out)
        .current_dir(repo())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let dir = std::env::temp_dir().join(format!("antisway-pil-{}", pil.id()));
    // The whole crossing takes minutes on QEMU: interrupt it once the lockstep has begun.
    // stderr read on its own thread: QEMU shares the pipe, so without the clean-up it would
    // never close and a plain read would hang the test instead of failing it.
    let (tx, rx) = std::sync::mpsc::channel();
    let stderr = pil.stderr.take().unwrap();
    std::thread::spawn(move || {
        for l in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    let wait = Duration::from_secs(60);
    let started =
        std::iter::from_fn(|| rx.recv_timeout(wait).ok()).any(|l| l.starts_with("board on "));
    assert!(started, "pil ended before the board answered");
    assert!(
        dir.is_dir(),
        "{} is not there during the run",
        dir.display()
    );
    let sent = Command::new("kill")
        .args(["-INT", &pil.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = pil.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < wait, "pil did not end after Ctrl-C");
        std::thread::sleep(Duration::from_millis(20));
    };
    let rest: Vec<String> =
        std::iter::from_fn(|| rx.recv_timeout(Duration::from_secs(2)).ok()).collect();
    assert_eq!(status.code(), Some(130), "{rest:?}");
    assert!(
        rest.iter().any(|l| l.contains("pil: interrupted")),
        "{rest:?}"
    );
    assert!(!dir.exists(), "{} was left behind", dir.display());
    // No process still names the board's directory (QEMU carries it in its arguments).
    let needle = dir.display().to_string();
    for p in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(p.path().join("cmdline")) {
            assert!(
                !String::from_utf8_lossy(&cmd).contains(&needle),
                "process {:?} still runs with {needle}",
                p.file_name()
            );
        }
    }
}
