//! A second, independent inverse: the paper's route, eq. (9a) as corrected in
//! parameters.md in matrix form, with (θ, φ) solved from eqs. (10a)-(10b), compared with
//! the crate's coordinate-free inverse on random requests.
//!
//! Eq. (10b), `a sin²φ − 2 b sin φ + c = 0`, with `a = e_c² |Δv|²`, `b = e_c e2ᵀ S(Δv) Δω`
//! and `c = Δω_x² + Δω_z² − e_c² Δv_y²` (crate docs); eq. (10a) with the factor `e_c`,
//! `e_c (Δv_z cos φ sin θ − Δv_x cos φ cos θ) = Δω_y`. Each of the two roots of (10b) and
//! two solutions θ of (10a) is tried; the one with `n·Δv > 0` that satisfies all three rows
//! of `Δω = −e_c n × Δv` is kept.
//!
//! Tolerance: this route takes a square root of the discriminant of (10b) and an `asin`,
//! which lose accuracy as `ε / √δ` near a double root or near `|asin argument| = 1`
//! (relative distance δ). The test keeps `δ ≥ 1e-4` and `cos φ ≥ 0.1` (it divides by
//! `cos φ`), so the error is ≲ 100 × 50 ε ≈ 1e-12; 1e-9 leaves margin and still catches any
//! formula error.

use std::cell::Cell;

use crate::common::{CASES, request_with_reach, rotation_yx, runner};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use reset_map::{BallTwist, InverseRequest, PaddleParameters, PaddleState, forward, inverse};

const TOL: f64 = 1e-9;

fn skew_e3() -> Matrix3<f64> {
    Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
}

/// Eq. (9a) corrected: `v_P = v⁻ + R_P (I − A_vv)⁻¹ (R_Pᵀ Δv − A_vω R_Pᵀ ω⁻)`; with
/// `printed = true`, the printed form, which drops the second `R_Pᵀ`.
fn eq_9a(
    p: &PaddleParameters,
    r_p: &Rotation3<f64>,
    v_minus: &Vector3<f64>,
    w_minus: &Vector3<f64>,
    dv: &Vector3<f64>,
    printed: bool,
) -> Vector3<f64> {
    let r = r_p.matrix();
    let i_minus_avv_inv = Matrix3::from_diagonal(&Vector3::new(
        1.0 / p.e_v,
        1.0 / p.e_v,
        1.0 / (1.0 + p.e_r), // I − A_vv with A_vv normal entry −e_r (parameters.md)
    ));
    let a_vw = skew_e3() * (-p.e_v * p.r);
    let w_term = if printed {
        *w_minus
    } else {
        r.transpose() * w_minus
    };
    v_minus + r * (i_minus_avv_inv * (r.transpose() * dv - a_vw * w_term))
}

struct Eq10 {
    theta: f64,
    phi: f64,
    /// Relative distance of the discriminant of (10b) from a double root.
    discriminant_margin: f64,
    /// 1 − |asin argument| of (10a).
    asin_margin: f64,
}

/// (θ, φ) from eqs. (10a)-(10b), or `None` if no candidate satisfies all of (C).
fn solve_eq_10(p: &PaddleParameters, dv: &Vector3<f64>, dw: &Vector3<f64>) -> Option<Eq10> {
    let ec = p.e_c();
    let a = ec * ec * dv.norm_squared();
    let b = ec * dv.cross(dw).y; // e2ᵀ S(Δv) Δω
    let c = dw.x * dw.x + dw.z * dw.z - ec * ec * dv.y * dv.y;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let discriminant_margin = disc / (b * b + (a * c).abs());
    let mut best: Option<(f64, Eq10)> = None;
    for s_phi in [(b + disc.sqrt()) / a, (b - disc.sqrt()) / a] {
        if s_phi.abs() > 1.0 {
            continue;
        }
        let phi = s_phi.asin();
        let c_phi = phi.cos();
        // (10a): Δv_z sin θ − Δv_x cos θ = H sin(θ − α), sin α = Δv_x / H, cos α = Δv_z / H.
        let h = dv.x.hypot(dv.z);
        let alpha = dv.x.atan2(dv.z);
        let q = dw.y / (ec * c_phi * h);
        if q.abs() > 1.0 {
            continue;
        }
        let asin_margin = 1.0 - q.abs();
        for theta in [alpha + q.asin(), alpha + std::f64::consts::PI - q.asin()] {
            let n = rotation_yx(theta, phi) * Vector3::z();
            if n.dot(dv) <= 0.0 {
                continue;
            }
            let residual = (dw + ec * n.cross(dv)).amax();
            if best.as_ref().is_none_or(|(r, _)| residual < *r) {
                best = Some((
                    residual,
                    Eq10 {
                        theta,
                        phi,
                        discriminant_margin,
                        asin_margin,
                    },
                ));
            }
        }
    }
    let (residual, sol) = best?;
    // The kept candidate solves all of (C), not only its y row.
    (residual <= 1e-9 * ec * dv.norm()).then_some(sol)
}

