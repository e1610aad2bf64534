//! Frames on the wire: `COBS( postcard(Frame) ‖ CRC-32 little-endian ) 0x00`.
//!
//! COBS removes every zero byte from the encoded frame, so a zero is always a frame
//! boundary: a receiver that starts mid-stream, or that meets garbage, loses at most
//! the frame it is in and is back in step at the next zero. The CRC-32 (ISO-HDLC,
//! the Ethernet/zlib one) detects every single-bit and every burst error up to 32 bits.
//! Everything here works on caller-provided buffers: no allocation, no `std`.

use crate::protocol::{Frame, PROTOCOL_VERSION};

/// Largest payload (postcard frame + 4 CRC bytes) this protocol produces; larger is refused.
/// (A `ControllerInput`, seven f64, is the largest message: 70 bytes encoded at the largest
/// sequence number, tests/codec.rs.)
pub const MAX_PAYLOAD: usize = 80;
/// Largest encoded frame including its COBS overhead and the trailing zero.
pub const MAX_ENCODED: usize = MAX_PAYLOAD + MAX_PAYLOAD / 254 + 2;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Why a frame could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The message does not fit the protocol's frame size (a bug in the protocol definition).
    #[error("frame does not fit in {MAX_PAYLOAD} bytes")]
    TooLarge,
    /// The output buffer is shorter than [`MAX_ENCODED`].
    #[error("output buffer shorter than {MAX_ENCODED} bytes")]
    BufferTooSmall,
}

/// Why a received frame was refused. Every variant is counted in [`DecoderStats`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// More bytes than any valid frame before the next zero.
    #[error("frame longer than {MAX_ENCODED} bytes")]
    Oversize,
    /// The bytes between two zeros are not valid COBS, or [`decode`] was given a zero
    /// inside them (two frames or more given as one: only the first would have been read).
    #[error("bad COBS encoding")]
    Cobs,
    /// Too short to hold a CRC, or the CRC does not match.
    #[error("CRC mismatch")]
    Crc,
    /// CRC fine but the sender speaks another protocol version.
    #[error("peer speaks protocol version {0}, this side speaks {PROTOCOL_VERSION}")]
    WrongVersion(u8),
    /// CRC and version fine but the contents do not decode as a frame of this protocol, or
    /// are not the one encoding the protocol gives that frame (a varint longer than it needs).
    #[error("malformed frame contents")]
    Malformed,
    /// No bytes between two zeros: idle fill, not a frame ([`FrameDecoder`] skips it;
    /// only [`decode`], given one, says so).
    #[error("empty frame (idle fill between two zeros)")]
    Empty,
}

/// Encodes `frame` into `out` (at least [`MAX_ENCODED`] bytes), trailing zero included;
/// returns the number of bytes to send.
pub fn encode(frame: &Frame, out: &mut [u8]) -> Result<usize, EncodeError> {
    if out.len() < MAX_ENCODED {
        return Err(EncodeError::BufferTooSmall);
    }
    let mut payload = [0u8; MAX_PAYLOAD];
    let body_len = postcard::to_slice(frame, &mut payload[..MAX_PAYLOAD - 4])
        .map_err(|_| EncodeError::TooLarge)?
        .len();
    let crc = CRC.checksum(&payload[..body_len]);
    payload[body_len..body_len + 4].copy_from_slice(&crc.to_le_bytes());
    Ok(corncobs::encode_buf(&payload[..body_len + 4], out))
}

/// Decodes one frame from the bytes between two zeros (without the zero). A zero among
/// them is refused ([`DecodeError::Cobs`]): COBS stops at it, so the bytes after it, the next
/// frame perhaps, were dropped without a word.
pub fn decode(encoded: &[u8]) -> Result<Frame, DecodeError> {
    if encoded.len() > MAX_ENCODED - 1 {
        return Err(DecodeError::Oversize);
    }
    if encoded.is_empty() {
        return Err(DecodeError::Empty);
    }
    if encoded.contains(&0) {
        return Err(DecodeError::Cobs);
    }
    let mut payload = [0u8; MAX_ENCODED];
    // corncobs wants the terminating zero, which the stream decoder has consumed.
    let mut with_zero = [0u8; MAX_ENCODED];
    with_zero[..encoded.len()].copy_from_slice(encoded);
    let n = corncobs::decode_buf(&with_zero[..encoded.len() + 1], &mut payload)
        .map_err(|_| DecodeError::Cobs)?;
    if n < 5 {
        return Err(DecodeError::Crc);
    }
    let (body, crc) = payload[..n].split_at(n - 4);
    let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    if CRC.checksum(body) != crc {
        return Err(DecodeError::Crc);
    }
    // The version is the first field and a u8, which postcard writes as one raw byte.
    if body[0] != PROTOCOL_VERSION {
        return Err(DecodeError::WrongVersion(body[0]));
    }
    let frame = match postcard::take_from_bytes::<Frame>(body) {
        Ok((frame, [])) => frame,
        _ => return Err(DecodeError::Malformed),
    };
    // postcard also reads a varint written longer than it needs (`85 00` for 5), which this
    // protocol's encoder never writes: a frame has one encoding, so that its bytes and its
    // meaning stay one to one (what a log or a replay compares).
    let mut canonical = [0u8; MAX_PAYLOAD];
    match postcard::to_slice(&frame, &mut canonical) {
        Ok(bytes) if *bytes == *body => Ok(frame),
        _ => Err(DecodeError::Malformed),
    }
}

