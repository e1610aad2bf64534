//! The upper computer's loop (the paper's Fig. 14): telemetry in, δ = l8·sin β, the
//! controller, the forearm-speed command out — at a fixed rate, with a watchdog on the
//! telemetry's age, a safety monitor and a clean stop.
//!
//! - The controller runs once per *new* telemetry sample (its `dt` is the board-clock
//!   time between samples), so it sees the same sample stream as in simulation; between
//!   samples the last command is repeated (sample-and-hold), which also feeds the board's
//!   watchdog.
//! - Telemetry older than `stale_after` → the host commands `Hold` and freezes the
//!   controller. When fresh telemetry returns the controller continues from its frozen
//!   state, and its output is blended in from zero over `resume_ramp` (bumpless: the
//!   joint speed has no step).
//! - |β| or |δ| beyond its limit, a board that reports a latched safe-stop, telemetry
//!   gone for `link_lost_after`, or `stop` (Ctrl-C) → `SafeStop` is sent (several times,
//!   in case frames are lost) and the loop ends, saying why.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use antisway_control::{Controller, Measurement};
use serde::Serialize;

use crate::board::RxCounts;
use crate::codec::{encode, DecodeError, FrameDecoder, SeqTracker, MAX_ENCODED};
use crate::protocol::*;
use crate::stats::TimingSummary;
use crate::transport::{Transport, TransportError};

/// How the host loop runs.
#[derive(Clone, Debug, PartialEq)]
pub struct HostConfig {
    /// Control-loop rate (Hz), 1–1000.
    pub rate_hz: f64,
    /// Stop after this long (s) of the session; `None`: until Ctrl-C or the board ends.
    pub duration: Option<f64>,
    /// Time constant of the first-order filter on the difference quotient of δ (s),
    /// as in the simulator's sensing chain; 0: the raw difference quotient.
    pub rate_filter_time: f64,
    /// Telemetry older than this → command `Hold`.
    pub stale_after: Duration,
    /// Telemetry older than this → safe-stop and give up.
    pub link_lost_after: Duration,
    /// How long to wait for the board's `Hello`.
    pub hello_timeout: Duration,
    /// Blend-in time of the controller's output after a stale spell.
    pub resume_ramp: Duration,
    /// Safety monitor: largest |β| (rad).
    pub max_swing_angle: f64,
    /// Safety monitor: largest |δ| (m).
    pub max_body_offset: f64,
    /// The forearm pitch θ1 (rad) a telemetry frame may report, lowest and highest: the
    /// joint's angle limits with a margin for the servo's overshoot (`antisway hil` gives
    /// its scenario's limits widened by 0.05 rad plus one period at full speed). A frame
    /// beyond them is refused as out of range (an encoder fault, not a joint angle);
    /// `None`: any finite θ1.
    pub forearm_pitch_range: Option<(f64, f64)>,
}

impl Default for HostConfig {
    fn default() -> Self {
        HostConfig {
            rate_hz: 100.0,
            duration: None,
            rate_filter_time: 0.0,
            stale_after: Duration::from_millis(30),
            link_lost_after: Duration::from_secs(2),
            hello_timeout: Duration::from_secs(2),
            resume_ramp: Duration::from_millis(100),
            max_swing_angle: 20f64.to_radians(),
            max_body_offset: 0.15,
            forearm_pitch_range: None,
        }
    }
}

impl HostConfig {
    /// Checks the settings; the message names the field and what would be right.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.rate_hz.is_finite() && (1.0..=1000.0).contains(&self.rate_hz)) {
            return Err(format!(
                "rate {} Hz: must be within 1–1000 Hz",
                self.rate_hz
            ));
        }
        if !(self.rate_filter_time.is_finite() && self.rate_filter_time >= 0.0) {
            return Err(format!(
                "rate filter time {} s: must be zero or positive",
                self.rate_filter_time
            ));
        }
        let period = 1.0 / self.rate_hz;
        let stale = self.stale_after.as_secs_f64();
        if stale <= period {
            // Shorter than one control period, every cycle would find the telemetry stale.
            return Err(format!(
                "stale time {:.1} ms: must be longer than one control period ({:.1} ms at {} Hz)",
                stale * 1e3,
                period * 1e3,
                self.rate_hz
            ));
        }
        if self.link_lost_after <= self.stale_after {
            return Err(format!(
                "link-lost time {:.1} ms: must be longer than the stale time {:.1} ms",
                self.link_lost_after.as_secs_f64() * 1e3,
                stale * 1e3
            ));
        }
        if self.hello_timeout.is_zero() {
            return Err("hello timeout 0 ms: must be positive".into());
        }
        // |β| < 90° always (the box hangs below the line): a larger limit never trips.
        if !(self.max_swing_angle > 0.0 && self.max_swing_angle < core::f64::consts::FRAC_PI_2) {
            return Err(format!(
                "largest swing angle {}°: must be within (0°, 90°)",
                self.max_swing_angle.to_degrees()
            ));
        }
        if !(self.max_body_offset.is_finite() && self.max_body_offset > 0.0) {
            return Err(format!(
                "largest body offset {} mm: must be a positive number of mm",
                self.max_body_offset * 1e3
            ));
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                return Err(format!("duration {d} s: must be positive"));
            }
        }
        if let Some((lo, hi)) = self.forearm_pitch_range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!(
                    "forearm pitch range [{lo}, {hi}] rad: must be two finite angles, the lower first"
                ));
            }
        }
        Ok(())
    }
}

