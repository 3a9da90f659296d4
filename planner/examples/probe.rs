use granhop_config::RunConfig;
fn main() {
    let v0: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(-0.2);
    let mut cfg = RunConfig::default();
    if let Ok(t) = std::env::var("TS") { cfg.planner.stance_duration_s = t.parse().unwrap(); }
    if let Ok(t) = std::env::var("DB") { cfg.planner.terminal_foot_height_bounds_m[0] = t.parse().unwrap(); }
    let t = std::time::Instant::now();
    let p = granhop_planner::plan_for(&cfg, v0).unwrap();
    println!("time {:?}", t.elapsed());
    let s = &p.solution;
    println!("{:?} {} viol {} cost {} evals {} starts {}", s.status, s.solver_message, s.max_violation, s.cost_n2_s, s.evaluations, s.starts);
    println!("D {} af {} u {:?}", s.decision.terminal_foot_height_m, s.decision.lift_off_accel_mps2, s.decision.u.0);
    let x = p.formulation.encode(&s.decision);
    let (v, _) = p.formulation.constraints(&x);
    println!("eq {:?}", v.equality);
    let worst = v.inequality.iter().enumerate().filter(|(_, v)| **v > 0.0).take(10).collect::<Vec<_>>();
    println!("ineq violated {:?}", worst);
    let end = s.stance.terminal();
    println!("end {:?}", end);
    let phases: Vec<u8> = s.stance.phases.iter().map(|p| *p as u8).collect();
    println!("phases {:?}", phases.iter().map(|p| p.to_string()).collect::<String>());
}
