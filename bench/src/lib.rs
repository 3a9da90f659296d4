//! `granhop bench`: measured figures, each beside a baseline measured in the same
//! run (figures go to docs/PERFORMANCE.md; tests never assert on time): the
//! planner, the DEM step ([`dem`]: on a bench-kit bed against the peer
//! codes, [`peers`], or on a config's own settled bed), the bus round trip and echo, particle frames ([`frames`],
//! [`frames_dem`]) and replay timing ([`replay`]).

pub mod dem;
pub mod frames;
pub mod frames_dem;
pub mod peers;
pub mod replay;

use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::in_process::InProcess;
use granhop_bus::zenoh_bus::Zenoh;
use granhop_bus::zenoh_config::ZenohSettings;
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
    /// 99.9th percentile.
    pub p999_us: f64,
}

pub(crate) fn percentiles(mut samples: Vec<Duration>) -> Percentiles {
    samples.sort();
    let at = |q: f64| {
        let i = ((samples.len() as f64 - 1.0) * q).round() as usize;
        samples.get(i).map_or(f64::NAN, |d| d.as_secs_f64() * 1e6)
    };
    Percentiles {
        p50_us: at(0.5),
        p90_us: at(0.9),
        p99_us: at(0.99),
        p999_us: at(0.999),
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
    let (cold, warm) = touchdown_solves(&cfg, v0, runs, &planned.solution.decision)?;
    println!("planner V0 = {v0} m/s, {runs} solves ({evaluations} stance simulations each):");
    println!(
        "  solve        p50 {:>10.1} µs  p90 {:>10.1} µs",
        solve.p50_us, solve.p90_us
    );
    println!("  one stance   p50 {:>10.2} µs  (baseline)", sim.p50_us);
    println!("  ratio solve/stance p50: {:.0}", solve.p50_us / sim.p50_us);
    println!("touchdown re-plans ({runs} measured-like starts, the same starts both ways):");
    println!(
        "  cold         p50 {:>10.1} µs  p90 {:>10.1} µs  (baseline)",
        cold.p50_us, cold.p90_us
    );
    println!(
        "  warm-started p50 {:>10.1} µs  p90 {:>10.1} µs  (from the previous hop's plan)",
        warm.p50_us, warm.p90_us
    );
    println!("  ratio warm/cold p50: {:.2}", warm.p50_us / cold.p50_us);
    Ok(())
}

/// Solve times of re-plans from touchdowns near the nominal one (up to 4 cm/s
/// faster, the foot up to a millimetre into ground touched up to 2 mm off the
/// surface, as the DEM demo's touchdowns), cold and warm-started from
/// `previous`, alternating so that both see the same machine.
fn touchdown_solves(
    cfg: &RunConfig,
    v0: f64,
    runs: usize,
    previous: &granhop_planner::formulation::Decision,
) -> anyhow::Result<(Percentiles, Percentiles)> {
    let (mut cold, mut warm) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    for i in 0..runs {
        let phase = i as f64;
        let mut start = granhop_planner::StanceStart::nominal(&cfg.robot, v0);
        start.surface_height_m = 0.002 * phase.cos();
        start.state.foot_height_m = start.surface_height_m - 0.0005 * (1.0 + phase.sin());
        start.state.body_height_m += start.state.foot_height_m;
        start.state.body_velocity_mps = v0 - 0.02 * (1.0 + (0.7 * phase).sin());
        start.state.foot_velocity_mps = start.state.body_velocity_mps * 0.95;
        for (times, warm_start) in [(&mut cold, None), (&mut warm, Some(previous))] {
            let t = Instant::now();
            let planned = granhop_planner::plan_from(cfg, v0, start, warm_start)?;
            times.push(t.elapsed());
            std::hint::black_box(planned.solution.cost_n2_s);
        }
    }
    Ok((percentiles(cold), percentiles(warm)))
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
        touchdown_foot_height_m: 0.0,
        touchdown_count: 1,
        missed_commands: 0,
        rejected_commands: 0,
        ground_phase: 1,
        fallback_active: 0,
        run_status: 0,
        failure: 0,
    }
}

/// Answers every state on `peer` with a command, until no state has come for
/// two seconds (or a stop request): the far end of a round-trip benchmark.
pub fn echo<P: Transport>(peer: &P, ready: impl FnOnce()) -> anyhow::Result<u64> {
    let sub = peer.subscriber::<RobotState>(Topic::State)?;
    let publisher = peer.publisher::<MotorCommand>(Topic::Command)?;
    ready();
    let mut answered = 0;
    let mut started = false;
    while !peer.termination_requested() {
        let wait = if started { 2 } else { 30 };
        let Some(s) = sub.receive_timeout(Duration::from_secs(wait))? else {
            break;
        };
        started = true;
        publisher.publish(&MotorCommand {
            force_n: 1.0,
            feedforward_n: 1.0,
            control_phase: 1,
            ..MotorCommand::waiting(s.seq, s.sim_time_ns)
        })?;
        answered += 1;
    }
    Ok(answered)
}

