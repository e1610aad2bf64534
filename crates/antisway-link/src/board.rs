//! An emulated control board: runs a plant (the robot) in real time, applies the host's
//! forearm-speed commands, streams telemetry, and guards itself with a watchdog — the
//! behaviour a real board's firmware should have, so the host can be rehearsed against it.
//!
//! The plant clock starts at the host's first `Hello` (the crossing begins when the
//! session opens), so a run is comparable with an offline simulation from t = 0.
//! Faults are injected on what the board sends (drop, corrupt, delay, pause, stop
//! answering, other protocol version), every random draw from one seeded generator.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::codec::{encode, DecodeError, DecoderStats, FrameDecoder, SeqTracker, MAX_ENCODED};
use crate::protocol::*;
use crate::stats::TimingSummary;
use crate::transport::{Transport, TransportError};

/// What the board's sensors read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// Swing angle β from the angle sensor (rad).
    pub swing_angle: f64,
    /// Forearm pitch θ1 (rad).
    pub forearm_pitch: f64,
    /// Rear-arm pitch θ5 (rad).
    pub rear_pitch: f64,
    /// The forearm pitch joint sits at an angle limit.
    pub at_angle_limit: bool,
}

/// The robot behind the board, stepped one board tick at a time.
pub trait Plant {
    /// Plant time (s since the crossing started).
    fn time(&self) -> f64;
    /// Advances by `dt` (s) with the forearm pitch-joint speed command `forearm_speed`
    /// (rad/s) held; the joint's own servo model and limits apply.
    fn advance(&mut self, dt: f64, forearm_speed: f64);
    /// What the sensors read now (once per tick: a sensor model may keep state).
    fn sensors(&mut self) -> Sensors;
    /// The true body offset δ (m), for the board's log (the host only sees β).
    fn body_offset(&self) -> f64;
    /// Whether the plan has run to its end.
    fn finished(&self) -> bool {
        false
    }
}

/// Faults the emulated board injects into what it sends.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultConfig {
    /// Chance (0–100 %) that a frame is not sent.
    pub drop_pct: f64,
    /// Chance (0–100 %) that one random bit of a frame is flipped.
    pub corrupt_pct: f64,
    /// Chance (0–100 %) that one random bit of what the board receives is flipped (per read).
    pub corrupt_rx_pct: f64,
    /// Extra latency of every frame.
    pub delay: Duration,
    /// Plant time (s) at which the board goes silent for `pause_for`.
    pub pause_at: Option<f64>,
    /// Length of that silence.
    pub pause_for: Duration,
    /// Plant time (s) from which the board sends nothing any more.
    pub stop_answering_at: Option<f64>,
    /// Protocol version written into the frames (another one than ours emulates an
    /// incompatible board).
    pub protocol_version: u8,
    /// Seed of the fault generator.
    pub seed: u64,
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig {
            drop_pct: 0.0,
            corrupt_pct: 0.0,
            corrupt_rx_pct: 0.0,
            delay: Duration::ZERO,
            pause_at: None,
            pause_for: Duration::ZERO,
            stop_answering_at: None,
            protocol_version: PROTOCOL_VERSION,
            seed: 0,
        }
    }
}

/// The longest watchdog time accepted (s): beyond a minute the joint would run
/// unattended for longer than any crossing lasts.
pub const MAX_WATCHDOG_S: f64 = 60.0;

/// How the board runs.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardConfig {
    /// Joint/plant loop rate (Hz).
    pub tick_rate_hz: f64,
    /// Telemetry is sent every this many ticks.
    pub telemetry_every: u32,
    /// No valid command for this long → the board safe-stops by itself.
    pub watchdog: Duration,
    /// Largest |ω| accepted (rad/s); faster commands are refused, not clamped.
    pub max_forearm_speed: f64,
    /// Stop after this much plant time (s); `None`: until the plant finishes or `stop`.
    pub duration: Option<f64>,
    /// Give up if no host says hello within this time; `None`: wait forever.
    pub wait_for_host: Option<Duration>,
    /// Fraction of a tick (0–0.95) the board waits for the command answering the
    /// telemetry it just sent before it integrates the tick; 0: never waits.
    pub answer_budget: f64,
    /// Injected faults.
    pub faults: FaultConfig,
}

