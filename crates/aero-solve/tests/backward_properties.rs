//! The backward solution over random requests: it converges from Liu's guess and lands
//! (checked by an independent flight); requests it cannot solve come back as typed errors,
//! never as a silent bad answer; garbage input never panics.

mod common;

use std::cell::Cell;

use aero_solve::{BackwardOptions, BackwardRequest, Error, backward, liu_backward};
use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
use common::{request, runner};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Reference flights at rtol 1e-13: global error ≈ 1e-12 m on these ≤ 1 s flights, and
/// ≈ 1e-11 m where they cross a kink of f unsplit (ball-dynamics does not split).
fn tight() -> FlightOptions {
    FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    }
}

/// What may separate the solver's landing error (a planning flight, rtol 1e-10, split at
/// the kinks: error ≲ 1e-10 m, the DOPRI5 global error ≈ rtol × the 3 m state scale, with
/// margin) from the reference flight's (≲ 1e-11 m).
const FLIGHT_ERROR: f64 = 1e-10 + 1e-11;

/// An independent check of a solution: the spin recomputed by the reset map's rule from
/// the returned velocity, and a ball-dynamics flight at rtol 1e-13.
fn independent_miss(params: &Parameters, req: &BackwardRequest, v: &Vector3<f64>) -> f64 {
    let w_x = reset_map::post_impact_spin_x(
        &req.velocity_before,
        &req.spin_before,
        v,
        req.spin_after_y,
        req.spin_after_z,
    )
    .unwrap();
    let spin = Vector3::new(w_x, req.spin_after_y, req.spin_after_z);
    let (end, _) = propagate(
        params,
        &BallState::new(req.impact_position, *v, spin),
        req.flight_time,
        &tight(),
    )
    .unwrap();
    (end.position - req.target).norm()
}

