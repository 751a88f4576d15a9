//! The independent SciPy reference (`shared/reference/moving-paddle-example*.json`: DOP853 at
//! rtol 1e-12 and MINPACK LM, same model and parameters): from its impact state, the
//! backward solution must give its post-impact velocity and full spin. This case has
//! sidespin (ω_z⁺ = 31.8 rad/s), so f varies and its kinks matter.

mod common;

use aero_solve::{BackwardOptions, BackwardRequest, backward};
use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
use common::{shared, vec3};

fn tight() -> FlightOptions {
    FlightOptions {
        integrator: rk45::Options::with_tolerances(1e-13, 1e-15),
    }
}

#[test]
fn backward_matches_scipy_reference() {
    let params = Parameters::serra2016();
    let scenario = shared("moving-paddle-example.json");
    let expected = shared("moving-paddle-example-expected.json");
    let impact = &expected["impact"];
    let req = BackwardRequest {
        impact_position: vec3(&impact["ball_position"]),
        velocity_before: vec3(&impact["ball_velocity_before"]),
        spin_before: vec3(&impact["ball_spin_before"]),
        spin_after_y: scenario["target"]["spin"]["y"].as_f64().unwrap(),
        spin_after_z: scenario["target"]["spin"]["z"].as_f64().unwrap(),
        target: vec3(&scenario["target"]["position"]),
        flight_time: scenario["target"]["flight_time"].as_f64().unwrap(),
    };
    let sol = backward(&params, &req, &BackwardOptions::default()).unwrap();
    let v_ref = vec3(&impact["ball_velocity_after"]);
    let w_ref = vec3(&impact["ball_spin_after"]);

    // Tolerance: both answers land within their solver's criterion of the target — ours
    // 1e-9 m (plus our planning flight's error, ≤ 1e-10 m), SciPy's at DOP853 rtol 1e-12
    // (≈ 1e-12 × the 3 m state scale) — so their landing points differ by at most
    // δp = 1.1e-9 + 3e-12 m, and the velocities by at most δp / σ_min(∂p/∂v⁺). The spin's
    // x component moves by |∂ω_x⁺/∂v⁺| = |ω̃| / |ṽ_x| per m/s of that.
    let jac = sol.jacobian;
    let sigma_min = jac.svd(false, false).singular_values.min();
    let dp = 1e-9 + 1e-10 + 3e-12;
    let tol_v = dp / sigma_min;
    let dw = sol.spin_after - req.spin_before;
    let dvx = sol.velocity_after.x - req.velocity_before.x;
    let tol_w = tol_v * dw.norm() / dvx.abs();
    let err_v = (sol.velocity_after - v_ref).norm();
    let err_w = (sol.spin_after - w_ref).norm();
    eprintln!(
        "v+ = {:?} (|Δ| = {err_v:.2e}, bound {tol_v:.2e}); ω+ = {:?} (|Δ| = {err_w:.2e}, bound \
         {tol_w:.2e}); landing error {:.2e} m, {} iterations, {:?}",
        sol.velocity_after, sol.spin_after, sol.landing_error, sol.iterations, sol.stats
    );
    assert!(err_v <= tol_v);
    assert!(err_w <= tol_w);
    // y and z are the wanted ones exactly.
    assert_eq!(sol.spin_after.y, req.spin_after_y);
    assert_eq!(sol.spin_after.z, req.spin_after_z);

    // Independent landing check at rtol 1e-13 (ball-dynamics, unsplit: at that tolerance
    // the kinks cost it ≈ 1e-11 m).
    let start = BallState::new(req.impact_position, sol.velocity_after, sol.spin_after);
    let (end, _) = propagate(&params, &start, req.flight_time, &tight()).unwrap();
    let miss = (end.position - req.target).norm();
    assert!(miss <= 1e-9 + 1e-10, "{miss:e}");
}
