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

#[test]
fn the_bed_depth_bounds_the_foot_and_a_bed_too_shallow_is_named() {
    let mut cfg = RunConfig::default();
    // Unbounded, the plan's foot ends near 6.3 cm deep; a 9 cm bed holds it at 6 cm.
    cfg.planner.bed_depth_m = Some(0.09);
    let s = plan_for(&cfg, -0.2).expect("config").solution;
    assert_eq!(s.status, PlanStatus::Solved, "{}", s.solver_message);
    let floor = -(0.09 - cfg.planner.bed_floor_margin_m);
    assert!(s
        .stance
        .states
        .iter()
        .all(|x| x.foot_height_m >= floor - 1e-9));
    assert!((s.decision.terminal_foot_height_m - floor).abs() < 1e-9);
    cfg.planner.bed_depth_m = Some(0.04);
    let s = plan_for(&cfg, -0.2).expect("config").solution;
    assert_eq!(s.status, PlanStatus::Infeasible);
    assert!(
        s.solver_message.contains("no plan fits the bed"),
        "{}",
        s.solver_message
    );
}

#[test]
fn a_warm_started_re_plan_from_a_measured_touchdown_meets_its_constraints() {
    let cfg = RunConfig::default();
    let nominal = plan(-0.2);
    let mut start = crate::stance::StanceStart::nominal(&cfg.robot, -0.2);
    start.surface_height_m = -0.003;
    start.state.foot_height_m = -0.0035;
    start.state.body_height_m = cfg.robot.leg_length_m - 0.0036;
    start.state.body_velocity_mps = -0.23;
    start.state.foot_velocity_mps = -0.21;
    let cold = plan_from(&cfg, -0.2, start, None).expect("config").solution;
    let warm = plan_from(&cfg, -0.2, start, Some(&nominal.solution.decision))
        .expect("config")
        .solution;
    for s in [&cold, &warm] {
        assert_eq!(s.status, PlanStatus::Solved, "{}", s.solver_message);
        assert_eq!(s.stance.states[0], start.state);
    }
    assert!(
        warm.evaluations < cold.evaluations,
        "{} vs {}",
        warm.evaluations,
        cold.evaluations
    );
    assert!((warm.cost_n2_s - cold.cost_n2_s).abs() < 1e-5 * cold.cost_n2_s);
}
