use super::*;
use crate::intruder::Motion;

const RADIUS: f64 = 3e-3;
const DENSITY: f64 = 2600.0;

fn law(restitution: f64, friction: f64) -> ContactLaw {
    ContactLaw::Material {
        youngs_modulus_pa: 1e8,
        poisson_ratio: 0.25,
        restitution,
        friction,
        coulomb_cap: crate::law::CoulombCap::Spring,
    }
}

fn floor() -> Wall {
    Wall {
        point: Vector3::zeros(),
        normal: Vector3::z(),
    }
}

/// A box of walls around `[0, size]³`.
fn box_walls(size: f64) -> Vec<Wall> {
    let mut walls = Vec::new();
    for axis in 0..3 {
        let mut normal = Vector3::zeros();
        normal[axis] = 1.0;
        walls.push(Wall {
            point: Vector3::zeros(),
            normal,
        });
        let mut far = Vector3::zeros();
        far[axis] = size;
        walls.push(Wall {
            point: far,
            normal: -normal,
        });
    }
    walls
}

/// `n` spheres on a jittered lattice in a 3 cm box, moving in pseudo-random directions.
fn gas(n: usize, speed: f64) -> Particles {
    let mut p = Particles::default();
    let side = (n as f64).cbrt().ceil() as usize;
    for k in 0..n {
        let (a, b, c) = (k % side, (k / side) % side, k / (side * side));
        let at =
            |i: usize, phase: f64| 0.005 + i as f64 * 0.0075 + 0.0005 * (k as f64 * phase).sin();
        p.push(
            Vector3::new(at(a, 1.3), at(b, 2.1), at(c, 0.7)),
            RADIUS,
            DENSITY,
        );
        let dir = Vector3::new(
            (k as f64 * 0.61).sin(),
            (k as f64 * 1.37).cos(),
            (k as f64 * 0.29).sin(),
        );
        p.velocity[k] = dir.normalize() * speed;
    }
    p
}

#[test]
fn elastic_frictionless_spheres_conserve_energy_through_many_collisions() {
    let mut w = DemWorld::new(
        gas(27, 0.5),
        box_walls(0.03),
        law(1.0, 0.0),
        Vector3::zeros(),
        1e-6,
        6e-4,
    );
    let before = w.particles.kinetic_energy();
    for _ in 0..100_000 {
        w.step();
    }
    let after = w.particles.kinetic_energy();
    assert!(
        (after - before).abs() < 1e-3 * before,
        "{before} J -> {after} J"
    );
}

#[test]
fn a_sphere_resting_on_the_floor_carries_its_weight() {
    let mut p = Particles::default();
    p.push(Vector3::new(0.0, 0.0, RADIUS), RADIUS, DENSITY);
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut w = DemWorld::new(p, vec![floor()], law(0.3, 0.5), g, 5e-6, 6e-4);
    for _ in 0..40_000 {
        w.step();
    }
    let p = &w.particles;
    assert!(p.velocity[0].norm() < 1e-6, "at rest: {:?}", p.velocity[0]);
    // Hertz: m g = 4/3 E* √R δ^(3/2) with E* = E/(2(1−ν²)) for a sphere on a like wall.
    let e_star = 1e8 / (2.0 * (1.0 - 0.0625));
    let weight = p.mass[0] * 9.81;
    let overlap = (weight / (4.0 / 3.0 * e_star * RADIUS.sqrt())).powf(2.0 / 3.0);
    let depth = RADIUS - p.position[0].z;
    assert!(
        (depth - overlap).abs() < 1e-3 * overlap,
        "overlap {depth} vs {overlap}"
    );
}

/// A gas of `spheres` in a box of edge `edge_m`, stepped `steps` times on a
/// pool of `threads` threads.
fn gas_on_threads(threads: usize, spheres: usize, edge_m: f64, steps: usize) -> DemWorld {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let g = Vector3::new(0.0, 0.0, -9.81);
        let mut w = DemWorld::new(
            gas(spheres, 0.3),
            box_walls(edge_m),
            law(0.7, 0.385),
            g,
            5e-6,
            6e-4,
        );
        for _ in 0..steps {
            w.step();
        }
        w
    })
}

