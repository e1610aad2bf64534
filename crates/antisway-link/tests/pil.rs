//! The host's side of processor in the loop (`antisway_link::pil`) against a board in a
//! thread over a pseudo-terminal pair: the board's controller answers every input, so the
//! host's steps are that controller's to the bit; a board that falls silent ends the exchange
//! with an error naming the input. (The run against firmware/board-m4 on QEMU is
//! crates/antisway/tests/pil_board.rs.)

use std::time::Duration;

use antisway_control::{Controller, Fault, JointLimits, Measurement, Pid, PidGains, PidSettings};
use antisway_link::codec::{encode, FrameDecoder, MAX_ENCODED};
use antisway_link::pil::{BoardController, PilError};
use antisway_link::transport::{SerialTransport, Transport};
use antisway_link::{ControllerOutput, Frame, Message, Mode, Role, PROTOCOL_VERSION};

const LIMITS: JointLimits = JointLimits {
    max_speed: 1.0,
    min_angle: -1.0,
    max_angle: 1.0,
};

/// A fake board sends `m` as its next frame (sequence number `seq` + 1): the bytes sent.
fn send(port: &mut SerialTransport, seq: &mut u32, m: Message) -> Vec<u8> {
    *seq += 1;
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&Frame::new(*seq, m), &mut buf).unwrap();
    port.send(&buf[..n]).unwrap();
    buf[..n].to_vec()
}

fn pid() -> Pid {
    let settings = PidSettings {
        direction: -1.0,
        ..PidSettings::default()
    };
    Pid::new(PidGains::PAPER, settings, LIMITS)
}

fn measurement(k: usize) -> Measurement {
    let t = k as f64 * 1e-3;
    Measurement {
        time: t,
        dt: 1e-3,
        body_offset: if k == 70 {
            f64::NAN
        } else {
            1e-3 * (9.0 * t).sin()
        },
        body_offset_rate: 9e-3 * (9.0 * t).cos(),
        forearm_pitch: 0.01 * t,
        rear_pitch: Some((0.2 * t, 0.2)),
    }
}

/// A board: answers the host's hello (resetting its PID) and each input, until it has
/// stepped `answers` inputs (then it goes silent) or is told to safe-stop. With `lossy`, the
/// line loses the first copy of every 7th input and of every 11th answer; an input received
/// again is answered again from the last answer, not stepped (as the firmwares do).
fn board(path: String, answers: usize, lossy: bool) -> std::thread::JoinHandle<usize> {
    std::thread::spawn(move || {
        let mut port = SerialTransport::open(&path, 115_200).unwrap();
        let mut ctl = pid();
        let (mut decoder, mut seq, mut answered) = (FrameDecoder::new(), 0u32, 0usize);
        let mut last: Option<(u32, Vec<u8>)> = None;
        let mut lost_inputs = std::collections::HashSet::new();
        let mut buf = [0u8; 256];
        loop {
            let n = port.recv(&mut buf, Duration::from_millis(50)).unwrap();
            for &b in &buf[..n] {
                let Some(Ok(f)) = decoder.push(b) else {
                    continue;
                };
                match f.message {
                    Message::Hello {
                        role: Role::Host, ..
                    } => {
                        ctl.reset();
                        last = None;
                        let hello = Message::Hello {
                            protocol_version: PROTOCOL_VERSION,
                            role: Role::Board,
                        };
                        send(&mut port, &mut seq, hello);
                    }
                    Message::ControllerInput(_) if last.as_ref().is_some_and(|l| l.0 == f.seq) => {
                        port.send(&last.as_ref().unwrap().1).unwrap();
                    }
                    Message::ControllerInput(_)
                        if lossy && f.seq % 7 == 0 && lost_inputs.insert(f.seq) => {}
                    Message::ControllerInput(input) if answered < answers => {
                        let c = ctl.step(&Measurement::from(&input));
                        answered += 1;
                        let out = Message::ControllerOutput(ControllerOutput {
                            forearm_speed: c.forearm_speed,
                            fault: Fault::code(c.fault),
                            input_seq: f.seq,
                        });
                        if lossy && answered % 11 == 0 {
                            // Lost on the way back: encoded (and kept), not delivered.
                            seq += 1;
                            let mut buf = [0u8; MAX_ENCODED];
                            let n = encode(&Frame::new(seq, out), &mut buf).unwrap();
                            last = Some((f.seq, buf[..n].to_vec()));
                        } else {
                            last = Some((f.seq, send(&mut port, &mut seq, out)));
                        }
                    }
                    Message::Command(c) if c.mode == Mode::SafeStop => return answered,
                    _ => {}
                }
            }
        }
    })
}

