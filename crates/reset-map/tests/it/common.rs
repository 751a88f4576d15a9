//! Generators and helpers shared by the property tests.
#![allow(dead_code)]

use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, RngSeed, TestRunner};
use reset_map::{BallTwist, InverseRequest, PaddleParameters, PaddleState};
use std::f64::consts::PI;

/// Cases per property: modest, so the suite stays fast on two cores (brief).
pub const CASES: u32 = 256;

/// A seeded runner whose failures are persisted in `regressions` (a path under the
/// crate's `proptest-regressions/`, committed), so that a failing case is replayed first on
/// the next run.
pub fn runner(regressions: &'static str, seed: u64) -> TestRunner {
    TestRunner::new(Config {
        cases: CASES,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(regressions))),
        // The conditioning filters below reject well under 20% of draws.
        max_global_rejects: 4 * CASES,
        ..Config::default()
    })
}

/// A vector of length in `[0, max]` with a direction uniform on the sphere.
pub fn vector_in_ball(max: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..=1.0f64, 0.0..(2.0 * PI), 0.0..=1.0f64).prop_map(move |(u, az, s)| {
        let rho = (1.0 - u * u).sqrt();
        Vector3::new(rho * az.cos(), rho * az.sin(), u) * (max * s)
    })
}

/// `R_Y(θ) R_X(φ)` built with nalgebra's axis-angle constructor (independent of the
/// crate's own assembly).
pub fn rotation_yx(theta: f64, phi: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), theta)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), phi)
}

/// A physical impact: ball speed ≤ 10 m/s, spin ≤ 200 rad/s, paddle speed ≤ 10 m/s, any
/// normal flipped to face the ball (`n·(v⁻ − v_P) < 0`), any rotation about the normal.
#[derive(Debug, Clone)]
pub struct Impact {
    pub before: BallTwist,
    pub paddle: PaddleState,
}

impl Impact {
    pub fn normal(&self) -> Vector3<f64> {
        self.paddle.orientation * Vector3::z()
    }
}

/// The regressions file of property `name` (an absolute path in the crate).
macro_rules! regressions {
    ($name:literal) => {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/proptest-regressions/",
            $name,
            ".txt"
        )
    };
}

pub fn physical_impact() -> impl Strategy<Value = Impact> {
    (
        vector_in_ball(10.0),
        vector_in_ball(200.0),
        vector_in_ball(10.0),
        -PI..PI,
        -PI / 2.0..=PI / 2.0,
        -PI..PI,
    )
        .prop_map(|(v, w, v_p, theta, phi, psi)| {
            let mut orientation = rotation_yx(theta, phi);
            if (orientation * Vector3::z()).dot(&(v - v_p)) > 0.0 {
                // Face the ball: n → −n is θ → θ + π, φ → −φ.
                orientation = rotation_yx(theta + PI, -phi);
            }
            let orientation = orientation * Rotation3::from_axis_angle(&Vector3::z_axis(), psi);
            Impact {
                before: BallTwist {
                    velocity: v,
                    spin: w,
                },
                paddle: PaddleState {
                    orientation,
                    velocity: v_p,
                },
            }
        })
}

/// The velocity scale of an impact or request (m/s): every velocity and `r ω` term that
/// enters the map. Rounding errors are relative to it.
pub fn velocity_scale(
    p: &PaddleParameters,
    v_minus: &Vector3<f64>,
    omega_minus: &Vector3<f64>,
    v_plus: &Vector3<f64>,
    v_paddle: &Vector3<f64>,
) -> f64 {
    v_minus.norm() + v_plus.norm() + v_paddle.norm() + p.r * omega_minus.norm()
}

/// A request drawn in the space of requests: `v⁻`, `v⁺` of speed ≤ 10 m/s, `ω⁻` ≤ 200 rad/s,
/// and the wanted `(Δω_y, Δω_z) = k t* (cos β, sin β)`, where `t*` puts `|Δω|` (with `Δω_x`
/// from `Δvᵀ Δω = 0`) exactly on the reachable limit `e_c |Δv|`. `k < 1` is reachable,
/// `k > 1` is not. Also returns `k`.
pub fn request_with_reach(
    p: PaddleParameters,
    k: std::ops::RangeInclusive<f64>,
) -> impl Strategy<Value = (InverseRequest, f64)> {
    (
        vector_in_ball(10.0),
        vector_in_ball(200.0),
        vector_in_ball(10.0),
        0.0..(2.0 * PI),
        k,
    )
        .prop_filter(
            "dv_x well away from 0: the x-spin rule divides by it",
            |(v_m, _, v_p, _, _)| {
                let dv = v_p - v_m;
                dv.x.abs() >= 0.05 * dv.norm() && dv.norm() >= 0.5
            },
        )
        .prop_map(move |(v_m, w_m, v_p, beta, k)| {
            let dv = v_p - v_m;
            let (uy, uz) = (beta.cos(), beta.sin());
            let ux = -(dv.y * uy + dv.z * uz) / dv.x;
            let t_star = p.e_c() * dv.norm() / (ux * ux + 1.0).sqrt();
            let t = k * t_star;
            (
                InverseRequest {
                    velocity_before: v_m,
                    spin_before: w_m,
                    velocity_after: v_p,
                    spin_after_y: w_m.y + t * uy,
                    spin_after_z: w_m.z + t * uz,
                },
                k,
            )
        })
}
