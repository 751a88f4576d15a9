//! Watched crossings along a flight (`flight::propagate_watched`, and
//! `BackwardOptions::watch`): where they are reported, the flight is at the watched level,
//! in the watched direction, and in the state an independent flight to that instant gives.

mod common;

use aero_solve::flight::{Crossings, Watch, propagate, propagate_watched};
use aero_solve::{BackwardOptions, BackwardRequest, Error, backward};
use ball_dynamics::{BallState, FlightOptions, Parameters, StopReason, Stops};
use common::kinky;
use nalgebra::Vector3;
use rk45::Direction;

fn tight() -> FlightOptions {
    FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    }
}

/// A return over the net without sidespin (Sec. 6.1-like: from our end towards x = 1.9).
fn plain() -> (BallState, f64) {
    (
        BallState::new(
            Vector3::new(-0.02, 0.68, 0.21),
            Vector3::new(3.4, 0.15, 2.3),
            Vector3::new(-9.0, -100.0, 0.0),
        ),
        0.6,
    )
}

/// Checks a reported crossing against a tight flight to its instant: the planning flight
/// is good to ≈ 1e-10 m over these flights (tests/flight.rs), the crossing time to
/// 1e-12 s, so the state agrees to 1e-9 m and the watched coordinate is at its level to
/// within that.
fn check(
    p: &Parameters,
    start: &BallState,
    c: &aero_solve::flight::Crossing,
    k: usize,
    level: f64,
) {
    let (exact, _) = propagate(p, start, c.t, &tight()).unwrap();
    assert!((c.state.position - exact.position).norm() < 1e-9);
    assert!((c.state.velocity - exact.velocity).norm() < 1e-8);
    assert_eq!(c.state.spin, start.spin);
    assert!(
        (c.state.position[k] - level).abs() < 1e-9,
        "{}",
        c.state.position[k] - level
    );
}

#[test]
fn crossings_are_where_the_flight_is_at_the_levels() {
    let p = Parameters::serra2016();
    for (start, t) in [plain(), kinky()] {
        let (end, _) = propagate(&p, &start, t, &FlightOptions::planning()).unwrap();
        // A plane halfway in x and a height the ball comes down through.
        let x = 0.5 * (start.position.x + end.position.x);
        let z = end.position.z + 0.05;
        let watch = Watch {
            plane_x: Some(x),
            descent_z: Some(z),
        };
        let (watched_end, _, crossings) =
            propagate_watched(&p, &start, t, &FlightOptions::planning(), &watch).unwrap();
        // The same steps make the final state.
        assert_eq!(watched_end, end);
        let plane = crossings.plane.expect("the plane is crossed");
        let descent = crossings.descent.expect("the height is passed descending");
        check(&p, &start, &plane, 0, x);
        check(&p, &start, &descent, 2, z);
        assert!(plane.state.velocity.x > 0.0);
        assert!(descent.state.velocity.z < 0.0);
        // The descent is the first one: the ball was above z just before.
        let (before, _) = propagate(&p, &start, descent.t - 1e-3, &tight()).unwrap();
        assert!(before.position.z > z);
    }
}

#[test]
fn crossings_agree_with_ball_dynamics_events() {
    // Without sidespin the flight is ball-dynamics' own integration, whose events are
    // located on the dense output to 1e-12 s as well: the crossings agree to that.
    let p = Parameters::serra2016();
    let (start, t) = plain();
    let watch = Watch {
        plane_x: Some(1.37),
        descent_z: Some(0.02),
    };
    let (_, _, c) = propagate_watched(&p, &start, t, &FlightOptions::planning(), &watch).unwrap();
    let plane_stop = ball_dynamics::fly(
        &p,
        &start,
        t,
        &Stops {
            touchdown_z: None,
            plane_x: Some((1.37, Direction::Rising)),
        },
        &FlightOptions::planning(),
    )
    .unwrap();
    assert_eq!(plane_stop.reason, StopReason::Plane);
    let plane = c.plane.unwrap();
    assert!((plane.t - plane_stop.t).abs() < 1e-11);
    assert!((plane.state.position - plane_stop.state.position).norm() < 1e-10);
    let touchdown = ball_dynamics::fly(
        &p,
        &start,
        t,
        &Stops {
            touchdown_z: Some(0.02),
            plane_x: None,
        },
        &FlightOptions::planning(),
    )
    .unwrap();
    assert_eq!(touchdown.reason, StopReason::Touchdown);
    let descent = c.descent.unwrap();
    assert!((descent.t - touchdown.t).abs() < 1e-11);
    assert!((descent.state.position - touchdown.state.position).norm() < 1e-10);
}