/// Steps `remote` and a local PID through the first `n` measurements: the same command bits
/// and faults at every step.
fn steps_like_a_local_pid(remote: &mut BoardController, n: usize) {
    let mut local = pid();
    for k in 0..n {
        let m = measurement(k);
        let (a, b) = (remote.step(&m), local.step(&m));
        assert_eq!(
            a.forearm_speed.to_bits(),
            b.forearm_speed.to_bits(),
            "step {k}"
        );
        assert_eq!(a.fault, b.fault, "step {k}");
    }
}

#[test]
fn the_boards_controller_steps_the_host_to_the_bit() {
    let (host, _slave, path) = SerialTransport::pty_pair().unwrap();
    let board = board(path, usize::MAX, false);
    let mut remote = BoardController::connect(Box::new(host), Duration::from_secs(2)).unwrap();
    steps_like_a_local_pid(&mut remote, 300);
    // The NaN measurement's fault came over the wire as the fault it is.
    assert!(remote.error().is_none());
    assert_eq!(remote.stats().steps, 300);
    remote.finish().unwrap();
    assert_eq!(board.join().unwrap(), 300);
    let rt = remote.stats().round_trip();
    assert_eq!(rt.count, 300);
}

#[test]
fn a_silent_board_ends_the_exchange_by_name() {
    let (host, _slave, path) = SerialTransport::pty_pair().unwrap();
    let board = board(path, 20, false);
    let mut remote = BoardController::connect(Box::new(host), Duration::from_millis(200)).unwrap();
    for k in 0..25 {
        let c = remote.step(&measurement(k));
        if k >= 20 {
            // Held, and no more waiting: the failure is reported once, after the run.
            assert_eq!((c.forearm_speed, c.fault), (0.0, None), "step {k}");
        }
    }
    match remote.error() {
        Some(PilError::Timeout { what, timeout_ms }) => {
            assert_eq!(*timeout_ms, 200);
            assert!(what.contains("input 22"), "{what}");
        }
        e => panic!("{e:?}"),
    }
    assert_eq!(remote.stats().steps, 20);
    remote.finish().unwrap();
    assert_eq!(board.join().unwrap(), 20);
}

/// On a line that loses frames both ways, the host sends an unanswered input again and the
/// board answers a repeated input from its last answer: the host's commands are still the
/// board controller's to the bit (a board that stepped a repeated input would drift).
#[test]
fn lost_frames_are_sent_again_and_the_steps_stay_exact() {
    let (host, _slave, path) = SerialTransport::pty_pair().unwrap();
    let board = board(path, usize::MAX, true);
    let mut remote = BoardController::connect_with_retry(
        Box::new(host),
        Duration::from_secs(2),
        Duration::from_millis(20),
    )
    .unwrap();
    steps_like_a_local_pid(&mut remote, 300);
    assert!(remote.error().is_none());
    // Inputs 2..=301 (the hello was 1): 42 multiples of 7 lost once, and 27 answers.
    let inputs_lost = (2..=301u32).filter(|s| s % 7 == 0).count() as u64;
    assert_eq!(remote.stats().retransmissions, inputs_lost + 300 / 11);
    remote.finish().unwrap();
    assert_eq!(board.join().unwrap(), 300);
}

/// A board whose controller answers the `k`-th input (from 0) with `speed(k)` rad/s, until
/// told to safe-stop.
fn board_commanding(path: String, speed: fn(usize) -> f64) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut port = SerialTransport::open(&path, 115_200).unwrap();
        let (mut decoder, mut seq, mut k) = (FrameDecoder::new(), 0u32, 0usize);
        let mut send = |port: &mut SerialTransport, m: Message| {
            send(port, &mut seq, m);
        };
        let mut buf = [0u8; 256];
        loop {
            let n = port.recv(&mut buf, Duration::from_millis(50)).unwrap();
            for &b in &buf[..n] {
                let Some(Ok(f)) = decoder.push(b) else {
                    continue;
                };
                match f.message {
                    Message::Hello {
                        role: Role::Host, ..
                    } => send(
                        &mut port,
                        Message::Hello {
                            protocol_version: PROTOCOL_VERSION,
                            role: Role::Board,
                        },
                    ),
                    Message::ControllerInput(_) => {
                        let out = ControllerOutput {
                            forearm_speed: speed(k),
                            fault: 0,
                            input_seq: f.seq,
                        };
                        k += 1;
                        send(&mut port, Message::ControllerOutput(out));
                    }
                    Message::Command(c) if c.mode == Mode::SafeStop => return,
                    _ => {}
                }
            }
        }
    })
}

