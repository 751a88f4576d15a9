//! Flights against closed forms: with drag and lift zeroed the full model is the exact
//! parabola; Liu et al.'s model (6) in closed form against an `rk45` integration of the same
//! ODE; and Liu's inverse against its forward map.

use ball_dynamics::liu::LiuModel;
use ball_dynamics::{BallState, FlightOptions, Parameters, StopReason, Stops, fly, propagate};
use std::cell::Cell;

use nalgebra::{SVector, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const CASES: u32 = 128;

/// A deterministic runner: fixed seed, `CASES` cases, no failure persistence (a failure
/// prints its input, and the seed reproduces it).
fn runner() -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    )
}

fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = Vector3<f64>> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Two ways of switching the air off: no air (ρ = 0), or zero aerodynamic coefficients.
fn no_air() -> [Parameters; 2] {
    let mut vacuum = Parameters::serra2016();
    vacuum.rho = 0.0;
    let mut no_coefficients = Parameters::serra2016();
    no_coefficients.a_d = 0.0;
    no_coefficients.b_d = 0.0;
    no_coefficients.a_l = 0.0;
    no_coefficients.b_l = 0.0;
    [vacuum, no_coefficients]
}

fn parabola(s: &BallState, g: f64, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let e3 = Vector3::z();
    (
        s.position + s.velocity * t - e3 * (0.5 * g * t * t),
        s.velocity - e3 * (g * t),
    )
}

/// The positive root of z0 + v_z t − g t²/2 = level (z0 > level), without cancellation.
fn touchdown_time(z0: f64, vz: f64, g: f64, level: f64) -> f64 {
    let dz = z0 - level;
    let root = (vz * vz + 2.0 * g * dz).sqrt();
    if vz >= 0.0 {
        (vz + root) / g
    } else {
        2.0 * dz / (root - vz)
    }
}

// Zero air: DOPRI5 (order 5) integrates a solution that is quadratic in t exactly, so only
// round-off separates it from the parabola. Each step rounds the state a few times (the
// weighted stage sum, the product with h, the addition to y: under 16 ulps of the largest
// component Y), and the last step's length carries the rounding of t (under an ulp of t
// times the speed, below Y ulps again); so |error| <= 16 (steps + 1) eps Y. This is well
// inside the 1e-10 for these states (Y < 30, a few steps).
fn roundoff_bound(steps: usize, y_max: f64) -> f64 {
    16.0 * (steps as f64 + 1.0) * f64::EPSILON * y_max
}