/// Why the host loop ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Outcome {
    /// Ran for the whole duration.
    Completed,
    /// Stopped by the user (Ctrl-C).
    Interrupted,
    /// The board speaks another protocol version.
    VersionRefused {
        /// The board's version.
        board_version: u8,
    },
    /// The board never answered the hello.
    NoAnswer,
    /// The other end answered the hello as a host, not a board (see [`crate::PEER_IS_HOST`]).
    PeerIsHost,
    /// No usable telemetry for longer than the link-lost time: the board fell silent, or
    /// what it sent was refused (`refused` says what, since the last telemetry accepted).
    LinkLost {
        /// How long it had been since the last telemetry accepted (ms).
        silent_ms: f64,
        /// What arrived meanwhile and was refused.
        refused: Refusals,
    },
    /// The safety monitor tripped.
    SafetyStop {
        /// What was beyond its limit.
        reason: String,
    },
    /// The board said its run ended normally (its plan or duration is done).
    BoardFinished {
        /// The board's clock at the end (s).
        board_time_s: f64,
    },
    /// The board reported a latched safe-stop the host did not ask for.
    BoardSafeStopped {
        /// Whether its watchdog did it.
        watchdog: bool,
    },
}

impl Outcome {
    /// Whether this is a normal end.
    pub fn is_ok(&self) -> bool {
        matches!(
            self,
            Outcome::Completed | Outcome::Interrupted | Outcome::BoardFinished { .. }
        )
    }
}

/// Frames that arrived but were refused, over some span of time (see [`Outcome::LinkLost`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Refusals {
    /// Telemetry refused for non-finite or impossible values.
    pub out_of_range: u64,
    /// What was wrong with the first of those (`swing_angle = NaN`, …).
    pub first_out_of_range: Option<String>,
    /// Frames refused for an old or repeated sequence number.
    pub stale: u64,
    /// Frames the decoder refused (CRC, COBS, protocol version, contents).
    pub bad_frames: u64,
    /// Valid new frames that were not telemetry (fault reports, hellos, …).
    pub other_messages: u64,
}

impl Refusals {
    /// Whether anything arrived at all.
    pub fn any(&self) -> bool {
        self.out_of_range + self.stale + self.bad_frames + self.other_messages > 0
    }

    /// What arrived, in words: `49 telemetry frames out of range (first: swing_angle =
    /// NaN), 3 frames with an old or repeated sequence number`; empty if nothing did.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if self.out_of_range > 0 {
            parts.push(format!(
                "{} telemetry frame(s) out of range{}",
                self.out_of_range,
                self.first_out_of_range
                    .as_ref()
                    .map_or(String::new(), |w| format!(" (first: {w})"))
            ));
        }
        if self.stale > 0 {
            parts.push(format!(
                "{} frame(s) with an old or repeated sequence number",
                self.stale
            ));
        }
        if self.bad_frames > 0 {
            parts.push(format!(
                "{} damaged frame(s) (CRC, COBS, version or contents)",
                self.bad_frames
            ));
        }
        if self.other_messages > 0 {
            parts.push(format!(
                "{} other message(s) but no telemetry",
                self.other_messages
            ));
        }
        parts.join(", ")
    }
}

/// The fault reports the board sent, by code.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BoardFaults {
    /// `VersionMismatch`.
    pub version_mismatch: u64,
    /// `WatchdogTimeout`.
    pub watchdog_timeout: u64,
    /// `CommandOutOfRange`: the board refused one of the host's commands.
    pub command_out_of_range: u64,
    /// The sequence number of the first command the board refused (its `detail`).
    pub first_refused_command: Option<u32>,
    /// `SafetyLimit`.
    pub safety_limit: u64,
}

