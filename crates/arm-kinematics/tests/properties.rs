//! Arbitrary input never panics: every public call returns `Ok` with finite numbers or a
//! typed error.

mod common;

use arm_kinematics::{
    Chain, ChainSpec, IkOptions, ImpactCost, ImpactTarget, JacobianPoint, JointState, JointStroke,
    JointVec, solve_impact, solve_impact_near,
};
use common::*;
use nalgebra::Vector3;
use proptest::prelude::*;

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0..3.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(0.0),
        1 => any::<f64>(),
    ]
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    #[test]
    fn fk_and_jacobian_never_panic(q in prop::collection::vec(any_f64(), 0..10)) {
        for chain in [planar(), gantry(), panda()] {
            if let Ok(p) = chain.fk(&q) {
                prop_assert!(p.paddle_position.iter().all(|x| x.is_finite()));
            }
            if let Ok(j) = chain.jacobian(&q, JacobianPoint::Paddle) {
                prop_assert!(j.iter().all(|x| x.is_finite()));
            }
        }
    }

    #[test]
    fn ik_never_panics(
        p in prop::collection::vec(any_f64(), 3),
        n in prop::collection::vec(any_f64(), 3),
        v in prop::collection::vec(any_f64(), 3),
        g in prop::collection::vec(any_f64(), 7),
        starts in 0usize..4,
    ) {
        let chain = panda();
        let t = ImpactTarget {
            position: Vector3::new(p[0], p[1], p[2]),
            normal: Vector3::new(n[0], n[1], n[2]),
            velocity: Vector3::new(v[0], v[1], v[2]),
        };
        let cost = ImpactCost::Rest {
            rest: chain.mid_range(),
            weights: arm_kinematics::cost_weights(&chain, 1.0).unwrap(),
        };
        let o = IkOptions { starts, ..IkOptions::default() };
        let guess = JointVec::from_slice(&g).unwrap();
        for s in [
            solve_impact(&chain, &t, &cost, &chain.mid_range(), Some(&guess), &o),
            solve_impact_near(&chain, &t, &cost, &guess, &o),
        ]
        .into_iter()
        .flatten()
        {
            prop_assert!(finite(s.state.q.as_slice()) && finite(s.state.qd.as_slice()));
            prop_assert!(s.cost.is_finite());
        }
    }

    #[test]
    fn strokes_never_panic(
        q0 in prop::collection::vec(any_f64(), 3),
        q1 in prop::collection::vec(any_f64(), 3),
        v1 in prop::collection::vec(any_f64(), 3),
        a in prop::collection::vec(any_f64(), 3),
        t in any_f64(),
    ) {
        let chain = planar();
        let st = |q: &[f64], v: &[f64]| JointState {
            q: JointVec::from_slice(q).unwrap(),
            qd: JointVec::from_slice(v).unwrap(),
        };
        let acc = JointVec::from_slice(&a).unwrap();
        let w = arm_kinematics::cost_weights(&chain, 1.0).unwrap();
        if let Ok(s) = JointStroke::plan(&chain, &acc, &w, &st(&q0, &[0.0; 3]), &st(&q1, &v1), t) {
            let (q, qd, qdd) = s.sample(0.5 * s.end_time());
            prop_assert!(finite(q.as_slice()) && finite(qd.as_slice()) && finite(qdd.as_slice()));
            prop_assert!(s.stroke_cost.is_finite() && s.follow_cost.is_finite());
        }
    }

    #[test]
    fn tracking_and_robots_never_panic(
        gains in prop::collection::vec(any_f64(), 6),
        t1 in any_f64(),
        q in prop::collection::vec(any_f64(), 5),
        p in prop::collection::vec(any_f64(), 3),
    ) {
        let chain = gantry();
        let acc = [20.0, 20.0, 50.0, 50.0, 50.0];
        let _ = arm_kinematics::Robot::new(chain.clone(), &acc, &q, &q, &q, gains[0]);
        let rest = JointVec::from_slice(&[0.0, 0.4, 0.0, 0.5, 0.0]).unwrap();
        let o = arm_kinematics::TrackOptions {
            rate: gains[0].abs() * 1000.0,
            damping: gains[1].abs().min(1.0),
            position_gain: gains[2],
            normal_gain: gains[3],
            rest_gain: gains[4],
            limit_gain: gains[5],
        };
        let reference = |_t: f64| arm_kinematics::PaddleReference {
            position: Vector3::new(p[0], p[1], p[2]),
            velocity: Vector3::new(p[2], p[0], p[1]),
            orientation: nalgebra::Rotation3::identity(),
            angular_velocity: Vector3::new(p[1], p[2], p[0]),
        };
        let q0 = JointVec::from_slice(&q).unwrap();
        let acc = JointVec::from_slice(&acc).unwrap();
        if let Ok(r) = arm_kinematics::track(
            &chain, &acc, &rest, &q0, 0.0, t1.clamp(-1.0, 0.2), reference, &o, |_, _, _| {},
        ) {
            prop_assert!(r.max_position_error.is_finite() && r.max_normal_error.is_finite());
            prop_assert!(finite(r.q.as_slice()) && finite(r.qd.as_slice()));
        }
    }

    #[test]
    fn urdf_loading_never_panics(cut in 0usize..3000, junk in "[<>/=\" a-z0-9.-]{0,40}") {
        // Truncated and corrupted fixtures.
        for text in [PLANAR3, GANTRY, PANDA] {
            let cut = cut.min(text.len());
            let mut t = text.chars().take(cut).collect::<String>();
            t.push_str(&junk);
            let _ = Chain::from_urdf(&t, &ChainSpec::new("base", "tip"));
            let mut u = text.to_string();
            u.insert_str(text.char_indices().nth(cut).map_or(text.len(), |c| c.0), &junk);
            let _ = Chain::from_urdf(&u, &ChainSpec::new("panda_link0", "panda_link8"));
        }
    }
}