impl Default for BoardConfig {
    fn default() -> Self {
        BoardConfig {
            tick_rate_hz: 1000.0,
            telemetry_every: 5,
            watchdog: Duration::from_millis(100),
            max_forearm_speed: 1.0,
            duration: None,
            wait_for_host: None,
            answer_budget: 0.8,
            faults: FaultConfig::default(),
        }
    }
}

impl BoardConfig {
    /// Checks the settings; the message names the field and what would be right.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.tick_rate_hz.is_finite()
            && self.tick_rate_hz > 0.0
            && self.tick_rate_hz <= 10_000.0)
        {
            return Err(format!(
                "tick rate {} Hz: must be in (0, 10000]",
                self.tick_rate_hz
            ));
        }
        if !(0.0..=0.95).contains(&self.answer_budget) {
            return Err(format!(
                "answer budget {}: must be within 0–0.95 of a tick",
                self.answer_budget
            ));
        }
        if self.telemetry_every == 0 {
            return Err("telemetry_every: must be at least 1 tick".into());
        }
        // The watchdog must outlast one telemetry period: the host answers each frame,
        // so a shorter watchdog trips between two perfectly timely commands.
        let telemetry_period = self.telemetry_every as f64 / self.tick_rate_hz;
        let watchdog = self.watchdog.as_secs_f64();
        if !(watchdog > telemetry_period && watchdog <= MAX_WATCHDOG_S) {
            return Err(format!(
                "watchdog {:.1} ms: must be longer than one telemetry period ({:.1} ms = \
                 telemetry_every {} / {} Hz) and at most {:.0} ms",
                watchdog * 1e3,
                telemetry_period * 1e3,
                self.telemetry_every,
                self.tick_rate_hz,
                MAX_WATCHDOG_S * 1e3
            ));
        }
        if !(self.max_forearm_speed.is_finite() && self.max_forearm_speed > 0.0) {
            return Err(format!(
                "max forearm speed {} rad/s: must be positive",
                self.max_forearm_speed
            ));
        }
        for (name, v) in [
            ("drop", self.faults.drop_pct),
            ("corrupt", self.faults.corrupt_pct),
        ] {
            if !(0.0..=100.0).contains(&v) {
                return Err(format!("{name} percentage {v}: must be within 0–100"));
            }
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                return Err(format!("duration {d} s: must be positive"));
            }
        }
        Ok(())
    }
}

/// The board's joint mode, as its status bits report it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoardMode {
    /// No host has said hello yet; the joint is held and the plant clock stands still.
    WaitingForHost,
    /// Joint held (by command, or before the first `Run`).
    Hold,
    /// Following the commanded speed.
    Run,
    /// Latched stop: by command.
    SafeStopCommanded,
    /// Latched stop: by the watchdog.
    SafeStopWatchdog,
}

impl BoardMode {
    /// The mode as the logs and summaries spell it (`run`, `safe-stop-watchdog`, …).
    pub fn label(self) -> &'static str {
        match self {
            BoardMode::WaitingForHost => "waiting",
            BoardMode::Hold => "hold",
            BoardMode::Run => "run",
            BoardMode::SafeStopCommanded => "safe-stop",
            BoardMode::SafeStopWatchdog => "safe-stop-watchdog",
        }
    }
    fn safe_stopped(self) -> bool {
        matches!(
            self,
            BoardMode::SafeStopCommanded | BoardMode::SafeStopWatchdog
        )
    }
}

/// A watchdog trip, for the report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WatchdogTrip {
    /// Plant time of the trip (s).
    pub board_time_s: f64,
    /// Time since the last valid command when it tripped (ms).
    pub command_age_ms: f64,
}

/// Counts for the decoder, serialisable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RxCounts {
    /// Frames accepted by the codec.
    pub frames_ok: u64,
    /// Frames refused by the codec (all causes).
    pub bad_frames: u64,
    /// Of those: CRC mismatches.
    pub bad_crc: u64,
    /// Of those: COBS errors.
    pub bad_cobs: u64,
    /// Of those: frames of another protocol version.
    pub wrong_version: u64,
    /// Of those: too long or malformed.
    pub other: u64,
    /// Frames missing from the sequence.
    pub lost: u64,
    /// Frames older than one already seen, refused.
    pub stale: u64,
}

