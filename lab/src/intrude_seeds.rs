//! `granhop intrude --seeds N`: the same intrusion into N bed realisations
//! (`bed.seed`, `bed.seed + 1`, …), one `granhop intrude` process per bed, in
//! parallel where the cores allow; α reported as the mean ± sample standard
//! deviation over the beds, with each fit's R² (a single bed's slope moves by
//! tens of percent with its force chains), and the beds' mean stress–depth
//! curve with its own fit ([`crate::intrude_mean`]). Each bed is settled once, here,
//! before the trials load it from the bed cache; a trial whose `summary.json`
//! holds α is not run again.

use crate::check_path;
use crate::intrude_config::{load_intrude, IntrusionSection};
use crate::intrude_mean::{mean_curve, read_bed_curve, write_mean_curve_csv, MeanCurve};
use crate::intrude_trials::{failure, intrude_args, settle_beds, trial_summary};
use crate::intrusion::LinearFit;
use crate::stats::mean_sd;
use crate::trial_pool::{Pool, TrialExit};
use crate::LabRequest;
use granhop_report::render::write_whole;
use granhop_report::{plot_stress, StressLine, StressPlot};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Metres per centimetre: the mean curve's slopes (N/cm² per m of depth)
/// times this are α in N/cm³.
const M_PER_CM: f64 = 0.01;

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
    let failed = |trial: &SeedTrial, exit: &TrialExit| failure(finished(trial).is_some(), exit);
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
    let mean = mean_of_beds(&trials, &done, &cfg.intrusion);
    write_results(request, &cfg.intrusion, &done, mean.as_ref())?;
    Ok(failures.is_empty())
}

/// The mean curve of the finished beds (`None`, and why on stderr, if it
/// cannot be made: no bed finished, or a path that does not go deeper).
fn mean_of_beds(
    trials: &[SeedTrial],
    done: &[(u64, SeedAlpha)],
    intrusion: &IntrusionSection,
) -> Option<MeanCurve> {
    let curves: anyhow::Result<Vec<_>> = trials
        .iter()
        .filter(|t| done.iter().any(|(seed, _)| *seed == t.seed))
        .map(|t| read_bed_curve(&t.dir.join("forces.csv")))
        .collect();
    match curves.and_then(|c| mean_curve(&c, intrusion.fit_depth_m)) {
        Ok(curve) => Some(curve),
        Err(why) => {
            eprintln!("no mean curve over the beds: {why:#}");
            None
        }
    }
}

/// The mean curve's fits as `summary.json` reports them.
fn mean_curve_summary(curve: &MeanCurve) -> serde_json::Value {
    json!({
        "beds": curve.beds,
        "alpha_z_n_per_cm3": curve.fit_z.slope * M_PER_CM,
        "r_squared_z": curve.fit_z.r_squared,
        "alpha_x_n_per_cm3": curve.fit_x.slope * M_PER_CM,
        "r_squared_x": curve.fit_x.r_squared,
        "depths_in_fit": curve.fit_z.samples,
    })
}

/// The mean curve as `stress_mean.png`/`.svg`: the mean stresses, their
/// spread over the beds and their fits.
fn plot_mean_curve(
    path: &Path,
    curve: &MeanCurve,
    intrusion: &IntrusionSection,
    seeds: &[u64],
) -> anyhow::Result<()> {
    let line = |fit: &LinearFit| StressLine {
        slope_n_per_cm3: fit.slope * M_PER_CM,
        intercept_n_per_cm2: fit.intercept,
        r_squared: fit.r_squared,
    };
    let plot = StressPlot {
        title: format!(
            "Mean over {} beds (seeds {seeds:?}), β = {}°, γ = {}°, {} cm/s",
            curve.beds,
            intrusion.beta_deg,
            intrusion.gamma_deg,
            intrusion.speed_mps * 100.0
        ),
        samples: curve
            .points
            .iter()
            .map(|(d, [x, _, z, _])| (d * 100.0, *x, *z))
            .collect(),
        spread: curve
            .points
            .iter()
            .map(|(_, [_, sx, _, sz])| (*sx, *sz))
            .collect(),
        fits: Some((line(&curve.fit_x), line(&curve.fit_z))),
        fit_range_cm: intrusion.fit_depth_m.map(|d| d * 100.0),
    };
    Ok(plot_stress(&plot, path)?)
}

/// `seeds.csv` (one row per finished bed), `summary.json` (mean ± sd, and
/// the mean curve's fits), `mean_curve.csv` and its plot, each written whole
/// or not at all.
fn write_results(
    request: &LabRequest,
    intrusion: &IntrusionSection,
    done: &[(u64, SeedAlpha)],
    mean: Option<&MeanCurve>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(&request.out_dir)?;
    write_seeds_csv(&request.out_dir.join("seeds.csv"), done)?;
    let seeds: Vec<u64> = done.iter().map(|(s, _)| *s).collect();
    if let Some(curve) = mean {
        write_mean_curve_csv(&request.out_dir.join("mean_curve.csv"), curve)?;
        plot_mean_curve(
            &request.out_dir.join("stress_mean.png"),
            curve,
            intrusion,
            &seeds,
        )?;
    }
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
        "seeds": seeds,
        "alpha_z_n_per_cm3": stats(&z),
        "alpha_x_n_per_cm3": stats(&x),
        "r_squared_z_min": r_z,
        "r_squared_x_min": r_x,
        "mean_curve": mean.map(mean_curve_summary),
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
    if let Some(curve) = mean {
        println!(
            "the beds' mean curve: alpha_z = {:.4} N/cm^3 (R² {:.3}), \
             alpha_x = {:.4} N/cm^3 (R² {:.3})",
            curve.fit_z.slope * M_PER_CM,
            curve.fit_z.r_squared,
            curve.fit_x.slope * M_PER_CM,
            curve.fit_x.r_squared,
        );
    }
    let mean_files = if mean.is_some() {
        ", mean_curve.csv, stress_mean.png, stress_mean.svg"
    } else {
        ""
    };
    println!(
        "wrote {0}/{{seeds.csv, summary.json{mean_files}}} and {0}/seed<S>/",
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