#[test]
fn levels_not_reached_or_passed_the_other_way_are_not_reported() {
    let p = Parameters::serra2016();
    let (start, _) = plain();
    // Over 0.15 s the ball only rises and moves away from us: a height it rises through
    // and a plane behind it are no crossings of the watch.
    let watch = Watch {
        plane_x: Some(start.position.x - 0.1),
        descent_z: Some(start.position.z + 0.1),
    };
    let (end, _, c) =
        propagate_watched(&p, &start, 0.15, &FlightOptions::planning(), &watch).unwrap();
    assert!(end.position.z > start.position.z + 0.1 && end.velocity.z > 0.0);
    assert_eq!(c, Crossings::default());
    // Nothing watched, nothing reported.
    let (_, _, c) = propagate_watched(
        &p,
        &start,
        0.6,
        &FlightOptions::planning(),
        &Watch::default(),
    )
    .unwrap();
    assert_eq!(c, Crossings::default());
}

#[test]
fn bad_watches_are_typed_errors() {
    let p = Parameters::serra2016();
    let (start, t) = plain();
    let nan = Watch {
        plane_x: Some(f64::NAN),
        descent_z: None,
    };
    assert!(matches!(
        propagate_watched(&p, &start, t, &FlightOptions::planning(), &nan),
        Err(Error::NonFiniteInput { .. })
    ));
    assert!(matches!(
        propagate_watched(
            &p,
            &start,
            -0.1,
            &FlightOptions::planning(),
            &Watch::default()
        ),
        Err(Error::InvalidInput { .. })
    ));
    let req = BackwardRequest {
        impact_position: start.position,
        velocity_before: Vector3::new(-3.0, 0.2, -1.0),
        spin_before: Vector3::new(0.0, 150.0, 0.0),
        target: Vector3::new(1.9, 0.8, 0.02),
        flight_time: t,
        spin_after_y: -100.0,
        spin_after_z: 0.0,
    };
    let opts = BackwardOptions {
        watch: Watch {
            plane_x: None,
            descent_z: Some(f64::INFINITY),
        },
        ..BackwardOptions::default()
    };
    assert!(matches!(
        backward(&p, &req, &opts),
        Err(Error::NonFiniteInput {
            quantity: "watch.descent_z",
            ..
        })
    ));
}

#[test]
fn the_backward_solution_reports_its_own_flights_crossings() {
    // The crossings belong to the answer's flight (not to another trial point's): flying
    // the answer again with the same watch gives them exactly.
    let p = Parameters::serra2016();
    let req = BackwardRequest {
        impact_position: Vector3::new(-0.02, 0.68, 0.21),
        velocity_before: Vector3::new(-3.0, 0.2, -1.0),
        spin_before: Vector3::new(0.0, 150.0, 0.0),
        target: Vector3::new(1.9, 0.8, 0.02),
        flight_time: 0.6,
        spin_after_y: -100.0,
        spin_after_z: 30.0,
    };
    let watch = Watch {
        plane_x: Some(1.37),
        descent_z: Some(req.target.z),
    };
    let sol = backward(
        &p,
        &req,
        &BackwardOptions {
            watch,
            ..BackwardOptions::default()
        },
    )
    .unwrap();
    assert!(
        sol.iterations >= 2,
        "the answer is not the first trial point"
    );
    let start = BallState::new(req.impact_position, sol.velocity_after, sol.spin_after);
    let (end, _, again) = propagate_watched(
        &p,
        &start,
        req.flight_time,
        &FlightOptions::planning(),
        &watch,
    )
    .unwrap();
    assert_eq!(end, sol.landing);
    assert_eq!(again, sol.crossings);
    assert!(sol.crossings.plane.is_some());
    // Without a watch, nothing is reported.
    let plain = backward(&p, &req, &BackwardOptions::default()).unwrap();
    assert_eq!(plain.crossings, Crossings::default());
    assert_eq!(plain.velocity_after, sol.velocity_after);
}
