//! `fly`'s events: touchdown at a height, crossing a plane x = const with a direction
//! filter, the time limit; each checked against `propagate` to the reported time.

use ball_dynamics::{BallState, FlightOptions, Parameters, StopReason, Stops, fly, propagate};
use std::cell::Cell;

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rk45::{Direction, Options};

const CASES: u32 = 96;

fn runner() -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[17; 32]),
    )
}

fn vec3(lo: f64, hi: f64) -> impl Strategy<Value = Vector3<f64>> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Tight options for the consistency checks, so that the derived bound is under the
/// issue's 1e-9 (at the planning rtol 1e-10 it is about 1e-7).
fn tight() -> FlightOptions {
    FlightOptions {
        integrator: Options {
            rtol: 1e-14,
            atol: 1e-16,
            ..FlightOptions::planning().integrator
        },
    }
}

/// Bound on |event state − propagate(event time)|₂. Both are integrations of the same
/// flight (forward, so the Jacobian's logarithmic norm is at most 1/2 with f constant; the
/// ball's own drag contracts), each within its a-priori global error bound; the event
/// state is additionally the dense output inside one step, whose error (order 4, like the
/// embedded formula's) is allowed one more local error bound.
///
/// The speed bound is energy: drag dissipates and lift does no work, so
/// ‖v‖² <= ‖v₀‖² + 2 g (z₀ − z) along the flight, and z >= `z_min` before the event.
fn consistency_bound(
    s0: &BallState,
    t: f64,
    z_min: f64,
    g: f64,
    opts: &Options,
    steps_fly: usize,
    steps_prop: usize,
) -> f64 {
    let v_max = (s0.velocity.norm_squared() + 2.0 * g * (s0.position.z - z_min)).sqrt();
    let y_max = (s0.position.amax() + v_max * t).max(v_max);
    let steps = rk45::Stats {
        accepted_steps: steps_fly + steps_prop + 1,
        ..Default::default()
    };
    crate::common::global_error_bound(&steps, opts, y_max, (0.5 * t).exp())
}

fn dist(a: &BallState, b: &BallState) -> f64 {
    ((a.position - b.position).norm_squared() + (a.velocity - b.velocity).norm_squared()).sqrt()
}

