//! Fuzz targets `wire_decoders` and `wire_bytes`: the Zenoh byte form of the
//! bus messages (`granhop_bus::wire::decode`) and of particle frames
//! (`granhop_bus::frames::decode_frame`).
//!
//! `wire_decoders` starts from a valid encoding (a message of arbitrary field
//! bits, a frame of up to 64 spheres) and mutates it: header fields set to
//! extreme values, the frame's sphere count too, bytes, cuts. The invariants:
//! every valid encoding decodes, and to the same bits (`encode(decode(b)) ==
//! b`); whatever decodes after a mutation re-encodes to exactly the bytes
//! received, so nothing is accepted that a sender could not have sent; a
//! frame's sphere list has the length its header says. `wire_bytes` feeds raw
//! bytes to every decoder.

mod common;

use bolero::TypeGenerator;
use common::{alloc, Extreme, Mutation};
use granhop_bus::frames::{decode_frame, encode_frame, FRAME_TYPE_ID, SPHERE_WIRE_LEN};
use granhop_bus::wire::{self, decode, encode, put_header, Wire, WireError, HEADER_LEN};
use granhop_bus::{FrameHeader, MotorCommand, Plan, PlanRequest, RobotState, Sphere};
use std::sync::atomic::AtomicU64;

#[global_allocator]
static ALLOC: alloc::Bounded = alloc::Bounded;

/// Offset of a frame's `sphere_count` in its wire form.
const SPHERE_COUNT_AT: usize = HEADER_LEN + 24;

/// Which decoder an input is for.
#[derive(Clone, Copy, Debug, TypeGenerator)]
enum Kind {
    State,
    Command,
    Request,
    Plan,
    Frame,
}

/// A change to an encoding.
#[derive(Clone, Debug, TypeGenerator)]
enum WireMutation {
    /// A change to the bytes anywhere.
    Bytes(Mutation),
    /// Sets the header's version (u16).
    Version(u16),
    /// Sets the header's type id (u16).
    TypeId(u16),
    /// Sets the header's payload length (u32).
    Length(Extreme),
    /// Sets a frame's sphere count (u64; on another message, the same bytes).
    SphereCount(Extreme),
    /// Sets the header's length to the bytes that follow it (so that only the
    /// type's own length check is left to refuse them).
    FixLength,
}

impl WireMutation {
    fn apply(&self, bytes: &mut Vec<u8>) {
        match self {
            Self::Bytes(m) => m.apply(bytes),
            Self::Version(v) => common::put(bytes, 0, &v.to_le_bytes()),
            Self::TypeId(t) => common::put(bytes, 2, &t.to_le_bytes()),
            Self::Length(n) => common::put(bytes, 4, &n.get_u32().to_le_bytes()),
            Self::SphereCount(n) => common::put(bytes, SPHERE_COUNT_AT, &n.get().to_le_bytes()),
            Self::FixLength => {
                let len = bytes.len().saturating_sub(HEADER_LEN) as u32;
                common::put(bytes, 4, &len.to_le_bytes());
            }
        }
    }
}

/// One fuzz input.
#[derive(Clone, Debug, TypeGenerator)]
struct Input {
    kind: Kind,
    /// The payload's bytes, repeated to the type's length (zeros if empty):
    /// every field takes whatever bits come.
    #[generator(bolero::produce::<Vec<u8>>().with().len(0usize..=256))]
    payload: Vec<u8>,
    /// Spheres of a frame (mod 65).
    spheres: u8,
    #[generator(bolero::produce::<Vec<WireMutation>>().with().len(0usize..=6))]
    mutations: Vec<WireMutation>,
}

/// `len` bytes of `pattern` repeated (zeros if it is empty).
fn tiled(pattern: &[u8], len: usize) -> Vec<u8> {
    if pattern.is_empty() {
        return vec![0; len];
    }
    pattern.iter().copied().cycle().take(len).collect()
}

/// The header and a payload of `M`'s length made of `pattern`.
fn valid_bytes<M: Wire>(pattern: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    put_header(&mut out, M::TYPE_ID, M::PAYLOAD_LEN);
    out.extend(tiled(pattern, M::PAYLOAD_LEN));
    out
}

/// The invariants of a fixed-size message: the valid encoding decodes to the
/// same bits; a mutated one that decodes is exactly what its message encodes to.
fn check_message<M: Wire + std::fmt::Debug>(input: &Input) {
    let valid = valid_bytes::<M>(&input.payload);
    let message: M = decode(&valid).unwrap_or_else(|e| panic!("a valid encoding is refused: {e}"));
    assert!(encode(&message) == valid, "decode then encode changes bits");
    let again: M = decode(&encode(&message)).expect("re-encoded");
    assert!(
        wire::same_message(&again, &message),
        "round trip changes bits"
    );

    let mut bytes = valid;
    for m in &input.mutations {
        m.apply(&mut bytes);
    }
    match decode::<M>(&bytes) {
        Ok(decoded) => assert!(
            encode(&decoded) == bytes,
            "accepted bytes that no message encodes to"
        ),
        Err(e) => check_reason(&e, &bytes, M::TYPE_ID, Some(M::PAYLOAD_LEN)),
    }
}

