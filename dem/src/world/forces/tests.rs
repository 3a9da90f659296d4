use super::*;
use crate::law::{ContactLaw, ContactPair, CoulombCap};
use crate::world::contact::{force_couple, geometry, motion, relative_velocity, Geometry};
use crate::world::pair_batch::{PairBatch, SlabRows};
use crate::world::sizes::OneSize;
use crate::world::wall_reach::WallReach;
use crate::world::{DemWorld, Wall};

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

/// What every listed pair alone gives: the springs, the sums, how many
/// touch and how many of those slide.
struct Alone {
    springs: Vec<Vector3<f64>>,
    sums: Vec<ForceCouple>,
    contacts: usize,
    sliding: usize,
}

/// Every listed pair of `world` with `law`, one at a time in slot order, the
/// law whole (as for a sphere on a wall), each force added where it belongs.
fn each_pair_alone(world: &DemWorld, law: PreparedLaw) -> Alone {
    let (p, list) = (&world.particles, &world.neighbours);
    let mut alone = Alone {
        springs: world.pair_history.clone(),
        sums: vec![ForceCouple::default(); p.len()],
        contacts: 0,
        sliding: 0,
    };
    for (slot, (&a, &b)) in list.owners().iter().zip(&list.indices).enumerate() {
        let (a, b) = (a as usize, b as usize);
        let (ra, rb) = (p.radius[a], p.radius[b]);
        let Geometry { n, overlap, counts } = geometry(p.position[a] - p.position[b], ra, rb);
        let spins = ((p.angular_velocity[a], ra), (p.angular_velocity[b], rb));
        let relative = relative_velocity(p.velocity[a] - p.velocity[b], spins.0, spins.1, n);
        let pair = ContactPair::spheres(ra, p.mass[a], rb, p.mass[b]);
        let spring = &mut alone.springs[slot];
        let (approach, slip) = motion(n, relative, spring);
        let result = law.force(pair, overlap, approach, slip, spring, world.dt);
        let f = force_couple(n, result.normal_n, result.tangential_n);
        if counts {
            alone.sums[a].force += f.force;
            alone.sums[a].couple += f.couple;
            alone.sums[b].force -= f.force;
            alone.sums[b].couple += f.couple;
            alone.contacts += 1;
            alone.sliding += usize::from(result.sliding);
        } else {
            *spring = Vector3::zeros();
        }
    }
    alone
}

/// Every component's bits.
fn bits(vectors: impl IntoIterator<Item = Vector3<f64>>) -> Vec<u64> {
    vectors
        .into_iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect()
}

/// The laws of every form: the lattice's, its other Coulomb cap, and Chrono's
/// with the normal force cut and free to pull.
fn every_form(world: &DemWorld) -> Vec<ContactLaw> {
    let chrono = |normal_force_may_pull| ContactLaw::Chrono {
        normal_stiffness_n_per_m: 2e5,
        normal_damping_per_s: 3e4,
        tangential_stiffness_n_per_m: 6e4,
        tangential_damping_per_s: 1e4,
        friction: 0.3,
        normal_force_may_pull,
    };
    let ContactLaw::Material { .. } = world.law else {
        panic!("the lattice has the material law");
    };
    let mut total = world.law;
    if let ContactLaw::Material { coulomb_cap, .. } = &mut total {
        *coulomb_cap = CoulombCap::Total;
    }
    vec![world.law, total, chrono(false), chrono(true)]
}

#[test]
fn every_simd_width_gives_bitwise_what_each_pair_alone_gives_for_every_form() {
    let world = squeezed_lattice();
    let laws = every_form(&world);
    let forms: Vec<u8> = laws.iter().map(|&l| PreparedLaw::new(l).form()).collect();
    assert_eq!(forms, [2, 3, 0, 1]);
    for law in laws {
        simd_widths_match_each_pair_alone(&world, PreparedLaw::new(law));
        // So little friction that some contacts slide (their lanes are
        // finished one at a time) among those that stick.
        let slippery = PreparedLaw::new(law.with_friction(SLIPPERY));
        let (contacts, sliding) = simd_widths_match_each_pair_alone(&world, slippery);
        assert!(
            sliding > 0 && sliding < contacts,
            "{law:?}: {sliding} of {contacts} contacts slide"
        );
    }
}

/// A friction coefficient so low that some of the lattice's contacts slide.
const SLIPPERY: f64 = 1e-3;

