//! Property tests: the inverse is the exact inverse of the forward map, both ways; the
//! forward map agrees with its coordinate-free closed form; unreachable requests fail
//! with the right error.
//!
//! # Tolerances
//!
//! Each of `forward` and `inverse` is a few dozen floating-point operations, each with
//! relative error ≤ ε = 2.2e-16, on quantities bounded by the velocity scale `V` (m/s,
//! [`crate::common::velocity_scale`]) and the spin scale `Ω = e_c V + |ω⁻| + |ω⁺|` (rad/s). Round
//! trips amplify these errors by the conditioning of the inverse, which the generators
//! bound explicitly:
//! - `1 / cos∠(n, Δv) ≤ 20` (the square root in `n`; the reach ratio `ρ ≤ 0.99` gives
//!   `cos = √(1 − ρ²) ≥ 0.14`),
//! - `|Δv| / |Δv_x| ≤ 20` (the x-spin rule divides by `Δv_x`),
//! - `V / |Δv| ≤ 20` (errors are relative to `V`, directions to `|Δv|`).
//!
//! The product of the three factors, 8000, times ~50 operations times ε is 9e-11, so a
//! bound of 1e-9 (relative to `V`, `Ω`, or absolute for unit vectors) holds with margin and
//! still fails on any formula error (those are O(1)). Each test also asserts that all
//! [`crate::common::CASES`] cases ran (rejected draws are not counted; replayed regression seeds
//! are, hence "at least").

use std::cell::Cell;
use std::f64::consts::PI;

