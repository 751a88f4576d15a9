//! Joint strokes: the closed-form limit checks and cost against dense sampling and
//! quadrature, the boundary values, the follow-through, and the typed limit failures.

mod common;

use arm_kinematics::{ArmError, Cubic, JointState, JointStroke, JointVec, hermite_cost};
use common::*;

/// Extremes of a cubic by sampling 20,001 points on [0, t1].
fn sampled(c: &Cubic, t1: f64) -> (f64, f64, f64, f64) {
    let (mut lo, mut hi, mut vmax, mut amax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64);
    let n = 20_000;
    for k in 0..=n {
        let (q, v, a) = c.eval(t1 * k as f64 / n as f64);
        lo = lo.min(q);
        hi = hi.max(q);
        vmax = vmax.max(v.abs());
        amax = amax.max(a.abs());
    }
    (lo, hi, vmax, amax)
}

#[test]
fn closed_form_extremes_bound_and_match_dense_sampling() {
    let mut rng = Rng::new(21);
    for _ in 0..2000 {
        let t1 = rng.uniform(0.05, 1.5);
        let c = Cubic::hermite(
            rng.uniform(-2.0, 2.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-3.0, 3.0),
            t1,
        );
        let (lo, hi) = c.position_range(t1);
        let (slo, shi, sv, sa) = sampled(&c, t1);
        // The closed form is the exact extremum: never inside the samples' range, and
        // within the sampling error |q̇| = 0 there, so ½|q̈| (Δt/2)² with Δt = t1/20000.
        let dt = t1 / 20_000.0;
        let qdd = c.max_abs_acceleration(t1);
        let slack = 0.5 * qdd * (dt / 2.0).powi(2) + 1e-13;
        assert!(lo <= slo + 1e-13 && lo >= slo - slack, "{lo} {slo}");
        assert!(hi >= shi - 1e-13 && hi <= shi + slack, "{hi} {shi}");
        let v = c.max_abs_velocity(t1);
        let jerk = (6.0 * c.c[3]).abs();
        assert!(v >= sv - 1e-13 && v <= sv + 0.5 * jerk * (dt / 2.0).powi(2) + 1e-13);
        assert!((c.max_abs_acceleration(t1) - sa).abs() <= 1e-13 * sa.max(1.0));
    }
}

#[test]
fn hermite_meets_its_boundary_values_and_its_cost_is_the_integral() {
    let mut rng = Rng::new(22);
    for _ in 0..500 {
        let (q0, v0, q1, v1, t1) = (
            rng.uniform(-2.0, 2.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(0.05, 1.5),
        );
        let c = Cubic::hermite(q0, v0, q1, v1, t1);
        let (a, b, _) = c.eval(0.0);
        let (d, e, _) = c.eval(t1);
        assert!((a - q0).abs() < 1e-14 && (b - v0).abs() < 1e-14);
        assert!((d - q1).abs() < 1e-12 && (e - v1).abs() < 1e-12);
        // Simpson's rule is exact for q̈², a quadratic.
        let n = 2;
        let h = t1 / n as f64;
        let f = |t: f64| c.eval(t).2.powi(2);
        let simpson = h / 3.0 * (f(0.0) + 4.0 * f(h) + f(t1));
        let closed = c.acceleration_cost(t1);
        assert!((simpson - closed).abs() <= 1e-11 * closed.max(1.0));
        assert!((hermite_cost(q0, v0, q1, v1, t1) - closed).abs() <= 1e-10 * closed.max(1.0));
    }
}

fn state(q: &[f64], qd: &[f64]) -> JointState {
    JointState {
        q: JointVec::from_slice(q).unwrap(),
        qd: JointVec::from_slice(qd).unwrap(),
    }
}

#[test]
fn the_follow_through_stops_within_the_limits_and_the_margins_are_the_sampled_ones() {
    let c = panda();
    let acc = JointVec::from_slice(&PANDA_ACC).unwrap();
    let w = arm_kinematics::cost_weights(&c, 1.0).unwrap();
    let start = state(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8], &[0.0; 7]);
    let impact = state(
        &[0.3, -0.1, -0.2, -1.9, 0.3, 1.8, 0.5],
        &[0.8, 0.5, -0.6, 0.7, -1.0, 0.9, 1.2],
    );
    let s = JointStroke::plan(&c, &acc, &w, &start, &impact, 1.0).unwrap();
    // t_f = max_j 2|q̇_j|/a_j.
    let tf = (0..7)
        .map(|i| 2.0 * impact.qd[i].abs() / PANDA_ACC[i])
        .fold(0.0, f64::max);
    // t_f is the bound lengthened by 1e-12 (see JointStroke::unchecked).
    assert!((s.follow_duration - tf).abs() < 2e-12 * tf);
    let (qe, qde, qdde) = s.sample(s.end_time());
    for i in 0..7 {
        assert!(qde[i].abs() < 1e-12 && qdde[i].abs() < 1e-12);
        assert!((qe[i] - (impact.q[i] + impact.qd[i] * tf / 3.0)).abs() < 1e-12);
    }
    // Dense sampling of the whole motion: every margin found is no smaller than the closed
    // form's, and the closed form's is attained to the sampling error.
    // Both pieces are sampled with their ends (at an end an extremum is first order in
    // the step; inside it is second order: ½|q̈|(Δt/2)² ≲ 1e-8 here).
    let n = 20_000;
    let mut sm = [f64::INFINITY; 3];
    // Each piece from its own cubics, ends included (sample() gives t_i to the stroke).
    for (cubics, dur) in [(&s.stroke, s.impact_time), (&s.follow, s.follow_duration)] {
        for k in 0..=n {
            let t = dur * k as f64 / n as f64;
            for (i, j) in c.joints().iter().enumerate() {
                let (q, qd, qdd) = cubics[i].eval(t);
                sm[0] = sm[0].min((q - j.lower()).min(j.upper() - q));
                sm[1] = sm[1].min(j.velocity_limit() - qd.abs());
                sm[2] = sm[2].min(PANDA_ACC[i] - qdd.abs());
            }
        }
    }
    let m = s.margins;
    for (closed, samp) in [
        (m.position.margin, sm[0]),
        (m.velocity.margin, sm[1]),
        (m.acceleration.margin, sm[2]),
    ] {
        assert!(closed <= samp + 1e-12, "{closed} {samp}");
        assert!(samp - closed < 1e-6, "{closed} {samp}");
    }
    assert!(s.stroke_cost > 0.0 && s.follow_cost > 0.0);
    // The lowest paddle height over the motion: sampled at 1 ms, no lower than at 0.1 ms
    // by more than the sampling error, and attained at a sample.
    let (z1, t1) = s.min_paddle_height(&c, 1e-3).unwrap();
    let (z2, _) = s.min_paddle_height(&c, 1e-4).unwrap();
    assert!(z2 <= z1 + 1e-15 && z1 - z2 < 1e-5, "{z1} {z2}");
    let (q, _, _) = s.sample(t1);
    assert_eq!(c.fk(q.as_slice()).unwrap().paddle_position.z, z1);
    assert!(s.min_paddle_height(&c, 0.0).is_err());
}

