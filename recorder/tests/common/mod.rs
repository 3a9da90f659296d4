//! Helpers shared by the recorder's integration tests: distinct messages of each
//! type and a recorded run over the in-process bus.

// Each test crate uses a different subset of these helpers.
#![allow(dead_code)]

use granhop_bus::in_process::InProcess;
use granhop_bus::{
    run_status, MotorCommand, Plan, PlanRequest, Publish, RobotState, Topic, Transport,
};
use granhop_config::RunConfig;
use granhop_recorder::process::{self, RecordSummary};
use std::path::Path;
use std::time::{Duration, Instant};

/// Tick period of the test messages, ns.
pub const TICK_NS: u64 = 1_000_000;

/// A state after tick `seq`, with values that differ per tick.
pub fn state(seq: u64, status: u8) -> RobotState {
    let x = seq as f64;
    RobotState {
        seq,
        sim_time_ns: seq * TICK_NS,
        body_height_m: 0.5 + 1e-3 * x,
        foot_height_m: -0.01 * x,
        body_velocity_mps: -1.25 + 0.1 * x,
        foot_velocity_mps: 0.3 * x,
        ground_force_n: 123.456 * x,
        applied_force_n: -7.5 + x,
        touchdown_time_ns: 0,
        touchdown_foot_height_m: 0.0,
        touchdown_count: 1,
        missed_commands: (seq % 3) as u32,
        rejected_commands: 0,
        ground_phase: (seq % 3) as u8,
        fallback_active: 0,
        run_status: status,
        failure: 0,
    }
}

/// The command answering state `seq`.
pub fn command(seq: u64) -> MotorCommand {
    let x = seq as f64;
    MotorCommand {
        force_n: 10.0 + x,
        feedforward_n: 8.0 + x,
        feedback_n: 2.0,
        control_phase: 1,
        ..MotorCommand::waiting(seq, seq * TICK_NS)
    }
}

/// Plan request number `seq`.
pub fn plan_request(seq: u64) -> PlanRequest {
    PlanRequest {
        seq,
        sim_time_ns: seq * TICK_NS,
        impact_velocity_mps: -1.5,
        body_height_m: 0.25,
        foot_height_m: 0.0,
        body_velocity_mps: -1.5,
        foot_velocity_mps: -1.5,
        surface_height_m: 0.0,
        hop_index: 0,
    }
}

/// A plan answering request `seq`, with some samples filled in.
pub fn plan(seq: u64) -> Plan {
    let mut plan = Plan::zeroed();
    plan.seq = seq;
    plan.sim_time_ns = seq * TICK_NS;
    plan.request_seq = seq;
    plan.status = Plan::SOLVED;
    plan.u_coefficients = [100.0, -2.5, 0.125, 3e-4, -1e-9];
    plan.stance_duration_s = 0.123_456_789;
    plan.sample_count = 100;
    for i in 0..100 {
        plan.com_height_m[i] = 0.4 + 1e-3 * i as f64;
        plan.motor_force_n[i] = 50.0 - 0.5 * i as f64;
    }
    plan
}

/// What [`publish_run`] publishes.
#[derive(Debug)]
pub struct Published {
    /// States, the last one finished.
    pub states: Vec<RobotState>,
    /// Commands.
    pub commands: Vec<MotorCommand>,
    /// Plan requests.
    pub plan_requests: Vec<PlanRequest>,
    /// Plans.
    pub plans: Vec<Plan>,
}

/// Waits (at most 10 s) until every topic has a subscriber.
pub fn wait_for_recorder<T: Transport>(bus: &T) {
    let deadline = Instant::now() + Duration::from_secs(10);
    let subscribed = |bus: &T| {
        bus.subscriber_count::<RobotState>(Topic::State)
            .expect("count")
            > 0
            && bus
                .subscriber_count::<MotorCommand>(Topic::Command)
                .expect("count")
                > 0
            && bus
                .subscriber_count::<PlanRequest>(Topic::PlanRequest)
                .expect("count")
                > 0
            && bus.subscriber_count::<Plan>(Topic::Plan).expect("count") > 0
    };
    while !subscribed(bus) {
        assert!(Instant::now() < deadline, "the recorder never subscribed");
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Publishes `n` running states each answered by a command, a plan request
/// and a plan after the first tick, and then a final state with `final_status`.
/// Each running state and its command go out `copies` times, as from a
/// lockstep sim that sent the state again and a controller that answered
/// each copy; [`Published`] holds each once.
pub fn publish_run<T: Transport>(bus: &T, n: u64, final_status: u8, copies: usize) -> Published {
    let states_out = bus
        .publisher::<RobotState>(Topic::State)
        .expect("publisher");
    let commands_out = bus
        .publisher::<MotorCommand>(Topic::Command)
        .expect("publisher");
    let requests_out = bus
        .publisher::<PlanRequest>(Topic::PlanRequest)
        .expect("publisher");
    let plans_out = bus.publisher::<Plan>(Topic::Plan).expect("publisher");
    let mut published = Published {
        states: Vec::new(),
        commands: Vec::new(),
        plan_requests: Vec::new(),
        plans: Vec::new(),
    };
    for seq in 0..n {
        let s = state(seq, run_status::RUNNING);
        for _ in 0..copies {
            states_out.publish(&s).expect("publish");
        }
        published.states.push(s);
        if seq == 1 {
            let r = plan_request(0);
            requests_out.publish(&r).expect("publish");
            published.plan_requests.push(r);
            let p = plan(0);
            plans_out.publish(&p).expect("publish");
            published.plans.push(p);
        }
        let c = command(seq);
        for _ in 0..copies {
            commands_out.publish(&c).expect("publish");
        }
        published.commands.push(c);
    }
    let last = state(n, final_status);
    states_out.publish(&last).expect("publish");
    published.states.push(last);
    published
}

/// The config text stored in the test recordings.
pub const CONFIG_TEXT: &str = "[run]\nhops = 1\nseed = 42\n";

/// A config with seed 42 and a short flush interval.
pub fn config() -> RunConfig {
    let mut cfg = RunConfig::default();
    cfg.run.seed = 42;
    cfg.recorder.flush_interval_s = 0.05;
    cfg
}

/// Records a run of `n` ticks over the in-process bus into `out`: the
/// publisher runs on another thread, the recorder on this one.
pub fn record_run(n: u64, out: &Path) -> (RecordSummary, Published) {
    record_run_with_copies(n, out, 1)
}

/// [`record_run`] with each running state and command published `copies` times.
pub fn record_run_with_copies(n: u64, out: &Path, copies: usize) -> (RecordSummary, Published) {
    let bus = InProcess::default();
    let publisher_bus = bus.clone();
    let publisher = std::thread::spawn(move || {
        wait_for_recorder(&publisher_bus);
        publish_run(&publisher_bus, n, run_status::FINISHED, copies)
    });
    let summary =
        process::run(&bus, &config(), CONFIG_TEXT, "test-run", out, None).expect("recorder runs");
    let published = publisher.join().expect("publisher thread");
    (summary, published)
}
