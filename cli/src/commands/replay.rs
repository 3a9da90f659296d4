//! `granhop replay`: a recording republished on the bus with its timing
//! (driving a controller, a bridge or a viewer), or, with `--reexecute`, its
//! states fed to the controller law and the commands compared bit for bit.

use super::bridge::parse_topics;
use crate::transport_args::TransportArgs;
use anyhow::bail;
use granhop_bus::{MotorCommand, Plan, PlanRequest, RobotState, Topic, Transport};
use granhop_lab::reexecute::reexecute;
use granhop_recorder::read_run;
use granhop_recorder::replay::{replay, timeline, ReplayOptions};
use granhop_report::progress::Progress;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// `granhop replay`'s arguments.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The recording.
    pub mcap: PathBuf,
    /// Run id to publish under (required unless --reexecute).
    #[arg(long, required_unless_present = "reexecute")]
    pub run_id: Option<String>,
    /// Playback speed: 1 = recorded timing, 0 = as fast as subscribers take it.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Start at this log time, s.
    #[arg(long, allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// End at this log time, s.
    #[arg(long, allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Topics to republish (comma-separated).
    #[arg(long, default_value = "state,command,plan_request,plan")]
    pub topics: String,
    /// Topics that must have a subscriber before the first message (comma-separated).
    #[arg(long, default_value = "state")]
    pub wait_for: String,
    /// How long to wait for them, s.
    #[arg(long, default_value_t = 30.0)]
    pub wait_timeout: f64,
    /// How long to stay after the last message, s (SIGINT/SIGTERM ends it
    /// sooner): subscribers that lag behind can still read what was sent.
    #[arg(long, default_value_t = 3.0)]
    pub linger: f64,
    /// Re-execute instead: recorded states through the controller law,
    /// commands compared bit for bit with the recorded ones.
    #[arg(long)]
    pub reexecute: bool,
    /// With --reexecute: the run config whose controller to use (default:
    /// the one recorded).
    #[arg(long, requires = "reexecute")]
    pub controller_config: Option<PathBuf>,
    /// With --reexecute: override a config value, e.g.
    /// `--set controller.com_kp_n_per_m=3100`.
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "reexecute")]
    pub overrides: Vec<String>,
    /// The bus.
    #[command(flatten)]
    pub transport: TransportArgs,
}

impl ReplayArgs {
    /// Replays, or re-executes: exit 0 on success (re-execution: bitwise
    /// equal), 1 on a divergence.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        if self.reexecute {
            let equal = run_reexecute(
                &self.mcap,
                self.controller_config.as_deref(),
                &self.overrides,
            )?;
            return Ok(if equal {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            });
        }
        let speed = self.speed;
        if !(speed.is_finite() && speed >= 0.0) {
            bail!("--speed {speed}: must be 0 (as fast as possible) or positive");
        }
        let seconds = |s: f64| Duration::from_secs_f64(s.max(0.0));
        let request = ReplayRequest {
            run_id: self.run_id.unwrap_or_default(),
            options: ReplayOptions {
                speed,
                from_s: self.from,
                to_s: self.to,
                topics: parse_topics(&self.topics)?,
            },
            wait_for: parse_topics(&self.wait_for)?,
            wait_timeout: seconds(self.wait_timeout),
            linger: seconds(self.linger),
            mcap: self.mcap,
            transport: self.transport,
        };
        run_replay(&request).map(|()| ExitCode::SUCCESS)
    }
}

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
    // Every message reaches a slow reader: the replay waits for it.
    let bus = request
        .transport
        .open(&request.run_id)?
        .waiting_for_subscribers();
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
        None => super::report::recorded_config(&record, mcap, overrides)?,
    };
    let result = reexecute(&record, &cfg)?;
    // A file without its end holds what was written before its recorder stopped.
    let scope = if record.complete {
        ""
    } else {
        println!(
            "{} is truncated (its recorder did not finish it): re-executed up to its last complete chunk",
            mcap.display()
        );
        " up to the truncation"
    };
    match &result.divergence {
        None => {
            let until = match result.inputs_end {
                Some(end) => format!(
                    "; fed up to tick {}, whose re-plan (request {}) was answered past the cut",
                    end.tick, end.request_seq
                ),
                None => String::new(),
            };
            println!(
                "bitwise equal{scope}: {} commands compared over {} states{until}",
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
