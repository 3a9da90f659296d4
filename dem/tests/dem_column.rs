//! A settled column carries its weight: ten spheres stacked on a fixed box
//! press on it with ten sphere weights, and every contact down the column
//! carries the weight of the spheres above it (seen in the overlaps, which
//! grow down the column as Hertz's law says: δ ∝ F^(2/3)).

use granhop_dem::{ContactLaw, DemWorld, Intruder, Motion, Particles};
use nalgebra::Vector3;

const R: f64 = 3e-3;
const SPHERES: usize = 10;

#[test]
fn a_settled_column_carries_its_weight() {
    let mut particles = Particles::default();
    for k in 0..SPHERES {
        particles.push(Vector3::new(0.0, 0.0, R + k as f64 * 2.0 * R), R, 2600.0);
    }
    let mass = particles.mass[0];
    let g = 9.81;
    let floor = Intruder::axis_aligned(
        Vector3::new(0.0, 0.0, -0.005),
        Vector3::new(0.05, 0.05, 0.01),
        Motion::Kinematic {
            velocity: Vector3::zeros(),
        },
    );
    let mut world = DemWorld::new(
        particles,
        Vec::new(),
        ContactLaw::BENCH_KIT,
        Vector3::new(0.0, 0.0, -g),
        5e-5,
        1.2e-3,
    )
    .with_intruders(vec![floor]);
    for _ in 0..20_000 {
        world.try_step().expect("a column settles without faults");
    }
    let weight = SPHERES as f64 * mass * g;
    // The grains push the floor down.
    let carried = -world.intruders[0].force.z;
    assert!(
        (carried - weight).abs() < 1e-4 * weight,
        "the floor carries {carried} N, the column weighs {weight} N"
    );
    // Overlaps grow down the column like (spheres above)^(2/3).
    let z = &world.particles().position;
    let overlap = |k: usize| 2.0 * R - (z[k + 1].z - z[k].z);
    let (top, bottom) = (overlap(SPHERES - 2), overlap(0));
    let expected = ((SPHERES - 1) as f64).powf(2.0 / 3.0);
    assert!(
        ((bottom / top) / expected - 1.0).abs() < 1e-3,
        "overlap ratio {} vs Hertz {expected}",
        bottom / top
    );
}
