//! The monopod on a DEM bed (`configs/hop_dem_small.toml`): a tick is bitwise
//! the same for one and two threads, the stage times count every DEM step, a
//! foot dropped from above touches down once, within a few steps of the
//! free-fall time, at the surface, and the stroke end stop, a too shallow bed
//! and a non-finite force end the tick with their errors.

use granhop_bus::{failure, RobotState};
use granhop_config::RunConfig;
use granhop_sim::bed_scene::prepare_bed;
use granhop_sim::{DemHopWorld, HopWorld, WorldError};
use std::path::PathBuf;
use std::time::Duration;

fn config(overrides: &[&str]) -> RunConfig {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/hop_dem_small.toml");
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    granhop_config::load(&path, &overrides).expect("config")
}

fn world(cfg: &RunConfig) -> DemHopWorld {
    let cache = std::env::temp_dir().join(format!("granhop-dem-hop-{}", std::process::id()));
    let bed =
        prepare_bed(&cfg.bed, &cfg.contact, &cfg.step, 0.2, &cache, &mut |_| ()).expect("bed");
    DemHopWorld::new(cfg, bed.world).expect("foot placed")
}

/// The states of `ticks` ticks under a varying push, in a pool of `threads`.
fn run(base: &DemHopWorld, threads: usize, ticks: usize) -> Vec<RobotState> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut w = base.clone();
        (0..ticks)
            .map(|k| {
                w.tick(3.0 + 2.0 * (k as f64 * 0.1).sin()).expect("tick");
                w.robot_state()
            })
            .collect()
    })
}

#[test]
fn ticks_are_bitwise_the_same_for_one_and_two_threads() {
    let w = world(&config(&[]));
    let one = run(&w, 1, 40);
    let two = run(&w, 2, 40);
    assert_eq!(format!("{one:?}"), format!("{two:?}"));
    let last = one.last().expect("states");
    assert!(
        last.foot_height_m < 0.0,
        "the pushed foot went into the bed"
    );
    assert!(last.ground_force_n > 0.0, "and the grains push back");
}

#[test]
fn the_dem_stages_count_every_step_of_the_ticks() {
    let mut w = world(&config(&[]));
    assert_eq!(w.dem_stages().map(|s| s.steps), Some(0));
    for _ in 0..5 {
        w.tick(3.0).expect("tick");
    }
    let stages = w.dem_stages().expect("a DEM world has stages");
    assert_eq!(stages.steps, 5 * u64::from(w.substeps));
    assert!(stages.pairs > Duration::ZERO && stages.spheres > Duration::ZERO);
}

#[test]
fn a_foot_dropped_from_above_touches_down_at_the_free_fall_time() {
    let mut w = world(&config(&[]));
    let drop_m = 0.01;
    w.grains.intruders[0].center.z += drop_m;
    if let granhop_dem::Motion::DynamicZ { velocity_z, .. } = &mut w.grains.intruders[0].motion {
        *velocity_z = 0.0;
    }
    w.body_height_m += drop_m;
    w.body_velocity_mps = 0.0;
    w.airborne = true;
    let mut ticks = 0;
    while !w.tick(0.0).expect("tick").touchdown {
        ticks += 1;
        assert!(ticks < 200, "no touchdown");
    }
    assert_eq!(w.touchdown_count, 2);
    let expected_s = (2.0 * drop_m / w.params.gravity_mps2).sqrt();
    let got_s = w.touchdown_time_ns as f64 * 1e-9;
    // The touchdown is the end of the first step whose grain force exceeds
    // `TOUCHDOWN_FORCE_N`: the contact needs a few steps of overlap for that.
    assert!(
        got_s >= expected_s - w.grains.dt && got_s - expected_s < 4.0 * w.grains.dt,
        "touchdown at {got_s} s, free fall {expected_s} s"
    );
    // Where the grains met the foot: the surface it was dropped onto.
    assert!(
        w.touchdown_foot_height_m.abs() < 2e-4,
        "touched at {} m",
        w.touchdown_foot_height_m
    );
}

#[test]
fn the_stroke_end_stop_a_shallow_bed_and_a_bad_force_end_the_tick() {
    let mut w = world(&config(&[]));
    // Pulling body and foot together closes the leg within a few ticks.
    let limit = w.params.motor_force_limit_n;
    let error = (0..200)
        .find_map(|_| w.tick(-limit).err())
        .expect("the leg closes");
    assert!(matches!(error, WorldError::StrokeLimit { .. }), "{error}");
    assert_eq!(error.failure_code(), failure::STROKE_LIMIT);

    let mut w = world(&config(&[]));
    let error = w.tick(f64::NAN).expect_err("refused");
    assert_eq!(error.failure_code(), failure::PHYSICS);

    // One layer of spheres: the foot starts within three diameters of the floor.
    let mut shallow = world(&config(&["bed.spheres=200"]));
    let error = shallow.tick(0.0).expect_err("too shallow");
    assert!(matches!(error, WorldError::BedTooShallow { .. }), "{error}");
    assert_eq!(error.failure_code(), failure::BED_TOO_SHALLOW);
}
