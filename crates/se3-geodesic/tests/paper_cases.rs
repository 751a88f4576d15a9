//! The paper's Sec. 6.3 comparison: the optimal plan costs less than cubic YX Euler angles
//! meeting the same boundary conditions (Figures 3-6 (c) plot `J_Euler − J_optimal`).
//!
//! Cases (start at rest at `R_Y(π/2) R_X(0)`, end at rest):
//! - Sec. 6.1: the printed `R_P` of `shared/reference/paper-6-1-expected.json` (4 digits,
//!   not orthonormal to better than 1e-4, so its YX angles are taken from entries (0,0),
//!   (2,0), (1,1), (1,2) and the rotation rebuilt), over `[0, t_i − ε] = [0, 0.48]` s;
//! - Tables 3-5, over `[0, t_i − ε] = [0, 0.08]` s: REPRESENTATIVE impact orientations
//!   `(θ, φ) = (0.5, 0.0), (1.0, 0.1), (0.6, −0.3)` — the exact ones come from the planner.
//!
//! With `φ = 0` at both ends the Euler plan is the rotation about `y` with cubic timing,
//! which is the geodesic itself: there the two costs are equal (to rounding), not ordered,
//! and the test says so; any `φ ≠ 0` makes the inequality strict.

mod common;

use common::*;
use se3_geodesic::{Options, SolverUsed, euler_baseline, plan};

const FRAC_PI_2: f64 = std::f64::consts::FRAC_PI_2;

/// `(J_Euler − J_optimal)` at the end, and its cumulative version sampled on 50 points.
fn difference(theta: f64, phi: f64, t_b: f64) -> (f64, f64, Vec<f64>) {
    let a = at_rest(yx(FRAC_PI_2, 0.0));
    let b = at_rest(yx(theta, phi));
    let opt = plan(&a, &b, 0.0, t_b, &Options::default()).unwrap();
    assert_eq!(opt.solver(), SolverUsed::ClosedForm);
    let eul = euler_baseline(&a, &b, 0.0, t_b).unwrap();
    // The Euler plan meets the same boundary conditions.
    for t in [0.0, t_b] {
        let (so, se) = (opt.eval(t).unwrap(), eul.eval(t).unwrap());
        assert!(angle_between(&so.orientation, &se.orientation) < 1e-14);
        assert!(se.angular_velocity.norm() < 1e-12);
    }
    // The translation is the same cubic in both.
    assert_eq!(opt.cost().translational, eul.cost().translational);
    let cum: Vec<f64> = (0..=50)
        .map(|i| {
            let t = t_b * i as f64 / 50.0;
            eul.cost_until(t).unwrap().rotational - opt.cost_until(t).unwrap().rotational
        })
        .collect();
    let d = eul.cost().rotational - opt.cost().rotational;
    // The cumulative curve ends at the total.
    assert!((cum[50] - d).abs() <= 1e-12 * opt.cost().rotational);
    (d, opt.cost().rotational, cum)
}

#[test]
fn section_6_1_optimal_is_cheaper_than_euler() {
    let e = reference("paper-6-1-expected.json");
    let r = mat3(&e["paddle_orientation"]);
    let theta = (-r[(2, 0)]).atan2(r[(0, 0)]);
    let phi = (-r[(1, 2)]).atan2(r[(1, 1)]);
    assert!((theta - 0.533).abs() < 1e-3 && (phi - 0.0106).abs() < 1e-3);
    let (d, j, _) = difference(theta, phi, 0.48);
    // Second order in the deviation from the geodesic (φ ≈ 0.01): small but far above
    // rounding (~1e-13 J).
    assert!(d > 1e-9 * j, "J_Euler − J_optimal = {d:e} (J = {j})");
}

#[test]
fn tables_3_to_5_representative_optimal_is_cheaper_than_euler() {
    for (theta, phi) in [(1.0, 0.1), (0.6, -0.3), (0.5, 0.01)] {
        let (d, j, _) = difference(theta, phi, 0.08);
        assert!(
            d > 1e-6 * j,
            "({theta}, {phi}): J_Euler − J_optimal = {d:e} (J = {j})"
        );
    }
    // φ = 0 at both ends: the Euler plan is the geodesic.
    let (d, j, cum) = difference(0.5, 0.0, 0.08);
    assert!(d.abs() <= 1e-12 * j, "(0.5, 0): {d:e}");
    assert!(cum.iter().all(|c| c.abs() <= 1e-12 * j));
}

#[test]
fn cumulative_cost_is_monotone_and_matches_total() {
    let a = at_rest(yx(FRAC_PI_2, 0.0));
    let mut b = at_rest(yx(1.0, 0.1));
    b.angular_velocity = nalgebra::Vector3::new(0.5, -1.0, 2.0);
    b.velocity = nalgebra::Vector3::new(1.4, 0.0, -0.1);
    let traj = plan(&a, &b, 0.0, 0.08, &Options::default()).unwrap();
    let mut prev = 0.0;
    for i in 0..=100 {
        let c = traj.cost_until(0.08 * i as f64 / 100.0).unwrap();
        assert!(c.rotational >= prev - 1e-12 * traj.cost().rotational);
        prev = c.rotational;
    }
    let total = traj.cost_until(0.08).unwrap();
    assert!((total.rotational - traj.cost().rotational).abs() <= 1e-12 * total.rotational);
    assert_eq!(traj.cost_until(0.0).unwrap().rotational, 0.0);
    assert_eq!(
        traj.weighted_cost(),
        traj.cost().rotational + traj.cost().translational
    );
}
