//! The host loop against a scripted fake board over UDP (the probe's fakeboard.py, in Rust):
//! a board that keeps sending but whose frames are refused is told apart from a silent one,
//! impossible telemetry is refused naming what is wrong, and a board that refuses the host's
//! commands is reported.

use std::net::UdpSocket;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use antisway_control::{Command, Controller, Measurement};
use antisway_link::codec::{encode, MAX_ENCODED};
use antisway_link::host::{self, HostConfig, HostReport, Outcome};
use antisway_link::transport::UdpTransport;
use antisway_link::{FaultCode, FaultReport, Frame, Message, Role, Status, Telemetry};

/// Commands nothing (the host's checks are under test, not control).
struct Zero;

impl Controller for Zero {
    fn step(&mut self, _: &Measurement) -> Command {
        Command {
            forearm_speed: 0.0,
            fault: None,
        }
    }
    fn reset(&mut self) {}
}

fn bytes(seq: u32, m: Message) -> Vec<u8> {
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&Frame::new(seq, m), &mut buf).unwrap();
    buf[..n].to_vec()
}

/// A normal telemetry frame at tick `k` (10 ms apart).
fn telemetry(k: u64) -> Telemetry {
    Telemetry {
        board_time_us: 10_000 * (k + 1),
        swing_angle: 0.001,
        forearm_pitch: 0.0,
        rear_pitch: 0.0,
        status: Status(Status::RUNNING),
        last_command_seq: 0,
    }
}

/// What the fake board sends at a tick: (sequence number, message) pairs, one datagram each.
type Script = Box<dyn Fn(u64, &mut u32) -> Vec<(u32, Message)> + Send>;

/// Runs the host (100 Hz, 1.5 s, link lost after 500 ms) against a fake board that answers
/// its hello (after `prelude`, raw datagrams) and then sends what `script` says, 150 ticks
/// 10 ms apart.
fn against(prelude: Vec<Vec<u8>>, script: Script) -> HostReport {
    against_with(prelude, script, &mut Zero)
}

