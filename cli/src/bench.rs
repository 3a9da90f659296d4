//! `granhop bench`: measured figures, each beside a baseline measured in the same
//! run (figures go to docs/PERFORMANCE.md; tests never assert on time).

use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::in_process::InProcess;
use granhop_bus::{MotorCommand, Publish, RobotState, Subscribe, Topic, Transport};
use granhop_config::RunConfig;
use std::time::{Duration, Instant};

/// Percentiles of a sample of durations, in µs.
#[derive(Clone, Copy, Debug)]
pub struct Percentiles {
    /// Median.
    pub p50_us: f64,
    /// 90th percentile.
    pub p90_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
}

fn percentiles(mut samples: Vec<Duration>) -> Percentiles {
    samples.sort();
    let at = |q: f64| {
        let i = ((samples.len() as f64 - 1.0) * q).round() as usize;
        samples.get(i).map_or(f64::NAN, |d| d.as_secs_f64() * 1e6)
    };
    Percentiles {
        p50_us: at(0.5),
        p90_us: at(0.9),
        p99_us: at(0.99),
    }
}

/// Planner solve time for `v0` over `runs` solves, beside one stance simulation
/// (the unit of work the solver repeats).
pub fn planner(v0: f64, runs: usize) -> anyhow::Result<()> {
    let cfg = RunConfig::default();
    let mut solves = Vec::with_capacity(runs);
    let mut evaluations = 0;
    for _ in 0..runs {
        let t = Instant::now();
        let planned = granhop_planner::plan_for(&cfg, v0)?;
        solves.push(t.elapsed());
        evaluations = planned.solution.evaluations;
    }
    let planned = granhop_planner::plan_for(&cfg, v0)?;
    let u = planned.solution.decision.u;
    let mut sims = Vec::with_capacity(runs * 10);
    for _ in 0..runs * 10 {
        let t = Instant::now();
        let _ = std::hint::black_box(
            planned
                .formulation
                .model
                .simulate(std::hint::black_box(&u), None),
        );
        sims.push(t.elapsed());
    }
    let solve = percentiles(solves);
    let sim = percentiles(sims);
    println!("planner V0 = {v0} m/s, {runs} solves ({evaluations} stance simulations each):");
    println!(
        "  solve        p50 {:>10.1} µs  p90 {:>10.1} µs",
        solve.p50_us, solve.p90_us
    );
    println!("  one stance   p50 {:>10.2} µs  (baseline)", sim.p50_us);
    println!("  ratio solve/stance p50: {:.0}", solve.p50_us / sim.p50_us);
    Ok(())
}

fn state(seq: u64) -> RobotState {
    RobotState {
        seq,
        sim_time_ns: seq * 1_000_000,
        body_height_m: 0.25,
        foot_height_m: 0.0,
        body_velocity_mps: -0.2,
        foot_velocity_mps: -0.2,
        ground_force_n: 0.0,
        applied_force_n: 0.0,
        touchdown_time_ns: 0,
        touchdown_count: 1,
        missed_commands: 0,
        rejected_commands: 0,
        ground_phase: 1,
        fallback_active: 0,
        run_status: 0,
        failure: 0,
    }
}

/// Round trips state → command → back, with an echo peer on its own thread and
/// bus node; blocking waits on both sides.
fn round_trips<T: Transport, P: Transport>(
    bus: &T,
    open_peer: impl FnOnce() -> P + Send + 'static,
    ticks: usize,
) -> anyhow::Result<Percentiles> {
    let states = bus.publisher::<RobotState>(Topic::State)?;
    let commands = bus.subscriber::<MotorCommand>(Topic::Command)?;
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let echo = std::thread::spawn(move || -> anyhow::Result<()> {
        let peer = open_peer();
        let sub = peer.subscriber::<RobotState>(Topic::State)?;
        let publisher = peer.publisher::<MotorCommand>(Topic::Command)?;
        let _ = ready_tx.send(());
        for _ in 0..ticks {
            let Some(s) = sub.receive_timeout(Duration::from_secs(5))? else {
                anyhow::bail!("echo peer: no state");
            };
            publisher.publish(&MotorCommand {
                seq: s.seq,
                sim_time_ns: s.sim_time_ns,
                force_n: 1.0,
                feedforward_n: 1.0,
                feedback_n: 0.0,
                hop_index: 0,
                late_ticks: 0,
                control_phase: 1,
                run_complete: 0,
            })?;
        }
        // Keep the publisher alive until the last command is read.
        std::thread::sleep(Duration::from_millis(200));
        Ok(())
    });
    ready_rx.recv_timeout(Duration::from_secs(10))?;
    // Let the peer's ports connect.
    std::thread::sleep(Duration::from_millis(50));
    let mut samples = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t = Instant::now();
        states.publish(&state(k as u64))?;
        match commands.receive_timeout(Duration::from_secs(5))? {
            Some(c) if c.seq == k as u64 => samples.push(t.elapsed()),
            other => anyhow::bail!("round trip {k}: got {other:?}"),
        }
    }
    echo.join()
        .map_err(|_| anyhow::anyhow!("echo thread panicked"))??;
    Ok(percentiles(samples))
}

