//! The SQP's optima against NLopt's, for the impact velocities of the thesis
//! (default config) and −4 m/s with the 150 N motor of
//! `configs/five_hops_rft_v4.toml`.
//!
//! `tests/data/nlopt_optima.csv` holds, per case, the solution of the NLopt
//! 2.7.1 SLSQP solver this planner used before (nlopt crate 0.8, at commit
//! 2a20c53, `granhop plan --json`): `nlopt_*` with its stopping rules then
//! (`xtol_rel` 1e-10, `ftol_rel` 1e-12), `converged_*` with them tightened to
//! 1e-14 and 1e-16 (the optimum NLopt converges to; at V0 = 0 the default rules
//! stopped 1.2e-8 N²s short of it, with the terminal state 2e-6 away).
//! Cost and terminal state (`D`, `C`, `E`) must agree within 1e-6 relative of
//! the converged optimum, and the cost also of the default solve.

use granhop_config::RunConfig;
use granhop_planner::{plan_for, PlanStatus};
use std::path::Path;

#[derive(serde::Deserialize)]
struct Reference {
    config: String,
    impact_velocity_mps: f64,
    nlopt_cost_n2_s: f64,
    converged_cost_n2_s: f64,
    converged_terminal_foot_height_m: f64,
    converged_terminal_body_height_m: f64,
    converged_terminal_body_velocity_mps: f64,
}

const TOLERANCE: f64 = 1e-6;

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn optima_equal_nlopts_within_1e_6() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut reader =
        csv::Reader::from_path(root.join("tests/data/nlopt_optima.csv")).expect("reference CSV");
    let mut cases = 0;
    for row in reader.deserialize() {
        let r: Reference = row.expect("a reference row");
        let cfg = if r.config == "defaults" {
            RunConfig::default()
        } else {
            granhop_config::load(&root.join("..").join(&r.config), &[]).expect("config")
        };
        let planned = plan_for(&cfg, r.impact_velocity_mps).expect("plan");
        let s = &planned.solution;
        let case = format!("{} V0 = {}", r.config, r.impact_velocity_mps);
        assert_eq!(s.status, PlanStatus::Solved, "{case}: {}", s.solver_message);
        let checks = [
            ("cost", s.cost_n2_s, r.converged_cost_n2_s),
            ("cost (default NLopt)", s.cost_n2_s, r.nlopt_cost_n2_s),
            (
                "terminal foot height D",
                s.decision.terminal_foot_height_m,
                r.converged_terminal_foot_height_m,
            ),
            (
                "terminal body height C",
                s.lift_off.stance_end_body_height_m,
                r.converged_terminal_body_height_m,
            ),
            (
                "terminal body velocity E",
                s.lift_off.stance_end_body_velocity_mps,
                r.converged_terminal_body_velocity_mps,
            ),
        ];
        for (what, got, want) in checks {
            assert!(
                relative(got, want) <= TOLERANCE,
                "{case}: {what} {got} vs NLopt's {want} ({:.1e} relative)",
                relative(got, want)
            );
        }
        cases += 1;
    }
    assert_eq!(cases, 6, "every reference case checked");
}
