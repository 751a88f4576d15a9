//! The warm start of the backward solution (`BackwardOptions::initial_guess`, for
//! replanning): from the previous answer it converges to the same solution as the cold
//! start from Liu's guess, with fewer iterations; a guess that fails falls back to the cold
//! path and gives the cold answer.

mod common;

use std::cell::Cell;

use aero_solve::{BackwardOptions, BackwardRequest, BackwardSolution, WarmStart, backward};
use ball_dynamics::Parameters;
use common::{request, runner, shared, vec3};
use nalgebra::Vector3;
use proptest::prelude::*;

fn sec_6_1() -> BackwardRequest {
    let scenario = shared("paper-6-1.json");
    let expected = shared("paper-6-1-expected.json");
    BackwardRequest {
        impact_position: vec3(&expected["impact_ball_position"]),
        velocity_before: vec3(&expected["impact_ball_velocity_before"]),
        spin_before: vec3(&scenario["ball"]["spin"]),
        spin_after_y: -100.0,
        spin_after_z: 0.0,
        target: vec3(&scenario["target"]["position"]),
        flight_time: 0.6,
    }
}

fn warm(v: Vector3<f64>) -> BackwardOptions {
    BackwardOptions {
        initial_guess: Some(v),
        ..BackwardOptions::default()
    }
}

/// How far apart two solutions of the same request may be: both land within their
/// landing errors `e₁`, `e₂` of the target, so to first order `|Δv⁺| ≤ ‖J⁻¹‖₂ (e₁ + e₂)`
/// with `J = ∂p(T)/∂v⁺`; a factor 2 covers the Jacobian's change over the step (it is
/// taken one Newton step from the answer) and the flights' 1e-11 m noise.
fn same_solution_bound(a: &BackwardSolution, b: &BackwardSolution) -> f64 {
    let inv_norm = a.jacobian.try_inverse().unwrap().norm(); // Frobenius ≥ spectral
    2.0 * inv_norm * (a.landing_error + b.landing_error + 2e-11)
}

/// The impact state of a replan: the request moved by a refinement of the estimate.
fn refined(req: &BackwardRequest, dp: Vector3<f64>, dv: Vector3<f64>) -> BackwardRequest {
    BackwardRequest {
        impact_position: req.impact_position + dp,
        velocity_before: req.velocity_before + dv,
        ..*req
    }
}

#[test]
fn the_answer_as_guess_is_returned_after_one_flight() {
    let params = Parameters::serra2016();
    let req = sec_6_1();
    let cold = backward(&params, &req, &BackwardOptions::default()).unwrap();
    assert_eq!(cold.warm_start, WarmStart::NotGiven);
    let again = backward(&params, &req, &warm(cold.velocity_after)).unwrap();
    assert_eq!(again.warm_start, WarmStart::Converged);
    assert_eq!(again.velocity_after, cold.velocity_after);
    assert_eq!(again.spin_after, cold.spin_after);
    assert_eq!(again.iterations, 0);
    assert_eq!(again.stats.residual_flights, 1);
    assert_eq!(again.stats.jacobian_flights, 0);
    eprintln!(
        "Sec. 6.1: cold {} iterations, {} residual + {} Jacobian flights; warm from the \
         answer: 0 iterations, 1 flight",
        cold.iterations, cold.stats.residual_flights, cold.stats.jacobian_flights
    );
}

