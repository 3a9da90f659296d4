//! The byte form of a message on a network transport: an 8-byte header (wire
//! version, type id, payload length; little-endian) and then every field in
//! declaration order, little-endian, without padding. Everything received is
//! untrusted: [`decode`] checks the header against the expected type before
//! reading a field.

/// Version of the message layouts; bumped whenever a field changes.
pub const WIRE_VERSION: u16 = 1;

/// Bytes before the payload: version (u16), type id (u16), payload length (u32).
pub const HEADER_LEN: usize = 8;

/// A field type with a fixed-size little-endian form.
pub trait WireField: Sized {
    /// Bytes of the encoded field.
    const LEN: usize;
    /// Appends the field's bytes.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads the field from the first [`Self::LEN`] bytes of `bytes`, which the
    /// caller has checked are there.
    fn take(bytes: &[u8]) -> Self;
    /// Whether `other` has the same bytes (NaN is its own copy; 0.0 is not -0.0).
    fn same_bits(&self, other: &Self) -> bool;
}

macro_rules! wire_number {
    ($($t:ty),*) => {$(
        impl WireField for $t {
            const LEN: usize = std::mem::size_of::<$t>();
            fn put(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn take(bytes: &[u8]) -> Self {
                let mut raw = [0u8; std::mem::size_of::<$t>()];
                raw.copy_from_slice(&bytes[..Self::LEN]);
                <$t>::from_le_bytes(raw)
            }
            fn same_bits(&self, other: &Self) -> bool {
                self.to_le_bytes() == other.to_le_bytes()
            }
        }
    )*};
}
wire_number!(u8, u32, u64, f64);

impl<T: WireField + Copy + Default, const N: usize> WireField for [T; N] {
    const LEN: usize = T::LEN * N;
    fn put(&self, out: &mut Vec<u8>) {
        for item in self {
            item.put(out);
        }
    }
    fn take(bytes: &[u8]) -> Self {
        let mut out = [T::default(); N];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = T::take(&bytes[i * T::LEN..]);
        }
        out
    }
    fn same_bits(&self, other: &Self) -> bool {
        self.iter().zip(other).all(|(a, b)| a.same_bits(b))
    }
}

/// A message with a byte form (generated with the message's field list).
pub trait Wire: Sized {
    /// The message's type id in the header.
    const TYPE_ID: u16;
    /// Bytes of the payload (every field, no padding).
    const PAYLOAD_LEN: usize;
    /// Appends the payload's bytes.
    fn put_payload(&self, out: &mut Vec<u8>);
    /// Reads a payload of exactly [`Self::PAYLOAD_LEN`] bytes.
    fn take_payload(bytes: &[u8]) -> Self;
    /// Whether every field of `other` has the same bytes as this one's.
    fn same_payload(&self, other: &Self) -> bool;
}

/// Why received bytes were not a message of the expected type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// Fewer bytes than a header.
    #[error("{0} bytes, shorter than the {HEADER_LEN}-byte header")]
    Truncated(usize),
    /// A wire version this build does not speak.
    #[error("wire version {found}, expected {WIRE_VERSION}")]
    WrongVersion {
        /// The version in the header.
        found: u16,
    },
    /// Another message type than the topic carries.
    #[error("type id {found}, expected {expected}")]
    WrongType {
        /// The type id in the header.
        found: u16,
        /// The topic's type id.
        expected: u16,
    },
    /// A payload length that differs from the header's or from the type's.
    #[error("payload of {actual} bytes (header says {declared}, the type has {expected})")]
    WrongLength {
        /// The length in the header.
        declared: u32,
        /// Bytes after the header.
        actual: usize,
        /// The type's payload length (where it varies, as for a frame, the
        /// length the header and the frame's own count imply).
        expected: usize,
    },
}

/// Appends the header of a payload of `type_id` and `payload_len` bytes.
pub fn put_header(out: &mut Vec<u8>, type_id: u16, payload_len: usize) {
    out.extend_from_slice(&WIRE_VERSION.to_le_bytes());
    out.extend_from_slice(&type_id.to_le_bytes());
    // Payloads are far below 4 GiB (a million-sphere frame is 20 MB).
    out.extend_from_slice(&(payload_len as u32).to_le_bytes());
}

/// The header and payload of `message`.
pub fn encode<M: Wire>(message: &M) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER_LEN + M::PAYLOAD_LEN);
    put_header(&mut out, M::TYPE_ID, M::PAYLOAD_LEN);
    message.put_payload(&mut out);
    out
}

/// Whether `a` and `b` are the same message bit for bit, as on the wire: a
/// message with a NaN field is the same as its own copy, and 0.0 is not -0.0.
/// A lockstep resend is such a copy.
pub fn same_message<M: Wire>(a: &M, b: &M) -> bool {
    a.same_payload(b)
}

/// The payload of `bytes` after checking the version, the type and that the
/// header's length is the length received; the caller checks that length
/// against what the type allows.
pub fn checked_payload(bytes: &[u8], type_id: u16) -> Result<&[u8], WireError> {
    if bytes.len() < HEADER_LEN {
        return Err(WireError::Truncated(bytes.len()));
    }
    let version = u16::from_le_bytes([bytes[0], bytes[1]]);
    if version != WIRE_VERSION {
        return Err(WireError::WrongVersion { found: version });
    }
    let found = u16::from_le_bytes([bytes[2], bytes[3]]);
    if found != type_id {
        return Err(WireError::WrongType {
            found,
            expected: type_id,
        });
    }
    let declared = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
    let payload = &bytes[HEADER_LEN..];
    if declared as usize != payload.len() {
        return Err(WireError::WrongLength {
            declared,
            actual: payload.len(),
            expected: declared as usize,
        });
    }
    Ok(payload)
}