/// What a [`FrameDecoder`] has seen so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Frames accepted.
    pub frames_ok: u64,
    /// Frames longer than any valid one.
    pub oversize: u64,
    /// Frames with invalid COBS.
    pub bad_cobs: u64,
    /// Frames with a wrong CRC (or too short for one).
    pub bad_crc: u64,
    /// Frames with a valid CRC from a peer of another protocol version.
    pub wrong_version: u64,
    /// Frames with a valid CRC and version whose contents did not decode.
    pub malformed: u64,
    /// Bytes received in all.
    pub bytes: u64,
}

impl DecoderStats {
    /// All refused frames.
    pub fn bad_frames(&self) -> u64 {
        self.oversize + self.bad_cobs + self.bad_crc + self.wrong_version + self.malformed
    }

    fn count(&mut self, r: &Result<Frame, DecodeError>) {
        match r {
            Ok(_) => self.frames_ok += 1,
            Err(DecodeError::Oversize) => self.oversize += 1,
            Err(DecodeError::Cobs) => self.bad_cobs += 1,
            Err(DecodeError::Crc) => self.bad_crc += 1,
            Err(DecodeError::WrongVersion(_)) => self.wrong_version += 1,
            Err(DecodeError::Malformed) => self.malformed += 1,
            // (Never pushed: the stream skips idle fill before decoding.)
            Err(DecodeError::Empty) => {}
        }
    }
}

/// Splits a byte stream into frames and decodes them, resynchronising at every zero.
#[derive(Clone, Debug)]
pub struct FrameDecoder {
    buf: [u8; MAX_ENCODED],
    len: usize,
    overflowed: bool,
    stats: DecoderStats,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// A decoder that has seen nothing.
    pub fn new() -> Self {
        FrameDecoder {
            buf: [0; MAX_ENCODED],
            len: 0,
            overflowed: false,
            stats: DecoderStats::default(),
        }
    }

    /// Counts so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Takes one byte; at a frame boundary returns the frame or why it was refused.
    /// Empty frames (two zeros in a row) are idle fill and return `None`.
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame, DecodeError>> {
        self.stats.bytes += 1;
        if byte != 0 {
            if self.len < self.buf.len() {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflowed = true;
            }
            return None;
        }
        let result = if self.overflowed {
            Err(DecodeError::Oversize)
        } else if self.len == 0 {
            return None;
        } else {
            decode(&self.buf[..self.len])
        };
        self.len = 0;
        self.overflowed = false;
        self.stats.count(&result);
        Some(result)
    }

    /// Ends a datagram (UDP: each datagram holds whole frames, its last byte a zero): bytes
    /// after the datagram's last zero are not the start of a frame the next datagram
    /// continues, so they are refused here — counted as bad COBS (oversize if too long) —
    /// and the decoder starts the next datagram clean. Without this a stray datagram that
    /// does not end in 0x00 would be glued onto the next one and cost its first frame.
    /// Returns `None` when the datagram ended on a frame boundary.
    pub fn end_of_datagram(&mut self) -> Option<Result<Frame, DecodeError>> {
        if self.len == 0 && !self.overflowed {
            return None;
        }
        let result = Err(if self.overflowed {
            DecodeError::Oversize
        } else {
            DecodeError::Cobs
        });
        self.len = 0;
        self.overflowed = false;
        self.stats.count(&result);
        Some(result)
    }

    /// Takes a slice of bytes and returns every frame boundary's result, in order.
    #[cfg(feature = "std")]
    pub fn push_all(&mut self, bytes: &[u8]) -> std::vec::Vec<Result<Frame, DecodeError>> {
        let mut out = std::vec::Vec::new();
        self.feed(bytes, |r| out.push(r));
        out
    }

    /// Takes a slice of bytes, calling `on_frame` for every frame boundary met.
    pub fn feed(&mut self, bytes: &[u8], mut on_frame: impl FnMut(Result<Frame, DecodeError>)) {
        for &b in bytes {
            if let Some(r) = self.push(b) {
                on_frame(r);
            }
        }
    }
}

/// Follows the sequence numbers of one direction: refuses old or repeated frames and
/// counts the ones that never arrived. Wrap-around is handled (serial-number arithmetic).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SeqTracker {
    last: Option<u32>,
    /// Frames skipped over (sequence gaps).
    pub lost: u64,
    /// Frames that arrived after a newer one, or twice; refused.
    pub stale: u64,
}

impl SeqTracker {
    /// Whether a frame with `seq` is newer than everything seen; updates the counts.
    pub fn accept(&mut self, seq: u32) -> bool {
        match self.last {
            None => {
                self.last = Some(seq);
                true
            }
            Some(last) => {
                let ahead = seq.wrapping_sub(last) as i32;
                if ahead > 0 {
                    self.lost += (ahead - 1) as u64;
                    self.last = Some(seq);
                    true
                } else {
                    self.stale += 1;
                    false
                }
            }
        }
    }

    /// Forgets the history (a new session starts).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// The newest sequence number accepted.
    pub fn last(&self) -> Option<u32> {
        self.last
    }
}
