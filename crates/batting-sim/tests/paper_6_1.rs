//! The seed paper's Sec. 6.1 worked example through the whole planner and the simulator.
use batting_format::Scenario;
use batting_planner::plan;
use batting_planner::request::ContactModel;
use batting_sim::simulate;
use test_support::{reference_json, reference_parsed, vec3};

#[test]
fn printed_intermediate_values_are_reproduced() {
    let req = reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap();
    let plan = plan(&req).unwrap();
    let e = reference_json("paper-6-1-expected.json");
    // Printed to 4 digits; the paper's own integration (MATLAB ode45 at its default
    // tolerance) moves its velocities by up to 2.7e-4 (see ball-dynamics' Sec. 6.1 test),
    // so a bound of 5e-4 is the right one.
    let close = |a: &nalgebra::Vector3<f64>, b: nalgebra::Vector3<f64>, what: &str| {
        for i in 0..3 {
            assert!(
                (a[i] - b[i]).abs() < 5e-4,
                "{what}[{i}]: {} vs printed {}",
                a[i],
                b[i]
            );
        }
    };
    close(
        &plan.impact.ball_position,
        vec3(&e["impact_ball_position"]),
        "p_B^i",
    );
    close(
        &plan.impact.ball_velocity_before,
        vec3(&e["impact_ball_velocity_before"]),
        "v_B^-",
    );
    close(
        &plan.impact.ball_velocity_after,
        vec3(&e["impact_ball_velocity_after"]),
        "v_B^+",
    );
    close(&plan.paddle.velocity, vec3(&e["paddle_velocity"]), "v_P");
    let r = plan.paddle.orientation.matrix();
    for i in 0..3 {
        for j in 0..3 {
            let printed = e["paddle_orientation"][i][j].as_f64().unwrap();
            assert!(
                (r[(i, j)] - printed).abs() < 5e-4,
                "R_P({i},{j}) {} vs {printed}",
                r[(i, j)]
            );
        }
    }
    eprintln!(
        "v+ = {:?}\nv_P = {:?}",
        plan.impact.ball_velocity_after, plan.paddle.velocity
    );
}

#[test]
fn radius_aware_contact_closes_the_loop_exactly() {
    let req = reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap();
    assert_eq!(req.contact(), ContactModel::RadiusAware);
    let plan = plan(&req).unwrap();
    let sim = simulate(&req, &plan).unwrap();
    eprintln!("{sim:#?}");
    // The plane touches the ball exactly at t_i: only the event location (1e-12 s) and the
    // integration (rtol 1e-10) separate plan and simulation.
    assert!(sim.impact_time_error.unwrap().abs() < 1e-6);
    assert!(sim.landing_position_error.unwrap() < 1e-6);
    assert!(sim.cleared_net && sim.landed_on_opponent_court);
}

#[test]
fn paper_contact_reproduces_the_printed_closed_loop_errors() {
    let mut sc = reference_parsed("paper-6-1.json", Scenario::from_json);
    sc.contact = Some(ContactModel::Paper);
    let req = sc.to_request().unwrap();
    let plan = plan(&req).unwrap();
    let sim = simulate(&req, &plan).unwrap();
    let e = &reference_json("paper-6-1-expected.json")["closed_loop_errors_paper_protocol"];
    eprintln!("{sim:#?}\nprinted {e}");
    let dt_i = e["dt_i"].as_f64().unwrap();
    let dp_i = e["dp_i"].as_f64().unwrap();
    // The impact errors are geometric (r over the approach speed): within 10%.
    assert!((sim.impact_time_error.unwrap() - dt_i).abs() < 0.1 * dt_i);
    assert!((sim.impact_position_error.unwrap() - dp_i).abs() < 0.1 * dp_i);
}

#[test]
fn a_paddle_motion_that_cannot_be_evaluated_is_reported_not_a_miss() {
    let req = reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap();
    let plan = plan(&req).unwrap();
    // The planned motion, failing from half-way to the impact on.
    let fails_after = 0.5 * plan.impact.time;
    let out =
        batting_sim::simulate::simulate_motion(&req, plan.ball_start, &[], &plan.impact, |t| {
            if t < fails_after {
                plan.motion.eval(t)
            } else {
                Err(batting_planner::Error::Capacity {
                    what: "test motion",
                    capacity: 0,
                })
            }
        });
    match out {
        Err(batting_planner::Error::Capacity { what, .. }) => assert_eq!(what, "test motion"),
        other => panic!("expected the motion's error, got {other:?}"),
    }
}
