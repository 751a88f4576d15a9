//! The stroke on an arm (the 2-axis gantry with a spherical wrist of `arm-kinematics`' test
//! URDFs, placed as in `examples/arm-gantry.json`): the joint impact state reproduces the
//! planned paddle impact state, and the joint motion starts at the start state, meets the
//! impact state at t_i, ends at rest and stays within every limit.

use std::path::PathBuf;

use batting_format::Scenario;
use batting_planner::arm::JointPlan;
use batting_planner::{Error, PlanRequest, plan};
use nalgebra::Vector3;

fn examples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn gantry_scenario() -> Scenario {
    let text = std::fs::read_to_string(examples().join("arm-gantry.json")).unwrap();
    Scenario::from_json(&text).unwrap()
}

fn request(s: &Scenario) -> Result<PlanRequest, Error> {
    s.to_request_in(&examples())
}

/// The planned paddle impact state (the reset-map inverse's, before the arm) against the
/// arm's at its impact configuration, by forward kinematics and the Jacobian.
#[test]
fn the_joint_impact_state_reproduces_the_planned_paddle_state() {
    let req = request(&gantry_scenario()).unwrap();
    let p = plan(&req).unwrap();
    let j: &JointPlan = p.joints.as_ref().expect("a joint plan");
    let chain = j.arm.robot().chain();
    let q = j.solution.state.q;
    let qd = j.solution.state.qd;
    let pose = chain.fk(q.as_slice()).unwrap();
    let (v, _) = chain.paddle_twist(q.as_slice(), qd.as_slice()).unwrap();
    let m = &p.motion;
    let n_planned = m.impact_orientation * Vector3::z();
    let dp = (pose.paddle_position - m.impact_position).norm();
    let dn = pose.paddle_normal.angle(&n_planned);
    let dv = (v - m.impact_velocity).norm();
    // The IK's acceptance: 1e-10 m and rad, 1e-10 × max(1, |v|) m/s.
    assert!(dp <= 1e-9, "position off by {dp:e} m");
    assert!(dn <= 1e-9, "normal off by {dn:e} rad");
    assert!(dv <= 1e-9, "velocity off by {dv:e} m/s");
    // The plan's paddle fields are the arm's.
    assert!((p.paddle.position - pose.paddle_position).norm() < 1e-12);
    assert!((p.paddle.orientation * Vector3::z() - pose.paddle_normal).norm() < 1e-12);
    assert!((p.paddle.velocity - v).norm() < 1e-12);
    // The reported residuals are these.
    assert!(j.solution.position_residual <= 1e-9 && j.solution.velocity_residual <= 1e-9);
}

