//! The derivatives of eq. (1b) and the variational flights against finite differences.
//!
//! # Tolerances
//!
//! Central differences with step `h` have truncation error `h² |∂³g| / 6` and round-off
//! (or integration noise) `ε_g / h`. Each test states its `h`, its bounds on `∂³g` and
//! `ε_g`, and asserts a bound a factor ≥ 10 above their sum; a wrong term in a derivative
//! is an O(1e-3..1) error relative to the entries, far above every bound.

mod common;

use std::cell::Cell;

use aero_solve::flight;
use aero_solve::landing;
use aero_solve::variational::{
    StateSensitivity, VelocitySensitivity, acceleration_jacobian, spin_factor_gradient,
};
use ball_dynamics::{BallState, FlightOptions, Parameters, acceleration, spin_factor};
use common::{request, runner};
use nalgebra::{Matrix3, SVector, Vector3};
use proptest::prelude::*;
use rk45::OdeSystem;

/// The preset, and one with a lift split too, so that the f-dependence of k_l is tested.
fn params(split_lift: bool) -> Parameters {
    if split_lift {
        Parameters {
            a_l: 0.015,
            b_l: 0.0077,
            ..Parameters::serra2016()
        }
    } else {
        Parameters::serra2016()
    }
}

fn central_difference(
    g: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    x: &Vector3<f64>,
    h: f64,
) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    for j in 0..3 {
        let mut xp = *x;
        let mut xm = *x;
        xp[j] += h;
        xm[j] -= h;
        m.set_column(j, &((g(&xp) - g(&xm)) / (2.0 * h)));
    }
    m
}

fn tight() -> FlightOptions {
    FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    }
}

#[test]
fn value_equals_ball_dynamics() {
    let p = params(false);
    for (v, w) in [
        (
            Vector3::new(4.0, 0.02, 2.1),
            Vector3::new(-3.0, -100.0, 0.0),
        ),
        (
            Vector3::new(4.4, -0.3, 2.26),
            Vector3::new(-14.0, -37.0, 31.8),
        ),
        (Vector3::new(0.0, 0.0, -1.0), Vector3::new(0.0, 0.0, 50.0)),
        (Vector3::new(3.0, 1.0, 0.5), Vector3::new(60.0, 20.0, 40.0)),
        (Vector3::zeros(), Vector3::new(1.0, 2.0, 3.0)),
    ] {
        let j = acceleration_jacobian(&p, &v, &w);
        assert_eq!(j.acceleration, acceleration(&p, &v, &w));
        assert_eq!(spin_factor_gradient(&v, &w).0, spin_factor(&v, &w));
    }
}

/// Away from the kink of f (|d| ≥ 0.1 of its scale |v_h| |ω|), with a ball in play
/// (horizontal speed |v_h| ≥ 1 m/s, |v| ≤ 16 m/s) and |ω| ≥ 10 rad/s (f is homogeneous of
/// degree 0 in ω and in v_h, so these set its curvature scale). Then |a| ≲ 60 m/s², so
/// round-off is ≲ 1e-16 × 60 / h; the largest third derivative is that of the drag's f
/// term, ≲ K_d b_d |v|² × (10 / |v_h|)³ ≈ 5e3. With h = 1e-6: truncation ≲ 1e-9,
/// round-off ≲ 6e-9; bound 1e-7 (relative to 1 + max entry).
#[test]
fn acceleration_jacobians_match_finite_differences() {
    const H: f64 = 1e-6;
    const TOL: f64 = 1e-7;
    let ran = Cell::new(0u32);
    let strategy = (
        (-15.0..15.0f64, -5.0..5.0f64, -8.0..8.0f64),
        (-150.0..150.0f64, -150.0..150.0f64, -150.0..150.0f64),
        any::<bool>(),
    );
    runner("acceleration_jacobians", 256, 11)
        .run(&strategy, |((vx, vy, vz), (wx, wy, wz), split)| {
            let v = Vector3::new(vx, vy, vz);
            let w = Vector3::new(wx, wy, wz);
            let d = vx * wy - vy * wx;
            let scale = vx.hypot(vy) * w.norm();
            prop_assume!(d.abs() > 0.1 * scale && vx.hypot(vy) >= 1.0 && w.norm() >= 10.0);
            let p = params(split);
            let j = acceleration_jacobian(&p, &v, &w);
            let fd_v = central_difference(|x| acceleration(&p, x, &w), &v, H);
            let fd_w = central_difference(|x| acceleration(&p, &v, x), &w, H);
            let e_v = (j.d_velocity - fd_v).amax();
            let e_w = (j.d_spin - fd_w).amax();
            prop_assert!(e_v <= TOL * (1.0 + fd_v.amax()), "da/dv off by {e_v:e}");
            prop_assert!(e_w <= TOL * (1.0 + fd_w.amax()), "da/dw off by {e_w:e}");
            let (_, gv, gw) = spin_factor_gradient(&v, &w);
            let fv = central_difference(|x| Vector3::repeat(spin_factor(x, &w)), &v, H);
            let fw = central_difference(|x| Vector3::repeat(spin_factor(&v, x)), &w, H);
            prop_assert!((gv - fv.row(0).transpose()).amax() <= TOL * (1.0 + fv.amax()));
            prop_assert!((gw - fw.row(0).transpose()).amax() <= TOL * (1.0 + fw.amax()));
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), 256);
}