#[test]
fn random_reachable_requests_converge_from_liu_and_land() {
    let params = Parameters::serra2016();
    let ran = Cell::new(0u32);
    let most_iterations = Cell::new(0usize);
    runner("random_requests", 128, 21)
        .run(&request(), |req| {
            {
                let method = "LM";
                let opts = BackwardOptions {
                    ..BackwardOptions::default()
                };
                let sol = backward(&params, &req, &opts);
                prop_assert!(sol.is_ok(), "{method:?}: {:?} for {req:?}", sol.err());
                let sol = sol.unwrap();
                prop_assert!(sol.landing_error <= 1e-9);
                let miss = independent_miss(&params, &req, &sol.velocity_after);
                prop_assert!(
                    miss <= 1e-9 + FLIGHT_ERROR,
                    "{method:?}: independent miss {miss:e}"
                );
                prop_assert_eq!(sol.spin_after.y, req.spin_after_y);
                prop_assert_eq!(sol.spin_after.z, req.spin_after_z);
                most_iterations.set(most_iterations.get().max(sol.iterations));
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), 128);
    // Quadratic convergence from a centimetre-scale guess: a handful of iterations.
    assert!(most_iterations.get() <= 6, "{}", most_iterations.get());
}

/// Requests built to be solvable: a random post-impact velocity (any direction a return
/// can have, landing anywhere) flown at rtol 1e-13 gives the target. The solver must find
/// that velocity again, to the landing tolerance mapped through the Jacobian:
/// |Δv| ≤ (1e-9 + FLIGHT_ERROR) / σ_min(∂p/∂v⁺).
#[test]
fn constructed_requests_give_back_their_velocity() {
    let params = Parameters::serra2016();
    let ran = Cell::new(0u32);
    let strategy = (request(), (2.0..10.0f64, -1.5..1.5f64, -1.0..5.0f64));
    runner("constructed_requests", 64, 22)
        .run(&strategy, |(base, (vx, vy, vz))| {
            let v_true = Vector3::new(vx, vy, vz);
            let w_x = reset_map::post_impact_spin_x(
                &base.velocity_before,
                &base.spin_before,
                &v_true,
                base.spin_after_y,
                base.spin_after_z,
            )
            .unwrap();
            let spin = Vector3::new(w_x, base.spin_after_y, base.spin_after_z);
            let start = BallState::new(base.impact_position, v_true, spin);
            let (end, _) = propagate(&params, &start, base.flight_time, &tight()).unwrap();
            let req = BackwardRequest {
                target: end.position,
                ..base
            };
            let sol = backward(&params, &req, &BackwardOptions::default());
            prop_assert!(sol.is_ok(), "{:?} for {req:?}", sol.err());
            let sol = sol.unwrap();
            let sigma_min = sol.jacobian.svd(false, false).singular_values.min();
            let bound = (1e-9 + FLIGHT_ERROR) / sigma_min;
            let err = (sol.velocity_after - v_true).norm();
            prop_assert!(err <= bound, "|Δv| = {err:e} > {bound:e}");
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), 64);
}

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

#[test]
fn iteration_cap_is_not_converged_with_the_best_residual() {
    {
        let method = "LM";
        let opts = BackwardOptions {
            max_iterations: 1,
            ..BackwardOptions::default()
        };
        match backward(&Parameters::serra2016(), &sec_6_1(), &opts) {
            Err(Error::NotConverged {
                iterations,
                residual,
                tolerance,
                ..
            }) => {
                assert_eq!(iterations, 1);
                assert_eq!(tolerance, 1e-9);
                // One Newton step from the 4 cm Liu guess: 8e-5 m.
                assert!(residual > 1e-5 && residual < 1e-3, "{residual:e}");
            }
            other => panic!("{method:?}: {other:?}"),
        }
    }
}

#[test]
fn speed_limit_gives_too_fast() {
    // Sec. 6.1 needs |v+| = 4.56 m/s.
    let opts = BackwardOptions {
        max_speed: 3.0,
        ..BackwardOptions::default()
    };
    match backward(&Parameters::serra2016(), &sec_6_1(), &opts) {
        Err(Error::TooFast { speed, limit }) => {
            assert_eq!(limit, 3.0);
            assert!(speed > 3.0);
        }
        other => panic!("{other:?}"),
    }
    // A generous limit changes nothing.
    let opts = BackwardOptions {
        max_speed: 30.0,
        ..BackwardOptions::default()
    };
    assert!(backward(&Parameters::serra2016(), &sec_6_1(), &opts).is_ok());
}

#[test]
fn target_needing_a_singular_spin_is_unreachable() {
    // The target is almost straight below the impact point and the ball arrives almost
    // vertically, so v⁺_x ≈ v⁻_x: with sidespin wanted, ṽᵀω̃ = 0 then asks for ω_x⁺ of
    // order ω̃_z ṽ_z / ṽ_x → ∞, whose lift throws the ball off. No velocity near Liu's
    // guess lands; both iterations must say so, not return a miss.
    let req = BackwardRequest {
        impact_position: Vector3::new(0.0, 0.7, 0.3),
        velocity_before: Vector3::new(-0.1, 0.0, -1.0),
        spin_before: Vector3::zeros(),
        spin_after_y: 150.0,
        spin_after_z: 100.0,
        target: Vector3::new(-0.05, 0.7, 0.02),
        flight_time: 0.5,
    };
    {
        let method = "LM";
        let opts = BackwardOptions {
            ..BackwardOptions::default()
        };
        match backward(&Parameters::serra2016(), &req, &opts) {
            Err(
                e @ Error::Unreachable {
                    residual,
                    iterations,
                    ..
                },
            ) => {
                assert!(residual > 1e-2, "{residual}");
                assert!(iterations < opts.max_iterations);
                assert!(e.to_string().contains("unreachable"), "{e}");
            }
            other => panic!("{method:?}: {other:?}"),
        }
    }
    // Without the sidespin the same geometry is an ordinary return.
    let plain = BackwardRequest {
        spin_after_z: 0.0,
        ..req
    };
    assert!(
        backward(
            &Parameters::serra2016(),
            &plain,
            &BackwardOptions::default()
        )
        .is_ok()
    );
}

#[test]
fn tolerance_below_the_flights_accuracy_is_refused() {
    let opts = BackwardOptions {
        landing_tolerance: 1e-15,
        ..BackwardOptions::default()
    };
    assert!(matches!(
        backward(&Parameters::serra2016(), &sec_6_1(), &opts),
        Err(Error::InvalidInput {
            name: "landing_tolerance",
            ..
        })
    ));
    // At the floor it still converges (the computed miss goes far below 1e-12).
    let opts = BackwardOptions {
        landing_tolerance: aero_solve::MIN_LANDING_TOLERANCE,
        ..BackwardOptions::default()
    };
    let sol = backward(&Parameters::serra2016(), &sec_6_1(), &opts).unwrap();
    assert!(sol.landing_error <= 1e-12);
}

#[test]
fn singular_spin_rule_is_a_spin_rule_error() {
    // v⁻_x equal to Liu's v⁺_x: ṽ_x = 0, so ṽᵀω̃ = 0 does not fix ω_x⁺.
    let params = Parameters::serra2016();
    let mut req = sec_6_1();
    req.velocity_before.x = liu_backward(
        &params,
        &BackwardRequest {
            velocity_before: Vector3::new(-1.0, 0.0, 0.0),
            ..req
        },
    )
    .unwrap()
    .velocity_after
    .x;
    match backward(&params, &req, &BackwardOptions::default()) {
        Err(Error::SpinRule(reset_map::Error::ZeroVelocityChangeX { .. })) => {}
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        liu_backward(&params, &req),
        Err(Error::SpinRule(
            reset_map::Error::ZeroVelocityChangeX { .. }
        ))
    ));
}

