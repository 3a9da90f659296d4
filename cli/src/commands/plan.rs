//! `granhop plan`: solve one stance plan and print it.

use super::exit_code;
use granhop_planner::{plan_for, PlanStatus};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `granhop plan`'s arguments.
#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Impact velocity V0 in m/s (≤ 0).
    #[arg(long, allow_hyphen_values = true)]
    v0: f64,
    /// Run configuration (default: the thesis's values).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override a config value.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Include the stance trajectory samples in the JSON.
    #[arg(long)]
    samples: bool,
    /// Also draw the plan (heights, velocities, motor force; thesis Fig. 4.4)
    /// to this PNG, with an SVG of the same stem next to it.
    #[arg(long, value_name = "PATH.png")]
    plot: Option<PathBuf>,
}

impl PlanArgs {
    /// Runs `granhop plan`; fails when no feasible plan was found.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        print_plan(
            self.config.as_deref(),
            &self.overrides,
            self.v0,
            self.json,
            self.samples,
            self.plot.as_deref(),
        )
        .map(exit_code)
    }
}

/// Solves a plan for `v0` with the config at `config` (or the defaults) and prints
/// it, as JSON when `as_json`; the trajectory samples are included with `samples`.
/// With `plot`, the plan is also drawn there (a `.png`, with an SVG next to it;
/// see [`granhop_report::plot_plan`]), infeasible or not. Returns whether a feasible
/// plan was found.
pub fn print_plan(
    config: Option<&Path>,
    overrides: &[String],
    v0: f64,
    as_json: bool,
    samples: bool,
    plot: Option<&Path>,
) -> anyhow::Result<bool> {
    let cfg = match config {
        Some(path) => granhop_config::load(path, overrides)?,
        None => granhop_config::load_defaults(overrides)?,
    };
    let mut checked = cfg.clone();
    checked.hop.impact_velocity_mps = v0;
    checked.validate()?;
    let started = Instant::now();
    let planned = plan_for(&cfg, v0)?;
    let solve_time_s = started.elapsed().as_secs_f64();
    let report = planned.report();
    let solved = report.status == PlanStatus::Solved;
    if as_json {
        let mut value = serde_json::to_value(&report)?;
        value["solve_time_s"] = json!(solve_time_s);
        if samples {
            let s = &planned.solution.stance;
            let tick = planned.formulation.model.tick_s;
            value["stance_samples"] = json!({
                "t_s": (0..s.states.len()).map(|k| k as f64 * tick).collect::<Vec<_>>(),
                "body_height_m": s.states.iter().map(|x| x.body_height_m).collect::<Vec<_>>(),
                "foot_height_m": s.states.iter().map(|x| x.foot_height_m).collect::<Vec<_>>(),
                "body_velocity_mps": s.states.iter().map(|x| x.body_velocity_mps).collect::<Vec<_>>(),
                "foot_velocity_mps": s.states.iter().map(|x| x.foot_velocity_mps).collect::<Vec<_>>(),
                "motor_force_n": s.forces_n,
                "ground_phase": s.phases.iter().map(|p| *p as u8).collect::<Vec<_>>(),
            });
        }
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        println!(
            "V0 = {} m/s: {:?} ({})",
            report.v0, report.status, report.solver_message
        );
        println!(
            "  u(t) coefficients [N, N/s, …]: {:?}",
            report.u_coefficients
        );
        println!(
            "  D = {:.4} m, a_f = {:.2} m/s², C = {:.4} m, E = {:.4} m/s",
            report.terminal_foot_height_m,
            report.lift_off_accel_mps2,
            report.terminal_body_height_m,
            report.terminal_body_velocity_mps
        );
        println!(
            "  lift-off {:.2} N for {:.4} s; hop {:.4} s; cost {:.3} N²s; violation {:.2e}; {:.1} ms",
            report.lift_off_force_n,
            report.lift_off_duration_s,
            report.hop_duration_s,
            report.cost_n2_s,
            report.max_violation,
            solve_time_s * 1e3
        );
    }
    if let Some(png) = plot {
        granhop_report::plot_plan(&planned, png)?;
        let note = format!(
            "  plot: {} and {}",
            png.display(),
            png.with_extension("svg").display()
        );
        // Keep stdout pure JSON.
        if as_json {
            eprintln!("{note}");
        } else {
            println!("{note}");
        }
    }
    if !solved {
        eprintln!(
            "error: no feasible plan for V0 = {v0} m/s (largest violation {:.3e}); \
             change planner.terminal_foot_height_m / planner.lift_off_accel_mps2 or let them be optimised",
            report.max_violation
        );
    }
    Ok(solved)
}
