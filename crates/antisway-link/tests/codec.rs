//! The codec's promises: round trip, every single-bit flip refused, garbage never
//! panics and never stops the decoder from finding the next good frame.

use antisway_link::codec::{encode, DecodeError, FrameDecoder, MAX_ENCODED};
use antisway_link::protocol::*;
use proptest::prelude::*;

fn any_message() -> impl Strategy<Value = Message> {
    let f = any::<f32>();
    prop_oneof![
        (
            any::<u8>(),
            prop_oneof![Just(Role::Host), Just(Role::Board)]
        )
            .prop_map(|(v, role)| Message::Hello {
                protocol_version: v,
                role
            }),
        (any::<u64>(), f, f, f, any::<u16>(), any::<u32>()).prop_map(|(t, b, p1, p5, s, c)| {
            Message::Telemetry(Telemetry {
                board_time_us: t,
                swing_angle: b,
                forearm_pitch: p1,
                rear_pitch: p5,
                status: Status(s),
                last_command_seq: c,
            })
        }),
        (
            f,
            prop_oneof![Just(Mode::Run), Just(Mode::Hold), Just(Mode::SafeStop)],
            any::<u32>()
        )
            .prop_map(|(w, mode, ts)| Message::Command(Command {
                forearm_speed: w,
                mode,
                telemetry_seq: ts
            })),
        any::<u64>().prop_map(|t| Message::Heartbeat { time_us: t }),
        (
            prop_oneof![
                Just(FaultCode::VersionMismatch),
                Just(FaultCode::WatchdogTimeout),
                Just(FaultCode::CommandOutOfRange),
                Just(FaultCode::SafetyLimit)
            ],
            any::<u32>()
        )
            .prop_map(|(code, detail)| Message::FaultReport(FaultReport { code, detail })),
        // Processor in the loop: full-precision measurements (any f64, NaN included) and the
        // board's answer; the largest frames of the protocol.
        (
            [any::<f64>(); 5],
            proptest::option::of((any::<f64>(), any::<f64>()))
        )
            .prop_map(|(x, rear_pitch)| Message::ControllerInput(ControllerInput {
                time: x[0],
                dt: x[1],
                body_offset: x[2],
                body_offset_rate: x[3],
                forearm_pitch: x[4],
                rear_pitch,
            })),
        (any::<f64>(), any::<u8>(), any::<u32>()).prop_map(|(w, fault, input_seq)| {
            Message::ControllerOutput(ControllerOutput {
                forearm_speed: w,
                fault,
                input_seq,
            })
        }),
    ]
}

fn any_frame() -> impl Strategy<Value = Frame> {
    (any::<u32>(), any_message()).prop_map(|(seq, m)| Frame::new(seq, m))
}

/// Bitwise equality (NaN payloads included), which `PartialEq` on floats does not give.
fn same(a: &Frame, b: &Frame) -> bool {
    let (mut x, mut y) = ([0u8; MAX_ENCODED], [0u8; MAX_ENCODED]);
    let (n, m) = (encode(a, &mut x).unwrap(), encode(b, &mut y).unwrap());
    x[..n] == y[..m]
}

fn decode_all(bytes: &[u8]) -> (Vec<Frame>, usize) {
    let mut d = FrameDecoder::new();
    let mut ok = Vec::new();
    let mut bad = 0;
    d.feed(bytes, |r| match r {
        Ok(f) => ok.push(f),
        Err(_) => bad += 1,
    });
    // A zero at the end flushes a frame whose own zero was destroyed.
    if let Some(r) = d.push(0) {
        match r {
            Ok(f) => ok.push(f),
            Err(_) => bad += 1,
        }
    }
    (ok, bad)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn round_trip(frame in any_frame()) {
        let mut buf = [0u8; MAX_ENCODED];
        let n = encode(&frame, &mut buf).unwrap();
        prop_assert_eq!(buf[n - 1], 0);
        prop_assert!(buf[..n - 1].iter().all(|&b| b != 0), "COBS leaves no zero inside a frame");
        let (ok, bad) = decode_all(&buf[..n]);
        prop_assert_eq!(bad, 0);
        prop_assert_eq!(ok.len(), 1);
        prop_assert!(same(&ok[0], &frame));
    }

    #[test]
    fn any_single_bit_flip_is_refused(frame in any_frame(), bit in any::<usize>()) {
        let mut buf = [0u8; MAX_ENCODED];
        let n = encode(&frame, &mut buf).unwrap();
        let bit = bit % (n * 8);
        buf[bit / 8] ^= 1 << (bit % 8);
        let (ok, bad) = decode_all(&buf[..n]);
        prop_assert!(ok.is_empty(), "a frame with bit {} flipped was accepted", bit);
        prop_assert!(bad >= 1, "the damaged frame must be counted");
    }

    #[test]
    fn garbage_never_panics_and_decoder_resynchronises(
        garbage in proptest::collection::vec(any::<u8>(), 0..300),
        frame in any_frame(),
    ) {
        let mut buf = [0u8; MAX_ENCODED];
        let n = encode(&frame, &mut buf).unwrap();
        let mut stream = garbage.clone();
        // One zero ends whatever the garbage left open; then a good frame must come through.
        stream.push(0);
        stream.extend_from_slice(&buf[..n]);
        let mut d = FrameDecoder::new();
        let mut last = None;
        d.feed(&stream, |r| last = Some(r));
        prop_assert!(matches!(&last, Some(Ok(f)) if same(f, &frame)));
        prop_assert_eq!(d.stats().bytes, stream.len() as u64);
    }
}