#[test]
fn kink_of_f_gets_the_central_difference_limit() {
    // d = v_x ω_y − v_y ω_x = 0 with ω_z ≠ 0: f = 0, with a kink.
    let v = Vector3::new(3.0, 1.0, 0.5);
    let w = Vector3::new(60.0, 20.0, 40.0);
    let (f, gv, gw) = spin_factor_gradient(&v, &w);
    assert_eq!(f, 0.0);
    // Central differences across the kink tend to the mean of the one-sided slopes, 0;
    // their remainder is O(h |∂n| / n) ≈ 1e-7 for h = 1e-7.
    let h = 1e-7;
    let fv = central_difference(|x| Vector3::repeat(spin_factor(x, &w)), &v, h);
    let fw = central_difference(|x| Vector3::repeat(spin_factor(&v, x)), &w, h);
    assert!((gv - fv.row(0).transpose()).amax() < 1e-6, "{gv} {fv}");
    assert!((gw - fw.row(0).transpose()).amax() < 1e-6, "{gw} {fw}");
    // It is a genuine kink: the one-sided slopes along v_x are ±|ω_y| / √n.
    let e = Vector3::x();
    let n = (v.x * v.x + v.y * v.y) * w.z * w.z;
    let right = spin_factor(&(v + e * 1e-6), &w) / 1e-6;
    let left = spin_factor(&(v - e * 1e-6), &w) / 1e-6;
    assert!((right - w.y.abs() / n.sqrt()).abs() < 1e-4, "{right}");
    assert!((left - w.y.abs() / n.sqrt()).abs() < 1e-4, "{left}");
}

#[test]
fn no_sidespin_means_constant_f() {
    // ω_z = 0: f ≡ 1, including at d = 0, so its gradient vanishes.
    for v in [Vector3::new(4.0, 0.02, 2.1), Vector3::new(3.0, 1.0, 0.0)] {
        for w in [
            Vector3::new(-3.0, -100.0, 0.0),
            Vector3::new(30.0, 10.0, 0.0),
        ] {
            let (f, gv, gw) = spin_factor_gradient(&v, &w);
            assert_eq!(f, 1.0);
            assert_eq!(gv, Vector3::zeros());
            assert_eq!(gw, Vector3::zeros());
            // ... and so does the central difference in ω_z (f is even and flat there).
            let fw = central_difference(|x| Vector3::repeat(spin_factor(&v, x)), &w, 1e-4);
            assert!(fw.amax() < 1e-6, "{fw}");
        }
    }
}

#[test]
fn drag_jacobian_vanishes_at_rest() {
    let w = Vector3::new(0.0, 100.0, 0.0);
    let p = params(false);
    let j = acceleration_jacobian(&p, &Vector3::zeros(), &w);
    // Only the lift's k_l S(ω) remains.
    let k_l = p.k_l(1.0);
    let skew = Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0);
    assert!((j.d_velocity - skew * k_l).amax() < 1e-15);
}

/// The 24-state right-hand side (written column by column for speed) against the plain
/// matrix form `∂a/∂v Φ_v + ∂a/∂ω W` built from [`acceleration_jacobian`]: the same
/// arithmetic in another order, so they agree to a few ulps of the terms (|terms| ≲ 1e3:
/// bound 1e-11).
#[test]
fn velocity_sensitivity_rhs_is_the_variational_equation() {
    let ran = Cell::new(0u32);
    let strategy = (
        (-10.0..10.0f64, -3.0..3.0f64, -6.0..6.0f64),
        (-150.0..150.0f64, -150.0..150.0f64, -150.0..150.0f64),
        proptest::array::uniform9(-2.0..2.0f64),
        proptest::array::uniform3(-30.0..30.0f64),
        any::<bool>(),
    );
    runner("velocity_sensitivity_rhs", 128, 12)
        .run(&strategy, |((vx, vy, vz), (wx, wy, wz), s, g, split)| {
            let v = Vector3::new(vx, vy, vz);
            let w = Vector3::new(wx, wy, wz);
            let mut gradient = Matrix3::zeros();
            gradient.set_row(0, &Vector3::from(g).transpose());
            let sys = VelocitySensitivity {
                params: params(split),
                spin: w,
                spin_gradient: gradient,
            };
            let mut y = SVector::<f64, 24>::zeros();
            y.fixed_rows_mut::<3>(3).copy_from(&v);
            y.as_mut_slice()[15..24].copy_from_slice(&s);
            let dy = sys.rhs(0.0, &y);
            let j = acceleration_jacobian(&params(split), &v, &w);
            let s_v = Matrix3::from_column_slice(&s);
            let expect = j.d_velocity * s_v + j.d_spin * gradient;
            let got = Matrix3::from_column_slice(&dy.as_slice()[15..24]);
            prop_assert!((got - expect).amax() <= 1e-11 * (1.0 + expect.amax()));
            prop_assert_eq!(Vector3::new(dy[3], dy[4], dy[5]), j.acceleration);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), 128);
}

