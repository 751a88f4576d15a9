//! The commanded motion: continuity through the stroke's phases, the stroke timing, and the
//! early-contact check.
use batting_format::Scenario;
use batting_planner::{Error, plan};
use test_support::reference_parsed;

#[test]
fn commanded_motion_is_continuous_and_meets_the_impact() {
    for name in ["paper-6-1.json", "moving-paddle-example.json"] {
        let req = reference_parsed(name, Scenario::from_json)
            .to_request()
            .unwrap();
        let plan = plan(&req).unwrap();
        let m = &plan.motion;
        let t_i = plan.impact.time;
        let eps = req.params().epsilon;
        let delta = req.params().delta;
        // Start state equals the scenario's paddle.
        let s0 = m.eval(0.0).unwrap();
        assert!(
            (s0.position - req.paddle().position).norm() < 1e-12,
            "{name}"
        );
        assert!(
            (s0.velocity - req.paddle().velocity).norm() < 1e-12,
            "{name}"
        );
        assert!(
            (s0.angular_velocity - req.paddle().angular_velocity).norm() < 1e-9,
            "{name}"
        );
        assert!(
            (s0.orientation.matrix() - req.paddle().orientation.matrix()).norm() < 1e-10,
            "{name}"
        );
        // Phase boundaries: position, velocity, orientation continuous; ω → 0 at the arc's end.
        for tb in [t_i - eps, t_i + delta] {
            let a = m.eval(tb - 1e-9).unwrap();
            let b = m.eval(tb + 1e-9).unwrap();
            assert!((a.position - b.position).norm() < 1e-8, "{name} p at {tb}");
            assert!((a.velocity - b.velocity).norm() < 1e-6, "{name} v at {tb}");
            let ang = (a.orientation.matrix() - b.orientation.matrix()).norm();
            assert!(ang < 1e-8, "{name} R at {tb}: {ang:e} rad");
            assert!(a.angular_velocity.norm() < 1e-6, "{name} ω at {tb}");
        }
        // At t_i: the planned impact pose and velocity.
        let si = m.eval(t_i).unwrap();
        assert!((si.position - plan.paddle.position).norm() < 1e-12);
        assert!((si.velocity - plan.paddle.velocity).norm() < 1e-12);
        assert!((si.orientation.matrix() - plan.paddle.orientation.matrix()).norm() < 1e-12);
        // After the hold the velocity decays as exp(−μ τ).
        let tau = 0.03;
        let sd = m.eval(t_i + delta + tau).unwrap();
        let expect = plan.paddle.velocity * (-req.params().paddle_decay_rate * tau).exp();
        assert!((sd.velocity - expect).norm() < 1e-12);
        // Radius-aware contact: the paddle plane is r from the ball centre at t_i.
        let n = plan.paddle.orientation * nalgebra::Vector3::z();
        let d = n.dot(&(plan.impact.ball_position - plan.paddle.position));
        assert!((d - req.params().ball.r).abs() < 1e-12);
        // Predicted return lands on the target.
        assert!(
            (plan.checks.landing_position - req.target()).norm() < 1e-8,
            "{name}"
        );
        assert!(
            (plan.checks.landing_time - (t_i + req.flight_time())).abs() < 1e-8,
            "{name}"
        );
    }
}

#[test]
fn a_paddle_parked_in_the_balls_path_is_early_contact() {
    // Park the paddle, at rest and facing the ball, where Sec. 6.1's ball centre is at
    // t = 0.03 s: the swing starts slowly (cubic timing), so the ball runs into it.
    let mut sc = reference_parsed("paper-6-1.json", Scenario::from_json);
    let req0 = sc.to_request().unwrap();
    let ball = match &req0.ball() {
        batting_planner::request::BallSource::State(s) => *s,
        _ => unreachable!(),
    };
    let (mid, _) = ball_dynamics::propagate(
        &req0.params().ball,
        &ball,
        0.03,
        &ball_dynamics::FlightOptions::planning(),
    )
    .unwrap();
    sc.paddle = Some(batting_format::scenario::PaddleInput {
        position: [mid.position.x, mid.position.y, mid.position.z],
        orientation: [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    });
    let req = sc.to_request().unwrap();
    match plan(&req) {
        Err(Error::EarlyContact {
            time,
            lead,
            penetration,
        }) => {
            assert!(
                time < 0.04 && lead > 0.4 && penetration > 0.0,
                "{time} {lead} {penetration}"
            );
        }
        other => panic!("expected EarlyContact, got {other:?}"),
    }
}