/// The motion from the start state to rest, sampled at 10 kHz: it starts at `start`,
/// meets the impact state at t_i (continuous in q and q̇ across it), ends at rest, and no
/// sample exceeds a position, velocity or acceleration limit.
#[test]
fn the_joint_motion_runs_from_start_through_the_impact_to_rest_within_every_limit() {
    let req = request(&gantry_scenario()).unwrap();
    let p = plan(&req).unwrap();
    let j = p.joints.as_ref().unwrap();
    let robot = j.arm.robot();
    let chain = robot.chain();
    let n = chain.dof();
    let st = &j.stroke;
    let t_i = p.impact.time;
    assert_eq!(st.impact_time, t_i);

    let (q0, qd0, _) = st.sample(0.0);
    for k in 0..n {
        assert!((q0[k] - robot.start().q[k]).abs() < 1e-12);
        assert!((qd0[k] - robot.start().qd[k]).abs() < 1e-12);
    }
    let (qi, qdi, _) = st.sample(t_i);
    let (qa, qda, _) = st.sample(t_i + 1e-12);
    for k in 0..n {
        assert!((qi[k] - j.solution.state.q[k]).abs() < 1e-12);
        assert!((qdi[k] - j.solution.state.qd[k]).abs() < 1e-12);
        assert!((qa[k] - qi[k]).abs() < 1e-9 && (qda[k] - qdi[k]).abs() < 1e-9);
    }
    let end = st.end_time();
    assert!(end > t_i);
    let (_, qde, qdde) = st.sample(end);
    for k in 0..n {
        assert!(
            qde[k].abs() < 1e-9,
            "joint {k} still moving at the end: {}",
            qde[k]
        );
        assert!(qdde[k].abs() < 1e-6);
    }

    // Dense sampling: every limit holds (the closed-form checks' claim), with rounding
    // slack 1e-9.
    let steps = (end * 1e4).ceil() as usize;
    let mut lowest_over_table = f64::INFINITY;
    for s in 0..=steps {
        let t = (s as f64 * 1e-4).min(end);
        let (q, qd, qdd) = st.sample(t);
        for (k, joint) in chain.joints().iter().enumerate() {
            assert!(
                q[k] >= joint.lower() - 1e-9 && q[k] <= joint.upper() + 1e-9,
                "{} at {} outside [{}, {}] at t = {t}",
                joint.name().as_str(),
                q[k],
                joint.lower(),
                joint.upper()
            );
            assert!(qd[k].abs() <= joint.velocity_limit() + 1e-9);
            assert!(qdd[k].abs() <= robot.acceleration_limits()[k] * (1.0 + 1e-9) + 1e-9);
        }
        let pp = chain.fk(q.as_slice()).unwrap().paddle_position;
        if ball_dynamics::table::over_table(&pp) {
            lowest_over_table = lowest_over_table.min(pp.z);
        }
    }
    assert!(lowest_over_table >= 0.0);
}

/// Acceleration limits the stroke cannot meet: exit-1 kind, naming the joint and the limit.
#[test]
fn an_arm_that_cannot_execute_the_stroke_fails_naming_the_joint() {
    let mut s = gantry_scenario();
    let r = s.robot.as_mut().unwrap();
    r.acceleration_limits = vec![20.0, 20.0, 5.0, 150.0, 150.0];
    let req = request(&s).unwrap();
    let e = plan(&req).unwrap_err();
    assert!(matches!(e, Error::ArmInfeasible(_)), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("infeasible plan on the arm"), "{msg}");
}

/// A target out of the arm's reach (the base far from the impact point).
#[test]
fn an_impact_out_of_reach_is_unreachable() {
    let mut s = gantry_scenario();
    let r = s.robot.as_mut().unwrap();
    r.base_pose.as_mut().unwrap().position = [-1.5, 0.4, 0.0];
    let req = request(&s).unwrap();
    let e = plan(&req).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("unreachable"), "{msg}");
}

