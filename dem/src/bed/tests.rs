use super::*;
use crate::intruder::{Intruder, Motion};

fn glass_beads(count: usize) -> BedSpec {
    BedSpec {
        box_size: Vector3::new(0.045, 0.045, 0.1),
        radius: 3e-3,
        density: 2600.0,
        count,
        lattice: crate::Lattice::Cubic,
        spacing_factor: 1.2,
        jitter_fraction: 0.08,
        floor_gap: 0.0,
        wall_gap: 0.0,
        initial_speed_range: [0.0, 0.0],
        seed: 7,
    }
}

fn law() -> ContactLaw {
    ContactLaw::BENCH_KIT
}

#[test]
fn the_lattice_fits_without_overlaps_and_is_seeded() {
    let spec = glass_beads(150);
    let p = spec.fill().expect("fits");
    assert_eq!(p.len(), 150);
    for i in 0..p.len() {
        let x = p.position[i];
        assert!(
            x.x >= 3e-3 && x.x <= 0.042 && x.y >= 3e-3 && x.y <= 0.042 && x.z >= 3e-3,
            "{x:?}"
        );
        for j in 0..i {
            assert!(
                (x - p.position[j]).norm() > 6e-3,
                "spheres {i} and {j} overlap"
            );
        }
    }
    assert_eq!(spec.fill().expect("fits"), p, "same seed, same bed");
    let other = BedSpec { seed: 8, ..spec }.fill().expect("fits");
    assert_ne!(other.position, p.position);
    let moving = BedSpec {
        initial_speed_range: [0.40, 0.45],
        ..spec
    };
    let v = moving.fill().expect("fits").velocity;
    assert!(v
        .iter()
        .all(|v| v.iter().all(|c| (0.40..=0.45).contains(&c.abs()))));
}

#[test]
fn hexagonal_layers_are_triangular_and_stacked_straight_up() {
    // The thesis's Chrono fill: HCPSampler(2.05 r) one layer at a time, 2.05 r apart.
    let spec = BedSpec {
        lattice: crate::Lattice::HexagonalLayers,
        spacing_factor: 1.025,
        jitter_fraction: 0.0,
        ..glass_beads(400)
    };
    let p = spec.fill().expect("fits");
    let a = 1.025 * 6e-3;
    let mut nearest = f64::INFINITY;
    for i in 0..p.len() {
        for j in 0..i {
            nearest = nearest.min((p.position[i] - p.position[j]).norm());
        }
    }
    assert!(
        (nearest - a).abs() < 1e-12,
        "nearest neighbours {nearest} m apart"
    );
    let layer: Vec<_> = p
        .position
        .iter()
        .filter(|x| (x.z - 3e-3).abs() < 1e-12)
        .collect();
    let second: Vec<_> = p
        .position
        .iter()
        .filter(|x| (x.z - 3e-3 - a).abs() < 1e-12)
        .collect();
    assert!(!second.is_empty() && second.len() <= layer.len());
    for (up, down) in second.iter().zip(&layer) {
        assert!((up.x - down.x).abs() < 1e-12 && (up.y - down.y).abs() < 1e-12);
    }
    // Every other row is shifted by half the spacing.
    let rows: std::collections::BTreeSet<i64> =
        layer.iter().map(|x| (x.y * 1e9).round() as i64).collect();
    let row_pitch = a * 3f64.sqrt() / 2.0;
    assert!(rows.len() >= 2);
    let xs_in_row = |k: usize| -> Vec<f64> {
        let y = 3e-3 + k as f64 * row_pitch;
        layer
            .iter()
            .filter(|x| (x.y - y).abs() < 1e-9)
            .map(|x| x.x)
            .collect()
    };
    assert!((xs_in_row(1)[0] - xs_in_row(0)[0] - a / 2.0).abs() < 1e-12);
    // The Chrono code's gaps: first layer 4 r up, centres 0.5 cm from the walls.
    let gapped = BedSpec {
        floor_gap: 12e-3,
        wall_gap: 2e-3,
        ..spec
    }
    .fill()
    .expect("fits");
    let low = |f: fn(&Vector3<f64>) -> f64| gapped.position.iter().map(f).fold(1.0, f64::min);
    assert!((low(|x| x.z) - 15e-3).abs() < 1e-12);
    assert!((low(|x| x.x) - 5e-3).abs() < 1e-12 && (low(|x| x.y) - 5e-3).abs() < 1e-12);
}

