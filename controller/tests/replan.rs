//! The controller law re-planning at every touchdown, against the RFT world in
//! process (the planner called directly where the process would answer over
//! the bus): the hops stay exact and the commands bitwise reproducible; a
//! re-plan that never comes, or comes after its due tick, is counted and the
//! previous plan kept; the thesis's one-plan rule asks for nothing.

use granhop_bus::{MotorCommand, Plan, RobotState};
use granhop_config::{ComFeedback, ControllerMode, HopRule, ReplanRule, RunConfig};
use granhop_controller::Controller;
use granhop_planner::{plan_for, plan_from, request_start};
use granhop_sim::{HopWorld, RftWorld};

/// How the test's planner answers a request.
#[derive(Clone, Copy, PartialEq)]
enum Answer {
    /// Before its due tick.
    OnTime,
    /// Never.
    Never,
    /// Only after its due tick (one tick after the request) has passed.
    Late,
}

struct Run {
    states: Vec<RobotState>,
    commands: Vec<MotorCommand>,
    plans: Vec<Plan>,
}

fn five_hops() -> RunConfig {
    let mut cfg = RunConfig::default();
    cfg.run.hops = 5;
    cfg
}

/// Lockstep on the RFT world until the controller reports the hops complete.
fn run(cfg: &RunConfig, answer: Answer) -> Run {
    let v0 = cfg.hop.impact_velocity_mps;
    let mut law = Controller::new(
        cfg.controller.clone(),
        cfg.robot,
        cfg.timing.control_period_s(),
        cfg.run.hops,
        v0,
    );
    let first = plan_for(cfg, v0).expect("plan").to_message(0, 0, 0);
    law.set_plan(&first);
    let mut world = RftWorld::new(cfg).expect("world");
    let mut out = Run {
        states: Vec::new(),
        commands: Vec::new(),
        plans: vec![first],
    };
    // A late answer and the state count at which it comes.
    let mut late: Option<(Plan, u64)> = None;
    for seq in 0..5000u64 {
        let mut state = HopWorld::robot_state(&world);
        state.seq = seq;
        if let Some((plan, at)) = late {
            if seq >= at {
                law.offer_plan(&plan);
                late = None;
            }
        }
        let command = law.on_state(&state);
        if let Some(request) = law.take_request() {
            let planned = plan_from(cfg, v0, request_start(&request), None).expect("plan");
            let plan_seq = out.plans.len() as u64;
            let plan = planned.to_message(plan_seq, request.seq, request.sim_time_ns);
            out.plans.push(plan);
            match answer {
                Answer::OnTime => law.offer_plan(&plan),
                Answer::Late => {
                    late = Some((
                        plan,
                        seq + 1 + u64::from(cfg.controller.plan_deadline_ticks),
                    ))
                }
                Answer::Never => {}
            }
        }
        out.states.push(state);
        out.commands.push(command);
        if command.run_complete == 1 {
            return out;
        }
        HopWorld::tick(&mut world, command.force_n).expect("tick");
    }
    panic!("the hops did not complete");
}

/// The CoM height error of each hop at its planned end against the periodic
/// hop's `m_b L / M`, %, each hop measured against the plan it followed.
fn height_errors(cfg: &RunConfig, run: &Run) -> Vec<f64> {
    let p = &cfg.robot;
    let desired = p.body_mass_kg * p.leg_length_m / p.total_mass_kg();
    let mut errors = Vec::new();
    for hop in 0..cfg.run.hops {
        let in_hop: Vec<&MotorCommand> =
            run.commands.iter().filter(|c| c.hop_index == hop).collect();
        let (Some(first), Some(last)) = (in_hop.first(), in_hop.last()) else {
            continue;
        };
        let plan = &run.plans[last.plan_seq as usize];
        let end_ns = first.sim_time_ns + (plan.hop_duration_s * 1e9) as u64;
        let Some(i) = run.states.iter().position(|s| s.sim_time_ns >= end_ns) else {
            continue;
        };
        let (a, b) = (&run.states[i - 1], &run.states[i]);
        let w = (end_ns - a.sim_time_ns) as f64 / (b.sim_time_ns - a.sim_time_ns) as f64;
        let com = |s: &RobotState| s.centre_of_mass(p).0;
        let actual = com(a) + w * (com(b) - com(a));
        errors.push((actual - desired) / desired * 100.0);
    }
    errors
}