/// Two worlds hold bitwise the same spheres in the same order.
fn assert_bitwise_equal(a: &DemWorld, b: &DemWorld) {
    assert_eq!(a.original_ids(), b.original_ids());
    for i in 0..a.particles.len() {
        for k in 0..3 {
            assert_eq!(
                a.particles.position[i][k].to_bits(),
                b.particles.position[i][k].to_bits(),
                "sphere {i}"
            );
            assert_eq!(
                a.particles.angular_velocity[i][k].to_bits(),
                b.particles.angular_velocity[i][k].to_bits(),
                "sphere {i}"
            );
        }
    }
}

#[test]
fn one_and_two_threads_give_bitwise_identical_results() {
    assert_bitwise_equal(
        &gas_on_threads(1, 64, 0.03, 1_000),
        &gas_on_threads(2, 64, 0.03, 1_000),
    );
}

#[test]
fn pair_forces_are_exactly_opposite_so_momentum_is_conserved() {
    let mut w = DemWorld::new(
        gas(27, 0.5),
        Vec::new(),
        law(0.7, 0.385),
        Vector3::zeros(),
        1e-6,
        6e-4,
    );
    let momentum = |p: &Particles| {
        (0..p.len())
            .map(|i| p.velocity[i] * p.mass[i])
            .sum::<Vector3<f64>>()
    };
    let before = momentum(&w.particles);
    for _ in 0..20_000 {
        w.step();
    }
    let after = momentum(&w.particles);
    let scale = w.particles.mass[0] * 0.5;
    assert!(
        (after - before).norm() < 1e-12 * scale * 27.0,
        "{before:?} -> {after:?}"
    );
}

/// A sphere released at rest on a plane inclined by `degrees`: its acceleration
/// along the slope over 50 ms.
fn slope_acceleration(degrees: f64, friction: f64) -> f64 {
    let theta = degrees.to_radians();
    let normal = Vector3::new(-theta.sin(), 0.0, theta.cos());
    let down_slope = Vector3::new(theta.cos(), 0.0, theta.sin()) * -1.0;
    let mut p = Particles::default();
    p.push(normal * RADIUS, RADIUS, DENSITY);
    let plane = Wall {
        point: Vector3::zeros(),
        normal,
    };
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (dt, steps) = (2e-6, 25_000);
    let mut w = DemWorld::new(p, vec![plane], law(0.5, friction), g, dt, 6e-4);
    for _ in 0..steps {
        w.step();
    }
    w.particles.velocity[0].dot(&down_slope) / (dt * steps as f64)
}

#[test]
fn a_sphere_rolls_without_slipping_below_the_friction_angle_and_slides_above() {
    let mu: f64 = 0.385;
    // Rolling: a = 5/7 g sin θ while tan θ < 3.5 μ (θ < 53.4° here).
    let rolling = slope_acceleration(20.0, mu);
    let expected = 5.0 / 7.0 * 9.81 * 20f64.to_radians().sin();
    assert!(
        (rolling - expected).abs() < 0.01 * expected,
        "rolling: {rolling} vs {expected}"
    );
    // Sliding: a = g (sin θ − μ cos θ).
    let theta = 70f64.to_radians();
    let sliding = slope_acceleration(70.0, mu);
    let expected = 9.81 * (theta.sin() - mu * theta.cos());
    assert!(
        (sliding - expected).abs() < 0.01 * expected,
        "sliding: {sliding} vs {expected}"
    );
}

