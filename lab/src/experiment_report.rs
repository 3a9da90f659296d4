//! The results of `granhop experiment`, read from each trial's
//! `summary.json` and `run.mcap`: `trials.csv` (one row per trial),
//! `foot_errors.csv` and `error_vs_foot.png` (thesis Fig. 4.8: |η| of the
//! single hops over all impact velocities and seeds, per foot size),
//! `v0_errors.csv` and `error_vs_v0.png` (Fig. 4.7, the reference foot),
//! `multi_hop_errors.csv` and `multi_hop_errors.png` (Fig. 4.10: terminal CoM
//! errors after the multi-hop runs), CoM trajectories of FF+FB and FF against
//! the plan laid on FF+FB's hops (`com_hops<N>_v0_<V0>.png`, Fig. 4.6 and
//! 4.9) and `experiment.json`.

use crate::experiment_config::ExperimentConfig;
use crate::hop_trial::Trial;
use anyhow::Context;
use granhop_config::{ControllerMode, RunConfig};
use granhop_report::{
    analyse_file, plot_com_runs, plot_error_bars, ErrorBarFigure, ErrorBarPanel, ErrorBarSeries,
};
use std::path::Path;

/// What a trial's summary says.
struct Outcome<'a> {
    trial: &'a Trial,
    status: String,
    failure: String,
    hops_done: usize,
    /// The last complete hop's (η %, velocity error %, height error m,
    /// velocity error m/s).
    last: Option<(f64, f64, f64, f64)>,
    wall_s: f64,
}

impl Outcome<'_> {
    /// Whether every hop of the trial finished.
    fn complete(&self) -> bool {
        self.status == "finished" && self.hops_done == self.trial.spec.hops as usize
    }
}

fn outcome(trial: &Trial) -> Option<Outcome<'_>> {
    let s = trial.summary()?;
    let hops = s["hops"].as_array().cloned().unwrap_or_default();
    let last = hops.last().and_then(|h| {
        Some((
            h["height_error_pct"].as_f64()?,
            h["velocity_error_pct"].as_f64().unwrap_or(f64::NAN),
            h["height_error_m"].as_f64()?,
            h["velocity_error_mps"].as_f64()?,
        ))
    });
    Some(Outcome {
        trial,
        status: s["status"].as_str().unwrap_or("unknown").to_owned(),
        failure: s["failure"].as_str().unwrap_or("").to_owned(),
        hops_done: hops.len(),
        last,
        wall_s: s["wall_time_s"].as_f64().unwrap_or(f64::NAN),
    })
}

/// Mean and sample standard deviation (0 for one value); `None` if empty.
fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    let n = values.len() as f64;
    if values.is_empty() {
        return None;
    }
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some((mean, var.sqrt()))
}

