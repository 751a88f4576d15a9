//! The seed paper's Sec. 6.1 worked example: from the printed v⁻, v⁺, ω⁻ and the wanted
//! (ω_y⁺, ω_z⁺), the inverse reproduces the printed R_P and v_P.
//!
//! The reference numbers are read from `shared/reference/` (the repository is cloned beside
//! `shared/`). Tolerance 5e-4 (the issue's): the print has 4 decimals (±5e-5). The rounding
//! of the printed inputs alone moves `v_P` by at most 5e-5 m/s (first-order sensitivity,
//! checked below). The observed gap is 5.1e-5 in R_P and 1.6e-4 m/s in v_Px; the part not
//! explained by the inputs is within the rounding of the recovered parameters of
//! parameters.md (`∂v_Px/∂e_v ≈ −2.4 m/s`, so the ±5e-4 rounding of `e_v = 0.615` alone is
//! worth up to 1.2e-3 m/s).

use nalgebra::{Matrix3, Vector3};
use reset_map::{BallTwist, InverseRequest, PaddleParameters, PaddleState, forward, inverse};
use serde_json::Value;

const TOL: f64 = 5e-4;

use test_support::{reference_json as read, vec3 as vector};

fn request() -> (InverseRequest, Value) {
    let scenario = read("paper-6-1.json");
    let expected = read("paper-6-1-expected.json");
    // The spin is constant in free flight (Sec. 3), so ω⁻ is the initial spin.
    let req = InverseRequest {
        velocity_before: vector(&expected["impact_ball_velocity_before"]),
        spin_before: vector(&scenario["ball"]["spin"]),
        velocity_after: vector(&expected["impact_ball_velocity_after"]),
        spin_after_y: scenario["target"]["spin"]["y"].as_f64().expect("number"),
        spin_after_z: scenario["target"]["spin"]["z"].as_f64().expect("number"),
    };
    (req, expected)
}

#[test]
fn inverse_reproduces_the_printed_paddle() {
    let (req, expected) = request();
    assert_eq!(req.spin_before, Vector3::new(0.0, 150.0, 0.0));
    assert_eq!((req.spin_after_y, req.spin_after_z), (-100.0, 0.0));
    let p = PaddleParameters::serra2016();
    let sol = inverse(&p, &req).expect("Sec. 6.1 is reachable");

    let rows: Vec<Vec<f64>> =
        serde_json::from_value(expected["paddle_orientation"].clone()).expect("3x3");
    let r_print = Matrix3::from_fn(|i, j| rows[i][j]);
    let v_print = vector(&expected["paddle_velocity"]);

    let e_r = (sol.orientation.matrix() - r_print).amax();
    let e_v = (sol.velocity - v_print).amax();
    eprintln!(
        "Sec. 6.1: R_P (column-major) = {:?}, v_P = {:?}, max |dR| = {e_r:e}, \
         max |dv_P| = {e_v:e}",
        sol.orientation.matrix().as_slice(),
        sol.velocity.as_slice()
    );
    assert!(e_r <= TOL, "R_P off by {e_r:e}");
    assert!(e_v <= TOL, "v_P off by {e_v:e} m/s");
    // The paper's θ ∈ [0, π] range holds here (n_x > 0).
    assert!(sol.theta > 0.0 && sol.theta < std::f64::consts::PI);

    // And the forward map of that paddle returns the printed v⁺ (to rounding).
    let after = forward(
        &p,
        &BallTwist {
            velocity: req.velocity_before,
            spin: req.spin_before,
        },
        &PaddleState {
            orientation: sol.orientation,
            velocity: sol.velocity,
        },
    )
    .expect("an impact");
    assert!((after.velocity - req.velocity_after).amax() <= 1e-12);
    assert!((after.spin - sol.spin_after).amax() <= 1e-10);
}

/// The rounding of the printed inputs (±5e-5 in each of v⁻, v⁺) moves v_P by at most
/// Σ |∂v_P/∂x_i| · 5e-5 — computed here by central differences (step 1e-6, whose own error
/// is O(1e-12)) — and that is below 6e-5, an order under the tolerance.
#[test]
fn print_rounding_of_the_inputs_is_small() {
    let (req, _) = request();
    let p = PaddleParameters::serra2016();
    let base = inverse(&p, &req).expect("reachable");
    let mut bound = Vector3::zeros();
    for which in 0..2 {
        for i in 0..3 {
            let h = 1e-6;
            let shifted = |s: f64| {
                let mut r = req;
                if which == 0 {
                    r.velocity_before[i] += s;
                } else {
                    r.velocity_after[i] += s;
                }
                inverse(&p, &r).expect("reachable").velocity
            };
            let d = (shifted(h) - shifted(-h)) / (2.0 * h);
            bound += d.abs() * 5e-5;
        }
    }
    eprintln!(
        "input-rounding bound on v_P: {:?}, v_P = {:?}",
        bound.as_slice(),
        base.velocity.as_slice()
    );
    assert!(bound.amax() < 6e-5);
}
