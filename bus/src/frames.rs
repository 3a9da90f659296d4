//! Particle frames: every sphere of the bed with the foot and body, published
//! by the sim at a sim-time rate for viewers and the recorder. On shared memory
//! a frame is one iceoryx2 sample, a [`FrameHeader`] user header and a slice of
//! [`Sphere`] loaned from the publisher's segment and written in place; the
//! subscriber reads it where it lies. On Zenoh it travels in a wire form (the
//! 8-byte header, the frame header's fields, then the spheres, little-endian).

use crate::transport::BusError;
use crate::wire::{self, Wire, WireError, WireRejects, HEADER_LEN};
use crate::{FrameHeader, Sphere};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Bytes of one sphere on the wire.
pub const SPHERE_WIRE_LEN: usize = Sphere::BYTES;

/// Type id of a frame on the wire (the header's own id: a frame is a header
/// followed by its spheres).
pub const FRAME_TYPE_ID: u16 = <FrameHeader as Wire>::TYPE_ID;

/// The last path element of the frame topic (`granhop/<run-id>/frames`).
pub const FRAMES_LEAF: &str = "frames";

/// The frame topic's service name for a run.
pub fn frames_service_name(run_id: &str) -> String {
    crate::topic::service_name(run_id, FRAMES_LEAF)
}

/// Sends particle frames.
pub trait PublishFrame {
    /// Sends a frame of `count` spheres, the `i`-th written in place as
    /// `sphere_at(i)`, after `header` (whose `sphere_count` and `sent_unix_ns`
    /// the port sets). Lossless like state and command: on shared memory it
    /// blocks while a subscriber's 4-frame buffer is full; Zenoh and
    /// in-process subscribers queue without bound (about 2 MB a frame of the
    /// 95.7k bed), so a slow reader there costs memory, not the sim's time.
    fn publish_frame(
        &self,
        header: FrameHeader,
        count: usize,
        sphere_at: impl FnMut(usize) -> Sphere,
    ) -> Result<(), BusError>;
}

/// Receives particle frames, in order.
pub trait SubscribeFrame {
    /// Waits at most `timeout` for the next frame and lends it to `read`
    /// (header and spheres where they lie); `None` if none came.
    fn receive_frame<R>(
        &self,
        timeout: Duration,
        read: impl FnOnce(&FrameHeader, &[Sphere]) -> R,
    ) -> Result<Option<R>, BusError>;
    /// Received bytes refused before they became a frame, by reason (zero on
    /// shared memory, which carries the typed sample itself).
    fn wire_rejects(&self) -> WireRejects {
        WireRejects::default()
    }
}

/// A bus that carries particle frames.
pub trait FrameTransport {
    /// Frame publisher type.
    type FramePublisher: PublishFrame;
    /// Frame subscriber type.
    type FrameSubscriber: SubscribeFrame;
    /// A frame publisher for frames of up to `max_spheres` spheres (larger
    /// ones are refused where the transport sizes its memory up front).
    fn frame_publisher(&self, max_spheres: usize) -> Result<Self::FramePublisher, BusError>;
    /// A frame subscriber.
    fn frame_subscriber(&self) -> Result<Self::FrameSubscriber, BusError>;
    /// How many frame subscribers there are now.
    fn frame_subscriber_count(&self) -> Result<usize, BusError>;
}

/// Unix time now, ns (0 if the clock is before 1970).
pub fn unix_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Offset of `sent_unix_ns` in a frame's wire form (after `seq` and
/// `sim_time_ns`).
const SENT_UNIX_NS_OFFSET: usize = HEADER_LEN + 16;

/// The wire form of a frame of `count` spheres, its `sent_unix_ns` stamped
/// once the spheres are written (the bytes are then ready to send).
pub fn encode_frame(
    header: &FrameHeader,
    count: usize,
    mut sphere_at: impl FnMut(usize) -> Sphere,
) -> Vec<u8> {
    let payload_len = FrameHeader::PAYLOAD_LEN + count * SPHERE_WIRE_LEN;
    let mut out = Vec::with_capacity(HEADER_LEN + payload_len);
    wire::put_header(&mut out, FRAME_TYPE_ID, payload_len);
    FrameHeader {
        sphere_count: count as u64,
        ..*header
    }
    .put_payload(&mut out);
    for i in 0..count {
        out.extend_from_slice(&sphere_at(i).to_le_bytes());
    }
    out[SENT_UNIX_NS_OFFSET..SENT_UNIX_NS_OFFSET + 8].copy_from_slice(&unix_now_ns().to_le_bytes());
    out
}