/// Every listed pair of `world` with `law`: every SIMD width, the sizes read
/// from each sphere and as the lattice's one size, against each pair alone;
/// gives how many touch and how many of them slide.
fn simd_widths_match_each_pair_alone(world: &DemWorld, law: PreparedLaw) -> (usize, usize) {
    let (p, list) = (&world.particles, &world.neighbours);
    // Every listed pair, touching or not, one at a time, added in slot order.
    let Alone {
        springs: plain_springs,
        sums: plain,
        contacts,
        sliding,
    } = each_pair_alone(world, law);
    let apart = list.indices.len() - contacts;
    assert!(
        apart > 0 && apart < list.indices.len(),
        "{apart} pairs apart"
    );
    let sum_bits = |sums: &[ForceCouple]| bits(sums.iter().flat_map(|s| [s.force, s.couple]));
    let plain = (bits(plain_springs), sum_bits(&plain));
    let widths = Lanes::available();
    assert!(widths.contains(&Lanes::detect()));
    let one = OneSize::of(p).expect("the lattice's spheres are of one size");
    for lanes in widths {
        let (springs, sums) = batched(world, (lanes, law), EachOwn);
        assert!(
            (bits(springs), sum_bits(&sums)) == plain,
            "{lanes:?}, {law:?}: springs or sums differ"
        );
        let (springs, sums) = batched(world, (lanes, law), one);
        assert!(
            (bits(springs), sum_bits(&sums)) == plain,
            "{lanes:?}, {law:?}, one size: springs or sums differ"
        );
    }
    (contacts, sliding)
}

/// Every listed pair of `world` in slot order, in batches run in `lanes`
/// with `law`, the sizes read as `sizes` says: the springs and the sums.
fn batched(
    world: &DemWorld,
    (lanes, law): (Lanes, PreparedLaw),
    sizes: impl Sizes,
) -> (Vec<Vector3<f64>>, Vec<ForceCouple>) {
    let (p, list) = (&world.particles, &world.neighbours);
    let rows = SlabRows {
        owners: list.owners(),
        indices: &list.indices,
        first: 0,
    };
    let mut springs = world.pair_history.clone();
    let mut sums = vec![ForceCouple::default(); p.len()];
    let mut spheres = p.clone();
    let mut span = Span {
        first: 0,
        position: &mut spheres.position,
        velocity: &mut spheres.velocity,
        angular_velocity: &mut spheres.angular_velocity,
        radius: &p.radius,
        mass: &p.mass,
        sums: &mut sums,
    };
    let mut batch = PairBatch::new();
    for slot in 0..list.indices.len() {
        let (a, b) = rows.spheres(slot);
        let d = span.position(a) - span.position(b);
        if batch.offer((slot, a, b), d, springs[slot], true) {
            batch.run((&mut span, sizes), &mut springs, (lanes, law), world.dt);
        }
    }
    if !batch.is_empty() {
        batch.run((&mut span, sizes), &mut springs, (lanes, law), world.dt);
    }
    (springs, sums)
}

