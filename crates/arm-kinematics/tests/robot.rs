//! `Robot`: validation of what URDF lacks (acceleration limits, rest, start), and the
//! calls a planner makes, end to end on the gantry with its prismatic weights.

mod common;

use arm_kinematics::{ArmError, IkOptions, ImpactTarget, JointState, JointVec, Robot};
use common::*;

const ACC: [f64; 5] = [20.0, 20.0, 50.0, 50.0, 50.0];
const REST: [f64; 5] = [0.0, 0.4, 0.0, 0.5, 0.0];

#[test]
fn robot_inputs_are_validated_with_their_field_and_joint() {
    let g = gantry();
    let z = [0.0; 5];
    assert!(Robot::new(g.clone(), &ACC, &REST, &REST, &z, 1.0).is_ok());
    assert!(matches!(
        Robot::new(g.clone(), &ACC[..4], &REST, &REST, &z, 1.0),
        Err(ArmError::BadInput {
            field: "acceleration_limits",
            ..
        })
    ));
    assert!(matches!(
        Robot::new(
            g.clone(),
            &[20.0, 20.0, -1.0, 50.0, 50.0],
            &REST,
            &REST,
            &z,
            1.0
        ),
        Err(ArmError::BadInput {
            field: "acceleration_limits",
            ..
        })
    ));
    // rail_z's range is [0, 0.8] m.
    match Robot::new(g.clone(), &ACC, &[0.0, 0.9, 0.0, 0.5, 0.0], &REST, &z, 1.0) {
        Err(ArmError::JointLimit { joint, excess }) => {
            assert_eq!(joint.as_str(), "rail_z");
            assert!((excess - 0.1).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    match Robot::new(
        g.clone(),
        &ACC,
        &REST,
        &REST,
        &[0.0, 0.0, 12.0, 0.0, 0.0],
        1.0,
    ) {
        Err(ArmError::VelocityLimit { joint, excess }) => {
            assert_eq!(joint.as_str(), "wrist_z");
            assert!((excess - 2.0).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        Robot::new(
            g.clone(),
            &ACC,
            &REST,
            &[f64::NAN, 0.4, 0.0, 0.5, 0.0],
            &z,
            1.0
        ),
        Err(ArmError::BadInput { field: "q", .. })
    ));
    assert!(Robot::new(g, &ACC, &REST, &REST, &z, f64::NAN).is_err());
}

#[test]
fn gantry_robot_plans_an_impact_stroke_and_tracks_rest() {
    let r = Robot::new(gantry(), &ACC, &REST, &REST, &[0.0; 5], 1.0).unwrap();
    let c = r.chain();
    // The impact state of a configuration near rest, moving.
    let q = JointVec::from_slice(&[0.2, 0.5, 0.3, 0.6, -0.2]).unwrap();
    let qd = JointVec::from_slice(&[0.8, 0.3, 2.0, -1.0, 1.5]).unwrap();
    let pose = c.fk(q.as_slice()).unwrap();
    let (v, _) = c.paddle_twist(q.as_slice(), qd.as_slice()).unwrap();
    let t = ImpactTarget {
        position: pose.paddle_position,
        normal: pose.paddle_normal,
        velocity: v,
    };
    let s = r.impact(&t, 0.5, None, &IkOptions::default()).unwrap();
    let (p, n, vr) = arm_kinematics::impact_residuals(c, &t, &s.state).unwrap();
    assert!(
        p <= 1e-10 && n <= 1e-10 && vr <= 1e-10,
        "{p:e} {n:e} {vr:e}"
    );
    let stroke = r.stroke(&s.state, 0.5).unwrap();
    assert_eq!(Some(stroke), s.stroke);
    // A replan from the commanded state at 0.25 s.
    let (q1, qd1, _) = stroke.sample(0.25);
    let r2 = r.with_start(&JointState { q: q1, qd: qd1 }).unwrap();
    let s2 = r2
        .impact_near(&t, 0.25, &s.state.q, &IkOptions::default())
        .unwrap();
    let (p, n, vr) = arm_kinematics::impact_residuals(c, &t, &s2.state).unwrap();
    assert!(p <= 1e-10 && n <= 1e-10 && vr <= 1e-10);
}
