//! Processor in the loop, the host's side (`antisway pil`): the controller runs on the board
//! and the simulator on the host. [`BoardController`] is an `antisway_control::Controller`
//! whose step sends the measurement to the board (`ControllerInput`) and waits for the board's
//! command (`ControllerOutput`), so the simulator's own run loop drives the crossing in
//! lockstep: every control instant waits for the board, and the run is the one the board's
//! controller makes (no timing enters it). A board that does not answer in time ends the
//! exchange: the rest of the run holds the joint, and [`BoardController::error`] says why;
//! so does a command that is not a number. A command beyond the joint's speed limit
//! ([`BoardController::with_speed_limit`]) is refused as a board refuses one from a host —
//! never clamped and applied: the joint keeps the previous command, and the refusal is
//! counted ([`PilStats::refused_outputs`]).

use std::time::{Duration, Instant};

use antisway_control::{Command, Controller, Fault, Measurement};

use crate::codec::{encode, FrameDecoder, MAX_ENCODED};
use crate::protocol::{ControllerInput, Frame, Message, Mode, Role, PROTOCOL_VERSION};
use crate::stats::TimingSummary;
use crate::transport::{Transport, TransportError};

/// Why a processor-in-the-loop exchange failed.
#[derive(Debug, thiserror::Error)]
pub enum PilError {
    /// The board did not answer within the timeout.
    #[error("the board did not answer {what} within {timeout_ms} ms")]
    Timeout {
        /// What was waited for.
        what: String,
        /// The timeout (ms).
        timeout_ms: u64,
    },
    /// The board answered with a fault code no controller fault has.
    #[error(
        "the board answered input {seq} with fault code {code}, which no controller fault has"
    )]
    UnknownFault {
        /// The input's sequence number.
        seq: u32,
        /// The code received.
        code: u8,
    },
    /// The board's controller commanded a speed that is not a number (NaN or infinite).
    #[error(
        "the board answered input {seq} (t = {time} s) with the forearm speed {value} rad/s, \
         which is not a number a joint can follow: its controller is broken"
    )]
    NonFiniteOutput {
        /// The input's sequence number.
        seq: u32,
        /// The input's control instant (s).
        time: f64,
        /// The speed received.
        value: f64,
    },
    /// The other end said hello as a host: the link does not reach a board.
    #[error("{}", crate::PEER_IS_HOST)]
    PeerIsHost,
    /// A setting is out of range.
    #[error("{0}")]
    Config(String),
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
}

/// A command of the board's controller beyond the joint's speed limit, refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefusedOutput {
    /// The input it answered.
    pub input_seq: u32,
    /// The input's control instant (s).
    pub time: f64,
    /// The speed commanded (rad/s).
    pub forearm_speed: f64,
}

/// What the exchange saw.
#[derive(Clone, Debug, Default)]
pub struct PilStats {
    /// Inputs sent and answered.
    pub steps: u64,
    /// Frames refused by the decoder (CRC, COBS, version, contents).
    pub bad_frames: u64,
    /// Valid frames that were not the awaited answer (an old answer, another message).
    pub stray_frames: u64,
    /// Frames sent again because their answer had not come within the retry interval.
    pub retransmissions: u64,
    /// Round trips (s): input sent → its output decoded.
    pub round_trips: Vec<f64>,
    /// Commands beyond the speed limit, refused (the joint kept the previous command).
    pub refused_outputs: u64,
    /// The first of those.
    pub first_refused: Option<RefusedOutput>,
}

impl PilStats {
    /// Percentiles of the round trips.
    pub fn round_trip(&self) -> TimingSummary {
        TimingSummary::from_seconds(&self.round_trips)
    }
}

/// The board's controller, stepped over the link.
pub struct BoardController {
    transport: Box<dyn Transport>,
    decoder: FrameDecoder,
    seq: u32,
    timeout: Duration,
    retry: Duration,
    /// The last frame sent, as sent, for sending it again.
    last: ([u8; MAX_ENCODED], usize),
    stats: PilStats,
    error: Option<PilError>,
    /// Largest |ω| the joint takes (rad/s); `None`: any finite ω.
    max_speed: Option<f64>,
    /// The last command applied (rad/s): what the joint keeps when one is refused.
    applied: f64,
}

/// How long a frame waits for its answer before it is sent again, unless
/// [`BoardController::connect_with_retry`] says otherwise.
pub const DEFAULT_RETRY: Duration = Duration::from_millis(100);

impl BoardController {
    /// Opens a session with the board on `transport`: sends the host's `Hello` (which resets
    /// the board's controller) and waits up to `timeout` for the board's. Each later step
    /// waits up to `timeout` for its answer, sending its input again every
    /// [`DEFAULT_RETRY`] meanwhile.
    pub fn connect(transport: Box<dyn Transport>, timeout: Duration) -> Result<Self, PilError> {
        Self::connect_with_retry(transport, timeout, DEFAULT_RETRY)
    }

    /// [`BoardController::connect`], sending an unanswered frame again every `retry`. A frame
    /// lost or damaged on the line (the CRC refuses it) is then sent again with its own
    /// sequence number, and a board that has already stepped that input answers it again
    /// from its last answer without stepping: the run stays the board controller's, bit for
    /// bit (docs/protocol.md).
    pub fn connect_with_retry(
        transport: Box<dyn Transport>,
        timeout: Duration,
        retry: Duration,
    ) -> Result<Self, PilError> {
        if timeout.is_zero() {
            return Err(PilError::Config(
                "timeout 0 ms: the board needs a positive time to answer".into(),
            ));
        }
        if retry.is_zero() {
            return Err(PilError::Config(
                "retry interval 0 ms: must be positive (shorter than the timeout)".into(),
            ));
        }
        let mut b = BoardController {
            transport,
            decoder: FrameDecoder::new(),
            seq: 0,
            timeout,
            retry,
            last: ([0; MAX_ENCODED], 0),
            stats: PilStats::default(),
            error: None,
            max_speed: None,
            applied: 0.0,
        };
        b.hello()?;
        Ok(b)
    }

