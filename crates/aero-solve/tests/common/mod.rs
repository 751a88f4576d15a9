//! Helpers shared by the integration tests.
#![allow(dead_code)]

use aero_solve::BackwardRequest;
use ball_dynamics::BallState;
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, RngSeed, TestRunner};

/// The reference files and the seeded stream of every crate's tests.
#[allow(unused_imports)] // Each test binary uses a different subset.
pub use test_support::{SplitMix64, reference_json as shared, vec3};

/// A seeded runner with `cases` cases whose failures are persisted in
/// `proptest-regressions/<name>.txt` (committed), replayed first on the next run.
pub fn runner(name: &str, cases: u32, seed: u64) -> TestRunner {
    let path: &'static str = Box::leak(
        format!(
            "{}/proptest-regressions/{name}.txt",
            env!("CARGO_MANIFEST_DIR")
        )
        .into_boxed_str(),
    );
    TestRunner::new(Config {
        cases,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(path))),
        max_global_rejects: 4 * cases,
        ..Config::default()
    })
}

/// Random return requests: impact near our end, target on the opponent's court, flight
/// 0.35-1 s, spins up to 150 rad/s per component (sidespin included, so flights cross the
/// kinks of f).
pub fn request() -> impl Strategy<Value = BackwardRequest> {
    (
        (-0.3..0.3f64, 0.2..1.3f64, 0.1..0.6f64),
        (-6.0..-1.0f64, -1.0..1.0f64, -4.0..2.0f64),
        proptest::array::uniform3(-150.0..150.0f64),
        (-150.0..150.0f64, -150.0..150.0f64),
        (1.5..2.7f64, 0.05..1.475f64),
        0.35..1.0f64,
    )
        .prop_map(|(p, v, w, (wy, wz), (tx, ty), t)| BackwardRequest {
            impact_position: Vector3::new(p.0, p.1, p.2),
            velocity_before: Vector3::new(v.0, v.1, v.2),
            spin_before: Vector3::from(w),
            spin_after_y: wy,
            spin_after_z: wz,
            target: Vector3::new(tx, ty, 0.02),
            flight_time: t,
        })
}

/// A 0.93 s return with strong sidespin whose d = v_x ω_y − v_y ω_x changes sign twice
/// (found by the solver's random tests, where the unsplit flight stalled it at 1.3e-9 m):
/// the start state and the flight time.
pub fn kinky() -> (BallState, f64) {
    (
        BallState::new(
            Vector3::new(0.20987228879676362, 0.5837163040322293, 0.5216743352583497),
            Vector3::new(1.708157715624547, 1.0301169059917052, 4.276772009508107),
            Vector3::new(142.95186461398274, 81.62892646474046, 28.80414444084053),
        ),
        0.9342153198848284,
    )
}
