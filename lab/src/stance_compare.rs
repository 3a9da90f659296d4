//! `granhop stance-compare <run>`: the foot's ground force of a recorded DEM
//! run against the RFT spring's under the same motor forces (the recorded
//! applied force of every tick, replayed through the planner's spring world),
//! over the first hop's stance, and the planner's `k_g` against the stiffness
//! the DEM shows while the foot yields. Writes `stance_compare.csv`,
//! `stance_compare.json` and `stance_compare.png` into the run's folder.

use anyhow::{bail, Context};
use granhop_config::{GroundWorld, RunConfig};
use granhop_report::{plot_stance_force, StanceForce, StanceSample};
use granhop_sim::{HopWorld, RftWorld};
use std::path::Path;

/// A foot moving down faster than this, m/s, is yielding (fit samples).
const YIELDING_SPEED_MPS: f64 = 0.01;

/// Compares the run in `run_dir` (its `run.mcap`) and writes the outputs there.
pub fn stance_compare(run_dir: &Path) -> anyhow::Result<()> {
    let mcap = run_dir.join("run.mcap");
    let record = granhop_recorder::reader::read_run(&mcap)
        .with_context(|| format!("reading {}", mcap.display()))?;
    let text = record
        .metadata
        .get("config")
        .context("the recording has no run config in its metadata")?;
    let mut cfg: RunConfig = toml::from_str(text).context("the recorded run config")?;
    if cfg.ground.world != GroundWorld::Dem {
        bail!("{} is not a run on DEM ground", mcap.display());
    }
    let planner_k = cfg.planner_ground()?.stiffness_n_per_m;
    cfg.ground.world = GroundWorld::Rft;
    let mut rft = RftWorld::new(&cfg)?;
    let stance_end_ns = (cfg.planner.stance_duration_s * 1e9).round() as u64;
    let mut samples = Vec::new();
    // State k + 1 carries the force applied over tick k.
    for state in record.states.iter().skip(1) {
        if state.sim_time_ns > stance_end_ns || rft.tick(state.applied_force_n).is_err() {
            break;
        }
        let r = rft.robot_state();
        samples.push(StanceSample {
            t_s: state.sim_time_ns as f64 * 1e-9,
            dem: (state.foot_height_m, state.ground_force_n),
            rft: (r.foot_height_m, r.ground_force_n),
        });
    }
    let yielding: Vec<(f64, f64)> = record
        .states
        .iter()
        .skip(1)
        .take(samples.len())
        .filter(|s| s.foot_velocity_mps < -YIELDING_SPEED_MPS && s.foot_height_m < 0.0)
        .map(|s| (-s.foot_height_m, s.ground_force_n))
        .collect();
    if yielding.is_empty() {
        bail!("the foot never yielded in the first stance: nothing to fit");
    }
    // F = k d through the origin, least squares.
    let dem_k = yielding.iter().map(|(d, f)| d * f).sum::<f64>()
        / yielding.iter().map(|(d, _)| d * d).sum::<f64>();
    let mean = |f: &dyn Fn(&StanceSample) -> f64| {
        samples.iter().map(f).sum::<f64>() / samples.len().max(1) as f64
    };
    let (dem_mean, rft_mean) = (mean(&|s| s.dem.1), mean(&|s| s.rft.1));
    let deepest = |f: &dyn Fn(&StanceSample) -> f64| samples.iter().map(f).fold(0.0, f64::min);
    let area_cm2 = cfg.robot.foot_area_m2() * 1e4;
    let summary = serde_json::json!({
        "run": run_dir.display().to_string(),
        "stance_ticks": samples.len(),
        "planner_stiffness_n_per_m": planner_k,
        "dem_yielding_stiffness_n_per_m": dem_k,
        "stiffness_ratio_dem_over_planner": dem_k / planner_k,
        "dem_alpha_z_equivalent_n_per_cm3": dem_k / 100.0 / area_cm2,
        "yielding_samples": yielding.len(),
        "mean_ground_force_dem_n": dem_mean,
        "mean_ground_force_rft_n": rft_mean,
        "deepest_foot_height_dem_m": deepest(&|s| s.dem.0),
        "deepest_foot_height_rft_m": deepest(&|s| s.rft.0),
    });
    std::fs::write(
        run_dir.join("stance_compare.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    let mut csv = csv::Writer::from_path(run_dir.join("stance_compare.csv"))?;
    csv.write_record([
        "t_s",
        "dem_foot_height_m",
        "dem_ground_force_n",
        "rft_foot_height_m",
        "rft_ground_force_n",
    ])?;
    for s in &samples {
        csv.write_record([s.t_s, s.dem.0, s.dem.1, s.rft.0, s.rft.1].map(|v| v.to_string()))?;
    }
    csv.flush()?;
    plot_stance_force(
        &StanceForce {
            title: format!(
                "First stance, V0 = {} m/s, {:.0} cm² foot: DEM against the RFT spring",
                cfg.hop.impact_velocity_mps, area_cm2
            ),
            samples,
            planner_stiffness_n_per_m: planner_k,
            dem_stiffness_n_per_m: dem_k,
        },
        &run_dir.join("stance_compare.png"),
    )?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}
