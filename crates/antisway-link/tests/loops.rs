//! The board and host loops in one process (two threads) over UDP loopback and over a
//! pseudo-terminal pair, against a small test plant and controller. The two-process runs
//! with the real simulator and controllers are in crates/antisway/tests/link_*.rs.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use antisway_control::{Command, Controller, Measurement};
use antisway_link::board::{self, BoardConfig, FaultConfig, Plant, Sensors};
use antisway_link::host::{self, HostConfig, Outcome};
use antisway_link::transport::{SerialTransport, Transport, UdpTransport};

const ARM: f64 = 0.5;

/// A damped pendulum pushed by a rear-arm ramp and pulled back by the forearm pitch.
#[derive(Clone)]
struct TestPlant {
    t: f64,
    swing: f64,
    swing_rate: f64,
    forearm: f64,
}

impl TestPlant {
    fn new() -> Self {
        TestPlant {
            t: 0.0,
            swing: 0.0,
            swing_rate: 0.0,
            forearm: 0.0,
        }
    }
    fn rear(&self) -> f64 {
        0.2 * (self.t / 2.0).min(1.0)
    }
}

impl Plant for TestPlant {
    fn time(&self) -> f64 {
        self.t
    }
    fn advance(&mut self, dt: f64, forearm_speed: f64) {
        let n = 10;
        let h = dt / n as f64;
        for _ in 0..n {
            let w0 = 2.0 * std::f64::consts::PI * 0.6;
            let acc = -w0 * w0 * (self.swing - 0.3 * self.rear() + 0.5 * self.forearm)
                - 2.0 * 0.2 * w0 * self.swing_rate;
            self.swing_rate += h * acc;
            self.swing += h * self.swing_rate;
            self.forearm += h * forearm_speed;
            self.t += h;
        }
        // Keep the clock on the tick grid.
        self.t = (self.t / dt).round() * dt;
    }
    fn sensors(&mut self) -> Sensors {
        Sensors {
            swing_angle: self.swing,
            forearm_pitch: self.forearm,
            rear_pitch: self.rear(),
            at_angle_limit: false,
        }
    }
    fn body_offset(&self) -> f64 {
        ARM * self.swing.sin()
    }
}

/// Proportional-integral on δ (ω = Kp·δ + Ki∫δ), clipped.
struct TestController {
    integral: f64,
}

impl Controller for TestController {
    fn step(&mut self, m: &Measurement) -> Command {
        self.integral += m.body_offset * m.dt;
        Command {
            forearm_speed: (4.0 * m.body_offset + 8.0 * self.integral).clamp(-0.5, 0.5),
            fault: None,
        }
    }
    fn reset(&mut self) {
        self.integral = 0.0;
    }
}

/// Offline: the same plant and controller with zero-delay sample-and-hold, f32 sensing.
fn offline(rate: f64, duration: f64) -> Vec<f64> {
    let mut p = TestPlant::new();
    let mut c = TestController { integral: 0.0 };
    let mut trace = Vec::new();
    let n = (duration * rate).round() as usize;
    for _ in 0..n {
        trace.push(p.body_offset());
        let s = p.sensors();
        let m = Measurement {
            time: p.t,
            dt: 1.0 / rate,
            body_offset: ARM * (s.swing_angle as f32 as f64).sin(),
            body_offset_rate: 0.0,
            forearm_pitch: s.forearm_pitch,
            rear_pitch: None,
        };
        let w = c.step(&m).forearm_speed;
        p.advance(1.0 / rate, w as f32 as f64);
    }
    trace
}

fn board_log_offsets(log: &[u8]) -> Vec<(f64, f64, String)> {
    String::from_utf8_lossy(log)
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[6].to_string(),
            )
        })
        .collect()
}

