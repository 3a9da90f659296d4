use super::*;

/// Glass beads of the bench kit: r = 3 mm, ρ = 2600 kg/m³.
const RADIUS: f64 = 3e-3;
const DENSITY: f64 = 2600.0;

fn mass() -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * RADIUS.powi(3) * DENSITY
}

fn pair() -> ContactPair {
    ContactPair::spheres(RADIUS, mass(), RADIUS, mass())
}

fn material(restitution: f64) -> ContactLaw {
    ContactLaw::Material {
        youngs_modulus_pa: 1e8,
        poisson_ratio: 0.25,
        restitution,
        friction: 0.385,
        coulomb_cap: CoulombCap::Spring,
    }
}

/// `law` (a material one) with its Coulomb limit on `cap`.
fn capped_on(law: ContactLaw, cap: CoulombCap) -> ContactLaw {
    match law {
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
            coulomb_cap: cap,
        },
        chrono => chrono,
    }
}

/// A head-on collision of two equal spheres, integrated in the relative
/// coordinate with semi-implicit Euler: (contact time, restitution).
fn collide(law: ContactLaw, speed: f64, dt: f64) -> (f64, f64) {
    let p = pair();
    let (mut gap, mut v) = (0.0, -speed); // gap < 0 is overlap; v = d(gap)/dt
    let mut history = Vector3::zeros();
    let mut t = 0.0;
    loop {
        let overlap = -gap;
        let force = if overlap > 0.0 {
            PreparedLaw::new(law)
                .force(p, overlap, -v, Vector3::zeros(), &mut history, dt)
                .normal_n
        } else {
            0.0
        };
        v += force / p.mass_kg * dt;
        gap += v * dt;
        t += dt;
        if gap > 0.0 && t > dt {
            return (t, v / speed);
        }
        assert!(t < 1.0, "the spheres never separated");
    }
}

#[test]
fn undamped_hertz_contact_time_and_restitution_match_the_analytic_ones() {
    let speed = 0.1;
    let (t_c, e) = collide(material(1.0), speed, 1e-8);
    // Hertz: t_c = 2.8683 (m*² / (R* E*² v))^(1/5), E* = E / (2 (1 − ν²)).
    let e_star = 1e8 / (2.0 * (1.0 - 0.25f64.powi(2)));
    let p = pair();
    let expected = 2.8683 * (p.mass_kg.powi(2) / (p.radius_m * e_star.powi(2) * speed)).powf(0.2);
    assert!(
        (t_c - expected).abs() < 2e-3 * expected,
        "{t_c} vs {expected}"
    );
    assert!(
        (e - 1.0).abs() < 1e-4,
        "energy conserved without damping: e = {e}"
    );
}

#[test]
fn tsuji_damping_gives_the_configured_restitution_at_any_speed() {
    for speed in [0.03, 0.1, 1.0] {
        let (_, e) = collide(material(0.7), speed, 1e-8);
        assert!((e - 0.7).abs() < 0.02, "v = {speed} m/s: e = {e}");
    }
}

#[test]
fn chrono_law_is_hertzian_and_mass_scaled() {
    let law = ContactLaw::Chrono {
        normal_stiffness_n_per_m: 1e5,
        normal_damping_per_s: 0.0,
        tangential_stiffness_n_per_m: 0.0,
        tangential_damping_per_s: 0.0,
        friction: 0.5,
        normal_force_may_pull: false,
    };
    let p = pair();
    let mut history = Vector3::zeros();
    let overlap = 1e-5;
    let f = PreparedLaw::new(law).force(p, overlap, 0.0, Vector3::zeros(), &mut history, 1e-5);
    // Chrono scales with the sphere radius, not the pair's effective radius.
    let expected = 1e5 * overlap * (overlap / RADIUS).sqrt();
    assert!((f.normal_n - expected).abs() < 1e-12 * expected);
    // Damped: the approach adds Γ_n m* v √(δ/R).
    let damped = ContactLaw::Chrono {
        normal_stiffness_n_per_m: 1e5,
        normal_damping_per_s: 1e4,
        tangential_stiffness_n_per_m: 0.0,
        tangential_damping_per_s: 0.0,
        friction: 0.5,
        normal_force_may_pull: false,
    };
    let g = PreparedLaw::new(damped).force(p, overlap, 0.01, Vector3::zeros(), &mut history, 1e-5);
    let extra = 1e4 * p.mass_kg * 0.01 * (overlap / RADIUS).sqrt();
    assert!((g.normal_n - expected - extra).abs() < 1e-12 * (expected + extra));
}

#[test]
fn tangential_spring_sticks_then_slides_at_the_coulomb_limit() {
    let law = material(0.7);
    let p = pair();
    let overlap = 2e-5;
    let mut history = Vector3::zeros();
    let slip = Vector3::new(1e-3, 0.0, 0.0);
    // A small slip: the spring resists, below the limit.
    let stick = PreparedLaw::new(law).force(p, overlap, 0.0, slip, &mut history, 1e-6);
    assert!(!stick.sliding);
    assert!(stick.tangential_n.x < 0.0);
    // Keep slipping: the force grows until it is capped at μ F_n, then stays there.
    let mut last = stick;
    for _ in 0..200_000 {
        last = PreparedLaw::new(law).force(p, overlap, 0.0, slip, &mut history, 1e-6);
    }
    assert!(last.sliding);
    let cap = law.friction() * last.normal_n;
    assert!((last.tangential_n.norm() - cap).abs() < 1e-12 * cap);
}