#[test]
fn every_cut_into_runs_gives_bitwise_one_runs_steps() {
    let world = squeezed_lattice();
    let (p, list) = (&world.particles, &world.neighbours);
    let count = list.slabs().len() - 1;
    assert!(count > 4, "slabs {:?}", list.slabs());
    let law = PreparedLaw::new(world.law);
    // A floor through the lattice's bottom layer: every slab's lowest spheres
    // touch it, so each run's, and each boundary's, body springs are kept.
    let floor = [Wall {
        point: Vector3::new(0.0, 0.0, 5e-4),
        normal: Vector3::z(),
    }];
    // The spheres a wall may reach, as the world works them out, and every
    // sphere checked against the floor.
    let mut reach = WallReach::default();
    let near_wall = reach
        .near_wall(&floor, list.built_positions(), &p.radius, list.skin())
        .to_vec();
    let near = near_wall.iter().filter(|&&near| near).count();
    assert!(
        0 < near && near < p.len(),
        "{near} of {} near the floor",
        p.len()
    );
    let every_sphere = vec![true; p.len()];
    let scene = |near_wall| Scene {
        walls: &floor,
        near_wall,
        intruders: &[],
        circumradii: &[],
        law,
        intruder_law: law,
        one_size: None,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        dt: world.dt,
        stale_beyond_sq: list.stale_beyond_sq(),
    };
    // Two steps, the body springs carried from the first to the second,
    // each stepped by `step` (told which step it is).
    type Stepper<'s> = dyn Fn(
            &mut Particles,
            (&mut [Vector3<f64>], &mut [ForceCouple]),
            &mut BodySprings,
            usize,
        ) -> Stepped
        + 's;
    let stepped_with = |step: &Stepper<'_>| {
        let mut moved = p.clone();
        let mut springs = world.pair_history.clone();
        let mut sums = vec![ForceCouple::default(); p.len()];
        let mut body_springs = BodySprings::new(p.len());
        let mut told = Vec::new();
        for t in 0..2 {
            let state = (&mut springs[..], &mut sums[..]);
            let stepped = step(&mut moved, state, &mut body_springs, t);
            told.push((stepped.moved.far, stepped.moved.fault));
        }
        let body: Vec<(u32, u32, Vec<u64>)> = body_springs
            .entries()
            .map(|e| (e.sphere, e.body, bits([e.spring])))
            .collect();
        let state = [moved.position, moved.velocity, moved.angular_velocity];
        (bits(state.into_iter().flatten()), bits(springs), body, told)
    };
    // Each step cut as its own of `balances` paces (what a step learns is
    // dropped, so the cuts do not depend on the clock).
    let stepped_in = |runs: usize, scene: &Scene, balances: [&Balance; 2]| {
        stepped_with(&|moved, state, body_springs, t| {
            let balance = &mut balances[t].clone();
            step_in_runs(
                moved,
                list,
                scene,
                state,
                body_springs,
                (false, runs, balance),
            )
        })
    };
    // Both steps planned as `cuts` says.
    let planned = |scene: &Scene, cuts: &wavefront::Cuts| {
        let tasks = wavefront::plan(count, cuts);
        stepped_with(&|moved, state, body_springs, _| {
            with_load(list, |load| {
                let plan = (false, &tasks[..], load);
                step_tasks(moved, list, scene, state, body_springs, plan, EachOwn).0
            })
        })
    };
    let (reached, checked) = (scene(&near_wall), scene(&every_sphere));
    let even = Balance::default();
    let one = stepped_in(1, &reached, [&even, &even]);
    assert!(one.2.len() > 10, "{} floor springs", one.2.len());
    assert!(
        stepped_in(1, &checked, [&even, &even]) == one,
        "skipping the spheres no wall can reach changes the step"
    );
    // The step compiled for spheres of one size (the lattice's).
    let one_size = Scene {
        one_size: Some(OneSize::of(p).expect("the lattice's spheres are of one size")),
        ..scene(&near_wall)
    };
    // On two threads a boundary runs in whichever chunk gives it its second
    // slab; on one, the chunks run in order, so always in the chunk after it,
    // and a deferral always in the chunk after its own.
    let mut deferrals = 0;
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        for runs in 2..=count {
            // The first run ten times as fast as the rest, then as slow.
            let skewed = |first: u64| {
                let mut balance = Balance::default();
                let done: Vec<RunDone> = (0..runs)
                    .map(|k| RunDone {
                        work: if k == 0 { first } else { 10 },
                        took: Duration::from_millis(1),
                        helped: None,
                    })
                    .collect();
                balance.learn(runs, &done);
                balance
            };
            let (fast, slow) = (skewed(100), skewed(1));
            // The cut moved between the two steps too, both ways.
            for balances in [[&even, &even], [&fast, &slow], [&slow, &fast]] {
                let cuts = balances
                    .map(|b| with_load(list, |load| wavefront::cuts(count, &b.pace(runs), load)));
                deferrals += cuts
                    .iter()
                    .filter(|c| c.deferred.iter().any(|&d| d > 0))
                    .count();
                for (scene, sizes) in [(&reached, "each sphere's"), (&one_size, "one")] {
                    assert!(
                        pool.install(|| stepped_in(runs, scene, balances)) == one,
                        "{runs} runs on {threads} thread(s), cut at {cuts:?}, {sizes} size: differ from one"
                    );
                }
            }
        }
    }
    assert!(deferrals > 0, "no cut deferred a move");
    // Every plan, with none, one or all of each chunk's own units deferred:
    // on one thread each deferral runs in the chunk after its own; on two,
    // also in its own where the chunk after has already ended.
    let plans = wavefront::every_cuts(count);
    assert!(
        plans
            .iter()
            .filter(|c| c.deferred.iter().any(|&d| d > 0))
            .count()
            > 10,
        "{} plans",
        plans.len()
    );
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        for cuts in &plans {
            assert!(
                pool.install(|| planned(&reached, cuts)) == one,
                "planned as {cuts:?} on {threads} thread(s): differs from one run"
            );
        }
    }
}