/// The host loop with the test controller (δ = ARM·sin β) on `host_side`, to its end.
fn run_host(host_side: &mut dyn Transport, cfg: &HostConfig) -> host::HostReport {
    let mut c = TestController { integral: 0.0 };
    host::run(
        host_side,
        &mut c,
        &|beta, _| ARM * beta.sin(),
        cfg,
        None,
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap()
}

fn run_pair(
    mut board_side: Box<dyn Transport>,
    mut host_side: Box<dyn Transport>,
    board_cfg: BoardConfig,
    host_cfg: HostConfig,
) -> (board::BoardReport, Vec<u8>, host::HostReport) {
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let b = std::thread::spawn(move || {
        let mut plant = TestPlant::new();
        let mut log = Vec::new();
        let r = board::run(
            board_side.as_mut(),
            &mut plant,
            &board_cfg,
            Some(&mut log),
            &s2,
        )
        .unwrap();
        (r, log)
    });
    let h = run_host(host_side.as_mut(), &host_cfg);
    let (r, log) = b.join().unwrap();
    (r, log, h)
}

fn udp_pair() -> (Box<dyn Transport>, Box<dyn Transport>) {
    let board = UdpTransport::bind("127.0.0.1:0".parse().unwrap()).unwrap();
    let addr = board.local_addr().unwrap();
    let host = UdpTransport::connect(addr).unwrap();
    (Box::new(board), Box::new(host))
}

fn cfgs(rate: f64, duration: f64) -> (BoardConfig, HostConfig) {
    let b = BoardConfig {
        tick_rate_hz: rate,
        telemetry_every: 1,
        duration: Some(duration),
        wait_for_host: Some(Duration::from_secs(5)),
        ..BoardConfig::default()
    };
    // The host stops first (its Ctrl-C path: safe-stop), the board runs on to its end.
    let h = HostConfig {
        rate_hz: rate,
        duration: Some(duration - 0.2),
        ..HostConfig::default()
    };
    (b, h)
}

#[test]
fn udp_loop_follows_the_offline_run_when_every_answer_is_in_time() {
    let (bs, hs) = udp_pair();
    let (b, h) = cfgs(200.0, 2.0);
    let (br, log, hr) = run_pair(bs, hs, b, h);
    assert_eq!(hr.outcome, Outcome::Completed);
    assert_eq!(br.ticks, 400);
    assert_eq!(br.rx.bad_frames, 0);
    assert_eq!(
        br.final_mode,
        Some(board::BoardMode::SafeStopCommanded),
        "host's last word"
    );
    // Compare while the host was in charge.
    let trace: Vec<_> = board_log_offsets(&log)
        .into_iter()
        .filter(|r| r.0 < 1.75)
        .collect();
    let off = offline(200.0, 1.75);
    assert_eq!(trace.len(), off.len());
    // Ticks whose answer came in time reproduce the offline run exactly (up to f32 on
    // the wire); a late one shifts the rest by one tick's worth, so bound the worst.
    let worst = trace
        .iter()
        .zip(&off)
        .map(|(a, b)| (a.1 - b).abs())
        .fold(0.0, f64::max);
    let peak = off.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    eprintln!(
        "late answers {}, worst difference {worst:e} m, peak {peak:e} m",
        br.late_answers
    );
    assert!(peak > 0.01, "the test plant must actually swing ({peak})");
    if br.late_answers == 0 {
        assert!(
            worst < 1e-6 * peak.max(1e-3) + 1e-7,
            "worst {worst} with no late answer"
        );
    } else {
        assert!(
            worst < 0.05 * peak,
            "worst {worst} with {} late answers",
            br.late_answers
        );
    }
    assert!(hr.controller_steps >= 355, "{}", hr.controller_steps);
}

#[test]
fn pty_loop_runs_and_counts_corrupted_frames() {
    let (master, _slave, path) = SerialTransport::pty_pair().unwrap();
    let host_side = SerialTransport::open(&path, 115_200).unwrap();
    let (mut b, h) = cfgs(200.0, 1.5);
    b.faults = FaultConfig {
        corrupt_pct: 10.0,
        seed: 7,
        ..FaultConfig::default()
    };
    let (br, _log, hr) = run_pair(Box::new(master), Box::new(host_side), b, h);
    assert_eq!(hr.outcome, Outcome::Completed);
    assert!(br.corrupted >= 10, "10 % of ~300 frames: {}", br.corrupted);
    assert!(
        hr.rx.bad_frames >= br.corrupted / 2,
        "host refused {} of {}",
        hr.rx.bad_frames,
        br.corrupted
    );
    // Every frame sent while the host listened was either accepted or refused.
    assert!(hr.telemetry_accepted + br.corrupted >= 255, "{hr:?}");
}

#[test]
fn silent_board_makes_the_host_hold_and_resume() {
    let (bs, hs) = udp_pair();
    let (mut b, h) = cfgs(200.0, 2.0);
    b.faults = FaultConfig {
        pause_at: Some(0.8),
        pause_for: Duration::from_millis(300),
        ..FaultConfig::default()
    };
    let (br, log, hr) = run_pair(bs, hs, b, h);
    assert_eq!(hr.stale_events, 1, "{hr:?}");
    assert!(hr.stale_cycles >= 5);
    assert!(
        br.watchdog_trips.is_empty(),
        "the host kept feeding the watchdog"
    );
    let t = board_log_offsets(&log);
    let held: Vec<_> = t.iter().filter(|r| r.2 == "hold").collect();
    assert!(!held.is_empty());
    assert!(
        held.first().unwrap().0 < 0.8 + 0.05,
        "hold within 50 ms of the gap: {}",
        held[0].0
    );
    let after: Vec<_> = t.iter().filter(|r| r.0 > 1.2 && r.0 < 1.75).collect();
    assert!(after.iter().all(|r| r.2 == "run"), "resumed after the gap");
}

#[test]
fn board_safe_stops_when_the_host_goes_away() {
    let (mut bs, mut hs) = udp_pair();
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let b = std::thread::spawn(move || {
        let mut plant = TestPlant::new();
        let cfg = BoardConfig {
            tick_rate_hz: 200.0,
            telemetry_every: 1,
            duration: Some(1.0),
            ..BoardConfig::default()
        };
        board::run(bs.as_mut(), &mut plant, &cfg, None, &s2).unwrap()
    });
    // A host that says hello, sends a few Run commands and then dies silently.
    use antisway_link::codec::encode;
    use antisway_link::protocol::*;
    let mut buf = [0u8; antisway_link::codec::MAX_ENCODED];
    let n = encode(
        &Frame::new(
            1,
            Message::Hello {
                protocol_version: PROTOCOL_VERSION,
                role: Role::Host,
            },
        ),
        &mut buf,
    )
    .unwrap();
    hs.send(&buf[..n]).unwrap();
    for k in 0..20u32 {
        std::thread::sleep(Duration::from_millis(5));
        let c = Command {
            forearm_speed: 0.01,
            mode: Mode::Run,
            telemetry_seq: 0,
        };
        let n = encode(&Frame::new(2 + k, Message::Command(c)), &mut buf).unwrap();
        hs.send(&buf[..n]).unwrap();
    }
    let r = b.join().unwrap();
    assert_eq!(r.watchdog_trips.len(), 1);
    assert!(
        r.watchdog_trips[0].command_age_ms <= 100.0 + 5.0 + 2.0,
        "{:?}",
        r.watchdog_trips
    );
    assert_eq!(r.final_mode, Some(board::BoardMode::SafeStopWatchdog));
}

#[test]
fn board_of_another_version_is_refused_by_name() {
    let (bs, hs) = udp_pair();
    let (mut b, h) = cfgs(200.0, 0.5);
    b.faults.protocol_version = 9;
    b.wait_for_host = Some(Duration::from_secs(1));
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let mut bs = bs;
    let bt = std::thread::spawn(move || {
        let mut plant = TestPlant::new();
        let _ = board::run(bs.as_mut(), &mut plant, &b, None, &stop);
    });
    let mut hs = hs;
    let r = run_host(hs.as_mut(), &h);
    assert_eq!(r.outcome, Outcome::VersionRefused { board_version: 9 });
    assert_eq!(r.controller_steps, 0);
    bt.join().unwrap();
}

#[test]
fn out_of_range_command_is_refused_and_reported_not_acted_on() {
    use antisway_link::codec::{encode, FrameDecoder};
    use antisway_link::protocol::*;
    let (mut bs, mut hs) = udp_pair();
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let b = std::thread::spawn(move || {
        let mut plant = TestPlant::new();
        let cfg = BoardConfig {
            tick_rate_hz: 200.0,
            duration: Some(0.3),
            max_forearm_speed: 1.0,
            ..BoardConfig::default()
        };
        let mut log = Vec::new();
        let r = board::run(bs.as_mut(), &mut plant, &cfg, Some(&mut log), &s2).unwrap();
        (r, log)
    });
    let mut buf = [0u8; antisway_link::codec::MAX_ENCODED];
    let hello = Message::Hello {
        protocol_version: PROTOCOL_VERSION,
        role: Role::Host,
    };
    let n = encode(&Frame::new(1, hello), &mut buf).unwrap();
    hs.send(&buf[..n]).unwrap();
    let mut seq = 2;
    let mut send = |hs: &mut Box<dyn Transport>, w: f32| {
        let c = Command {
            forearm_speed: w,
            mode: Mode::Run,
            telemetry_seq: 0,
        };
        let n = encode(&Frame::new(seq, Message::Command(c)), &mut buf).unwrap();
        seq += 1;
        hs.send(&buf[..n]).unwrap();
    };
    for _ in 0..20 {
        std::thread::sleep(Duration::from_millis(10));
        send(&mut hs, 5.0); // five times the joint's limit
        send(&mut hs, f32::NAN);
    }
    let (r, log) = b.join().unwrap();
    assert_eq!(r.commands_rejected, 40);
    assert_eq!(r.commands_accepted, 0);
    let modes = board_log_offsets(&log);
    assert!(
        modes.iter().all(|m| m.2 != "run"),
        "never ran on a refused command"
    );
    // The board said so: fault reports and the COMMAND_REJECTED status bit.
    let mut d = FrameDecoder::new();
    let mut faults = 0;
    let mut flagged = false;
    let mut rx = [0u8; 2048];
    loop {
        let n = hs.recv(&mut rx, Duration::from_millis(50)).unwrap();
        if n == 0 {
            break;
        }
        d.feed(&rx[..n], |f| match f.map(|f| f.message) {
            Ok(Message::FaultReport(FaultReport {
                code: FaultCode::CommandOutOfRange,
                ..
            })) => faults += 1,
            Ok(Message::Telemetry(t)) => flagged |= t.status.has(Status::COMMAND_REJECTED),
            _ => {}
        });
    }
    assert_eq!(faults, 40);
    assert!(flagged);
}

#[test]
fn a_full_pty_never_blocks_the_sender() {
    // Nobody reads the slave end: the kernel's buffer fills, and then frames are dropped
    // (and counted) instead of the loop hanging in write().
    let (mut master, _slave, _path) = SerialTransport::pty_pair().unwrap();
    let frame = [0x55u8; 40];
    let start = std::time::Instant::now();
    for _ in 0..20_000 {
        master.send(&frame).unwrap();
    }
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
    assert!(master.tx_dropped > 0, "800 kB into a pty nobody reads");
}

#[test]
fn a_board_that_finishes_says_so_and_the_host_ends_normally() {
    // Before the FINISHED status bit the host waited for `link_lost_after` and ended
    // with LinkLost (an error) although the board had simply run to its end.
    let (bs, hs) = udp_pair();
    let (b, mut h) = cfgs(200.0, 1.0);
    h.duration = None;
    let started = std::time::Instant::now();
    let (br, _log, hr) = run_pair(bs, hs, b, h);
    assert!(br.finished);
    match hr.outcome {
        Outcome::BoardFinished { board_time_s } => {
            assert!((board_time_s - 1.0).abs() < 0.01, "{board_time_s}")
        }
        ref o => panic!("expected BoardFinished, got {o:?}"),
    }
    assert!(hr.outcome.is_ok());
    // Well before the 2 s link-lost time.
    assert!(started.elapsed() < Duration::from_millis(1900));
}

#[test]
fn the_host_measures_the_board_rate_and_flags_a_mismatch() {
    let (bs, hs) = udp_pair();
    let (b, mut h) = cfgs(200.0, 1.0);
    h.rate_hz = 100.0;
    h.duration = Some(0.8);
    let (_br, _log, hr) = run_pair(bs, hs, b, h);
    let p = hr.board_telemetry_period_ms.expect("telemetry arrived");
    assert!((p - 5.0).abs() < 0.01, "board period {p} ms");
    let w = hr
        .rate_mismatch(100.0)
        .expect("200 Hz board vs 100 Hz host");
    assert!(w.contains("--rate 200"), "{w}");
    // Same rates: no warning.
    assert_eq!(host::rate_mismatch(5.0, 200.0), None);
    assert!(host::rate_mismatch(10.0, 200.0).is_some());
}

#[test]
fn timing_settings_are_refused_with_their_range() {
    // A 0 ms watchdog used to safe-stop the board on its first tick.
    for ms in [0, 4] {
        let c = BoardConfig {
            tick_rate_hz: 200.0,
            telemetry_every: 1,
            watchdog: Duration::from_millis(ms),
            ..BoardConfig::default()
        };
        let e = c.validate().unwrap_err();
        assert!(e.contains("watchdog") && e.contains("5.0 ms"), "{e}");
    }
    let h = HostConfig {
        link_lost_after: Duration::ZERO,
        ..HostConfig::default()
    };
    let e = h.validate().unwrap_err();
    // Human units, not Debug's `0ns` / `30ms`.
    assert!(e.contains("0.0 ms") && e.contains("30.0 ms"), "{e}");
    for (swing_deg, offset_m) in [(f64::NAN, 0.1), (500.0, 0.1), (20.0, -0.001)] {
        let h = HostConfig {
            max_swing_angle: swing_deg.to_radians(),
            max_body_offset: offset_m,
            ..HostConfig::default()
        };
        let e = h.validate().unwrap_err();
        assert!(
            e.contains("swing angle") || e.contains("body offset"),
            "{e}"
        );
    }
    let h = HostConfig {
        stale_after: Duration::from_millis(5),
        ..HostConfig::default()
    };
    assert!(h.validate().unwrap_err().contains("control period"));
}

/// Everything `hs` receives within `wait`, decoded (datagram by datagram).
fn drain(hs: &mut Box<dyn Transport>, wait: Duration) -> Vec<antisway_link::Message> {
    let mut d = antisway_link::codec::FrameDecoder::new();
    let mut got = Vec::new();
    let mut rx = [0u8; 2048];
    let end = std::time::Instant::now() + wait;
    while std::time::Instant::now() < end {
        let n = hs.recv(&mut rx, Duration::from_millis(10)).unwrap();
        d.feed(&rx[..n], |f| {
            if let Ok(f) = f {
                got.push(f.message)
            }
        });
        d.end_of_datagram();
    }
    got
}

/// A UDP board: a stray datagram without its trailing zero (`seq.py` of the probe) no longer
/// spoils the host's next datagram, and a hello from another board is refused as a wrong
/// role (counted), not answered with a version mismatch naming the right version.
#[test]
fn a_udp_board_ends_each_datagram_and_refuses_a_boards_hello_by_role() {
    use antisway_link::codec::{encode, MAX_ENCODED};
    use antisway_link::protocol::*;
    let (mut bs, mut hs) = udp_pair();
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let b = std::thread::spawn(move || {
        let mut plant = TestPlant::new();
        let cfg = BoardConfig {
            tick_rate_hz: 200.0,
            telemetry_every: 1,
            duration: Some(0.2),
            wait_for_host: Some(Duration::from_secs(5)),
            ..BoardConfig::default()
        };
        board::run(bs.as_mut(), &mut plant, &cfg, None, &stop).unwrap()
    });
    let mut buf = [0u8; MAX_ENCODED];
    let hello = |role| Message::Hello {
        protocol_version: PROTOCOL_VERSION,
        role,
    };
    let n = encode(&Frame::new(1, hello(Role::Board)), &mut buf).unwrap();
    hs.send(&buf[..n]).unwrap();
    let got = drain(&mut hs, Duration::from_millis(100));
    assert!(got.is_empty(), "a board's hello is not answered: {got:?}");
    hs.send(&[5, 5, 5]).unwrap();
    let n = encode(&Frame::new(2, hello(Role::Host)), &mut buf).unwrap();
    hs.send(&buf[..n]).unwrap();
    let got = drain(&mut hs, Duration::from_millis(100));
    assert!(
        got.contains(&hello(Role::Board)),
        "the hello after the stray datagram was answered: {got:?}"
    );
    let r = b.join().unwrap();
    assert_eq!(r.hellos, 1);
    assert_eq!(r.role_refusals, 1);
    assert_eq!(r.version_refusals, 0);
    assert_eq!(r.rx.bad_cobs, 1, "the stray datagram, alone: {:?}", r.rx);
}

/// A peer that answers the hello as a host (another host, or a link that echoes the host's
/// own frames) ends the run at once by name; it waited out the hello timeout and blamed a
/// silent board.
#[test]
fn a_peer_that_says_hello_as_a_host_is_named() {
    use antisway_link::codec::{encode, MAX_ENCODED};
    use antisway_link::protocol::*;
    let (mut bs, mut hs) = udp_pair();
    let peer = std::thread::spawn(move || {
        let mut rx = [0u8; 256];
        // Wait for the host's hello, then answer like a host.
        while bs.recv(&mut rx, Duration::from_millis(50)).unwrap() == 0 {}
        let mut buf = [0u8; MAX_ENCODED];
        let hello = Message::Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Host,
        };
        let n = encode(&Frame::new(1, hello), &mut buf).unwrap();
        bs.send(&buf[..n]).unwrap();
    });
    let (_, mut h) = cfgs(200.0, 1.0);
    h.hello_timeout = Duration::from_secs(20);
    let started = std::time::Instant::now();
    let r = run_host(hs.as_mut(), &h);
    assert_eq!(r.outcome, Outcome::PeerIsHost);
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "it waited for the timeout"
    );
    assert_eq!(r.controller_steps, 0);
    peer.join().unwrap();
}
