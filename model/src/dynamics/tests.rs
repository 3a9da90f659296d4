use super::*;

fn thesis() -> (HopperParams, GroundSpring) {
    (
        HopperParams::default(),
        GroundSpring {
            stiffness_n_per_m: 625.0,
        },
    )
}

fn run(state: &mut HopperState, u: f64, dt: f64, steps: usize) -> Vec<StepReport> {
    let (p, g) = thesis();
    (0..steps)
        .map(|_| step(state, &p, &g, u, dt).expect("step"))
        .collect()
}

#[test]
fn flight_is_ballistic_for_both_masses() {
    let (p, _) = thesis();
    let mut s = HopperState {
        body_height_m: 1.25,
        foot_height_m: 1.0,
        body_velocity_mps: 0.5,
        foot_velocity_mps: 0.5,
    };
    let u = 3.0;
    run(&mut s, u, 0.01, 10);
    let t: f64 = 0.1;
    let ab = u / p.body_mass_kg - 9.81;
    let af = -u / p.foot_mass_kg - 9.81;
    assert!((s.body_height_m - (1.25 + 0.5 * t + 0.5 * ab * t * t)).abs() < 1e-12);
    assert!((s.foot_height_m - (1.0 + 0.5 * t + 0.5 * af * t * t)).abs() < 1e-12);
    assert!((s.foot_velocity_mps - (0.5 + af * t)).abs() < 1e-12);
}

#[test]
fn touchdown_is_located_inside_the_step() {
    let (p, g) = thesis();
    let mut s = HopperState {
        body_height_m: 0.251,
        foot_height_m: 0.001,
        body_velocity_mps: -1.0,
        foot_velocity_mps: -1.0,
    };
    let r = step(&mut s, &p, &g, 0.0, 0.002).expect("step");
    let expected = ((1.0 + 2.0 * 9.81 * 0.001f64).sqrt() - 1.0) / 9.81;
    let at = r.touchdown_offset_s.expect("touchdown");
    assert!((at - expected).abs() < 1e-12, "{at} vs {expected}");
    assert_eq!(r.phase, GroundPhase::Yielding);
    assert!(s.foot_height_m < 0.0);
}

#[test]
fn a_free_foot_yields_to_the_harmonic_depth_then_rests() {
    // u = 0: the foot alone hits the spring at v0; deepest point P − √(A² + B²).
    let v0 = -0.2;
    let mut s = HopperParams::default().touchdown_state(v0);
    let reports = run(&mut s, 0.0, 1e-3, 200);
    let m = 0.25;
    let omega = (625.0f64 / m).sqrt();
    let p_eq = -m * 9.81 / 625.0;
    let depth = p_eq - (p_eq * p_eq + (v0 / omega).powi(2)).sqrt();
    assert!(
        (s.foot_height_m - depth).abs() < 1e-12,
        "{} vs {depth}",
        s.foot_height_m
    );
    assert_eq!(s.foot_velocity_mps, 0.0);
    assert_eq!(reports.last().map(|r| r.phase), Some(GroundPhase::Static));
    // At rest the ground carries the foot's weight.
    let mean = reports.last().expect("reports").mean_ground_force_n;
    assert!((mean - m * 9.81).abs() < 1e-9);
}

#[test]
fn splitting_a_tick_into_substeps_changes_nothing_but_rounding() {
    let start = HopperParams::default().touchdown_state(-1.0);
    let mut coarse = start;
    let mut fine = start;
    for k in 0..300 {
        let u = 20.0 * (k as f64 * 0.01).sin() + 10.0;
        run(&mut coarse, u, 1e-3, 1);
        run(&mut fine, u, 1e-4, 10);
    }
    assert!((coarse.foot_height_m - fine.foot_height_m).abs() < 1e-12);
    assert!((coarse.body_velocity_mps - fine.body_velocity_mps).abs() < 1e-11);
}

#[test]
fn static_foot_yields_again_when_pushed_past_the_ground_strength() {
    let (p, g) = thesis();
    let mut s = HopperState {
        body_height_m: 0.23,
        foot_height_m: -0.02,
        body_velocity_mps: 0.0,
        foot_velocity_mps: 0.0,
    };
    // Strength k|q| = 12.5 N; holding 10 + 2.45 N < 12.5: stays.
    let held = step(&mut s, &p, &g, 10.0, 1e-3).expect("step");
    assert_eq!(held.phase, GroundPhase::Static);
    assert_eq!(s.foot_height_m, -0.02);
    // 12 + 2.45 N > 12.5 N: yields deeper, then rests.
    step(&mut s, &p, &g, 12.0, 0.05).expect("step");
    assert!(s.foot_height_m < -0.02);
}