    /// Refuses the board's commands beyond ±`max_speed` (rad/s), the joint's limit, as a
    /// board refuses such a command from a host (docs/protocol.md): not clamped, not applied
    /// — the joint keeps the previous command — and counted in [`PilStats`].
    pub fn with_speed_limit(mut self, max_speed: f64) -> Self {
        self.max_speed = Some(max_speed);
        self
    }

    /// What the exchange saw so far.
    pub fn stats(&self) -> &PilStats {
        &self.stats
    }

    /// Why the exchange stopped, if it did.
    pub fn error(&self) -> Option<&PilError> {
        self.error.as_ref()
    }

    /// Ends the session: a `SafeStop` command, after which the board stops.
    pub fn finish(&mut self) -> Result<(), PilError> {
        let m = Message::Command(crate::protocol::Command {
            forearm_speed: 0.0,
            mode: Mode::SafeStop,
            telemetry_seq: 0,
        });
        self.send(m)
    }

    fn send(&mut self, message: Message) -> Result<(), PilError> {
        self.seq += 1;
        let (buf, n) = &mut self.last;
        *n = encode(&Frame::new(self.seq, message), buf)
            .expect("every message fits a frame (codec tests)");
        self.transport.send(&buf[..*n])?;
        Ok(())
    }

    /// Waits for the first frame that `accept` takes, up to the timeout, sending the last
    /// frame again every retry interval.
    fn wait<T>(
        &mut self,
        what: impl Fn() -> String,
        mut accept: impl FnMut(&Frame) -> Option<T>,
    ) -> Result<T, PilError> {
        let deadline = Instant::now() + self.timeout;
        let mut resend = Instant::now() + self.retry;
        let mut buf = [0u8; 256];
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Err(PilError::Timeout {
                    what: what(),
                    timeout_ms: self.timeout.as_millis() as u64,
                });
            }
            if now >= resend {
                let (last, n) = &self.last;
                self.transport.send(&last[..*n])?;
                self.stats.retransmissions += 1;
                resend = now + self.retry;
            }
            let n = self.transport.recv(&mut buf, deadline.min(resend) - now)?;
            for &byte in &buf[..n] {
                match self.decoder.push(byte) {
                    None => {}
                    Some(Err(_)) => self.stats.bad_frames += 1,
                    // Waiting on for a board would end in a timeout that blames the board.
                    Some(Ok(Frame {
                        message:
                            Message::Hello {
                                role: Role::Host, ..
                            },
                        ..
                    })) => return Err(PilError::PeerIsHost),
                    Some(Ok(frame)) => match accept(&frame) {
                        Some(t) => return Ok(t),
                        None => self.stats.stray_frames += 1,
                    },
                }
            }
            if self.transport.datagrams() && self.decoder.end_of_datagram().is_some() {
                self.stats.bad_frames += 1;
            }
        }
    }

    fn hello(&mut self) -> Result<(), PilError> {
        self.applied = 0.0;
        self.send(Message::Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Host,
        })?;
        self.wait(
            || "the host's hello".to_string(),
            |f| {
                matches!(
                    f.message,
                    Message::Hello {
                        role: Role::Board,
                        ..
                    }
                )
                .then_some(())
            },
        )
    }

    fn exchange(&mut self, m: &Measurement) -> Result<Command, PilError> {
        let sent = Instant::now();
        self.send(Message::ControllerInput(ControllerInput::from(m)))?;
        let seq = self.seq;
        let out = self.wait(
            || format!("input {seq} (t = {} s)", m.time),
            |f| match f.message {
                Message::ControllerOutput(o) if o.input_seq == seq => Some(o),
                _ => None,
            },
        )?;
        self.stats.round_trips.push(sent.elapsed().as_secs_f64());
        self.stats.steps += 1;
        let fault =
            Fault::from_code(out.fault).map_err(|code| PilError::UnknownFault { seq, code })?;
        let w = out.forearm_speed;
        if !w.is_finite() {
            return Err(PilError::NonFiniteOutput {
                seq,
                time: m.time,
                value: w,
            });
        }
        if self.max_speed.is_some_and(|max| w.abs() > max) {
            self.stats.refused_outputs += 1;
            self.stats.first_refused.get_or_insert(RefusedOutput {
                input_seq: seq,
                time: m.time,
                forearm_speed: w,
            });
            return Ok(Command {
                forearm_speed: self.applied,
                fault,
            });
        }
        self.applied = w;
        Ok(Command {
            forearm_speed: w,
            fault,
        })
    }
}

impl Controller for BoardController {
    fn step(&mut self, m: &Measurement) -> Command {
        if self.error.is_none() {
            match self.exchange(m) {
                Ok(c) => return c,
                Err(e) => self.error = Some(e),
            }
        }
        // The exchange has failed: hold the joint for the rest of the run (reported).
        Command {
            forearm_speed: 0.0,
            fault: None,
        }
    }

    fn reset(&mut self) {
        // A new run: a new session, which resets the board's controller.
        if self.error.is_none() && self.stats.steps > 0 {
            if let Err(e) = self.hello() {
                self.error = Some(e);
            }
        }
    }
}
