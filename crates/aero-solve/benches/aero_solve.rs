//! Timing and allocation counts of the aerodynamic solutions.
//!
//! Run with `cargo bench -p aero-solve`. The allocation columns must read 0 for every
//! solver call (the track benches build their track outside the timed closure).

use aero_solve::{
    BackwardOptions, BackwardRequest, Measurement, TrackOptions, backward, fit_track, forward,
    landing, liu_backward,
};
use ball_dynamics::{BallState, FlightOptions, Parameters};
use divan::{AllocProfiler, Bencher, black_box};
use nalgebra::Vector3;

#[global_allocator]
static ALLOC: AllocProfiler = AllocProfiler::system();

fn main() {
    divan::main();
}

/// The seed paper's Sec. 6.1 request (its printed impact state).
fn sec_6_1() -> BackwardRequest {
    BackwardRequest {
        impact_position: Vector3::new(-0.1394, 0.7892, 0.4820),
        velocity_before: Vector3::new(-2.4156, 0.1570, -2.9788),
        spin_before: Vector3::new(0.0, 150.0, 0.0),
        spin_after_y: -100.0,
        spin_after_z: 0.0,
        target: Vector3::new(1.9, 0.8, 0.02),
        flight_time: 0.6,
    }
}

/// The moving-paddle example (`shared/reference/moving-paddle-example*.json`): sidespin,
/// so the flights are split at the kinks of f.
fn moving_paddle() -> BackwardRequest {
    BackwardRequest {
        impact_position: Vector3::new(-0.14531386272948502, 0.6406632700520796, 0.5206122719890128),
        velocity_before: Vector3::new(-2.2296905903408284, 0.11620255777634, -1.668230985149827),
        spin_before: Vector3::new(-0.8118856704497492, -36.90059527699626, 9.446157938989304),
        spin_after_y: -37.00751214070621,
        spin_after_z: 31.813960504087063,
        target: Vector3::new(2.1339300423596206, 0.5078464922257895, 0.02),
        flight_time: 0.6240507695425825,
    }
}

#[divan::bench]
fn backward_sec_6_1_lm(bencher: Bencher) {
    let params = Parameters::serra2016();
    let req = sec_6_1();
    let opts = BackwardOptions::default();
    bencher.bench(|| backward(black_box(&params), black_box(&req), black_box(&opts)).unwrap());
}

#[divan::bench]
fn backward_moving_paddle_lm(bencher: Bencher) {
    let params = Parameters::serra2016();
    let req = moving_paddle();
    let opts = BackwardOptions::default();
    bencher.bench(|| backward(black_box(&params), black_box(&req), black_box(&opts)).unwrap());
}

/// A replan's backward solution: the Sec. 6.1 request with the impact point moved by
/// 1.6 mm and its velocity by 4 mm/s (the closed loop's typical change between consecutive
/// estimates), cold (Liu's guess), warm from the previous `v⁺`, and warm from the previous
/// `v⁺` corrected by the previous Jacobian with chord steps (what the planner's replan
/// does).
fn replan_case() -> (BackwardRequest, aero_solve::BackwardSolution, Vector3<f64>) {
    let params = Parameters::serra2016();
    let first = backward(&params, &sec_6_1(), &BackwardOptions::default()).unwrap();
    let mut req = sec_6_1();
    let dp = Vector3::new(1.2e-3, -0.8e-3, 0.6e-3);
    req.impact_position += dp;
    req.velocity_before += Vector3::new(3e-3, -2e-3, 2e-3);
    (req, first, dp)
}

#[divan::bench(args = ["cold", "previous", "corrected_chord"])]
fn backward_replan_sec_6_1(bencher: Bencher, start: &str) {
    let params = Parameters::serra2016();
    let (req, first, dp) = replan_case();
    let opts = match start {
        "cold" => BackwardOptions::default(),
        "previous" => BackwardOptions {
            initial_guess: Some(first.velocity_after),
            ..BackwardOptions::default()
        },
        _ => BackwardOptions {
            initial_guess: Some(first.velocity_after - first.jacobian.lu().solve(&dp).unwrap()),
            initial_jacobian: Some(first.jacobian),
            ..BackwardOptions::default()
        },
    };
    bencher.bench(|| backward(black_box(&params), black_box(&req), black_box(&opts)).unwrap());
}

#[divan::bench]
fn liu_backward_sec_6_1(bencher: Bencher) {
    let params = Parameters::serra2016();
    let req = sec_6_1();
    bencher.bench(|| liu_backward(black_box(&params), black_box(&req)).unwrap());
}

#[divan::bench]
fn landing_with_jacobian_sec_6_1(bencher: Bencher) {
    let params = Parameters::serra2016();
    let req = sec_6_1();
    let v = Vector3::new(4.0516, 0.0214, 2.0984);
    let flight = FlightOptions::planning();
    bencher.bench(|| landing(black_box(&params), black_box(&req), black_box(&v), &flight).unwrap());
}

/// The Sec. 6.1 incoming ball seen at 100 Hz for 0.3 s (31 exact positions).
fn track() -> Vec<Measurement> {
    let params = Parameters::serra2016();
    let s0 = BallState::new(
        Vector3::new(1.2, 0.7, 0.9),
        Vector3::new(-3.0, 0.2, 1.5),
        Vector3::new(0.0, 150.0, 0.0),
    );
    (0..=30)
        .map(|k| {
            let t = 0.01 * k as f64;
            let s = aero_solve::forward_from_state(&params, &s0, t).unwrap();
            Measurement::position(t, s.position)
        })
        .collect()
}

#[divan::bench]
fn fit_track_31_positions(bencher: Bencher) {
    let params = Parameters::serra2016();
    let track = track();
    let spin = Vector3::new(0.0, 150.0, 0.0);
    let opts = TrackOptions::new(2e-3, 0.05);
    bencher.bench(|| fit_track(black_box(&params), black_box(&track), &spin, &opts).unwrap());
}

#[divan::bench]
fn forward_31_positions_to_impact(bencher: Bencher) {
    let params = Parameters::serra2016();
    let track = track();
    let spin = Vector3::new(0.0, 150.0, 0.0);
    let opts = TrackOptions::new(2e-3, 0.05);
    bencher.bench(|| forward(black_box(&params), black_box(&track), &spin, 0.5, &opts).unwrap());
}

#[divan::bench]
fn forward_one_state_to_impact(bencher: Bencher) {
    let params = Parameters::serra2016();
    let track = [Measurement::state(
        0.0,
        Vector3::new(1.2, 0.7, 0.9),
        Vector3::new(-3.0, 0.2, 1.5),
    )];
    let spin = Vector3::new(0.0, 150.0, 0.0);
    let opts = TrackOptions::new(2e-3, 0.05);
    bencher.bench(|| forward(black_box(&params), black_box(&track), &spin, 0.5, &opts).unwrap());
}

/// Not a solver: one 16-byte allocation, to show the `alloc` rows divan prints for a
/// benchmark that allocates. The solver benchmarks print none: they allocate nothing.
#[divan::bench]
fn reference_one_allocation() -> Vec<u8> {
    vec![0u8; black_box(16)]
}
