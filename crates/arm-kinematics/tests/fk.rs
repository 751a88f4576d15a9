//! Forward kinematics against closed forms (planar arm, gantry + spherical wrist) and an
//! independent Denavit–Hartenberg product (the Panda-like arm); the Jacobian against central
//! differences.

mod common;

use arm_kinematics::{JacobianPoint, JointKind};
use common::*;
use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3};

fn rot(axis: Vector3<f64>, a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), a).matrix()
}

#[test]
fn loads_the_moving_joints_in_chain_order() {
    let c = planar();
    let names: Vec<_> = c.joints().iter().map(|j| j.name().to_string()).collect();
    assert_eq!(names, ["j1", "j2", "j3"]);
    let g = gantry();
    let kinds: Vec<_> = g.joints().iter().map(|j| j.kind()).collect();
    assert_eq!(
        kinds,
        [
            JointKind::Prismatic,
            JointKind::Prismatic,
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Continuous
        ]
    );
    assert_eq!(g.joints()[4].lower(), f64::NEG_INFINITY);
    assert_eq!(g.joints()[1].upper(), 0.8);
    assert_eq!(g.joints()[2].velocity_limit(), 10.0);
    let p = panda();
    assert_eq!(p.dof(), 7);
    assert_eq!(p.joints()[3].upper(), -0.0698);
    assert_eq!(p.joints()[3].line(), 38);
}

#[test]
fn planar_arm_matches_its_closed_form() {
    let c = planar();
    let mut rng = Rng::new(1);
    for _ in 0..1000 {
        let q = rng.config(&c, 0.0);
        let (t1, t12, t123) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
        let tip = Vector3::new(
            L[0] * t1.cos() + L[1] * t12.cos() + L[2] * t123.cos(),
            L[0] * t1.sin() + L[1] * t12.sin() + L[2] * t123.sin(),
            0.1,
        );
        let dir = Vector3::new(t123.cos(), t123.sin(), 0.0);
        let pose = c.fk(q.as_slice()).unwrap();
        // Each term is rounded once per product: a few ulps of 1 m.
        assert!((pose.tip.p - tip).norm() < 1e-15 * 8.0);
        assert!((pose.paddle_position - (tip + PLANAR_PADDLE * dir)).norm() < 1e-14);
        assert!((pose.paddle_normal - dir).norm() < 1e-14);
        assert!((pose.tip.r - rot(Vector3::z(), t123)).norm() < 1e-14);
    }
}

#[test]
fn gantry_matches_its_closed_form() {
    let c = gantry();
    let (br, bp) = gantry_base();
    let mut rng = Rng::new(2);
    for _ in 0..1000 {
        let q = rng.config(&c, 0.0);
        let w = Vector3::new(GANTRY_X, q[0], GANTRY_Z0 + q[1]);
        let r = rot(Vector3::z(), q[2]) * rot(Vector3::y(), q[3]) * rot(Vector3::x(), q[4]);
        let paddle = w + r * Vector3::new(GANTRY_PADDLE, 0.0, 0.0);
        let pose = c.fk(q.as_slice()).unwrap();
        assert!((pose.tip.p - (bp + br * w)).norm() < 1e-14);
        assert!((pose.tip.r - br * r).norm() < 1e-14);
        assert!((pose.paddle_position - (bp + br * paddle)).norm() < 1e-14);
        assert!((pose.paddle_normal - br * r * Vector3::z()).norm() < 1e-14);
    }
}

