//! The intrusion experiment's library parts: a bed settled once and then
//! loaded from the cache bit for bit, the plate placed clear of the bed, and a
//! plate asked to go deeper than the bed stopped with a clear error, and an
//! extraction sampled on its way up only.

use granhop_config::{BedSection, ContactLaw, StepSection};
use granhop_lab::intrude_config::{IntrusionSection, PlateSection};
use granhop_lab::{drive, place_plate, IntrusionError};
use granhop_sim::bed_scene::prepare_bed;

fn bed() -> BedSection {
    BedSection {
        box_size_m: [0.06, 0.06, 0.1],
        spheres: 600,
        ..BedSection::default()
    }
}

#[test]
fn a_bed_is_settled_once_then_loaded_a_too_deep_run_is_stopped_and_a_plate_extracted() {
    let cache = std::env::temp_dir().join(format!("granhop-dem-intrusion-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    // The Chapter 2 law (soft enough for a 5 cm drop at 5e-5 s).
    let contact = ContactLaw::Chrono {
        normal_stiffness_n_per_m: 1e3,
        normal_damping_per_s: 6e3,
        tangential_stiffness_n_per_m: 1e3,
        tangential_damping_per_s: 0.0,
        friction: 0.63,
        normal_force_may_pull: false,
    };
    let step = StepSection::default();
    let settled = prepare_bed(&bed(), &contact, &step, 0.05, &cache, &mut |_| ()).expect("settles");
    assert!(settled.settled_steps.is_some());
    let loaded = prepare_bed(&bed(), &contact, &step, 0.05, &cache, &mut |_| ()).expect("loads");
    assert_eq!(
        loaded.settled_steps, None,
        "the second call loads the snapshot"
    );
    assert_eq!(loaded.world.particles(), settled.world.particles());
    let other = BedSection { seed: 2, ..bed() };
    let fresh = prepare_bed(&other, &contact, &step, 0.05, &cache, &mut |_| ()).expect("settles");
    assert!(fresh.settled_steps.is_some(), "another seed is another bed");

    let intrusion = IntrusionSection {
        speed_mps: 0.1,
        final_depth_m: 0.09,
        fit_depth_m: [0.01, 0.05],
        ..IntrusionSection::default()
    };
    let plate = PlateSection {
        size_m: [0.02, 0.02, 0.005],
        ..PlateSection::default()
    };
    let placed = place_plate(&loaded.world, bed().box_size_m, &plate, &intrusion);
    let mut world = loaded.world.clone().with_intruders(vec![placed]);
    world
        .check_intruders()
        .expect("the plate starts above the bed");
    let err = drive(&mut world, 0, &intrusion, &mut |_| ()).expect_err("deeper than the bed");
    assert!(
        matches!(
            err,
            IntrusionError::TooShallow {
                surface_z_m: Some(_),
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("too shallow"), "{err}");

    // An extraction: in straight down, unsampled, then up along γ = −90° to
    // the surface, the grains above the plate pulling it down.
    let extraction = IntrusionSection {
        gamma_deg: -90.0,
        speed_mps: 0.1,
        final_depth_m: 0.02,
        ..IntrusionSection::default()
    };
    let placed = place_plate(&loaded.world, bed().box_size_m, &plate, &extraction);
    let mut world = loaded.world.with_intruders(vec![placed]);
    let out = drive(&mut world, 0, &extraction, &mut |_| ()).expect("extracts");
    let depth = |k: usize| out.surface_z_m - out.samples[k].center_m.z;
    let last = out.samples.len() - 1;
    assert!(
        depth(0) > 0.018 && depth(last) <= 0.002,
        "{} … {}",
        depth(0),
        depth(last)
    );
    assert!(
        out.samples
            .windows(2)
            .all(|w| w[1].center_m.z > w[0].center_m.z),
        "only the way up is sampled"
    );
    // Past the first few millimetres, where the bed below unloads, the grains
    // above hold the plate back.
    let shallow: Vec<f64> = (0..=last)
        .filter(|&k| depth(k) < 0.015)
        .map(|k| out.samples[k].force_n.z)
        .collect();
    let mean_fz = shallow.iter().sum::<f64>() / shallow.len() as f64;
    assert!(mean_fz < 0.0, "mean F_z = {mean_fz} N on the way up");
    let _ = std::fs::remove_dir_all(&cache);
}