#[test]
fn touchdown_time_agrees_with_propagate() {
    // Spins about horizontal axes: f = 1, k_d constant, as the bound assumes.
    let params = Parameters::serra2016();
    let opts = tight();
    let r = params.r;
    let stops = Stops {
        touchdown_z: Some(r),
        plane_x: None,
    };
    let strategy = (
        vec3(0.0, 2.7),
        0.1..1.0f64,
        vec3(-6.0, 6.0),
        (-600.0..600.0f64, -600.0..600.0f64),
    );
    let ran = Cell::new(0u32);
    runner()
        .run(&strategy, |(mut p, h, v, (wx, wy))| {
            p.z = r + h;
            let s0 = BallState::new(p, v, Vector3::new(wx, wy, 0.0));
            let end = fly(&params, &s0, 5.0, &stops, &opts).unwrap();
            prop_assert_eq!(end.reason, StopReason::Touchdown);
            prop_assert!(end.t > 0.0 && end.t < 5.0);
            // The event: z = r on the dense output, to the root finder's time bracket
            // times the sink rate; and the ball is coming down.
            prop_assert!(end.state.velocity.z < 0.0);
            let vz = end.state.velocity.z.abs();
            prop_assert!(
                (end.state.position.z - r).abs() <= rk45::EVENT_TIME_TOLERANCE * vz + 1e-15
            );
            let (s, st) = propagate(&params, &s0, end.t, &opts).unwrap();
            let bound = consistency_bound(
                &s0,
                end.t,
                r,
                params.g,
                &opts.integrator,
                end.stats.accepted_steps,
                st.accepted_steps,
            );
            prop_assert!(bound < 1e-9, "bound {bound:e}");
            prop_assert!(dist(&s, &end.state) <= bound, "{s:?} vs {:?}", end.state);
            prop_assert!((s.position.z - r).abs() <= bound + rk45::EVENT_TIME_TOLERANCE * vz);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES);
}

#[test]
fn sec_6_1_ball_lands_on_our_side_consistently_at_planning_tolerance() {
    // The printed ball at the planning tolerances: the touchdown and propagate to its time
    // agree within the bound at rtol 1e-10.
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let s0 = crate::common::sec_6_1_state();
    let stops = Stops {
        touchdown_z: Some(params.r),
        plane_x: None,
    };
    let end = fly(&params, &s0, 2.0, &stops, &opts).unwrap();
    assert_eq!(end.reason, StopReason::Touchdown);
    // Past the impact time 0.5 s (the printed ball is still 0.48 m up then).
    assert!(end.t > 0.5 && end.t < 1.0, "{}", end.t);
    let (s, st) = propagate(&params, &s0, end.t, &opts).unwrap();
    let bound = consistency_bound(
        &s0,
        end.t,
        params.r,
        params.g,
        &opts.integrator,
        end.stats.accepted_steps,
        st.accepted_steps,
    );
    assert!(
        dist(&s, &end.state) <= bound,
        "{} > {bound}",
        dist(&s, &end.state)
    );
    assert!((s.position.z - params.r).abs() <= bound);
}

#[test]
fn plane_crossing_respects_the_direction_filter() {
    let params = Parameters::serra2016();
    let opts = tight();
    // The Sec. 6.1 ball moves towards smaller x (v_x = −3): it crosses x = 0.5 falling.
    let s0 = crate::common::sec_6_1_state();
    let plane = |dir| Stops {
        touchdown_z: None,
        plane_x: Some((0.5, dir)),
    };
    let t_max = 0.4;
    for dir in [Direction::Falling, Direction::Either] {
        let end = fly(&params, &s0, t_max, &plane(dir), &opts).unwrap();
        assert_eq!(end.reason, StopReason::Plane, "{dir:?}");
        assert!(end.state.velocity.x < 0.0);
        assert!((end.state.position.x - 0.5).abs() <= rk45::EVENT_TIME_TOLERANCE * 3.0);
        let (s, st) = propagate(&params, &s0, end.t, &opts).unwrap();
        // Before the plane the ball has not fallen more than free fall from rest at the
        // start's sink rate would take it.
        let z_min = s0.position.z - s0.velocity.norm() * end.t - 0.5 * params.g * end.t.powi(2);
        let bound = consistency_bound(
            &s0,
            end.t,
            z_min,
            params.g,
            &opts.integrator,
            end.stats.accepted_steps,
            st.accepted_steps,
        );
        assert!(bound < 1e-9);
        assert!(dist(&s, &end.state) <= bound);
        assert!((s.position.x - 0.5).abs() <= bound + rk45::EVENT_TIME_TOLERANCE * 3.0);
    }
    // Rising (towards larger x) is filtered out: the flight runs to its time limit.
    let end = fly(&params, &s0, t_max, &plane(Direction::Rising), &opts).unwrap();
    assert_eq!(end.reason, StopReason::TimeLimit);
    assert_eq!(end.t, t_max);
    assert!(end.state.position.x < 0.5);
    // The mirror image: a ball moving towards larger x is caught by Rising only.
    let mut s1 = s0;
    s1.velocity.x = 3.0;
    s1.position.x = 0.2;
    let end = fly(&params, &s1, t_max, &plane(Direction::Falling), &opts).unwrap();
    assert_eq!(end.reason, StopReason::TimeLimit);
    let end = fly(&params, &s1, t_max, &plane(Direction::Rising), &opts).unwrap();
    assert_eq!(end.reason, StopReason::Plane);
    assert!(end.state.velocity.x > 0.0);
}

#[test]
fn the_earlier_of_two_events_wins() {
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let s0 = crate::common::sec_6_1_state();
    let touchdown_only = Stops {
        touchdown_z: Some(params.r),
        plane_x: None,
    };
    let t_td = fly(&params, &s0, 2.0, &touchdown_only, &opts).unwrap().t;
    let x_td = fly(&params, &s0, 2.0, &touchdown_only, &opts)
        .unwrap()
        .state
        .position
        .x;
    // A plane the ball crosses before landing, and one it would cross after (x < x_td).
    for (x, reason) in [
        (0.5 * (s0.position.x + x_td), StopReason::Plane),
        (x_td - 0.5, StopReason::Touchdown),
    ] {
        let both = Stops {
            touchdown_z: Some(params.r),
            plane_x: Some((x, Direction::Falling)),
        };
        let end = fly(&params, &s0, 2.0, &both, &opts).unwrap();
        assert_eq!(end.reason, reason, "plane at {x}");
        if reason == StopReason::Plane {
            assert!(end.t < t_td);
        } else {
            assert_eq!(end.t, t_td);
        }
    }
}

#[test]
fn time_limit_reason_and_state() {
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let s0 = crate::common::sec_6_1_state();
    // No stops at all, or stops not reached in time.
    let cases = [
        Stops::default(),
        Stops {
            touchdown_z: Some(params.r),
            plane_x: Some((-5.0, Direction::Either)),
        },
    ];
    for stops in cases {
        let end = fly(&params, &s0, 0.3, &stops, &opts).unwrap();
        assert_eq!(end.reason, StopReason::TimeLimit);
        assert_eq!(end.t, 0.3);
        // fly and propagate take the same steps to t_max (events do not alter the step
        // sequence), so the states are identical, not just close.
        let (s, st) = propagate(&params, &s0, 0.3, &opts).unwrap();
        assert_eq!(end.state, s);
        assert_eq!(end.stats.accepted_steps, st.accepted_steps);
    }
}

#[test]
fn a_start_at_the_touchdown_height_moving_up_is_not_a_touchdown() {
    // The state right after a table bounce: z = r, moving up. Only the later descent
    // through z = r counts (the event is a crossing from above).
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let s0 = BallState::new(
        Vector3::new(0.5, 0.7, params.r),
        Vector3::new(3.0, 0.0, 2.0),
        Vector3::new(0.0, 50.0, 0.0),
    );
    let stops = Stops {
        touchdown_z: Some(params.r),
        plane_x: None,
    };
    let end = fly(&params, &s0, 2.0, &stops, &opts).unwrap();
    assert_eq!(end.reason, StopReason::Touchdown);
    // Near the vacuum flight time 2 v_z / g = 0.41 s (drag and spin change it by a few
    // per cent), not at t = 0.
    assert!(end.t > 0.3 && end.t < 0.5, "{}", end.t);
}

#[test]
fn rising_through_the_touchdown_height_is_not_a_touchdown() {
    // A ball thrown up from below the level (the direction filter at work): it crosses
    // z = 0.5 going up, which must not count, then coming down, which must.
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let s0 = BallState::new(
        Vector3::new(0.5, 0.7, 0.2),
        Vector3::new(1.0, 0.0, 4.0),
        Vector3::new(0.0, 100.0, 0.0),
    );
    let stops = Stops {
        touchdown_z: Some(0.5),
        plane_x: None,
    };
    let end = fly(&params, &s0, 2.0, &stops, &opts).unwrap();
    assert_eq!(end.reason, StopReason::Touchdown);
    assert!(end.state.velocity.z < 0.0, "{:?}", end.state);
    // In vacuum the crossings are at 0.085 s and 0.73 s; drag and lift move them a little.
    assert!(end.t > 0.5, "{}", end.t);
    assert!((end.state.position.z - 0.5).abs() <= rk45::EVENT_TIME_TOLERANCE * 4.0);
}
