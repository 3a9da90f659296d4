//! Encoding, cost and Jacobian of the stance NLP.

use super::*;
use crate::stance::StanceStart;
use granhop_model::{GroundSpring, HopperParams};

#[test]
fn bernstein_encoding_round_trips_and_cost_matches_the_integral() {
    let model = StanceModel {
        params: HopperParams::default(),
        ground: GroundSpring {
            stiffness_n_per_m: 625.0,
        },
        impact_velocity_mps: -0.2,
        start: StanceStart::nominal(&HopperParams::default(), -0.2),
        extraction_stiffness_n_per_m: 0.0,
        unloading_compliance_m_per_n: 0.0,
        stance_duration_s: 0.3,
        tick_s: 1e-3,
    };
    let settings = PlannerSection {
        optimise_lift_off_accel: false,
        ..Default::default()
    };
    let f = Formulation::new(model, settings);
    let x = vec![0.3, -1.2, 2.5, 0.7, 1.1, -0.6];
    let back = f.encode(&f.decode(&x));
    for (a, b) in x.iter().zip(&back) {
        assert!((a - b).abs() < 1e-12, "{x:?} vs {back:?}");
    }
    // Stance part of the cost equals a quadrature of u².
    let d = f.decode(&x);
    let n = 20000;
    let h = 0.3 / n as f64;
    let quad: f64 = (0..n)
        .map(|k| d.u.value((k as f64 + 0.5) * h).powi(2) * h)
        .sum();
    let lo = f.lift_off(&d);
    let stance_cost = f.cost_si(&x) - lo.force_n.powi(2) * lo.duration_s;
    assert!(
        (quad - stance_cost).abs() < 1e-6 * quad,
        "{quad} vs {stance_cost}"
    );
}

#[test]
fn jacobian_matches_finite_differences_of_the_full_constraints() {
    let model = StanceModel {
        params: HopperParams::default(),
        ground: GroundSpring {
            stiffness_n_per_m: 625.0,
        },
        impact_velocity_mps: -0.5,
        start: StanceStart::nominal(&HopperParams::default(), -0.5),
        extraction_stiffness_n_per_m: 0.0,
        unloading_compliance_m_per_n: 0.0,
        stance_duration_s: 0.3,
        tick_s: 1e-3,
    };
    let f = Formulation::new(model, PlannerSection::default());
    // A pushing stance with the foot yielding, resting and yielding again.
    let x = vec![0.1, 0.4, 1.6, 2.4, 1.8, -0.6, 3.0];
    let (values, jac_eq, jac_in) = f.jacobian(&x);
    assert_eq!(values, f.constraints(&x).0);
    let n = f.dimension();
    let h = 1e-6;
    for j in 0..n {
        let (mut up, mut down) = (x.clone(), x.clone());
        up[j] += h;
        down[j] -= h;
        let (a, b) = (f.constraints(&up).0, f.constraints(&down).0);
        let rows = a
            .equality
            .iter()
            .chain(&a.inequality)
            .zip(b.equality.iter().chain(&b.inequality));
        let exact = (0..3)
            .map(|r| jac_eq[(r, j)])
            .chain((0..f.inequality_count()).map(|r| jac_in[(r, j)]));
        for (r, ((hi, lo), exact)) in rows.zip(exact).enumerate() {
            let numeric = (hi - lo) / (2.0 * h);
            assert!(
                (numeric - exact).abs() <= 1e-5 + 1e-4 * numeric.abs(),
                "row {r}, column {j}: finite difference {numeric}, Jacobian {exact}"
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences_from_a_measured_start_with_drag_and_push() {
    let p = HopperParams::default();
    let model = StanceModel {
        params: p,
        ground: GroundSpring {
            stiffness_n_per_m: 1200.0,
        },
        impact_velocity_mps: -0.2,
        // A tick after touching a heap 4 mm above the surface, faster than V0.
        start: StanceStart {
            state: granhop_model::HopperState {
                body_height_m: 0.253,
                foot_height_m: 0.0035,
                body_velocity_mps: -0.31,
                foot_velocity_mps: -0.28,
            },
            surface_height_m: 0.004,
        },
        extraction_stiffness_n_per_m: 40.0,
        unloading_compliance_m_per_n: 2e-6,
        stance_duration_s: 0.3,
        tick_s: 1e-3,
    };
    let f = Formulation::new(model, PlannerSection::default());
    let x = vec![0.1, 0.4, 1.6, 2.4, 1.8, -0.3, 2.0];
    let (values, jac_eq, _) = f.jacobian(&x);
    let h = 1e-6;
    for j in 0..f.dimension() {
        let mut up = x.clone();
        up[j] += h;
        let mut down = x.clone();
        down[j] -= h;
        let (a, b) = (f.constraints(&up).0, f.constraints(&down).0);
        for r in 0..3 {
            let fd = (a.equality[r] - b.equality[r]) / (2.0 * h);
            assert!(
                (fd - jac_eq[(r, j)]).abs() < 1e-4 * (1.0 + fd.abs()),
                "row {r} col {j}: {fd} vs {}",
                jac_eq[(r, j)]
            );
        }
    }
    assert!(values.equality.iter().all(|v| v.is_finite()));
    // The cost's gradient, the lift-off's part through the held force too.
    let gradient = f.cost_gradient(&x);
    for (j, g) in gradient.iter().enumerate() {
        let mut up = x.clone();
        up[j] += h;
        let mut down = x.clone();
        down[j] -= h;
        let fd = (f.cost(&up) - f.cost(&down)) / (2.0 * h);
        assert!(
            (fd - g).abs() < 1e-5 * (1.0 + fd.abs()),
            "cost col {j}: {fd} vs {g}"
        );
    }
}
