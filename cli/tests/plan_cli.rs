//! `granhop plan`: the JSON a user scripts against, and refusals.

mod common;

use common::{granhop, text};

#[test]
fn plan_json_has_the_documented_fields_and_meets_its_constraints() {
    let out = granhop(&["plan", "--v0", "-0.2", "--json"]);
    assert!(out.status.success(), "{}", text(&out));
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    for field in [
        "u_coefficients",
        "t_s",
        "lift_off_force_n",
        "lift_off_duration_s",
        "k_g",
        "m_b",
        "m_f",
        "v0",
        "q_b0",
        "status",
    ] {
        assert!(plan.get(field).is_some(), "missing {field}");
    }
    assert_eq!(plan["status"], "solved");
    assert_eq!(plan["u_coefficients"].as_array().map(Vec::len), Some(5));
    assert_eq!(
        plan["k_g"].as_f64().map(|k| (k - 625.0).abs() < 1e-9),
        Some(true)
    );
    assert!(plan["max_violation"].as_f64().expect("violation") <= 1e-6);
}

#[test]
fn infeasible_plan_exits_non_zero_and_says_why() {
    // V0 = -4 m/s with the default ±90 N motor has no plan (docs/PLANNER.md).
    let out = granhop(&["plan", "--v0", "-4"]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        text(&out).contains("no feasible plan for V0 = -4 m/s"),
        "{}",
        text(&out)
    );
}

#[test]
fn positive_impact_velocity_is_a_config_error() {
    let out = granhop(&["plan", "--v0", "0.5"]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("hop.impact_velocity_mps = 0.5"),
        "{}",
        text(&out)
    );
}
