//! `granhop experiment`: the hop grid of thesis Chapter 4 — single hops over
//! impact velocities × foot sizes × bed seeds × controllers and multi-hop runs
//! on the disturbed bed — one `granhop run` per trial, `workers` at a time
//! here or as a Slurm job array ([`crate::grid_run`]), each seed's bed
//! settled once first (here, or as the array's preparation job). A trial is done when its
//! `summary.json` exists (finished or failed), so a restarted experiment
//! skips it. Writes the tables and figures of `experiment_report`.

use crate::beds::settled_bed;
use crate::experiment_config::{load_experiment, ExperimentConfig, TrialSpec};
use crate::experiment_report::write_results;
use crate::grid_run::{prepare_args, say_submitted, unfinished, GridMode, GridRun, Ran};
use crate::hop_trial::Trial;
use crate::slurm_grid::trial_memory_mb;
use crate::trial_pool::{Pool, TrialExit};
use crate::LabRequest;
use granhop_config::{BedSection, ContactLaw, GroundModel, GroundWorld, RunConfig, StepSection};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn trial_dir(out_dir: &Path, spec: &TrialSpec) -> PathBuf {
    // `+` kept out of folder names.
    let controller = spec.controller.name().replace('+', "");
    out_dir
        .join("trials")
        .join(format!("hops{}", spec.hops))
        .join(format!("foot{}cm", spec.foot_side_m * 100.0))
        .join(format!("v0_{}", spec.impact_velocity_mps))
        .join(format!("seed{}_{controller}", spec.seed))
}

/// Every trial of `cfg`, with its overrides and folder.
pub fn grid(cfg: &ExperimentConfig, out_dir: &Path) -> anyhow::Result<Vec<Trial>> {
    cfg.trials()
        .into_iter()
        .map(|spec| {
            Ok(Trial {
                overrides: cfg.trial_overrides(&spec)?,
                dir: trial_dir(out_dir, &spec),
                spec,
            })
        })
        .collect()
}

/// Runs the experiment (or the part of it `run` asks for); `Ok(false)` if
/// some trials did not run to a summary.
pub fn experiment(request: &LabRequest, run: &GridRun) -> anyhow::Result<bool> {
    let cfg = load_experiment(&request.config, &request.overrides)?;
    let all = grid(&cfg, &request.out_dir)?;
    let pending: Vec<&Trial> = all.iter().filter(|t| t.summary().is_none()).collect();
    eprintln!(
        "experiment: {} trials, {} already done",
        all.len(),
        all.len() - pending.len()
    );
    let started = Instant::now();
    let prepare = || settle_beds(&cfg, &pending, &request.bed_cache);
    let failures = match run.mode {
        GridMode::PrepareOnly => return prepare().map(|()| true),
        GridMode::Collect => unfinished(&pending, &|t: &Trial| t.dir.as_path(), &request.out_dir),
        GridMode::Run => match run_trials(&cfg, request, run, &pending, &prepare)? {
            Ran::Finished(failures) => failures,
            Ran::Submitted(batch) => {
                say_submitted("experiment", request, &batch);
                return Ok(true);
            }
        },
    };
    let wall_s = started.elapsed().as_secs_f64();
    let scheduler = run.scheduler_name(&request.out_dir);
    write_results(&cfg, &all, &request.out_dir, (wall_s, scheduler))?;
    for (t, why) in &failures {
        eprintln!(
            "error: trial {} {why} (log: {})",
            t.dir.display(),
            t.dir.join("log.txt").display()
        );
    }
    let what = run.what_ran(all.len() - pending.len(), pending.len(), wall_s);
    println!(
        "experiment: {what}, {} without a summary; wrote {}/{{trials.csv, foot_errors.csv, v0_errors.csv, multi_hop_errors.csv, *.png, trials/}}",
        failures.len(),
        request.out_dir.display()
    );
    Ok(failures.is_empty())
}