use crate::common::{
    CASES, physical_impact, request_with_reach, rotation_yx, runner, velocity_scale,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use reset_map::{
    BallTwist, Error, InverseRequest, PaddleParameters, PaddleState, forward, inverse,
    post_impact_spin_x, post_impact_spin_x_gradient,
};

const ROUND_TRIP_TOL: f64 = 1e-9;

fn params() -> PaddleParameters {
    PaddleParameters::serra2016()
}

fn spin_scale(
    p: &PaddleParameters,
    v_scale: f64,
    w_minus: &Vector3<f64>,
    w_plus: &Vector3<f64>,
) -> f64 {
    p.e_c() * v_scale + w_minus.norm() + w_plus.norm()
}

fn request_from(before: &BallTwist, after: &BallTwist) -> InverseRequest {
    InverseRequest {
        velocity_before: before.velocity,
        spin_before: before.spin,
        velocity_after: after.velocity,
        spin_after_y: after.spin.y,
        spin_after_z: after.spin.z,
    }
}

/// inverse(forward(x)) recovers the paddle normal and velocity, and forward's own spin.
#[test]
fn inverse_of_forward_recovers_the_paddle() {
    let p = params();
    let ran = Cell::new(0u32);
    let worst = Cell::new(0.0f64);
    runner(regressions!("inverse_of_forward"), 1)
        .run(&physical_impact(), |imp| {
            let after = forward(&p, &imp.before, &imp.paddle).expect("facing normal: an impact");
            let n = imp.normal();
            let dv = after.velocity - imp.before.velocity;
            let v = velocity_scale(
                &p,
                &imp.before.velocity,
                &imp.before.spin,
                &after.velocity,
                &imp.paddle.velocity,
            );
            // Conditioning filters (module docs).
            prop_assume!(n.dot(&dv) >= 0.05 * dv.norm());
            prop_assume!(dv.x.abs() >= 0.05 * dv.norm());
            prop_assume!(v <= 20.0 * dv.norm());

            let sol = inverse(&p, &request_from(&imp.before, &after)).expect("reachable");
            let w = spin_scale(&p, v, &imp.before.spin, &after.spin);
            let e_n = (sol.normal.into_inner() - n).amax();
            let e_v = (sol.velocity - imp.paddle.velocity).amax() / v;
            let e_w = (sol.spin_after - after.spin).amax() / w;
            worst.set(worst.get().max(e_n).max(e_v).max(e_w));
            prop_assert!(e_n <= ROUND_TRIP_TOL, "normal off by {e_n:e}");
            prop_assert!(e_v <= ROUND_TRIP_TOL, "paddle velocity off by {e_v:e} V");
            prop_assert!(e_w <= ROUND_TRIP_TOL, "spin after off by {e_w:e} Omega");
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
    eprintln!(
        "inverse(forward(x)): worst relative error {:e}",
        worst.get()
    );
}

/// forward(inverse(y)) reproduces the wanted v⁺ and ω⁺, and the solution is well formed.
#[test]
fn forward_of_inverse_reproduces_the_request() {
    let p = params();
    let ran = Cell::new(0u32);
    let worst = Cell::new(0.0f64);
    runner(regressions!("forward_of_inverse"), 2)
        .run(&request_with_reach(p, 0.0..=0.99), |(req, k)| {
            let dv = req.velocity_after - req.velocity_before;
            let sol = inverse(&p, &req).expect("k < 1 is reachable");
            let v = velocity_scale(
                &p,
                &req.velocity_before,
                &req.spin_before,
                &req.velocity_after,
                &sol.velocity,
            );
            prop_assume!(v <= 20.0 * dv.norm());

            let before = BallTwist {
                velocity: req.velocity_before,
                spin: req.spin_before,
            };
            let paddle = PaddleState {
                orientation: sol.orientation,
                velocity: sol.velocity,
            };
            let after = forward(&p, &before, &paddle).expect("the solution is an impact");
            let w = spin_scale(&p, v, &req.spin_before, &sol.spin_after);
            let e_v = (after.velocity - req.velocity_after).amax() / v;
            let e_w = (after.spin - sol.spin_after).amax() / w;
            worst.set(worst.get().max(e_v).max(e_w));
            prop_assert!(e_v <= ROUND_TRIP_TOL, "v+ off by {e_v:e} V");
            prop_assert!(e_w <= ROUND_TRIP_TOL, "w+ off by {e_w:e} Omega");

            // The requested spin components are returned as given; x follows the rule.
            prop_assert_eq!(sol.spin_after.y, req.spin_after_y);
            prop_assert_eq!(sol.spin_after.z, req.spin_after_z);
            let dw = sol.spin_after - req.spin_before;
            prop_assert!(dv.dot(&dw).abs() <= ROUND_TRIP_TOL * dv.norm() * w);

            // Shape of the solution.
            let n = sol.normal.into_inner();
            prop_assert!((n.norm() - 1.0).abs() <= 4.0 * f64::EPSILON);
            prop_assert!(n.dot(&dv) > 0.0);
            prop_assert!(sol.approach_speed > 0.0);
            prop_assert!(
                (sol.approach_speed + n.dot(&(req.velocity_before - sol.velocity))).abs()
                    <= ROUND_TRIP_TOL * v
            );
            prop_assert!((sol.reach_ratio - k).abs() <= ROUND_TRIP_TOL);
            prop_assert!(sol.theta > -PI && sol.theta <= PI);
            prop_assert!(sol.phi >= -PI / 2.0 && sol.phi <= PI / 2.0);
            let r = sol.orientation.matrix();
            prop_assert!((r.column(2) - n).amax() <= 4.0 * f64::EPSILON);
            prop_assert!((r.transpose() * r - Matrix3::identity()).amax() <= 8.0 * f64::EPSILON);
            // R_P = R_Y(θ) R_X(φ), eq. (9b): the angles and the matrix agree (a handful of
            // trigonometric evaluations, each within a few ε).
            let r_yx = rotation_yx(sol.theta, sol.phi);
            prop_assert!((r_yx.matrix() - r).amax() <= 16.0 * f64::EPSILON);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
    eprintln!(
        "forward(inverse(y)): worst relative error {:e}",
        worst.get()
    );
}

/// Requests beyond the reachable limit |Δω| < e_c |Δv| fail with SpinNotReachable, whose
/// fields say by how much, and never return a paddle.
#[test]
fn unreachable_requests_are_rejected() {
    let p = params();
    let ran = Cell::new(0u32);
    // k ≥ 1 + 1e-6: far above the ~1e-15 relative rounding of |Δω| and e_c |Δv|.
    runner(regressions!("unreachable"), 3)
        .run(&request_with_reach(p, 1.000_001..=5.0), |(req, k)| {
            let dv = req.velocity_after - req.velocity_before;
            let limit = p.e_c() * dv.norm();
            match inverse(&p, &req) {
                Err(Error::SpinNotReachable {
                    spin_change,
                    limit: l,
                    excess,
                }) => {
                    prop_assert!((l - limit).abs() <= 1e-12 * limit);
                    prop_assert!((spin_change - k * limit).abs() <= 1e-12 * k * limit);
                    prop_assert!(excess > 0.0);
                    prop_assert!((excess - (spin_change - l)).abs() <= 1e-12 * spin_change);
                }
                other => prop_assert!(false, "expected SpinNotReachable, got {other:?}"),
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
}

/// The forward map equals the coordinate-free closed form (A)-(B) of the crate docs, and
/// satisfies Δω = −e_c n × Δv (C), n·Δω = 0 and Δvᵀ Δω = 0; the rotation about the normal
/// has no effect. Tolerance: ~20 operations of relative error ε on terms ≤ V (resp. Ω):
/// 1e-12 leaves a factor > 50 of margin.
#[test]
fn forward_matches_coordinate_free_form() {
    let p = params();
    let ran = Cell::new(0u32);
    let strategy = (physical_impact(), -PI..PI);
    runner(regressions!("forward_closed_form"), 4)
        .run(&strategy, |(imp, alpha)| {
            let PaddleParameters { e_v, e_r, e_w, r } = p;
            let after = forward(&p, &imp.before, &imp.paddle).expect("facing normal");
            let n = imp.normal();
            let w_rel = imp.before.velocity - imp.paddle.velocity;
            let proj = Matrix3::identity() - n * n.transpose();
            let w_m = imp.before.spin;
            // (A), (B).
            let dv =
                -e_v * (proj * w_rel) - (1.0 + e_r) * n.dot(&w_rel) * n - e_v * r * n.cross(&w_m);
            let dw = e_w * r * n.cross(&w_rel) - e_w * r * r * (proj * w_m);
            let v = velocity_scale(
                &p,
                &imp.before.velocity,
                &w_m,
                &after.velocity,
                &imp.paddle.velocity,
            );
            let w = spin_scale(&p, v, &w_m, &after.spin);
            let tol = 1e-12;
            prop_assert!((after.velocity - imp.before.velocity - dv).amax() <= tol * v);
            prop_assert!((after.spin - w_m - dw).amax() <= tol * w);
            // (C) and its consequences.
            let dv_f = after.velocity - imp.before.velocity;
            let dw_f = after.spin - w_m;
            prop_assert!((dw_f + p.e_c() * n.cross(&dv_f)).amax() <= tol * w);
            prop_assert!(n.dot(&dw_f).abs() <= tol * w);
            prop_assert!(dv_f.dot(&dw_f).abs() <= tol * v * w);
            // Normal impulse pushes the ball away from the paddle.
            prop_assert!(n.dot(&dv_f) > 0.0);
            // Rotation about the normal does not affect the ball.
            let turned = PaddleState {
                orientation: imp.paddle.orientation
                    * Rotation3::from_axis_angle(&Vector3::z_axis(), alpha),
                velocity: imp.paddle.velocity,
            };
            let after2 = forward(&p, &imp.before, &turned).expect("same normal");
            prop_assert!((after2.velocity - after.velocity).amax() <= tol * v);
            prop_assert!((after2.spin - after.spin).amax() <= tol * w);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
}

/// A paddle whose normal faces away from the ball (n·(v⁻ − v_P) > 0) is no impact.
#[test]
fn forward_rejects_a_ball_that_moves_away() {
    let p = params();
    let ran = Cell::new(0u32);
    runner(regressions!("forward_not_approaching"), 5)
        .run(&physical_impact(), |imp| {
            let n = imp.normal();
            let w_rel = imp.before.velocity - imp.paddle.velocity;
            prop_assume!(n.dot(&w_rel) < 0.0);
            // Flip the normal: rotate by π about the paddle's x axis.
            let away = PaddleState {
                orientation: imp.paddle.orientation
                    * Rotation3::from_axis_angle(&Vector3::x_axis(), PI),
                velocity: imp.paddle.velocity,
            };
            match forward(&p, &imp.before, &away) {
                Err(Error::BallNotApproaching { normal_velocity }) => {
                    prop_assert!(normal_velocity >= 0.0);
                    prop_assert!((normal_velocity + n.dot(&w_rel)).abs() <= 1e-12 * w_rel.norm());
                }
                other => prop_assert!(false, "expected BallNotApproaching, got {other:?}"),
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
}

/// post_impact_spin_x reproduces the forward map's ω_x⁺ (the Sec. 6.1 rule holds for every
/// impact), with the x-rule's amplification |Δv| / |Δv_x| ≤ 20 bounded by the filter.
#[test]
fn spin_rule_matches_forward_map() {
    let p = params();
    let ran = Cell::new(0u32);
    runner(regressions!("spin_rule_forward"), 6)
        .run(&physical_impact(), |imp| {
            let after = forward(&p, &imp.before, &imp.paddle).expect("facing normal");
            let dv = after.velocity - imp.before.velocity;
            prop_assume!(dv.x.abs() >= 0.05 * dv.norm());
            let wx = post_impact_spin_x(
                &imp.before.velocity,
                &imp.before.spin,
                &after.velocity,
                after.spin.y,
                after.spin.z,
            )
            .expect("dv_x != 0");
            let v = velocity_scale(
                &p,
                &imp.before.velocity,
                &imp.before.spin,
                &after.velocity,
                &imp.paddle.velocity,
            );
            let w = spin_scale(&p, v, &imp.before.spin, &after.spin);
            prop_assert!((wx - after.spin.x).abs() <= 1e-12 * 20.0 * w);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
}

/// The gradient of ω_x⁺ with respect to v⁺ against central differences.
///
/// The error of a central difference with step h is known in closed form here: ω_x⁺ is
/// affine in v⁺_y and v⁺_z (exact up to rounding), and along v⁺_x it is ω_x⁻ − N / Δv_x,
/// whose central difference is N / (Δv_x² − h²), i.e. the derivative times
/// Δv_x² / (Δv_x² − h²). The rounding allowance is 8 ε T / (2h), with T the sum of the
/// magnitudes of the terms of one evaluation, including the rounding of `v⁺ ± h − v⁻`
/// times the sensitivity (two evaluations of a few operations each, divided by the step).
#[test]
fn spin_rule_gradient_matches_finite_differences() {
    let p = params();
    let ran = Cell::new(0u32);
    runner(regressions!("spin_rule_gradient"), 7)
        .run(&request_with_reach(p, 0.0..=0.99), |(req, _)| {
            let f = |v_plus: &Vector3<f64>| {
                post_impact_spin_x(
                    &req.velocity_before,
                    &req.spin_before,
                    v_plus,
                    req.spin_after_y,
                    req.spin_after_z,
                )
                .expect("dv_x away from 0")
            };
            let g = post_impact_spin_x_gradient(
                &req.velocity_before,
                &req.spin_before,
                &req.velocity_after,
                req.spin_after_y,
                req.spin_after_z,
            )
            .expect("dv_x away from 0");
            prop_assert_eq!(g.value, f(&req.velocity_after));
            let dv_x = req.velocity_after.x - req.velocity_before.x;
            let h = 1e-5;
            // Sum of the magnitudes of the terms of one evaluation: ω_x⁻, N / Δv_x, and
            // the rounding of the input differences Δv = v⁺ − v⁻ times the sensitivity.
            let dv = req.velocity_after - req.velocity_before;
            let dw = g.d_velocity_after * -dv_x;
            let terms = req.spin_before.x.abs()
                + (dv.y.abs() * dw.y.abs() + dv.z.abs() * dw.z.abs()) / dv_x.abs()
                + (req.velocity_after.amax() + req.velocity_before.amax() + h)
                    * g.d_velocity_after.abs().sum();
            for i in 0..3 {
                let mut plus = req.velocity_after;
                let mut minus = req.velocity_after;
                plus[i] += h;
                minus[i] -= h;
                let step = plus[i] - minus[i];
                let fd = (f(&plus) - f(&minus)) / step;
                let truncation = if i == 0 {
                    g.d_velocity_after[0].abs() * h * h / (dv_x * dv_x - h * h)
                } else {
                    0.0
                };
                let rounding = 8.0 * f64::EPSILON * terms / step;
                let tol = 1.01 * truncation + rounding;
                prop_assert!(
                    (fd - g.d_velocity_after[i]).abs() <= tol,
                    "component {i}: fd {fd}, analytic {}, tol {tol:e}",
                    g.d_velocity_after[i]
                );
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
}