/// Lockstep round trip over iceoryx2, beside the in-process channel transport.
pub fn round_trip(ticks: usize) -> anyhow::Result<()> {
    let mut rows = Vec::new();
    for (name, spin) in [
        (
            "iceoryx2, poll 50 µs then block",
            granhop_bus::iceoryx::DEFAULT_SPIN,
        ),
        ("iceoryx2, block at once", Duration::ZERO),
    ] {
        let id = format!("bench-rt-{}-{}", std::process::id(), spin.as_micros());
        let ipc = Iceoryx::new(&id)?.with_spin(spin);
        let peer = move || Iceoryx::new(&id).expect("peer node").with_spin(spin);
        rows.push((name, round_trips(&ipc, peer, ticks)?));
    }
    let local = InProcess::default();
    let peer = local.clone();
    let channel = round_trips(&local, move || peer, ticks)?;
    rows.push(("in-process channel (baseline)", channel));
    println!("state → command round trip, {ticks} ticks, two threads with their own bus nodes:");
    for (name, p) in &rows {
        println!(
            "  {name:<34} p50 {:>7.1} µs  p90 {:>7.1} µs  p99 {:>7.1} µs  (p50 {:.2}× baseline)",
            p.p50_us,
            p.p90_us,
            p.p99_us,
            p.p50_us / channel.p50_us
        );
    }
    Ok(())
}

/// DEM throughput on a bench-kit bed (`../shared/bench/dem-peers/beds/*.data.gz`)
/// with the kit's material parameters (`params.lmp`): particle-steps per second
/// on one thread and on all threads, the one-thread figure the baseline; with
/// `peers` (the kit's folder), LAMMPS and LIGGGHTS on the same bed too, each
/// against granhop's one-thread figure.
pub fn dem(
    bed: &std::path::Path,
    steps: usize,
    peers: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    use granhop_sim::dem::{read_data, ContactLaw, DemWorld, Wall};
    use nalgebra::Vector3;
    let data = read_data(bed)?;
    let law = ContactLaw::BENCH_KIT;
    let (lo, hi) = (data.lower, data.upper);
    let walls = vec![
        Wall {
            point: lo,
            normal: Vector3::z(),
        },
        Wall {
            point: lo,
            normal: Vector3::x(),
        },
        Wall {
            point: hi,
            normal: -Vector3::x(),
        },
        Wall {
            point: lo,
            normal: Vector3::y(),
        },
        Wall {
            point: hi,
            normal: -Vector3::y(),
        },
    ];
    let n = data.particles.len();
    // The bed is moved into the last run's world rather than copied (peak memory).
    let mut spheres = Some(data.particles);
    let skin = 0.2
        * 2.0
        * spheres
            .iter()
            .flat_map(|p| p.radius.first())
            .copied()
            .next()
            .unwrap_or(3e-3);
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let mut rates = Vec::new();
    let runs = [1, threads];
    for (k, t) in runs.into_iter().enumerate() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build()?;
        let particles = if k + 1 == runs.len() {
            spheres.take()
        } else {
            spheres.clone()
        };
        let mut world = DemWorld::new(
            particles.unwrap_or_default(),
            walls.clone(),
            law,
            Vector3::new(0.0, 0.0, -9.81),
            5e-5,
            skin,
        );
        let started = Instant::now();
        pool.install(|| {
            for _ in 0..steps {
                world.step();
            }
        });
        let seconds = started.elapsed().as_secs_f64();
        rates.push((t, n as f64 * steps as f64 / seconds));
    }
    println!(
        "DEM, {} ({n} spheres), {steps} steps of 5e-5 s:",
        bed.display()
    );
    for (t, rate) in &rates {
        println!(
            "  {t} thread(s): {:.3e} particle-steps/s ({:.2}× one thread)",
            rate,
            rate / rates[0].1
        );
    }
    if let Some(kit) = peers {
        let scene = crate::bench_peers::scene_of(bed)?;
        for (code, rate) in crate::bench_peers::peer_rates(kit, scene, n, steps)? {
            println!(
                "  {code}, 1 rank: {rate:.3e} particle-steps/s (granhop 1 thread is {:.2}× this)",
                rates[0].1 / rate
            );
        }
    }
    Ok(())
}
