//! The scenario's `"robot"` through the CLI: a plan on the arm (`plan --json`'s `"joints"`
//! with its fixed field names), the URDF path relative to the scenario file, malformed
//! robot objects (exit 2 naming the field) and a stroke the arm cannot execute (exit 1
//! naming the joint).

mod common;

use std::path::PathBuf;

use common::batting;
use serde_json::{Value, json};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn example() -> PathBuf {
    repo().join("examples/arm-gantry.json")
}

/// The example scenario with an absolute URDF path (for standard input).
fn scenario() -> Value {
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(example()).unwrap()).unwrap();
    let urdf = repo().join("crates/arm-kinematics/tests/urdf/gantry_wrist.urdf");
    s["robot"]["urdf"] = json!(urdf.to_str().unwrap());
    s
}

#[test]
fn plan_json_has_the_joint_plan_and_the_relative_urdf_path_is_the_scenario_files() {
    // Run from a directory that is not the scenario's: the URDF is found beside it.
    let r = batting(
        &["plan", "--json", "--no-timing", example().to_str().unwrap()],
        None,
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let d: Value = serde_json::from_str(&r.stdout).unwrap();
    let j = &d["joints"];
    let names: Vec<&str> = j["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, ["rail_y", "rail_z", "wrist_z", "wrist_y", "wrist_x"]);
    assert_eq!(j["impact"]["q"].as_array().unwrap().len(), 5);
    assert_eq!(j["impact"]["qd"].as_array().unwrap().len(), 5);
    let t = j["t"].as_array().unwrap();
    let q = j["q"].as_array().unwrap();
    assert_eq!(t.len(), q.len());
    assert_eq!(t.len(), j["qd"].as_array().unwrap().len());
    assert_eq!(t.len(), j["qdd"].as_array().unwrap().len());
    // 1 kHz from 0 to the first sample at rest.
    assert_eq!(t[0].as_f64().unwrap(), 0.0);
    assert!((t[1].as_f64().unwrap() - 1e-3).abs() < 1e-15);
    let last_qd = j["qd"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .as_array()
        .unwrap();
    assert!(last_qd.iter().all(|v| v.as_f64().unwrap() == 0.0));
    for key in [
        "cubics",
        "ik_residuals",
        "paddle_angular_velocity",
        "manipulability",
        "stroke_cost",
        "margins",
    ] {
        assert!(!j[key].is_null(), "joints.{key} missing");
    }
    assert!(j["ik_residuals"]["position"].as_f64().unwrap() <= 1e-9);
    // The paddle's start is the arm's: the command's first sample is the FK of start.
    let c0 = &d["command"]["samples"][0]["position"];
    assert!((c0[0].as_f64().unwrap() - (-0.35 + 0.1 + 0.2)).abs() < 1e-12);
    assert!((c0[2].as_f64().unwrap() - 0.6).abs() < 1e-12);
}

fn expect_bad(s: &Value, field: &str) {
    let r = batting(&["plan", "-"], Some(&s.to_string()));
    assert_eq!(r.code, 2, "{field}: {} / {}", r.stderr, r.stdout);
    assert!(r.stdout.is_empty());
    assert!(r.stderr.contains(field), "{field}: {}", r.stderr);
    assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
}

#[test]
fn malformed_robot_objects_exit_2_naming_the_field() {
    let base = scenario();
    let with = |f: &dyn Fn(&mut Value)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    expect_bad(
        &with(&|s| {
            s["paddle"] = json!({"position": [0, 0, 0], "orientation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                                 "velocity": [0, 0, 0], "angular_velocity": [0, 0, 0]})
        }),
        "paddle",
    );
    expect_bad(&with(&|s| s["robot"]["colour"] = json!("red")), "colour");
    expect_bad(
        &with(&|s| s["robot"]["urdf"] = json!("no-such-file.urdf")),
        "robot.urdf",
    );
    expect_bad(
        &with(&|s| s["robot"]["base_link"] = json!("nowhere")),
        "robot.base_link",
    );
    expect_bad(
        &with(&|s| s["robot"]["acceleration_limits"] = json!([20, 20, 150])),
        "robot.acceleration_limits",
    );
    expect_bad(
        &with(&|s| s["robot"]["acceleration_limits"][2] = json!(-1)),
        "robot.acceleration_limits",
    );
    expect_bad(&with(&|s| s["robot"]["rest"][1] = json!(5.0)), "robot.rest");
    expect_bad(
        &with(&|s| s["robot"]["start"]["q"] = json!([0, 0.3])),
        "robot.start.q",
    );
    expect_bad(
        &with(&|s| s["robot"]["start"]["qd"][2] = json!(50.0)),
        "robot.start.qd",
    );
    expect_bad(
        &with(&|s| {
            s["robot"]["base_pose"]["orientation"] = json!([[1, 0, 0], [0, 2, 0], [0, 0, 1]])
        }),
        "robot.base_pose.orientation",
    );
    expect_bad(
        &with(&|s| s["robot"]["paddle_mount"]["normal"] = json!([0, 0, 0])),
        "robot.paddle_mount.normal",
    );
    expect_bad(
        &with(&|s| s["robot"]["start"]["q"][0] = json!("zero")),
        "robot.start.q",
    );
}

#[test]
fn a_stroke_the_arm_cannot_execute_exits_1_naming_the_joint() {
    let mut s = scenario();
    s["robot"]["acceleration_limits"] = json!([20, 20, 5, 150, 150]);
    let r = batting(&["plan", "-"], Some(&s.to_string()));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("infeasible plan on the arm"),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains("joint ") || r.stderr.contains("unreachable"),
        "{}",
        r.stderr
    );
}

/// The closed loop with the arm: the simulated paddle follows the joint plan through
/// forward kinematics and the ball lands where the plan says, within the tolerance the
/// plan states for the floating paddle (1e-6 m: the joint impact state reproduces the
/// planned paddle state to ≤ 1e-9, and the approach is the same).
#[test]
fn the_closed_loop_on_the_arm_lands_on_the_target() {
    let r = batting(&["simulate", "--json", example().to_str().unwrap()], None);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let d: Value = serde_json::from_str(&r.stdout).unwrap();
    let e = d["landing_position_error"].as_f64().unwrap();
    assert!(e < 1e-6, "landing error {e} m\n{}", r.stdout);
}

/// `batch --robot FILE`: the workspace selection with the arm returns the serve (chosen on
/// the joint-space cost among the times the arm can strike at, simulated through forward
/// kinematics), and a ball the arm cannot strike is unreturnable with a typed arm reason (its
/// closest miss's).
#[test]
fn batch_with_a_robot_selects_the_impact_the_arm_can_strike() {
    let balls = r#"[
      {"id": "serve", "position": [2.5, 0.7, 0.3], "velocity": [-5.0, 0.2, -1.0], "spin": [0.0, -30.0, 10.0]},
      {"id": "wide", "position": [2.5, 1.5, 0.3], "velocity": [-5.0, 0.0, -1.0], "spin": [0.0, -30.0, 10.0]}
    ]"#;
    let robot = repo().join("examples/arm-gantry-robot.json");
    let r = batting(
        &[
            "batch",
            "-",
            "--workspace=-0.4,-0.2,0.1,0.4,1.725,0.8",
            "--robot",
            robot.to_str().unwrap(),
            "--json",
            "--no-timing",
        ],
        Some(balls),
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    let l: Vec<Value> = r
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(l[0]["outcome"], "returned", "{}", r.stdout);
    assert!(l[0]["landing_error_m"].as_f64().unwrap() < 1e-6);
    assert_eq!(l[1]["outcome"], "unreturnable", "{}", r.stdout);
    let why = l[1]["reason"].as_str().unwrap();
    // The closest miss: the pose is reached beyond the gantry's y rail (a limit exceeded
    // ranks before a pose out of reach).
    assert!(
        why.contains("the arm cannot strike it")
            && why.contains("closest candidate")
            && why.contains("joint rail_y: position limit exceeded by"),
        "{why}"
    );
    // A malformed robot file is bad input naming it.
    let bad = common::temp_file("arm-bad-robot", "json", r#"{"urdf": "x.urdf"}"#);
    let r = batting(
        &["batch", "-", "--impact-plane", "-0.2", "--robot", &bad],
        Some(balls),
    );
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--robot"), "{}", r.stderr);
}
