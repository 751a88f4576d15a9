//! The whole pipeline, BVP included, against an independent SciPy implementation
//! (../shared/reference/moving-paddle-example-expected.json: DOP853 at rtol 1e-12, MINPACK LM,
//! shooting on SO(3)).
use batting_format::Scenario;
use batting_planner::plan;
use test_support::{reference_json, reference_parsed, vec3};

#[test]
fn plan_matches_the_independent_reference() {
    let req = reference_parsed("moving-paddle-example.json", Scenario::from_json)
        .to_request()
        .unwrap();
    let plan = plan(&req).unwrap();
    let e = reference_json("moving-paddle-example-expected.json");
    let imp = &e["impact"];
    // Tolerances: the reference is converged to ~1e-12; ours stops the backward solve at a
    // landing error of 1e-9 m, which maps through the landing Jacobian (|∂p/∂v⁺| ≈ T =
    // 0.6 s) to ~2e-9 m/s in v⁺, then through the reset-map inverse (condition ≲ 10) to
    // ~2e-8 in v_P and the paddle's orientation. Flight integration at rtol 1e-10 adds
    // ~1e-9. 1e-7 bounds all of these with margin.
    let tol = 1e-7;
    let check = |a: &nalgebra::Vector3<f64>, b: &serde_json::Value, what: &str| {
        let b = vec3(b);
        assert!(
            (a - b).norm() < tol,
            "{what}: {a:?} vs {b:?}, |d| = {:e}",
            (a - b).norm()
        );
    };
    assert!((plan.impact.time - imp["time"].as_f64().unwrap()).abs() < 1e-15);
    check(
        &plan.impact.ball_position,
        &imp["ball_position"],
        "ball_position",
    );
    check(
        &plan.impact.ball_velocity_before,
        &imp["ball_velocity_before"],
        "ball_velocity_before",
    );
    check(
        &plan.impact.ball_spin_before,
        &imp["ball_spin_before"],
        "ball_spin_before",
    );
    check(
        &plan.impact.ball_velocity_after,
        &imp["ball_velocity_after"],
        "ball_velocity_after",
    );
    // Spin is ~e_c = 84 times more sensitive than velocity (Δω = −e_c n × Δv).
    let w = vec3(&imp["ball_spin_after"]);
    assert!((plan.impact.ball_spin_after - w).norm() < 100.0 * tol);
    check(
        &plan.paddle.position,
        &e["paddle"]["position"],
        "paddle.position",
    );
    check(
        &plan.paddle.velocity,
        &e["paddle"]["velocity"],
        "paddle.velocity",
    );
    let r = plan.paddle.orientation.matrix();
    for i in 0..3 {
        for j in 0..3 {
            let x = e["paddle"]["orientation"][i][j].as_f64().unwrap();
            assert!((r[(i, j)] - x).abs() < tol, "R({i},{j})");
        }
    }
    // The rotational BVP: start = the scenario's moving, rotating paddle.
    let traj = &plan.motion.trajectory;
    let tr = &e["trajectory"];
    assert!((traj.t_b() - tr["end_time"].as_f64().unwrap()).abs() < 1e-15);
    let cost = traj.cost().rotational;
    let cost_ref = tr["cost_rotational"].as_f64().unwrap();
    // The end orientation differs by ≤ 1e-7 rad; over 0.26 s that moves the cost by
    // ~ 2 |ω̇| δθ / T² · T ≈ 1e-5 relative at most.
    assert!(
        (cost - cost_ref).abs() < 1e-5 * cost_ref,
        "{cost} vs {cost_ref}"
    );
    for (key, m) in tr["orientation_at"].as_object().unwrap() {
        let t: f64 = key.parse().unwrap();
        let t = t.min(traj.t_b());
        let s = traj.eval(t).unwrap();
        let rr = s.orientation.matrix();
        for i in 0..3 {
            for j in 0..3 {
                let x = m[i][j].as_f64().unwrap();
                // Keys are printed to 12 decimals (5e-13 s) at |ω| ≲ 10 rad/s: negligible.
                assert!(
                    (rr[(i, j)] - x).abs() < tol,
                    "R(t={key})({i},{j}): {} vs {x}",
                    rr[(i, j)]
                );
            }
        }
    }
}