/// Writes every table and figure of the experiment into `out_dir`.
pub fn write_results(
    cfg: &ExperimentConfig,
    all: &[Trial],
    out_dir: &Path,
    (wall_s, scheduler): (f64, &str),
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out_dir)?;
    let outcomes: Vec<Outcome<'_>> = all.iter().filter_map(outcome).collect();
    write_trials_csv(&out_dir.join("trials.csv"), &outcomes)?;
    let single: Vec<&Outcome<'_>> = outcomes.iter().filter(|o| o.trial.spec.hops == 1).collect();
    let multi: Vec<&Outcome<'_>> = outcomes.iter().filter(|o| o.trial.spec.hops > 1).collect();
    let foot_rows = foot_errors(cfg, &single);
    write_csv(
        &out_dir.join("foot_errors.csv"),
        &[
            "foot_side_m",
            "controller",
            "trials",
            "complete",
            "mean_abs_eta_pct",
            "sd_abs_eta_pct",
            "max_abs_eta_pct",
        ],
        &foot_rows,
    )?;
    let v0_rows = v0_errors(cfg, &single, |o| (o.last.map(|l| l.0), o.last.map(|l| l.3)));
    write_csv(
        &out_dir.join("v0_errors.csv"),
        &[
            "v0_mps",
            "controller",
            "complete",
            "mean_eta_pct",
            "sd_eta_pct",
            "mean_velocity_error_mps",
            "sd_velocity_error_mps",
        ],
        &v0_rows,
    )?;
    let multi_rows = v0_errors(cfg, &multi, |o| (o.last.map(|l| l.2), o.last.map(|l| l.3)));
    write_csv(
        &out_dir.join("multi_hop_errors.csv"),
        &[
            "v0_mps",
            "controller",
            "complete",
            "mean_height_error_m",
            "sd_height_error_m",
            "mean_velocity_error_mps",
            "sd_velocity_error_mps",
        ],
        &multi_rows,
    )?;
    write_figures(cfg, &foot_rows, &v0_rows, &multi_rows, out_dir)?;
    write_com_plots(cfg, &outcomes, out_dir)?;
    let summary = serde_json::json!({
        "run_config": cfg.run_config.display().to_string(),
        "trials": all.len(),
        "with_summary": outcomes.len(),
        "complete": outcomes.iter().filter(|o| o.complete()).count(),
        "failed": outcomes.iter().filter(|o| !o.complete()).map(|o| serde_json::json!({
            "dir": o.trial.dir.display().to_string(), "status": o.status, "failure": o.failure,
            "hops_done": o.hops_done,
        })).collect::<Vec<_>>(),
        "wall_time_s": wall_s,
        "scheduler": scheduler,
        "workers": cfg.workers,
        "threads_per_trial": cfg.threads_per_trial,
    });
    std::fs::write(
        out_dir.join("experiment.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    Ok(())
}

fn write_trials_csv(path: &Path, outcomes: &[Outcome<'_>]) -> anyhow::Result<()> {
    let rows: Vec<Vec<String>> = outcomes
        .iter()
        .map(|o| {
            let s = &o.trial.spec;
            let last = |k: usize| {
                o.last
                    .map(|l| [l.0, l.1, l.2, l.3][k].to_string())
                    .unwrap_or_default()
            };
            vec![
                s.hops.to_string(),
                s.impact_velocity_mps.to_string(),
                s.foot_side_m.to_string(),
                s.seed.to_string(),
                s.controller.name().to_owned(),
                o.status.clone(),
                o.failure.clone(),
                o.hops_done.to_string(),
                last(0),
                last(1),
                last(2),
                last(3),
                o.wall_s.to_string(),
                o.trial.dir.display().to_string(),
            ]
        })
        .collect();
    write_csv(
        path,
        &[
            "hops",
            "v0_mps",
            "foot_side_m",
            "seed",
            "controller",
            "status",
            "failure",
            "hops_completed",
            "height_error_pct",
            "velocity_error_pct",
            "height_error_m",
            "velocity_error_mps",
            "wall_time_s",
            "dir",
        ],
        &rows,
    )
}

fn write_csv(path: &Path, header: &[&str], rows: &[Vec<String>]) -> anyhow::Result<()> {
    let mut writer = csv::Writer::from_path(path).with_context(|| path.display().to_string())?;
    writer.write_record(header)?;
    for row in rows {
        writer.write_record(row)?;
    }
    writer.flush()?;
    Ok(())
}

/// Per foot side and controller: |η| of the complete single hops.
fn foot_errors(cfg: &ExperimentConfig, single: &[&Outcome<'_>]) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for &side in &cfg.foot_sides_m {
        for &mode in &cfg.controllers {
            let of: Vec<&&Outcome<'_>> = single
                .iter()
                .filter(|o| o.trial.spec.foot_side_m == side && o.trial.spec.controller == mode)
                .collect();
            let etas: Vec<f64> = of
                .iter()
                .filter(|o| o.complete())
                .filter_map(|o| o.last.map(|l| l.0.abs()))
                .collect();
            let (mean, sd) = mean_sd(&etas).unwrap_or((f64::NAN, f64::NAN));
            let max = etas.iter().copied().fold(f64::NAN, f64::max);
            rows.push(vec![
                side.to_string(),
                mode.name().to_owned(),
                of.len().to_string(),
                etas.len().to_string(),
                mean.to_string(),
                sd.to_string(),
                max.to_string(),
            ]);
        }
    }
    rows
}

/// Per impact velocity and controller (reference foot): mean ± sd of the two
/// quantities `pick` takes from each complete trial.
fn v0_errors(
    cfg: &ExperimentConfig,
    trials: &[&Outcome<'_>],
    pick: impl Fn(&Outcome<'_>) -> (Option<f64>, Option<f64>),
) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for &v0 in &cfg.impact_velocities_mps {
        for &mode in &cfg.controllers {
            let of: Vec<&&Outcome<'_>> = trials
                .iter()
                .filter(|o| {
                    let s = &o.trial.spec;
                    s.impact_velocity_mps == v0
                        && s.controller == mode
                        && s.foot_side_m == cfg.reference_foot_side_m
                        && o.complete()
                })
                .collect();
            let a: Vec<f64> = of.iter().filter_map(|o| pick(o).0).collect();
            let b: Vec<f64> = of.iter().filter_map(|o| pick(o).1).collect();
            let (ma, sa) = mean_sd(&a).unwrap_or((f64::NAN, f64::NAN));
            let (mb, sb) = mean_sd(&b).unwrap_or((f64::NAN, f64::NAN));
            rows.push(vec![
                v0.to_string(),
                mode.name().to_owned(),
                of.len().to_string(),
                ma.to_string(),
                sa.to_string(),
                mb.to_string(),
                sb.to_string(),
            ]);
        }
    }
    rows
}

/// `(x, mean, sd)` series per controller from table rows: x in column
/// `x_col` (scaled by `x_scale`), mean and sd in `col`, `col + 1`.
fn series(rows: &[Vec<String>], x_col: usize, x_scale: f64, col: usize) -> Vec<ErrorBarSeries> {
    let mut out: Vec<ErrorBarSeries> = Vec::new();
    for row in rows {
        let num = |k: usize| row[k].parse::<f64>().unwrap_or(f64::NAN);
        let point = (num(x_col) * x_scale, num(col), num(col + 1));
        if !point.1.is_finite() {
            continue;
        }
        let label = if row[1] == "ff" { "FF" } else { "FF+FB" }.to_owned();
        match out.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push(point),
            None => out.push(ErrorBarSeries {
                label,
                points: vec![point],
            }),
        }
    }
    out
}

fn write_figures(
    cfg: &ExperimentConfig,
    foot_rows: &[Vec<String>],
    v0_rows: &[Vec<String>],
    multi_rows: &[Vec<String>],
    out_dir: &Path,
) -> anyhow::Result<()> {
    let panel = |x: &str, y: &str, series: Vec<ErrorBarSeries>| ErrorBarPanel {
        x_label: x.to_owned(),
        y_label: y.to_owned(),
        series,
    };
    if cfg.single_hops {
        let foot = ErrorBarFigure {
            title: "Single hops: CoM error |η| (Eq. 4.11) over all V0 and seeds, by foot size"
                .to_owned(),
            panels: vec![panel(
                "foot side (cm)",
                "|η| (%)",
                series(foot_rows, 0, 100.0, 4),
            )],
        };
        plot_error_bars(&foot, &out_dir.join("error_vs_foot.png"))?;
        let v0 = ErrorBarFigure {
            title: format!(
                "Single hops, {} cm foot: CoM errors by impact velocity",
                cfg.reference_foot_side_m * 100.0
            ),
            panels: vec![
                panel("V0 (m/s)", "η (%)", series(v0_rows, 0, 1.0, 3)),
                panel(
                    "V0 (m/s)",
                    "CoM velocity error (m/s)",
                    series(v0_rows, 0, 1.0, 5),
                ),
            ],
        };
        plot_error_bars(&v0, &out_dir.join("error_vs_v0.png"))?;
    }
    if cfg.multi_hops > 0 {
        let multi = ErrorBarFigure {
            title: format!(
                "After {} hops: terminal CoM errors by impact velocity",
                cfg.multi_hops
            ),
            panels: vec![
                panel(
                    "V0 (m/s)",
                    "CoM height error (m)",
                    series(multi_rows, 0, 1.0, 3),
                ),
                panel(
                    "V0 (m/s)",
                    "CoM velocity error (m/s)",
                    series(multi_rows, 0, 1.0, 5),
                ),
            ],
        };
        plot_error_bars(&multi, &out_dir.join("multi_hop_errors.png"))?;
    }
    Ok(())
}

/// FF against FF+FB, reference foot, first seed, for every impact velocity
/// and hop count where both ran to the end.
fn write_com_plots(
    cfg: &ExperimentConfig,
    outcomes: &[Outcome<'_>],
    out_dir: &Path,
) -> anyhow::Result<()> {
    let Some(&seed) = cfg.seeds.first() else {
        return Ok(());
    };
    let hop_counts = [1, cfg.multi_hops].into_iter().filter(|&h| h > 0);
    for hops in hop_counts {
        for &v0 in &cfg.impact_velocities_mps {
            let mut runs: Vec<&Outcome<'_>> = outcomes
                .iter()
                .filter(|o| {
                    let s = &o.trial.spec;
                    s.hops == hops
                        && s.impact_velocity_mps == v0
                        && s.seed == seed
                        && s.foot_side_m == cfg.reference_foot_side_m
                        && o.hops_done > 0
                })
                .collect();
            // FF+FB first: the desired trajectory and hop ends drawn are its hops'.
            runs.sort_by_key(|o| o.trial.spec.controller != ControllerMode::FeedforwardFeedback);
            let mut records = Vec::new();
            let mut first = None;
            for o in runs {
                let run: RunConfig = granhop_config::load(&cfg.run_config, &o.trial.overrides)?;
                let (record, analysis) = analyse_file(&o.trial.dir.join("run.mcap"), &run)?;
                let label = match o.trial.spec.controller {
                    ControllerMode::Feedforward => "FF",
                    ControllerMode::FeedforwardFeedback => "FF+FB",
                };
                if first.is_none() {
                    first = Some((analysis, run.robot));
                }
                records.push((label.to_owned(), record));
            }
            let Some((analysis, robot)) = first else {
                continue;
            };
            let runs: Vec<(String, &granhop_recorder::RunRecord)> =
                records.iter().map(|(l, r)| (l.clone(), r)).collect();
            plot_com_runs(
                format!("CoM, {hops} hop(s), V0 = {v0} m/s, seed {seed}: FF+FB and FF (plan on FF+FB's hops)"),
                &runs,
                &analysis,
                &robot,
                &out_dir.join(format!("com_hops{hops}_v0_{v0}.png")),
            )?;
        }
    }
    Ok(())
}
