//! Settling a DEM bed into the bed cache with a progress bar: what `intrude`,
//! `sweep`, `calibrate`, `run` and `experiment` do before their trials load
//! it.

use granhop_config::{BedSection, ConfigError, ContactLaw, StepSection};
use granhop_report::progress::Progress;
use granhop_sim::bed_scene::{prepare_bed, PreparedBed, SceneSetupError, SettleProgress};
use std::path::Path;
use std::time::Instant;

/// The settled bed of these sections from `cache` (settled and saved there
/// first if missing), with the time step checked against `speed_mps`; reports
/// what it did on stderr.
pub fn settled_bed(
    bed: &BedSection,
    contact: &ContactLaw,
    step: &StepSection,
    speed_mps: f64,
    cache: &Path,
) -> anyhow::Result<PreparedBed> {
    let started = Instant::now();
    let mut bar = Progress::new("settling");
    let seed = bed.seed;
    let prepared = prepare_bed(
        bed,
        contact,
        step,
        speed_mps,
        cache,
        &mut |p: SettleProgress| {
            bar.update(
                p.steps as f64 / p.max_steps.max(1) as f64,
                format!(
                    "bed seed {seed}: step budget used; KE {:.2e} J/sphere (settled below {:.1e})",
                    p.energy_per_sphere_j, p.threshold_j
                ),
            );
        },
    )
    .map_err(setup_error)?;
    bar.finish();
    let wall_s = started.elapsed().as_secs_f64();
    match prepared.settled_steps {
        Some(steps) => eprintln!(
            "settled {} spheres in {steps} steps ({wall_s:.1} s); cached as {}",
            prepared.world.particles().len(),
            prepared.snapshot.display()
        ),
        None => eprintln!("loaded the settled bed {}", prepared.snapshot.display()),
    }
    Ok(prepared)
}

/// The time-step refusal as the config error it is (exit code 2).
pub(crate) fn setup_error(e: SceneSetupError) -> anyhow::Error {
    match e {
        SceneSetupError::TimeStep { field, source } => ConfigError::Invalid {
            field,
            value: source.dt_s.to_string(),
            reason: source.to_string(),
        }
        .into(),
        SceneSetupError::BedFile(e) => ConfigError::Invalid {
            field: e.field,
            value: e.value,
            reason: e.reason,
        }
        .into(),
        other => other.into(),
    }
}
