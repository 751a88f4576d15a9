//! The seed paper's Sec. 6.1 worked example: the forward solution (7) from the printed
//! initial state, the backward solution (8) from the printed impact state, and Liu's
//! baseline, against the printed numbers (`shared/reference/paper-6-1*.json`).

mod common;

use aero_solve::{
    BackwardOptions, BackwardRequest, Measurement, TrackOptions, backward, forward,
    forward_from_state, landing, liu_backward,
};
use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
use common::{shared, vec3};
use nalgebra::Vector3;

/// The paper prints 4 decimals (rounding error 5e-5); parameters.md reports that its
/// recovered parameters reproduce all printed numbers to 5e-5. The bound is 5e-4.
const PRINTED_TOLERANCE: f64 = 5e-4;

/// Tight reference integration: rtol 1e-13, whose global error on these sub-second
/// flights (state scale ≈ 3 m) is ≈ 1e-12 m.
fn tight() -> FlightOptions {
    FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    }
}

/// The request as Sec. 6.1 prints it: impact state from (7), target, flight time
/// (t_d = 0.6 s after the impact, parameters.md), wanted (ω_y⁺, ω_z⁺) = (−100, 0).
fn request() -> BackwardRequest {
    let scenario = shared("paper-6-1.json");
    let expected = shared("paper-6-1-expected.json");
    BackwardRequest {
        impact_position: vec3(&expected["impact_ball_position"]),
        velocity_before: vec3(&expected["impact_ball_velocity_before"]),
        spin_before: vec3(&scenario["ball"]["spin"]),
        spin_after_y: scenario["target"]["spin"]["y"].as_f64().unwrap(),
        spin_after_z: scenario["target"]["spin"]["z"].as_f64().unwrap(),
        target: vec3(&scenario["target"]["position"]),
        flight_time: scenario["target"]["flight_time"].as_f64().unwrap(),
    }
}

#[test]
fn backward_reproduces_printed_post_impact_velocity_and_lands() {
    let params = Parameters::serra2016();
    let req = request();
    let expected = vec3(&shared("paper-6-1-expected.json")["impact_ball_velocity_after"]);
    {
        let method = "LM";
        let opts = BackwardOptions {
            ..BackwardOptions::default()
        };
        let sol = backward(&params, &req, &opts).unwrap();
        let dev = (sol.velocity_after - expected).amax();
        eprintln!(
            "{method:?}: v+ = {:?}, max deviation from print {dev:.2e}, landing error {:.2e} m, \
             {} iterations, {:?}",
            sol.velocity_after, sol.landing_error, sol.iterations, sol.stats
        );
        assert!(dev < PRINTED_TOLERANCE, "{method:?}: {dev}");
        assert!(sol.landing_error <= 1e-9);

        // Independent check: the spin recomputed from the answer by the reset map's rule,
        // and a plain ball-dynamics flight (no sidespin here, so no kink splitting applies).
        let w_x = reset_map::post_impact_spin_x(
            &req.velocity_before,
            &req.spin_before,
            &sol.velocity_after,
            req.spin_after_y,
            req.spin_after_z,
        )
        .unwrap();
        assert_eq!(sol.spin_after, Vector3::new(w_x, -100.0, 0.0));
        let start = BallState::new(req.impact_position, sol.velocity_after, sol.spin_after);
        let (end, _) =
            propagate(&params, &start, req.flight_time, &FlightOptions::planning()).unwrap();
        assert!((end.position - req.target).norm() <= 1e-9);
        // And at rtol 1e-13: the planning flight's own error (≈ 1e-11 m for this flight,
        // bounded by 1e-10) is all that may separate the two.
        let (end, _) = propagate(&params, &start, req.flight_time, &tight()).unwrap();
        let miss = (end.position - req.target).norm();
        assert!(miss <= 1e-9 + 1e-10, "{miss:e}");
    }
}

#[test]
fn backward_takes_two_iterations_from_liu() {
    // Pinned so that a change of the iteration (or of its stopping rule) shows up in
    // review: Liu's guess → 8e-5 m → 4.7e-10 m.
    let sol = backward(
        &Parameters::serra2016(),
        &request(),
        &BackwardOptions::default(),
    )
    .unwrap();
    assert_eq!(sol.iterations, 2);
    assert_eq!(sol.stats.jacobian_flights, 2);
    assert_eq!(sol.stats.residual_flights, 2);
}

