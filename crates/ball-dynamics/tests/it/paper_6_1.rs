//! The seed paper's Sec. 6.1 forward prediction.
use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
use test_support::{reference_json as shared, vec3};

#[test]
fn forward_prediction_matches_printed_impact_state() {
    let scenario = shared("paper-6-1.json");
    let expected = shared("paper-6-1-expected.json");
    let ball = &scenario["ball"];
    let s0 = BallState::new(
        vec3(&ball["position"]),
        vec3(&ball["velocity"]),
        vec3(&ball["spin"]),
    );
    let t_i = scenario["impact"]["time"].as_f64().unwrap();
    let (s, _) = propagate(
        &Parameters::serra2016(),
        &s0,
        t_i,
        &FlightOptions::planning(),
    )
    .unwrap();
    let p = vec3(&expected["impact_ball_position"]);
    let v = vec3(&expected["impact_ball_velocity_before"]);
    // The paper prints 4 decimals (rounding error 5e-5). The position agrees to that
    // rounding (largest difference 3.9e-5, p_y). The velocity does not: v_x is off by
    // 1.1e-4 and v_z by 2.7e-4 (parameters.md's "largest residual 5e-5" does not hold for
    // v_B^-), while two independent integrations agree with ours to 1e-8 (the SciPy test
    // below) and 1e-14 (tests/it/cross_check.rs); the paper's own integration (MATLAB ode45,
    // whose default RelTol is 1e-3) is the likely source. The bound is 5e-4.
    for i in 0..3 {
        assert!(
            (s.position[i] - p[i]).abs() < 5e-5,
            "p[{i}] {} vs {}",
            s.position[i],
            p[i]
        );
        assert!(
            (s.velocity[i] - v[i]).abs() < 5e-4,
            "v[{i}] {} vs {}",
            s.velocity[i],
            v[i]
        );
    }
    eprintln!("p = {:?}\nv = {:?}", s.position, s.velocity);
}

#[test]
fn forward_prediction_matches_independent_scipy_reference() {
    // moving-paddle-example-expected.json: SciPy DOP853 at rtol 1e-12 on the same model and
    // parameters. Our planning tolerance (rtol 1e-10) bounds the difference near 1e-9 for
    // this 0.28 s flight (rtol times the state scale of a few m and m/s).
    let scenario = shared("moving-paddle-example.json");
    let expected = shared("moving-paddle-example-expected.json");
    let ball = &scenario["ball"];
    let s0 = BallState::new(
        vec3(&ball["position"]),
        vec3(&ball["velocity"]),
        vec3(&ball["spin"]),
    );
    let t_i = scenario["impact"]["time"].as_f64().unwrap();
    let (s, _) = propagate(
        &Parameters::serra2016(),
        &s0,
        t_i,
        &FlightOptions::planning(),
    )
    .unwrap();
    let p = vec3(&expected["impact"]["ball_position"]);
    let v = vec3(&expected["impact"]["ball_velocity_before"]);
    assert!(
        (s.position - p).norm() < 1e-8,
        "{}",
        (s.position - p).norm()
    );
    assert!(
        (s.velocity - v).norm() < 1e-8,
        "{}",
        (s.velocity - v).norm()
    );
}