/// What the host did, written as JSON by `antisway hil --summary`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HostReport {
    /// Why the loop ended.
    pub outcome: Outcome,
    /// Control cycles run.
    pub cycles: u64,
    /// Session time at the end (s).
    pub host_time_s: f64,
    /// Frames handed to the transport.
    pub frames_sent: u64,
    /// Of those, dropped by the transport because its output buffer was full.
    pub tx_buffer_full: u64,
    /// Telemetry frames accepted.
    pub telemetry_accepted: u64,
    /// Telemetry refused for non-finite or impossible values.
    pub telemetry_out_of_range: u64,
    /// Controller steps (one per new sample while fresh).
    pub controller_steps: u64,
    /// Steps whose command was a fault or not finite (ω = 0 was sent instead).
    pub controller_faults: u64,
    /// Fault reports received from the board.
    pub fault_reports: u64,
    /// Those by code.
    pub board_faults: BoardFaults,
    /// Telemetry frames whose status had `COMMAND_REJECTED` set (the board refused a
    /// command since its last accepted one).
    pub command_rejected_frames: u64,
    /// Telemetry frames with status bits this host does not know (ignored).
    pub unknown_status_frames: u64,
    /// Those bits, all frames together.
    pub unknown_status_bits: u16,
    /// What the decoder saw.
    pub rx: RxCounts,
    /// Times the telemetry went stale (→ hold).
    pub stale_events: u64,
    /// Cycles spent holding because of stale telemetry.
    pub stale_cycles: u64,
    /// Measured loop period: time between cycles (ms).
    pub loop_period: TimingSummary,
    /// Loop-period jitter: |period − 1/rate| (ms).
    pub loop_jitter: TimingSummary,
    /// Telemetry receipt → command sent (ms): the host's own computing delay.
    pub reaction: TimingSummary,
    /// Round trip: command sent → the board's telemetry says it was applied (ms).
    pub command_round_trip: TimingSummary,
    /// Largest |δ| seen (m).
    pub peak_body_offset_m: f64,
    /// The board's telemetry period as measured on its clock: the median spacing of
    /// consecutive telemetry frames (ms); `None` before two frames arrived.
    pub board_telemetry_period_ms: Option<f64>,
}

impl HostReport {
    /// Whether the board refused any of the host's commands (`FaultReport(CommandOutOfRange)`
    /// or the `COMMAND_REJECTED` status bit): the board then did not apply what the
    /// controller computed, and `antisway hil` fails the run.
    pub fn board_refused_commands(&self) -> bool {
        self.board_faults.command_out_of_range > 0 || self.command_rejected_frames > 0
    }

    /// What the board said went wrong (its fault reports and status bits), one sentence
    /// each; empty when it said nothing. `antisway hil` prints them as warnings.
    pub fn board_warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let f = &self.board_faults;
        if self.board_refused_commands() {
            let mut how = Vec::new();
            if f.command_out_of_range > 0 {
                how.push(format!(
                    "{} FaultReport(CommandOutOfRange){}",
                    f.command_out_of_range,
                    f.first_refused_command
                        .map_or(String::new(), |s| format!(" (first: command {s})"))
                ));
            }
            if self.command_rejected_frames > 0 {
                how.push(format!(
                    "COMMAND_REJECTED in {} telemetry frame(s)",
                    self.command_rejected_frames
                ));
            }
            w.push(format!(
                "the board refused the host's commands: {} — those commands were not applied \
                 (a speed beyond the board's joint limit: give --scenario the board's joint \
                 limits)",
                how.join(", ")
            ));
        }
        if f.watchdog_timeout > 0 {
            w.push(format!(
                "the board reported {} watchdog timeout(s): commands arrived too late",
                f.watchdog_timeout
            ));
        }
        if f.version_mismatch > 0 {
            w.push(format!(
                "the board sent {} FaultReport(VersionMismatch) during the session",
                f.version_mismatch
            ));
        }
        if f.safety_limit > 0 {
            w.push(format!(
                "the board sent {} FaultReport(SafetyLimit) (a code for the host's safety \
                 monitor; from a board it says its own limit tripped)",
                f.safety_limit
            ));
        }
        if self.unknown_status_frames > 0 {
            w.push(format!(
                "the board set status bits {:#06x}, which this host does not know, in {} \
                 telemetry frame(s); they were ignored (a newer board firmware?)",
                self.unknown_status_bits, self.unknown_status_frames
            ));
        }
        w
    }

    /// A warning when the board's telemetry period differs from the host's control
    /// period by more than 10 % (see [`rate_mismatch`]).
    pub fn rate_mismatch(&self, rate_hz: f64) -> Option<String> {
        rate_mismatch(self.board_telemetry_period_ms?, rate_hz)
    }
}

/// A warning when the board's telemetry period (ms, board clock) is not the host's
/// control period 1/`rate_hz` within 10 %: a faster board has most of its telemetry
/// ignored and its answer budget missed, a slower one leaves the host repeating commands.
pub fn rate_mismatch(board_period_ms: f64, rate_hz: f64) -> Option<String> {
    let host_ms = 1e3 / rate_hz;
    if (board_period_ms / host_ms - 1.0).abs() <= 0.1 {
        return None;
    }
    Some(format!(
        "the board sends telemetry every {board_period_ms:.2} ms ({:.1} Hz) but this host runs \
         at {rate_hz} Hz ({host_ms:.2} ms): give hil --rate {:.0} (or run board-sim with \
         --rate {rate_hz} --telemetry-every 1)",
        1e3 / board_period_ms,
        1e3 / board_period_ms
    ))
}