#[test]
fn liu_planner_is_the_closed_form_and_misses_in_the_full_model() {
    let params = Parameters::serra2016();
    let req = request();
    let liu = liu_backward(&params, &req).unwrap();
    // Model (6) by hand: |v0| = (exp(c_d |Δx|) − 1) / (c_d T) per horizontal axis, and
    // v_z = (Δz + g T²/2) / T, c_d = ρ π r² (a_d + b_d) / (2 m) (parameters.md).
    let c_d = 1.184 * std::f64::consts::PI * 0.02f64.powi(2) * (0.505 + 0.065) / (2.0 * 2.7e-3);
    let d = req.target - req.impact_position;
    let t = req.flight_time;
    let by_hand = Vector3::new(
        d.x.signum() * ((c_d * d.x.abs()).exp() - 1.0) / (c_d * t),
        d.y.signum() * ((c_d * d.y.abs()).exp() - 1.0) / (c_d * t),
        (d.z + 0.5 * 9.8 * t * t) / t,
    );
    assert!(
        (liu.velocity_after - by_hand).amax() < 1e-12,
        "{}",
        liu.velocity_after
    );
    // Its spin obeys ṽᵀω̃ = 0.
    let dv = liu.velocity_after - req.velocity_before;
    let dw = liu.spin_after - req.spin_before;
    assert!(dv.dot(&dw).abs() < 1e-9 * dv.norm() * dw.norm());
    // In the full model Liu's velocity misses by centimetres (the paper's Sec. 6.2 point).
    let miss = landing(
        &params,
        &req,
        &liu.velocity_after,
        &FlightOptions::planning(),
    )
    .unwrap()
    .miss
    .norm();
    eprintln!("Liu's planner misses by {miss:.4} m in the full model");
    assert!(miss > 1e-2 && miss < 0.1, "{miss}");
}

#[test]
fn forward_reproduces_printed_impact_state() {
    // Sec. 6.1: p0 = (1.2, 0.7, 0.9), v0 = (−3, 0.2, 1.5), ω = (0, 150, 0) at t = 0,
    // impact at t_i = 0.5 s: the printed p_B^i and v_B^-.
    let params = Parameters::serra2016();
    let scenario = shared("paper-6-1.json");
    let expected = shared("paper-6-1-expected.json");
    let ball = &scenario["ball"];
    let spin = vec3(&ball["spin"]);
    let track = [Measurement::state(
        0.0,
        vec3(&ball["position"]),
        vec3(&ball["velocity"]),
    )];
    let t_i = scenario["impact"]["time"].as_f64().unwrap();
    let pred = forward(&params, &track, &spin, t_i, &TrackOptions::new(2e-3, 0.05)).unwrap();
    let p = vec3(&expected["impact_ball_position"]);
    let v = vec3(&expected["impact_ball_velocity_before"]);
    assert!((pred.state.position - p).amax() < PRINTED_TOLERANCE);
    assert!((pred.state.velocity - v).amax() < PRINTED_TOLERANCE);
    // With one exact measurement (7) is a forward integration.
    let direct = forward_from_state(
        &params,
        &BallState::new(track[0].position, track[0].velocity.unwrap(), spin),
        t_i,
    )
    .unwrap();
    assert!((pred.state.position - direct.position).norm() < 1e-9);
    assert!((pred.state.velocity - direct.velocity).norm() < 1e-9);
}

#[test]
fn pipeline_forward_then_backward_reproduces_print_to_its_rounding() {
    // Chained as the paper's Figure 2: the backward solution from our own forward
    // solution (not from the 4-digit print of it). parameters.md says the recovered
    // parameters reproduce every printed number to 5e-5; for v⁺ solved exactly they do
    // not: v_z comes out 2.7e-4 below the print, and the printed v⁺ misses the target by
    // 1.35e-4 m (mostly in z) in the full model — the size of the stopping tolerances of
    // the paper's MATLAB solvers (lsqcurvefit and ode45 defaults). The bound,
    // 5e-4, holds.
    let params = Parameters::serra2016();
    let scenario = shared("paper-6-1.json");
    let expected = shared("paper-6-1-expected.json");
    let ball = &scenario["ball"];
    let spin = vec3(&ball["spin"]);
    let track = [Measurement::state(
        0.0,
        vec3(&ball["position"]),
        vec3(&ball["velocity"]),
    )];
    let t_i = scenario["impact"]["time"].as_f64().unwrap();
    let pred = forward(&params, &track, &spin, t_i, &TrackOptions::new(2e-3, 0.05)).unwrap();
    let req = BackwardRequest {
        impact_position: pred.state.position,
        velocity_before: pred.state.velocity,
        ..request()
    };
    let sol = backward(&params, &req, &BackwardOptions::default()).unwrap();
    let dev = (sol.velocity_after - vec3(&expected["impact_ball_velocity_after"])).amax();
    eprintln!(
        "chained v+ = {:?}, max deviation from print {dev:.2e}",
        sol.velocity_after
    );
    assert!(dev < PRINTED_TOLERANCE, "{dev}");
    let printed = vec3(&expected["impact_ball_velocity_after"]);
    let miss = landing(&params, &req, &printed, &FlightOptions::planning())
        .unwrap()
        .miss;
    eprintln!("the printed v+ misses by {miss:?} m");
    assert!(miss.norm() > 1e-4 && miss.norm() < 2e-4, "{}", miss.norm());
}
