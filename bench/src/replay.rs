//! `granhop bench replay`: how faithfully a 1× replay keeps the recorded
//! timing. The recording's state and command topics are replayed over iceoryx2
//! to a subscriber thread of this process that notes each arrival; the gaps
//! between arrivals are compared with the gaps between the recorded log times.
//! Beside it, as the baseline, the replayer's own lateness against its
//! schedule (what the sender alone adds).

use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::{MotorCommand, RobotState, Subscribe, Topic, Transport};
use granhop_recorder::read_run;
use granhop_recorder::replay::{replay, timeline, ReplayOptions};
use std::path::Path;
use std::time::{Duration, Instant};

/// Replays `mcap` at 1× and prints the inter-message timing error.
pub fn replay_timing(mcap: &Path) -> anyhow::Result<()> {
    let record = read_run(mcap)?;
    let options = ReplayOptions {
        speed: 1.0,
        from_s: None,
        to_s: None,
        topics: vec![Topic::State, Topic::Command],
    };
    let messages = timeline(&record, &options);
    let logged: Vec<u64> = messages.iter().map(|m| m.log_time_ns()).collect();
    let run_id = format!("bench-replay-{}", std::process::id());
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let expected = messages.len();
    let id = run_id.clone();
    let receiver = std::thread::spawn(move || -> anyhow::Result<Vec<(Instant, u64)>> {
        let bus = Iceoryx::new(&id)?.with_spin(Duration::ZERO);
        let states = bus.subscriber::<RobotState>(Topic::State)?;
        let commands = bus.subscriber::<MotorCommand>(Topic::Command)?;
        let _ = ready_tx.send(());
        let mut arrivals = Vec::with_capacity(expected);
        // Until all came, or nothing for 5 s (then the rest was lost).
        let mut last = Instant::now() + Duration::from_secs(25);
        while arrivals.len() < expected && last.elapsed() < Duration::from_secs(5) {
            // Poll both: arrivals are stamped the moment they are seen.
            if let Some(s) = states.try_receive()? {
                last = Instant::now();
                arrivals.push((last, s.sim_time_ns));
            }
            if let Some(c) = commands.try_receive()? {
                last = Instant::now();
                arrivals.push((last, c.sim_time_ns));
            }
        }
        Ok(arrivals)
    });
    ready_rx.recv_timeout(Duration::from_secs(10))?;
    let bus = Iceoryx::new(&run_id)?;
    let summary = replay(&bus, &messages, 1.0, &mut |_, _| {})?;
    let arrivals = receiver
        .join()
        .map_err(|_| anyhow::anyhow!("receiver panicked"))??;
    let errors_us: Vec<f64> = arrivals
        .windows(2)
        .zip(logged.windows(2))
        .map(|(got, want)| {
            let gap = got[1].0.duration_since(got[0].0).as_secs_f64();
            let recorded = (want[1] - want[0]) as f64 * 1e-9;
            (gap - recorded).abs() * 1e6
        })
        .collect();
    let lateness_us: Vec<f64> = summary.lateness_s.iter().map(|s| s * 1e6).collect();
    println!(
        "replay of {} at 1×: {} messages sent, {} received ({} lost)",
        mcap.display(),
        summary.total(),
        arrivals.len(),
        summary.total() as usize - arrivals.len()
    );
    let show = |name: &str, mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let at = |q: f64| {
            v.get(((v.len().max(1) - 1) as f64 * q).round() as usize)
                .copied()
        };
        let f = |x: Option<f64>| x.map_or("-".to_owned(), |x| format!("{x:.1}"));
        println!(
            "  {name:<52} p50 {:>7} µs  p99 {:>7} µs  p99.9 {:>7} µs  max {:>7} µs",
            f(at(0.5)),
            f(at(0.99)),
            f(at(0.999)),
            f(at(1.0))
        );
    };
    show("|arrival gap − recorded gap|, at the subscriber", errors_us);
    show(
        "replayer's lateness against its schedule (baseline)",
        lateness_us,
    );
    Ok(())
}
