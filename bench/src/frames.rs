//! `granhop bench frames`: publish → receive time of one particle frame of
//! 10k, 95.7k and 1M spheres over iceoryx2 (loaned, written in place, read
//! where it lies) and over Zenoh on TCP loopback (wire form, decoded), beside
//! a plain `memcpy` of the same bytes, measured in the same run.

use crate::{free_port, percentiles, zenoh_at, Percentiles};
use granhop_bus::frames::{unix_now_ns, FrameTransport, PublishFrame, SubscribeFrame};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::zenoh_bus::Zenoh;
use granhop_bus::{FrameHeader, Sphere};
use std::hint::black_box;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The frame sizes of the benchmark: a reduced bed, the thesis's Chapter 3
/// bed, and a million spheres.
pub const FRAME_SIZES: [usize; 3] = [10_000, 95_700, 1_000_000];

fn sphere(i: usize) -> Sphere {
    let x = i as f32 * 1e-6;
    Sphere {
        position_m: [x, 0.5 * x, 0.25 * x],
        radius_m: 0.003,
        speed_mps: 0.1,
    }
}

/// Frames of `spheres` published one at a time from this thread to a
/// subscriber on its own bus node in another thread, which reads each
/// frame's header and last sphere where they lie and reports the time from
/// the port's send stamp to then.
fn publish_receive<T, P>(
    bus: &T,
    open_peer: impl FnOnce() -> P + Send + 'static,
    spheres: usize,
    repeats: usize,
) -> anyhow::Result<Percentiles>
where
    T: FrameTransport,
    P: FrameTransport,
{
    let (ready_tx, ready_rx) = mpsc::channel();
    let (latency_tx, latency_rx) = mpsc::channel();
    let subscriber = std::thread::spawn(move || -> anyhow::Result<()> {
        let peer = open_peer();
        let frames = peer.frame_subscriber()?;
        let _ = ready_tx.send(());
        for k in 0..repeats {
            let got = loop {
                let read = frames.receive_frame(Duration::from_millis(200), |h, s| {
                    let age = unix_now_ns().saturating_sub(h.sent_unix_ns);
                    (age, h.seq, s.last().map(|last| last.position_m[0]))
                })?;
                if let Some(read) = read {
                    break read;
                }
            };
            anyhow::ensure!(got.1 == k as u64, "frame {k}: got frame {}", got.1);
            black_box(got.2);
            if latency_tx.send(Duration::from_nanos(got.0)).is_err() {
                break;
            }
        }
        Ok(())
    });
    ready_rx.recv_timeout(Duration::from_secs(10))?;
    wait_for_frame_subscriber(bus)?;
    let publisher = bus.frame_publisher(spheres)?;
    let mut samples = Vec::with_capacity(repeats);
    for k in 0..repeats {
        let header = FrameHeader {
            seq: k as u64,
            ..FrameHeader::default()
        };
        publisher.publish_frame(header, spheres, sphere)?;
        samples.push(latency_rx.recv_timeout(Duration::from_secs(30))?);
    }
    subscriber
        .join()
        .map_err(|_| anyhow::anyhow!("subscriber thread panicked"))??;
    Ok(percentiles(samples))
}

/// How long a benchmark waits for its frame subscriber to show.
const SUBSCRIBER_PATIENCE: Duration = Duration::from_secs(10);

/// Waits until `bus` has a frame subscriber, at most [`SUBSCRIBER_PATIENCE`].
pub(crate) fn wait_for_frame_subscriber<T: FrameTransport>(bus: &T) -> anyhow::Result<()> {
    let deadline = Instant::now() + SUBSCRIBER_PATIENCE;
    while bus.frame_subscriber_count()? == 0 {
        anyhow::ensure!(
            Instant::now() < deadline,
            "no frame subscriber within {SUBSCRIBER_PATIENCE:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}

/// `memcpy` of a frame's bytes into a buffer of the same size.
fn memcpy(spheres: usize, repeats: usize) -> Percentiles {
    let from = vec![7u8; spheres * 20];
    let mut to = vec![0u8; from.len()];
    let samples = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            to.copy_from_slice(black_box(&from));
            black_box(&to);
            t.elapsed()
        })
        .collect();
    percentiles(samples)
}

/// Runs the benchmark and prints one table row per transport and size.
pub fn frames(repeats: usize) -> anyhow::Result<()> {
    println!(
        "publish → receive of one particle frame (20 B per sphere), {repeats} frames each, \
         subscriber on its own bus node:"
    );
    for spheres in FRAME_SIZES {
        let copy = memcpy(spheres, repeats);
        let id = format!("bench-frames-{}-{spheres}", std::process::id());
        let ipc = Iceoryx::new(&id)?;
        let peer_id = id.clone();
        let shm = publish_receive(
            &ipc,
            move || Iceoryx::new(&peer_id).expect("peer node"),
            spheres,
            repeats,
        )?;
        let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
        let zenoh = Zenoh::open(&id, zenoh_at(&endpoint, true).to_config()?)?;
        let peer_config = zenoh_at(&endpoint, false).to_config()?;
        let net = publish_receive(
            &zenoh,
            move || Zenoh::open(&id, peer_config).expect("peer session"),
            spheres,
            repeats,
        )?;
        let mb = spheres as f64 * 20.0 / 1e6;
        println!("  {spheres} spheres ({mb:.2} MB):");
        for (name, p) in [
            ("iceoryx2 (zero-copy)", shm),
            ("memcpy of the bytes (baseline)", copy),
            ("Zenoh, TCP loopback", net),
        ] {
            println!(
                "    {name:<32} p50 {:>9.1} µs  p99 {:>9.1} µs  ({:.2}× memcpy p50)",
                p.p50_us,
                p.p99_us,
                p.p50_us / copy.p50_us
            );
        }
    }
    Ok(())
}
