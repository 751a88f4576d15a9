//! The table bounce of parameters.md ("Table bounce") against hand-computed cases of its
//! closed-form map, and its physics as properties over random states: the rolling limit
//! leaves no slip, the sliding branch reduces the slip by the Coulomb bound, the angular
//! momentum about the contact point is conserved (which holds only with the thin-shell
//! inertia I = (2/3) m r² the map's 3α/(2r) implies), and the kinetic energy does not grow
//! and drops by exactly the closed-form loss.

use ball_dynamics::bounce::{
    BounceRegime, ROLLING_ALPHA, slip_velocity, table_bounce, table_bounce_with_regime,
};
use ball_dynamics::{BallState, Error, Parameters};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::cell::Cell;

const EPS: f64 = f64::EPSILON;
const CASES: u32 = 256;

fn runner() -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[29; 32]),
    )
}

fn ball(v: [f64; 3], w: [f64; 3]) -> BallState {
    BallState::new(
        Vector3::new(1.0, 0.7, Parameters::serra2016().r),
        Vector3::from(v),
        Vector3::from(w),
    )
}

/// Each output of the map is a handful of rounded operations on terms no larger than
/// `scale` in magnitude: 16 ε `scale` bounds its round-off with room to spare.
fn assert_close(got: &Vector3<f64>, want: [f64; 3], scale: f64, what: &str) {
    let tol = 16.0 * EPS * scale;
    let err = (got - Vector3::from(want)).amax();
    assert!(
        err <= tol,
        "{what}: {got:?} vs {want:?}, error {err:e} > {tol:e}"
    );
}

#[test]
fn sliding_bounce_matches_the_hand_computed_map() {
    // r = 0.02: r ω = (1, −2, ·), so v_s = (1 − (−2), 3 + 1) = (3, 4), |v_s| = 5;
    // α = μ (1 + e_t) |v_z| / |v_s| = 0.25 · 1.93 · 2 / 5 = 0.193 < 2/5: sliding.
    // v+ = (1 − 0.193·3, 3 − 0.193·4, 0.93·2) = (0.421, 2.228, 1.86);
    // 3α/(2r) = 0.579 / 0.04 = 14.475: ω+ = (50 − 14.475·4, −100 + 14.475·3, 7)
    //                                      = (−7.9, −56.575, 7).
    let p = Parameters::serra2016();
    let before = ball([1.0, 3.0, -2.0], [50.0, -100.0, 7.0]);
    let (after, regime) = table_bounce_with_regime(&p, &before).unwrap();
    assert_eq!(regime, BounceRegime::Sliding);
    assert_close(&after.velocity, [0.421, 2.228, 1.86], 5.0, "velocity");
    assert_close(&after.spin, [-7.9, -56.575, 7.0], 100.0, "spin");
    assert_eq!(after.position, before.position);
}

#[test]
fn rolling_bounce_matches_the_hand_computed_map() {
    // v_s = (3, 0); μ (1 + e_t) |v_z| / |v_s| = 0.25 · 1.93 · 4 / 3 = 0.6433 > 2/5: rolling,
    // α = 2/5. v+ = (3 − 1.2, 0, 3.72); ω_y+ = 0 + (3 · 0.4 / 0.04) · 3 = 90.
    let p = Parameters::serra2016();
    let before = ball([3.0, 0.0, -4.0], [0.0, 0.0, 0.0]);
    let (after, regime) = table_bounce_with_regime(&p, &before).unwrap();
    assert_eq!(regime, BounceRegime::Rolling);
    assert_close(&after.velocity, [1.8, 0.0, 3.72], 4.0, "velocity");
    assert_close(&after.spin, [0.0, 90.0, 0.0], 90.0, "spin");
    // The contact point leaves at rest: 1.8 − 0.02 · 90 = 0.
    let slip = slip_velocity(p.r, &after.velocity, &after.spin);
    assert!(slip.amax() <= 16.0 * EPS * 4.0, "slip after {slip:?}");
}

#[test]
fn a_ball_without_slip_rolls_and_keeps_its_tangential_state() {
    // r ω = (1, 2, ·): v_s = (2 − 2, −1 + 1) = 0 (to the rounding of 0.02 · 50 and
    // 0.02 · 100), so α = 2/5 and the tangential velocity and the spin hardly change:
    // by 2/5 · |v_s| and 3/(2r) · 2/5 · |v_s| with |v_s| within 4 ε of 0.
    let p = Parameters::serra2016();
    let before = ball([2.0, -1.0, -3.0], [50.0, 100.0, 1.0]);
    let (after, regime) = table_bounce_with_regime(&p, &before).unwrap();
    assert_eq!(regime, BounceRegime::Rolling);
    assert_close(&after.velocity, [2.0, -1.0, 2.79], 3.0, "velocity");
    assert_close(&after.spin, [50.0, 100.0, 1.0], 100.0, "spin");
}