#[test]
fn a_plan_per_touchdown_keeps_every_hop_exact_and_reproducible() {
    let cfg = five_hops();
    let a = run(&cfg, Answer::OnTime);
    assert_eq!(a.plans.len(), 5, "one plan per hop");
    let last = a.commands.last().expect("commands");
    assert_eq!((last.plan_seq, last.missed_plans), (4, 0));
    let errors = height_errors(&cfg, &a);
    assert!(errors.len() >= 4, "{errors:?}");
    assert!(errors.iter().all(|e| e.abs() < 0.05), "{errors:?}");
    let b = run(&cfg, Answer::OnTime);
    let bits = |r: &Run| -> Vec<u64> { r.commands.iter().map(|c| c.force_n.to_bits()).collect() };
    assert_eq!(bits(&a), bits(&b), "bitwise the same commands");
}

#[test]
fn a_missing_or_late_plan_is_counted_and_the_previous_one_kept() {
    let cfg = five_hops();
    for answer in [Answer::Never, Answer::Late] {
        let r = run(&cfg, answer);
        let last = r.commands.last().expect("commands");
        assert_eq!(last.plan_seq, 0, "the first plan throughout");
        assert_eq!(last.missed_plans, 4, "each later hop's re-plan missed");
        // On the planner's own ground the first plan still hops well.
        let errors = height_errors(&cfg, &r);
        assert!(errors.iter().all(|e| e.abs() < 1.0), "{errors:?}");
    }
}

#[test]
fn one_plan_asks_for_none_and_the_fixed_period_starts_hops_on_the_clock() {
    let mut cfg = five_hops();
    cfg.controller.replan = ReplanRule::Once;
    cfg.controller.hop_rule = HopRule::FixedPeriod;
    let r = run(&cfg, Answer::OnTime);
    assert_eq!(r.plans.len(), 1);
    let period_ns = (r.plans[0].hop_duration_s * 1e9) as u64;
    let tick_ns = cfg.timing.control_period_ns();
    let starts: Vec<u64> = (1..cfg.run.hops)
        .filter_map(|h| r.commands.iter().find(|c| c.hop_index == h))
        .map(|c| c.sim_time_ns)
        .collect();
    assert_eq!(starts.len(), 4);
    let mut previous = 0;
    for start in starts {
        let gap = start - previous;
        assert!(
            gap >= period_ns && gap < period_ns + tick_ns,
            "hop period {gap} ns"
        );
        previous = start;
    }
}

#[test]
fn the_hop_end_feedback_corrects_a_ground_stiffer_than_planned() {
    let mut cfg = five_hops();
    cfg.ground.world_stiffness_scale = 1.2;
    let mut worst = |mode, feedback| {
        cfg.controller.mode = mode;
        cfg.controller.com_feedback = feedback;
        let errors = height_errors(&cfg, &run(&cfg, Answer::OnTime));
        assert!(errors.len() >= 4, "{errors:?}");
        errors.iter().fold(0.0_f64, |m, e| m.max(e.abs()))
    };
    let ff = worst(ControllerMode::Feedforward, ComFeedback::Pd);
    let hop_end = worst(ControllerMode::FeedforwardFeedback, ComFeedback::HopEnd);
    assert!(ff > 0.5, "the stiffer ground puts FF off its plan: {ff} %");
    assert!(hop_end < ff / 3.0, "FF {ff} %, FF+FB hop-end {hop_end} %");
}
