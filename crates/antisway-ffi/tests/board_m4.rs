//! The controllers on an emulated control board: firmware/board-m4, built for a Cortex-M4F
//! (`thumbv7em-none-eabihf`, f64 in software) and run on QEMU's `mps2-an386`, steps every
//! shipped controller through tests/c/closed_loop.c's measurement sequence by the C ABI; its
//! lines must equal, bit for bit, those of the controller the simulator builds on this host.
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target; without them the test says
//! so and passes, unless ANTISWAY_REQUIRE_QEMU is set (as .ci/run does), which makes it fail.
mod common;

use std::process::Command;

use common::{expected_lines, model, native, repo};

/// Why the emulated board cannot run here, if it cannot.
fn missing() -> Option<String> {
    let qemu = Command::new("qemu-system-arm").arg("--version").output();
    if !matches!(qemu, Ok(ref o) if o.status.success()) {
        return Some(
            "qemu-system-arm is not installed (Debian: apt-get install qemu-system-arm)".into(),
        );
    }
    let targets = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .output();
    match targets {
        Ok(o) if String::from_utf8_lossy(&o.stdout).contains("thumbv7em-none-eabihf") => None,
        _ => Some("the target is missing (rustup target add thumbv7em-none-eabihf)".into()),
    }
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
    if let Some(why) = missing() {
        assert!(
            std::env::var_os("ANTISWAY_REQUIRE_QEMU").is_none(),
            "ANTISWAY_REQUIRE_QEMU is set but {why}"
        );
        eprintln!("skipped: {why}");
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
        at += 1;
    }
    assert_eq!(lines[at], "done");
}