/// `∂p(T)/∂v⁺` of [`landing`] (variational equations, spin coupling through the reset
/// map's rule) against central differences of the landing point, both at rtol 1e-13.
/// h = 1e-4 m/s; integration noise of the split flights ε ≲ 1e-11 m (global error at
/// rtol 1e-13 on ≤ 1 s flights, kinks included) gives ≤ 1e-7; the third derivatives of
/// p(T) in v⁺ are ≲ 0.1 s³/m² (drag curvature k_d² T³, and the spin rule's
/// 6 |ω̃| / ṽ_x⁴ times ∂p/∂ω_x ≈ 5e-3) giving ≲ 2e-10. Bound 1e-6 (entries ~ 0.5 s).
#[test]
fn landing_jacobian_matches_finite_differences() {
    const H: f64 = 1e-4;
    let p = Parameters::serra2016();
    let ran = Cell::new(0u32);
    runner("landing_jacobian", 64, 13)
        .run(
            &(request(), proptest::array::uniform3(-1.0..1.0f64)),
            |(req, dv)| {
                let liu = aero_solve::liu_backward(&p, &req).unwrap();
                // Near the Liu guess, where the solver evaluates it.
                let v = liu.velocity_after + Vector3::from(dv) * 0.3;
                let l = landing(&p, &req, &v, &tight()).unwrap();
                let fd = central_difference(
                    |x| landing(&p, &req, x, &tight()).unwrap().state.position,
                    &v,
                    H,
                );
                let err = (l.jacobian - fd).amax();
                prop_assert!(
                    err <= 1e-6,
                    "jacobian off by {err:e}:\n{}\n{}",
                    l.jacobian,
                    fd
                );
                ran.set(ran.get() + 1);
                Ok(())
            },
        )
        .unwrap();
    assert_eq!(ran.get(), 64);
}

/// The state-transition matrix of [`StateSensitivity`] flown over 0.3 s against central
/// differences of full-model flights from perturbed states (rtol 1e-13). h = 1e-5
/// (m or m/s): noise ε ≲ 1e-12 gives 1e-7; third derivatives ≲ 0.1 give 2e-12.
/// Bound 1e-6 (entries up to ≈ 1).
#[test]
fn transition_matrix_matches_finite_differences() {
    const H: f64 = 1e-5;
    let p = Parameters::serra2016();
    let ran = Cell::new(0u32);
    let strategy = (
        (0.5..2.5f64, 0.2..1.3f64, 0.2..1.0f64),
        (-6.0..-1.0f64, -1.0..1.0f64, -2.0..3.0f64),
        proptest::array::uniform3(-150.0..150.0f64),
        any::<bool>(),
    );
    runner("transition_matrix", 32, 14)
        .run(&strategy, |(pos, vel, w, backward)| {
            let spin = Vector3::from(w);
            let x = SVector::<f64, 6>::from([pos.0, pos.1, pos.2, vel.0, vel.1, vel.2]);
            let t = if backward { -0.3 } else { 0.3 };
            let sys = StateSensitivity { params: p, spin };
            let y0 = StateSensitivity::initial_state(&x);
            let y = rk45::integrate(&sys, 0.0, y0, t, &tight().integrator)
                .unwrap()
                .y;
            let phi = StateSensitivity::transition(&y);
            let fly = |x: &SVector<f64, 6>| {
                let s = BallState::from_vector(x, spin);
                flight::propagate(&p, &s, t, &tight())
                    .unwrap()
                    .0
                    .to_vector()
            };
            for j in 0..6 {
                let mut xp = x;
                let mut xm = x;
                xp[j] += H;
                xm[j] -= H;
                let col = (fly(&xp) - fly(&xm)) / (2.0 * H);
                let err = (phi.column(j) - col).amax();
                prop_assert!(err <= 1e-6, "column {j} off by {err:e}");
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), 32);
}
