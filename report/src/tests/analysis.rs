//! The hop analysis against hand-computed numbers.

use super::{close, plan, record, state, HOP_S};
use crate::{analyse, ReportError};
use granhop_bus::{failure, run_status, Plan};
use granhop_model::HopperParams;

#[test]
fn hop_rows_match_hand_computed_values() {
    let a = analyse(&record(), &HopperParams::default()).expect("analyses");
    assert_eq!(a.hops.len(), 2);
    assert_eq!(a.incomplete_hops, 1, "hop 2 ends after the last state");
    assert_eq!(a.plan.seq, 1, "the last solved plan is used");
    assert_eq!(a.controller, "ff");

    let h0 = &a.hops[0];
    assert_eq!(h0.hop, 0);
    assert_eq!(h0.controller, "ff");
    close(h0.v0_mps, -0.5);
    close(h0.start_s, 0.0);
    close(h0.end_s, 0.1005);
    // m_b q_b0 / (m_b + m_f) = 1.25 · 0.25 / 1.5.
    close(h0.desired_com_height_m, 0.208_333_333_333);
    close(h0.desired_com_velocity_mps, -0.5);
    // Halfway between ticks 100 and 101: q_b = (0.25095 + 0.250464095) / 2,
    // CoM = q_b − m_f L / M = q_b − 0.0416667; v = (−0.481 − 0.49081) / 2.
    close(h0.actual_com_height_m, 0.209_040_380_833);
    close(h0.actual_com_velocity_mps, -0.485_905);
    close(h0.height_error_m, 0.209_040_380_833 - 0.208_333_333_333);
    close(h0.velocity_error_mps, 0.014_095);
    close(h0.height_error_pct, 0.339_382_8);
    close(h0.velocity_error_pct.expect("V0 is not zero"), 2.819);

    let h1 = &a.hops[1];
    assert_eq!(h1.hop, 1);
    // Touchdown 2 at round(1e9 / 9.81) ns = 0.101936799 s, first seen on tick
    // 102: the hop starts on that tick.
    close(h1.start_s, 0.102);
    close(h1.end_s, 0.102 + HOP_S);
    // Halfway between ticks 202 and 203.
    let p = HopperParams::default();
    let com = |i: u64| {
        let s = state(i);
        (1.25 * s.body_height_m + 0.25 * s.foot_height_m) / p.total_mass_kg()
    };
    let w = 0.5;
    close(h1.actual_com_height_m, com(202) + w * (com(203) - com(202)));
    let v = |i: u64| state(i).body_velocity_mps;
    close(h1.actual_com_velocity_mps, v(202) + w * (v(203) - v(202)));

    let max = a.max_abs_height_error_pct.expect("hops");
    close(
        max,
        h0.height_error_pct.abs().max(h1.height_error_pct.abs()),
    );
}

#[test]
fn run_summary_comes_from_the_last_messages() {
    let a = analyse(&record(), &HopperParams::default()).expect("analyses");
    assert_eq!(
        a.status, "finished",
        "the last command reports the run complete"
    );
    assert_eq!(a.failure, "none");
    assert_eq!(a.ticks, 251);
    assert_eq!(a.messages.states, 251);
    assert_eq!(a.messages.commands, 251);
    assert_eq!(a.messages.plan_requests, 1);
    assert_eq!(a.messages.plans, 3);
    assert_eq!(a.missed_commands, 2);
    assert_eq!(a.rejected_commands, 1);
    assert!(a.recording_complete);
    close(a.plan.v0_mps, -0.5);
    close(a.plan.ground_stiffness_n_per_m, 625.0);
    close(a.plan.hop_duration_s, HOP_S);
    close(a.plan.cost_n2_s, 12.5);
    assert_eq!(a.plan.status, "solved");
}

#[test]
fn a_failed_run_reports_its_failure() {
    let mut r = record();
    if let Some(c) = r.commands.last_mut() {
        c.run_complete = 0;
    }
    if let Some(s) = r.states.last_mut() {
        s.run_status = run_status::FAILED;
        s.failure = failure::STROKE_LIMIT;
    }
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert_eq!(a.status, "failed");
    assert_eq!(a.failure, "stroke limit");
    r.states.truncate(10);
    r.commands.clear();
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert_eq!(a.status, "running");
}

#[test]
fn hops_ending_after_the_last_state_are_skipped_and_counted() {
    let mut r = record();
    // Hop 1 ends at 0.2024 s, after tick 150 (a recording has a command per state).
    r.states.truncate(151);
    r.commands.truncate(151);
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert_eq!(a.hops.len(), 1);
    assert_eq!(a.hops[0].hop, 0);
    assert_eq!(a.incomplete_hops, 1);
    // Ending exactly on the last state still counts, without interpolation.
    r.states.truncate(101);
    r.commands.truncate(101);
    let mut p = plan(1, Plan::SOLVED);
    p.hop_duration_s = 0.1;
    r.plans = vec![p];
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert_eq!(a.hops.len(), 1);
    let s = state(100);
    close(
        a.hops[0].actual_com_height_m,
        s.body_height_m - 0.25 * 0.25 / 1.5,
    );
    close(a.hops[0].actual_com_velocity_mps, s.body_velocity_mps);
    r.states.clear();
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert!(a.hops.is_empty());
    assert_eq!(a.status, "empty");
    assert_eq!(a.max_abs_height_error_pct, None);
}

#[test]
fn zero_desired_velocity_has_no_relative_velocity_error() {
    let mut r = record();
    r.plans = vec![plan(1, Plan::SOLVED)];
    r.plans[0].impact_velocity_mps = 0.0;
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert!(a.hops.iter().all(|h| h.velocity_error_pct.is_none()));
    close(a.hops[0].velocity_error_mps, -0.485_905);
}

#[test]
fn the_controller_mode_defaults_to_ff_fb_and_must_be_known() {
    let mut r = record();
    r.metadata.remove("config");
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert_eq!(a.controller, "ff+fb");
    assert_eq!(a.hops[0].controller, "ff+fb");
    r.metadata.insert(
        "config".into(),
        "[controller]\ncom_kp_n_per_m = 1.0\n".into(),
    );
    let a = analyse(&r, &HopperParams::default()).expect("analyses");
    assert_eq!(a.controller, "ff+fb");
    r.metadata
        .insert("config".into(), "[controller]\nmode = \"pid\"\n".into());
    let e = analyse(&r, &HopperParams::default()).expect_err("unknown mode");
    assert!(matches!(e, ReportError::Config(_)), "{e}");
    assert!(e.to_string().contains("controller.mode"), "{e}");
    r.metadata.insert("config".into(), "[controller\n".into());
    assert!(analyse(&r, &HopperParams::default()).is_err());
}

#[test]
fn no_solved_plan_is_an_error_naming_the_problem() {
    let mut r = record();
    r.plans.retain(|p| p.status != Plan::SOLVED);
    let e = analyse(&r, &HopperParams::default()).expect_err("no solved plan");
    let text = e.to_string();
    assert!(text.contains("no solved plan in run test-run"), "{text}");
    assert!(text.contains("1 plan(s)"), "{text}");
    r.plans.clear();
    r.metadata.clear();
    let e = analyse(&r, &HopperParams::default()).expect_err("no plan");
    assert!(
        matches!(e, ReportError::NoSolvedPlan { plans: 0, .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("no solved plan in the recording"),
        "{e}"
    );
}
