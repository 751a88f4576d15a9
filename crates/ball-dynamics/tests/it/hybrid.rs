//! The hybrid path through table bounces: constructed balls for each outcome (a serve
//! bouncing on the opponent's half then ours, a net ball, a long ball landing off the table,
//! a short ball bouncing twice on our half, a ball dropped until the bounce capacity), each
//! event checked against an independent `fly` to the same event, continuity of the path
//! across bounces, the plane crossing against `fly` with a plane stop, and input errors.

use ball_dynamics::bounce::{BounceRegime, table_bounce};
use ball_dynamics::hybrid::{Half, HybridPath, MAX_BOUNCES, PATH_CAPACITY, PathEnd};
use ball_dynamics::table::{self, NET_HEIGHT, NET_X};
use ball_dynamics::{BallState, Error, FlightOptions, Parameters, StopReason, Stops, fly};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rk45::{Direction, EVENT_TIME_TOLERANCE, Options};
use std::cell::Cell;

fn ball(p: [f64; 3], v: [f64; 3], w: [f64; 3]) -> BallState {
    BallState::new(Vector3::from(p), Vector3::from(v), Vector3::from(w))
}

/// Over the opponent's half, coming down towards us with side- and backspin: bounces once on
/// the opponent's half (sliding), once on ours (rolling), then drops past our end.
fn serve() -> BallState {
    ball([2.5, 0.7, 0.3], [-5.0, 0.2, -1.0], [0.0, -30.0, 10.0])
}

/// A serve from behind the opponent's end that bounces on their half and hits the net.
fn net_serve() -> BallState {
    ball([2.95, 0.7, 0.25], [-4.5, 0.2, -0.8], [0.0, -30.0, 10.0])
}

/// A fast rising ball that clears the whole table and comes down past our end.
fn long_ball() -> BallState {
    ball([2.9, 0.7, 0.4], [-9.0, 0.5, 1.5], [0.0, 40.0, 0.0])
}

/// A slow ball over our half: two bounces on our half within 0.8 s.
fn short_ball() -> BallState {
    ball([1.3, 0.7, 0.3], [-1.5, 0.1, -0.5], [0.0, 20.0, 0.0])
}

fn planning() -> FlightOptions {
    FlightOptions::planning()
}

/// Tight tolerances, for comparisons between differently stepped integrations whose
/// derived error bound must be under 1e-9.
fn tight() -> FlightOptions {
    FlightOptions {
        integrator: Options {
            rtol: 1e-13,
            atol: 1e-15,
            ..FlightOptions::planning().integrator
        },
    }
}

fn path(s: &BallState, t_end: f64, opts: &FlightOptions) -> HybridPath {
    HybridPath::new(&Parameters::serra2016(), 0.0, s, t_end, opts).unwrap()
}

fn halves(p: &HybridPath) -> Vec<Half> {
    p.bounces().iter().map(|b| b.half).collect()
}

fn touchdown_stop() -> Stops {
    Stops {
        touchdown_z: Some(Parameters::serra2016().r),
        plane_x: None,
    }
}

/// An upper bound on the ball's acceleration (eq. 1b) at speeds up to `speed` with spin
/// `w`: g + k_d(1) |v|² + k_l |ω| |v| (b_d, b_l of the preset make f = 1 the largest).
fn accel_bound(speed: f64, w: &Vector3<f64>) -> f64 {
    let p = Parameters::serra2016();
    p.g + p.k_d(1.0) * speed * speed + p.k_l(1.0).abs() * w.norm() * speed
}

/// The bound on the distance between two integrations of the same arc from `s0` over
/// `t` s with `steps` accepted steps in all, at options `opts` (tests/common: local error
/// bounds carried by the flow; forward in time its logarithmic norm is at most 1/2, as in
/// tests/it/events.rs, with speeds bounded by `v_max`).
fn arc_bound(s0: &BallState, t: f64, v_max: f64, steps: usize, opts: &Options) -> f64 {
    let y_max = (s0.position.amax() + v_max * t).max(v_max);
    let stats = rk45::Stats {
        accepted_steps: steps + 1,
        ..Default::default()
    };
    crate::common::global_error_bound(&stats, opts, y_max, (0.5 * t).exp())
}