fn angle_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    d.min(2.0 * std::f64::consts::PI - d)
}

#[test]
fn coordinate_free_inverse_agrees_with_equations_9_and_10() {
    let p = PaddleParameters::serra2016();
    let ran = Cell::new(0u32);
    runner(regressions!("equations_9_10"), 11)
        .run(&request_with_reach(p, 0.0..=0.99), |(req, _)| {
            let sol = inverse(&p, &req).expect("reachable");
            let dv = req.velocity_after - req.velocity_before;
            let dw = sol.spin_after - req.spin_before;
            let eq = solve_eq_10(&p, &dv, &dw);
            prop_assert!(
                eq.is_some(),
                "eq. (10) has no solution for a reachable request"
            );
            let eq = eq.unwrap();
            prop_assume!(eq.discriminant_margin >= 1e-4 && eq.asin_margin >= 1e-4);
            prop_assume!(eq.phi.cos() >= 0.1);

            let r_p = rotation_yx(eq.theta, eq.phi);
            let v_p = eq_9a(&p, &r_p, &req.velocity_before, &req.spin_before, &dv, false);
            let scale = req.velocity_before.norm()
                + req.velocity_after.norm()
                + v_p.norm()
                + p.r * req.spin_before.norm();
            prop_assert!(angle_difference(eq.theta, sol.theta) <= TOL);
            prop_assert!((eq.phi - sol.phi).abs() <= TOL);
            prop_assert!((r_p.matrix() - sol.orientation.matrix()).amax() <= TOL);
            prop_assert!((v_p - sol.velocity).amax() <= TOL * scale);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= CASES, "only {} cases ran", ran.get());
}

/// Sec. 6.1 through eqs. (9)-(10) gives the same paddle; the printed eq. (9a), without the
/// second `R_Pᵀ`, moves v_P by ~1.5e-4 m/s (parameters.md) and its paddle no longer returns
/// the ball at v⁺.
#[test]
fn printed_equation_9a_does_not_invert_the_map() {
    let p = PaddleParameters::serra2016();
    let req = InverseRequest {
        velocity_before: Vector3::new(-2.4156, 0.1570, -2.9788),
        spin_before: Vector3::new(0.0, 150.0, 0.0),
        velocity_after: Vector3::new(4.0516, 0.0214, 2.0984),
        spin_after_y: -100.0,
        spin_after_z: 0.0,
    };
    let sol = inverse(&p, &req).expect("reachable");
    let dv = req.velocity_after - req.velocity_before;
    let dw = sol.spin_after - req.spin_before;
    let eq = solve_eq_10(&p, &dv, &dw).expect("solvable");
    let r_p = rotation_yx(eq.theta, eq.phi);
    let corrected = eq_9a(&p, &r_p, &req.velocity_before, &req.spin_before, &dv, false);
    let printed = eq_9a(&p, &r_p, &req.velocity_before, &req.spin_before, &dv, true);
    assert!((corrected - sol.velocity).amax() <= 1e-12);
    let shift = (printed - corrected).norm();
    eprintln!("printed eq. (9a) moves v_P by {shift:e} m/s");
    assert!(shift > 1e-4 && shift < 2e-4, "shift {shift:e}");

    let before = BallTwist {
        velocity: req.velocity_before,
        spin: req.spin_before,
    };
    let after = forward(
        &p,
        &before,
        &PaddleState {
            orientation: r_p,
            velocity: printed,
        },
    )
    .expect("an impact");
    // A v_P error δ changes v⁺ by (I − R A_vv Rᵀ) δ, at least min(e_v, 1 + e_r) |δ|.
    assert!((after.velocity - req.velocity_after).norm() >= p.e_v * shift * 0.99);
}
