//! `granhop intrude --seeds N`: the same intrusion into N bed realisations
//! (`bed.seed`, `bed.seed + 1`, …), one `granhop intrude` process per bed, in
//! parallel where the cores allow; α reported as the mean ± sample standard
//! deviation over the beds, with each fit's R² (a single bed's slope moves by
//! tens of percent with its force chains). Each bed is settled once, here,
//! before the trials load it from the bed cache; a trial whose `summary.json`
//! holds α is not run again.

use crate::check_path;
use crate::intrude_config::{load_intrude, IntrusionSection};
use crate::intrude_trials::{failure, intrude_args, settle_beds, trial_summary};
use crate::stats::mean_sd;
use crate::trial_pool::Pool;
use crate::LabRequest;
use granhop_report::render::write_whole;
use serde_json::json;
use std::path::{Path, PathBuf};

/// One bed realisation's intrusion.
#[derive(Clone, Debug)]
struct SeedTrial {
    seed: u64,
    dir: PathBuf,
}

/// What one finished trial fitted.
#[derive(Clone, Copy, Debug)]
struct SeedAlpha {
    alpha_z_n_per_cm3: f64,
    alpha_x_n_per_cm3: f64,
    r_squared_z: f64,
    r_squared_x: f64,
}

/// α of a finished trial (`None`: not run, failed, or nothing fitted).
fn finished(trial: &SeedTrial) -> Option<SeedAlpha> {
    let summary = trial_summary(&trial.dir)?;
    let number = |key: &str| summary[key].as_f64();
    Some(SeedAlpha {
        alpha_z_n_per_cm3: number("alpha_z_n_per_cm3")?,
        alpha_x_n_per_cm3: number("alpha_x_n_per_cm3")?,
        r_squared_z: number("r_squared_z")?,
        r_squared_x: number("r_squared_x")?,
    })
}

/// Runs the intrusion on `seeds` beds and writes `seeds.csv` and the
/// aggregate `summary.json`; `Ok(false)` if some trial failed (the others'
/// outputs stay).
pub fn intrude_seeds(request: &LabRequest, seeds: u32) -> anyhow::Result<bool> {
    let cfg = load_intrude(&request.config, &request.overrides)?;
    cfg.bed.check_realisations("--seeds", seeds as usize)?;
    check_path(cfg.bed.box_size_m, &cfg.plate, &cfg.intrusion)?;
    let trials: Vec<SeedTrial> = (0..u64::from(seeds))
        .map(|k| cfg.bed.seed + k)
        .map(|seed| SeedTrial {
            seed,
            dir: request.out_dir.join(format!("seed{seed}")),
        })
        .collect();
    let pending: Vec<&SeedTrial> = trials.iter().filter(|t| finished(t).is_none()).collect();
    settle_beds(&cfg, pending.iter().map(|t| t.seed), &request.bed_cache)?;
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let workers = pending.len().clamp(1, cores);
    let args = |trial: &SeedTrial| {
        let config = (request.config.as_path(), Vec::new());
        let (seed, dir, cache) = (trial.seed, &trial.dir, &request.bed_cache);
        intrude_args(config, &request.overrides, seed, dir, cache)
    };
    let failed = |trial: &SeedTrial, status: std::process::ExitStatus| {
        failure(finished(trial).is_some(), status)
    };
    let failures = Pool {
        name: "seeds",
        workers,
        threads_per_trial: (cores / workers).max(1),
        dir: &|t: &SeedTrial| t.dir.as_path(),
        args: &args,
        failed: &failed,
    }
    .run(&pending)?;
    for (trial, why) in &failures {
        eprintln!(
            "seed {}: {why} (see {}/log.txt)",
            trial.seed,
            trial.dir.display()
        );
    }
    let done: Vec<(u64, SeedAlpha)> = trials
        .iter()
        .filter_map(|t| finished(t).map(|a| (t.seed, a)))
        .collect();
    write_results(request, &cfg.intrusion, &done)?;
    Ok(failures.is_empty())
}

/// `seeds.csv` (one row per finished bed) and `summary.json` (mean ± sd),
/// each written whole or not at all.
fn write_results(
    request: &LabRequest,
    intrusion: &IntrusionSection,
    done: &[(u64, SeedAlpha)],
) -> anyhow::Result<()> {
    std::fs::create_dir_all(&request.out_dir)?;
    write_seeds_csv(&request.out_dir.join("seeds.csv"), done)?;
    let column = |f: fn(&SeedAlpha) -> f64| done.iter().map(|(_, a)| f(a)).collect::<Vec<_>>();
    let z = column(|a| a.alpha_z_n_per_cm3);
    let x = column(|a| a.alpha_x_n_per_cm3);
    let min = |v: Vec<f64>| v.into_iter().reduce(f64::min);
    let (r_z, r_x) = (
        min(column(|a| a.r_squared_z)),
        min(column(|a| a.r_squared_x)),
    );
    let stats = |values: &[f64]| {
        let (mean, sd) = mean_sd(values);
        (!values.is_empty()).then(|| json!({ "mean": mean, "sd": sd, "values": values }))
    };
    let summary = json!({
        "config": request.config.display().to_string(),
        "overrides": request.overrides,
        "beta_deg": intrusion.beta_deg,
        "gamma_deg": intrusion.gamma_deg,
        "speed_mps": intrusion.speed_mps,
        "seeds": done.iter().map(|(s, _)| s).collect::<Vec<_>>(),
        "alpha_z_n_per_cm3": stats(&z),
        "alpha_x_n_per_cm3": stats(&x),
        "r_squared_z_min": r_z,
        "r_squared_x_min": r_x,
    });
    let text = serde_json::to_string_pretty(&summary)?;
    write_whole(&request.out_dir.join("summary.json"), |part| {
        Ok(std::fs::write(part, text)?)
    })?;
    if let (Some(rz), Some(rx)) = (r_z, r_x) {
        let ((mz, sz), (mx, sx)) = (mean_sd(&z), mean_sd(&x));
        println!(
            "over {} beds: alpha_z = {mz:.4} ± {sz:.4} N/cm^3 (R² ≥ {rz:.3}), \
             alpha_x = {mx:.4} ± {sx:.4} N/cm^3 (R² ≥ {rx:.3}) (mean ± sd)",
            done.len()
        );
    }
    println!(
        "wrote {0}/{{seeds.csv, summary.json}} and {0}/seed<S>/",
        request.out_dir.display()
    );
    Ok(())
}

/// The column names of `seeds.csv`.
pub const SEEDS_CSV_HEADER: &str =
    "seed,alpha_z_n_per_cm3,alpha_x_n_per_cm3,r_squared_z,r_squared_x";

fn write_seeds_csv(path: &Path, done: &[(u64, SeedAlpha)]) -> anyhow::Result<()> {
    let mut out = format!("{SEEDS_CSV_HEADER}\n");
    for (seed, a) in done {
        out.push_str(&format!(
            "{seed},{},{},{},{}\n",
            a.alpha_z_n_per_cm3, a.alpha_x_n_per_cm3, a.r_squared_z, a.r_squared_x
        ));
    }
    write_whole(path, |part| Ok(std::fs::write(part, out)?))
}
