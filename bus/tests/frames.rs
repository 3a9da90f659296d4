//! Particle frames on every transport: in order, every sphere as written, the
//! header's count set by the port, and a frame far larger than a message.

use granhop_bus::frames::{FrameTransport, PublishFrame, SubscribeFrame};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::in_process::InProcess;
use granhop_bus::zenoh_bus::Zenoh;
use granhop_bus::zenoh_config::ZenohSettings;
use granhop_bus::{FrameHeader, Sphere};
use std::time::{Duration, Instant};

fn sphere(frame: u64, i: usize) -> Sphere {
    Sphere {
        position_m: [i as f32 * 1e-3, frame as f32, -(i as f32)],
        radius_m: 0.003,
        speed_mps: (i % 7) as f32,
    }
}

/// A frame arrives within this long (a hang guard, not a timing check).
const PATIENCE: Duration = Duration::from_secs(20);

fn receive<S: SubscribeFrame>(subscriber: &S) -> (FrameHeader, Vec<Sphere>) {
    let give_up = Instant::now() + PATIENCE;
    // Short waits in a loop: a wait can end early on a signal.
    while Instant::now() < give_up {
        let got = subscriber
            .receive_frame(Duration::from_millis(100), |h, s| (*h, s.to_vec()))
            .expect("receives");
        if let Some(frame) = got {
            return frame;
        }
    }
    panic!("no frame within {PATIENCE:?}");
}

fn wait_for_subscriber<T: FrameTransport>(bus: &T) {
    let give_up = Instant::now() + PATIENCE;
    while bus.frame_subscriber_count().expect("counts") == 0 {
        assert!(Instant::now() < give_up, "the subscriber never showed");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Frames of 3, 0 and `big` spheres arrive in order with every sphere.
fn carries_frames<T: FrameTransport, P: FrameTransport>(
    publisher_bus: &T,
    subscriber_bus: &P,
    big: usize,
) {
    let subscriber = subscriber_bus.frame_subscriber().expect("subscriber");
    wait_for_subscriber(publisher_bus);
    let publisher = publisher_bus.frame_publisher(big).expect("publisher");
    let sizes = [3, 0, big];
    for (seq, &count) in sizes.iter().enumerate() {
        let header = FrameHeader {
            seq: seq as u64,
            sim_time_ns: 10_000_000 * seq as u64,
            foot_center_m: [0.03, 0.03, 0.1],
            ..FrameHeader::default()
        };
        publisher
            .publish_frame(header, count, |i| sphere(seq as u64, i))
            .expect("publishes");
    }
    for (seq, &count) in sizes.iter().enumerate() {
        let (header, spheres) = receive(&subscriber);
        assert_eq!(header.seq, seq as u64);
        assert_eq!(header.sphere_count, count as u64);
        assert_eq!(header.foot_center_m, [0.03, 0.03, 0.1]);
        assert!(header.sent_unix_ns > 0, "the port stamps the send time");
        assert_eq!(spheres.len(), count);
        for (i, s) in spheres.iter().enumerate() {
            assert_eq!(*s, sphere(seq as u64, i));
        }
    }
    assert_eq!(subscriber.wire_rejects().total(), 0);
}

fn run_id(name: &str) -> String {
    format!("frames-{name}-{}", std::process::id())
}

#[test]
fn in_process_carries_frames() {
    let bus = InProcess::default();
    carries_frames(&bus, &bus, 10_000);
}

#[test]
fn iceoryx2_carries_frames_in_shared_memory() {
    let id = run_id("ipc");
    let publisher = Iceoryx::new(&id).expect("node");
    let subscriber = Iceoryx::new(&id).expect("node");
    carries_frames(&publisher, &subscriber, 100_000);
}

#[test]
fn zenoh_carries_frames_between_two_peers_over_tcp() {
    let id = run_id("zenoh");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("address")
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let listening = ZenohSettings {
        listen: vec![endpoint.clone()],
        ..ZenohSettings::default()
    };
    let connecting = ZenohSettings {
        connect: vec![endpoint],
        ..ZenohSettings::default()
    };
    let publisher = Zenoh::open(&id, listening.to_config().expect("config")).expect("session");
    let subscriber = Zenoh::open(&id, connecting.to_config().expect("config")).expect("session");
    carries_frames(&publisher, &subscriber, 100_000);
}