#[test]
fn limit_violations_name_the_joint() {
    let c = panda();
    let acc = JointVec::from_slice(&PANDA_ACC).unwrap();
    let w = arm_kinematics::cost_weights(&c, 1.0).unwrap();
    let start = state(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8], &[0.0; 7]);
    // Joint 4 (upper limit −0.0698) at −0.25 moving up at 2 rad/s: the follow-through
    // takes t_f = 2·2/12.5 = 0.32 s and covers v t_f/3 = 0.2133 rad, past the limit. The
    // stroke to it (from −0.6 at rest, 0.5 s) peaks at 2 rad/s and 7.6 rad/s²: within.
    let start4 = state(&[0.0, -0.3, 0.0, -0.6, 0.0, 2.0, 0.8], &[0.0; 7]);
    let impact = state(
        &[0.0, -0.3, 0.0, -0.25, 0.0, 2.0, 0.8],
        &[0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
    );
    match JointStroke::plan(&c, &acc, &w, &start4, &impact, 0.5) {
        Err(e @ ArmError::JointLimit { joint, excess }) => {
            assert_eq!(joint.as_str(), "panda_joint4");
            let expect = -0.25 + 2.0 * (2.0 * 2.0 / 12.5) / 3.0 + 0.0698;
            assert!((excess - expect).abs() < 1e-9, "{excess} {expect}");
            assert!(
                e.to_string()
                    .starts_with("joint panda_joint4: position limit exceeded by")
            );
        }
        other => panic!("{other:?}"),
    }
    // Too short a stroke for the acceleration limit.
    let impact = state(&[0.5, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8], &[0.0; 7]);
    match JointStroke::plan(&c, &acc, &w, &start, &impact, 0.1) {
        // Peak velocity 1.5Δ/T = 7.5 rad/s against 2.175.
        Err(ArmError::VelocityLimit { joint, .. }) => assert_eq!(joint.as_str(), "panda_joint1"),
        other => panic!("{other:?}"),
    }
    let impact = state(&[0.05, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8], &[0.0; 7]);
    match JointStroke::plan(&c, &acc, &w, &start, &impact, 0.1) {
        // Peak velocity 0.75 rad/s (within); q̈(0) = 6Δ/T² = 30 rad/s² against 15.
        Err(ArmError::AccelerationLimit { joint, excess }) => {
            assert_eq!(joint.as_str(), "panda_joint1");
            assert!((excess - (6.0 * 0.05 / 0.01 - 15.0)).abs() < 1e-9);
        }
        other => panic!("{other:?}"),
    }
    // Bad input.
    assert!(matches!(
        JointStroke::plan(&c, &acc, &w, &start, &impact, f64::NAN),
        Err(ArmError::BadInput { .. })
    ));
}

#[test]
fn prismatic_weights_are_one_over_the_length_squared() {
    let g = gantry();
    let w = arm_kinematics::cost_weights(&g, 0.5).unwrap();
    assert_eq!(w.as_slice(), &[4.0, 4.0, 1.0, 1.0, 1.0]);
    assert!(arm_kinematics::cost_weights(&g, 0.0).is_err());
}
