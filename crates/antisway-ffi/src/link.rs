//! The board's side of the host ↔ board link (`antisway-link`, docs/protocol.md) for C
//! firmware: frames a board sends to `antisway hil` and the frames it receives, encoded and
//! decoded by the same codec the host runs (postcard, CRC-32, COBS).

use core::ffi::c_char;

use antisway_control::{Fault, Measurement};
use antisway_link::{
    codec::MAX_ENCODED, decode, encode, Command, ControllerOutput, DecodeError, FaultCode,
    FaultReport, Frame, Message, Mode, Role, Status, Telemetry,
};

use crate::{AntiswayCommand, AntiswayMeasurement};

/// `antisway_telemetry`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AntiswayTelemetry {
    pub board_time_us: u64,
    pub swing_angle: f32,
    pub forearm_pitch: f32,
    pub rear_pitch: f32,
    pub status: u16,
    pub last_command_seq: u32,
}

/// `antisway_link_message`: one decoded frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AntiswayLinkMessage {
    /// `ANTISWAY_LINK_*`: 1 hello, 2 telemetry, 3 command, 4 heartbeat, 5 fault report,
    /// 6 controller input, 7 controller output.
    pub kind: i32,
    pub seq: u32,
    /// Hello: the sender's protocol version and role (0 host, 1 board).
    pub hello_version: u8,
    pub hello_role: i32,
    /// Command: ω (rad/s), mode (0 run, 1 hold, 2 safe-stop), the telemetry it answers.
    pub command_speed: f32,
    pub command_mode: i32,
    pub command_telemetry_seq: u32,
    /// Telemetry (a host does not send it; decoded all the same).
    pub telemetry_board_time_us: u64,
    pub telemetry_swing_angle: f32,
    pub telemetry_forearm_pitch: f32,
    pub telemetry_rear_pitch: f32,
    pub telemetry_status: u16,
    pub telemetry_last_command_seq: u32,
    /// Heartbeat: the sender's clock (µs).
    pub heartbeat_time_us: u64,
    /// Fault report: code (0 version mismatch, 1 watchdog, 2 command out of range, 3 safety
    /// limit) and detail.
    pub fault_code: i32,
    pub fault_detail: u32,
    /// Controller input (processor in the loop, `antisway pil`): the measurement to step the
    /// board's controller with.
    pub input: AntiswayMeasurement,
    /// Controller output (a host decodes it): ω (rad/s), the fault code, the input it answers.
    pub output_speed: f64,
    pub output_fault: i32,
    pub output_input_seq: u32,
}

/// `antisway_link_message.kind`: which message a decoded frame holds (`ANTISWAY_LINK_*`).
pub const LINK_HELLO: i32 = 1;
pub const LINK_TELEMETRY: i32 = 2;
pub const LINK_COMMAND: i32 = 3;
pub const LINK_HEARTBEAT: i32 = 4;
pub const LINK_FAULT_REPORT: i32 = 5;
pub const LINK_CONTROLLER_INPUT: i32 = 6;
pub const LINK_CONTROLLER_OUTPUT: i32 = 7;

/// Errors of the link functions (negative return values).
pub const LINK_BUFFER_TOO_SMALL: i32 = -1;
pub const LINK_BAD_ARGUMENT: i32 = -2;
pub const LINK_OVERSIZE: i32 = -3;
pub const LINK_BAD_COBS: i32 = -4;
pub const LINK_BAD_CRC: i32 = -5;
pub const LINK_WRONG_VERSION: i32 = -6;
pub const LINK_MALFORMED: i32 = -7;
pub const LINK_EMPTY: i32 = -8;