#[test]
fn the_step_adds_every_listed_pair_once_to_both_spheres_and_moves_each_once() {
    let mut world = squeezed_lattice();
    // Every other pair apart with a spring left, as if it had just parted:
    // the step must clear it.
    let parted: Vec<usize> = {
        let (p, list) = (&world.particles, &world.neighbours);
        let pairs = list.owners().iter().zip(&list.indices).enumerate();
        let reach = |a: usize, b: usize| p.radius[a] + p.radius[b];
        pairs
            .filter(|&(_, (&a, &b))| {
                let (a, b) = (a as usize, b as usize);
                (p.position[a] - p.position[b]).norm() > reach(a, b)
            })
            .map(|(slot, _)| slot)
            .step_by(2)
            .collect()
    };
    assert!(!parted.is_empty(), "no pair apart");
    for &slot in &parted {
        world.pair_history[slot] = Vector3::new(1e-9, -2e-9, 3e-9);
    }
    let (p, list) = (&world.particles, &world.neighbours);
    assert!(list.slabs().len() > 4, "slabs {:?}", list.slabs());
    let law = PreparedLaw::new(world.law);
    let dt = world.dt;
    let mut moved = p.clone();
    let mut springs = world.pair_history.clone();
    let mut sums = vec![ForceCouple::default(); p.len()];
    let scene = Scene {
        walls: &[],
        near_wall: &vec![false; p.len()],
        intruders: &[],
        circumradii: &[],
        law,
        intruder_law: law,
        // The step compiled for the lattice's one size (the runs test steps both).
        one_size: OneSize::of(p),
        gravity: Vector3::zeros(),
        dt,
        stale_beyond_sq: list.stale_beyond_sq(),
    };
    let mut body_springs = BodySprings::new(p.len());
    let stepped = step(
        &mut moved,
        list,
        &scene,
        (&mut springs, &mut sums),
        &mut body_springs,
        (false, &mut Balance::default()),
    );
    assert!(stepped.moved.touched.is_empty() && stepped.moved.fault.is_none());
    assert_eq!(stepped.moved.far, list.is_stale(&moved.position));
    assert!(sums
        .iter()
        .all(|s| s.force == Vector3::zeros() && s.couple == Vector3::zeros()));
    // The same pairs one by one, each added where it belongs.
    let Alone {
        springs: plain_springs,
        sums: plain,
        contacts,
        ..
    } = each_pair_alone(&world, law);
    assert!(contacts > 2 * p.len(), "{contacts} contacts");
    // Springs bitwise (both clear a spring to +0.0).
    assert!(
        bits(springs.iter().copied()) == bits(plain_springs),
        "springs differ"
    );
    // Each sphere moved once, by semi-implicit Euler under its sum.
    let (mut dv, mut dw) = (0.0f64, 0.0f64);
    for (i, sum) in plain.iter().enumerate() {
        let inertia = 0.4 * p.mass[i] * p.radius[i].powi(2);
        dv = dv.max((sum.force * (dt / p.mass[i])).norm());
        dw = dw.max((sum.couple * (p.radius[i] * dt / inertia)).norm());
    }
    assert!(dv > 0.0 && dw > 0.0);
    for (i, sum) in plain.iter().enumerate() {
        let inertia = 0.4 * p.mass[i] * p.radius[i].powi(2);
        let v = p.velocity[i] + sum.force * (dt / p.mass[i]);
        let w = p.angular_velocity[i] - sum.couple * (p.radius[i] * dt / inertia);
        // Only the order of a few additions differs.
        assert!((moved.velocity[i] - v).norm() <= 1e-12 * dv, "sphere {i} v");
        assert!(
            (moved.angular_velocity[i] - w).norm() <= 1e-12 * dw,
            "sphere {i} ω"
        );
        let x = p.position[i] + moved.velocity[i] * dt;
        assert!(
            (moved.position[i] - x).norm() <= 1e-15 * x.norm(),
            "sphere {i} x"
        );
    }
}
