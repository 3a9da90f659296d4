use super::*;

fn plan(v0: f64) -> Planned {
    plan_for(&RunConfig::default(), v0).expect("config")
}

#[test]
fn thesis_hop_at_minus_0_2_meets_its_constraints_to_1e_6() {
    let planned = plan(-0.2);
    let s = &planned.solution;
    assert_eq!(s.status, PlanStatus::Solved, "{}", s.solver_message);
    assert!(s.max_violation <= 1e-6, "violation {}", s.max_violation);
    let end = s.stance.terminal();
    assert!((end.foot_height_m - s.decision.terminal_foot_height_m).abs() <= 1e-6);
    assert!(end.foot_velocity_mps.abs() <= 1e-6);
    assert!((end.body_height_m - s.lift_off.stance_end_body_height_m).abs() <= 1e-6);
    assert!((end.body_velocity_mps - s.lift_off.stance_end_body_velocity_mps).abs() <= 1e-6);
    let limit = RunConfig::default().robot.motor_force_limit_n;
    assert!(s.stance.forces_n.iter().all(|f| f.abs() <= limit));
}

#[test]
fn plans_exist_across_the_thesis_impact_velocities() {
    for v0 in [0.0, -0.5, -1.0, -2.0] {
        let s = plan(v0).solution;
        assert_eq!(
            s.status,
            PlanStatus::Solved,
            "v0 = {v0}: {} (violation {})",
            s.solver_message,
            s.max_violation
        );
    }
}

#[test]
fn a_badly_fixed_depth_and_lift_off_is_reported_infeasible() {
    let mut cfg = RunConfig::default();
    cfg.planner.optimise_terminal_foot_height = false;
    cfg.planner.optimise_lift_off_accel = false;
    cfg.planner.terminal_foot_height_m = -0.04;
    cfg.planner.lift_off_accel_mps2 = 20.0;
    let s = plan_for(&cfg, -0.2).expect("config").solution;
    assert_eq!(s.status, PlanStatus::Infeasible);
    assert!(s.max_violation > 1e-6);
}

#[test]
fn message_samples_follow_the_stance_and_carry_the_plan() {
    let planned = plan(-1.0);
    let msg = planned.to_message(3, 2, 0);
    assert_eq!(msg.status, Plan::SOLVED);
    assert_eq!((msg.seq, msg.request_seq), (3, 2));
    let stance = &planned.solution.stance;
    assert!(msg.sample_count as usize > stance.states.len());
    let p = RunConfig::default().robot;
    assert_eq!(msg.com_height_m[0], stance.states[0].com_height_m(&p));
    assert_eq!(msg.motor_force_n[10], stance.forces_n[10]);
    assert!((msg.hop_duration_s - planned.hop_duration_s()).abs() < 1e-15);
}
