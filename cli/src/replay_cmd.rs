//! `granhop replay`: a recording republished on the bus with its timing
//! (driving a controller, a bridge or a viewer), or, with `--reexecute`, its
//! states fed to the controller law and the commands compared bit for bit.

use crate::progress::Progress;
use crate::transport_args::TransportArgs;
use anyhow::bail;
use granhop_bus::{MotorCommand, Plan, PlanRequest, RobotState, Topic, Transport};
use granhop_recorder::read_run;
use granhop_recorder::reexecute::reexecute;
use granhop_recorder::replay::{replay, timeline, ReplayOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What to replay, where.
pub struct ReplayRequest {
    /// The recording.
    pub mcap: PathBuf,
    /// The run id to publish under.
    pub run_id: String,
    /// Which messages, how fast.
    pub options: ReplayOptions,
    /// Topics that must have a subscriber before the first message goes out.
    pub wait_for: Vec<Topic>,
    /// How long to wait for them.
    pub wait_timeout: Duration,
    /// How long to stay after the last message (until SIGINT/SIGTERM at most),
    /// so slow subscribers can still read it: a shared-memory publisher that
    /// exits takes its unread samples along.
    pub linger: Duration,
    /// The bus.
    pub transport: TransportArgs,
}

/// Replays `request.mcap`; prints what was sent and how late, against the
/// schedule, messages left.
pub fn run_replay(request: &ReplayRequest) -> anyhow::Result<()> {
    let record = read_run(&request.mcap)?;
    let messages = timeline(&record, &request.options);
    if messages.is_empty() {
        bail!(
            "{}: no messages on the chosen topics in the chosen time span",
            request.mcap.display()
        );
    }
    let bus = request.transport.open(&request.run_id)?;
    wait_for_subscribers(&bus, &request.wait_for, request.wait_timeout)?;
    let mut progress = Progress::new("replaying");
    let summary = replay(
        &bus,
        &messages,
        request.options.speed,
        &mut |done, total| {
            if done % 256 == 0 || done == total {
                progress.update(
                    done as f64 / total as f64,
                    format!("{done}/{total} messages"),
                );
            }
        },
    )?;
    progress.finish();
    let sent: Vec<String> = Topic::ALL
        .iter()
        .zip(summary.sent)
        .map(|(t, n)| format!("{t} {n}"))
        .collect();
    println!(
        "replayed {} messages ({})",
        summary.total(),
        sent.join(", ")
    );
    if !summary.lateness_s.is_empty() {
        let mut late = summary.lateness_s.clone();
        late.sort_by(f64::total_cmp);
        let at = |q: f64| late[((late.len() - 1) as f64 * q).round() as usize] * 1e6;
        println!(
            "left after their scheduled time by p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            at(0.5),
            at(0.99),
            at(1.0)
        );
    }
    if summary.stopped {
        bail!("stopped before the end of the recording");
    }
    let until = Instant::now() + request.linger;
    while Instant::now() < until && !bus.termination_requested() {
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}

fn wait_for_subscribers<T: Transport>(
    bus: &T,
    topics: &[Topic],
    timeout: Duration,
) -> anyhow::Result<()> {
    let deadline = Instant::now() + timeout;
    for topic in topics {
        loop {
            let count = match topic {
                Topic::State => bus.subscriber_count::<RobotState>(*topic)?,
                Topic::Command => bus.subscriber_count::<MotorCommand>(*topic)?,
                Topic::PlanRequest => bus.subscriber_count::<PlanRequest>(*topic)?,
                Topic::Plan => bus.subscriber_count::<Plan>(*topic)?,
            };
            if count > 0 {
                break;
            }
            if Instant::now() > deadline || bus.termination_requested() {
                bail!(
                    "nobody subscribed to {topic} within {} s (start the subscriber first, or --wait-for '')",
                    timeout.as_secs_f64()
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    Ok(())
}

/// Re-executes the recording's states through the controller law (the
/// recorded config's, or `controller_config`'s, with `overrides`); prints the
/// verdict; whether every command is bitwise equal.
pub fn run_reexecute(
    mcap: &Path,
    controller_config: Option<&Path>,
    overrides: &[String],
) -> anyhow::Result<bool> {
    let record = read_run(mcap)?;
    let cfg = match controller_config {
        Some(path) => granhop_config::load(path, overrides)?,
        None => crate::report_cmd::recorded_config(&record, mcap, overrides)?,
    };
    let result = reexecute(&record, &cfg)?;
    match &result.divergence {
        None => {
            println!(
                "bitwise equal: {} commands compared over {} states",
                result.compared, result.states
            );
            Ok(true)
        }
        Some(d) => {
            println!(
                "diverges at tick {} (t = {:.3} s): {} recorded {}, re-executed {} ({} commands equal before it)",
                d.tick,
                d.sim_time_s,
                d.field,
                d.recorded,
                d.reexecuted,
                result.compared - 1
            );
            Ok(false)
        }
    }
}
