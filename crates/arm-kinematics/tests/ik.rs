//! Impact IK: residuals on targets made by forward kinematics of random configurations,
//! the cost choice, and the typed failures.

mod common;

use arm_kinematics::{
    ArmError, Chain, ChainSpec, IkOptions, ImpactCost, ImpactTarget, JacobianPoint, JointState,
    JointVec, Robot, impact_residuals, solve_impact, solve_impact_near,
};
use common::*;
use nalgebra::Vector3;

/// The target the arm meets at `(q, q̇)`.
fn target_of(chain: &Chain, q: &JointVec, qd: &JointVec) -> ImpactTarget {
    let pose = chain.fk(q.as_slice()).unwrap();
    let (v, _) = chain.paddle_twist(q.as_slice(), qd.as_slice()).unwrap();
    ImpactTarget {
        position: pose.paddle_position,
        normal: pose.paddle_normal,
        velocity: v,
    }
}

fn rest_cost(chain: &Chain) -> ImpactCost {
    ImpactCost::Rest {
        rest: chain.mid_range(),
        weights: arm_kinematics::cost_weights(chain, 1.0).unwrap(),
    }
}

fn within_limits(chain: &Chain, s: &JointState) {
    chain.check_positions(s.q.as_slice()).unwrap();
    chain.check_velocities(s.qd.as_slice()).unwrap();
}

/// Targets reached by a random configuration at 30% of the velocity limits: every
/// solution meets the target to 1e-10 (position m, normal rad, velocity m/s) and lies
/// within the limits; the success rate is stated per arm.
fn residuals_on_reachable_targets(chain: &Chain, trials: usize, seed: u64, min_success: f64) {
    let mut rng = Rng::new(seed);
    let cost = rest_cost(chain);
    let opts = IkOptions::default();
    let mut ok = 0;
    for _ in 0..trials {
        let q = rng.config(chain, 0.05);
        let qd = rng.velocity(chain, 0.3);
        let t = target_of(chain, &q, &qd);
        match solve_impact(chain, &t, &cost, &chain.mid_range(), None, &opts) {
            Ok(s) => {
                ok += 1;
                let (p, n, v) = impact_residuals(chain, &t, &s.state).unwrap();
                assert!(p <= 1e-10 && n <= 1e-10 && v <= 1e-10, "{p:e} {n:e} {v:e}");
                assert!(s.position_residual <= 1e-10 && s.normal_residual <= 1e-10);
                within_limits(chain, &s.state);
                assert!(s.feasible_starts >= 1 && s.converged_starts >= s.feasible_starts);
            }
            Err(e) => eprintln!("miss: {e}"),
        }
    }
    let rate = ok as f64 / trials as f64;
    eprintln!("success {ok}/{trials}");
    assert!(rate >= min_success, "success rate {rate}");
}

#[test]
fn planar_arm_meets_reachable_targets() {
    residuals_on_reachable_targets(&planar(), 200, 11, 1.0);
}

#[test]
fn gantry_meets_reachable_targets() {
    residuals_on_reachable_targets(&gantry(), 200, 12, 0.97);
}

#[test]
fn panda_meets_reachable_targets() {
    residuals_on_reachable_targets(&panda(), 200, 13, 0.97);
}

fn panda_robot() -> Robot {
    let c = panda();
    let rest = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];
    Robot::new(c, &PANDA_ACC, &rest, &rest, &[0.0; 7], 1.0).unwrap()
}