#[test]
fn a_refined_impact_state_converges_to_the_cold_solution_with_fewer_iterations() {
    let params = Parameters::serra2016();
    let first = backward(&params, &sec_6_1(), &BackwardOptions::default()).unwrap();
    // A small refinement, of the size consecutive estimates differ by late in the
    // approach: tens of micrometres, a millimetre per second. (From a millimetre miss the
    // warm start takes the same 2 iterations as Liu's guess: Newton's quadratic
    // convergence, 4.1 cm → 8.1e-5 m → 4.7e-10 m on this request, leaves a millimetre
    // above the tolerance after one step.)
    let req = refined(
        &sec_6_1(),
        Vector3::new(5e-5, -3e-5, 4e-5),
        Vector3::new(1e-3, -1e-3, 1e-3),
    );
    let cold = backward(&params, &req, &BackwardOptions::default()).unwrap();
    let hot = backward(&params, &req, &warm(first.velocity_after)).unwrap();
    assert_eq!(hot.warm_start, WarmStart::Converged);
    let dv = (hot.velocity_after - cold.velocity_after).norm();
    assert!(dv <= same_solution_bound(&cold, &hot), "|Δv⁺| = {dv:e}");
    assert!(hot.landing_error <= 1e-9);
    eprintln!(
        "refined Sec. 6.1: cold {} iterations ({} + {} flights), warm {} ({} + {}), |Δv⁺| = {dv:.1e}",
        cold.iterations,
        cold.stats.residual_flights,
        cold.stats.jacobian_flights,
        hot.iterations,
        hot.stats.residual_flights,
        hot.stats.jacobian_flights
    );
    assert!(hot.iterations < cold.iterations);
    assert!(
        hot.stats.residual_flights + hot.stats.jacobian_flights
            < cold.stats.residual_flights + cold.stats.jacobian_flights
    );
}

