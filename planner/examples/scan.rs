use granhop_config::RunConfig;
fn main() {
    let v0: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(-4.0);
    for (rm, hm, lim, ts) in [(0.0, 0.0, 90.0, 0.3), (0.03, 0.2, 150.0, 0.3), (0.03, 0.2, 90.0, 0.5), (0.0,0.0,200.0,0.3), (0.03,0.2,300.0,0.3)] {
        let mut cfg = RunConfig::default();
        cfg.planner.rest_margin_s = rm;
        cfg.planner.holding_force_margin = hm;
        cfg.robot.motor_force_limit_n = lim;
        cfg.planner.stance_duration_s = ts;
        cfg.planner.lift_off_accel_bounds_mps2[1] = lim / 0.25 - 10.0;
        let p = granhop_planner::plan_for(&cfg, v0).unwrap();
        let s = &p.solution;
        let x = p.formulation.encode(&s.decision);
        let (v, _) = p.formulation.constraints(&x);
        let worst: Vec<_> = v.inequality.iter().enumerate().filter(|(_, v)| **v > 1e-9).map(|(i, v)| (i, (*v * 1e4).round() / 1e4)).take(6).collect();
        println!("rm {rm} hm {hm} lim {lim} ts {ts}: {:?} viol {:.2e} D {:.3} a {:.1} eq {:?} ineq {:?}", s.status, s.max_violation, s.decision.terminal_foot_height_m, s.decision.lift_off_accel_mps2, v.equality, worst);
    }
}