/// Checks that every event of the path is where it should be: bounces over the table with
/// the centre at z = r, moving down before and up after, `after` the bounce map of `before`;
/// off-table touchdowns off the footprint at z = r; times increasing inside [t0, t_end].
fn check_events(p: &HybridPath) {
    let params = Parameters::serra2016();
    let r = params.r;
    let mut t_prev = p.t0();
    for b in p.bounces() {
        assert!(b.t >= t_prev && b.t <= p.t_end(), "bounce at {}", b.t);
        t_prev = b.t;
        assert!(
            table::over_table(&b.before.position),
            "bounce off the table: {b:?}"
        );
        assert_eq!(b.half, Half::of_x(b.before.position.x));
        // Located to EVENT_TIME_TOLERANCE on the dense output: |z − r| ≤ |v_z| · 1e-12,
        // plus the rounding of z near r.
        let tol = b.before.velocity.z.abs() * EVENT_TIME_TOLERANCE + 4.0 * f64::EPSILON;
        assert!((b.before.position.z - r).abs() <= tol, "{b:?}");
        assert!(b.before.velocity.z < 0.0 && b.after.velocity.z > 0.0);
        assert_eq!(b.after, table_bounce(&params, &b.before).unwrap());
    }
    let mut t_prev = p.t0();
    for o in p.off_table_touchdowns() {
        assert!(o.t >= t_prev && o.t <= p.t_end());
        t_prev = o.t;
        assert!(!table::over_table(&o.state.position), "{o:?}");
        let tol = o.state.velocity.z.abs() * EVENT_TIME_TOLERANCE + 4.0 * f64::EPSILON;
        assert!((o.state.position.z - r).abs() <= tol);
    }
    let end = p.eval(p.t_end()).unwrap();
    end.validate().unwrap();
}

#[test]
fn serve_bounces_on_the_opponents_half_then_ours_then_drops_past_our_end() {
    let p = path(&serve(), 1.5, &planning());
    assert_eq!(p.end(), PathEnd::Horizon);
    assert_eq!(p.t_end(), 1.5);
    assert_eq!(halves(&p), [Half::Opponent, Half::Ours]);
    let regimes: Vec<_> = p.bounces().iter().map(|b| b.regime).collect();
    assert_eq!(regimes, [BounceRegime::Sliding, BounceRegime::Rolling]);
    check_events(&p);
    // After the second bounce it clears our end and comes down to z = r behind it, where
    // there is no table: one off-table touchdown, and it flies on below the table top.
    assert_eq!(p.off_table_touchdowns().len(), 1);
    let off = p.off_table_touchdowns()[0];
    assert!(off.state.position.x < 0.0 && off.t > p.bounces()[1].t);
    assert!(p.eval(1.5).unwrap().position.z < table::TOP_Z);
}