/// The message in `bytes`, after checking version, type and both lengths.
pub fn decode<M: Wire>(bytes: &[u8]) -> Result<M, WireError> {
    let payload = checked_payload(bytes, M::TYPE_ID).map_err(|e| match e {
        // A fixed-size message names its own length as the one expected.
        WireError::WrongLength {
            declared, actual, ..
        } => WireError::WrongLength {
            declared,
            actual,
            expected: M::PAYLOAD_LEN,
        },
        other => other,
    })?;
    if payload.len() != M::PAYLOAD_LEN {
        return Err(WireError::WrongLength {
            declared: payload.len() as u32,
            actual: payload.len(),
            expected: M::PAYLOAD_LEN,
        });
    }
    Ok(M::take_payload(payload))
}

/// Received bytes refused by [`decode`], by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WireRejects {
    /// [`WireError::WrongVersion`].
    pub wrong_version: u32,
    /// [`WireError::WrongType`].
    pub wrong_type: u32,
    /// [`WireError::Truncated`] and [`WireError::WrongLength`].
    pub wrong_length: u32,
}

impl WireRejects {
    /// Counts one refusal.
    pub fn count(&mut self, error: WireError) {
        let slot = match error {
            WireError::WrongVersion { .. } => &mut self.wrong_version,
            WireError::WrongType { .. } => &mut self.wrong_type,
            WireError::Truncated(_) | WireError::WrongLength { .. } => &mut self.wrong_length,
        };
        *slot = slot.saturating_add(1);
    }

    /// All refusals.
    pub fn total(&self) -> u32 {
        self.wrong_version + self.wrong_type + self.wrong_length
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MotorCommand, Plan, RobotState};

    fn command() -> MotorCommand {
        MotorCommand {
            seq: 7,
            sim_time_ns: 7_000_000,
            force_n: -12.5,
            feedforward_n: f64::NAN,
            feedback_n: 1e-300,
            plan_seq: 0,
            hop_index: 2,
            missed_plans: 0,
            late_ticks: 1,
            control_phase: 3,
            run_complete: 0,
        }
    }

    #[test]
    fn same_message_compares_bits_not_values() {
        let c = command();
        assert!(same_message(&c, &c), "a NaN field equals its own copy");
        let signed_zero = MotorCommand {
            force_n: -0.0,
            ..MotorCommand { force_n: 0.0, ..c }
        };
        assert!(!same_message(
            &signed_zero,
            &MotorCommand { force_n: 0.0, ..c }
        ));
        assert!(!same_message(&c, &MotorCommand { seq: 8, ..c }));
        // Array fields compare element by element, as their bytes.
        let plan = Plan::zeroed();
        let mut other = plan;
        other.motor_force_n[1000] = -0.0;
        assert!(same_message(&plan, &plan));
        assert!(!same_message(&plan, &other));
        assert_ne!(encode(&plan), encode(&other));
    }

    #[test]
    fn round_trip_keeps_every_bit() {
        let c = command();
        let back: MotorCommand = decode(&encode(&c)).expect("decodes");
        assert_eq!(back.feedforward_n.to_bits(), c.feedforward_n.to_bits());
        assert_eq!(
            MotorCommand {
                feedforward_n: 0.0,
                ..back
            },
            MotorCommand {
                feedforward_n: 0.0,
                ..c
            }
        );
        let mut plan = Plan::zeroed();
        plan.motor_force_n[1023] = 4.25;
        plan.sample_count = 1024;
        let bytes = encode(&plan);
        assert_eq!(bytes.len(), HEADER_LEN + Plan::PAYLOAD_LEN);
        assert_eq!(decode::<Plan>(&bytes).expect("decodes"), plan);
    }

    #[test]
    fn the_layout_is_fixed_little_endian_without_padding() {
        // MotorCommand: 6 × 8 + 3 × 4 + 2 × 1 bytes (the struct itself is padded to 64).
        assert_eq!(MotorCommand::PAYLOAD_LEN, 62);
        // The lengths docs/REMOTE.md and docs/python/state_client.py state.
        assert_eq!(
            (
                RobotState::PAYLOAD_LEN,
                crate::PlanRequest::PAYLOAD_LEN,
                Plan::PAYLOAD_LEN
            ),
            (96, 68, 41_213)
        );
        let bytes = encode(&command());
        assert_eq!(&bytes[..8], &[1, 0, 2, 0, 62, 0, 0, 0]);
        assert_eq!(&bytes[8..16], &7u64.to_le_bytes());
        assert_eq!(&bytes[24..32], &(-12.5f64).to_le_bytes());
    }

    #[test]
    fn bad_headers_are_refused_by_reason() {
        let good = encode(&command());
        let mut rejects = WireRejects::default();
        let mut wrong_version = good.clone();
        wrong_version[0] = 9;
        let cases: [Vec<u8>; 5] = [
            wrong_version,
            encode(&Plan::zeroed()),
            good[..good.len() - 1].to_vec(),
            good[..3].to_vec(),
            [good.clone(), vec![0]].concat(),
        ];
        for bytes in &cases {
            let error = decode::<MotorCommand>(bytes).expect_err("refused");
            rejects.count(error);
        }
        assert_eq!(
            rejects,
            WireRejects {
                wrong_version: 1,
                wrong_type: 1,
                wrong_length: 3
            }
        );
        assert!(decode::<RobotState>(&good).is_err());
    }
}