#[test]
fn stroke_cost_chooses_a_checked_stroke_that_meets_the_impact() {
    let robot = panda_robot();
    let c = robot.chain();
    // The impact state of a configuration 0.3 rad from rest in every joint, at 40% of
    // the velocity limits.
    let mut q = *robot.rest();
    let mut qd = JointVec::zeros(7);
    for i in 0..7 {
        q[i] += if i % 2 == 0 { 0.3 } else { -0.3 };
        qd[i] = 0.4 * c.joints()[i].velocity_limit() * if i < 4 { 1.0 } else { -1.0 };
    }
    let t = target_of(c, &q, &qd);
    let ti = 0.6;
    let s = robot.impact(&t, ti, None, &IkOptions::default()).unwrap();
    eprintln!(
        "starts: {} reached the pose, {} feasible of 33",
        s.converged_starts, s.feasible_starts
    );
    assert!(s.feasible_starts >= 1 && s.converged_starts <= 33);
    let (p, n, v) = impact_residuals(c, &t, &s.state).unwrap();
    assert!(p <= 1e-10 && n <= 1e-10 && v <= 1e-10, "{p:e} {n:e} {v:e}");
    let stroke = s.stroke.expect("a stroke cost gives the stroke");
    assert!(stroke.margins.position.margin >= 0.0);
    assert!(stroke.margins.velocity.margin >= 0.0);
    assert!(stroke.margins.acceleration.margin >= 0.0);
    // The stroke starts at the start state and meets the impact state at t_i.
    let (q0, qd0, _) = stroke.sample(0.0);
    let (qi, qdi, _) = stroke.sample(ti);
    let (qe, qde, _) = stroke.sample(stroke.end_time() + 1.0);
    for i in 0..7 {
        assert!((q0[i] - robot.start().q[i]).abs() < 1e-12 && qd0[i].abs() < 1e-12);
        assert!((qi[i] - s.state.q[i]).abs() < 1e-12);
        assert!((qdi[i] - s.state.qd[i]).abs() < 1e-12);
        assert!(qde[i] == 0.0 && qe[i].is_finite());
    }
    // The reported cost is the stroke's ∫|q̈|².
    assert!((s.cost - stroke.stroke_cost).abs() <= 1e-9 * s.cost);
    // The descent over the free roll and null space only lowers the cost.
    let raw = robot
        .impact(
            &t,
            ti,
            None,
            &IkOptions {
                refine: 0,
                ..IkOptions::default()
            },
        )
        .unwrap();
    eprintln!(
        "cost: best start {:.6}, after descent {:.6}",
        raw.cost, s.cost
    );
    assert!(s.cost <= raw.cost);
    // Starting again from that solution can only find the same cost or less.
    let again = robot
        .impact(&t, ti, Some(&s.state.q), &IkOptions::default())
        .unwrap();
    assert!(again.cost <= s.cost * (1.0 + 1e-12));
    // From a neighbouring solution alone: a target 1 cm away.
    let mut t2 = t;
    t2.position.x += 0.01;
    let near = robot
        .impact_near(&t2, ti, &s.state.q, &IkOptions::default())
        .unwrap();
    let (p, n, v) = impact_residuals(c, &t2, &near.state).unwrap();
    assert!(p <= 1e-10 && n <= 1e-10 && v <= 1e-10);
}

