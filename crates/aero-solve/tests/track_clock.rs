//! The track fit on any clock: the same exact track, its timestamps shifted so that the
//! first measurement falls just before (or after) t = 0, must fit as it does at t = 0.
//!
//! Regression (found by the workspace's field fuzzing): with the first
//! measurement at t = −1e-6 s the backward flight over the track ended a step at
//! t0 + h, an ulp past t_end = −1e-6 s, and the measurement loop of the normal equations,
//! which waited for a step ending at or before the first measurement's time, asked the
//! finished stepper for its step again and again without end.

use aero_solve::{Measurement, TrackOptions, fit_track, forward_from_state};
use ball_dynamics::{BallState, Parameters};
use nalgebra::Vector3;

#[test]
fn shifted_clocks_fit_like_the_unshifted_one() {
    let params = Parameters::serra2016();
    // The seed paper's Sec. 6.1 ball, measured every 20 ms for 0.1 s.
    let s0 = BallState::new(
        Vector3::new(1.2, 0.7, 0.9),
        Vector3::new(-3.0, 0.2, 1.5),
        Vector3::new(0.0, 150.0, 0.0),
    );
    let truth: Vec<BallState> = (0..6)
        .map(|k| forward_from_state(&params, &s0, 0.02 * k as f64).unwrap())
        .collect();
    let opts = TrackOptions::new(2e-3, 0.05);
    let mut fitted = 0;
    // The first measurement's time: shifts of a few ulp of the later times up to a
    // millisecond, both signs (−1e-6 s and −3.84e-10 s looped before the fix).
    for first in [
        0.0,
        -1e-6,
        -3.839662889362247e-10,
        -1e-9,
        -1e-3,
        1e-10,
        1e-7,
        -5e-324,
    ] {
        let track: Vec<Measurement> = truth
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let t = if k == 0 { first } else { 0.02 * k as f64 };
                Measurement::state(t, s.position, s.velocity)
            })
            .collect();
        let fit = fit_track(&params, &track, &s0.spin, &opts).unwrap();
        assert_eq!(fit.time, 0.1);
        // The first measurement is off its true time by at most 1 ms, so off the flight
        // by ≈ 3 mm (|v| ≈ 3.4 m/s) at σ = 2 mm: the fitted state at the last measurement
        // moves by a fraction of that (the other five are exact).
        let d = (fit.state.position - truth[5].position).norm();
        assert!(d < 3e-3, "first measurement at {first} s: fit off by {d} m");
        fitted += 1;
    }
    assert_eq!(fitted, 8);
}