impl RxCounts {
    /// From the decoder's and sequence tracker's counts.
    pub fn from_stats(d: DecoderStats, s: SeqTracker) -> Self {
        RxCounts {
            frames_ok: d.frames_ok,
            bad_frames: d.bad_frames(),
            bad_crc: d.bad_crc,
            bad_cobs: d.bad_cobs,
            wrong_version: d.wrong_version,
            other: d.oversize + d.malformed,
            lost: s.lost,
            stale: s.stale,
        }
    }
}

/// What the board did, written as JSON by `antisway board-sim --summary`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BoardReport {
    /// Ticks run while a host session was open.
    pub ticks: u64,
    /// Ticks that started later than one whole period after their deadline.
    pub overruns: u64,
    /// Plant time at the end (s).
    pub board_time_s: f64,
    /// Ticks on which telemetry was due.
    pub telemetry_sent_ticks: u64,
    /// Ticks whose telemetry was not answered within the answer budget.
    pub late_answers: u64,
    /// Telemetry sent → its answering command received (ms), as the board sees it.
    pub answer_latency: TimingSummary,
    /// Frames handed to the fault injector.
    pub frames_offered: u64,
    /// Frames handed to the transport.
    pub frames_sent: u64,
    /// Of those, dropped by the transport because its output buffer was full.
    pub tx_buffer_full: u64,
    /// Telemetry frames among the offered.
    pub telemetry_offered: u64,
    /// Frames dropped on purpose.
    pub dropped: u64,
    /// Frames withheld by a pause or by "stop answering".
    pub silenced: u64,
    /// Frames sent with one bit flipped.
    pub corrupted: u64,
    /// Sequence numbers of the corrupted frames.
    pub corrupted_seqs: Vec<u32>,
    /// Reads corrupted on receipt (`corrupt_rx_pct`).
    pub rx_corrupted: u64,
    /// Valid commands accepted.
    pub commands_accepted: u64,
    /// Commands refused for an out-of-range speed.
    pub commands_rejected: u64,
    /// Host hellos answered.
    pub hellos: u64,
    /// Hellos refused for another protocol version.
    pub version_refusals: u64,
    /// Hellos refused because they came from a board (role `Board`), not a host; not
    /// answered (the protocol has no fault code for a wrong role).
    pub role_refusals: u64,
    /// What the decoder saw.
    pub rx: RxCounts,
    /// Watchdog trips.
    pub watchdog_trips: Vec<WatchdogTrip>,
    /// The mode at the end.
    pub final_mode: Option<BoardMode>,
    /// Whether the run ended normally (plan or duration done) and said so to the host.
    pub finished: bool,
    /// How late ticks started (ms).
    pub tick_lateness: TimingSummary,
}

struct Outgoing {
    release: Instant,
    bytes: Vec<u8>,
}

struct Sender {
    seq: u32,
    faults: FaultConfig,
    rng: ChaCha8Rng,
    queue: std::collections::VecDeque<Outgoing>,
}

impl Sender {
    fn offer(&mut self, message: Message, plant_time: f64, now: Instant, report: &mut BoardReport) {
        self.seq = self.seq.wrapping_add(1);
        let frame = Frame {
            version: self.faults.protocol_version,
            seq: self.seq,
            message,
        };
        report.frames_offered += 1;
        if matches!(message, Message::Telemetry(_)) {
            report.telemetry_offered += 1;
        }
        // Draw both numbers always, so the fault pattern depends on the seed only.
        let (u_drop, u_corrupt): (f64, f64) = (self.rng.random(), self.rng.random());
        let bit: usize = self.rng.random_range(0..usize::MAX);
        let silent = self
            .faults
            .stop_answering_at
            .is_some_and(|t| plant_time >= t)
            || self.faults.pause_at.is_some_and(|t| {
                plant_time >= t && plant_time < t + self.faults.pause_for.as_secs_f64()
            });
        if silent {
            report.silenced += 1;
            return;
        }
        if u_drop * 100.0 < self.faults.drop_pct {
            report.dropped += 1;
            return;
        }
        let mut buf = [0u8; MAX_ENCODED];
        let Ok(n) = encode(&frame, &mut buf) else {
            return;
        };
        if u_corrupt * 100.0 < self.faults.corrupt_pct {
            let bit = bit % (n * 8);
            buf[bit / 8] ^= 1 << (bit % 8);
            report.corrupted += 1;
            report.corrupted_seqs.push(self.seq);
        }
        self.queue.push_back(Outgoing {
            release: now + self.faults.delay,
            bytes: buf[..n].to_vec(),
        });
    }