/// [`against`] with `controller` in the host's loop.
fn against_with(
    prelude: Vec<Vec<u8>>,
    script: Script,
    controller: &mut dyn Controller,
) -> HostReport {
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = socket.local_addr().unwrap();
    let board = std::thread::spawn(move || {
        socket
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        let mut rx = [0u8; 2048];
        let (_, host) = socket.recv_from(&mut rx).unwrap();
        for d in prelude {
            socket.send_to(&d, host).unwrap();
        }
        let mut seq = 1u32;
        let hello = Message::Hello {
            protocol_version: antisway_link::PROTOCOL_VERSION,
            role: Role::Board,
        };
        socket.send_to(&bytes(seq, hello), host).unwrap();
        socket.set_nonblocking(true).unwrap();
        for k in 0..150 {
            for (s, m) in script(k, &mut seq) {
                socket.send_to(&bytes(s, m), host).unwrap();
            }
            std::thread::sleep(Duration::from_millis(10));
            while socket.recv_from(&mut rx).is_ok() {}
        }
    });
    let mut transport = UdpTransport::connect(addr).unwrap();
    let config = HostConfig {
        rate_hz: 100.0,
        duration: Some(1.5),
        link_lost_after: Duration::from_millis(500),
        forearm_pitch_range: Some((-1.1, 1.1)),
        ..HostConfig::default()
    };
    let r = host::run(
        &mut transport,
        controller,
        &|b, _| 0.5 * b.sin(),
        &config,
        None,
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap();
    board.join().unwrap();
    r
}

/// From tick 50 on, telemetry changed by `f`; before, normal.
fn bad_from_50(f: fn(&mut Telemetry)) -> Script {
    bad_from(50, f)
}

/// From tick `k0` on, telemetry changed by `f`; before, normal.
fn bad_from(k0: u64, f: fn(&mut Telemetry)) -> Script {
    Box::new(move |k, seq| {
        *seq += 1;
        let mut t = telemetry(k);
        if k >= k0 {
            f(&mut t);
        }
        vec![(*seq, Message::Telemetry(t))]
    })
}

/// The host ends with LinkLost after 500 ms, saying the frames were refused, and why.
fn refused_as(r: &HostReport, what: &str) {
    match &r.outcome {
        Outcome::LinkLost { silent_ms, refused } => {
            assert!(*silent_ms >= 500.0, "{silent_ms}");
            assert!(refused.any(), "{refused:?}");
            let d = refused.describe();
            assert!(d.contains(what), "{d}");
        }
        o => panic!("expected LinkLost, got {o:?}"),
    }
}

#[test]
fn refused_telemetry_is_named_not_taken_for_silence() {
    let r = against(vec![], bad_from_50(|t| t.swing_angle = f32::NAN));
    refused_as(
        &r,
        "telemetry frame(s) out of range (first: swing_angle = NaN",
    );
    assert!(
        r.telemetry_out_of_range >= 45,
        "{}",
        r.telemetry_out_of_range
    );
    let r = against(vec![], bad_from_50(|t| t.forearm_pitch = f32::INFINITY));
    refused_as(&r, "forearm_pitch = inf");
    let r = against(vec![], bad_from_50(|t| t.swing_angle = 3e38));
    refused_as(&r, "swing_angle = 3");
    let r = against(vec![], bad_from_50(|t| t.rear_pitch = f32::NAN));
    refused_as(&r, "rear_pitch = NaN");
    let r = against(vec![], bad_from_50(|t| t.swing_angle = 2.0));
    refused_as(&r, "|β| must be below 90°");
}

#[test]
fn impossible_angles_times_and_status_are_refused() {
    // θ1 = 100 rad is no joint angle (the joint's range is given as ±1.1 rad).
    let r = against(vec![], bad_from_50(|t| t.forearm_pitch = 100.0));
    refused_as(
        &r,
        "forearm_pitch = 100 rad, beyond the joint's range [-1.100, 1.100]",
    );
    // The board's clock jumps 2^63 µs ahead.
    let r = against(
        vec![],
        bad_from_50(|t| t.board_time_us = t.board_time_us.wrapping_add(1 << 63)),
    );
    refused_as(&r, "board_time_us jumped ahead by 9.2");
    // Every status bit at once: not "board finished".
    let r = against(vec![], bad_from_50(|t| t.status = Status(0xffff)));
    refused_as(
        &r,
        "status 0xffff: RUNNING and HOLDING and SAFE_STOPPED and WAITING_FOR_HOST at once",
    );
    // The clock going back is refused too (the sequence numbers say newer).
    // (From tick 60 on 0.6 s back: 60 frames refused before the clock is past the last one.)
    let r = against(vec![], bad_from(60, |t| t.board_time_us -= 600_000));
    refused_as(&r, "board_time_us went back");
}

#[test]
fn repeated_sequence_numbers_are_named_as_such() {
    // From tick 50 the board repeats one sequence number (the probe's `dup`).
    let r = against(
        vec![],
        Box::new(|k, seq| {
            if k <= 50 {
                *seq += 1;
            }
            vec![(*seq, Message::Telemetry(telemetry(k)))]
        }),
    );
    refused_as(&r, "frame(s) with an old or repeated sequence number");
    assert!(r.rx.stale >= 45, "{:?}", r.rx);
}

#[test]
fn a_silent_board_is_still_called_silent() {
    let r = against(
        vec![],
        Box::new(|k, seq| {
            *seq += 1;
            if k < 50 {
                vec![(*seq, Message::Telemetry(telemetry(k)))]
            } else {
                vec![]
            }
        }),
    );
    match r.outcome {
        Outcome::LinkLost { refused, .. } => assert!(!refused.any(), "{refused:?}"),
        o => panic!("{o:?}"),
    }
}

#[test]
fn a_board_that_refuses_the_hosts_commands_is_reported() {
    // The probe's `fault_spam`: FaultReport(CommandOutOfRange) beside every telemetry frame.
    let r = against(
        vec![],
        Box::new(|k, seq| {
            let mut out = Vec::new();
            if k >= 50 {
                *seq += 1;
                let f = FaultReport {
                    code: FaultCode::CommandOutOfRange,
                    detail: 5 + k as u32,
                };
                out.push((*seq, Message::FaultReport(f)));
            }
            *seq += 1;
            out.push((*seq, Message::Telemetry(telemetry(k))));
            out
        }),
    );
    assert_eq!(r.outcome, Outcome::Completed);
    assert!(
        r.board_faults.command_out_of_range >= 90,
        "{:?}",
        r.board_faults
    );
    assert_eq!(r.board_faults.first_refused_command, Some(55));
    assert!(r.board_refused_commands());
    let w = r.board_warnings().join("\n");
    assert!(
        w.contains("refused the host's commands") && w.contains("first: command 55"),
        "{w}"
    );
    // The probe's `rejected`: the COMMAND_REJECTED status bit.
    let r = against(
        vec![],
        bad_from_50(|t| t.status = Status(Status::RUNNING | Status::COMMAND_REJECTED)),
    );
    assert_eq!(r.outcome, Outcome::Completed);
    assert!(
        r.command_rejected_frames >= 90,
        "{}",
        r.command_rejected_frames
    );
    assert!(r.board_refused_commands());
    // A normal board: nothing to report.
    let r = against(vec![], bad_from_50(|_| {}));
    assert_eq!(r.outcome, Outcome::Completed);
    assert!(!r.board_refused_commands());
    assert!(r.board_warnings().is_empty(), "{:?}", r.board_warnings());
}

#[test]
fn unknown_status_bits_are_reported_not_silently_ignored() {
    let r = against(vec![], bad_from_50(|t| t.status.0 |= 0x0300));
    assert_eq!(r.outcome, Outcome::Completed);
    assert_eq!(r.unknown_status_bits, 0x0300);
    let w = r.board_warnings().join("\n");
    assert!(w.contains("0x0300"), "{w}");
}

#[test]
fn a_stray_datagram_before_the_boards_hello_costs_nothing_else() {
    // A datagram without its trailing zero, then the board's hello in the next datagram:
    // the hello used to be glued onto the stray bytes and lost.
    let r = against(vec![vec![5, 5, 5]], bad_from_50(|_| {}));
    assert_eq!(r.outcome, Outcome::Completed);
    assert_eq!(r.rx.bad_cobs, 1, "{:?}", r.rx);
}

/// Every other step NaN: the host sends ω = 0 for those and counts them (it did send 0
/// before, without a count).
struct NanEveryOther(u64);

impl Controller for NanEveryOther {
    fn step(&mut self, _: &Measurement) -> Command {
        self.0 += 1;
        Command {
            forearm_speed: if self.0 % 2 == 0 { f64::NAN } else { 0.01 },
            fault: None,
        }
    }
    fn reset(&mut self) {}
}

#[test]
fn a_controller_giving_non_finite_speeds_is_counted() {
    let r = against_with(vec![], bad_from(u64::MAX, |_| {}), &mut NanEveryOther(0));
    assert!(r.controller_steps > 20, "{r:?}");
    assert_eq!(r.controller_faults, r.controller_steps / 2, "{r:?}");
    let r = against(vec![], bad_from(u64::MAX, |_| {}));
    assert_eq!(r.controller_faults, 0, "{r:?}");
}
