//! The controllers on an emulated control board, QEMU's `mps2-an386` (a Cortex-M4F: f64 in
//! software), two ways: firmware/board-m4, a Rust firmware on the C ABI, and the C test
//! programs themselves (tests/c/closed_loop.c and link.c, unchanged) cross-compiled with
//! newlib by firmware/c-m4/run.sh. Their lines must equal, bit for bit, those of the
//! controller the simulator builds on this host and of the host's link codec.
//!
//! The firmware's run also makes docs/firmware.md's table of instruction counts ("On an
//! emulated board") and the figures the docs quote from it, so after the bit-for-bit check
//! the test holds the docs to the run (board_m4/doc_counts.rs, `antisway_testkit::Doc`):
//! each case's table row whole (its instructions per step and to build it), the calibration
//! the firmware printed (40.000 instructions per SysTick tick, so 25 MHz), the steps per case
//! and the lines in all, the prose's rounded counts for the PID, the exact and the tabulated
//! fuzzy PID, the times at 168 MHz (one cycle per instruction) and shares of a 1 kHz period
//! of the PID, both exact fuzzy controllers and both tabulated ones, and the tabulated ones'
//! start-up times; and README.md's bullet on the emulated board (its counts and 0.8 ms).
//! Left out: the doc's provenance (the date and commit the table was remade at, and the
//! counts of its first measurement), the heap sizes (40 KB, 6 KB: the firmware does not print
//! them), the host's timings (docs/performance.md), the claims that the exact fuzzy engine
//! does not fit 1 kHz and the tabulated ones do (cycles, not instructions), and whether the
//! table has rows for cases the firmware no longer runs.
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target (and for the C programs
//! `arm-none-eabi-gcc` with newlib); without them a test says so and passes, unless
//! ANTISWAY_REQUIRE_QEMU is set (as .ci/run does), which makes it fail.
mod common;
#[path = "board_m4/doc_counts.rs"]
mod doc_counts;

use std::process::Command;

use common::emulated_board::{missing, missing_c, skip};
use common::{expected_lines, expected_link_lines, link_args, model, native, repo};

/// The output of a C program on the board (firmware/c-m4/run.sh builds and runs it).
fn run_c(program: &str, args: &[String]) -> String {
    let out = Command::new(repo().join("firmware/c-m4/run.sh"))
        .arg(repo().join("crates/antisway-ffi/tests/c").join(program))
        .args(args)
        .output()
        .expect("bash runs firmware/c-m4/run.sh");
    let stdout = String::from_utf8(out.stdout).expect("UTF-8 output");
    assert!(
        out.status.success(),
        "{program} on the board failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The firmware's output: cargo builds it and runs it on QEMU (firmware/board-m4/.cargo/config.toml).
fn run_firmware() -> String {
    let dir = repo().join("firmware/board-m4");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(&dir)
        .args(["run", "--release", "--quiet"])
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8(out.stdout).expect("UTF-8 output");
    assert!(
        out.status.success(),
        "the firmware failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn the_board_steps_the_simulators_controllers_bit_for_bit() {
    if skip(missing()) {
        return;
    }
    let output = run_firmware();
    let lines: Vec<&str> = output.lines().collect();
    assert!(
        lines[0].starts_with("board mps2-an386 cortex-m4f"),
        "{}",
        lines[0]
    );
    let m = model("paper-calm");
    // The firmware's cases (firmware/board-m4/src/main.rs: CASES), each as the simulator
    // builds it from the same file (a .fis of the same rules gives the same bits).
    let cases = [
        ("paper_pid.toml", "paper_pid.toml"),
        ("paper_fuzzy_pid.toml", "paper_fuzzy_pid.toml"),
        ("paper_fuzzy_pid.toml+fis", "paper_fuzzy_pid.toml"),
        ("feedforward_fuzzy_pid.toml", "feedforward_fuzzy_pid.toml"),
        ("paper_fuzzy_pid_table.toml", "paper_fuzzy_pid_table.toml"),
        (
            "feedforward_fuzzy_pid_table.toml",
            "feedforward_fuzzy_pid_table.toml",
        ),
        ("adrc.toml", "adrc.toml"),
        ("none.toml", "none.toml"),
    ];
    let mut run = doc_counts::Run {
        per_tick: doc_counts::per_tick(lines[0]),
        steps: 0,
        lines: 0,
        costs: Vec::new(),
    };
    let mut at = 1;
    for (label, file) in cases {
        assert_eq!(lines[at], format!("case {label}"));
        let want = expected_lines(native(file, &m).as_mut());
        let got = &lines[at + 1..at + 1 + want.len()];
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{label}, line {k}");
        }
        at += 1 + want.len();
        let cost = lines[at];
        assert!(cost.starts_with(&format!("cost {label} ")), "{cost}");
        eprintln!("{cost}");
        run.costs.push(doc_counts::Cost::parse(cost));
        at += 1;
        // The step lines, after the version line.
        let steps = want.len() - 1;
        assert!(
            run.steps == 0 || run.steps == steps,
            "{label}: {steps} steps"
        );
        run.steps = steps;
        run.lines += steps;
    }
    assert_eq!(lines[at], "done");
    let quotes = doc_counts::check(&run);
    eprintln!("{quotes} quotes of the board's counts checked in docs/firmware.md and README.md");
}

/// tests/c/closed_loop.c, compiled for the board with newlib, reads each controller's files
/// through semihosting and prints the host's lines; tests/c/link.c encodes and decodes the
/// host's frames byte for byte.
#[test]
fn the_c_programs_on_the_board_give_the_hosts_bits() {
    if skip(missing_c()) {
        return;
    }
    let m = model("paper-calm");
    let cases = [
        ("paper_pid.toml", "-", "-"),
        (
            "paper_fuzzy_pid.toml",
            "-",
            "controllers/paper_fuzzy_pid.fis",
        ),
        ("feedforward_fuzzy_pid_table.toml", "robots/paper.toml", "-"),
        ("adrc.toml", "-", "-"),
    ];
    for (file, robot, fuzzy) in cases {
        let args = [format!("controllers/{file}"), robot.into(), fuzzy.into()];
        let out = run_c("closed_loop.c", &args);
        let got: Vec<&str> = out.lines().collect();
        let want = expected_lines(native(file, &m).as_mut());
        assert_eq!(got.len(), want.len(), "{file}");
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{file}, line {k}");
        }
    }
    // newlib's start-up code keeps 255 characters of the semihosting command line: the hex
    // frames go in two runs, each of which prints the encoded frames first.
    let (args, want) = (link_args(), expected_link_lines());
    let encoded = want.len() - args.len();
    let (first, second) = args.split_at(args.len() - 1);
    let out = run_c("link.c", first);
    assert_eq!(out.lines().collect::<Vec<_>>(), want[..want.len() - 1]);
    let out = run_c("link.c", second);
    let mut want_second = want[..encoded].to_vec();
    want_second.push(want[want.len() - 1].clone());
    assert_eq!(out.lines().collect::<Vec<_>>(), want_second);
}
