//! The time step judged by the speeds of the phase it is used for: a bed
//! dropped from high may need a finer settling step (`step.settle_dt_s`) than
//! the slow intrusion that follows (`step.dt_s`).

use granhop_config::{BedSection, ContactLaw, StepSection};
use granhop_sim::bed_scene::{prepare_bed, PreparedBed, SceneSetupError};
use std::path::PathBuf;

/// 300 spheres in a narrow box: twelve layers, dropped from about 9 cm.
fn bed() -> BedSection {
    BedSection {
        spheres: 300,
        box_size_m: [0.04, 0.04, 0.3],
        ..BedSection::default()
    }
}

/// The plate's speed after the bed has settled, m/s.
const INTRUSION_SPEED_MPS: f64 = 0.03;

fn cache() -> PathBuf {
    std::env::temp_dir().join(format!("granhop-settle-step-{}", std::process::id()))
}

fn prepare(dt_s: f64, settle_dt_s: Option<f64>) -> Result<PreparedBed, SceneSetupError> {
    let step = StepSection {
        dt_s,
        settle_dt_s,
        ..StepSection::default()
    };
    let law = ContactLaw::BENCH_KIT;
    prepare_bed(
        &bed(),
        &law,
        &step,
        INTRUSION_SPEED_MPS,
        &cache(),
        &mut |_| {},
    )
}

/// The refused field and the largest step it names.
fn refused(result: Result<PreparedBed, SceneSetupError>) -> (&'static str, f64) {
    match result {
        Err(SceneSetupError::TimeStep { field, source }) => (field, source.largest_safe_s),
        other => panic!("expected a time-step refusal, got {other:?}"),
    }
}

#[test]
fn the_settle_and_the_intrusion_are_each_checked_at_their_own_speeds() {
    // The largest safe steps: while the bed falls, and for the intrusion.
    let (field, settle_limit) = refused(prepare(1e-7, Some(1e-2)));
    assert_eq!(field, "step.settle_dt_s");
    let (field, intrusion_limit) = refused(prepare(1e-2, Some(1e-7)));
    assert_eq!(field, "step.dt_s");
    assert!(
        settle_limit < intrusion_limit,
        "the fall is the faster phase: {settle_limit} vs {intrusion_limit}"
    );
    let dt = 0.5 * (settle_limit + intrusion_limit);
    // One step for both phases is judged by the fall, and refused.
    assert_eq!(refused(prepare(dt, None)).0, "step.dt_s");
    // A finer settle makes the same intrusion step usable.
    let prepared = prepare(dt, Some(0.9 * settle_limit)).expect("a finer settle");
    assert!(prepared.settled_steps.is_some());
    assert_eq!(prepared.world.dt, dt, "the intrusion runs at step.dt_s");
    // Loaded from the cache the same; the cache is keyed by the settle step.
    let again = prepare(1.1 * dt, Some(0.9 * settle_limit)).expect("cached");
    assert_eq!(again.settled_steps, None);
    assert_eq!(again.key, prepared.key);
    assert_eq!(again.world.dt, 1.1 * dt);
    assert_eq!(
        again.world.particles().position,
        prepared.world.particles().position
    );
    let _ = std::fs::remove_dir_all(cache());
}
