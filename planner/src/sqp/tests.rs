//! The SQP on a textbook problem.

use super::*;

/// Hock & Schittkowski problem 71: `x1 x4 (x1 + x2 + x3) + x3` with
/// `x1 x2 x3 x4 ≥ 25`, `Σ x_i² = 40`, `1 ≤ x ≤ 5`; optimum 17.0140173 at
/// (1, 4.7429994, 3.8211503, 1.3794082).
struct Hs071;

impl Problem for Hs071 {
    fn dimension(&self) -> usize {
        4
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![1.0; 4], vec![5.0; 4])
    }
    fn objective(&self, x: &[f64]) -> (f64, DVector<f64>) {
        let f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
        let g = DVector::from_vec(vec![
            x[3] * (2.0 * x[0] + x[1] + x[2]),
            x[0] * x[3],
            x[0] * x[3] + 1.0,
            x[0] * (x[0] + x[1] + x[2]),
        ]);
        (f, g)
    }
    fn linearise(&self, x: &[f64]) -> Linearised {
        let product = x[0] * x[1] * x[2] * x[3];
        Linearised {
            equality: DVector::from_element(1, x.iter().map(|v| v * v).sum::<f64>() - 40.0),
            inequality: DVector::from_element(1, 25.0 - product),
            equality_jacobian: DMatrix::from_row_slice(
                1,
                4,
                &[2.0 * x[0], 2.0 * x[1], 2.0 * x[2], 2.0 * x[3]],
            ),
            inequality_jacobian: DMatrix::from_row_slice(
                1,
                4,
                &[
                    -x[1] * x[2] * x[3],
                    -x[0] * x[2] * x[3],
                    -x[0] * x[1] * x[3],
                    -x[0] * x[1] * x[2],
                ],
            ),
        }
    }
}

#[test]
fn a_nan_constraint_value_is_an_infinite_violation() {
    let mut lin = Hs071.linearise(&[1.0, 5.0, 5.0, 1.0]);
    assert!(lin.violation().is_finite());
    lin.inequality[0] = f64::NAN;
    assert_eq!(lin.violation(), f64::INFINITY);
}

#[test]
fn solves_hock_schittkowski_71_from_its_standard_start() {
    let settings = Settings {
        feasibility_tolerance: 1e-12,
        step_tolerance: 1e-12,
        objective_tolerance: 1e-15,
        max_evaluations: 200,
        stall_violation: 1e-3,
    };
    let out = minimize(&Hs071, &[1.0, 5.0, 5.0, 1.0], &settings);
    assert!(
        matches!(
            out.ending,
            Ending::StepConverged | Ending::ObjectiveConverged
        ),
        "{out:?}"
    );
    assert!((out.objective - 17.014_017_3).abs() < 1e-6, "{out:?}");
    let expected = [1.0, 4.742_999_4, 3.821_150_3, 1.379_408_2];
    for (x, e) in out.x.iter().zip(expected) {
        assert!((x - e).abs() < 1e-6, "{out:?}");
    }
    assert!(out.violation <= 1e-12);
}