#[test]
fn the_map_needs_a_ball_moving_into_the_table() {
    let p = Parameters::serra2016();
    let up = ball([1.0, 0.0, 0.5], [0.0, 0.0, 0.0]);
    assert_eq!(
        table_bounce(&p, &up),
        Err(Error::NotApproachingTable { v_z: 0.5 })
    );
    // Level (v_z = 0): allowed, and with no normal impulse the Coulomb bound allows no
    // friction impulse either: nothing changes.
    let level = ball([1.0, 0.2, 0.0], [3.0, -4.0, 5.0]);
    let (after, regime) = table_bounce_with_regime(&p, &level).unwrap();
    assert_eq!(regime, BounceRegime::Sliding);
    assert_eq!(after, level);
    let nan = ball([f64::NAN, 0.0, -1.0], [0.0, 0.0, 0.0]);
    assert!(matches!(
        table_bounce(&p, &nan),
        Err(Error::NonFinite { .. })
    ));
    let mut bad = p;
    bad.table_restitution = 1.5;
    assert!(matches!(
        table_bounce(&bad, &ball([1.0, 0.0, -1.0], [0.0; 3])),
        Err(Error::InvalidParameter {
            name: "table_restitution",
            ..
        })
    ));
}

/// Random incoming states (v_z < 0) and table coefficients over their whole range.
fn incoming() -> impl Strategy<Value = (Parameters, BallState)> {
    (
        (-10.0..10.0, -10.0..10.0, -10.0..-0.01f64),
        (-600.0..600.0, -600.0..600.0, -600.0..600.0f64),
        0.0..=1.0f64,
        0.0..1.0f64,
    )
        .prop_map(|((vx, vy, vz), (wx, wy, wz), e_t, mu)| {
            let mut p = Parameters::serra2016();
            p.table_restitution = e_t;
            p.table_friction = mu;
            (p, ball([vx, vy, vz], [wx, wy, wz]))
        })
}

/// Translational plus rotational kinetic energy, J, with moment of inertia `inertia`.
fn energy(p: &Parameters, s: &BallState, inertia: f64) -> f64 {
    0.5 * p.m * s.velocity.norm_squared() + 0.5 * inertia * s.spin.norm_squared()
}

/// A thin spherical shell: I = (2/3) m r².
fn shell(p: &Parameters) -> f64 {
    2.0 / 3.0 * p.m * p.r * p.r
}

#[test]
fn slip_after_the_bounce_is_zero_when_rolling_and_reduced_by_the_coulomb_bound_when_sliding() {
    let (rolling, sliding) = (Cell::new(0u32), Cell::new(0u32));
    runner()
        .run(&incoming(), |(p, before)| {
            let (after, regime) = table_bounce_with_regime(&p, &before).unwrap();
            let (v, w, r) = (before.velocity, before.spin, p.r);
            let (v1, w1) = (after.velocity, after.spin);
            let s0 = slip_velocity(r, &v, &w);
            let s1 = slip_velocity(r, &v1, &w1);
            // Round-off: each slip component is a few rounded operations on terms no
            // larger than |v|, r|ω| before and after (the products with α and 3α/(2r) are
            // below those); 16 ε of their sum bounds it.
            let scale = v.amax() + r * w.amax() + v1.amax() + r * w1.amax();
            match regime {
                BounceRegime::Rolling => {
                    rolling.set(rolling.get() + 1);
                    // v_s+ = (1 − 5α/2) v_s = 0 at α = 2/5.
                    prop_assert!(s1.x.abs() <= 16.0 * EPS * scale, "{s1:?}");
                    prop_assert!(s1.y.abs() <= 16.0 * EPS * scale, "{s1:?}");
                }
                BounceRegime::Sliding => {
                    sliding.set(sliding.get() + 1);
                    // α |v_s| = μ (1 + e_t) |v_z|: |v_s+| = |v_s| − (5/2) μ (1 + e_t) |v_z| ≥ 0,
                    // and v_s+ is parallel to v_s.
                    let want = s0.norm()
                        - 2.5 * p.table_friction * (1.0 + p.table_restitution) * v.z.abs();
                    prop_assert!(want >= -16.0 * EPS * scale);
                    prop_assert!((s1.norm() - want).abs() <= 16.0 * EPS * scale);
                    prop_assert!((s0.x * s1.y - s0.y * s1.x).abs() <= 16.0 * EPS * scale * scale);
                }
            }
            prop_assert_eq!(v1.z, -p.table_restitution * v.z);
            prop_assert_eq!(w1.z, w.z);
            Ok(())
        })
        .unwrap();
    // Both branches were exercised, each in a fair share of the cases.
    assert_eq!(rolling.get() + sliding.get(), CASES);
    assert!(
        rolling.get() >= CASES / 8,
        "rolling cases: {}",
        rolling.get()
    );
    assert!(
        sliding.get() >= CASES / 8,
        "sliding cases: {}",
        sliding.get()
    );
}

