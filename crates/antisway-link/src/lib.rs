//! The link between the upper computer (host) and the robot's control board, as on the
//! paper's prototype (section 5.3, Fig. 14): the board reads the angle sensor and drives
//! the forearm pitch joint; the host turns β into the body offset δ, runs the controller
//! and sends the joint speed back.
//!
//! - [`protocol`]: the messages (hello with protocol version, telemetry, command,
//!   heartbeat, fault report) and their sequence numbers.
//! - [`codec`]: postcard encoding, CRC-32 and COBS framing, and a streaming decoder that
//!   resynchronises after garbage and counts what it refuses. `no_std`, no allocation:
//!   the same code can run on the board's microcontroller.
//! - With the `std` feature (default): [`transport`] (serial port, UDP) and the two loops
//!   that `antisway board-sim` and `antisway hil` run — [`board`] (an emulated board
//!   with its watchdog and fault injection, around any [`board::Plant`]) and [`host`]
//!   (the fixed-rate upper-computer loop around any `antisway_control::Controller`), and
//!   [`pil`]: a controller that runs on the board, stepped in lockstep by the simulator.
//!
//! The wire format is documented in `docs/protocol.md`.
#![cfg_attr(not(feature = "std"), no_std)]

pub mod codec;
pub mod protocol;

#[cfg(feature = "std")]
pub mod board;
#[cfg(feature = "std")]
pub mod host;
#[cfg(feature = "std")]
pub mod pil;
#[cfg(feature = "std")]
pub mod realtime;
#[cfg(feature = "std")]
pub mod stats;
#[cfg(feature = "std")]
pub mod transport;

/// What a host says when the other end of its link says hello as a host too (`hil`'s
/// [`host::Outcome::PeerIsHost`], `pil`'s [`pil::PilError::PeerIsHost`]).
#[cfg(feature = "std")]
pub const PEER_IS_HOST: &str = "the other end said hello as a host, not a board: the link \
     reaches another host (antisway hil or pil) or echoes this host's own frames (a loopback); \
     connect it to the board (its firmware or antisway board-sim)";

pub use codec::{decode, encode, DecodeError, DecoderStats, FrameDecoder, SeqTracker};
pub use protocol::PROTOCOL_VERSION;
pub use protocol::{
    Command, ControllerInput, ControllerOutput, FaultCode, FaultReport, Frame, Message, Mode, Role,
    Status, Telemetry,
};