/// A sphere released at rest on a resting plate (an intruder) inclined by
/// `degrees`, the plate's contacts of `plate_friction` if set: its
/// acceleration along the slope over 50 ms.
fn plate_slope_acceleration(degrees: f64, plate_friction: Option<f64>) -> f64 {
    let theta = degrees.to_radians();
    let rotation = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -theta).into_inner();
    let normal = rotation * Vector3::z();
    let down_slope = Vector3::new(theta.cos(), 0.0, theta.sin()) * -1.0;
    let mut p = Particles::default();
    p.push(normal * RADIUS, RADIUS, DENSITY);
    let half = Vector3::new(0.1, 0.1, 0.01);
    let plate = Intruder {
        center: -normal * half.z,
        rotation,
        half_extents: half,
        motion: Motion::Kinematic {
            velocity: Vector3::zeros(),
        },
        force: Vector3::zeros(),
        torque: Vector3::zeros(),
        contact_mass_kg: None,
    };
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (dt, steps) = (2e-6, 25_000);
    let law = law(0.5, 0.385);
    let mut w = DemWorld::new(p, Vec::new(), law, g, dt, 6e-4).with_intruders(vec![plate]);
    w.intruder_law = plate_friction.map(|mu| law.with_friction(mu));
    for _ in 0..steps {
        w.step();
    }
    w.particles.velocity[0].dot(&down_slope) / (dt * steps as f64)
}

#[test]
fn a_plate_of_its_own_friction_lets_a_sphere_slide_where_the_law_would_roll_it() {
    let sin = 20f64.to_radians().sin();
    let rolling = plate_slope_acceleration(20.0, None);
    let expected = 5.0 / 7.0 * 9.81 * sin;
    assert!(
        (rolling - expected).abs() < 0.01 * expected,
        "the law's friction: rolls at {rolling}, not {expected}"
    );
    let sliding = plate_slope_acceleration(20.0, Some(0.0));
    let expected = 9.81 * sin;
    assert!(
        (sliding - expected).abs() < 0.01 * expected,
        "a frictionless plate: slides at {sliding}, not {expected}"
    );
}

#[test]
fn a_world_of_many_slabs_is_bitwise_the_same_on_any_number_of_threads() {
    // The slabs are cut into as many runs as the pool has threads.
    let one = gas_on_threads(1, 1500, 0.1, 600);
    assert!(
        one.neighbours.slabs().len() > 6,
        "{:?}",
        one.neighbours.slabs()
    );
    for threads in [2, 3, 5] {
        assert_bitwise_equal(&one, &gas_on_threads(threads, 1500, 0.1, 600));
    }
}

#[test]
fn the_move_tells_when_the_list_is_stale_as_a_check_of_every_sphere_would() {
    let mut w = gas_on_threads(2, 300, 0.06, 0);
    let mut stale_steps = 0;
    for _ in 0..2_000 {
        w.try_step().expect("a gas in its box");
        assert_eq!(w.list_stale, w.neighbours.is_stale(&w.particles.position));
        stale_steps += usize::from(w.list_stale);
    }
    assert!(stale_steps > 3, "{stale_steps} stale steps");
    // Spheres changed from outside: the next step checks them itself.
    w.particles_mut().position[0].x += 10.0 * w.skin;
    assert!(w.check_list && !w.list_stale);
    let mut before = vec![Vector3::zeros(); w.particles.len()];
    for (k, &id) in w.original_ids().iter().enumerate() {
        before[id] = w.particles.position[k];
    }
    w.step();
    // The list was rebuilt where the spheres were when the step began.
    assert!(!w.check_list);
    for (k, &id) in w.original_ids().iter().enumerate() {
        assert_eq!(w.neighbours.built_positions()[k], before[id], "sphere {id}");
    }
}

#[test]
fn a_timed_step_computes_what_a_plain_one_does_and_counts_its_stages() {
    let plain = gas_on_threads(1, 64, 0.03, 300);
    let mut timed = DemWorld::new(
        gas(64, 0.3),
        box_walls(0.03),
        law(0.7, 0.385),
        Vector3::new(0.0, 0.0, -9.81),
        5e-6,
        6e-4,
    );
    let mut times = StageTimes::default();
    for _ in 0..300 {
        timed.step_timed(&mut times);
    }
    assert_bitwise_equal(&plain, &timed);
    assert_eq!(times.steps, 300);
    assert!(times.rebuilds > 0, "the gas moves past the skin");
    assert!(times.pairs > std::time::Duration::ZERO);
    assert!(times.spheres > std::time::Duration::ZERO);
    // No more busy than the pool's threads could be in the pass's wall time.
    assert!(times.tasks_busy <= times.threads_time, "{times:?}");
    let busy = times.threads_busy_pct();
    assert!(busy > 0.0 && busy <= 100.0, "{busy} %");
    let census = timed.pair_census();
    assert_eq!(census.spheres, 64);
    assert_eq!(census.listed, timed.neighbours.indices.len());
    assert!(census.touching <= census.listed);
}