#[test]
fn net_serve_ends_at_the_net() {
    let p = path(&net_serve(), 1.5, &planning());
    check_events(&p);
    assert_eq!(halves(&p), [Half::Opponent]);
    let PathEnd::NetHit { t, state } = p.end() else {
        panic!("expected a net hit, got {:?}", p.end());
    };
    assert_eq!(p.t_end(), t);
    assert_eq!(p.eval(t).unwrap(), state);
    // At the plane to the event tolerance, within the net's span and below its top + r.
    let r = Parameters::serra2016().r;
    assert!(
        (state.position.x - NET_X).abs() <= state.velocity.x.abs() * EVENT_TIME_TOLERANCE + 1e-15
    );
    assert!(table::within_net_span(state.position.y));
    assert!(state.position.z > -r && state.position.z < NET_HEIGHT + r);
    // The path ends there.
    assert!(matches!(
        p.eval(t + 1e-3),
        Err(Error::InvalidTime { name: "t", .. })
    ));
    // The crossing agrees with `fly` from the bounce to the net plane, to the derived bound.
    let opts = tight();
    let pt = path(&net_serve(), 1.5, &opts);
    let PathEnd::NetHit {
        t: t_hit,
        state: s_hit,
    } = pt.end()
    else {
        panic!("tight path: {:?}", pt.end());
    };
    let b = pt.bounces()[0];
    let stops = Stops {
        touchdown_z: None,
        plane_x: Some((NET_X, Direction::Falling)),
    };
    let f = fly(&Parameters::serra2016(), &b.after, 1.0, &stops, &opts).unwrap();
    assert_eq!(f.reason, StopReason::Plane);
    let v_max = b.after.velocity.norm();
    let bound = arc_bound(
        &b.after,
        f.t,
        v_max,
        f.stats.accepted_steps + pt.segment_count(),
        &opts.integrator,
    );
    // |Δt| ≤ e / |v_x| with e the distance bound (plus both locations' tolerance).
    let dt_bound = bound / s_hit.velocity.x.abs() + 2.0 * EVENT_TIME_TOLERANCE;
    assert!(bound < 1e-9, "bound {bound:e}");
    assert!(
        ((b.t + f.t) - t_hit).abs() <= dt_bound,
        "{} vs {t_hit}",
        b.t + f.t
    );
}

#[test]
fn long_ball_lands_off_the_table_and_flies_on_below_it() {
    let s = long_ball();
    let p = path(&s, 1.5, &planning());
    check_events(&p);
    assert!(p.bounces().is_empty());
    assert_eq!(p.end(), PathEnd::Horizon);
    let offs = p.off_table_touchdowns();
    assert_eq!(offs.len(), 1);
    assert!(offs[0].state.position.x < 0.0, "{:?}", offs[0]);
    // No surface there: the ball passes z = r, then the table-top height, and keeps falling.
    let end = p.eval(1.5).unwrap();
    assert!(end.position.z < table::TOP_Z - 1.0, "{end:?}");
    let mid = p.eval(0.5 * (offs[0].t + 1.5)).unwrap();
    assert!(mid.position.z < offs[0].state.position.z && mid.position.z > end.position.z);
    // The touchdown is `fly`'s: the first arc is the same integration (same steps), so they
    // agree to the event tolerance.
    let f = fly(
        &Parameters::serra2016(),
        &s,
        1.5,
        &touchdown_stop(),
        &planning(),
    )
    .unwrap();
    assert_eq!(f.reason, StopReason::Touchdown);
    assert!(
        (f.t - offs[0].t).abs() <= 2.0 * EVENT_TIME_TOLERANCE,
        "{} vs {}",
        f.t,
        offs[0].t
    );
}

#[test]
fn short_ball_bounces_twice_on_our_half() {
    let p = path(&short_ball(), 0.8, &planning());
    check_events(&p);
    assert_eq!(halves(&p), [Half::Ours, Half::Ours]);
    assert_eq!(p.end(), PathEnd::Horizon);
    assert!(p.off_table_touchdowns().is_empty());
}

#[test]
fn bounce_times_agree_with_fly_to_touchdown() {
    // Each arc integrated on its own by `fly` (automatic first step) lands where the path
    // (first step bounded after a bounce, so a different step sequence) bounces next.
    let params = Parameters::serra2016();
    let opts = tight();
    for (name, s0, t_end) in [
        ("serve", serve(), 1.5),
        ("short", short_ball(), 0.8),
        ("net", net_serve(), 1.5),
    ] {
        let p = path(&s0, t_end, &opts);
        let starts: Vec<(f64, BallState)> = std::iter::once((0.0, s0))
            .chain(p.bounces().iter().map(|b| (b.t, b.after)))
            .collect();
        for (k, b) in p.bounces().iter().enumerate() {
            let (t_start, s_start) = starts[k];
            let f = fly(&params, &s_start, t_end, &touchdown_stop(), &opts).unwrap();
            assert_eq!(f.reason, StopReason::Touchdown, "{name} arc {k}");
            let v_max = s_start.velocity.norm().max(b.before.velocity.norm());
            let e = arc_bound(
                &s_start,
                f.t,
                v_max,
                f.stats.accepted_steps + p.segment_count(),
                &opts.integrator,
            );
            assert!(e < 1e-9, "{name}: bound {e:e}");
            let dt = e / b.before.velocity.z.abs() + 2.0 * EVENT_TIME_TOLERANCE;
            assert!(
                (t_start + f.t - b.t).abs() <= dt,
                "{name} bounce {k}: fly {} vs path {} (bound {dt:e})",
                t_start + f.t,
                b.t
            );
            // And the state there: |Δy| ≤ e + |ẏ| |Δt|.
            let ydot = v_max + accel_bound(v_max, &s_start.spin);
            let dy = e + ydot * dt;
            assert!((f.state.position - b.before.position).amax() <= dy);
            assert!((f.state.velocity - b.before.velocity).amax() <= dy);
        }
    }
}

