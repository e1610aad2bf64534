//! The board's path into a controller (antisway-ffi): any controller TOML, robot TOML and fuzzy
//! text, then a few steps with arbitrary measurements, must give a controller or an error,
//! never a panic (on the board a panic is antisway_panic: a reset), and never a NaN command.
#![no_main]
use antisway_control::Measurement;
use antisway_ffi::{build_controller, AntiswayLimits, AntiswayMeasurement};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // Three texts separated by NUL bytes, then the measurement bytes.
    let mut parts = data.splitn(4, |&b| b == 0);
    let controller = parts
        .next()
        .and_then(|b| std::str::from_utf8(b).ok())
        .unwrap_or("");
    let robot = parts
        .next()
        .and_then(|b| std::str::from_utf8(b).ok())
        .filter(|s| !s.is_empty());
    let fuzzy = parts
        .next()
        .and_then(|b| std::str::from_utf8(b).ok())
        .filter(|s| !s.is_empty());
    let rest = parts.next().unwrap_or(&[]);
    let limits = AntiswayLimits {
        max_speed: 1.0,
        min_angle: -1.0471975511965976,
        max_angle: 1.0471975511965976,
    };
    let Ok(mut c) = build_controller(controller, robot, fuzzy, 0.001, limits) else {
        return;
    };
    let f = |i: usize| -> f64 {
        let b = rest.get(i * 8..i * 8 + 8).map(|s| {
            let mut a = [0u8; 8];
            a.copy_from_slice(s);
            a
        });
        b.map(f64::from_le_bytes).unwrap_or(0.001 * i as f64)
    };
    for k in 0..4 {
        let m = AntiswayMeasurement {
            time: k as f64 * 0.001,
            dt: 0.001,
            body_offset: f(5 * k),
            body_offset_rate: f(5 * k + 1),
            forearm_pitch: f(5 * k + 2),
            has_rear_pitch: 1,
            rear_pitch: f(5 * k + 3),
            rear_rate: f(5 * k + 4),
        };
        let cmd = c.step(&Measurement::from(&m));
        assert!(!cmd.forearm_speed.is_nan(), "NaN command");
    }
});