/// Median of the gaps (s) seen so far, in ms; `None` without any.
fn median_ms(gaps: &[f64]) -> Option<f64> {
    if gaps.is_empty() {
        return None;
    }
    let mut v = gaps.to_vec();
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2] * 1e3)
}

/// The host's per-cycle CSV log header.
pub const HOST_LOG_HEADER: &str = "host_time_s,board_time_s,telemetry_seq,telemetry_age_ms,swing_angle_rad,body_offset_m,forearm_pitch_rad,rear_pitch_rad,command_forearm_speed_rad_s,mode,stale,controlled,board_status,bad_frames,kp,ki,kd";

/// A snapshot for the status line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StatusLine {
    /// Session time (s).
    pub host_time_s: f64,
    /// Latest δ (m).
    pub body_offset_m: f64,
    /// Last command (rad/s).
    pub forearm_speed: f64,
    /// Last mode sent.
    pub mode: Mode,
    /// Whether telemetry is stale now.
    pub stale: bool,
    /// Telemetry accepted so far.
    pub telemetry_accepted: u64,
    /// Refused frames so far.
    pub bad_frames: u64,
    /// Commands sent so far.
    pub frames_sent: u64,
    /// The board's telemetry period measured so far (ms, board clock), see
    /// [`HostReport::board_telemetry_period_ms`].
    pub board_telemetry_period_ms: Option<f64>,
}

struct Link<'a> {
    transport: &'a mut dyn Transport,
    seq: u32,
    sent: u64,
    buf: [u8; MAX_ENCODED],
}

impl Link<'_> {
    fn send(&mut self, message: Message) -> Result<u32, TransportError> {
        self.seq = self.seq.wrapping_add(1);
        let n = encode(&Frame::new(self.seq, message), &mut self.buf)
            .expect("every message of the protocol fits a frame");
        self.transport.send(&self.buf[..n])?;
        self.sent += 1;
        Ok(self.seq)
    }

    fn safe_stop(&mut self) -> Result<(), TransportError> {
        // Three times, a few ms apart: a lost frame must not leave the joint running
        // (the board's watchdog is the last line behind this).
        for _ in 0..3 {
            self.send(Message::Command(Command {
                forearm_speed: 0.0,
                mode: Mode::SafeStop,
                telemetry_seq: 0,
            }))?;
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(())
    }
}

fn mode_label(m: Mode) -> &'static str {
    match m {
        Mode::Run => "run",
        Mode::Hold => "hold",
        Mode::SafeStop => "safe-stop",
    }
}