#[test]
fn capping_the_spring_alone_lets_damping_exceed_the_limit_and_slides_undamped() {
    let (p, overlap, dt) = (pair(), 2e-5, 1e-6);
    let spring_law = capped_on(material(0.7), CoulombCap::Spring);
    let total_law = capped_on(material(0.7), CoulombCap::Total);
    let limit = |law: ContactLaw, history: &mut Vector3<f64>, slip: Vector3<f64>| {
        let f = PreparedLaw::new(law).force(p, overlap, 0.0, slip, history, dt);
        (f, law.friction() * f.normal_n)
    };
    // A fast slip on a fresh spring: its damping alone is past μ F_n.
    let fast = Vector3::new(5.0, 0.0, 0.0);
    let (total, cap) = limit(total_law, &mut Vector3::zeros(), fast);
    assert!(total.sliding, "the whole force is capped");
    assert!((total.tangential_n.norm() - cap).abs() < 1e-12 * cap);
    let (spring, cap) = limit(spring_law, &mut Vector3::zeros(), fast);
    assert!(!spring.sliding, "the spring is still short of the limit");
    assert!(
        spring.tangential_n.norm() > 2.0 * cap,
        "{spring:?} vs {cap}"
    );
    // A spring stretched past the limit: cut back to it, no damping added.
    let mut history = Vector3::new(-1e-3, 0.0, 0.0);
    let (slid, cap) = limit(spring_law, &mut history, Vector3::new(1e-3, 0.0, 0.0));
    assert!(slid.sliding);
    assert!((slid.tangential_n.norm() - cap).abs() < 1e-12 * cap);
    assert!(slid.tangential_n.x > 0.0, "against the spring's stretch");
    let (again, _) = limit(spring_law, &mut history, Vector3::zeros());
    assert!(
        (again.tangential_n - slid.tangential_n).norm() < 1e-9 * cap,
        "the cut spring is the history: still at the limit"
    );
}

#[test]
fn normal_force_is_never_attractive() {
    let mut history = Vector3::zeros();
    // Separating fast at a tiny overlap: damping would pull; the force is zero instead.
    let f = PreparedLaw::new(material(0.3)).force(
        pair(),
        1e-9,
        -5.0,
        Vector3::zeros(),
        &mut history,
        1e-6,
    );
    assert_eq!(f.normal_n, 0.0);
}

#[test]
fn chrono_unclamped_normal_force_pulls_when_damping_exceeds_the_spring() {
    let law = |may_pull| ContactLaw::Chrono {
        normal_stiffness_n_per_m: 1e3,
        normal_damping_per_s: 6e3,
        tangential_stiffness_n_per_m: 1e3,
        tangential_damping_per_s: 0.0,
        friction: 0.5,
        normal_force_may_pull: may_pull,
    };
    // Separating at 0.5 m/s at a 1 µm overlap, with 1 mm of tangential spring.
    let (overlap, approach) = (1e-6, -0.5);
    let scale = (overlap / RADIUS).sqrt();
    let expected = scale * (1e3 * overlap - 6e3 * pair().mass_kg * 0.5);
    assert!(expected < 0.0, "damping wins: {expected}");
    let spring = Vector3::new(1e-3, 0.0, 0.0);
    let force = |may_pull| {
        let mut history = spring;
        let f = PreparedLaw::new(law(may_pull)).force(
            pair(),
            overlap,
            approach,
            Vector3::zeros(),
            &mut history,
            1e-6,
        );
        (f, history)
    };
    let (pulled, _) = force(true);
    assert!((pulled.normal_n - expected).abs() < 1e-12 * expected.abs());
    // The Coulomb limit is μ |F_n|: the spring (1e3 · scale · 1 mm) is capped there.
    assert!(pulled.sliding);
    let limit = 0.5 * expected.abs();
    assert!((pulled.tangential_n.norm() - limit).abs() < 1e-9 * limit);
    let (cut, history) = force(false);
    assert_eq!(cut.normal_n, 0.0);
    assert!(cut.sliding && cut.tangential_n.norm() == 0.0);
    assert_eq!(history, Vector3::zeros(), "a zero limit leaves no spring");
    assert!(law(true).normal_force_may_pull() && !law(false).normal_force_may_pull());
}

#[test]
fn a_body_of_its_own_mass_lowers_the_effective_mass_a_wall_does_not() {
    let (r, m) = (RADIUS, mass());
    assert_eq!(ContactPair::body(r, m, None), ContactPair::wall(r, m));
    let plate = ContactPair::body(r, m, Some(0.0167));
    assert!((plate.mass_kg - m * 0.0167 / (m + 0.0167)).abs() < 1e-18);
    assert!(
        plate.mass_kg < m && plate.mass_kg > 0.97 * m,
        "{}",
        plate.mass_kg
    );
    assert_eq!((plate.radius_m, plate.sphere_radius_m), (r, r));
}