#[test]
fn too_many_spheres_or_too_much_jitter_are_refused() {
    assert!(matches!(
        glass_beads(5000).fill(),
        Err(BedError::DoesNotFit { .. })
    ));
    let jittery = BedSpec {
        jitter_fraction: 0.2,
        ..glass_beads(10)
    };
    assert!(matches!(jittery.fill(), Err(BedError::Overlapping { .. })));
}

/// Settles a small bed (five full layers), then pushes a 2 × 2 cm plate down
/// into it at 5 cm/s: `(plate bottom height, vertical force)` every 1 ms.
fn intrusion() -> Vec<(f64, f64)> {
    let g = Vector3::new(0.0, 0.0, -9.81);
    let spec = glass_beads(245);
    let mut world = spec.world(law(), g, 5e-5).expect("bed");
    settle(&mut world, 1e-9, 40_000, &mut |_, _| ()).expect("settles");
    let top = world
        .particles
        .position
        .iter()
        .zip(&world.particles.radius)
        .map(|(x, r)| x.z + r)
        .fold(0.0, f64::max);
    let half_height = 0.0025;
    let plate = Intruder::axis_aligned(
        Vector3::new(0.0225, 0.0225, top + half_height + 1e-3),
        Vector3::new(0.02, 0.02, 2.0 * half_height),
        Motion::Kinematic {
            velocity: Vector3::new(0.0, 0.0, -0.05),
        },
    );
    let mut world = world.with_intruders(vec![plate]);
    let mut samples = Vec::new();
    for _ in 0..500 {
        for _ in 0..20 {
            world.step();
        }
        let plate = &world.intruders[0];
        samples.push((plate.center.z - half_height, plate.force.z));
    }
    samples
}

#[test]
fn a_plate_pushed_into_a_settled_bed_meets_a_force_growing_with_depth() {
    let samples = intrusion();
    // The surface as the thesis defines it: the plate height at the first F_z ≥ 0.01 N.
    let surface = samples
        .iter()
        .find(|(_, f)| *f >= 0.01)
        .map(|(z, _)| *z)
        .expect("contact");
    let mean_at = |from: f64, to: f64| {
        let hits: Vec<f64> = samples
            .iter()
            .filter(|(z, _)| (from..to).contains(&(surface - z)))
            .map(|(_, f)| *f)
            .collect();
        assert!(!hits.is_empty(), "no samples at depth {from}..{to} m");
        hits.iter().sum::<f64>() / hits.len() as f64
    };
    let shallow = mean_at(0.002, 0.005);
    let deep = mean_at(0.010, 0.014);
    assert!(shallow > 0.0, "the grains push back: {shallow} N");
    assert!(
        deep > 1.5 * shallow,
        "resistance grows with depth: {shallow} N -> {deep} N"
    );
}

#[test]
fn bed_and_intrusion_are_bitwise_the_same_on_one_and_two_threads() {
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(intrusion)
    };
    let (a, b) = (on(1), on(2));
    assert_eq!(a.len(), b.len());
    for ((za, fa), (zb, fb)) in a.iter().zip(&b) {
        assert_eq!((za.to_bits(), fa.to_bits()), (zb.to_bits(), fb.to_bits()));
    }
}

#[test]
fn a_fixed_settle_takes_exactly_its_steps_and_leaves_the_bed_moving() {
    let g = Vector3::new(0.0, 0.0, -9.81);
    let spec = glass_beads(245);
    let mut world = spec.world(law(), g, 5e-5).expect("bed");
    let mut reports = Vec::new();
    let steps = settle_for(&mut world, 250, &mut |s, e| reports.push((s, e))).expect("steps");
    assert_eq!((steps, world.steps_taken()), (250, 250));
    let at: Vec<usize> = reports.iter().map(|r| r.0).collect();
    assert_eq!(
        at,
        [0, 100, 200, 250],
        "every SETTLE_CHECK_STEPS, then the end"
    );
    // 12.5 ms after the drop the spheres still fall: a fixed settle does not wait for rest.
    let energy = reports.last().expect("reports").1;
    assert!(energy > 1e-9, "{energy}");
}
