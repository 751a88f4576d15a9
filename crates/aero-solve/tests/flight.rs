//! Flights split at the kinks of f: the same as ball-dynamics without sidespin, accurate
//! and smooth in the initial state with it.

mod common;

use aero_solve::flight::propagate;
use ball_dynamics::{BallState, FlightOptions, Parameters};
use common::kinky;
use nalgebra::Vector3;

fn tight() -> FlightOptions {
    FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    }
}

#[test]
fn without_sidespin_it_is_ball_dynamics_propagate() {
    let p = Parameters::serra2016();
    let s = BallState::new(
        Vector3::new(-0.14, 0.79, 0.48),
        Vector3::new(4.05, 0.02, 2.1),
        Vector3::new(-5.2, -100.0, 0.0),
    );
    for t in [0.6, -0.3] {
        let (a, sa) = propagate(&p, &s, t, &FlightOptions::planning()).unwrap();
        let (b, sb) = ball_dynamics::propagate(&p, &s, t, &FlightOptions::planning()).unwrap();
        assert_eq!(a, b);
        assert_eq!(sa, sb);
    }
}

#[test]
fn the_kinky_flight_crosses_two_kinks() {
    let (s, t) = kinky();
    let p = Parameters::serra2016();
    let d = |s: &BallState| s.velocity.x * s.spin.y - s.velocity.y * s.spin.x;
    let signs: Vec<bool> = (0..=20)
        .map(|k| d(&propagate(&p, &s, t * k as f64 / 20.0, &tight()).unwrap().0) > 0.0)
        .collect();
    let changes = signs.windows(2).filter(|w| w[0] != w[1]).count();
    assert_eq!(changes, 2);
}

#[test]
fn split_flight_is_accurate_across_kinks() {
    // Against the same flight at rtol 1e-13 (≈ 1e-12 m), the planning flight split at
    // the kinks is within the 1e-10 m a smooth flight of this length gets.
    let (s, t) = kinky();
    let p = Parameters::serra2016();
    let (a, _) = propagate(&p, &s, t, &FlightOptions::planning()).unwrap();
    let (b, _) = propagate(&p, &s, t, &tight()).unwrap();
    let err = (a.position - b.position).norm();
    let (c, _) = ball_dynamics::propagate(&p, &s, t, &FlightOptions::planning()).unwrap();
    eprintln!(
        "split planning flight error {err:.2e} m; unsplit {:.2e} m",
        (c.position - b.position).norm()
    );
    assert!(err < 1e-10, "{err:e}");
    // Backward and forward again: back to the start.
    let (back, _) = propagate(&p, &a, -t, &FlightOptions::planning()).unwrap();
    assert!((back.position - s.position).norm() < 1e-9);
    assert!((back.velocity - s.velocity).norm() < 1e-9);
}

#[test]
fn split_flight_is_smooth_in_the_initial_velocity() {
    // The landing point under 2e-10 m/s steps of v: the second differences of a smooth
    // map are O(h²) ≈ 1e-20 m; what remains is the integration's step-size switching,
    // which must stay far below the solver's 1e-9 m tolerance (unsplit: ±3 nm).
    let (s, t) = kinky();
    let p = Parameters::serra2016();
    let dir = Vector3::new(1.0, 0.7, -0.4) * 2e-10;
    let land = |k: f64| {
        let moved = BallState {
            velocity: s.velocity + dir * k,
            ..s
        };
        propagate(&p, &moved, t, &FlightOptions::planning())
            .unwrap()
            .0
            .position
    };
    let pts: Vec<Vector3<f64>> = (-3..=3).map(|k| land(k as f64)).collect();
    for w in pts.windows(3) {
        let second = (w[0] - 2.0 * w[1] + w[2]).norm();
        assert!(second < 2e-11, "second difference {second:e}");
    }
}

#[test]
fn split_flight_error_follows_the_tolerance() {
    // DOPRI5's global error on a smooth flight is ≲ rtol × the state scale (≈ 3 m here).
    // Across a kink that holds only if the crossing time is found on the accurate
    // trajectory: located on a coarse flight or a straddling step's dense output it is
    // ≈ 1e-6 s off, and the error jumps to nanometres at some tolerances (3.6e-9 m at
    // rtol 3e-10 in an earlier version).
    let (s, t) = kinky();
    let p = Parameters::serra2016();
    let (reference, _) = propagate(&p, &s, t, &tight()).unwrap();
    for rtol in [1e-10, 2e-10, 3e-10, 5e-10, 1e-9, 1e-8] {
        let opts = FlightOptions {
            integrator: rk45::Options {
                rtol,
                atol: 1e-10,
                ..rk45::Options::default()
            },
        };
        let (a, _) = propagate(&p, &s, t, &opts).unwrap();
        let err = (a.position - reference.position).norm();
        assert!(err <= 3.0 * rtol, "rtol {rtol:e}: error {err:e}");
    }
}