#[test]
fn pulling_the_foot_lifts_it_off_without_ground_force() {
    let (p, g) = thesis();
    let mut s = HopperState {
        body_height_m: 0.2,
        foot_height_m: -0.05,
        body_velocity_mps: 0.0,
        foot_velocity_mps: 0.0,
    };
    let r = step(&mut s, &p, &g, -10.0, 1e-3).expect("step");
    assert_eq!(r.phase, GroundPhase::Flight);
    assert_eq!(r.mean_ground_force_n, 0.0);
    assert!(s.foot_velocity_mps > 0.0);
}

#[test]
fn stroke_end_stop_is_an_error_with_the_time() {
    let (p, g) = thesis();
    let mut s = HopperState {
        body_height_m: 1.49,
        foot_height_m: 1.0,
        body_velocity_mps: 1.0,
        foot_velocity_mps: 0.0,
    };
    match step(&mut s, &p, &g, 0.0, 0.1) {
        Err(StepError::StrokeLimit { at_s, spacing_m }) => {
            assert!((spacing_m - 0.5).abs() < 1e-9);
            assert!(at_s > 0.0 && at_s < 0.1);
        }
        other => panic!("expected a stroke error, got {other:?}"),
    }
}

#[test]
fn non_finite_force_is_refused() {
    let (p, g) = thesis();
    let mut s = p.touchdown_state(-0.2);
    assert!(matches!(
        step(&mut s, &p, &g, f64::NAN, 1e-3),
        Err(StepError::NonFinite(..))
    ));
}

/// Forces of a pushing stance, `u_k = 20 + θ0 + θ1 k Δ` (N), and their derivatives.
fn pushed(theta: [f64; 2], k: usize, dt: f64) -> (f64, [f64; 2]) {
    let t = k as f64 * dt;
    (20.0 + theta[0] + theta[1] * t, [1.0, t])
}

fn simulate(theta: [f64; 2]) -> (HopperState, Tangent<2>, f64, [f64; 2]) {
    let (p, g) = thesis();
    let dt = 1e-3;
    let mut s = p.touchdown_state(-0.5);
    let mut tangent = Tangent::<2>::default();
    let (mut rest, mut rest_tangent) = (f64::NAN, [f64::NAN; 2]);
    for k in 0..150 {
        let (u, du) = pushed(theta, k, dt);
        let (report, dr) =
            step_with_tangent(&mut s, &mut tangent, &du, &p, &g, u, dt).expect("step");
        if let (Some(offset), Some(dr)) = (report.rest_offset_s, dr) {
            rest = k as f64 * dt + offset;
            rest_tangent = dr;
        }
    }
    (s, tangent, rest, rest_tangent)
}

#[test]
fn tangents_match_finite_differences_through_yielding_and_rest() {
    let theta = [0.0, 30.0];
    let (_, tangent, rest, rest_tangent) = simulate(theta);
    assert!(
        rest.is_finite(),
        "the foot must come to rest in this scenario"
    );
    let h = 1e-6;
    for i in 0..2 {
        let mut up = theta;
        let mut down = theta;
        up[i] += h;
        down[i] -= h;
        let (a, _, ra, _) = simulate(up);
        let (b, _, rb, _) = simulate(down);
        let fd = |x: f64, y: f64| (x - y) / (2.0 * h);
        let checks = [
            (
                "q_b",
                fd(a.body_height_m, b.body_height_m),
                tangent.body_height[i],
            ),
            (
                "q_f",
                fd(a.foot_height_m, b.foot_height_m),
                tangent.foot_height[i],
            ),
            (
                "v_b",
                fd(a.body_velocity_mps, b.body_velocity_mps),
                tangent.body_velocity[i],
            ),
            ("rest time", fd(ra, rb), rest_tangent[i]),
        ];
        for (name, numeric, exact) in checks {
            assert!(
                (numeric - exact).abs() <= 1e-6 + 1e-4 * numeric.abs(),
                "d{name}/dθ{i}: finite difference {numeric}, tangent {exact}"
            );
        }
        assert_eq!(
            tangent.foot_velocity[i], 0.0,
            "at rest the foot velocity is fixed"
        );
    }
}

#[test]
fn a_foot_pulled_up_before_the_surface_turns_around_above_it() {
    let (p, g) = thesis();
    // Foot 1 cm up, coming down at 0.1 m/s, pulled up hard: it stops 0.15 mm lower.
    let mut s = HopperState {
        body_height_m: 0.2,
        foot_height_m: 0.01,
        body_velocity_mps: -0.1,
        foot_velocity_mps: -0.1,
    };
    let u = -10.0; // foot acceleration −u/m_f − g = +30.19 m/s²
    let r = step(&mut s, &p, &g, u, 0.01).expect("step");
    assert!(r.touchdown_offset_s.is_none(), "no touchdown");
    let a = -u / p.foot_mass_kg - 9.81;
    let lowest = 0.01 - 0.1 * 0.1 / (2.0 * a);
    let t_turn = 0.1 / a;
    let expected = lowest + 0.5 * a * (0.01 - t_turn).powi(2);
    assert!(
        (s.foot_height_m - expected).abs() < 1e-12,
        "{} vs {expected}",
        s.foot_height_m
    );
}