#[test]
fn zero_air_propagate_is_the_parabola_forward_and_backward() {
    let opts = FlightOptions::planning();
    let strategy = (
        vec3(-1.0, 3.0),
        vec3(-8.0, 8.0),
        vec3(-600.0, 600.0),
        0.01..1.5f64,
        any::<bool>(),
    );
    let ran = Cell::new(0u32);
    runner()
        .run(&strategy, |(p, v, w, t, backward)| {
            let t = if backward { -t } else { t };
            let s0 = BallState::new(p, v, w);
            for params in no_air() {
                let (s, stats) = propagate(&params, &s0, t, &opts).unwrap();
                let (p_ex, v_ex) = parabola(&s0, params.g, t);
                let y_max = crate::common::max_abs(&s0)
                    .max(p_ex.amax())
                    .max(v_ex.amax());
                let bound = roundoff_bound(stats.accepted_steps, y_max);
                prop_assert!(bound < 1e-10);
                prop_assert!((s.position - p_ex).amax() <= bound, "{s:?} vs {p_ex}");
                prop_assert!((s.velocity - v_ex).amax() <= bound, "{s:?} vs {v_ex}");
                prop_assert_eq!(s.spin, w);
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
}

#[test]
fn zero_air_touchdown_time_is_the_closed_form_root() {
    let opts = FlightOptions::planning();
    let r = Parameters::serra2016().r;
    let strategy = (
        vec3(-1.0, 3.0),
        0.1..1.5f64,
        vec3(-8.0, 8.0),
        vec3(-600.0, 600.0),
    );
    let ran = Cell::new(0u32);
    runner()
        .run(&strategy, |(mut p, z0, v, w)| {
            p.z = z0 + r;
            let s0 = BallState::new(p, v, w);
            let stops = Stops {
                touchdown_z: Some(r),
                plane_x: None,
            };
            for params in no_air() {
                let end = fly(&params, &s0, 10.0, &stops, &opts).unwrap();
                prop_assert_eq!(end.reason, StopReason::Touchdown);
                let t_ex = touchdown_time(p.z, v.z, params.g, r);
                // The dense output (order 4) is exact on the quadratic too, so the event
                // time is the root of the exact z(t) up to the root finder's bracket
                // (EVENT_TIME_TOLERANCE) and the round-off of z near the root divided by
                // the sink rate |v_z| >= sqrt(2 g z0) (> 1 m/s here).
                let (_, v_td) = parabola(&s0, params.g, t_ex);
                let y_max = crate::common::max_abs(&s0).max(v_td.amax()) + 1.0;
                let t_bound = rk45::EVENT_TIME_TOLERANCE
                    + roundoff_bound(end.stats.accepted_steps, y_max) / v_td.z.abs();
                prop_assert!(t_bound < 1e-10);
                prop_assert!((end.t - t_ex).abs() <= t_bound, "{} vs {t_ex}", end.t);
                // The state there: the parabola at the event time, and z = r up to the
                // time error times the sink rate.
                let (p_ex, v_ex) = parabola(&s0, params.g, end.t);
                let bound = roundoff_bound(end.stats.accepted_steps, y_max);
                prop_assert!((end.state.position - p_ex).amax() <= bound);
                prop_assert!((end.state.velocity - v_ex).amax() <= bound);
                prop_assert!((end.state.position.z - r).abs() <= t_bound * v_td.z.abs());
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
}

/// The paper's c_d and g.
fn liu() -> LiuModel {
    LiuModel::from_parameters(&Parameters::serra2016()).unwrap()
}

#[test]
fn liu_closed_form_matches_rk45_integration_of_model_6() {
    // rk45 at rtol 1e-13 on model (6) itself (LiuModel is an OdeSystem). Bound on the
    // difference: the integration's a-priori global error (crate::common::global_error_bound),
    // the closed form being exact to round-off. Its Jacobian is [[0, I], [0, D]] with
    // D = diag(−2 c_d |v_x|, −2 c_d |v_y|, 0), whose symmetric part's largest eigenvalue
    // is at most 1/2 + max(0, −D): forward in time μ <= 1/2, backward (the flow of −f)
    // μ(s) <= 1/2 + 2 c_d V(s) with V(s) = V₀ / (1 − c_d V₀ s) the largest horizontal
    // speed at time s back, so ∫μ = |t|/2 − 2 ln(1 − c_d V₀ |t|). Backward flights are
    // drawn with c_d V₀ |t| <= 1/2 (the speed at most doubles). rtol 1e-14 puts the bound
    // under the 1e-9.
    let model = liu();
    let opts = rk45::Options::with_tolerances(1e-14, 1e-16);
    let strategy = (
        vec3(-1.0, 3.0),
        vec3(-10.0, 10.0),
        0.02..1.0f64,
        any::<bool>(),
    );
    let ran = Cell::new(0u32);
    let worst_ratio = Cell::new(0.0f64);
    runner()
        .run(&strategy, |(p, v, t, backward)| {
            let v_h = v.x.abs().max(v.y.abs());
            let t = if backward {
                -t.min(0.5 / (model.c_d * v_h))
            } else {
                t
            };
            let (p1, v1) = model.flight(&p, &v, t).unwrap();
            let y0 = SVector::<f64, 6>::from([p.x, p.y, p.z, v.x, v.y, v.z]);
            let sol = rk45::integrate(&model, 0.0, y0, t, &opts).unwrap();
            let (log_amplification, speed) = if backward {
                let x = model.c_d * v_h * t.abs();
                (0.5 * t.abs() - 2.0 * (-x).ln_1p(), v_h / (1.0 - x))
            } else {
                (0.5 * t, v_h)
            };
            let v_max = speed.max(v.z.abs() + model.g * t.abs());
            let y_max = (p.amax() + v_max * t.abs()).max(v_max);
            let bound = crate::common::global_error_bound(
                &sol.stats,
                &opts,
                y_max,
                log_amplification.exp(),
            );
            prop_assert!(bound <= 1e-9, "bound {bound:e}");
            let y1 = SVector::<f64, 6>::from([p1.x, p1.y, p1.z, v1.x, v1.y, v1.z]);
            let err = (sol.y - y1).norm();
            prop_assert!(err <= bound, "error {err:e} > bound {bound:e}");
            worst_ratio.set(worst_ratio.get().max(err / bound));
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
    eprintln!("worst error / bound: {:e}", worst_ratio.get());
}

#[test]
fn liu_inverse_then_flight_lands_on_the_target() {
    // Round-off only: inverse and flight are each a handful of correctly rounded operations
    // (ln_1p and exp_m1 within an ulp), and ln_1p(exp_m1(a)(1 + ε)) = a + O(ε a), so each
    // component of the landing point is off by under ~10 ulps of S = |p| + |q| + g T².
    // 32 eps S, i.e. 7e-15 relative, is inside the 1e-12.
    let models = [
        liu(),
        LiuModel { c_d: 0.0, g: 9.8 },
        LiuModel { c_d: 0.5, g: 9.8 },
    ];
    let strategy = (vec3(-1.0, 3.0), vec3(-1.0, 3.0), 0.05..1.5f64);
    let ran = Cell::new(0u32);
    runner()
        .run(&strategy, |(p, q, t)| {
            for model in models {
                let v = model.inverse(&p, &q, t).unwrap();
                let (landing, _) = model.flight(&p, &v, t).unwrap();
                let scale = p.amax() + q.amax() + model.g * t * t;
                let err = (landing - q).amax();
                prop_assert!(
                    err <= 32.0 * f64::EPSILON * scale,
                    "{landing} vs {q}: {err:e}"
                );
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
}

#[test]
fn liu_closed_form_limits() {
    // c_d = 0: the parabola, exactly as written.
    let m = LiuModel { c_d: 0.0, g: 9.8 };
    let (p, v) = (Vector3::new(0.1, 0.2, 0.3), Vector3::new(-3.0, 1.0, 2.0));
    let (p1, v1) = m.flight(&p, &v, 0.5).unwrap();
    let s0 = BallState::new(p, v, Vector3::zeros());
    let (pe, ve) = parabola(&s0, 9.8, 0.5);
    assert!((p1 - pe).amax() <= 4.0 * f64::EPSILON * 3.0, "{p1} vs {pe}");
    assert!((v1 - ve).amax() <= 4.0 * f64::EPSILON * 3.0);
    // A component at rest stays at rest; t = 0 is the identity.
    let m = liu();
    let (p1, v1) = m.flight(&p, &Vector3::new(0.0, 0.0, 0.0), 0.7).unwrap();
    assert_eq!((p1.x, p1.y, v1.x, v1.y), (p.x, p.y, 0.0, 0.0));
    assert_eq!(m.flight(&p, &v, 0.0).unwrap(), (p, v));
    // Liu's v(t) = v0 / (1 + c_d |v0| t): after t = 1 / (c_d |v0|) the speed has halved.
    let t_half = 1.0 / (m.c_d * 3.0);
    let (_, v1) = m.flight(&p, &v, t_half).unwrap();
    assert!((v1.x + 1.5).abs() <= 4.0 * f64::EPSILON * 3.0, "{}", v1.x);
}