/// Encodes `message` as frame `seq` into `out` (whole frame, its terminating 0 included):
/// the bytes written, or a negative `LINK_*` error.
fn encode_into(seq: u32, message: Message, out: *mut u8, out_len: usize) -> i32 {
    if out.is_null() {
        return LINK_BAD_ARGUMENT;
    }
    if out_len < MAX_ENCODED {
        return LINK_BUFFER_TOO_SMALL;
    }
    // SAFETY: the caller gives `out_len` writable bytes at `out` (see the header).
    let buf = unsafe { core::slice::from_raw_parts_mut(out, out_len) };
    match encode(&Frame::new(seq, message), buf) {
        Ok(n) => n as i32,
        Err(_) => LINK_BUFFER_TOO_SMALL,
    }
}

/// The longest encoded frame (bytes, its terminating 0 included): a buffer of this size
/// takes any frame.
#[no_mangle]
pub extern "C" fn antisway_link_max_frame() -> usize {
    MAX_ENCODED
}

/// See include/antisway.h.
///
/// # Safety
/// `telemetry` is NULL or valid; `out` is NULL or has `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn antisway_link_encode_telemetry(
    seq: u32,
    telemetry: *const AntiswayTelemetry,
    out: *mut u8,
    out_len: usize,
) -> i32 {
    let Some(t) = telemetry.as_ref() else {
        return LINK_BAD_ARGUMENT;
    };
    let m = Message::Telemetry(Telemetry {
        board_time_us: t.board_time_us,
        swing_angle: t.swing_angle,
        forearm_pitch: t.forearm_pitch,
        rear_pitch: t.rear_pitch,
        status: Status(t.status),
        last_command_seq: t.last_command_seq,
    });
    encode_into(seq, m, out, out_len)
}

/// See include/antisway.h.
///
/// # Safety
/// `out` is NULL or has `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn antisway_link_encode_hello(seq: u32, out: *mut u8, out_len: usize) -> i32 {
    let m = Message::Hello {
        protocol_version: antisway_link::PROTOCOL_VERSION,
        role: Role::Board,
    };
    encode_into(seq, m, out, out_len)
}

/// See include/antisway.h.
///
/// # Safety
/// `command` is NULL or valid; `out` is NULL or has `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn antisway_link_encode_controller_output(
    seq: u32,
    command: *const AntiswayCommand,
    input_seq: u32,
    out: *mut u8,
    out_len: usize,
) -> i32 {
    let Some(c) = command.as_ref() else {
        return LINK_BAD_ARGUMENT;
    };
    let Ok(fault) = u8::try_from(c.fault) else {
        return LINK_BAD_ARGUMENT;
    };
    if Fault::from_code(fault).is_err() {
        return LINK_BAD_ARGUMENT;
    }
    let m = Message::ControllerOutput(ControllerOutput {
        forearm_speed: c.forearm_speed,
        fault,
        input_seq,
    });
    encode_into(seq, m, out, out_len)
}

/// See include/antisway.h.
///
/// # Safety
/// `out` is NULL or has `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn antisway_link_encode_heartbeat(
    seq: u32,
    time_us: u64,
    out: *mut u8,
    out_len: usize,
) -> i32 {
    encode_into(seq, Message::Heartbeat { time_us }, out, out_len)
}

/// See include/antisway.h.
///
/// # Safety
/// `out` is NULL or has `out_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn antisway_link_encode_fault(
    seq: u32,
    code: i32,
    detail: u32,
    out: *mut u8,
    out_len: usize,
) -> i32 {
    let code = match code {
        0 => FaultCode::VersionMismatch,
        1 => FaultCode::WatchdogTimeout,
        2 => FaultCode::CommandOutOfRange,
        3 => FaultCode::SafetyLimit,
        _ => return LINK_BAD_ARGUMENT,
    };
    encode_into(
        seq,
        Message::FaultReport(FaultReport { code, detail }),
        out,
        out_len,
    )
}

