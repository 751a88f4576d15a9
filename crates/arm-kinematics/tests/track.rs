//! Differential-IK tracking of a paddle trajectory that an arm can follow exactly (forward
//! kinematics of a smooth joint motion): the error bound of explicit Euler with feedback.

mod common;

use arm_kinematics::{ArmError, Chain, JointVec, PaddleReference, TrackOptions, track};
use common::*;
use nalgebra::{Matrix3, Rotation3};

/// The joint motion q(t) = c + a sin(2π f t) (per joint), its rate, its paddle reference.
fn motion(c: &JointVec, a: &JointVec, f: f64, t: f64) -> (JointVec, JointVec) {
    let w = 2.0 * std::f64::consts::PI * f;
    let mut q = *c;
    let mut qd = JointVec::zeros(c.len());
    for i in 0..c.len() {
        q[i] += a[i] * (w * t).sin();
        qd[i] = a[i] * w * (w * t).cos();
    }
    (q, qd)
}

/// The paddle frame: its third column the normal; `m` takes the tip frame to it.
fn reference(chain: &Chain, m: &Matrix3<f64>, q: &JointVec, qd: &JointVec) -> PaddleReference {
    let pose = chain.fk(q.as_slice()).unwrap();
    let (v, w) = chain.paddle_twist(q.as_slice(), qd.as_slice()).unwrap();
    let r = Rotation3::from_matrix_unchecked(pose.tip.r * m);
    PaddleReference {
        position: pose.paddle_position,
        velocity: v,
        orientation: r,
        angular_velocity: r.transpose() * w,
    }
}

fn check(chain: &Chain, m: Matrix3<f64>, c: JointVec, a: JointVec, acc: &[f64]) {
    let acc = JointVec::from_slice(acc).unwrap();
    let f = 1.0;
    let (q0, _) = motion(&c, &a, f, 0.0);
    let mut ticks = 0;
    let mut last_t = -1.0;
    let rep = track(
        chain,
        &acc,
        &c,
        &q0,
        0.0,
        0.5,
        |t| {
            let (q, qd) = motion(&c, &a, f, t);
            reference(chain, &m, &q, &qd)
        },
        &TrackOptions::default(),
        |t, q, qd| {
            ticks += 1;
            assert!(t > last_t);
            last_t = t;
            assert!(
                q.as_slice()
                    .iter()
                    .chain(qd.as_slice())
                    .all(|x| x.is_finite())
            );
        },
    )
    .unwrap();
    assert_eq!(rep.ticks, 501);
    assert_eq!(ticks, 501);
    // Euler with feedback gain k lags by ≈ |p̈| dt / (2k): |p̈| ≲ 10 m/s² for these motions
    // (≤ 0.3 rad at 1 Hz, links ≲ 1 m), dt = 1 ms, k = 50/s: 1e-4 m; the damping's bias
    // (λ² = 1e-6 against σ² ≳ 1e-2) adds ≲ 1e-6. Bound: five times the estimate.
    eprintln!(
        "max position error {:.3e} m, normal {:.3e} rad, velocity {:.3e} m/s",
        rep.max_position_error, rep.max_normal_error, rep.max_velocity_error
    );
    assert!(rep.max_position_error < 5e-4, "{}", rep.max_position_error);
    assert!(rep.max_normal_error < 5e-4, "{}", rep.max_normal_error);
    assert!(rep.margins.position.margin > 0.0 && rep.margins.velocity.margin > 0.0);
}

#[test]
fn panda_tracks_a_feasible_paddle_motion() {
    let c = JointVec::from_slice(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]).unwrap();
    let a = JointVec::from_slice(&[0.3, 0.2, -0.2, 0.3, 0.2, -0.2, 0.3]).unwrap();
    // Tip x is the paddle normal: the paddle frame's columns (tip y, tip z, tip x).
    let m = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    check(&panda(), m, c, a, &PANDA_ACC);
}

#[test]
fn gantry_tracks_a_feasible_paddle_motion() {
    let c = JointVec::from_slice(&[0.1, 0.4, 0.3, 0.5, -0.4]).unwrap();
    let a = JointVec::from_slice(&[0.2, 0.1, 0.3, 0.2, 0.3]).unwrap();
    // The flange z is the paddle normal.
    check(
        &gantry(),
        Matrix3::identity(),
        c,
        a,
        &[20.0, 20.0, 50.0, 50.0, 50.0],
    );
}

#[test]
fn tracking_rejects_bad_input() {
    let chain = panda();
    let acc = JointVec::from_slice(&PANDA_ACC).unwrap();
    let c = JointVec::from_slice(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]).unwrap();
    let m = Matrix3::identity();
    let zero = JointVec::zeros(7);
    let r = |_t: f64| reference(&chain, &m, &c, &zero);
    let o = TrackOptions {
        rate: 0.0,
        ..TrackOptions::default()
    };
    assert!(matches!(
        track(&chain, &acc, &c, &c, 0.0, 0.5, r, &o, |_, _, _| {}),
        Err(ArmError::BadInput { field: "rate", .. })
    ));
    let o = TrackOptions::default();
    assert!(matches!(
        track(&chain, &acc, &c, &c, 0.0, 1e9, r, &o, |_, _, _| {}),
        Err(ArmError::BadInput {
            field: "t1 - t0",
            ..
        })
    ));
    let nan = |_t: f64| {
        let mut x = reference(&chain, &m, &c, &zero);
        x.position.x = f64::NAN;
        x
    };
    assert!(matches!(
        track(&chain, &acc, &c, &c, 0.0, 0.5, nan, &o, |_, _, _| {}),
        Err(ArmError::BadInput {
            field: "reference",
            ..
        })
    ));
}

#[test]
fn null_space_motion_moves_a_redundant_arm_towards_rest_without_moving_the_paddle() {
    let chain = panda();
    let acc = JointVec::from_slice(&PANDA_ACC).unwrap();
    let rest = JointVec::from_slice(&[0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]).unwrap();
    // Hold the paddle of a posture away from rest still for 2 s.
    let qa = JointVec::from_slice(&[0.4, -0.1, -0.4, -2.0, 0.3, 1.8, 0.6]).unwrap();
    let m = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let hold = reference(&chain, &m, &qa, &JointVec::zeros(7));
    let dist = |q: &JointVec| (0..7).map(|i| (q[i] - rest[i]).powi(2)).sum::<f64>().sqrt();
    let rep = track(
        &chain,
        &acc,
        &rest,
        &qa,
        0.0,
        2.0,
        |_| hold,
        &TrackOptions::default(),
        |_, _, _| {},
    )
    .unwrap();
    eprintln!(
        "distance to rest {:.4} -> {:.4} rad, paddle error {:.2e} m",
        dist(&qa),
        dist(&rep.q),
        rep.max_position_error
    );
    // One redundant degree of freedom: the distance falls but need not reach 0.
    assert!(dist(&rep.q) < 0.9 * dist(&qa));
    // The null-space motion moves the paddle only through the damping and the Euler step.
    assert!(rep.max_position_error < 1e-4 && rep.max_normal_error < 1e-4);
}