#[test]
fn eval_is_continuous_in_position_across_bounces_and_switches_spin() {
    let p = path(&serve(), 1.5, &planning());
    assert_eq!(p.bounces().len(), 2);
    for b in p.bounces() {
        // Right-continuous at the bounce; the bounce keeps the position.
        assert_eq!(p.eval(b.t).unwrap(), b.after);
        assert_eq!(b.after.position, b.before.position);
        let v_max = b.before.velocity.norm().max(b.after.velocity.norm());
        let a_max = accel_bound(v_max, &b.before.spin).max(accel_bound(v_max, &b.after.spin));
        for delta in [1e-3, 1e-5, 1e-7, 1e-9] {
            let left = p.eval(b.t - delta).unwrap();
            let right = p.eval(b.t + delta).unwrap();
            // |p(t ± δ) − p(t)| ≤ |v| δ + a δ² / 2 (with room for the interpolant's
            // derivative differing from v by far less than 1 m/s): the position goes to
            // the bounce point from both sides, linearly in δ.
            let dp = (v_max + 1.0) * delta + 0.5 * a_max * delta * delta;
            assert!(
                (left.position - b.before.position).norm() <= dp,
                "δ = {delta}"
            );
            assert!(
                (right.position - b.after.position).norm() <= dp,
                "δ = {delta}"
            );
            // The velocity jumps: each side tends to its own limit.
            let dv = (a_max + 1.0) * delta;
            assert!((left.velocity - b.before.velocity).norm() <= dv + 1e-6);
            assert!((right.velocity - b.after.velocity).norm() <= dv + 1e-6);
            // The spin of each arc applies on it.
            assert_eq!(left.spin, b.before.spin);
            assert_eq!(right.spin, b.after.spin);
        }
        assert!((b.after.velocity - b.before.velocity).norm() > 1.0);
    }
    // The spin along the path is the start's, then each bounce's outgoing one.
    assert_eq!(p.eval(0.0).unwrap(), serve());
    assert_eq!(p.eval(0.1).unwrap().spin, serve().spin);
}