/// The error names what is wrong with `bytes` (`len`: the payload length of a
/// fixed-size type).
fn check_reason(error: &WireError, bytes: &[u8], type_id: u16, len: Option<usize>) {
    match *error {
        WireError::Truncated(n) => assert!(n == bytes.len() && n < HEADER_LEN, "{error}"),
        WireError::WrongVersion { found } => {
            assert_eq!(found, u16::from_le_bytes([bytes[0], bytes[1]]), "{error}");
            assert_ne!(found, granhop_bus::WIRE_VERSION, "{error}");
        }
        WireError::WrongType { found, expected } => {
            assert_eq!(expected, type_id, "{error}");
            assert_ne!(found, type_id, "{error}");
        }
        WireError::WrongLength { actual, .. } => {
            let payload = bytes.len() - HEADER_LEN;
            assert_eq!(actual, payload, "{error}");
            let declared = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]) as usize;
            if let Some(len) = len {
                assert!(
                    declared != payload || len != payload,
                    "{error}: a right length refused"
                );
            }
        }
    }
}

fn sphere(pattern: &[u8], i: usize) -> Sphere {
    let raw = tiled(pattern, SPHERE_WIRE_LEN * (i + 1));
    Sphere::from_le_bytes(&raw[SPHERE_WIRE_LEN * i..])
}

/// The invariants of a frame: its valid encoding decodes with every sphere;
/// a mutated one that decodes re-encodes to the bytes received (the send time
/// aside, which the encoder stamps) and has as many spheres as it says.
fn check_frame(input: &Input) {
    let count = usize::from(input.spheres) % 65;
    let header = FrameHeader::take_payload(&tiled(&input.payload, FrameHeader::PAYLOAD_LEN));
    let valid = encode_frame(&header, count, |i| sphere(&input.payload, i));
    let (h, spheres) = decode_frame(&valid).expect("a valid frame is refused");
    assert_eq!(h.sphere_count, count as u64);
    assert_eq!(spheres.len(), count);
    assert!(
        re_encode(&h, &spheres, &valid),
        "decode then encode changes bits"
    );

    let mut bytes = valid;
    for m in &input.mutations {
        m.apply(&mut bytes);
    }
    let (decoded, largest) = alloc::largest_during(|| decode_frame(&bytes));
    assert!(
        largest <= 2 * bytes.len() + 1024,
        "decoding {} bytes allocated {largest}",
        bytes.len()
    );
    match decoded {
        Ok((h, spheres)) => {
            assert_eq!(h.sphere_count, spheres.len() as u64);
            assert!(
                re_encode(&h, &spheres, &bytes),
                "accepted bytes that no frame encodes to"
            );
        }
        Err(e) => check_reason(&e, &bytes, FRAME_TYPE_ID, None),
    }
}

/// Whether `header` and `spheres` encode to `bytes` (its send time aside).
fn re_encode(header: &FrameHeader, spheres: &[Sphere], bytes: &[u8]) -> bool {
    let mut again = encode_frame(header, spheres.len(), |i| spheres[i]);
    let sent = HEADER_LEN + 16..HEADER_LEN + 24;
    again[sent.clone()].copy_from_slice(&bytes[sent]);
    again == bytes
}

static DECODERS_CHECKED: AtomicU64 = AtomicU64::new(0);
static BYTES_CHECKED: AtomicU64 = AtomicU64::new(0);

#[test]
fn wire_decoders() {
    bolero::check!(name = "wire_decoders")
        .with_type::<Input>()
        .with_iterations(150_000)
        .for_each(|input| {
            common::count(&DECODERS_CHECKED);
            match input.kind {
                Kind::State => check_message::<RobotState>(input),
                Kind::Command => check_message::<MotorCommand>(input),
                Kind::Request => check_message::<PlanRequest>(input),
                Kind::Plan => check_message::<Plan>(input),
                Kind::Frame => check_frame(input),
            }
        });
    common::say_checked("wire_decoders", &DECODERS_CHECKED);
}

/// Decodes `bytes` as `M`: whatever decodes re-encodes to `bytes`.
fn decode_raw<M: Wire>(bytes: &[u8]) {
    if let Ok(m) = decode::<M>(bytes) {
        assert!(encode(&m) == bytes, "accepted bytes no message encodes to");
    }
}

#[test]
fn wire_bytes() {
    bolero::check!(name = "wire_bytes")
        .with_iterations(150_000)
        .for_each(|bytes: &[u8]| {
            common::count(&BYTES_CHECKED);
            decode_raw::<RobotState>(bytes);
            decode_raw::<MotorCommand>(bytes);
            decode_raw::<PlanRequest>(bytes);
            decode_raw::<Plan>(bytes);
            if let Ok((h, spheres)) = decode_frame(bytes) {
                assert_eq!(h.sphere_count, spheres.len() as u64);
                assert!(re_encode(&h, &spheres, bytes));
            }
        });
    common::say_checked("wire_bytes", &BYTES_CHECKED);
}