#[test]
fn angular_momentum_about_the_contact_point_is_conserved_for_a_thin_shell() {
    // Both impulses act at the contact point, so the angular momentum about it,
    // L = m (r e_z) × v + I ω, is conserved for any α; its tangential components are
    // L_x = −m r v_y + I ω_x and L_y = m r v_x + I ω_y. With the map's 3α/(2r) this holds
    // for I = (2/3) m r² (a thin shell); the solid sphere's (2/5) m r² breaks it.
    let solid_breaks = Cell::new(0u32);
    runner()
        .run(&incoming(), |(p, before)| {
            let after = table_bounce(&p, &before).unwrap();
            let l = |s: &BallState, inertia: f64| {
                let (v, w) = (s.velocity, s.spin);
                [
                    -p.m * p.r * v.y + inertia * w.x,
                    p.m * p.r * v.x + inertia * w.y,
                ]
            };
            let i = shell(&p);
            let (l0, l1) = (l(&before, i), l(&after, i));
            // Round-off: the terms are at most m r |v| and I |ω| before and after.
            let scale = p.m * p.r * (before.velocity.amax() + after.velocity.amax())
                + i * (before.spin.amax() + after.spin.amax());
            for k in 0..2 {
                prop_assert!((l1[k] - l0[k]).abs() <= 32.0 * EPS * scale, "{l0:?} {l1:?}");
            }
            let solid = 0.4 * p.m * p.r * p.r;
            let (s0, s1) = (l(&before, solid), l(&after, solid));
            if (s1[0] - s0[0]).abs().max((s1[1] - s0[1]).abs()) > 1e3 * 32.0 * EPS * scale {
                solid_breaks.set(solid_breaks.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    // The check discriminates: with the solid sphere's inertia it fails in most cases (all
    // but those with negligible friction impulse).
    assert!(solid_breaks.get() >= CASES / 2, "{}", solid_breaks.get());
}

#[test]
fn kinetic_energy_does_not_grow_and_drops_by_the_closed_form_loss() {
    // ΔE = −½ m (1 − e_t²) v_z² − m α |v_s|² (1 − 5α/4) (bounce module docs): the friction
    // impulse J = −m α v_s does work J · (v_s + v_s+)/2 with v_s+ = (1 − 5α/2) v_s.
    runner()
        .run(&incoming(), |(p, before)| {
            let (after, regime) = table_bounce_with_regime(&p, &before).unwrap();
            let i = shell(&p);
            let (e0, e1) = (energy(&p, &before, i), energy(&p, &after, i));
            // Round-off of each energy: a sum of 6 squares, ≤ 8 ε E; of the difference, the
            // sum of both. The closed form's terms are each at most E.
            let tol = 32.0 * EPS * (e0 + e1);
            prop_assert!(e1 <= e0 + tol, "energy grew: {e0} -> {e1}");
            let v = before.velocity;
            let s = slip_velocity(p.r, &v, &before.spin);
            let alpha = match regime {
                BounceRegime::Rolling => ROLLING_ALPHA,
                BounceRegime::Sliding => {
                    p.table_friction * (1.0 + p.table_restitution) * v.z.abs() / s.norm()
                }
            };
            let loss = 0.5 * p.m * (1.0 - p.table_restitution.powi(2)) * v.z * v.z
                + p.m * alpha * s.norm_squared() * (1.0 - 1.25 * alpha);
            prop_assert!(
                ((e0 - e1) - loss).abs() <= tol,
                "loss {} vs closed form {loss}",
                e0 - e1
            );
            Ok(())
        })
        .unwrap();
}