#[test]
fn invalid_inputs_are_typed_errors_naming_the_quantity() {
    let params = Parameters::serra2016();
    let opts = BackwardOptions::default();
    let mut req = sec_6_1();
    req.target.y = f64::NAN;
    let e = backward(&params, &req, &opts).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NonFiniteInput {
                quantity: "target",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("target"));

    let mut req = sec_6_1();
    req.flight_time = 0.0;
    let e = backward(&params, &req, &opts).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidInput {
                name: "flight_time",
                ..
            }
        ),
        "{e}"
    );

    let bad = Parameters {
        m: -1.0,
        ..Parameters::serra2016()
    };
    let e = backward(&bad, &sec_6_1(), &opts).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Ball(ball_dynamics::Error::InvalidParameter { name: "m", .. })
        ),
        "{e}"
    );

    for (opts, name) in [
        (
            BackwardOptions {
                landing_tolerance: 0.0,
                ..opts
            },
            "landing_tolerance",
        ),
        (
            BackwardOptions {
                max_iterations: 0,
                ..opts
            },
            "max_iterations",
        ),
        (
            BackwardOptions {
                max_speed: f64::NAN,
                ..opts
            },
            "max_speed",
        ),
    ] {
        match backward(&params, &sec_6_1(), &opts) {
            Err(Error::InvalidInput { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {other:?}"),
        }
    }
    let mut bad_flight = opts;
    bad_flight.jacobian_integrator.rtol = -1.0;
    assert!(matches!(
        backward(&params, &sec_6_1(), &bad_flight),
        Err(Error::Integration(rk45::Error::InvalidOption {
            name: "rtol",
            ..
        }))
    ));
}

/// Any f64 in any field (NaN, ±∞, huge, tiny): an answer with finite values or a typed
/// error, never a panic.
#[test]
fn garbage_never_panics() {
    let params = Parameters::serra2016();
    let wild = prop_oneof![
        4 => -20.0..20.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(0.0),
        1 => -1e-300..1e-300f64,
    ];
    let ran = Cell::new(0u32);
    let strategy = (proptest::collection::vec(wild, 14), any::<bool>());
    runner("garbage", 128, 23)
        .run(&strategy, |(x, _)| {
            let req = BackwardRequest {
                impact_position: Vector3::new(x[0], x[1], x[2]),
                velocity_before: Vector3::new(x[3], x[4], x[5]),
                spin_before: Vector3::new(x[6] * 10.0, x[7] * 10.0, x[8] * 10.0),
                spin_after_y: x[9] * 10.0,
                spin_after_z: x[10] * 10.0,
                target: Vector3::new(x[11], x[12], 0.02),
                flight_time: x[13].abs() / 10.0,
            };
            let opts = BackwardOptions {
                ..BackwardOptions::default()
            };
            if let Ok(sol) = backward(&params, &req, &opts) {
                prop_assert!(sol.velocity_after.iter().all(|v| v.is_finite()));
                prop_assert!(sol.spin_after.iter().all(|v| v.is_finite()));
                prop_assert!(sol.landing_error <= 1e-9);
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), 128);
}