#[test]
fn every_bit_of_a_telemetry_frame_is_protected() {
    // Exhaustive over one realistic frame, beside the random search above.
    let frame = Frame::new(
        12345,
        Message::Telemetry(Telemetry {
            board_time_us: 20_000_000,
            swing_angle: 0.0123,
            forearm_pitch: -0.2,
            rear_pitch: 0.19,
            status: Status(Status::RUNNING),
            last_command_seq: 12000,
        }),
    );
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&frame, &mut buf).unwrap();
    assert!(n <= 40, "telemetry frame is {n} bytes");
    for bit in 0..n * 8 {
        let mut b = buf;
        b[bit / 8] ^= 1 << (bit % 8);
        let (ok, bad) = decode_all(&b[..n]);
        assert!(ok.is_empty() && bad >= 1, "bit {bit}");
    }
}

#[test]
fn other_version_is_named_not_taken_for_noise() {
    let mut frame = Frame::new(1, Message::Heartbeat { time_us: 5 });
    frame.version = PROTOCOL_VERSION + 1;
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&frame, &mut buf).unwrap();
    let mut d = FrameDecoder::new();
    let r = d.push_all(&buf[..n]);
    assert_eq!(
        r,
        vec![Err(DecodeError::WrongVersion(PROTOCOL_VERSION + 1))]
    );
    assert_eq!(d.stats().wrong_version, 1);
    assert_eq!(d.stats().bad_frames(), 1);
}

#[test]
fn oversize_run_is_counted_and_then_resynchronised() {
    let mut stream = vec![7u8; 500];
    stream.push(0);
    let good = Frame::new(2, Message::Heartbeat { time_us: 9 });
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&good, &mut buf).unwrap();
    stream.extend_from_slice(&buf[..n]);
    let mut d = FrameDecoder::new();
    let r = d.push_all(&stream);
    assert_eq!(r, vec![Err(DecodeError::Oversize), Ok(good)]);
    assert_eq!(d.stats().oversize, 1);
    assert_eq!(d.stats().frames_ok, 1);
}

#[test]
fn sequence_tracker_counts_gaps_and_refuses_old_frames() {
    let mut s = SeqTracker::default();
    assert!(s.accept(u32::MAX - 1));
    assert!(s.accept(u32::MAX));
    assert!(s.accept(2), "wraps around"); // 0 and 1 lost
    assert_eq!(s.lost, 2);
    assert!(!s.accept(2), "duplicate");
    assert!(!s.accept(1), "older");
    assert_eq!(s.stale, 2);
    assert_eq!(s.last(), Some(2));
}

use antisway_link::SeqTracker;

/// The processor-in-the-loop frames, the protocol's largest, at their longest (the largest
/// sequence number): 70 bytes for a controller input and 27 for its answer, within
/// `MAX_ENCODED` (docs/protocol.md quotes these sizes).
#[test]
fn processor_in_the_loop_frames_fit() {
    let mut buf = [0u8; MAX_ENCODED];
    let input = Message::ControllerInput(ControllerInput {
        time: 41.05,
        dt: 0.001,
        body_offset: -3e-4,
        body_offset_rate: 2e-3,
        forearm_pitch: 0.01,
        rear_pitch: Some((0.2, 0.05)),
    });
    let output = Message::ControllerOutput(ControllerOutput {
        forearm_speed: 0.125,
        fault: 3,
        input_seq: u32::MAX,
    });
    let n_in = encode(&Frame::new(u32::MAX, input), &mut buf).unwrap();
    let n_out = encode(&Frame::new(u32::MAX, output), &mut buf).unwrap();
    assert_eq!((n_in, n_out), (70, 27));
    assert!(n_in <= MAX_ENCODED);
}