/// The probe's `ptyboard.py nan`: a NaN command used to be taken (the simulator then held the
/// joint silently and the run "succeeded"); now it ends the exchange, naming input and value.
#[test]
fn a_non_finite_command_ends_the_exchange_by_name() {
    let (host, _slave, path) = SerialTransport::pty_pair().unwrap();
    let board = board_commanding(path, |k| if k >= 3 { f64::NAN } else { 0.1 });
    let mut remote = BoardController::connect(Box::new(host), Duration::from_secs(2))
        .unwrap()
        .with_speed_limit(1.0);
    let speeds: Vec<f64> = (0..6)
        .map(|k| remote.step(&measurement(k)).forearm_speed)
        .collect();
    assert_eq!(
        speeds,
        [0.1, 0.1, 0.1, 0.0, 0.0, 0.0],
        "held after the failure"
    );
    match remote.error() {
        Some(e @ PilError::NonFiniteOutput { seq, time, value }) => {
            // Inputs are 2, 3, … (the hello was 1): the fourth is 5, at t = 3 ms.
            assert_eq!((*seq, *time), (5, 3e-3));
            assert!(value.is_nan());
            let msg = e.to_string();
            assert!(msg.contains("input 5") && msg.contains("NaN"), "{msg}");
        }
        e => panic!("{e:?}"),
    }
    assert_eq!(remote.stats().steps, 4);
    remote.finish().unwrap();
    board.join().unwrap();
}

/// The probe's `ptyboard.py huge`: 1e300 rad/s against a 1 rad/s joint used to be clamped by
/// the simulator and applied. Now refused as a board refuses such a command: the joint keeps
/// the previous one, and the refusals are counted with the first named.
#[test]
fn a_command_beyond_the_speed_limit_is_refused_and_counted_not_clamped() {
    let (host, _slave, path) = SerialTransport::pty_pair().unwrap();
    let board = board_commanding(path, |k| match k {
        0 => 0.25,
        1 | 2 => 1e300,
        3 => -0.5,
        _ => -1.5,
    });
    let mut remote = BoardController::connect(Box::new(host), Duration::from_secs(2))
        .unwrap()
        .with_speed_limit(1.0);
    let speeds: Vec<f64> = (0..5)
        .map(|k| remote.step(&measurement(k)).forearm_speed)
        .collect();
    assert_eq!(speeds, [0.25, 0.25, 0.25, -0.5, -0.5]);
    assert!(remote.error().is_none());
    let s = remote.stats();
    assert_eq!(s.refused_outputs, 3);
    let f = s.first_refused.unwrap();
    assert_eq!((f.input_seq, f.time, f.forearm_speed), (3, 1e-3, 1e300));
    remote.finish().unwrap();
    board.join().unwrap();
}

#[test]
fn a_zero_timeout_or_retry_is_refused_not_raised_to_1_ms() {
    for (timeout, retry) in [(0, 100), (2000, 0)] {
        let (host, _slave, _path) = SerialTransport::pty_pair().unwrap();
        let r = BoardController::connect_with_retry(
            Box::new(host),
            Duration::from_millis(timeout),
            Duration::from_millis(retry),
        );
        match r {
            Err(PilError::Config(e)) => assert!(e.contains("0 ms"), "{e}"),
            Err(e) => panic!("{e}"),
            Ok(_) => panic!("accepted {timeout} / {retry} ms"),
        }
    }
}

/// A peer that answers the hello as a host is named at once: the host waited out its
/// timeout and said the board did not answer.
#[test]
fn a_peer_that_says_hello_as_a_host_is_named() {
    let (host, _slave, path) = SerialTransport::pty_pair().unwrap();
    let peer = std::thread::spawn(move || {
        let mut port = SerialTransport::open(&path, 115_200).unwrap();
        let mut rx = [0u8; 256];
        while port.recv(&mut rx, Duration::from_millis(50)).unwrap() == 0 {}
        let mut seq = 0;
        send(
            &mut port,
            &mut seq,
            Message::Hello {
                protocol_version: PROTOCOL_VERSION,
                role: Role::Host,
            },
        );
        // Keep the line open until the host has read the frame.
        std::thread::sleep(Duration::from_millis(500));
    });
    let started = std::time::Instant::now();
    match BoardController::connect(Box::new(host), Duration::from_secs(20)) {
        Err(PilError::PeerIsHost) => {}
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("connected to a host"),
    }
    assert!(started.elapsed() < Duration::from_secs(10));
    peer.join().unwrap();
}