    fn flush(
        &mut self,
        transport: &mut dyn Transport,
        now: Instant,
        report: &mut BoardReport,
    ) -> Result<(), TransportError> {
        while self.queue.front().is_some_and(|o| o.release <= now) {
            let o = self.queue.pop_front().expect("front checked");
            if transport.has_peer() {
                transport.send(&o.bytes)?;
                report.frames_sent += 1;
            }
        }
        Ok(())
    }
}

/// The board's per-tick CSV log header.
pub const BOARD_LOG_HEADER: &str = "board_time_s,body_offset_m,swing_angle_rad,forearm_pitch_rad,rear_pitch_rad,applied_forearm_speed_rad_s,mode,command_age_ms,telemetry_seq,answered";

/// Everything the board loop keeps between ticks.
struct Board<'a> {
    config: &'a BoardConfig,
    transport: &'a mut dyn Transport,
    sender: Sender,
    rx_rng: ChaCha8Rng,
    decoder: FrameDecoder,
    commands: SeqTracker,
    mode: BoardMode,
    speed: f64,
    last_command_seq: u32,
    last_valid_command: Option<Instant>,
    rejected_recently: bool,
    last_refusal: Option<Instant>,
    session_start: Option<Instant>,
    /// Telemetry seq of this tick, until a command answers it.
    awaiting: Option<(u32, Instant)>,
    answered: bool,
    answer_latency: Vec<f64>,
    report: BoardReport,
    rx: [u8; 1024],
}

