//! `granhop bench frames-dem`: what publishing particle frames costs the DEM
//! step. One bed, ticks in alternating blocks of ten: blocks without frames
//! (the baseline) and blocks that publish one frame at their start (100 Hz of
//! sim time at a 1 kHz control rate) to a recorder-like subscriber on its own
//! node and thread, which turns each frame into Foxglove scenes and writes
//! them to a zstd MCAP file as the recorder does. Interleaving puts both
//! modes on the same stretch of the run, so machine drift cancels.

use granhop_bus::frames::{FrameTransport, SubscribeFrame};
use granhop_bus::iceoryx::Iceoryx;
use granhop_config::GroundWorld;
use granhop_recorder::scene::scene_messages;
use granhop_recorder::{RunInfo, RunWriter};
use granhop_sim::{DemHopWorld, HopWorld};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Ticks per block; a frame block publishes one frame at its start.
const BLOCK_TICKS: usize = 10;

/// The recorder's share of the work: every frame as scenes into an MCAP file.
fn record_frames(run_id: String, stop: Arc<AtomicBool>) -> anyhow::Result<u64> {
    let bus = Iceoryx::new(&run_id)?;
    let frames = bus.frame_subscriber()?;
    let dir = tempfile::tempdir()?;
    let info = RunInfo {
        run_id: &run_id,
        seed: 0,
        config_toml: "",
    };
    let mut writer = RunWriter::create(
        &dir.path().join("frames.mcap"),
        &info,
        Duration::from_secs(1),
    )?;
    writer.add_scene_channels()?;
    loop {
        match frames.receive_frame(Duration::from_millis(20), scene_messages)? {
            Some(scene) => writer.write_scene(&scene)?,
            None if stop.load(Ordering::SeqCst) => break,
            None => {}
        }
    }
    let written = writer.frames_written();
    writer.finish()?;
    Ok(written)
}

/// The motor as a stiff spring-damper holding the leg at its rest length
/// and the body's weight: the foot sinks and settles into the bed.
fn leg_spring(world: &DemHopWorld) -> f64 {
    let p = &world.params;
    let spacing = world.body_height_m - world.foot_height_m();
    let closing = world.body_velocity_mps - world.foot_velocity_mps();
    p.body_mass_kg * p.gravity_mps2 + 2_000.0 * (p.leg_length_m - spacing) - 60.0 * closing
}

/// Runs the benchmark on the DEM bed of `config` for `ticks` ticks.
pub fn frames_dem(config: &Path, ticks: usize) -> anyhow::Result<()> {
    let cfg = granhop_config::load(config, &[])?;
    anyhow::ensure!(
        cfg.ground.world == GroundWorld::Dem,
        "{}: ground.world must be \"dem\"",
        config.display()
    );
    let mut world = granhop_sim::process::dem_world(&cfg)?;
    let run_id = format!("bench-frames-dem-{}", std::process::id());
    let bus = Iceoryx::new(&run_id)?;
    let stop = Arc::new(AtomicBool::new(false));
    let recorder = {
        let (id, stop) = (run_id.clone(), stop.clone());
        std::thread::spawn(move || record_frames(id, stop))
    };
    if let Err(e) = crate::frames::wait_for_frame_subscriber(&bus) {
        // The recorder thread's own failure says why, if it failed.
        stop.store(true, Ordering::SeqCst);
        let failed = recorder
            .join()
            .map_err(|_| anyhow::anyhow!("recorder thread panicked"))?;
        return Err(failed.err().unwrap_or(e));
    }
    let publisher = bus.frame_publisher(world.sphere_count())?;
    let (mut plain, mut framed) = (Duration::ZERO, Duration::ZERO);
    let (mut plain_ticks, mut framed_ticks, mut published) = (0usize, 0usize, 0u64);
    for block in 0..ticks.div_ceil(BLOCK_TICKS) {
        let with_frame = block % 2 == 1;
        let started = Instant::now();
        if with_frame {
            world.publish_frame(&publisher, published)?;
            published += 1;
        }
        for _ in 0..BLOCK_TICKS {
            world.tick(leg_spring(&world))?;
        }
        let took = started.elapsed();
        if with_frame {
            (framed, framed_ticks) = (framed + took, framed_ticks + BLOCK_TICKS);
        } else {
            (plain, plain_ticks) = (plain + took, plain_ticks + BLOCK_TICKS);
        }
    }
    stop.store(true, Ordering::SeqCst);
    let recorded = recorder
        .join()
        .map_err(|_| anyhow::anyhow!("recorder thread panicked"))??;
    let per_tick = |d: Duration, n: usize| d.as_secs_f64() * 1e3 / n.max(1) as f64;
    let (base, with) = (per_tick(plain, plain_ticks), per_tick(framed, framed_ticks));
    println!(
        "DEM tick with particle frames, {} spheres, {} substeps per tick, {ticks} ticks in blocks of {BLOCK_TICKS}:",
        world.sphere_count(),
        world.substeps
    );
    println!("  without frames (baseline)         {base:.3} ms per tick");
    println!(
        "  one frame per block (100 Hz)      {with:.3} ms per tick  ({:+.2} % against the baseline)",
        (with / base - 1.0) * 100.0
    );
    println!("  frames published {published}, recorded {recorded}");
    Ok(())
}