/// One sphere of `RADIUS` at height `z` over the floor, falling at `vz`,
/// without gravity, the skin `skin`.
fn over_the_floor(z: f64, vz: f64, skin: f64) -> DemWorld {
    let mut p = Particles::default();
    p.push(Vector3::new(0.0, 0.0, z), RADIUS, DENSITY);
    p.velocity[0].z = vz;
    DemWorld::new(
        p,
        vec![floor()],
        law(0.7, 0.385),
        Vector3::zeros(),
        5e-5,
        skin,
    )
}

#[test]
fn a_sphere_built_just_out_of_a_walls_reach_is_pushed_by_it_before_the_list_is_rebuilt() {
    // 0.5 mm above touching at the build, falling 25 µm a step: it touches
    // after 20 steps and is still within half the 1.2 mm skin at 23.
    let skin = 1.2e-3;
    let mut w = over_the_floor(RADIUS + 0.5e-3, -0.5, skin);
    let built = w.neighbours.built_positions()[0];
    for _ in 0..23 {
        w.step();
    }
    let p = &w.particles;
    assert!(
        (p.position[0] - built).norm() < skin / 2.0,
        "not stale yet: moved {}",
        (p.position[0] - built).norm()
    );
    assert!(
        p.position[0].z < RADIUS,
        "it overlaps the floor: {}",
        p.position[0].z
    );
    assert!(
        p.velocity[0].z > -0.45,
        "the floor pushes it: v_z {}",
        p.velocity[0].z
    );
}

#[test]
fn a_sphere_grown_from_outside_onto_a_wall_is_pushed_by_it_at_the_next_step() {
    // 8 mm up: beyond its radius plus the skin from the floor when built.
    let mut w = over_the_floor(8e-3, 0.0, 1.2e-3);
    w.step();
    assert_eq!(w.particles.velocity[0].z, 0.0, "nothing touches it");
    w.particles_mut().radius[0] = 8.5e-3;
    w.step();
    assert!(
        w.particles.velocity[0].z > 0.0,
        "the floor pushes the grown sphere: v_z {}",
        w.particles.velocity[0].z
    );
}

#[test]
fn a_sphere_grown_from_outside_among_spheres_of_one_size_is_pushed_at_the_next_step() {
    // Spheres 0.2 mm apart, within the 1 mm skin (listed) but not touching,
    // and one far off.
    let mut p = Particles::default();
    for x in [0.0, 2.0 * RADIUS + 2e-4, 10.0 * RADIUS] {
        p.push(Vector3::new(x, 0.0, 0.0), RADIUS, DENSITY);
    }
    let mut w = DemWorld::new(p, Vec::new(), law(0.5, 0.3), Vector3::zeros(), 1e-6, 1e-3);
    w.step();
    assert!(w.one_size.is_some(), "three spheres of one size");
    assert!(
        w.particles.velocity.iter().all(|v| *v == Vector3::zeros()),
        "nothing touches"
    );
    let grown = (0..3)
        .find(|&i| w.original_ids()[i] == 0)
        .expect("the first sphere");
    w.particles_mut().radius[grown] = RADIUS + 4e-4;
    w.step();
    assert_eq!(w.one_size, None, "one sphere grown");
    let pushed = w.particles.velocity[grown];
    assert!(
        pushed.x < 0.0,
        "its neighbour pushes the grown sphere away: {pushed:?}"
    );
}