impl Board<'_> {
    /// Receives for at most `timeout`, acting on every frame.
    fn receive(&mut self, plant_time: f64, timeout: Duration) -> Result<(), BoardError> {
        let mut timeout = timeout;
        loop {
            let n = self.transport.recv(&mut self.rx, timeout)?;
            if n == 0 {
                return Ok(());
            }
            timeout = Duration::ZERO;
            let mut frames = Vec::new();
            let mut bytes = self.rx;
            // A noisy host → board line: one flipped bit in this share of the reads
            // (a UDP datagram is one frame; on a serial line a read holds one or a few).
            let (u, bit): (f64, usize) = (
                self.rx_rng.random(),
                self.rx_rng.random_range(0..usize::MAX),
            );
            if u * 100.0 < self.config.faults.corrupt_rx_pct {
                let bit = bit % (n * 8);
                bytes[bit / 8] ^= 1 << (bit % 8);
                self.report.rx_corrupted += 1;
            }
            self.decoder.feed(&bytes[..n], |r| frames.push(r));
            if self.transport.datagrams() {
                frames.extend(self.decoder.end_of_datagram());
            }
            for r in frames {
                self.handle(r, plant_time);
            }
        }
    }

    fn handle(&mut self, r: Result<Frame, DecodeError>, plant_time: f64) {
        let now = Instant::now();
        match r {
            Ok(Frame {
                message:
                    Message::Hello {
                        protocol_version,
                        role: Role::Host,
                    },
                ..
            }) if protocol_version == PROTOCOL_VERSION => {
                self.report.hellos += 1;
                let hello = Message::Hello {
                    protocol_version: self.sender.faults.protocol_version,
                    role: Role::Board,
                };
                self.sender.offer(hello, plant_time, now, &mut self.report);
                // A new session clears a latched stop; the joint stays held until `Run`.
                self.commands.reset();
                self.mode = BoardMode::Hold;
                self.last_valid_command = Some(now);
                if self.session_start.is_none() {
                    self.session_start = Some(now);
                }
            }
            Ok(Frame {
                message:
                    Message::Hello {
                        role: Role::Board, ..
                    },
                ..
            }) => {
                // Another board: no session with it, and no fault report, as the protocol
                // has no code for a wrong role (VersionMismatch would name a version that
                // is in fact right). Counted and reported by the board's summary.
                self.report.role_refusals += 1;
            }
            Ok(Frame {
                message: Message::Hello {
                    protocol_version, ..
                },
                ..
            }) => {
                self.report.version_refusals += 1;
                let fault = FaultReport {
                    code: FaultCode::VersionMismatch,
                    detail: protocol_version as u32,
                };
                self.sender.offer(
                    Message::FaultReport(fault),
                    plant_time,
                    now,
                    &mut self.report,
                );
            }
            Ok(Frame {
                seq,
                message: Message::Command(c),
                ..
            }) => {
                if self.session_start.is_none() || !self.commands.accept(seq) {
                    return;
                }
                let speed_ok = c.forearm_speed.is_finite()
                    && (c.forearm_speed as f64).abs() <= self.config.max_forearm_speed;
                if c.mode == Mode::Run && !speed_ok {
                    self.report.commands_rejected += 1;
                    self.rejected_recently = true;
                    let fault = FaultReport {
                        code: FaultCode::CommandOutOfRange,
                        detail: seq,
                    };
                    self.sender.offer(
                        Message::FaultReport(fault),
                        plant_time,
                        now,
                        &mut self.report,
                    );
                    return;
                }
                self.report.commands_accepted += 1;
                self.last_command_seq = seq;
                self.last_valid_command = Some(now);
                self.rejected_recently = false;
                if let Some((t_seq, sent)) = self.awaiting {
                    if c.telemetry_seq == t_seq {
                        self.awaiting = None;
                        self.answered = true;
                        self.answer_latency.push((now - sent).as_secs_f64());
                    }
                }
                if !self.mode.safe_stopped() {
                    match c.mode {
                        Mode::Run => {
                            self.mode = BoardMode::Run;
                            self.speed = c.forearm_speed as f64;
                        }
                        Mode::Hold => self.mode = BoardMode::Hold,
                        Mode::SafeStop => self.mode = BoardMode::SafeStopCommanded,
                    }
                }
            }
            Ok(_) => {}
            Err(DecodeError::WrongVersion(v)) => {
                // Answer in our own version so the host can name the mismatch,
                // at most ten times a second.
                if self
                    .last_refusal
                    .is_none_or(|t| now - t > Duration::from_millis(100))
                {
                    self.last_refusal = Some(now);
                    self.report.version_refusals += 1;
                    let fault = FaultReport {
                        code: FaultCode::VersionMismatch,
                        detail: v as u32,
                    };
                    self.sender.offer(
                        Message::FaultReport(fault),
                        plant_time,
                        now,
                        &mut self.report,
                    );
                }
            }
            Err(_) => {}
        }
    }

    fn flush(&mut self) -> Result<(), BoardError> {
        self.sender
            .flush(self.transport, Instant::now(), &mut self.report)
            .map_err(BoardError::from)
    }
}