#[test]
fn first_plane_crossing_matches_fly_with_a_plane_stop() {
    let params = Parameters::serra2016();
    // On the first arc (bounce-free from the start to x = 1.73) the path's steps are
    // `fly`'s own, so the crossing agrees to round-off; the brief's 1e-9 holds with room.
    let s = serve();
    let p = path(&s, 1.5, &planning());
    let x = 2.0;
    assert!(p.bounces()[0].before.position.x < x);
    let (t, st) = p.first_plane_crossing(x, Direction::Falling).unwrap();
    let stops = Stops {
        touchdown_z: None,
        plane_x: Some((x, Direction::Falling)),
    };
    let f = fly(&params, &s, 1.5, &stops, &planning()).unwrap();
    assert_eq!(f.reason, StopReason::Plane);
    assert!((f.t - t).abs() <= 1e-9, "{} vs {t}", f.t);
    assert!((f.state.position - st.position).amax() <= 1e-9);
    assert!((f.state.velocity - st.velocity).amax() <= 1e-9);
    assert_eq!(st.spin, s.spin);
    assert!((st.position.x - x).abs() <= st.velocity.x.abs() * EVENT_TIME_TOLERANCE + 1e-15);

    // On the second arc (after the bounce at x = 1.73), against `fly` from the bounce's
    // outgoing state: differently stepped, so at tight tolerances with the derived bound.
    let opts = tight();
    let p = path(&s, 1.5, &opts);
    let b = p.bounces()[0];
    let x = 1.0;
    assert!(p.bounces()[1].before.position.x < x && b.before.position.x > x);
    let (t, st) = p.first_plane_crossing(x, Direction::Falling).unwrap();
    let stops = Stops {
        touchdown_z: None,
        plane_x: Some((x, Direction::Falling)),
    };
    let f = fly(&params, &b.after, 1.5, &stops, &opts).unwrap();
    let v_max = b.after.velocity.norm();
    let e = arc_bound(
        &b.after,
        f.t,
        v_max,
        f.stats.accepted_steps + p.segment_count(),
        &opts.integrator,
    );
    let dt = e / st.velocity.x.abs() + 2.0 * EVENT_TIME_TOLERANCE;
    assert!(dt <= 1e-9, "bound {dt:e}");
    assert!((b.t + f.t - t).abs() <= dt, "{} vs {t}", b.t + f.t);
    assert!((f.state.position - st.position).amax() <= 1e-9);
    assert_eq!(st.spin, b.after.spin);

    // Direction filter, no crossing, non-finite plane.
    assert!(p.first_plane_crossing(2.0, Direction::Rising).is_none());
    assert!(p.first_plane_crossing(3.5, Direction::Either).is_none());
    assert!(
        p.first_plane_crossing(f64::NAN, Direction::Either)
            .is_none()
    );
    // The net plane: crossed above the net on the way to our half.
    let (_, over_net) = p.first_plane_crossing(NET_X, Direction::Either).unwrap();
    assert!(over_net.position.z > NET_HEIGHT + params.r);
}

