//! What the C ABI tests and the emulated boards' tests share: the shipped controllers as the
//! simulator builds them, tests/c/closed_loop.c's measurement sequence and output lines, and
//! tests/c/link.c's arguments and output lines, computed in Rust.
#![allow(dead_code)]
pub mod emulated_board;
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

/// What the C program prints for `ctl`, computed in Rust.
pub fn expected_lines(ctl: &mut dyn Controller) -> Vec<String> {
    let mut out = vec![format!("version {}", env!("CARGO_PKG_VERSION"))];
    for k in 0..4000 {
        if k == 3000 {
            ctl.reset();
        }
        let c = ctl.step(&Measurement::from(&reference_measurement(k)));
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

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn rust_frame(seq: u32, message: antisway_link::Message) -> Vec<u8> {
    let mut buf = [0u8; 256];
    let n = antisway_link::encode(&antisway_link::Frame::new(seq, message), &mut buf).unwrap();
    buf[..n].to_vec()
}

/// tests/c/link.c's arguments: three commands the host sends (run, hold, safe-stop) and the
/// first again with one bit flipped, as hex.
pub fn link_args() -> Vec<String> {
    use antisway_link::{Command as LinkCommand, Message, Mode};
    let command = |seq, forearm_speed, mode, telemetry_seq| {
        rust_frame(
            seq,
            Message::Command(LinkCommand {
                forearm_speed,
                mode,
                telemetry_seq,
            }),
        )
    };
    let commands = [
        command(7, 0.25, Mode::Run, 3),
        command(8, 0.0, Mode::Hold, 4),
        command(9, -1.5, Mode::SafeStop, 5),
    ];
    let mut damaged = commands[0].clone();
    damaged[3] ^= 0x10;
    let mut args: Vec<String> = commands.iter().map(|f| hex(f)).collect();
    args.push(hex(&damaged));
    args.push(hex(&rust_frame(11, Message::ControllerInput(link_input()))));
    args
}

/// The processor-in-the-loop input among [`link_args`].
fn link_input() -> antisway_link::ControllerInput {
    antisway_link::ControllerInput {
        time: 0.25,
        dt: 0.001,
        body_offset: -3e-4,
        body_offset_rate: 2e-3,
        forearm_pitch: 0.01,
        rear_pitch: Some((0.2, 0.05)),
    }
}

/// What tests/c/link.c prints for [`link_args`]: the frames by the host's codec, the
/// commands decoded, the damaged frame refused.
pub fn expected_link_lines() -> Vec<String> {
    use antisway_link::{FaultCode, FaultReport, Message, Role, Status, Telemetry};
    let hello = Message::Hello {
        protocol_version: antisway_link::PROTOCOL_VERSION,
        role: Role::Board,
    };
    let mut want = vec![format!("hello {}", hex(&rust_frame(1, hello)))];
    for k in 0..3u32 {
        let t = Telemetry {
            board_time_us: 1000 * k as u64,
            swing_angle: 0.001 * k as f32,
            forearm_pitch: -0.25,
            rear_pitch: 0.19,
            status: Status(1 << k),
            last_command_seq: k,
        };
        let f = rust_frame(2 + k, Message::Telemetry(t));
        want.push(format!("telemetry {}", hex(&f)));
    }
    let beat = Message::Heartbeat {
        time_us: 123_456_789,
    };
    want.push(format!("heartbeat {}", hex(&rust_frame(5, beat))));
    let fault = Message::FaultReport(FaultReport {
        code: FaultCode::WatchdogTimeout,
        detail: 42,
    });
    want.push(format!("fault {}", hex(&rust_frame(6, fault))));
    want.push("small error -1 output buffer shorter than antisway_link_max_frame() bytes".into());
    want.push("badcode error -2 a NULL pointer or an unknown code".into());
    let output = Message::ControllerOutput(antisway_link::ControllerOutput {
        forearm_speed: 0.125,
        fault: 1,
        input_seq: 42,
    });
    want.push(format!("output {}", hex(&rust_frame(9, output))));
    want.push("badfault error -2 a NULL pointer or an unknown code".into());
    want.push("decoded kind 3 seq 7 speed 0.25 mode 0 answers 3".into());
    want.push("decoded kind 3 seq 8 speed 0 mode 1 answers 4".into());
    want.push("decoded kind 3 seq 9 speed -1.5 mode 2 answers 5".into());
    want.push("decoded error -5 CRC mismatch".into());
    let x = link_input();
    let (p, r) = x.rear_pitch.unwrap();
    let b = |v: f64| format!("{:016x}", v.to_bits());
    want.push(format!(
        "decoded kind 6 seq 11 input {} {} {} {} {} 1 {} {}",
        b(x.time),
        b(x.dt),
        b(x.body_offset),
        b(x.body_offset_rate),
        b(x.forearm_pitch),
        b(p),
        b(r)
    ));
    want
}