/// Runs `pending` as `granhop run` processes, `cfg.workers` at a time here
/// or as a Slurm array, after `prepare` (here) or a preparation job (there).
fn run_trials(
    cfg: &ExperimentConfig,
    request: &LabRequest,
    run: &GridRun,
    pending: &[&Trial],
    prepare: &dyn Fn() -> anyhow::Result<()>,
) -> anyhow::Result<Ran<Trial>> {
    let args = |trial: &Trial| {
        let mut args = vec![
            "run".to_owned(),
            cfg.run_config.display().to_string(),
            format!("--out={}", trial.dir.display()),
            format!("--bed-cache={}", request.bed_cache.display()),
        ];
        args.extend(trial.overrides.iter().map(|o| format!("--set={o}")));
        args
    };
    let failed = |trial: &Trial, exit: &TrialExit| {
        trial
            .summary()
            .is_none()
            .then(|| format!("{exit} before writing a summary"))
    };
    let pool = Pool {
        name: "experiment",
        workers: cfg.workers,
        threads_per_trial: cfg.threads_per_trial,
        dir: &|t: &Trial| t.dir.as_path(),
        args: &args,
        failed: &failed,
    };
    let memory_mb = pending_memory_mb(cfg, pending)?;
    let preparation = (prepare_args("experiment", request)?, memory_mb);
    run.run(&pool, pending, prepare, preparation, &request.out_dir)
}

/// The memory a Slurm job of the pending trials asks for: that of the
/// largest DEM bed among them, MB.
fn pending_memory_mb(cfg: &ExperimentConfig, pending: &[&Trial]) -> anyhow::Result<u64> {
    let mut spheres = 0;
    for trial in pending {
        let run: RunConfig = granhop_config::load(&cfg.run_config, &trial.overrides)?;
        if run.ground.world == GroundWorld::Dem {
            spheres = spheres.max(run.bed.spheres);
        }
    }
    Ok(trial_memory_mb(spheres))
}

/// Settles, once each, the DEM beds the pending trials use, checked against
/// the fastest impact each bed will see, then calibrates, once each, the
/// grounds of the trials with `ground.model = "calibrated"` (so that no two
/// workers make the same calibration at once).
fn settle_beds(cfg: &ExperimentConfig, pending: &[&Trial], cache: &Path) -> anyhow::Result<()> {
    let mut beds: Vec<(BedSection, ContactLaw, StepSection, f64)> = Vec::new();
    let mut to_calibrate: Vec<RunConfig> = Vec::new();
    for trial in pending {
        let run: RunConfig = granhop_config::load(&cfg.run_config, &trial.overrides)?;
        if run.ground.world != GroundWorld::Dem {
            continue;
        }
        let needs_calibration = run.ground.model == GroundModel::Calibrated
            && run.ground.calibration_file.is_none()
            && !to_calibrate.iter().any(|c| same_calibration(c, &run));
        if needs_calibration {
            to_calibrate.push(run.clone());
        }
        let speed = run.hop.impact_velocity_mps.abs();
        match beds
            .iter_mut()
            .find(|(b, c, s, _)| *b == run.bed && *c == run.contact && *s == run.step)
        {
            Some(entry) => entry.3 = entry.3.max(speed),
            None => beds.push((run.bed, run.contact, run.step, speed)),
        }
    }
    for (bed, contact, step, speed) in &beds {
        settled_bed(bed, contact, step, *speed, cache)?;
    }
    let grounds = crate::calibrate::ground_cache(cache);
    for run in &to_calibrate {
        crate::calibrate::calibrated(run, cache, &grounds)?;
    }
    Ok(())
}

/// Whether two runs' grounds are calibrated alike (same bed, law, step, foot
/// and calibration settings).
fn same_calibration(a: &RunConfig, b: &RunConfig) -> bool {
    let foot = |r: &RunConfig| {
        (
            r.robot.foot_width_m,
            r.robot.foot_length_m,
            r.robot.foot_thickness_m,
        )
    };
    let bed = |r: &RunConfig| BedSection {
        seed: r.calibration.bed_seed.unwrap_or(r.bed.seed),
        ..r.bed.clone()
    };
    bed(a) == bed(b)
        && a.contact == b.contact
        && a.step == b.step
        && foot(a) == foot(b)
        && a.ground.foot_center_xy_m == b.ground.foot_center_xy_m
        && a.calibration == b.calibration
}
