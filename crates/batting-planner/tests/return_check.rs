//! The plan's predicted return (landing, net clearance) comes from the full backward
//! solution's own flight (its watched crossings) instead of a second flight: it must be
//! what a separate, tighter flight of the returned ball says.
use ball_dynamics::{BallState, FlightOptions};
use batting_format::Scenario;
use batting_planner::request::BackwardMethod;
use batting_planner::stages::predict_return;
use batting_planner::{PlanRequest, plan};
use nalgebra::Vector3;
use test_support::reference_parsed;

#[test]
fn the_predicted_return_is_a_flight_of_the_returned_ball() {
    // The reference: `predict_return` at rtol 1e-13 (≈ 1e-12 m over a 0.6 s flight). The
    // plan's crossing is on the planning flight (≈ 1e-10 m, kink-split) and located to
    // 1e-12 s; with sidespin the unsplit reference flight is off by ≈ 1e-11 m at this
    // tolerance. So the two agree to 1e-9 m and 1e-9 s.
    let tight = FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    };
    let mut checked = 0;
    for name in ["paper-6-1.json", "moving-paddle-example.json"] {
        let base = reference_parsed(name, Scenario::from_json)
            .to_request()
            .unwrap();
        for (spin_z, flight_time, dy) in [
            (0.0, base.flight_time(), 0.0),
            (30.0, base.flight_time(), 0.1),
            (-40.0, base.flight_time() * 1.15, -0.2),
            (0.0, base.flight_time() * 0.85, 0.15),
        ] {
            for method in [BackwardMethod::Full, BackwardMethod::Liu] {
                let mut parts = base.clone().into_parts();
                parts.spin_after.z = spin_z;
                parts.flight_time = flight_time;
                parts.target += Vector3::new(0.0, dy, 0.0);
                parts.method = method;
                let req = PlanRequest::new(parts).unwrap();
                let Ok(plan) = plan(&req) else { continue };
                let i = &plan.impact;
                let batting_planner::stages::ReturnPrediction {
                    landing_time: t,
                    landing_position: p,
                    net_clearance: net,
                } = predict_return(
                    &req.params().ball,
                    &BallState::new(i.ball_position, i.ball_velocity_after, i.ball_spin_after),
                    i.time,
                    req.target().z,
                    &tight,
                )
                .unwrap();
                let c = &plan.checks;
                let what = format!("{name} spin_z {spin_z} T {flight_time} dy {dy} {method:?}");
                assert!(
                    (c.landing_time - t).abs() < 1e-9,
                    "{what}: {:e} s",
                    c.landing_time - t
                );
                assert!(
                    (c.landing_position - p).norm() < 1e-9,
                    "{what}: {:e} m",
                    (c.landing_position - p).norm()
                );
                match (c.net_clearance, net) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "{what}: {:e}", a - b),
                    (a, b) => assert_eq!(a, b, "{what}"),
                }
                if method == BackwardMethod::Full {
                    assert!((c.landing_position - req.target()).norm() < 1e-8, "{what}");
                    assert!(c.net_clearance.is_some(), "{what}");
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 12, "only {checked} plans");
}