/// UDP: every datagram holds whole frames. A stray datagram without its trailing zero used to
/// stay in the decoder and glue onto the next datagram, costing its (valid) first frame.
#[test]
fn a_datagram_without_its_trailing_zero_does_not_spoil_the_next() {
    let good = Frame::new(2, Message::Heartbeat { time_us: 9 });
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&good, &mut buf).unwrap();
    // As one byte stream the stray bytes and the frame are one (refused) frame.
    let mut stream = vec![5u8, 5, 5];
    stream.extend_from_slice(&buf[..n]);
    let mut d = FrameDecoder::new();
    assert_ne!(d.push_all(&stream), vec![Ok(good)]);
    // Ended at each datagram's boundary, the stray bytes are refused on their own.
    let mut d = FrameDecoder::new();
    assert!(d.push_all(&[5, 5, 5]).is_empty());
    assert_eq!(d.end_of_datagram(), Some(Err(DecodeError::Cobs)));
    assert_eq!(d.push_all(&buf[..n]), vec![Ok(good)]);
    assert_eq!(d.end_of_datagram(), None, "ended on a boundary");
    assert_eq!(d.stats().bad_cobs, 1);
    assert_eq!(d.stats().frames_ok, 1);
    // An overlong unterminated datagram is refused as oversize.
    let mut d = FrameDecoder::new();
    assert!(d.push_all(&[7u8; 300]).is_empty());
    assert_eq!(d.end_of_datagram(), Some(Err(DecodeError::Oversize)));
    assert_eq!(d.push_all(&buf[..n]), vec![Ok(good)]);
}

/// `decode` takes one frame: two glued together, or a frame with bytes after a zero, are
/// refused (COBS stopped at the zero, and the rest was dropped without a word), and no bytes
/// at all is idle fill, said as such.
#[test]
fn decode_takes_exactly_one_frame() {
    use antisway_link::codec::decode;
    let mut buf = [0u8; MAX_ENCODED];
    let a = Frame::new(7, Message::Heartbeat { time_us: 1 });
    let n = encode(&a, &mut buf).unwrap();
    let one = buf[..n - 1].to_vec();
    assert_eq!(decode(&one), Ok(a));
    let mut two = buf[..n].to_vec();
    two.extend_from_slice(&one);
    assert_eq!(decode(&two), Err(DecodeError::Cobs));
    let mut trailing = buf[..n].to_vec();
    trailing.extend_from_slice(&[0x33, 0x44, 0x55]);
    assert_eq!(decode(&trailing), Err(DecodeError::Cobs));
    assert_eq!(decode(&[]), Err(DecodeError::Empty));
    // The stream decoder still skips idle fill and takes both frames.
    let mut d = FrameDecoder::new();
    let mut stream = vec![0u8, 0];
    stream.extend_from_slice(&two);
    stream.push(0);
    assert_eq!(d.push_all(&stream), vec![Ok(a), Ok(a)]);
}

/// A frame whose CRC is right but whose sequence number is a varint written longer than it
/// needs (`85 00` for 5) is refused as malformed: each frame has one encoding.
#[test]
fn an_overlong_varint_is_refused() {
    use antisway_link::codec::decode;
    let frame = Frame::new(5, Message::Heartbeat { time_us: 9 });
    let mut body = [0u8; 64];
    let canonical = postcard::to_slice(&frame, &mut body).unwrap().to_vec();
    assert_eq!(
        canonical[1], 0x05,
        "seq 5 is one varint byte: {canonical:02x?}"
    );
    let wire = |body: &[u8]| {
        let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(body);
        let mut payload = body.to_vec();
        payload.extend_from_slice(&crc.to_le_bytes());
        let mut out = [0u8; MAX_ENCODED + 8];
        let n = corncobs::encode_buf(&payload, &mut out);
        out[..n - 1].to_vec()
    };
    // The hand-made wire form of the canonical body is the encoder's, and decodes.
    let mut buf = [0u8; MAX_ENCODED];
    let n = encode(&frame, &mut buf).unwrap();
    assert_eq!(wire(&canonical), buf[..n - 1].to_vec());
    assert_eq!(decode(&wire(&canonical)), Ok(frame));
    // The same frame with seq as `85 00`: postcard reads it as 5, the codec refuses it.
    let mut overlong = vec![canonical[0], 0x85, 0x00];
    overlong.extend_from_slice(&canonical[2..]);
    assert_eq!(
        postcard::from_bytes::<Frame>(&overlong).ok(),
        Some(frame),
        "postcard alone takes the overlong form"
    );
    assert_eq!(decode(&wire(&overlong)), Err(DecodeError::Malformed));
    let mut d = FrameDecoder::new();
    let mut stream = wire(&overlong);
    stream.push(0);
    assert_eq!(d.push_all(&stream), vec![Err(DecodeError::Malformed)]);
    assert_eq!(d.stats().malformed, 1);
}
