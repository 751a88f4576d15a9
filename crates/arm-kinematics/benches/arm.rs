//! Benchmarks of arm-kinematics on the Panda-like test arm (tests/urdf/panda_dh.urdf): the
//! multi-start impact IK, IK from a neighbouring solution, the joint stroke with its checks,
//! and 0.5 s of differential-IK tracking at 1 kHz. Run with
//! `cargo bench -p arm-kinematics --bench arm`; the allocation columns come from
//! `divan::AllocProfiler` (loading happens outside the timed closures).

use std::hint::black_box;

use arm_kinematics::{
    Chain, ChainSpec, IkOptions, ImpactTarget, JacobianPoint, JointState, JointVec,
    PaddleReference, Robot, TrackOptions,
};
use nalgebra::{Matrix3, Rotation3, Vector3};

#[global_allocator]
static ALLOC: divan::AllocProfiler = divan::AllocProfiler::system();

fn main() {
    divan::main();
}

const PANDA: &str = include_str!("../tests/urdf/panda_dh.urdf");
/// Franka's published acceleration limits (rad/s²).
const ACC: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
const REST: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];
const IMPACT_TIME: f64 = 0.6;

fn robot() -> Robot {
    let mut s = ChainSpec::new("panda_link0", "panda_link8");
    s.paddle_centre = Vector3::new(0.0, 0.0, 0.15);
    s.paddle_normal = Vector3::x();
    let chain = Chain::from_urdf(PANDA, &s).unwrap();
    Robot::new(chain, &ACC, &REST, &REST, &[0.0; 7], 1.0).unwrap()
}

/// The impact state of a configuration 0.3 rad from rest in every joint at 40% of the
/// velocity limits (the IK test's case).
fn impact_state(r: &Robot) -> JointState {
    let c = r.chain();
    let mut q = *r.rest();
    let mut qd = JointVec::zeros(7);
    for i in 0..7 {
        q[i] += if i % 2 == 0 { 0.3 } else { -0.3 };
        qd[i] = 0.4 * c.joints()[i].velocity_limit() * if i < 4 { 1.0 } else { -1.0 };
    }
    JointState { q, qd }
}

fn target(r: &Robot, s: &JointState) -> ImpactTarget {
    let pose = r.chain().fk(s.q.as_slice()).unwrap();
    let (v, _) = r
        .chain()
        .paddle_twist(s.q.as_slice(), s.qd.as_slice())
        .unwrap();
    ImpactTarget {
        position: pose.paddle_position,
        normal: pose.paddle_normal,
        velocity: v,
    }
}

#[divan::bench]
fn fk(b: divan::Bencher) {
    let r = robot();
    let q = impact_state(&r).q;
    b.bench(|| black_box(r.chain().fk(black_box(q.as_slice())).unwrap()));
}

#[divan::bench]
fn jacobian(b: divan::Bencher) {
    let r = robot();
    let q = impact_state(&r).q;
    b.bench(|| {
        black_box(
            r.chain()
                .jacobian(black_box(q.as_slice()), JacobianPoint::Paddle)
                .unwrap(),
        )
    });
}

/// Previous solution absent: rest + 32 seeded starts, stroke cost, every limit checked.
#[divan::bench]
fn ik_multi_start(b: divan::Bencher) {
    let r = robot();
    let t = target(&r, &impact_state(&r));
    let o = IkOptions::default();
    b.bench(|| black_box(r.impact(black_box(&t), IMPACT_TIME, None, &o).unwrap()));
}

/// The next candidate impact (the target 2 mm on, as 1 ms later at 2 m/s) from the
/// previous solution alone.
#[divan::bench]
fn ik_from_neighbour(b: divan::Bencher) {
    let r = robot();
    let t = target(&r, &impact_state(&r));
    let o = IkOptions::default();
    let prev = r.impact(&t, IMPACT_TIME, None, &o).unwrap().state.q;
    let mut t2 = t;
    t2.position += t.velocity.normalize() * 0.002;
    b.bench(|| {
        black_box(
            r.impact_near(black_box(&t2), IMPACT_TIME + 0.001, &prev, &o)
                .unwrap(),
        )
    });
}

/// As `ik_from_neighbour` without the descent steps (`refine: 0`): the warm start alone.
#[divan::bench]
fn ik_from_neighbour_no_refine(b: divan::Bencher) {
    let r = robot();
    let t = target(&r, &impact_state(&r));
    let o = IkOptions {
        refine: 0,
        ..IkOptions::default()
    };
    let prev = r.impact(&t, IMPACT_TIME, None, &o).unwrap().state.q;
    let mut t2 = t;
    t2.position += t.velocity.normalize() * 0.002;
    b.bench(|| {
        black_box(
            r.impact_near(black_box(&t2), IMPACT_TIME + 0.001, &prev, &o)
                .unwrap(),
        )
    });
}

/// Cubics to the chosen impact state and the follow-through, with the closed-form limit
/// checks.
#[divan::bench]
fn stroke_with_checks(b: divan::Bencher) {
    let r = robot();
    let t = target(&r, &impact_state(&r));
    let s = r
        .impact(&t, IMPACT_TIME, None, &IkOptions::default())
        .unwrap()
        .state;
    b.bench(|| black_box(r.stroke(black_box(&s), IMPACT_TIME).unwrap()));
}

/// 0.5 s at 1 kHz (501 ticks) of a paddle motion the arm can follow (FK of a sinusoid),
/// the reference precomputed so only the tracker is timed.
#[divan::bench]
fn track_half_second_1khz(b: divan::Bencher) {
    let r = robot();
    let c = r.chain();
    let m = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let w = 2.0 * std::f64::consts::PI;
    let refs: Vec<PaddleReference> = (0..=500)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut q = *r.rest();
            let mut qd = JointVec::zeros(7);
            for i in 0..7 {
                q[i] += 0.2 * (w * t).sin();
                qd[i] = 0.2 * w * (w * t).cos();
            }
            let pose = c.fk(q.as_slice()).unwrap();
            let (v, om) = c.paddle_twist(q.as_slice(), qd.as_slice()).unwrap();
            let rot = Rotation3::from_matrix_unchecked(pose.tip.r * m);
            PaddleReference {
                position: pose.paddle_position,
                velocity: v,
                orientation: rot,
                angular_velocity: rot.transpose() * om,
            }
        })
        .collect();
    let o = TrackOptions::default();
    b.bench(|| {
        let mut sum = 0.0;
        let rep = r
            .track(
                0.0,
                0.5,
                |t| refs[((t * 1e3).round() as usize).min(500)],
                &o,
                |_, q, _| sum += q[0],
            )
            .unwrap();
        black_box((rep, sum))
    });
}

#[divan::bench]
fn control_one_allocation() -> Box<u64> {
    black_box(Box::new(black_box(7)))
}
