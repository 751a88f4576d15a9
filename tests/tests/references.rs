//! The planner's public API end to end on the reference scenarios: the moving-paddle
//! example against its independent reference, the Sec. 6.1 printed values, and the plan's
//! refusal of an early contact.

use batting_planner::{Error, plan};
use batting_sim::simulate;
use e2e_tests::{max_abs_diff, numbers, reference_json, reference_scenario};
use nalgebra::Vector3;

/// Agreement with the independent moving-paddle reference (SciPy DOP853 at rtol 1e-12,
/// MINPACK LM, shooting on SO(3), printed to 16 digits: its own error is ~1e-11). The
/// loosest stop in our chain is the backward solve's landing tolerance, 1e-9 m: over the
/// T = 0.62 s return it leaves v⁺ uncertain by ~1e-9 / T ≈ 2e-9 m/s; the flights
/// (rtol 1e-10) and the BVP (boundary tolerance 1e-11 rad) are tighter, and the reset-map
/// inverse is closed form. A factor 50 for the conditioning of the inverse and of the
/// trajectory's dependence on its end state gives 1e-7 for positions (m), velocities (m/s),
/// orientation entries and the relative cost.
const REFERENCE_TOL: f64 = 1e-7;
/// Spins follow velocity changes through e_c ≈ 84 1/m (eq. 5): 84 × 1e-7 ≈ 1e-5 rad/s.
const SPIN_TOL: f64 = 1e-5;

fn v(x: &Vector3<f64>) -> Vec<f64> {
    vec![x.x, x.y, x.z]
}

#[test]
fn moving_paddle_example_matches_its_reference() {
    let req = reference_scenario("moving-paddle-example.json")
        .to_request()
        .unwrap();
    let p = plan(&req).unwrap();
    let exp = reference_json("moving-paddle-example-expected.json");
    let e = &exp["impact"];
    assert!((p.impact.time - e["time"].as_f64().unwrap()).abs() <= 1e-15);
    for (ours, k, tol) in [
        (&p.impact.ball_position, "ball_position", REFERENCE_TOL),
        (
            &p.impact.ball_velocity_before,
            "ball_velocity_before",
            REFERENCE_TOL,
        ),
        (&p.impact.ball_spin_before, "ball_spin_before", SPIN_TOL),
        (
            &p.impact.ball_velocity_after,
            "ball_velocity_after",
            REFERENCE_TOL,
        ),
        (&p.impact.ball_spin_after, "ball_spin_after", SPIN_TOL),
    ] {
        let d = max_abs_diff(&v(ours), &numbers(&e[k]));
        assert!(d <= tol, "impact.{k} off by {d:e}");
    }
    let d = max_abs_diff(&v(&p.paddle.position), &numbers(&exp["paddle"]["position"]));
    assert!(d <= REFERENCE_TOL, "paddle position off by {d:e}");
    let d = max_abs_diff(&v(&p.paddle.velocity), &numbers(&exp["paddle"]["velocity"]));
    assert!(d <= REFERENCE_TOL, "paddle velocity off by {d:e}");
    let m = p.paddle.orientation.matrix();
    let ours: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
        .collect();
    let d = max_abs_diff(&ours, &numbers(&exp["paddle"]["orientation"]));
    assert!(d <= REFERENCE_TOL, "paddle orientation off by {d:e}");

    let traj = &p.motion.trajectory;
    let et = &exp["trajectory"];
    assert!((traj.t_b() - et["end_time"].as_f64().unwrap()).abs() <= 1e-15);
    let cost = traj.cost().rotational;
    let cost_exp = et["cost_rotational"].as_f64().unwrap();
    assert!(
        (cost - cost_exp).abs() <= REFERENCE_TOL * cost_exp,
        "cost {cost} vs {cost_exp}"
    );
    let mut n = 0;
    for (key, r) in et["orientation_at"].as_object().unwrap() {
        let t: f64 = key.parse().unwrap();
        let s = traj.eval(t.clamp(traj.t_a(), traj.t_b())).unwrap();
        let m = s.orientation.matrix();
        let ours: Vec<f64> = (0..3)
            .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
            .collect();
        let d = max_abs_diff(&ours, &numbers(r));
        assert!(d <= REFERENCE_TOL, "orientation at {key} off by {d:e}");
        n += 1;
    }
    assert_eq!(n, 5);
    // Closed loop: the radius-aware contact meets the ball as planned.
    let sim = simulate(&req, &p).unwrap();
    assert!(sim.impact_time_error.unwrap().abs() <= 1e-6);
    assert!(sim.landing_position_error.unwrap() <= 1e-6);
}

#[test]
fn plan_is_deterministic() {
    let req = reference_scenario("moving-paddle-example.json")
        .to_request()
        .unwrap();
    let (a, b) = (plan(&req).unwrap(), plan(&req).unwrap());
    assert_eq!(a.impact, b.impact);
    assert_eq!(a.paddle, b.paddle);
    assert_eq!(a.checks, b.checks);
}

#[test]
fn a_paddle_in_the_balls_path_is_refused() {
    // The paddle starts at rest where the ball is at t = 0, facing it (R_Y(pi/2)): they
    // touch at once, long before the planned impact.
    let text = r#"{
        "ball": { "position": [1.2, 0.7, 0.9], "velocity": [-3.0, 0.2, 1.5], "spin": [0, 150, 0] },
        "impact": { "time": 0.5 },
        "target": { "position": [1.9, 0.8, 0.02], "flight_time": 0.6, "spin": { "y": -100, "z": 0 } },
        "paddle": { "position": [1.2, 0.7, 0.9],
                    "orientation": [[0, 0, 1], [0, 1, 0], [-1, 0, 0]],
                    "velocity": [0, 0, 0], "angular_velocity": [0, 0, 0] }
    }"#;
    let req = batting_format::Scenario::parse(text)
        .unwrap()
        .to_request()
        .unwrap();
    match plan(&req) {
        Err(Error::EarlyContact {
            time,
            lead,
            penetration,
        }) => {
            assert!(time < 0.05, "contact found at t = {time}");
            assert!((lead - (0.5 - time)).abs() < 1e-12);
            assert!(penetration > 0.0);
        }
        other => panic!("expected an early contact, got {other:?}"),
    }
}

#[test]
fn the_default_paddle_start_clears_the_ball() {
    // The same scenario with the paper's start (origin, R_Y(pi/2)): no early contact, and
    // the reported clearance is positive.
    let req = reference_scenario("paper-6-1.json").to_request().unwrap();
    let p = plan(&req).unwrap();
    assert!(p.checks.early_contact_clearance > 0.0);
}