#[test]
fn random_refinements_converge_to_the_cold_solution_and_save_iterations() {
    let params = Parameters::serra2016();
    let ran = Cell::new(0u32);
    let (cold_total, warm_total) = (Cell::new(0usize), Cell::new(0usize));
    // Refinements up to what a whole new track changes (millimetres, centimetres per
    // second): the warm start never needs more iterations than the cold one.
    let shift = (
        proptest::array::uniform3(-3e-3..3e-3f64),
        proptest::array::uniform3(-0.05..0.05f64),
    );
    runner("warm_start_refinements", 64, 37)
        .run(&(request(), shift), |(req, (dp, dv))| {
            let Ok(first) = backward(&params, &req, &BackwardOptions::default()) else {
                return Err(TestCaseError::reject("cold solve fails"));
            };
            let next = refined(&req, Vector3::from(dp), Vector3::from(dv));
            let Ok(cold) = backward(&params, &next, &BackwardOptions::default()) else {
                return Err(TestCaseError::reject("refined request unsolvable"));
            };
            let hot = backward(&params, &next, &warm(first.velocity_after)).unwrap();
            prop_assert_eq!(hot.warm_start, WarmStart::Converged);
            let d = (hot.velocity_after - cold.velocity_after).norm();
            prop_assert!(d <= same_solution_bound(&cold, &hot), "|Δv⁺| = {:e}", d);
            prop_assert!(hot.iterations <= cold.iterations);
            cold_total.set(cold_total.get() + cold.iterations);
            warm_total.set(warm_total.get() + hot.iterations);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert!(ran.get() >= 48, "only {} cases ran", ran.get());
    eprintln!(
        "{} refinements: {} cold iterations, {} warm",
        ran.get(),
        cold_total.get(),
        warm_total.get()
    );
    assert!(warm_total.get() < cold_total.get());
}

#[test]
fn a_failing_guess_falls_back_to_the_cold_answer() {
    let params = Parameters::serra2016();
    let req = sec_6_1();
    let cold = backward(&params, &req, &BackwardOptions::default()).unwrap();
    // ṽ_x = 0: the spin rule cannot give ω_x⁺, so no flight of the guess can be flown; and
    // a guess beyond the speed limit, rejected before any flight.
    let spin_rule = Vector3::new(req.velocity_before.x, 1.0, 1.0);
    for (guess, max_speed) in [
        (spin_rule, f64::INFINITY),
        (Vector3::new(80.0, 0.0, 0.0), 20.0),
    ] {
        let opts = BackwardOptions {
            max_speed,
            ..warm(guess)
        };
        let sol = backward(&params, &req, &opts).unwrap();
        assert_eq!(sol.warm_start, WarmStart::FellBack, "{guess:?}");
        assert_eq!(sol.velocity_after, cold.velocity_after);
        assert_eq!(sol.iterations, cold.iterations);
        assert!(
            sol.stats.residual_flights + sol.stats.jacobian_flights
                >= cold.stats.residual_flights + cold.stats.jacobian_flights
        );
    }
}

#[test]
fn a_non_finite_guess_is_rejected() {
    let err = backward(
        &Parameters::serra2016(),
        &sec_6_1(),
        &warm(Vector3::new(f64::NAN, 0.0, 0.0)),
    )
    .unwrap_err();
    assert!(err.to_string().contains("initial_guess"), "{err}");
}

/// With the previous solution's Jacobian the warm start takes chord steps (residual
/// flights only): from the previous v⁺ corrected for a moved impact point — the landing
/// moves with the impact point exactly, since no force depends on position — one chord
/// step lands, without a variational flight.
#[test]
fn a_neighbouring_jacobian_lands_by_chord_steps() {
    let params = Parameters::serra2016();
    let first = backward(&params, &sec_6_1(), &BackwardOptions::default()).unwrap();
    // A 1.6 mm move of the impact point and 4 mm/s of its velocity: the closed loop's
    // typical change between consecutive estimates.
    let dp = Vector3::new(1.2e-3, -0.8e-3, 0.6e-3);
    let req = refined(&sec_6_1(), dp, Vector3::new(3e-3, -2e-3, 2e-3));
    let guess = first.velocity_after - first.jacobian.lu().solve(&dp).unwrap();
    let opts = BackwardOptions {
        initial_jacobian: Some(first.jacobian),
        ..warm(guess)
    };
    let chord = backward(&params, &req, &opts).unwrap();
    let cold = backward(&params, &req, &BackwardOptions::default()).unwrap();
    let newton = backward(&params, &req, &warm(guess)).unwrap();
    eprintln!(
        "chord: {} + {} flights; Newton from the same guess: {} + {}; cold: {} + {}",
        chord.stats.residual_flights,
        chord.stats.jacobian_flights,
        newton.stats.residual_flights,
        newton.stats.jacobian_flights,
        cold.stats.residual_flights,
        cold.stats.jacobian_flights
    );
    assert_eq!(chord.warm_start, WarmStart::Converged);
    assert_eq!(chord.iterations, 0);
    assert_eq!(chord.stats.jacobian_flights, 0);
    assert!(chord.stats.residual_flights <= 1 + aero_solve::MAX_CHORD_STEPS);
    assert_eq!(chord.jacobian, first.jacobian);
    let d = (chord.velocity_after - cold.velocity_after).norm();
    assert!(d <= same_solution_bound(&cold, &chord), "|Δv⁺| = {d:e}");
}

/// A useless Jacobian (the negated one: every chord step goes the wrong way; a singular
/// one: no step at all) only costs the flights it tried: the iteration goes on from the
/// guess and converges to the same solution.
#[test]
fn a_wrong_jacobian_falls_through_to_the_iteration() {
    let params = Parameters::serra2016();
    let first = backward(&params, &sec_6_1(), &BackwardOptions::default()).unwrap();
    let req = refined(
        &sec_6_1(),
        Vector3::new(1e-3, 0.0, 0.0),
        Vector3::new(2e-3, 0.0, 0.0),
    );
    let cold = backward(&params, &req, &BackwardOptions::default()).unwrap();
    for j in [-first.jacobian, nalgebra::Matrix3::zeros()] {
        let opts = BackwardOptions {
            initial_jacobian: Some(j),
            ..warm(first.velocity_after)
        };
        let sol = backward(&params, &req, &opts).unwrap();
        assert_eq!(sol.warm_start, WarmStart::Converged);
        assert!(sol.iterations >= 1);
        let d = (sol.velocity_after - cold.velocity_after).norm();
        assert!(d <= same_solution_bound(&cold, &sol), "|Δv⁺| = {d:e}");
    }
    let bad = BackwardOptions {
        initial_jacobian: Some(nalgebra::Matrix3::repeat(f64::INFINITY)),
        ..warm(first.velocity_after)
    };
    let err = backward(&params, &req, &bad).unwrap_err();
    assert!(err.to_string().contains("initial_jacobian"), "{err}");
}
