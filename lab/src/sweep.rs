//! `granhop sweep`: the (β, γ) × seed grid of thesis Chapter 3, one
//! `granhop intrude` process per trial, `workers` at a time here or as a Slurm
//! job array ([`crate::grid_run`]). Each seed's bed is settled once, first
//! (here, or as the array's preparation job), before the trials load it from
//! the bed cache. A trial
//! is finished when its `summary.json` exists, so a restarted sweep skips it.
//! Writes one α table per seed (`alpha_seed<S>.csv`, the layout of
//! `data/foot_robot/data1.csv`), their mean (`alpha_mean.csv`), with two or
//! more seeds their cell-by-cell sample standard deviation (`alpha_sd.csv`),
//! and `sweep.json`.

use crate::alpha_table::AlphaTable;
use crate::grid_run::{prepare_args, say_submitted, unfinished, GridMode, GridRun, Ran};
use crate::intrude_config::load_intrude;
use crate::intrude_trials::{failure, intrude_args, settle_beds, trial_summary};
use crate::slurm_grid::trial_memory_mb;
use crate::sweep_config::{load_sweep, SweepConfig};
use crate::trial_pool::{Pool, TrialExit};
use crate::LabRequest;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One intrusion of the grid.
#[derive(Clone, Debug, PartialEq)]
struct Trial {
    seed: u64,
    /// The β run (−90° runs as 90°: the same plate).
    beta_deg: f64,
    gamma_deg: f64,
    dir: PathBuf,
}

/// α of a finished trial, N/cm³ (`None`: not finished).
fn finished_alpha(trial: &Trial) -> Option<(f64, f64)> {
    let summary = trial_summary(&trial.dir)?;
    Some((
        summary["alpha_z_n_per_cm3"].as_f64()?,
        summary["alpha_x_n_per_cm3"].as_f64()?,
    ))
}

/// β as run: ±90° are one plate.
fn run_beta(beta_deg: f64) -> f64 {
    if beta_deg == -90.0 {
        90.0
    } else {
        beta_deg
    }
}

fn trials(cfg: &SweepConfig, out_dir: &Path) -> Vec<Trial> {
    let mut unique: Vec<f64> = Vec::new();
    for beta in cfg.beta_deg.iter().map(|&b| run_beta(b)) {
        if !unique.contains(&beta) {
            unique.push(beta);
        }
    }
    cfg.seeds
        .iter()
        .flat_map(|&seed| {
            unique.iter().flat_map(move |&beta_deg| {
                cfg.gamma_deg.iter().map(move |&gamma_deg| Trial {
                    seed,
                    beta_deg,
                    gamma_deg,
                    dir: out_dir
                        .join("trials")
                        .join(format!("seed{seed}"))
                        .join(format!("beta{beta_deg}_gamma{gamma_deg}")),
                })
            })
        })
        .collect()
}