/// The frame in `bytes`, after checking the version, type, lengths and that
/// the sphere count matches the bytes.
pub fn decode_frame(bytes: &[u8]) -> Result<(FrameHeader, Vec<Sphere>), WireError> {
    let payload = wire::checked_payload(bytes, FRAME_TYPE_ID)?;
    let wrong_length = |expected: usize| WireError::WrongLength {
        declared: payload.len() as u32,
        actual: payload.len(),
        expected,
    };
    if payload.len() < FrameHeader::PAYLOAD_LEN {
        return Err(wrong_length(FrameHeader::PAYLOAD_LEN));
    }
    let header = FrameHeader::take_payload(&payload[..FrameHeader::PAYLOAD_LEN]);
    let spheres = &payload[FrameHeader::PAYLOAD_LEN..];
    let expected = usize::try_from(header.sphere_count)
        .ok()
        .and_then(|n| n.checked_mul(SPHERE_WIRE_LEN));
    if expected != Some(spheres.len()) {
        return Err(wrong_length(
            FrameHeader::PAYLOAD_LEN + expected.unwrap_or(usize::MAX - FrameHeader::PAYLOAD_LEN),
        ));
    }
    let spheres = spheres
        .chunks_exact(SPHERE_WIRE_LEN)
        .map(Sphere::from_le_bytes)
        .collect();
    Ok((header, spheres))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> FrameHeader {
        FrameHeader {
            seq: 3,
            sim_time_ns: 40_000_000,
            sent_unix_ns: 0,
            sphere_count: 0,
            foot_center_m: [0.03, 0.03, 0.12],
            foot_size_m: [0.02, 0.02, 0.1],
            body_center_m: [0.03, 0.03, 0.3],
            surface_z_m: 0.07,
        }
    }

    fn sphere(i: usize) -> Sphere {
        let x = i as f32;
        Sphere {
            position_m: [x, -x, 0.5 * x],
            radius_m: 0.003,
            speed_mps: f32::NAN,
        }
    }

    #[test]
    fn a_frame_round_trips_with_its_count_and_every_bit() {
        let bytes = encode_frame(&header(), 7, sphere);
        assert_eq!(
            bytes.len(),
            HEADER_LEN + FrameHeader::PAYLOAD_LEN + 7 * SPHERE_WIRE_LEN
        );
        let (h, spheres) = decode_frame(&bytes).expect("decodes");
        assert_eq!(h.sphere_count, 7);
        assert_eq!(h.foot_center_m, header().foot_center_m);
        assert_eq!(spheres.len(), 7);
        for (i, s) in spheres.iter().enumerate() {
            let want = sphere(i);
            assert_eq!(s.position_m, want.position_m);
            assert_eq!(s.speed_mps.to_bits(), want.speed_mps.to_bits());
        }
    }

    #[test]
    fn a_frame_whose_count_disagrees_with_its_bytes_is_refused() {
        let good = encode_frame(&header(), 4, sphere);
        let mut rejects = WireRejects::default();
        // One sphere short, with the header's length fixed up to match.
        let mut short = good[..good.len() - SPHERE_WIRE_LEN].to_vec();
        let len = (short.len() - HEADER_LEN) as u32;
        short[4..8].copy_from_slice(&len.to_le_bytes());
        // A count past the end (and one that overflows a length).
        let mut huge = good.clone();
        huge[HEADER_LEN + 24..HEADER_LEN + 32].copy_from_slice(&u64::MAX.to_le_bytes());
        let cases = [
            short,
            huge,
            good[..HEADER_LEN + 10].to_vec(),
            wire::encode(&crate::MotorCommand::waiting(0, 0)),
        ];
        for bytes in &cases {
            rejects.count(decode_frame(bytes).expect_err("refused"));
        }
        assert_eq!(
            rejects,
            WireRejects {
                wrong_version: 0,
                wrong_type: 1,
                wrong_length: 3
            }
        );
    }
}
