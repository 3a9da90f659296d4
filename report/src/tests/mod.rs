//! A synthetic run for the report tests.
//!
//! The body bounces off the ground with a rigid leg (q_f = q_b − 0.25): at each
//! touchdown its velocity flips from −0.5 to +0.5 m/s, then it flies
//! ballistically, so touchdowns come every T = 2·0.5/g = 1/g ≈ 0.10194 s. States
//! are 1 ms apart from t = 0 to 0.25 s (251 ticks): touchdowns 1, 2 and 3 at 0,
//! T and 2T, first seen on ticks 0, 102 and 204, where hops 0, 1 and 2 start.
//! The plan says each hop lasts 0.1005 s, so hop 0 ends between ticks 100 and
//! 101, hop 1 between ticks 202 and 203, and hop 2 ends after the last state.

mod analysis;
mod output;

use granhop_bus::{failure, run_status, MotorCommand, Plan, PlanRequest, RobotState};
use granhop_recorder::RunRecord;

/// Gravity, m/s².
pub(super) const G: f64 = 9.81;
/// Leg length, m.
pub(super) const LEG: f64 = 0.25;
/// Time between touchdowns, s.
pub(super) const PERIOD: f64 = 1.0 / G;
/// Planned hop duration, s.
pub(super) const HOP_S: f64 = 0.1005;

/// Body height and velocity `tau` seconds after a touchdown.
pub(super) fn body(tau: f64) -> (f64, f64) {
    (LEG + 0.5 * tau - 0.5 * G * tau * tau, 0.5 - G * tau)
}

/// The state of tick `i` (t = i ms).
pub(super) fn state(i: u64) -> RobotState {
    let t = i as f64 * 1e-3;
    let k = (t / PERIOD).floor();
    let (q_b, v_b) = body(t - k * PERIOD);
    RobotState {
        seq: i,
        sim_time_ns: i * 1_000_000,
        body_height_m: q_b,
        foot_height_m: q_b - LEG,
        body_velocity_mps: v_b,
        foot_velocity_mps: v_b,
        ground_force_n: 0.0,
        applied_force_n: 0.0,
        touchdown_time_ns: (k * PERIOD * 1e9).round() as u64,
        touchdown_foot_height_m: 0.0,
        touchdown_count: k as u32 + 1,
        missed_commands: 0,
        rejected_commands: 0,
        ground_phase: 0,
        fallback_active: 0,
        run_status: run_status::RUNNING,
        failure: failure::NONE,
    }
}

/// The plan of the run: V0 = −0.5 m/s, q_b0 = 0.25 m, 20 samples 1 ms apart
/// following the bounce.
pub(super) fn plan(seq: u64, status: u8) -> Plan {
    let mut plan = Plan::zeroed();
    plan.seq = seq;
    plan.request_seq = seq;
    plan.status = status;
    plan.impact_velocity_mps = -0.5;
    plan.touchdown_body_height_m = LEG;
    plan.hop_duration_s = HOP_S;
    plan.stance_duration_s = 0.015;
    plan.lift_off_duration_s = 0.005;
    plan.ground_stiffness_n_per_m = 625.0;
    plan.cost_n2_s = 12.5;
    plan.body_mass_kg = 1.25;
    plan.foot_mass_kg = 0.25;
    plan.sample_period_s = 1e-3;
    plan.sample_count = 20;
    for i in 0..20 {
        let (q_b, v_b) = body(i as f64 * 1e-3);
        plan.body_height_m[i] = q_b;
        plan.foot_height_m[i] = q_b - LEG;
        plan.com_height_m[i] = q_b - 0.25 * LEG / 1.5;
        plan.com_velocity_mps[i] = v_b;
    }
    plan
}

/// A command answering `s`.
fn command(s: &RobotState, run_complete: u8) -> MotorCommand {
    MotorCommand {
        seq: s.seq,
        sim_time_ns: s.sim_time_ns,
        force_n: 0.0,
        feedforward_n: 0.0,
        feedback_n: 0.0,
        plan_seq: 1,
        hop_index: s.touchdown_count - 1,
        missed_plans: 0,
        late_ticks: 0,
        control_phase: 3,
        run_complete,
    }
}

/// The whole synthetic run: 251 states and commands (the last reporting the run
/// complete), one plan request, and three plans: solved (seq 0, a different hop
/// duration, followed by no command), solved (seq 1, the one the commands
/// follow) and infeasible (seq 2).
pub(super) fn record() -> RunRecord {
    let mut states: Vec<RobotState> = (0..=250).map(state).collect();
    if let Some(last) = states.last_mut() {
        last.missed_commands = 2;
        last.rejected_commands = 1;
    }
    let commands = states
        .iter()
        .enumerate()
        .map(|(i, s)| command(s, u8::from(i == 250)))
        .collect();
    let mut first = plan(0, Plan::SOLVED);
    first.hop_duration_s = 0.3;
    RunRecord {
        states,
        commands,
        plan_requests: vec![PlanRequest {
            seq: 0,
            sim_time_ns: 0,
            impact_velocity_mps: -0.5,
            body_height_m: 0.25,
            foot_height_m: 0.0,
            body_velocity_mps: -0.5,
            foot_velocity_mps: -0.5,
            surface_height_m: 0.0,
            hop_index: 0,
        }],
        plans: vec![first, plan(1, Plan::SOLVED), plan(2, Plan::INFEASIBLE)],
        metadata: [
            ("config", "[run]\nhops = 2\n\n[controller]\nmode = \"ff\"\n"),
            ("run_id", "test-run"),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .collect(),
        complete: true,
    }
}

/// Asserts `a` and `b` agree to 1e-9.
#[track_caller]
pub(super) fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}
