use super::*;
use crate::law::{ContactLaw, CoulombCap};
use crate::world::DemWorld;

/// A compressed, jittered lattice of 1,728 spheres (every sphere overlaps its
/// neighbours), each moving and spinning its own way, stepped a few times so
/// that the springs are loaded.
fn squeezed_lattice() -> DemWorld {
    let (radius, side) = (1e-3, 12);
    let mut p = Particles::default();
    for k in 0..side * side * side {
        let (i, j, l) = (k % side, (k / side) % side, k / (side * side));
        let wobble = |phase: f64| 2e-5 * (k as f64 * phase).sin();
        let at = |n: usize, phase: f64| n as f64 * 1.98e-3 + wobble(phase);
        p.push(
            Vector3::new(at(i, 1.3), at(j, 2.1), at(l, 0.7)),
            radius,
            2500.0,
        );
        p.velocity[k] = Vector3::new(wobble(0.3), wobble(0.9), wobble(1.7)) * 1e3;
        p.angular_velocity[k] = Vector3::new(wobble(2.3), wobble(0.4), wobble(1.1)) * 1e5;
    }
    let law = ContactLaw::Material {
        youngs_modulus_pa: 1e8,
        poisson_ratio: 0.25,
        restitution: 0.7,
        friction: 0.385,
        coulomb_cap: CoulombCap::Spring,
    };
    let mut world = DemWorld::new(p, Vec::new(), law, Vector3::zeros(), 1e-7, 4e-4);
    for _ in 0..5 {
        world.step();
    }
    world
}

#[test]
fn the_slab_pass_adds_every_listed_pair_once_to_both_spheres() {
    let world = squeezed_lattice();
    let (p, list) = (&world.particles, &world.neighbours);
    assert!(list.slabs().len() > 4, "slabs {:?}", list.slabs());
    let law = PreparedLaw::new(world.law);
    let dt = world.dt;
    let mut springs = world.pair_history.clone();
    let mut sums = vec![ForceCouple::default(); p.len()];
    pairs(p, list, law, dt, &mut springs, &mut sums);
    // The same pairs one by one, each added where it belongs.
    let mut plain_springs = world.pair_history.clone();
    let mut plain = vec![ForceCouple::default(); p.len()];
    let (mut contacts, mut scale) = (0, 0.0f64);
    for a in 0..p.len() {
        for slot in list.slots(a) {
            let b = list.indices[slot] as usize;
            if let Some(f) = sphere_pair(p, a, b, law, &mut plain_springs[slot], dt) {
                plain[a].force += f.force;
                plain[a].couple += f.couple;
                plain[b].force -= f.force;
                plain[b].couple += f.couple;
                contacts += 1;
                scale = scale.max(f.force.norm()).max(f.couple.norm());
            }
        }
    }
    assert!(contacts > 2 * p.len(), "{contacts} contacts");
    // Springs bitwise (a cleared one may be −0.0 where the plain loop has 0.0).
    assert!(springs == plain_springs, "springs differ");
    for (i, (slab, plain)) in sums.iter().zip(&plain).enumerate() {
        let off = (slab.force - plain.force).norm() + (slab.couple - plain.couple).norm();
        // Only the order of a few additions differs.
        assert!(off <= 1e-13 * scale, "sphere {i}: {slab:?} vs {plain:?}");
    }
}