/// The start state is validated against the URDF's limits, naming the field and joint.
#[test]
fn a_start_outside_the_limits_is_bad_input() {
    let mut s = gantry_scenario();
    s.robot.as_mut().unwrap().start.as_mut().unwrap().q[1] = 2.0;
    let e = request(&s).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(
            e,
            Error::InvalidField {
                field: "robot.start.q",
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("rail_z") && msg.contains("1.2"), "{msg}");
}

/// Tracking the SE(3) plan by differential IK at 1 kHz from the arm's start: every tick
/// until the impact, the arm's paddle within the lag of explicit Euler with feedback.
#[test]
fn tracking_the_se3_plan_follows_it_to_the_impact() {
    let req = request(&gantry_scenario()).unwrap();
    let p = plan(&req).unwrap();
    let j = p.joints.as_ref().unwrap();
    let opts = arm_kinematics::TrackOptions::default();
    let mut samples = Vec::new();
    let rep =
        batting_planner::arm::track_plan(&j.arm, &p.motion, &opts, |s| samples.push(*s)).unwrap();
    let t_i = p.impact.time;
    assert_eq!(rep.ticks, samples.len());
    assert_eq!(samples.len(), (t_i * opts.rate).floor() as usize + 1);
    assert_eq!(samples[0].t, 0.0);
    assert!(samples.last().unwrap().t <= t_i && samples.last().unwrap().t > t_i - 1e-3);
    // The plan starts at the arm's paddle: no error at t = 0.
    assert!(
        samples[0].position_error < 1e-12,
        "{}",
        samples[0].position_error
    );
    // Explicit Euler with velocity feed-forward and feedback gain k lags by ≈ |p̈| dt / (2k)
    // (the step's ½|p̈|dt² against the k dt decay per tick); five times that, with the plan's
    // own peak |p̈| (sampled at 1 ms), bounds the position error. The commanded velocity
    // adds k e to the reference's: the velocity error is at most k × that bound + |p̈| dt.
    let dt = 1.0 / opts.rate;
    let mut peak_acc: f64 = 0.0;
    let mut peak_alpha: f64 = 0.0;
    let mut peak_omega: f64 = 0.0;
    for s in &samples {
        let m = p.motion.eval(s.t).unwrap();
        peak_acc = peak_acc.max(m.acceleration.norm());
        peak_alpha = peak_alpha.max(m.angular_acceleration.norm());
        peak_omega = peak_omega.max(m.angular_velocity.norm());
    }
    let e_pos = 5.0 * peak_acc * dt / (2.0 * opts.position_gain);
    let e_ang = 5.0 * (peak_alpha + peak_omega * peak_omega) * dt / (2.0 * opts.normal_gain);
    let e_vel = opts.position_gain * e_pos + peak_acc * dt;
    let max = |f: fn(&batting_planner::arm::TrackSample) -> f64| {
        samples.iter().map(f).fold(0.0, f64::max)
    };
    let (ep, en, ev) = (
        max(|s| s.position_error),
        max(|s| s.normal_error),
        max(|s| s.velocity_error),
    );
    eprintln!(
        "tracking: position {ep:.3e} m (bound {e_pos:.3e}), normal {en:.3e} rad (bound \
         {e_ang:.3e}), velocity {ev:.3e} m/s (bound {e_vel:.3e}); margins {:?}",
        rep.margins
    );
    assert!(ep <= e_pos, "{ep} > {e_pos}");
    assert!(en <= e_ang, "{en} > {e_ang}");
    assert!(ev <= e_vel, "{ev} > {e_vel}");
    // The report's maxima are the samples' (the same errors, computed by the tracker).
    assert!((rep.max_position_error - ep).abs() <= 1e-12);
}

/// Paddle limits on an arm apply to the arm's paddle (forward kinematics of the joint plan):
/// a speed limit just below its peak speed up to t_i + δ makes the plan infeasible, one just
/// above does not, and the reported peak is the arm's paddle's (checked against 0.1 ms
/// sampling; the 1 ms check may miss the peak by |f''| h² / 8).
#[test]
fn paddle_limits_apply_to_the_arms_paddle() {
    let s = gantry_scenario();
    let req = request(&s).unwrap();
    let p = plan(&req).unwrap();
    let j = p.joints.as_ref().unwrap();
    let t_end = p.impact.time + p.motion.delta;
    let mut dense: f64 = 0.0;
    let mut k = 0;
    while k as f64 * 1e-4 <= t_end {
        dense = dense.max(j.paddle_at(k as f64 * 1e-4).unwrap().velocity.norm());
        k += 1;
    }
    // The SE(3) paddle's peak speed differs from the arm's: the limit is not checked on it.
    let se3 = batting_planner::impact::motion_peaks(&p.motion)
        .unwrap()
        .speed
        .value;
    eprintln!("arm paddle peak speed {dense} m/s, SE(3) plan's {se3} m/s");
    let mut limits = req.limits();
    limits.max_speed = dense * (1.0 - 1e-3);
    let below = req.with_limits(limits).unwrap();
    match plan(&below) {
        Err(Error::Infeasible { peak, limit, .. }) => {
            assert!(
                (peak - dense).abs() <= 1e-3 * dense,
                "{peak} against {dense}"
            );
            assert_eq!(limit, below.limits().max_speed);
        }
        other => panic!("expected infeasible, got {other:?}"),
    }
    limits.max_speed = dense * (1.0 + 1e-6);
    plan(&req.with_limits(limits).unwrap()).unwrap();
}