#[test]
fn a_ball_dropped_on_the_table_ends_after_max_bounces() {
    // Dropped from rest: every hop is shorter (e_t < 1), all land at the same (x, y).
    let s = ball([0.5, 0.7, 0.3], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    let p = path(&s, 10.0, &planning());
    check_events(&p);
    assert_eq!(p.bounces().len(), MAX_BOUNCES);
    let PathEnd::TooManyBounces { t } = p.end() else {
        panic!("{:?}", p.end());
    };
    assert_eq!(p.t_end(), t);
    assert!(t > p.bounces()[MAX_BOUNCES - 1].t);
    // The touchdown not applied: the state there is the one arriving, at z = r.
    let arriving = p.eval(t).unwrap();
    assert!((arriving.position.z - Parameters::serra2016().r).abs() <= 1e-12);
    assert!(arriving.velocity.z < 0.0);
    // Each bounce sends it up at e_t times its arrival speed, and without spin or
    // horizontal motion there is no friction: the regime is rolling (v_s = 0).
    for b in p.bounces() {
        assert_eq!(b.regime, BounceRegime::Rolling);
        assert_eq!(b.half, Half::Ours);
    }
}

#[test]
fn a_bounce_without_restitution_ends_the_path_rolling() {
    let mut params = Parameters::serra2016();
    params.table_restitution = 0.0;
    let s = ball([0.5, 0.7, 0.3], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    let p = HybridPath::new(&params, 0.0, &s, 2.0, &planning()).unwrap();
    assert_eq!(p.bounces().len(), 1);
    let b = p.bounces()[0];
    assert_eq!(p.end(), PathEnd::TooManyBounces { t: b.t });
    assert_eq!(p.t_end(), b.t);
    assert_eq!(b.after.velocity.z, 0.0);
    assert_eq!(p.eval(b.t).unwrap(), b.after);
}

#[test]
fn a_start_at_contact_moving_down_bounces_at_once() {
    let params = Parameters::serra2016();
    let s = ball([1.0, 0.7, params.r], [-2.0, 0.0, -1.5], [0.0, 0.0, 0.0]);
    let p = HybridPath::new(&params, 0.25, &s, 1.0, &planning()).unwrap();
    assert_eq!(p.bounces()[0].t, 0.25);
    assert_eq!(p.bounces()[0].before, s);
    assert_eq!(p.eval(0.25).unwrap(), p.bounces()[0].after);
    check_events(&p);
    // Moving up from contact: no bounce at the start.
    let up = ball([1.0, 0.7, params.r], [-2.0, 0.0, 1.5], [0.0, 0.0, 0.0]);
    let p = HybridPath::new(&params, 0.0, &up, 0.2, &planning()).unwrap();
    assert!(p.bounces().is_empty());
}

#[test]
fn rebuild_gives_the_same_path_as_new() {
    let params = Parameters::serra2016();
    let fresh = path(&serve(), 1.5, &planning());
    let mut reused = path(&short_ball(), 0.8, &planning());
    reused
        .rebuild(&params, 0.0, &serve(), 1.5, &planning())
        .unwrap();
    assert_eq!(reused.bounces(), fresh.bounces());
    assert_eq!(reused.off_table_touchdowns(), fresh.off_table_touchdowns());
    assert_eq!(reused.end(), fresh.end());
    assert_eq!(reused.stats(), fresh.stats());
    for i in 0..=150 {
        let t = 0.01 * i as f64;
        assert_eq!(reused.eval(t).unwrap(), fresh.eval(t).unwrap());
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let params = Parameters::serra2016();
    let o = planning();
    let s = serve();
    let err = |t0: f64, s: &BallState, t_end: f64| {
        HybridPath::new(&params, t0, s, t_end, &o).unwrap_err()
    };
    assert!(matches!(
        err(0.0, &s, 0.0),
        Error::InvalidTime { name: "t_end", .. }
    ));
    assert!(matches!(
        err(1.0, &s, 0.5),
        Error::InvalidTime { name: "t_end", .. }
    ));
    assert!(matches!(err(f64::NAN, &s, 1.0), Error::NonFinite { .. }));
    assert!(matches!(
        err(0.0, &s, f64::INFINITY),
        Error::NonFinite { .. }
    ));
    let mut bad = s;
    bad.spin.y = f64::NAN;
    assert!(matches!(err(0.0, &bad, 1.0), Error::NonFinite { .. }));
    let inside = ball([1.0, 0.7, 0.01], [0.0; 3], [0.0; 3]);
    assert_eq!(
        err(0.0, &inside, 1.0),
        Error::BallInsideTable { z: 0.01, r: 0.02 }
    );
    // Below the table plane off the footprint is allowed (no surface there).
    let under = ball([-0.5, 0.7, -0.3], [-1.0, 0.0, 0.0], [0.0; 3]);
    assert!(HybridPath::new(&params, 0.0, &under, 0.5, &o).is_ok());
    let mut bad_p = params;
    bad_p.table_friction = -1.0;
    assert!(matches!(
        HybridPath::new(&bad_p, 0.0, &s, 1.0, &o),
        Err(Error::InvalidParameter {
            name: "table_friction",
            ..
        })
    ));
    let p = path(&s, 1.5, &o);
    assert!(matches!(p.eval(-1e-9), Err(Error::InvalidTime { .. })));
    assert!(matches!(p.eval(1.5 + 1e-9), Err(Error::InvalidTime { .. })));
    assert!(matches!(p.eval(f64::NAN), Err(Error::NonFinite { .. })));
}

#[test]
fn a_path_beyond_the_capacity_is_a_typed_error_and_rebuild_leaves_an_empty_path() {
    // At rtol 1e-15 the long ball's 1.5 s take more steps than the capacity (at the
    // planning tolerances 74, at rtol 1e-13 about 290).
    let params = Parameters::serra2016();
    let finest = FlightOptions {
        integrator: Options {
            rtol: 1e-15,
            atol: 1e-18,
            ..FlightOptions::planning().integrator
        },
    };
    let e = HybridPath::new(&params, 0.0, &long_ball(), 1.5, &finest).unwrap_err();
    assert!(
        matches!(
            e,
            Error::PathCapacity {
                what: "dense segments",
                capacity: PATH_CAPACITY,
                ..
            }
        ),
        "{e:?}"
    );
    let mut p = path(&serve(), 1.5, &planning());
    assert!(p.rebuild(&params, 0.0, &long_ball(), 1.5, &finest).is_err());
    assert_eq!(p.t_end(), 0.0);
    assert!(p.bounces().is_empty());
    assert_eq!(p.eval(0.0).unwrap(), long_ball());
    assert!(p.eval(0.1).is_err());
    // A minute of the long ball falling past the table fits at the planning tolerances.
    let p = path(&long_ball(), 60.0, &planning());
    assert!(p.segment_count() < PATH_CAPACITY);
}

const CASES: u32 = 64;

#[test]
fn random_incoming_balls_give_consistent_paths() {
    // Balls from behind the opponent's end towards us, of all kinds: every event checked
    // (check_events), bounces over the table only, and the path's position continuous at
    // every bounce.
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[41; 32]),
    );
    let (bounced, off_table) = (Cell::new(0u32), Cell::new(0u32));
    let strategy = (
        (2.6..3.2, 0.0..1.5, 0.1..0.6f64),
        (-9.0..-2.0, -1.0..1.0, -3.0..2.0f64),
        (-150.0..150.0, -150.0..150.0, -150.0..150.0f64),
    );
    runner
        .run(&strategy, |(p, v, w)| {
            let s = ball([p.0, p.1, p.2], [v.0, v.1, v.2], [w.0, w.1, w.2]);
            let path = path(&s, 1.5, &planning());
            check_events(&path);
            if !path.bounces().is_empty() {
                bounced.set(bounced.get() + 1);
            }
            if !path.off_table_touchdowns().is_empty() {
                off_table.set(off_table.get() + 1);
            }
            for b in path.bounces() {
                let left = path.eval(b.t - 1e-9).unwrap();
                prop_assert!((left.position - b.before.position).norm() <= 20.0 * 1e-9);
            }
            Ok(())
        })
        .unwrap();
    assert!(bounced.get() >= CASES / 4, "{}", bounced.get());
    assert!(off_table.get() >= CASES / 4, "{}", off_table.get());
}

#[test]
fn the_net_spans_the_table_width_plus_its_overhang() {
    // The same low ball crossing x = 1.37 at about 0.1 m height beside the table: within
    // the net's overhang (0.1525 m each side) it hits the net, beyond it it flies past.
    let params = Parameters::serra2016();
    let low = |y: f64| ball([2.0, y, 0.27], [-3.0, 0.0, 0.3], [0.0; 3]);
    for (y, hits) in [
        (-0.1, true),
        (-0.3, false),
        (table::WIDTH + 0.1, true),
        (table::WIDTH + 0.3, false),
    ] {
        let p = path(&low(y), 0.5, &planning());
        assert!(p.bounces().is_empty());
        let (_, at_net) = p.first_plane_crossing(NET_X, Direction::Falling).unwrap();
        assert!(
            at_net.position.z > 0.05 && at_net.position.z < NET_HEIGHT,
            "{at_net:?}"
        );
        assert_eq!(
            matches!(p.end(), PathEnd::NetHit { .. }),
            hits,
            "y = {y}: {:?}",
            p.end()
        );
        assert_eq!(p.t_end() < 0.5, hits);
    }
    // Over the net at a height just above net height + r, or under the table plane by more
    // than r: no net.
    let high = ball([2.0, 0.7, 0.4], [-3.0, 0.0, 0.3], [0.0; 3]);
    let p = path(&high, 0.5, &planning());
    let (_, at_net) = p.first_plane_crossing(NET_X, Direction::Falling).unwrap();
    assert!(at_net.position.z > NET_HEIGHT + params.r);
    assert!(!matches!(p.end(), PathEnd::NetHit { .. }));
    let under = ball([2.0, -0.1, -0.05], [-3.0, 0.0, 0.0], [0.0; 3]);
    let p = path(&under, 0.5, &planning());
    assert_eq!(p.end(), PathEnd::Horizon);
}