/// Craig's modified DH link transform: RotX(α) TransX(a) RotZ(θ) TransZ(d).
fn dh(a: f64, alpha: f64, d: f64, theta: f64) -> Matrix4<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix4::new(
        ct,
        -st,
        0.0,
        a,
        st * ca,
        ct * ca,
        -sa,
        -d * sa,
        st * sa,
        ct * sa,
        ca,
        d * ca,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

#[test]
fn panda_matches_an_independent_dh_product() {
    use std::f64::consts::FRAC_PI_2 as H;
    // The published table (a_{i-1}, α_{i-1}, d_i), then the flange d = 0.107.
    let table = [
        (0.0, 0.0, 0.333),
        (0.0, -H, 0.0),
        (0.0, H, 0.316),
        (0.0825, H, 0.0),
        (-0.0825, -H, 0.384),
        (0.0, H, 0.0),
        (0.088, H, 0.0),
    ];
    let c = panda();
    let (br, bp) = panda_base();
    let mut base = Matrix4::identity();
    base.fixed_view_mut::<3, 3>(0, 0).copy_from(&br);
    base.fixed_view_mut::<3, 1>(0, 3).copy_from(&bp);
    let mut rng = Rng::new(3);
    for _ in 0..1000 {
        let q = rng.config(&c, 0.0);
        let mut t = base;
        for (i, &(a, al, d)) in table.iter().enumerate() {
            t *= dh(a, al, d, q[i]);
        }
        t *= dh(0.0, 0.0, 0.107, 0.0);
        let r: Matrix3<f64> = t.fixed_view::<3, 3>(0, 0).into();
        let p: Vector3<f64> = t.fixed_view::<3, 1>(0, 3).into();
        let pose = c.fk(q.as_slice()).unwrap();
        // Two products of 8 rotations of unit size: ~8 × 2 ulps per entry, and the
        // URDF writes cos(±π/2) as exactly 0 where the DH product has 6e-17.
        assert!(
            (pose.tip.r - r).norm() < 1e-14,
            "{}",
            (pose.tip.r - r).norm()
        );
        assert!((pose.tip.p - p).norm() < 1e-14);
        let paddle = p + r * Vector3::from(PANDA_PADDLE);
        assert!((pose.paddle_position - paddle).norm() < 1e-14);
        assert!((pose.paddle_normal - r * Vector3::x()).norm() < 1e-14);
    }
}

#[test]
fn panda_at_zero_is_the_published_home_geometry() {
    // At q = 0 the flange is at x = a₃ + a₄... : 0.0825 − 0.0825 + 0.088 = 0.088 m out,
    // z = 0.333 + 0.316 + 0.384 − 0.107 = 0.926 m up (in the base frame).
    let mut s = arm_kinematics::ChainSpec::new("panda_link0", "panda_link8");
    s.paddle_normal = Vector3::x();
    let c = arm_kinematics::Chain::from_urdf(PANDA, &s).unwrap();
    let pose = c.fk(&[0.0; 7]).unwrap();
    assert!((pose.tip.p - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-15 * 4.0);
}

#[test]
fn jacobians_match_central_differences() {
    let mut rng = Rng::new(4);
    for (chain, _) in [
        (planar(), "planar"),
        (gantry(), "gantry"),
        (panda(), "panda"),
    ] {
        for _ in 0..200 {
            let q = rng.config(&chain, 0.01);
            for point in [JacobianPoint::Tip, JacobianPoint::Paddle] {
                let jac = chain.jacobian(q.as_slice(), point).unwrap();
                // h = 1e-5: truncation h²/6 |f'''| ≲ 2e-11 (lengths ≲ 1 m), rounding
                // ε/h ≈ 2e-11; 1e-9 is twenty times their sum.
                let fd = fd_jacobian(&chain, q.as_slice(), point, 1e-5);
                for (i, col) in fd.iter().enumerate() {
                    for r in 0..6 {
                        assert!(
                            (jac[(r, i)] - col[r]).abs() < 1e-9,
                            "row {r} col {i}: {} vs {}",
                            jac[(r, i)],
                            col[r]
                        );
                    }
                }
                for i in chain.dof()..arm_kinematics::MAX_JOINTS {
                    assert!(jac.column(i).iter().all(|&x| x == 0.0));
                }
            }
        }
    }
}

#[test]
fn paddle_twist_is_the_jacobian_times_the_rates() {
    let c = panda();
    let mut rng = Rng::new(5);
    let q = rng.config(&c, 0.0);
    let qd = rng.velocity(&c, 1.0);
    let (v, w) = c.paddle_twist(q.as_slice(), qd.as_slice()).unwrap();
    // Central difference of the paddle position along q + t q̇.
    let h = 1e-6;
    let step = |s: f64| {
        let mut x = q;
        for i in 0..7 {
            x[i] += s * qd[i];
        }
        c.fk(x.as_slice()).unwrap()
    };
    let (a, b) = (step(h), step(-h));
    let fd = (a.paddle_position - b.paddle_position) / (2.0 * h);
    assert!((v - fd).norm() < 1e-8);
    let fdw = small_rotation(&(a.tip.r * b.tip.r.transpose())) / (2.0 * h);
    assert!((w - fdw).norm() < 1e-8);
}