/// Runs the sweep (or the part of it `grid` asks for); `Ok(false)` if some
/// trials failed or, collecting, have not finished (the tables of the
/// complete seeds are still written).
pub fn sweep(request: &LabRequest, grid: &GridRun) -> anyhow::Result<bool> {
    let cfg = load_sweep(&request.config, &request.overrides)?;
    let scene = load_intrude(&cfg.intrude_config, &cfg.scene_overrides)?;
    let all = trials(&cfg, &request.out_dir);
    let pending: Vec<&Trial> = all.iter().filter(|t| finished_alpha(t).is_none()).collect();
    eprintln!(
        "sweep: {} trials ({} β × {} γ × {} seeds), {} already finished",
        all.len(),
        all.len() / cfg.seeds.len() / cfg.gamma_deg.len(),
        cfg.gamma_deg.len(),
        cfg.seeds.len(),
        all.len() - pending.len()
    );
    let started = Instant::now();
    let unsettled = cfg.seeds.iter().copied();
    let unsettled = unsettled.filter(|seed| pending.iter().any(|t| t.seed == *seed));
    let prepare = || settle_beds(&scene, unsettled.clone(), &request.bed_cache);
    let failures = match grid.mode {
        GridMode::PrepareOnly => return prepare().map(|()| true),
        GridMode::Collect => unfinished(&pending, &|t: &Trial| t.dir.as_path(), &request.out_dir),
        GridMode::Run => {
            let memory = trial_memory_mb(scene.bed.spheres);
            let ran = run_trials(&cfg, request, grid, &pending, (&prepare, memory))?;
            match ran {
                Ran::Finished(failures) => failures,
                Ran::Submitted(batch) => {
                    say_submitted("sweep", request, &batch);
                    return Ok(true);
                }
            }
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    write_tables(&cfg, &all, &request.out_dir)?;
    let trial_times: Vec<f64> = all
        .iter()
        .filter_map(|t| trial_summary(&t.dir)?["intrusion_wall_time_s"].as_f64())
        .collect();
    let run_now = grid.run_now(pending.len());
    let summary = serde_json::json!({
        "config": request.config.display().to_string(),
        "intrude_config": cfg.intrude_config.display().to_string(),
        "trials": all.len(),
        "run_now": run_now,
        "scheduler": grid.scheduler_name(&request.out_dir),
        "failed": failures.iter().map(|(t, why)| serde_json::json!({
            "seed": t.seed, "beta_deg": t.beta_deg, "gamma_deg": t.gamma_deg, "reason": why,
            "log": t.dir.join("log.txt"),
        })).collect::<Vec<_>>(),
        "workers": cfg.workers,
        "threads_per_trial": cfg.threads_per_trial,
        "wall_time_s": wall_s,
        "mean_trial_intrusion_wall_time_s":
            trial_times.iter().sum::<f64>() / trial_times.len().max(1) as f64,
    });
    std::fs::write(
        request.out_dir.join("sweep.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    for (t, why) in &failures {
        eprintln!(
            "error: trial seed {} β {}° γ {}°: {why} (log: {})",
            t.seed,
            t.beta_deg,
            t.gamma_deg,
            t.dir.join("log.txt").display()
        );
    }
    let what = grid.what_ran(all.len() - pending.len(), pending.len(), wall_s);
    println!(
        "sweep: {what}, {} failed or unfinished; wrote {}/{{alpha_seed*.csv, alpha_mean.csv, sweep.json, trials/}}",
        failures.len(),
        request.out_dir.display()
    );
    Ok(failures.is_empty())
}

/// Runs `pending` as `granhop intrude` processes, `cfg.workers` at a time
/// here or as a Slurm array, after `prepare` (here) or a preparation job
/// (there) asking for `memory_mb`.
fn run_trials(
    cfg: &SweepConfig,
    request: &LabRequest,
    grid: &GridRun,
    pending: &[&Trial],
    (prepare, memory_mb): (&dyn Fn() -> anyhow::Result<()>, u64),
) -> anyhow::Result<Ran<Trial>> {
    let args = |trial: &Trial| {
        let flags = vec![
            format!("--beta={}", trial.beta_deg),
            format!("--gamma={}", trial.gamma_deg),
        ];
        let (seed, dir) = (trial.seed, &trial.dir);
        let config = (cfg.intrude_config.as_path(), flags);
        intrude_args(config, &cfg.scene_overrides, seed, dir, &request.bed_cache)
    };
    let failed = |trial: &Trial, exit: &TrialExit| failure(finished_alpha(trial).is_some(), exit);
    let pool = Pool {
        name: "sweep",
        workers: cfg.workers,
        threads_per_trial: cfg.threads_per_trial,
        dir: &|t: &Trial| t.dir.as_path(),
        args: &args,
        failed: &failed,
    };
    let preparation = (prepare_args("sweep", request)?, memory_mb);
    grid.run(&pool, pending, prepare, preparation, &request.out_dir)
}

/// Writes `alpha_seed<S>.csv` for every seed whose trials all finished, and
/// `alpha_mean.csv` when every seed did.
fn write_tables(cfg: &SweepConfig, all: &[Trial], out_dir: &Path) -> anyhow::Result<()> {
    let mut tables = Vec::new();
    for &seed in &cfg.seeds {
        let cell = |beta: f64, gamma: f64| {
            all.iter()
                .find(|t| t.seed == seed && t.beta_deg == run_beta(beta) && t.gamma_deg == gamma)
                .and_then(finished_alpha)
        };
        let rows: Option<Vec<Vec<(f64, f64)>>> = cfg
            .beta_deg
            .iter()
            .map(|&b| cfg.gamma_deg.iter().map(|&g| cell(b, g)).collect())
            .collect();
        let Some(rows) = rows else { continue };
        let pick = |k: usize| -> Vec<Vec<f64>> {
            rows.iter()
                .map(|r| r.iter().map(|c| if k == 0 { c.0 } else { c.1 }).collect())
                .collect()
        };
        let table = AlphaTable {
            gamma_rad: cfg.gamma_deg.iter().map(|g| g.to_radians()).collect(),
            beta_rad: cfg.beta_deg.iter().map(|b| b.to_radians()).collect(),
            alpha_z_n_per_cm3: pick(0),
            alpha_x_n_per_cm3: pick(1),
        };
        let path = out_dir.join(format!("alpha_seed{seed}.csv"));
        std::fs::write(&path, table.to_csv())?;
        tables.push((path, table));
    }
    if !tables.is_empty() && tables.len() == cfg.seeds.len() {
        let mean = AlphaTable::mean(&tables)?;
        std::fs::write(out_dir.join("alpha_mean.csv"), mean.to_csv())?;
        if tables.len() > 1 {
            let sd = AlphaTable::sd(&tables)?;
            std::fs::write(out_dir.join("alpha_sd.csv"), sd.to_csv())?;
        }
    }
    Ok(())
}
