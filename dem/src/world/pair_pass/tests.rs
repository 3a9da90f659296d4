use super::*;
use crate::bed::SplitMix64;
use crate::grid::Grid;
use crate::law::{ContactLaw, CoulombCap};
use crate::simd::Width;

/// `n` spheres (of two sizes where `mixed`) crowded into a 2 cm box (many
/// overlaps, some deep), moving and spinning at random, in cell order, with
/// their list.
fn crowd(n: usize, seed: u64, mixed: bool) -> (Particles, NeighbourList) {
    let mut rng = SplitMix64::new(seed);
    let mut u = move || rng.next_f64();
    let mut p = Particles::default();
    for k in 0..n {
        let x = Vector3::new(u(), u(), u()) * 0.02;
        p.push(x, if mixed && k % 3 == 0 { 2e-3 } else { 1.5e-3 }, 2600.0);
        p.velocity[k] = Vector3::new(u() - 0.5, u() - 0.5, u() - 0.5);
        p.angular_velocity[k] = Vector3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 300.0;
    }
    let grid = Grid::new(&p.position, 4e-3 + 1e-3);
    let sorted = |v: &[Vector3<f64>]| grid.order.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let scalars = |v: &[f64]| grid.order.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let p = Particles {
        position: sorted(&p.position),
        velocity: sorted(&p.velocity),
        angular_velocity: sorted(&p.angular_velocity),
        radius: scalars(&p.radius),
        mass: scalars(&p.mass),
    };
    let list = NeighbourList::build(&grid, &p.position, &p.radius, 1e-3);
    (p, list)
}

/// Each listed pair worked out alone, in `f64`: (forces, springs, how many
/// touch, how many of those slide).
fn one_by_one(
    p: &Particles,
    list: &NeighbourList,
    law: ContactLaw,
    springs: &[Vector3<f64>],
) -> (Vec<PairForce>, Vec<Vector3<f64>>, usize, usize) {
    // Worked out for every pair, alike or not.
    let no_shortcut = None;
    let (friction, law) = (law.friction(), PreparedLaw::new(law));
    let mut out = vec![PairForce::default(); springs.len()];
    let mut after = springs.to_vec();
    let (mut touching, mut sliding) = (0, 0);
    let sphere = |i: usize| Sphere {
        x: V3::from(p.position[i]),
        v: V3::from(p.velocity[i]),
        w: V3::from(p.angular_velocity[i]),
        r: p.radius[i],
        m: p.mass[i],
    };
    for a in 0..p.len() {
        for s in list.slots(a) {
            let b = list.indices[s] as usize;
            let reach = p.radius[a] + p.radius[b];
            if (p.position[a] - p.position[b]).norm_squared() > reach * reach {
                after[s] = Vector3::zeros();
                continue;
            }
            let mut spring = V3::from(springs[s]);
            let (force, couple) =
                sphere_contact(law, 5e-5, no_shortcut, &sphere(a), &sphere(b), &mut spring);
            let (force, couple) = (Vector3::from(force), Vector3::from(couple));
            touching += 1;
            // Sliding: |F_t| = |n × F_t| at the Coulomb limit μ F_n.
            let n = (p.position[a] - p.position[b]).normalize();
            let limit = friction * force.dot(&n);
            sliding += usize::from((couple.norm() - limit).abs() <= 1e-9 * limit);
            out[s] = PairForce { force, couple };
            after[s] = spring.into();
        }
    }
    (out, after, touching, sliding)
}

fn bits(v: &Vector3<f64>) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

#[test]
fn every_vector_width_gives_bitwise_each_pair_worked_out_alone() {
    let chrono = ContactLaw::Chrono {
        normal_stiffness_n_per_m: 2.1e3,
        normal_damping_per_s: 1e4,
        tangential_stiffness_n_per_m: 2.1e3,
        tangential_damping_per_s: 1e4,
        friction: 0.5,
    };
    let total = match ContactLaw::BENCH_KIT {
        ContactLaw::Material {
            youngs_modulus_pa,
            poisson_ratio,
            restitution,
            friction,
            ..
        } => ContactLaw::Material {
            youngs_modulus_pa,
            poisson_ratio,
            restitution,
            friction,
            coulomb_cap: CoulombCap::Total,
        },
        other => other,
    };
    for mixed in [true, false] {
        check_every_width(mixed, [ContactLaw::BENCH_KIT, total, chrono]);
    }
}

/// Every width against each pair alone, on a crowd of one or two sizes.
fn check_every_width(mixed: bool, laws: [ContactLaw; 3]) {
    let (p, list) = crowd(700, 7, mixed);
    assert_eq!(same_pair(&p).is_some(), !mixed);
    let mut rng = SplitMix64::new(11);
    // Springs of up to 20 µm: some contacts stick, some slide.
    let springs: Vec<Vector3<f64>> = (0..list.indices.len())
        .map(|_| Vector3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2e-5)
        .collect();
    for law in laws {
        let prepared = PreparedLaw::new(law);
        let (want, want_springs, touching, sliding) = one_by_one(&p, &list, law, &springs);
        assert!(
            touching > 200 && touching < list.indices.len(),
            "{touching}"
        );
        assert!(sliding > 20 && sliding < touching, "{law:?}: {sliding}");
        for width in Width::available() {
            let mut got = vec![PairForce::default(); springs.len()];
            let mut got_springs = springs.clone();
            simd::run_at(
                width,
                BlockPairs {
                    p: &p,
                    list: &list,
                    law: prepared,
                    dt: 5e-5,
                    same_pair: same_pair(&p),
                    rows: 0..p.len(),
                    springs: &mut got_springs,
                    out: &mut got,
                },
            );
            for s in 0..springs.len() {
                let case = format!("{width:?}, {law:?}, mixed {mixed}, slot {s}");
                assert_eq!(bits(&got[s].force), bits(&want[s].force), "{case}");
                assert_eq!(bits(&got[s].couple), bits(&want[s].couple), "{case}");
                assert_eq!(bits(&got_springs[s]), bits(&want_springs[s]), "{case}");
            }
        }
    }
}