#[test]
fn far_targets_are_unreachable_with_the_closest_distance() {
    let c = planar();
    let t = ImpactTarget {
        position: Vector3::new(2.0, 0.0, 0.1),
        normal: Vector3::x(),
        velocity: Vector3::zeros(),
    };
    match solve_impact(
        &c,
        &t,
        &rest_cost(&c),
        &c.mid_range(),
        None,
        &IkOptions::default(),
    ) {
        // Stretched along x: the paddle reaches 0.4 + 0.3 + 0.2 + 0.05 = 0.95 m.
        Err(ArmError::Unreachable {
            distance,
            normal_angle,
        }) => {
            assert!((distance - 1.05).abs() < 1e-6, "{distance}");
            assert!(normal_angle < 1e-6);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn targets_beyond_a_joint_limit_name_the_joint_and_the_excess() {
    let text = PLANAR3.replacen(
        r#"<limit lower="-2.9" upper="2.9" velocity="3" effort="10"/>
  </joint>
  <joint name="sensor_mount""#,
        r#"<limit lower="-0.2" upper="0.2" velocity="3" effort="10"/>
  </joint>
  <joint name="sensor_mount""#,
        1,
    );
    assert_ne!(text, PLANAR3);
    let mut s = ChainSpec::new("base", "tip");
    s.paddle_centre = Vector3::new(PLANAR_PADDLE, 0.0, 0.0);
    s.paddle_normal = Vector3::x();
    let tight = Chain::from_urdf(&text, &s).unwrap();
    // The target of q = (0.3, 1.0, −0.5) on the unrestricted arm: its two solutions have
    // q₂ = ±1.0, both 0.8 beyond j2's limit of 0.2.
    let free = planar();
    let q = JointVec::from_slice(&[0.3, 1.0, -0.5]).unwrap();
    let t = target_of(&free, &q, &JointVec::zeros(3));
    match solve_impact(
        &tight,
        &t,
        &rest_cost(&tight),
        &tight.mid_range(),
        None,
        &IkOptions::default(),
    ) {
        Err(ArmError::JointLimit { joint, excess }) => {
            assert_eq!(joint.as_str(), "j2");
            assert!((excess - 0.8).abs() < 1e-8, "{excess}");
            let msg = ArmError::JointLimit { joint, excess }.to_string();
            assert!(
                msg.starts_with("joint j2: position limit exceeded by 0.8"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn too_fast_a_target_names_a_velocity_limit() {
    let c = planar();
    let q = JointVec::from_slice(&[0.3, 1.0, -0.5]).unwrap();
    let mut t = target_of(&c, &q, &JointVec::zeros(3));
    t.velocity = Vector3::new(0.0, 50.0, 0.0);
    match solve_impact(
        &c,
        &t,
        &rest_cost(&c),
        &c.mid_range(),
        None,
        &IkOptions::default(),
    ) {
        Err(e @ ArmError::VelocityLimit { joint, excess }) => {
            assert!(excess > 0.0);
            assert!(
                e.to_string()
                    .starts_with(&format!("joint {joint}: velocity limit exceeded by"))
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_velocity_outside_the_jacobians_range_is_singular() {
    let c = planar();
    // Stretched: the only configuration that puts the paddle 0.95 m out with its normal
    // along the arm. A radial velocity is not in the range of J_v there.
    let q = JointVec::from_slice(&[0.3, 0.0, 0.0]).unwrap();
    let mut t = target_of(&c, &q, &JointVec::zeros(3));
    t.velocity = Vector3::new(0.3f64.cos(), 0.3f64.sin(), 0.0);
    match solve_impact(
        &c,
        &t,
        &rest_cost(&c),
        &c.mid_range(),
        None,
        &IkOptions::default(),
    ) {
        Err(ArmError::Singular {
            manipulability,
            velocity_residual,
        }) => {
            assert!(manipulability < 1e-6);
            assert!(
                (velocity_residual - 1.0).abs() < 1e-3,
                "{velocity_residual}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_targets_and_options_are_typed_errors() {
    let c = planar();
    let good = target_of(&c, &c.mid_range(), &JointVec::zeros(3));
    let cost = rest_cost(&c);
    let rest = c.mid_range();
    let o = IkOptions::default();
    let mut t = good;
    t.position.x = f64::NAN;
    assert!(matches!(
        solve_impact(&c, &t, &cost, &rest, None, &o),
        Err(ArmError::BadInput {
            field: "target.position",
            ..
        })
    ));
    let mut t = good;
    t.normal = Vector3::zeros();
    assert!(matches!(
        solve_impact(&c, &t, &cost, &rest, None, &o),
        Err(ArmError::BadInput {
            field: "target.normal",
            ..
        })
    ));
    let mut big = o;
    big.starts = 1_000_000;
    assert!(matches!(
        solve_impact(&c, &good, &cost, &rest, None, &big),
        Err(ArmError::BadInput {
            field: "starts",
            ..
        })
    ));
    let short = JointVec::from_slice(&[0.0, 0.0]).unwrap();
    assert!(matches!(
        solve_impact(&c, &good, &cost, &rest, Some(&short), &o),
        Err(ArmError::BadInput {
            field: "previous",
            ..
        })
    ));
    assert!(matches!(
        solve_impact_near(&c, &good, &cost, &short, &o),
        Err(ArmError::BadInput { field: "guess", .. })
    ));
    let _ = c.jacobian(&[0.0; 3], JacobianPoint::Tip).unwrap();
}

#[test]
fn panda_strokes_from_rest_to_random_nearby_impacts() {
    // Impact states within ±0.5 rad of rest at up to 40% of the velocity limits, reached
    // in 0.6 s from rest: every plan found meets its target to 1e-10 and passes every
    // limit; the fraction found is printed (limits make some infeasible).
    let robot = panda_robot();
    let c = robot.chain();
    let mut rng = Rng::new(31);
    let (mut ok, n) = (0, 100);
    let mut reasons = std::collections::BTreeMap::new();
    for _ in 0..n {
        let mut q = *robot.rest();
        for (i, j) in c.joints().iter().enumerate() {
            q[i] = (q[i] + rng.uniform(-0.5, 0.5)).clamp(j.lower(), j.upper());
        }
        let qd = rng.velocity(c, 0.4);
        let t = target_of(c, &q, &qd);
        match robot.impact(&t, 0.6, None, &IkOptions::default()) {
            Ok(s) => {
                ok += 1;
                let (p, nr, v) = impact_residuals(c, &t, &s.state).unwrap();
                assert!(p <= 1e-10 && nr <= 1e-10 && v <= 1e-10);
                let stroke = robot.stroke(&s.state, 0.6).unwrap();
                assert!((stroke.stroke_cost - s.cost).abs() <= 1e-9 * s.cost);
            }
            Err(e) => {
                let kind = format!("{e:?}");
                *reasons
                    .entry(kind.split([' ', '{']).next().unwrap_or("").to_string())
                    .or_insert(0) += 1;
            }
        }
    }
    eprintln!("found {ok}/{n}; failures by kind: {reasons:?}");
    assert!(ok >= n / 2, "{ok}/{n}");
}
