//! What the C ABI tests and the emulated board's test share: the shipped controllers as the
//! simulator builds them, and tests/c/closed_loop.c's measurement sequence and output lines
//! computed in Rust.
#![allow(dead_code)]
use std::path::{Path, PathBuf};

use antisway_control::{Controller, Measurement};
use antisway_ffi::*;
use antisway_sim::{builtin, Model, Scenario};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn model(name: &str) -> Model {
    Scenario::from_toml_str(builtin::scenario_text(name).unwrap())
        .unwrap()
        .build()
        .unwrap()
}

/// The controller the simulator builds from a shipped controller file.
pub fn native(file: &str, m: &Model) -> Box<dyn Controller + Send> {
    let text = std::fs::read_to_string(repo().join("controllers").join(file)).unwrap();
    let cfg = antisway_experiments::controllers::parse_controller(file, &text).unwrap();
    antisway_experiments::controllers::build_controller(&cfg, m, &repo().join("controllers"))
        .unwrap()
}

/// The C program's k-th measurement (tests/c/closed_loop.c: `measurement`), by the same
/// operations.
pub fn measurement(k: i32) -> AntiswayMeasurement {
    let dt = 0.001;
    let phase = k % 800;
    let tri = if phase < 400 {
        phase as f64 / 400.0
    } else {
        (800 - phase) as f64 / 400.0
    };
    let offset = 0.0004 * (tri - 0.5) + if k >= 2000 { 0.0002 } else { 0.0 };
    let rate = if phase < 400 { 0.0004 } else { -0.0004 } / 0.4;
    AntiswayMeasurement {
        time: k as f64 * dt,
        dt,
        body_offset: if k == 1500 { f64::NAN } else { offset },
        body_offset_rate: rate,
        forearm_pitch: 0.0001 * (k % 1000) as f64,
        has_rear_pitch: 1,
        rear_pitch: 0.00005 * k as f64,
        rear_rate: 0.05,
    }
}

/// What the C program prints for `ctl`, computed in Rust.
pub fn expected_lines(ctl: &mut dyn Controller) -> Vec<String> {
    let mut out = vec![format!("version {}", env!("CARGO_PKG_VERSION"))];
    for k in 0..4000 {
        if k == 3000 {
            ctl.reset();
        }
        let c = ctl.step(&Measurement::from(&measurement(k)));
        let (speed, fault) = (c.forearm_speed.to_bits(), fault_code(c.fault));
        out.push(match ctl.gains_in_use() {
            Some(g) => format!(
                "{k} {speed:016x} {fault} {:016x} {:016x} {:016x}",
                g.kp.to_bits(),
                g.ki.to_bits(),
                g.kd.to_bits()
            ),
            None => format!("{k} {speed:016x} {fault}"),
        });
    }
    out
}
