//! Properties of the full model: flight time reversal, and the spin-axis factor of eq. (3).

use ball_dynamics::{BallState, FlightOptions, Parameters, propagate, spin_factor};
use std::cell::Cell;

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const CASES: u32 = 128;

fn runner() -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]),
    )
}

fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = Vector3<f64>> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Flies `s0` for `t` then for `−t` and checks the start state comes back within the
/// a-priori bound; returns error / bound.
///
/// Bound. The forward leg's error e_f reaches the end through the backward flow, then the
/// backward leg adds its own e_b: y₂ − y₀ ≈ DΦ₋ₜ e_f + e_b. With k_d independent of the
/// state (f constant, see the callers) the Jacobian of (1a)-(1b) is [[0, I], [0, J]],
/// J = −k_d (‖v‖ I + v vᵀ / ‖v‖) + k_l S(ω): the drag part is negative semi-definite with
/// eigenvalues down to −2 k_d ‖v‖, the lift part skew. So the logarithmic 2-norm is at most
/// 1/2 forward and 1/2 + 2 k_d V backward, V bounding the speed; and the speed grows at
/// most at rate g (drag only slows the ball, lift does no work), V = ‖v₀‖ + g t. The
/// total amplification is at most exp((1 + 2 k_d V) t) on (forward + backward steps)
/// local error bounds.
fn check_reversal(params: &Parameters, s0: &BallState, t: f64) -> Result<f64, TestCaseError> {
    let opts = FlightOptions::planning();
    let (s1, st1) = propagate(params, s0, t, &opts).unwrap();
    let (s2, st2) = propagate(params, &s1, -t, &opts).unwrap();
    let v_max = s0.velocity.norm() + params.g * t;
    let y_max = (s0.position.amax() + v_max * t).max(v_max);
    let amplification = ((1.0 + 2.0 * params.k_d(1.0) * v_max) * t).exp();
    let mut steps = st1;
    steps.accepted_steps += st2.accepted_steps;
    let bound = crate::common::global_error_bound(&steps, &opts.integrator, y_max, amplification);
    let err = ((s2.position - s0.position).norm_squared()
        + (s2.velocity - s0.velocity).norm_squared())
    .sqrt();
    prop_assert!(
        err <= bound,
        "error {err:e} > bound {bound:e} for {s0:?}, t = {t}"
    );
    prop_assert_eq!(s2.spin, s0.spin);
    Ok(err / bound)
}

