//! `granhop report <run.mcap>`: the hop table, `hops.csv`, `summary.json` and
//! `com.png` of any recording — the same as `granhop run` writes, for runs
//! whose processes were started by hand (on several machines, say).

use super::exit_code;
use anyhow::Context;
use granhop_config::RunConfig;
use granhop_recorder::{read_run, RunRecord};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `granhop report`'s arguments.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The recording.
    mcap: PathBuf,
    /// Output folder (default: the recording's folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl ReportArgs {
    /// Runs `granhop report`; fails when the recorded run did not finish.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let out = self.out.unwrap_or_else(|| {
            self.mcap
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_owned)
        });
        report_run(&self.mcap, &out).map(exit_code)
    }
}

/// Writes `hops.csv` and `summary.json` (with `extra` merged in) of an analysed run.
pub fn write_tables(
    out_dir: &Path,
    analysis: &granhop_report::RunAnalysis,
    extra: serde_json::Value,
) -> Result<(), granhop_report::ReportError> {
    granhop_report::write_hops_csv(&out_dir.join("hops.csv"), analysis)?;
    granhop_report::write_summary_json(&out_dir.join("summary.json"), analysis, extra)
}

/// The run config `record` (read from `mcap`) carries in its `granhop`
/// metadata, with `overrides` applied.
pub fn recorded_config(
    record: &RunRecord,
    mcap: &Path,
    overrides: &[String],
) -> anyhow::Result<RunConfig> {
    let text = record
        .metadata
        .get("config")
        .with_context(|| format!("{} carries no run config", mcap.display()))?;
    let cfg = granhop_config::load_text(text, mcap, Path::new("."), overrides)
        .with_context(|| format!("the run config recorded in {}", mcap.display()))?;
    Ok(cfg)
}

/// Analyses `mcap` into `out_dir`; whether the run finished.
pub fn report_run(mcap: &Path, out_dir: &Path) -> anyhow::Result<bool> {
    let cfg = recorded_config(&read_run(mcap)?, mcap, &[])?;
    let (record, analysis) = granhop_report::analyse_file(mcap, &cfg)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let extra = serde_json::json!({
        "run_id": record.metadata.get("run_id"),
        "recording": mcap.display().to_string(),
    });
    write_tables(out_dir, &analysis, extra)?;
    granhop_report::plot_com(&record, &analysis, &cfg.robot, &out_dir.join("com.png"))?;
    println!("{}", granhop_report::format_hop_table(&analysis));
    println!(
        "wrote {}/{{summary.json, hops.csv, com.png}}",
        out_dir.display()
    );
    if analysis.status == "finished" {
        println!("{}", granhop_report::ending_line(&analysis));
    } else {
        eprintln!("{}", granhop_report::ending_line(&analysis));
    }
    Ok(analysis.status == "finished")
}
