//! The request's one checked constructor: every value is checked where a request is made
//! (whoever makes it), the errors name the scenario's field, and the `with_*` methods keep
//! the checks.

use ball_dynamics::BallState;
use batting_planner::impact::{ImpactSelection, PaddleLimits};
use batting_planner::limits::{HORIZON, MAX_SPEED};
use batting_planner::request::{BallSource, PlanRequestParts, SpinAfter, TrackSigmas};
use batting_planner::{Error, PlanRequest};
use nalgebra::Vector3;

/// The paper's Sec. 6.1 ball, struck at t_i = 0.5 s, returned to (2.5, 0.3, 0.02) m in 0.6 s.
fn parts() -> PlanRequestParts {
    PlanRequestParts::new(
        BallSource::State(BallState::new(
            Vector3::new(2.5, 0.5, 0.3),
            Vector3::new(-5.0, 0.0, 0.5),
            Vector3::new(0.0, 10.0, 0.0),
        )),
        ImpactSelection::Time,
        0.5,
        Vector3::new(2.5, 0.3, 0.02),
        0.6,
    )
}

fn field_of(r: Result<PlanRequest, Error>) -> &'static str {
    match r {
        Err(Error::InvalidField { field, .. }) => field,
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn the_defaults_are_accepted_and_read_back() {
    let req = PlanRequest::new(parts()).unwrap();
    assert_eq!(req.flight_time(), 0.6);
    assert_eq!(req.impact_time(), 0.5);
    assert_eq!(req.spin_after(), SpinAfter { y: 0.0, z: 0.0 });
    assert_eq!(req.paddle(), batting_planner::request::PaddleStart::paper());
    assert!(req.robot().is_none());
    // A round trip through the parts is the same request.
    assert_eq!(PlanRequest::new(req.clone().into_parts()).unwrap(), req);
}

#[test]
fn every_value_is_checked_and_the_error_names_the_field() {
    let bad = |f: fn(&mut PlanRequestParts)| {
        let mut p = parts();
        f(&mut p);
        field_of(PlanRequest::new(p))
    };
    // The flight time beyond the return horizon (a batch once accepted 10 s).
    assert_eq!(bad(|p| p.flight_time = 10.0), "target.flight_time");
    assert_eq!(
        bad(|p| p.flight_time = HORIZON + 1e-9),
        "target.flight_time"
    );
    assert_eq!(bad(|p| p.flight_time = 0.0), "target.flight_time");
    assert_eq!(bad(|p| p.flight_time = f64::NAN), "target.flight_time");
    assert_eq!(bad(|p| p.impact_time = 0.02), "impact.time");
    assert_eq!(bad(|p| p.target.x = f64::INFINITY), "target.position");
    assert_eq!(bad(|p| p.spin_after.z = f64::NAN), "target.spin.z");
    assert_eq!(bad(|p| p.params.ball.m = -1.0), "parameters.m");
    assert_eq!(bad(|p| p.params.paddle.e_r = 1.5), "parameters.e_r");
    assert_eq!(bad(|p| p.params.epsilon = 0.0), "parameters.epsilon");
    assert_eq!(
        bad(|p| p.ball = BallSource::State(BallState::new(
            Vector3::zeros(),
            Vector3::new(MAX_SPEED + 1.0, 0.0, 0.0),
            Vector3::zeros(),
        ))),
        "ball.velocity"
    );
    assert_eq!(
        bad(|p| p.impact = ImpactSelection::Plane {
            x: f64::NAN,
            z_min: 0.0
        }),
        "impact.plane_x"
    );
    assert_eq!(
        bad(|p| p.limits = PaddleLimits {
            max_speed: -1.0,
            ..PaddleLimits::unlimited()
        }),
        "paddle_limits.max_speed"
    );
    let mut paddle = batting_planner::request::PaddleStart::paper();
    paddle.velocity.y = f64::NAN;
    let mut p = parts();
    p.paddle = Some(paddle);
    assert_eq!(field_of(PlanRequest::new(p)), "paddle.velocity");
}

#[test]
fn a_track_is_ordered_capped_and_before_the_impact() {
    let track = |times: &[f64]| BallSource::Track {
        points: times
            .iter()
            .map(|&t| aero_solve::Measurement {
                time: t,
                position: Vector3::new(2.5 - 5.0 * t, 0.5, 0.3),
                velocity: None,
            })
            .collect(),
        spin: Vector3::zeros(),
        spin_prior: None,
        sigmas: TrackSigmas {
            position: 1e-3,
            velocity: 1e-2,
        },
    };
    let with = |ball| {
        let mut p = parts();
        p.ball = ball;
        PlanRequest::new(p)
    };
    assert!(with(track(&[0.0, 0.01, 0.02])).is_ok());
    assert_eq!(field_of(with(track(&[]))), "ball.track");
    assert_eq!(field_of(with(track(&[0.0, 0.02, 0.01]))), "ball.track[].t");
    // The last measurement after t_i − ε = 0.48 s.
    assert_eq!(field_of(with(track(&[0.0, 0.49]))), "ball.track");
    let long: Vec<f64> = (0..=batting_planner::request::MAX_TRACK_LEN)
        .map(|k| k as f64 * 1e-4)
        .collect();
    assert_eq!(field_of(with(track(&long))), "ball.track");
}

#[test]
fn the_with_methods_keep_the_checks() {
    let req = PlanRequest::new(parts()).unwrap();
    let fast = BallState::new(
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, -(MAX_SPEED + 1.0)),
        Vector3::zeros(),
    );
    assert_eq!(
        field_of(req.with_ball(BallSource::State(fast))),
        "ball.velocity"
    );
    let mut params = *req.params();
    params.ball.r = 0.0;
    assert_eq!(field_of(req.with_params(params)), "parameters.r");
    assert_eq!(
        field_of(req.with_impact(ImpactSelection::Time, 0.0)),
        "impact.time"
    );
    let no_speed = PaddleLimits {
        max_speed: f64::NAN,
        ..PaddleLimits::unlimited()
    };
    assert_eq!(
        field_of(req.with_limits(no_speed)),
        "paddle_limits.max_speed"
    );
    // The ball radius is stored once: the reset map's is the ball's.
    let mut params = *req.params();
    params.ball.r = 0.021;
    let req = req.with_params(params).unwrap();
    assert_eq!(req.params().reset_parameters().r, 0.021);
}