/// A number as a message shows it: huge ones in e-notation, not 40 digits.
fn shown(x: f64) -> String {
    if x.is_finite() && x.abs() >= 1e6 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Status bits this protocol defines (`Status::RUNNING` … `Status::FINISHED`).
const KNOWN_STATUS: u16 = 0xff;

/// Why a telemetry frame cannot be a measurement (`swing_angle = NaN`, …), judged on the
/// frame alone; `None`: plausible.
fn implausible(t: &Telemetry, pitch_range: Option<(f64, f64)>) -> Option<String> {
    let (swing, pitch, rear) = (
        t.swing_angle as f64,
        t.forearm_pitch as f64,
        t.rear_pitch as f64,
    );
    if !swing.is_finite() {
        return Some(format!("swing_angle = {}", shown(swing)));
    }
    if swing.abs() >= core::f64::consts::FRAC_PI_2 {
        // The box hangs below the line: |β| < 90°.
        return Some(format!(
            "swing_angle = {} rad (|β| must be below 90°)",
            shown(swing)
        ));
    }
    if !pitch.is_finite() {
        return Some(format!("forearm_pitch = {}", shown(pitch)));
    }
    if let Some((lo, hi)) = pitch_range {
        if !(lo..=hi).contains(&pitch) {
            return Some(format!(
                "forearm_pitch = {} rad, beyond the joint's range [{lo:.3}, {hi:.3}] rad",
                shown(pitch)
            ));
        }
    }
    if !rear.is_finite() {
        return Some(format!("rear_pitch = {}", shown(rear)));
    }
    if rear.abs() > core::f64::consts::PI {
        return Some(format!(
            "rear_pitch = {} rad (|θ5| must be at most π)",
            shown(rear)
        ));
    }
    // The joint is in one mode at a time.
    let modes = [
        (Status::RUNNING, "RUNNING"),
        (Status::HOLDING, "HOLDING"),
        (Status::SAFE_STOPPED, "SAFE_STOPPED"),
        (Status::WAITING_FOR_HOST, "WAITING_FOR_HOST"),
    ];
    let set: Vec<&str> = modes
        .iter()
        .filter(|(bit, _)| t.status.has(*bit))
        .map(|m| m.1)
        .collect();
    if set.len() > 1 {
        return Some(format!(
            "status {:#06x}: {} at once (the joint is in one mode)",
            t.status.0,
            set.join(" and ")
        ));
    }
    if t.status.has(Status::WATCHDOG_TRIPPED) && !t.status.has(Status::SAFE_STOPPED) {
        return Some(format!(
            "status {:#06x}: WATCHDOG_TRIPPED without SAFE_STOPPED (a tripped watchdog latches a safe-stop)",
            t.status.0
        ));
    }
    None
}

#[derive(Clone, Copy)]
struct Sample {
    seq: u32,
    telemetry: Telemetry,
    received: Instant,
}

/// Runs the host loop: hello, then control until the duration, `stop`, or a fault.
/// `body_offset_of(β, θ1)` is the upper computer's δ (the paper: l8·sin β, with l8 the
/// line–box distance at θ1). A cycle runs on each telemetry sample at least 0.75/rate
/// newer (board clock) than the last one used, and — when none comes — on the host's
/// own clock 1.5 periods after the previous cycle, so a silent board is noticed.
/// Every cycle is logged to `log` (flushed each line); `on_status` is called about
/// twice a second.
pub fn run(
    transport: &mut dyn Transport,
    controller: &mut dyn Controller,
    body_offset_of: &dyn Fn(f64, f64) -> f64,
    config: &HostConfig,
    mut log: Option<&mut dyn Write>,
    stop: &AtomicBool,
    on_status: &mut dyn FnMut(&StatusLine),
) -> Result<HostReport, HostError> {
    config.validate().map_err(HostError::Config)?;
    let period = Duration::from_secs_f64(1.0 / config.rate_hz);
    let mut link = Link {
        transport,
        seq: 0,
        sent: 0,
        buf: [0; MAX_ENCODED],
    };
    let mut decoder = FrameDecoder::new();
    let mut seqs = SeqTracker::default();
    let mut rx = [0u8; 2048];
    let mut report = HostReport {
        outcome: Outcome::Completed,
        cycles: 0,
        host_time_s: 0.0,
        frames_sent: 0,
        tx_buffer_full: 0,
        telemetry_accepted: 0,
        telemetry_out_of_range: 0,
        controller_steps: 0,
        controller_faults: 0,
        fault_reports: 0,
        board_faults: BoardFaults::default(),
        command_rejected_frames: 0,
        unknown_status_frames: 0,
        unknown_status_bits: 0,
        rx: RxCounts::default(),
        stale_events: 0,
        stale_cycles: 0,
        loop_period: TimingSummary::default(),
        loop_jitter: TimingSummary::default(),
        reaction: TimingSummary::default(),
        command_round_trip: TimingSummary::default(),
        peak_body_offset_m: 0.0,
        board_telemetry_period_ms: None,
    };
    if let Some(log) = log.as_deref_mut() {
        writeln!(log, "{HOST_LOG_HEADER}")
            .and_then(|_| log.flush())
            .map_err(HostError::Log)?;
    }

    // Hello: repeat every 100 ms until the board answers.
    let hello_start = Instant::now();
    let mut last_hello: Option<Instant> = None;
    let mut carry: Vec<u8> = Vec::new();
    let board_ready = 'hello: loop {
        if stop.load(Ordering::Relaxed) {
            report.outcome = Outcome::Interrupted;
            break 'hello false;
        }
        let now = Instant::now();
        if now - hello_start > config.hello_timeout {
            report.outcome = Outcome::NoAnswer;
            break 'hello false;
        }
        if last_hello.is_none_or(|t| now - t >= Duration::from_millis(100)) {
            link.send(Message::Hello {
                protocol_version: PROTOCOL_VERSION,
                role: Role::Host,
            })?;
            last_hello = Some(now);
        }
        let n = link.transport.recv(&mut rx, Duration::from_millis(5))?;
        for (i, &byte) in rx[..n].iter().enumerate() {
            let Some(r) = decoder.push(byte) else {
                continue;
            };
            match r {
                Ok(Frame {
                    seq,
                    message:
                        Message::Hello {
                            protocol_version,
                            role: Role::Board,
                        },
                    ..
                }) => {
                    if protocol_version != PROTOCOL_VERSION {
                        report.outcome = Outcome::VersionRefused {
                            board_version: protocol_version,
                        };
                        break 'hello false;
                    }
                    seqs.accept(seq);
                    // Telemetry may follow in the same read: keep it for the loop.
                    carry.extend_from_slice(&rx[i + 1..n]);
                    break 'hello true;
                }
                Ok(Frame {
                    message:
                        Message::Hello {
                            role: Role::Host, ..
                        },
                    ..
                }) => {
                    // No board will answer on this link: say so now, not as "no hello".
                    report.outcome = Outcome::PeerIsHost;
                    break 'hello false;
                }
                Err(DecodeError::WrongVersion(v)) => {
                    report.outcome = Outcome::VersionRefused { board_version: v };
                    break 'hello false;
                }
                _ => {}
            }
        }
        if link.transport.datagrams() {
            decoder.end_of_datagram();
        }
    };
    if !board_ready {
        report.frames_sent = link.sent;
        report.rx = RxCounts::from_stats(decoder.stats(), seqs);
        return Ok(report);
    }

    let start = Instant::now();
    let min_sample_gap = 0.75 / config.rate_hz;
    let mut latest: Option<Sample> = None;
    let mut used_board_time: Option<f64> = None;
    let mut prev_offset: Option<f64> = None;
    let mut prev_rear: Option<f64> = None;
    let mut rate_estimate = 0.0_f64;
    let mut command = 0.0_f64;
    let mut stale = false;
    let mut resume_at: Option<Instant> = None;
    let mut sent_at: std::collections::VecDeque<(u32, Instant)> = Default::default();
    let mut periods = Vec::new();
    let mut reactions = Vec::new();
    let mut round_trips = Vec::new();
    let mut last_cycle = start;
    let mut last_status = start;
    let mut cycle: u64 = 0;
    let mut body_offset = 0.0_f64;
    let mut outcome = Outcome::Completed;
    // Board-clock spacing of consecutive telemetry frames (a lost frame doubles one gap;
    // the median ignores it). The first 200 are enough to know the board's rate.
    let mut telemetry_gaps: Vec<f64> = Vec::new();
    let mut last_telemetry_time: Option<f64> = None;
    // What was refused since the last telemetry accepted (for a LinkLost's message), and
    // the decoder's and sequence tracker's counts then.
    let mut refused = Refusals::default();
    let mut bad_at_accept = decoder.stats().bad_frames();
    let mut stale_at_accept = seqs.stale;
    'run: loop {
        // 1. Wait for a sample to act on, or for the fallback tick.
        let fallback = last_cycle + period.mul_f64(1.5);
        let mut fresh: Option<Sample> = None;
        loop {
            if stop.load(Ordering::Relaxed) {
                outcome = Outcome::Interrupted;
                break 'run;
            }
            let now = Instant::now();
            if now >= fallback {
                break;
            }
            let n = if carry.is_empty() {
                link.transport
                    .recv(&mut rx, (fallback - now).min(Duration::from_millis(20)))?
            } else {
                let n = carry.len().min(rx.len());
                rx[..n].copy_from_slice(&carry[..n]);
                carry.drain(..n);
                n
            };
            let mut frames = Vec::new();
            decoder.feed(&rx[..n], |r| frames.push(r));
            if link.transport.datagrams() {
                frames.extend(decoder.end_of_datagram());
            }
            for r in frames {
                let Ok(frame) = r else { continue };
                if !seqs.accept(frame.seq) {
                    continue;
                }
                match frame.message {
                    Message::Telemetry(t) => {
                        let received = Instant::now();
                        let bt = t.board_time_us as f64 * 1e-6;
                        let mut problem = implausible(&t, config.forearm_pitch_range);
                        // The board's clock runs with the host's: it neither goes back nor
                        // jumps ahead by more than the link-lost time beyond the host's.
                        if let (None, Some(s)) = (&problem, latest) {
                            let prev = s.telemetry.board_time_us as f64 * 1e-6;
                            let host_gap = (received - s.received).as_secs_f64();
                            if bt < prev {
                                problem = Some(format!(
                                    "board_time_us went back from {} to {}",
                                    s.telemetry.board_time_us, t.board_time_us
                                ));
                            } else if bt - prev - host_gap > config.link_lost_after.as_secs_f64() {
                                problem = Some(format!(
                                    "board_time_us jumped ahead by {} s in {:.3} s of the host's time",
                                    shown(bt - prev),
                                    host_gap
                                ));
                            }
                        }
                        if let Some(p) = problem {
                            report.telemetry_out_of_range += 1;
                            refused.out_of_range += 1;
                            refused.first_out_of_range.get_or_insert(p);
                            continue;
                        }
                        report.telemetry_accepted += 1;
                        refused = Refusals::default();
                        bad_at_accept = decoder.stats().bad_frames();
                        stale_at_accept = seqs.stale;
                        if t.status.has(Status::COMMAND_REJECTED) {
                            report.command_rejected_frames += 1;
                        }
                        if t.status.0 & !KNOWN_STATUS != 0 {
                            report.unknown_status_frames += 1;
                            report.unknown_status_bits |= t.status.0 & !KNOWN_STATUS;
                        }
                        while let Some(&(s, at)) = sent_at.front() {
                            if s.wrapping_sub(t.last_command_seq) as i32 > 0 {
                                break;
                            }
                            sent_at.pop_front();
                            if s == t.last_command_seq {
                                round_trips.push((received - at).as_secs_f64());
                            }
                        }
                        let sample = Sample {
                            seq: frame.seq,
                            telemetry: t,
                            received,
                        };
                        latest = Some(sample);
                        if let Some(prev) = last_telemetry_time {
                            if bt > prev && telemetry_gaps.len() < 200 {
                                telemetry_gaps.push(bt - prev);
                            }
                        }
                        last_telemetry_time = Some(bt);
                        if used_board_time.is_none_or(|u| bt - u >= min_sample_gap) {
                            fresh = Some(sample);
                        }
                    }
                    Message::FaultReport(f) => {
                        report.fault_reports += 1;
                        refused.other_messages += 1;
                        let c = &mut report.board_faults;
                        match f.code {
                            FaultCode::VersionMismatch => c.version_mismatch += 1,
                            FaultCode::WatchdogTimeout => c.watchdog_timeout += 1,
                            FaultCode::CommandOutOfRange => {
                                c.command_out_of_range += 1;
                                c.first_refused_command.get_or_insert(f.detail);
                            }
                            FaultCode::SafetyLimit => c.safety_limit += 1,
                        }
                    }
                    _ => refused.other_messages += 1,
                }
            }
            if fresh.is_some() {
                break;
            }
        }
        let now = Instant::now();
        periods.push((now - last_cycle).as_secs_f64());
        last_cycle = if fresh.is_some() { now } else { fallback };
        let host_time = (now - start).as_secs_f64();
        if config.duration.is_some_and(|d| host_time >= d) {
            break 'run;
        }

        // 2. Age of the newest telemetry (before any: since the hello).
        let age = latest.map_or(now - start, |s| now - s.received);
        if age > config.link_lost_after {
            refused.bad_frames = decoder.stats().bad_frames() - bad_at_accept;
            refused.stale = seqs.stale - stale_at_accept;
            outcome = Outcome::LinkLost {
                silent_ms: age.as_secs_f64() * 1e3,
                refused: std::mem::take(&mut refused),
            };
            break 'run;
        }
        let was_stale = stale;
        stale = age > config.stale_after;
        if stale && !was_stale {
            report.stale_events += 1;
        }
        let resuming = was_stale && !stale;
        if resuming {
            resume_at = Some(now);
        }

        // 3. Safety, then control on a fresh sample.
        if let Some(s) = latest {
            let t = s.telemetry;
            if t.status.has(Status::FINISHED) {
                outcome = Outcome::BoardFinished {
                    board_time_s: t.board_time_us as f64 * 1e-6,
                };
                break 'run;
            }
            if t.status.has(Status::SAFE_STOPPED) {
                outcome = Outcome::BoardSafeStopped {
                    watchdog: t.status.has(Status::WATCHDOG_TRIPPED),
                };
                break 'run;
            }
            let swing = t.swing_angle as f64;
            body_offset = body_offset_of(swing, t.forearm_pitch as f64);
            report.peak_body_offset_m = report.peak_body_offset_m.max(body_offset.abs());
            if swing.abs() > config.max_swing_angle {
                outcome = Outcome::SafetyStop {
                    reason: format!(
                        "swing angle {:.2}° beyond the limit {:.2}°",
                        swing.to_degrees(),
                        config.max_swing_angle.to_degrees()
                    ),
                };
                break 'run;
            }
            if !body_offset.is_finite() || body_offset.abs() > config.max_body_offset {
                outcome = Outcome::SafetyStop {
                    reason: format!(
                        "body offset {:.1} mm beyond the limit {:.1} mm",
                        body_offset * 1e3,
                        config.max_body_offset * 1e3
                    ),
                };
                break 'run;
            }
        }
        if let (Some(s), false) = (fresh, stale) {
            let t = s.telemetry;
            let board_time = t.board_time_us as f64 * 1e-6;
            let rear = t.rear_pitch as f64;
            let gap = used_board_time.map_or(0.0, |u| board_time - u);
            // After a hold the controller continues as if no time had passed (its state
            // was frozen); otherwise dt is the board-clock time between samples.
            let dt = if gap <= 0.0 || resuming {
                1.0 / config.rate_hz
            } else {
                gap
            };
            // δ rate: the simulator's sensing chain, a filtered difference quotient.
            let (rate, rear_rate) = match (prev_offset, prev_rear) {
                (Some(d), Some(r)) if gap > 0.0 => {
                    let raw = (body_offset - d) / gap;
                    let a = gap / (config.rate_filter_time + gap);
                    rate_estimate += a * (raw - rate_estimate);
                    (rate_estimate, (rear - r) / gap)
                }
                _ => (0.0, 0.0),
            };
            let m = Measurement {
                time: board_time,
                dt,
                body_offset,
                body_offset_rate: rate,
                forearm_pitch: t.forearm_pitch as f64,
                rear_pitch: Some((rear, rear_rate)),
            };
            let c = controller.step(&m);
            report.controller_steps += 1;
            command = if c.forearm_speed.is_finite() {
                c.forearm_speed
            } else {
                0.0
            };
            if c.fault.is_some() || !c.forearm_speed.is_finite() {
                report.controller_faults += 1;
            }
            prev_offset = Some(body_offset);
            prev_rear = Some(rear);
            used_board_time = Some(board_time);
        }
        let mut mode = if stale || latest.is_none() {
            Mode::Hold
        } else {
            Mode::Run
        };
        if stale {
            report.stale_cycles += 1;
        }
        let mut out = if mode == Mode::Run { command } else { 0.0 };
        if let Some(r) = resume_at {
            let k = (now - r).as_secs_f64() / config.resume_ramp.as_secs_f64().max(1e-9);
            if k < 1.0 {
                out *= k.max(0.0);
            } else {
                resume_at = None;
            }
        }
        if !out.is_finite() {
            out = 0.0;
            mode = Mode::Hold;
        }

        // 4. Out: the command answers the sample it was computed from.
        let answers = fresh.or(latest).map_or(0, |s| s.seq);
        let seq = link.send(Message::Command(Command {
            forearm_speed: out as f32,
            mode,
            telemetry_seq: answers,
        }))?;
        let sent = Instant::now();
        if let Some(s) = fresh {
            reactions.push((sent - s.received).as_secs_f64());
        }
        sent_at.push_back((seq, sent));
        if sent_at.len() > 4096 {
            sent_at.pop_front();
        }
        cycle += 1;
        report.cycles = cycle;
        report.host_time_s = host_time;

        let bad = decoder.stats().bad_frames();
        if let Some(log) = log.as_deref_mut() {
            let (bt, sq, agems, sw, p1, p5, st) = match latest {
                Some(s) => (
                    format!("{:.6}", s.telemetry.board_time_us as f64 * 1e-6),
                    s.seq.to_string(),
                    format!("{:.3}", (now - s.received).as_secs_f64() * 1e3),
                    format!("{:.9}", s.telemetry.swing_angle),
                    format!("{:.9}", s.telemetry.forearm_pitch),
                    format!("{:.9}", s.telemetry.rear_pitch),
                    s.telemetry.status.0.to_string(),
                ),
                None => Default::default(),
            };
            // The gains of the controller's last step (a fuzzy PID's scheduled ones).
            let (kp, ki, kd) = match controller.gains_in_use() {
                Some(g) => (
                    format!("{:.9e}", g.kp),
                    format!("{:.9e}", g.ki),
                    format!("{:.9e}", g.kd),
                ),
                None => Default::default(),
            };
            writeln!(
                log,
                "{host_time:.6},{bt},{sq},{agems},{sw},{body_offset:.9},{p1},{p5},{out:.6},{},{},{},{st},{bad},{kp},{ki},{kd}",
                mode_label(mode),
                stale as u8,
                fresh.is_some() as u8,
            )
            .and_then(|_| log.flush())
            .map_err(HostError::Log)?;
        }
        if now - last_status >= Duration::from_millis(500) {
            last_status = now;
            on_status(&StatusLine {
                host_time_s: host_time,
                body_offset_m: body_offset,
                forearm_speed: out,
                mode,
                stale,
                telemetry_accepted: report.telemetry_accepted,
                bad_frames: bad,
                frames_sent: link.sent,
                board_telemetry_period_ms: median_ms(&telemetry_gaps),
            });
        }
    }
    let stopped = link.safe_stop();
    // A finished board may already have closed its end (a pty then refuses writes);
    // it holds the joint by itself, so a failed goodbye is no error.
    if !matches!(outcome, Outcome::BoardFinished { .. }) {
        stopped?;
    }
    report.board_telemetry_period_ms = median_ms(&telemetry_gaps);
    report.outcome = outcome;
    report.frames_sent = link.sent;
    report.tx_buffer_full = link.transport.tx_dropped();
    report.rx = RxCounts::from_stats(decoder.stats(), seqs);
    report.loop_period = TimingSummary::from_seconds(&periods);
    let nominal = 1.0 / config.rate_hz;
    let jitter: Vec<f64> = periods.iter().map(|p| (p - nominal).abs()).collect();
    report.loop_jitter = TimingSummary::from_seconds(&jitter);
    report.reaction = TimingSummary::from_seconds(&reactions);
    report.command_round_trip = TimingSummary::from_seconds(&round_trips);
    Ok(report)
}

/// Why the host loop could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// A setting is out of range.
    #[error("host configuration: {0}")]
    Config(String),
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The log could not be written.
    #[error("host log: {0}")]
    Log(std::io::Error),
}
