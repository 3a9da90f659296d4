//! `granhop run`: the launcher's main job, from config to report.

use super::place::DemPlace;
use crate::launch::{fresh_run_id, interrupt_flag, launch, Ending, LaunchSpec};
use crate::live_args::LiveArgs;
use granhop_recorder::live::LiveAddress;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `granhop run`'s arguments.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Run configuration (TOML).
    config: PathBuf,
    #[command(flatten)]
    place: DemPlace,
    /// Override a config value, e.g. `--set hop.impact_velocity_mps=-1`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// The live view.
    #[command(flatten)]
    live: LiveArgs,
}

impl RunArgs {
    /// Runs `granhop run`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let (out_dir, bed_cache) = self.place.resolve(&self.config, "run");
        run(
            &self.config,
            out_dir,
            bed_cache,
            self.overrides,
            self.live.address(),
        )
    }
}

/// `granhop run`: prepares a DEM bed (and ground) where the config needs one,
/// starts the four processes, waits for the run's end, and writes the report
/// (summary, hop table, plot) from the recording; the exit code says how the
/// run ended.
pub fn run(
    config: &Path,
    out_dir: PathBuf,
    bed_cache: PathBuf,
    overrides: Vec<String>,
    live: Option<LiveAddress>,
) -> anyhow::Result<ExitCode> {
    let mut overrides = overrides;
    let mut cfg = granhop_config::load(config, &overrides)?;
    let mut expected_sim_time_s = None;
    if cfg.ground.world == granhop_config::GroundWorld::Dem {
        // Settled (and the ground calibrated) here, with progress bars, so the
        // children only load them; what they learn is passed on as overrides.
        overrides.extend(granhop_lab::bed_prep::prepare_dem_run(&cfg, &bed_cache)?);
        cfg = granhop_config::load(config, &overrides)?;
        // The bar's length: the planned hops (the planner process answers the same).
        expected_sim_time_s = granhop_planner::plan_for(&cfg, cfg.hop.impact_velocity_mps)
            .ok()
            .map(|p| f64::from(cfg.run.hops) * p.hop_duration_s());
    }
    let spec = LaunchSpec {
        config: config.to_owned(),
        overrides,
        out_dir: out_dir.clone(),
        run_id: fresh_run_id(config),
        bed_cache,
        expected_sim_time_s,
        live: live.clone(),
    };
    if let Some(live) = &live {
        eprintln!(
            "live view: ws://{}:{} (Foxglove: Open connection → Foxglove WebSocket)",
            live.host, live.port
        );
    }
    let flag = interrupt_flag()?;
    let started = std::time::Instant::now();
    let ending = launch(&spec, &flag)?;
    let wall_s = started.elapsed().as_secs_f64();
    let mcap = out_dir.join("run.mcap");
    let analysed = granhop_report::analyse_file(&mcap, &cfg).and_then(|(record, analysis)| {
        let extra = serde_json::json!({
            "run_id": spec.run_id,
            "config": config.display().to_string(),
            "wall_time_s": wall_s,
            "ending": format!("{ending:?}"),
        });
        super::report::write_tables(&out_dir, &analysis, extra)?;
        Ok((record, analysis))
    });
    match (&ending, analysed) {
        (Ending::Completed, Ok((record, analysis))) => {
            granhop_report::plot_com(&record, &analysis, &cfg.robot, &out_dir.join("com.png"))?;
            println!("{}", granhop_report::format_hop_table(&analysis));
            println!(
                "wrote {}/{{run.mcap, summary.json, hops.csv, com.png}} in {wall_s:.2} s",
                out_dir.display()
            );
            if analysis.status == "finished" {
                println!("{}", granhop_report::ending_line(&analysis));
                Ok(ExitCode::SUCCESS)
            } else {
                eprintln!("error: {}", granhop_report::ending_line(&analysis));
                Ok(ExitCode::FAILURE)
            }
        }
        (Ending::Completed, Err(e)) => {
            Err(anyhow::Error::from(e).context("analysing the recording"))
        }
        (Ending::ProcessFailed { process, reason }, analysed) => {
            eprintln!(
                "error: {process} {reason}; run stopped (recording so far: {})",
                recording_so_far(&mcap, &analysed)
            );
            Ok(ExitCode::FAILURE)
        }
        (Ending::Interrupted, analysed) => {
            eprintln!(
                "interrupted: all processes stopped (recording so far: {})",
                recording_so_far(&mcap, &analysed)
            );
            Ok(ExitCode::from(130))
        }
    }
}

/// What the recording of a run that stopped early holds: how far its states
/// reach, whether the recorder closed it, and what the report says is missing.
fn recording_so_far<E: std::fmt::Display>(
    mcap: &std::path::Path,
    analysed: &Result<(granhop_recorder::RunRecord, granhop_report::RunAnalysis), E>,
) -> String {
    match analysed {
        Ok((record, analysis)) => {
            let until_s = record
                .states
                .last()
                .map_or(0.0, |s| s.sim_time_ns as f64 * 1e-9);
            let closed = if record.complete {
                "closed"
            } else {
                "not closed: read up to its last whole chunk"
            };
            format!(
                "{}: {} state(s) to t = {until_s:.3} s, {closed}; {}",
                mcap.display(),
                record.states.len(),
                granhop_report::ending_line(analysis)
            )
        }
        Err(e) => format!("{} (unreadable: {e})", mcap.display()),
    }
}