/// Round trips state → command → back against an echo peer (a thread with its
/// own bus node, or another process); blocking waits on both sides. The first
/// exchange is repeated until answered (the peers' ports find each other),
/// then `ticks` are timed.
fn time_round_trips<T: Transport>(bus: &T, ticks: usize) -> anyhow::Result<Percentiles> {
    let states = bus.publisher::<RobotState>(Topic::State)?;
    let commands = bus.subscriber::<MotorCommand>(Topic::Command)?;
    let connect_by = Instant::now() + Duration::from_secs(30);
    loop {
        states.publish(&state(u64::from(u32::MAX)))?;
        if commands
            .receive_timeout(Duration::from_millis(100))?
            .is_some()
        {
            break;
        }
        if Instant::now() > connect_by {
            anyhow::bail!("no echo peer answered within 30 s");
        }
    }
    // Answers to repeated first states may still come.
    while commands
        .receive_timeout(Duration::from_millis(200))?
        .is_some()
    {}
    let mut samples = Vec::with_capacity(ticks);
    for k in 0..ticks {
        let t = Instant::now();
        states.publish(&state(k as u64))?;
        match commands.receive_timeout(Duration::from_secs(5))? {
            Some(c) if c.seq == k as u64 => samples.push(t.elapsed()),
            other => anyhow::bail!("round trip {k}: got {other:?}"),
        }
    }
    Ok(percentiles(samples))
}

/// [`time_round_trips`] with the echo peer on a thread of this process.
fn round_trips<T: Transport, P: Transport>(
    bus: &T,
    open_peer: impl FnOnce() -> P + Send + 'static,
    ticks: usize,
) -> anyhow::Result<Percentiles> {
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let peer = std::thread::spawn(move || -> anyhow::Result<u64> {
        let peer = open_peer();
        echo(&peer, move || {
            let _ = ready_tx.send(());
        })
    });
    ready_rx.recv_timeout(Duration::from_secs(10))?;
    let timed = time_round_trips(bus, ticks)?;
    peer.join()
        .map_err(|_| anyhow::anyhow!("echo thread panicked"))??;
    Ok(timed)
}

/// Where the far end of the cross-namespace round trip runs.
#[derive(Clone, Debug)]
pub struct RemoteEcho {
    /// The command prefix that puts a process on the other side, e.g.
    /// `ip netns exec granhop-b`.
    pub prefix: Vec<String>,
    /// The Zenoh endpoint this process listens on and the echo connects to.
    pub endpoint: String,
}

/// A free TCP port on the loopback interface.
pub(crate) fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

/// Zenoh settings listening on, or connecting to, `endpoint`.
pub(crate) fn zenoh_at(endpoint: &str, listen: bool) -> ZenohSettings {
    ZenohSettings {
        listen: if listen {
            vec![endpoint.to_owned()]
        } else {
            vec![]
        },
        connect: if listen {
            vec![]
        } else {
            vec![endpoint.to_owned()]
        },
        ..ZenohSettings::default()
    }
}

/// Lockstep round trip over iceoryx2 and Zenoh (TCP loopback, and across
/// network namespaces with `remote`), beside the in-process channel transport.
pub fn round_trip(ticks: usize, remote: Option<&RemoteEcho>) -> anyhow::Result<()> {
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
        rows.push((name.to_owned(), round_trips(&ipc, peer, ticks)?));
    }
    let id = format!("bench-rt-{}-zenoh", std::process::id());
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let zenoh = Zenoh::open(&id, zenoh_at(&endpoint, true).to_config()?)?;
    let peer_config = zenoh_at(&endpoint, false).to_config()?;
    let peer = move || Zenoh::open(&id, peer_config).expect("peer session");
    rows.push((
        "Zenoh, TCP loopback".to_owned(),
        round_trips(&zenoh, peer, ticks)?,
    ));
    if let Some(remote) = remote {
        rows.push((
            format!("Zenoh, TCP to `{}`", remote.prefix.join(" ")),
            across(remote, ticks)?,
        ));
    }
    let local = InProcess::default();
    let peer = local.clone();
    let channel = round_trips(&local, move || peer, ticks)?;
    rows.push(("in-process channel (baseline)".to_owned(), channel));
    println!("state → command round trip, {ticks} ticks, echo peer on its own bus node:");
    for (name, p) in &rows {
        println!(
            "  {name:<40} p50 {:>7.1} µs  p99 {:>7.1} µs  p99.9 {:>7.1} µs  (p50 {:.1}× baseline)",
            p.p50_us,
            p.p99_us,
            p.p999_us,
            p.p50_us / channel.p50_us
        );
    }
    Ok(())
}

/// Round trips against `granhop bench echo` started behind `remote.prefix`.
fn across(remote: &RemoteEcho, ticks: usize) -> anyhow::Result<Percentiles> {
    let id = format!("bench-rt-{}-across", std::process::id());
    let bus = Zenoh::open(&id, zenoh_at(&remote.endpoint, true).to_config()?)?;
    let (program, rest) = remote
        .prefix
        .split_first()
        .ok_or_else(|| anyhow::anyhow!("an empty command prefix"))?;
    let mut echo = std::process::Command::new(program)
        .args(rest)
        .arg(std::env::current_exe()?)
        .args(["bench", "echo", "--run-id", &id, "--transport", "zenoh"])
        .args(["--zenoh-connect", &remote.endpoint])
        .spawn()?;
    let timed = time_round_trips(&bus, ticks);
    let _ = echo.wait();
    timed
}
