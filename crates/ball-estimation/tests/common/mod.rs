//! Synthetic tracks flown by `ball-dynamics` (its own flight and table bounce, independent
//! of this crate's sensitivity flights), with seeded Gaussian noise.
#![allow(dead_code)]

use ball_dynamics::bounce::table_bounce;
use ball_dynamics::flight::{StopReason, Stops, fly};
use ball_dynamics::{BallState, FlightOptions, Parameters};
use ball_estimation::Observation;
use nalgebra::Vector3;

/// SplitMix64 (Steele, Lea, Flood 2014) with Box–Muller normals: a seeded stream.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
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