/// Runs the board until the duration, the end of the plan, or `stop`.
/// Every tick is logged to `log` (flushed each line) when given.
///
/// One tick at t_k: act on what arrived; watchdog; read the sensors and send telemetry;
/// wait up to `answer_budget`·T for the command that answers this telemetry; then
/// integrate the plant over [t_k, t_k+1] with the newest valid command. When the link
/// keeps up this is the offline simulation's zero-delay sample-and-hold exactly; a
/// command that misses the budget acts one tick later (counted as `late_answers`).
pub fn run(
    transport: &mut dyn Transport,
    plant: &mut dyn Plant,
    config: &BoardConfig,
    mut log: Option<&mut dyn Write>,
    stop: &AtomicBool,
) -> Result<BoardReport, BoardError> {
    config.validate().map_err(BoardError::Config)?;
    let period = Duration::from_secs_f64(1.0 / config.tick_rate_hz);
    let dt = 1.0 / config.tick_rate_hz;
    let budget = period.mul_f64(config.answer_budget);
    let mut b = Board {
        config,
        transport,
        sender: Sender {
            seq: 0,
            faults: config.faults.clone(),
            rng: ChaCha8Rng::seed_from_u64(config.faults.seed),
            queue: Default::default(),
        },
        // Its own stream, so receive faults do not shift the send-fault pattern.
        rx_rng: ChaCha8Rng::seed_from_u64(config.faults.seed ^ 0x005e_ed0f_4ec1),
        decoder: FrameDecoder::new(),
        commands: SeqTracker::default(),
        mode: BoardMode::WaitingForHost,
        speed: 0.0,
        last_command_seq: 0,
        last_valid_command: None,
        rejected_recently: false,
        last_refusal: None,
        session_start: None,
        awaiting: None,
        answered: false,
        answer_latency: Vec::new(),
        report: BoardReport::default(),
        rx: [0; 1024],
    };
    let mut lateness = Vec::new();
    let mut tick: u64 = 0;
    let mut finished = false;
    let started = Instant::now();
    if let Some(log) = log.as_deref_mut() {
        writeln!(log, "{BOARD_LOG_HEADER}").map_err(BoardError::Log)?;
        log.flush().map_err(BoardError::Log)?;
    }
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let Some(session) = b.session_start else {
            // No host yet: the plant clock stands still; listen.
            if let Some(w) = config.wait_for_host {
                if Instant::now() - started > w {
                    return Err(BoardError::NoHost(w));
                }
            }
            b.receive(plant.time(), Duration::from_millis(2))?;
            b.flush()?;
            continue;
        };
        // 1. Everything that arrived.
        b.receive(plant.time(), Duration::ZERO)?;
        let now = Instant::now();

        // 2. Watchdog.
        if matches!(b.mode, BoardMode::Run | BoardMode::Hold) {
            let age = b.last_valid_command.map_or(Duration::MAX, |t| now - t);
            if age > config.watchdog {
                b.mode = BoardMode::SafeStopWatchdog;
                b.report.watchdog_trips.push(WatchdogTrip {
                    board_time_s: plant.time(),
                    command_age_ms: age.as_secs_f64() * 1e3,
                });
                let fault = FaultReport {
                    code: FaultCode::WatchdogTimeout,
                    detail: age.as_millis().min(u32::MAX as u128) as u32,
                };
                b.sender.offer(
                    Message::FaultReport(fault),
                    plant.time(),
                    now,
                    &mut b.report,
                );
            }
        }

        // 3. Sensors out.
        let sensors = plant.sensors();
        let mut telemetry_seq = String::new();
        b.answered = false;
        b.awaiting = None;
        if tick % config.telemetry_every as u64 == 0 {
            let mut status = match b.mode {
                BoardMode::Run => Status::RUNNING,
                BoardMode::Hold => Status::HOLDING,
                BoardMode::SafeStopCommanded => Status::SAFE_STOPPED,
                BoardMode::SafeStopWatchdog => Status::SAFE_STOPPED | Status::WATCHDOG_TRIPPED,
                BoardMode::WaitingForHost => Status::WAITING_FOR_HOST,
            };
            if sensors.at_angle_limit {
                status |= Status::AT_ANGLE_LIMIT;
            }
            if b.rejected_recently {
                status |= Status::COMMAND_REJECTED;
            }
            let t = Telemetry {
                board_time_us: (plant.time() * 1e6).round().max(0.0) as u64,
                swing_angle: sensors.swing_angle as f32,
                forearm_pitch: sensors.forearm_pitch as f32,
                rear_pitch: sensors.rear_pitch as f32,
                status: Status(status),
                last_command_seq: b.last_command_seq,
            };
            b.sender
                .offer(Message::Telemetry(t), plant.time(), now, &mut b.report);
            b.report.telemetry_sent_ticks += 1;
            telemetry_seq = b.sender.seq.to_string();
            if !budget.is_zero() && !b.mode.safe_stopped() {
                b.awaiting = Some((b.sender.seq, now));
            }
        }
        b.flush()?;

        // 4. Wait (within the tick) for the answer.
        let tick_start = session + period.mul_f64(tick as f64);
        let cutoff = tick_start + budget;
        while b.awaiting.is_some() {
            let now = Instant::now();
            if now >= cutoff {
                break;
            }
            // Short slices so that delayed frames still go out on time.
            b.receive(plant.time(), (cutoff - now).min(Duration::from_micros(500)))?;
            b.flush()?;
        }
        if b.awaiting.take().is_some() {
            b.report.late_answers += 1;
        }

        // 5. The joint and the robot over the next tick.
        let applied = if b.mode == BoardMode::Run {
            b.speed
        } else {
            0.0
        };
        if let Some(log) = log.as_deref_mut() {
            let age = b
                .last_valid_command
                .map_or(f64::NAN, |t| (Instant::now() - t).as_secs_f64() * 1e3);
            writeln!(
                log,
                "{:.6},{:.9},{:.9},{:.9},{:.9},{:.6},{},{:.3},{},{}",
                plant.time(),
                plant.body_offset(),
                sensors.swing_angle,
                sensors.forearm_pitch,
                sensors.rear_pitch,
                applied,
                b.mode.label(),
                age,
                telemetry_seq,
                b.answered as u8
            )
            .and_then(|_| log.flush())
            .map_err(BoardError::Log)?;
        }
        plant.advance(dt, applied);
        b.report.ticks += 1;
        tick += 1;
        if config
            .duration
            .is_some_and(|d| plant.time() >= d - 0.5 * dt)
            || plant.finished()
        {
            finished = true;
            break;
        }

        // 6. Sleep to the next tick on the session's grid (no sleep when late: catch up).
        let next = session + period.mul_f64(tick as f64);
        loop {
            let now = Instant::now();
            if now >= next {
                break;
            }
            // Keep listening while waiting, so frames do not pile up.
            b.receive(plant.time(), (next - now).min(Duration::from_millis(1)))?;
            b.flush()?;
        }
        let late = Instant::now().saturating_duration_since(next);
        if late > period {
            b.report.overruns += 1;
        }
        lateness.push(late.as_secs_f64());
    }
    if finished {
        // Say so (three times, as a lost frame must not leave the host guessing): the
        // host ends with "board finished" instead of waiting for the link to go silent.
        let sensors = plant.sensors();
        let mut status = Status::FINISHED
            | match b.mode {
                BoardMode::SafeStopCommanded => Status::SAFE_STOPPED,
                BoardMode::SafeStopWatchdog => Status::SAFE_STOPPED | Status::WATCHDOG_TRIPPED,
                _ => Status::HOLDING,
            };
        if sensors.at_angle_limit {
            status |= Status::AT_ANGLE_LIMIT;
        }
        let t = Telemetry {
            board_time_us: (plant.time() * 1e6).round().max(0.0) as u64,
            swing_angle: sensors.swing_angle as f32,
            forearm_pitch: sensors.forearm_pitch as f32,
            rear_pitch: sensors.rear_pitch as f32,
            status: Status(status),
            last_command_seq: b.last_command_seq,
        };
        for _ in 0..3 {
            b.sender.offer(
                Message::Telemetry(t),
                plant.time(),
                Instant::now(),
                &mut b.report,
            );
            b.flush()?;
            std::thread::sleep(Duration::from_millis(2));
        }
        b.report.finished = true;
    }
    // Let delayed frames still go out (within the delay).
    let end = Instant::now() + b.sender.faults.delay;
    while !b.sender.queue.is_empty() && Instant::now() <= end {
        b.flush()?;
        std::thread::sleep(Duration::from_millis(1));
    }
    let mut report = b.report;
    report.tx_buffer_full = b.transport.tx_dropped();
    report.board_time_s = plant.time();
    report.rx = RxCounts::from_stats(b.decoder.stats(), b.commands);
    report.final_mode = Some(b.mode);
    report.tick_lateness = TimingSummary::from_seconds(&lateness);
    report.answer_latency = TimingSummary::from_seconds(&b.answer_latency);
    Ok(report)
}

/// Why the board loop stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum BoardError {
    /// A setting is out of range.
    #[error("board configuration: {0}")]
    Config(String),
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The log could not be written.
    #[error("board log: {0}")]
    Log(std::io::Error),
    /// Nobody said hello.
    #[error("no host said hello within {:.1} s (--wait-for-host)", .0.as_secs_f64())]
    NoHost(Duration),
}