/// See include/antisway.h.
///
/// # Safety
/// `frame` is NULL or has `len` readable bytes; `out` is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn antisway_link_decode(
    frame: *const u8,
    len: usize,
    out: *mut AntiswayLinkMessage,
) -> i32 {
    if frame.is_null() || out.is_null() {
        return LINK_BAD_ARGUMENT;
    }
    let bytes = core::slice::from_raw_parts(frame, len);
    // A frame given with its terminating 0 is taken as well.
    let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
    let f = match decode(bytes) {
        Ok(f) => f,
        Err(e) => {
            return match e {
                DecodeError::Oversize => LINK_OVERSIZE,
                DecodeError::Cobs => LINK_BAD_COBS,
                DecodeError::Crc => LINK_BAD_CRC,
                DecodeError::WrongVersion(_) => LINK_WRONG_VERSION,
                DecodeError::Malformed => LINK_MALFORMED,
                DecodeError::Empty => LINK_EMPTY,
            }
        }
    };
    let mut m = AntiswayLinkMessage {
        seq: f.seq,
        ..Default::default()
    };
    match f.message {
        Message::Hello {
            protocol_version,
            role,
        } => {
            m.kind = LINK_HELLO;
            m.hello_version = protocol_version;
            m.hello_role = match role {
                Role::Host => 0,
                Role::Board => 1,
            };
        }
        Message::Telemetry(t) => {
            m.kind = LINK_TELEMETRY;
            m.telemetry_board_time_us = t.board_time_us;
            m.telemetry_swing_angle = t.swing_angle;
            m.telemetry_forearm_pitch = t.forearm_pitch;
            m.telemetry_rear_pitch = t.rear_pitch;
            m.telemetry_status = t.status.0;
            m.telemetry_last_command_seq = t.last_command_seq;
        }
        Message::Command(Command {
            forearm_speed,
            mode,
            telemetry_seq,
        }) => {
            m.kind = LINK_COMMAND;
            m.command_speed = forearm_speed;
            m.command_mode = match mode {
                Mode::Run => 0,
                Mode::Hold => 1,
                Mode::SafeStop => 2,
            };
            m.command_telemetry_seq = telemetry_seq;
        }
        Message::ControllerInput(input) => {
            m.kind = LINK_CONTROLLER_INPUT;
            m.input = AntiswayMeasurement::from(&Measurement::from(&input));
        }
        Message::ControllerOutput(out) => {
            m.kind = LINK_CONTROLLER_OUTPUT;
            m.output_speed = out.forearm_speed;
            m.output_fault = i32::from(out.fault);
            m.output_input_seq = out.input_seq;
        }
        Message::Heartbeat { time_us } => {
            m.kind = LINK_HEARTBEAT;
            m.heartbeat_time_us = time_us;
        }
        Message::FaultReport(FaultReport { code, detail }) => {
            m.kind = LINK_FAULT_REPORT;
            m.fault_code = match code {
                FaultCode::VersionMismatch => 0,
                FaultCode::WatchdogTimeout => 1,
                FaultCode::CommandOutOfRange => 2,
                FaultCode::SafetyLimit => 3,
            };
            m.fault_detail = detail;
        }
    }
    *out = m;
    0
}

/// A NUL-terminated description of a `LINK_*` error (a static string).
#[no_mangle]
pub extern "C" fn antisway_link_error(code: i32) -> *const c_char {
    let s: &'static str = match code {
        LINK_BUFFER_TOO_SMALL => "output buffer shorter than antisway_link_max_frame() bytes\0",
        LINK_BAD_ARGUMENT => "a NULL pointer or an unknown code\0",
        LINK_OVERSIZE => "frame longer than antisway_link_max_frame() bytes\0",
        LINK_BAD_COBS => "bad COBS encoding\0",
        LINK_BAD_CRC => "CRC mismatch\0",
        LINK_WRONG_VERSION => "the peer speaks another protocol version\0",
        LINK_MALFORMED => "malformed frame contents\0",
        LINK_EMPTY => "empty frame: idle fill between two 0s, not a frame (skip it)\0",
        0 => "no error\0",
        _ => "not an ANTISWAY_LINK_* code\0",
    };
    s.as_ptr() as *const c_char
}
