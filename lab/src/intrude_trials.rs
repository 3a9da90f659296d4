//! Intrusions run as `granhop intrude` child processes (the cells of a sweep,
//! the beds of `intrude --seeds`): each seed's bed settled here first, so the
//! trials only load it from the cache; a trial's arguments; its summary; why it
//! failed.

use crate::beds::settled_bed;
use crate::intrude_config::IntrudeConfig;
use crate::trial_pool::TrialExit;
use granhop_config::BedSection;
use std::path::Path;

/// Settles the bed of `scene` for each of `seeds` into `cache`, one at a time,
/// before any trial starts, naming each snapshot.
pub(crate) fn settle_beds(
    scene: &IntrudeConfig,
    seeds: impl IntoIterator<Item = u64>,
    cache: &Path,
) -> anyhow::Result<()> {
    for seed in seeds {
        let bed = BedSection {
            seed,
            ..scene.bed.clone()
        };
        let speed = scene.intrusion.speed_mps;
        let prepared = settled_bed(&bed, &scene.contact, &scene.step, speed, cache)?;
        eprintln!("bed seed {seed}: {}", prepared.snapshot.display());
    }
    Ok(())
}

/// The `granhop intrude` arguments of one trial: `config` and `flags`, then
/// `overrides` (each a `--set`), then the bed's seed, the trial's folder and
/// the bed cache.
pub(crate) fn intrude_args(
    (config, flags): (&Path, Vec<String>),
    overrides: &[String],
    seed: u64,
    dir: &Path,
    cache: &Path,
) -> Vec<String> {
    let mut args = vec!["intrude".to_owned(), config.display().to_string()];
    args.extend(flags);
    args.extend(overrides.iter().map(|o| format!("--set={o}")));
    args.extend([
        format!("--set=bed.seed={seed}"),
        format!("--out={}", dir.display()),
        format!("--bed-cache={}", cache.display()),
    ]);
    args
}

/// The `summary.json` a trial in `dir` wrote, if it got that far.
pub(crate) fn trial_summary(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Why a trial that ended so failed; `None` once it has fitted α.
pub(crate) fn failure(fitted: bool, exit: &TrialExit) -> Option<String> {
    (!fitted).then(|| {
        if exit.success() {
            "no α was fitted (no samples in the fit range)".to_owned()
        } else {
            exit.to_string()
        }
    })
}
