//! Synthetic tracks flown by `ball-dynamics` (its own flight and table bounce, independent
//! of this crate's sensitivity flights), with seeded Gaussian noise.
#![allow(dead_code)]

use ball_dynamics::bounce::table_bounce;
use ball_dynamics::flight::{StopReason, Stops, fly};
use ball_dynamics::{BallState, FlightOptions, Parameters};
use ball_estimation::Observation;
use nalgebra::Vector3;
use test_support::SplitMix64;

/// The workspace's seeded stream (test-support's SplitMix64 with Box–Muller normals), with
/// the draws these tests take.
pub struct Rng(SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    pub fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }
    pub fn normal(&mut self) -> f64 {
        self.0.normal()
    }
    pub fn normal3(&mut self) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal())
    }
}

/// The true flight from `ball` at time `times[0]`, sampled at `times`, bouncing on the
/// plane `z = table_height` (centre at `+ r`); returns the exact positions and the bounce
/// times.
pub fn true_track(
    params: &Parameters,
    table_height: f64,
    ball: &BallState,
    times: &[f64],
) -> (Vec<Observation>, Vec<f64>) {
    let opts = FlightOptions::planning();
    let stops = Stops {
        touchdown_z: Some(table_height + params.r),
        plane_x: None,
    };
    let mut state = *ball;
    let mut tc = times[0];
    let mut out = Vec::new();
    let mut bounces = Vec::new();
    for &t in times {
        loop {
            if t == tc {
                out.push(Observation::new(t, state.position));
                break;
            }
            let end = fly(params, &state, t - tc, &stops, &opts).unwrap();
            if end.reason == StopReason::Touchdown {
                tc += end.t;
                state = table_bounce(params, &end.state).unwrap();
                bounces.push(tc);
            } else {
                state = end.state;
                tc = t;
                out.push(Observation::new(t, state.position));
                break;
            }
        }
    }
    (out, bounces)
}

/// Uniform times at `rate` Hz from 0 for `n` samples.
pub fn uniform_times(rate: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 / rate).collect()
}

/// Adds N(0, σ² I) to every position.
pub fn add_noise(track: &mut [Observation], sigma: f64, rng: &mut Rng) {
    for o in track {
        o.position += rng.normal3() * sigma;
    }
}

/// A served ball over our table frame: from above the far end towards us, bouncing once.
pub fn serve(spin: Vector3<f64>) -> BallState {
    BallState::new(
        Vector3::new(2.6, 0.75, 0.35),
        Vector3::new(-5.5, 0.1, 0.3),
        spin,
    )
}
