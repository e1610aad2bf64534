//! Whether the emulated control board (QEMU's `mps2-an386`) can run here, for the tests that
//! run firmware on it: this crate's board_m4.rs and the `antisway` crate's pil_board.rs, which
//! includes this file by path (one test helper; a library crate for it would put test
//! scaffolding in a public API).
use std::process::Command;

/// Why the Rust firmware cannot run on the emulated board here, if it cannot.
pub fn missing() -> Option<String> {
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

/// Why C programs cannot be built for and run on the emulated board here, if they cannot.
pub fn missing_c() -> Option<String> {
    if let Some(why) = missing() {
        return Some(why);
    }
    let gcc = Command::new("arm-none-eabi-gcc").arg("--version").output();
    if !matches!(gcc, Ok(ref o) if o.status.success()) {
        return Some("arm-none-eabi-gcc is not installed (Debian: gcc-arm-none-eabi)".into());
    }
    if !std::path::Path::new("/usr/include/newlib/stdio.h").exists() {
        return Some("newlib is not installed (Debian: libnewlib-arm-none-eabi)".into());
    }
    None
}

/// Skips (returns true) when `why` says the board cannot run here, unless it is required:
/// with ANTISWAY_REQUIRE_QEMU set (as .ci/run does) a missing board fails the test.
pub fn skip(why: Option<String>) -> bool {
    let Some(why) = why else { return false };
    assert!(
        std::env::var_os("ANTISWAY_REQUIRE_QEMU").is_none(),
        "ANTISWAY_REQUIRE_QEMU is set but {why}"
    );
    eprintln!("skipped: {why}");
    true
}