#[test]
fn time_reversal_returns_the_start_state_spin_about_horizontal_axes() {
    // ω_z = 0 gives f = 1 identically (eq. 3), so the preset's k_d, k_l are constants.
    let params = Parameters::serra2016();
    let strategy = (
        vec3(-1.0, 3.0),
        vec3(-8.0, 8.0),
        (-600.0..600.0f64, -600.0..600.0f64),
        0.05..0.6f64,
    );
    let ran = Cell::new(0u32);
    let worst = Cell::new(0.0f64);
    runner()
        .run(&strategy, |(p, v, (wx, wy), t)| {
            let s0 = BallState::new(p, v, Vector3::new(wx, wy, 0.0));
            worst.set(worst.get().max(check_reversal(&params, &s0, t)?));
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
    eprintln!("worst error / bound: {:e}", worst.get());
}

#[test]
fn time_reversal_returns_the_start_state_any_spin() {
    // Any spin axis, with the f-dependent parts folded into the constant ones (b_d = b_l
    // = 0, same k_d at f = 1) so that k_d and k_l are constants and the bound above holds.
    let mut params = Parameters::serra2016();
    params.a_d += params.b_d;
    params.b_d = 0.0;
    params.a_l += params.b_l;
    params.b_l = 0.0;
    let strategy = (
        vec3(-1.0, 3.0),
        vec3(-8.0, 8.0),
        vec3(-600.0, 600.0),
        0.05..0.6f64,
    );
    let ran = Cell::new(0u32);
    let worst = Cell::new(0.0f64);
    runner()
        .run(&strategy, |(p, v, w, t)| {
            let s0 = BallState::new(p, v, w);
            worst.set(worst.get().max(check_reversal(&params, &s0, t)?));
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
    eprintln!("worst error / bound: {:e}", worst.get());
}

#[test]
fn time_reversal_of_the_sec_6_1_flight() {
    // The printed example itself (preset, f = 1), to the impact at 0.5 s and back.
    let r = check_reversal(
        &Parameters::serra2016(),
        &crate::common::sec_6_1_state(),
        0.5,
    );
    assert!(r.is_ok(), "{r:?}");
}

/// Eq. (3) as printed, with the numerator read as parameters.md says.
fn eq3_literal(v: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    let num = (v.x * v.x + v.y * v.y) * w.z * w.z;
    let den = (v.x * w.y - v.y * w.x).powi(2);
    1.0 / (1.0 + num / den).sqrt()
}

#[test]
fn spin_factor_limits_where_the_denominator_vanishes() {
    // parameters.md: where (v_x ω_y − v_y ω_x)² = 0, f = 1 if ω_z = 0, and 0 otherwise.
    let v = Vector3::new(3.0, -2.0, 1.0);
    // ω ∥ v in the xy plane (d = 0): ω_z = 0 gives 1, ω_z ≠ 0 gives 0.
    assert_eq!(spin_factor(&v, &Vector3::new(1.5, -1.0, 0.0)), 1.0);
    assert_eq!(spin_factor(&v, &Vector3::new(1.5, -1.0, 4.0)), 0.0);
    // No horizontal velocity (d = 0 and the numerator 0 too).
    let vz = Vector3::new(0.0, 0.0, -5.0);
    assert_eq!(spin_factor(&vz, &Vector3::new(10.0, 20.0, 0.0)), 1.0);
    assert_eq!(spin_factor(&vz, &Vector3::new(10.0, 20.0, 30.0)), 0.0);
    assert_eq!(spin_factor(&vz, &Vector3::new(0.0, 0.0, 30.0)), 0.0);
    // No spin; no motion at all.
    assert_eq!(spin_factor(&v, &Vector3::zeros()), 1.0);
    assert_eq!(spin_factor(&Vector3::zeros(), &Vector3::zeros()), 1.0);
    assert_eq!(
        spin_factor(&Vector3::zeros(), &Vector3::new(0.0, 0.0, 1.0)),
        0.0
    );
    // Pure side spin about z with horizontal velocity: d = 0, n > 0; eq. (3)'s limit 0
    // (IEEE evaluation of the literal formula agrees: 1 / √(1 + n/0) = 1/∞ = 0).
    let side = Vector3::new(0.0, 0.0, 100.0);
    assert_eq!(spin_factor(&v, &side), 0.0);
    assert_eq!(eq3_literal(&v, &side), 0.0);
    // The limits are the limits: approaching d = 0 with ω_z = 0 keeps f = 1, with ω_z ≠ 0
    // f goes to 0 linearly in d.
    for k in 1..=5 {
        // Down to 1e-15, where −1 + eps is still not −1.
        let eps = 10f64.powi(-3 * k);
        assert_eq!(spin_factor(&v, &Vector3::new(1.5, -1.0 + eps, 0.0)), 1.0);
        let f = spin_factor(&v, &Vector3::new(1.5, -1.0 + eps, 4.0));
        assert!(f > 0.0 && f < 2.0 * eps, "{f} at eps = {eps}");
    }
}

#[test]
fn spin_factor_pins_the_reading_of_the_numerator() {
    // v_x = 0: the printed numerator (v_x² + v_x²) ω_z² would vanish and give f = 1; the
    // reading (v_x² + v_y²) ω_z² gives d = −v_y ω_x = −1, n = 1, f = 1/√2.
    let f = spin_factor(&Vector3::new(0.0, 1.0, 0.0), &Vector3::new(1.0, 0.0, 1.0));
    assert!(
        (f - std::f64::consts::FRAC_1_SQRT_2).abs() <= f64::EPSILON,
        "{f}"
    );
    // Spin about a horizontal axis: f = 1 whatever the velocity (Sec. 6.1: ω = (0, 150, 0)).
    let s = crate::common::sec_6_1_state();
    assert_eq!(spin_factor(&s.velocity, &s.spin), 1.0);
}

/// A moderate component: uniform in ±1000, or exactly zero (the limit cases).
fn moderate() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 6 => -1000.0..1000.0f64]
}

fn moderate_vec() -> impl Strategy<Value = Vector3<f64>> {
    (moderate(), moderate(), moderate()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

#[test]
fn spin_factor_lies_in_unit_interval_and_equals_eq_3() {
    // Moderate vectors, then the same vectors scaled by powers of two over most of the
    // exponent range (2^±900: the products overflow or underflow, which sends spin_factor
    // down its rescaling path).
    let strategy = (moderate_vec(), moderate_vec(), -900i32..900, -900i32..900);
    let ran = Cell::new(0u32);
    let compared = Cell::new(0u32);
    let rescaled = Cell::new(0u32);
    runner()
        .run(&strategy, |(v, w, kv, kw)| {
            let f = spin_factor(&v, &w);
            prop_assert!((0.0..=1.0).contains(&f), "f = {f} for v = {v}, w = {w}");
            let d = v.x * w.y - v.y * w.x;
            if d != 0.0 {
                // Where eq. (3) is defined. Both evaluate the same d; they differ in how n
                // is summed and in the sqrt/division arrangement: a few correctly rounded
                // operations on values <= 1, so 8 eps. (f's relative sensitivity to n is
                // at most 1/2.)
                let lit = eq3_literal(&v, &w);
                prop_assert!((f - lit).abs() <= 8.0 * f64::EPSILON, "{f} vs {lit}");
                compared.set(compared.get() + 1);
            }
            // f is homogeneous of degree 0 in (v_x, v_y) and in ω separately; a power of
            // two scale changes no mantissa, and the rescaling path undoes it exactly, so
            // d is the same up to the scale and only n's evaluation (hypot) differs.
            let (sv, sw) = (2f64.powi(kv), 2f64.powi(kw));
            let (vs, ws) = (v * sv, w * sw);
            let fs = spin_factor(&vs, &ws);
            prop_assert!((0.0..=1.0).contains(&fs), "f = {fs} for v = {vs}, w = {ws}");
            let den = (vs.x * ws.y - vs.y * ws.x).powi(2) + (vs.x * ws.z).powi(2);
            if !den.is_normal() {
                rescaled.set(rescaled.get() + 1);
            }
            if d == 0.0 {
                prop_assert_eq!(fs, f, "scales 2^{}, 2^{}", kv, kw);
            } else {
                prop_assert!(
                    (fs - f).abs() <= 8.0 * f64::EPSILON,
                    "{fs} vs {f} (scales 2^{kv}, 2^{kw})"
                );
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
    // Neither branch may be vacuous.
    assert!(
        compared.get() >= CASES / 4,
        "only {} comparisons with eq. (3)",
        compared.get()
    );
    assert!(
        rescaled.get() >= CASES / 4,
        "only {} cases on the rescaling path",
        rescaled.get()
    );
}

#[test]
fn spin_factor_of_non_finite_input_is_nan() {
    let v = Vector3::new(1.0, 2.0, 3.0);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for i in 0..3 {
            let mut w = Vector3::new(10.0, 20.0, 30.0);
            w[i] = bad;
            assert!(spin_factor(&v, &w).is_nan(), "w = {w}");
        }
        for i in 0..2 {
            let mut u = v;
            u[i] = bad;
            assert!(
                spin_factor(&u, &Vector3::new(10.0, 20.0, 30.0)).is_nan(),
                "v = {u}"
            );
        }
    }
}
