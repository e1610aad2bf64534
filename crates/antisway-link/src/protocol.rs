//! The messages exchanged between the upper computer (host) and the control board.
//!
//! Every frame carries the protocol version as its first byte, so that a peer speaking
//! another version is recognised as such (and refused) instead of being taken for noise.
//! Angles travel as `f32`: far finer than any angle sensor (6e-8 relative) and it keeps
//! a telemetry frame under 40 bytes, which matters on a real serial line.

use serde::{Deserialize, Serialize};

/// The version of this protocol. Bump it whenever the encoding of any message changes.
pub const PROTOCOL_VERSION: u8 = 1;

/// Who sent a [`Message::Hello`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Role {
    /// The upper computer, which runs the controller.
    Host,
    /// The control board, which reads the angle sensor and drives the forearm pitch joint.
    Board,
}

/// What the board is asked to do with the forearm pitch joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Follow the commanded speed.
    Run,
    /// Hold the joint where it is (speed 0); the next `Run` command resumes.
    Hold,
    /// Hold the joint and latch: the board ignores `Run` until the host says `Hello` again.
    SafeStop,
}

/// Joint status and fault bits reported in every telemetry frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Status(pub u16);

impl Status {
    /// The joint follows a `Run` command.
    pub const RUNNING: u16 = 1 << 0;
    /// The joint is held on a `Hold` command.
    pub const HOLDING: u16 = 1 << 1;
    /// The joint is held and latched (safe-stop by command or by the board's watchdog).
    pub const SAFE_STOPPED: u16 = 1 << 2;
    /// The board's watchdog fired: no valid command arrived within its timeout.
    pub const WATCHDOG_TRIPPED: u16 = 1 << 3;
    /// The forearm pitch joint sits at one of its angle limits.
    pub const AT_ANGLE_LIMIT: u16 = 1 << 4;
    /// The commanded speed exceeded the joint's limit and was refused.
    pub const COMMAND_REJECTED: u16 = 1 << 5;
    /// The board has not yet received a host `Hello`.
    pub const WAITING_FOR_HOST: u16 = 1 << 6;
    /// The board's run has ended normally (its plan or duration is done): the joint is
    /// held and the board leaves the session. Sent in the board's last telemetry frames,
    /// so the host can end with "board finished" instead of waiting for silence.
    pub const FINISHED: u16 = 1 << 7;

    /// Whether all the bits of `bit` are set.
    pub fn has(self, bit: u16) -> bool {
        self.0 & bit == bit
    }
}

/// Board → host, at the board's telemetry rate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// The board's clock when the sensors were read (µs since the board started).
    pub board_time_us: u64,
    /// Swing angle β as measured by the angle sensor (rad).
    pub swing_angle: f32,
    /// Forearm pitch θ1 as measured by the joint encoder (rad).
    pub forearm_pitch: f32,
    /// Rear-arm pitch θ5 as measured by the joint encoder (rad).
    pub rear_pitch: f32,
    /// Joint status and fault bits, see [`Status`].
    pub status: Status,
    /// Sequence number of the last command the board accepted (0: none yet).
    pub last_command_seq: u32,
}

/// Host → board, once per host control cycle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Forearm pitch-joint speed ω (rad/s); ignored unless `mode` is `Run`.
    pub forearm_speed: f32,
    /// What the joint should do.
    pub mode: Mode,
    /// Sequence number of the telemetry frame this command answers (for latency figures).
    pub telemetry_seq: u32,
}

/// Why a [`Message::FaultReport`] was sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultCode {
    /// The peer speaks another protocol version; `detail` is the version received.
    VersionMismatch,
    /// The board's watchdog fired; `detail` is the time since the last valid command (ms).
    WatchdogTimeout,
    /// A command's speed was not finite or beyond the joint limit; `detail` is its sequence number.
    CommandOutOfRange,
    /// The host's safety monitor tripped; `detail` is unused.
    SafetyLimit,
}

/// Either side, to say something went wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FaultReport {
    /// What went wrong.
    pub code: FaultCode,
    /// A number that goes with the code (see [`FaultCode`]).
    pub detail: u32,
}

impl From<&antisway_control::Measurement> for ControllerInput {
    fn from(m: &antisway_control::Measurement) -> Self {
        ControllerInput {
            time: m.time,
            dt: m.dt,
            body_offset: m.body_offset,
            body_offset_rate: m.body_offset_rate,
            forearm_pitch: m.forearm_pitch,
            rear_pitch: m.rear_pitch,
        }
    }
}

impl From<&ControllerInput> for antisway_control::Measurement {
    fn from(m: &ControllerInput) -> Self {
        antisway_control::Measurement {
            time: m.time,
            dt: m.dt,
            body_offset: m.body_offset,
            body_offset_rate: m.body_offset_rate,
            forearm_pitch: m.forearm_pitch,
            rear_pitch: m.rear_pitch,
        }
    }
}

/// Host → board in a processor-in-the-loop run (`antisway pil`): the measurement of one
/// control instant for a controller that runs on the board, in full precision (so that the
/// board's controller sees the simulator's very bits). The fields of
/// `antisway_control::Measurement`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerInput {
    /// s.
    pub time: f64,
    /// Sample period (s).
    pub dt: f64,
    /// δ (m) and its rate (m/s).
    pub body_offset: f64,
    pub body_offset_rate: f64,
    /// θ1 (rad).
    pub forearm_pitch: f64,
    /// θ5 (rad) and θ̇5 (rad/s) of the plan, if known.
    pub rear_pitch: Option<(f64, f64)>,
}

/// Board → host: what the board's controller commands for a [`ControllerInput`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerOutput {
    /// ω (rad/s).
    pub forearm_speed: f64,
    /// `antisway_control::Fault::code` of the step's fault (0: none).
    pub fault: u8,
    /// Sequence number of the input this answers.
    pub input_seq: u32,
}

/// One message of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Message {
    /// Opens a session; the board answers with its own `Hello`.
    Hello {
        /// The sender's protocol version (also in every frame's header).
        protocol_version: u8,
        /// Who is speaking.
        role: Role,
    },
    /// Board → host measurements.
    Telemetry(Telemetry),
    /// Host → board joint command.
    Command(Command),
    /// "Still here" from a side that has nothing else to send (µs on the sender's clock).
    Heartbeat {
        /// The sender's clock (µs since it started).
        time_us: u64,
    },
    /// Something went wrong.
    FaultReport(FaultReport),
    /// Host → board: a controller's measurement (processor in the loop).
    ControllerInput(ControllerInput),
    /// Board → host: the board's controller's command (processor in the loop).
    ControllerOutput(ControllerOutput),
}

/// What goes on the wire: the version, a per-direction sequence number and one message.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// The sender's protocol version; must be the first field (see the module docs).
    pub version: u8,
    /// Counts up by one per frame sent in this direction, starting at 1.
    pub seq: u32,
    /// The message.
    pub message: Message,
}

impl Frame {
    /// A frame of this protocol version.
    pub fn new(seq: u32, message: Message) -> Self {
        Frame {
            version: PROTOCOL_VERSION,
            seq,
            message,
        }
    }
}
