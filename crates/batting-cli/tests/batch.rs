//! `batting batch`: the output format, the summary, the thread-count independence and the
//! usage errors, on a handful of balls (the planner's own tests cover the physics).

mod common;

use common::{assert_fails, batting, temp_file};
use serde_json::Value;

/// Three balls in our frame: a serve (returnable at x = −0.2 m), a ball into the net and a
/// slow ball that bounces twice on our half.
const BALLS: &str = r#"[
  {"id": "serve", "position": [2.5, 0.7, 0.3], "velocity": [-5.0, 0.2, -1.0], "spin": [0.0, -30.0, 10.0]},
  {"position": [1.8, 0.76, 0.12], "velocity": [-6.0, 0.0, 0.0], "spin": [0.0, 0.0, 0.0]},
  {"position": [1.2, 0.76, 0.3], "velocity": [-1.5, 0.0, 0.0], "spin": [0.0, 0.0, 0.0]}
]"#;

fn lines(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

#[test]
fn json_lines_in_input_order_then_the_summary() {
    let f = temp_file("batch-balls", "json", BALLS);
    let run = batting(&["batch", &f, "--impact-plane", "-0.2", "--json"], None);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
    let l = lines(&run.stdout);
    assert_eq!(l.len(), 4);
    assert_eq!(l[0]["id"], "serve");
    assert_eq!(l[0]["outcome"], "returned");
    assert!(l[0]["reason"].is_null());
    assert!((l[0]["impact"]["ball_position"][0].as_f64().unwrap() + 0.2).abs() < 1e-9);
    assert!(l[0]["landing_error_m"].as_f64().unwrap() < 1e-3);
    assert_eq!(l[1]["id"], 1);
    assert_eq!(l[1]["outcome"], "unreturnable");
    assert!(l[1]["reason"].as_str().unwrap().contains("net"));
    assert_eq!(l[2]["outcome"], "unreturnable");
    assert!(
        l[2]["reason"]
            .as_str()
            .unwrap()
            .contains("second time on our half")
    );
    let s = &l[3]["summary"];
    assert_eq!(
        (s["balls"].as_u64(), s["returned"].as_u64()),
        (Some(3), Some(1))
    );
    assert_eq!(s["unreturnable"], 2);
    assert!(s["plan_us"]["p50"].as_f64().unwrap() > 0.0);
}

#[test]
fn the_output_but_timings_is_the_same_for_any_thread_count() {
    let f = temp_file("batch-threads", "json", BALLS);
    let strip = |out: &str| -> Vec<Value> {
        let mut l = lines(out);
        for v in &mut l {
            if let Some(o) = v.as_object_mut() {
                o.remove("plan_us");
                if let Some(s) = o.get_mut("summary") {
                    s.as_object_mut().unwrap().remove("plan_us");
                }
            }
        }
        l
    };
    let ws = "--workspace=-0.4,-0.2,0.1,0.4,1.725,0.8";
    let one = batting(&["batch", &f, ws, "--json", "--threads", "1"], None);
    let two = batting(&["batch", &f, ws, "--json", "--threads", "2"], None);
    assert_eq!(one.code, 0, "{}", one.stderr);
    assert_eq!(strip(&one.stdout), strip(&two.stdout));
}

#[test]
fn readable_table_and_summary() {
    let run = batting(&["batch", "-", "--impact-plane", "-0.2"], Some(BALLS));
    assert_eq!(run.code, 0, "{}", run.stderr);
    for needle in [
        "serve",
        "returned",
        "3 balls: 1 returned, 2 unreturnable",
        "reasons:",
        "net",
    ] {
        assert!(run.stdout.contains(needle), "{needle}: {}", run.stdout);
    }
}

#[test]
fn deepmind_frame_records() {
    let rec = r#"[{"id": 5, "pos_x": 0.0627, "pos_y": 1.13, "pos_z": 0.3, "vel_x": 0.2,
        "vel_y": -5.0, "vel_z": -1.0, "w_vel_x": 30.0, "w_vel_y": 0.0, "w_vel_z": 10.0}]"#;
    let run = batting(
        &[
            "batch",
            "-",
            "--frame",
            "deepmind",
            "--impact-plane",
            "-0.2",
            "--json",
        ],
        Some(rec),
    );
    let l = lines(&run.stdout);
    assert_eq!(l[0]["id"], 5);
    // The same ball in our frame: x = 1.37 + y', y = 0.7625 − x', v = (v_y', −v_x', v_z').
    let ours = r#"[{"id": 5, "position": [2.5, 0.6998, 0.3], "velocity": [-5.0, -0.2, -1.0], "spin": [0.0, -30.0, 10.0]}]"#;
    let run2 = batting(
        &["batch", "-", "--impact-plane", "-0.2", "--json"],
        Some(ours),
    );
    let l2 = lines(&run2.stdout);
    assert_eq!(l[0]["outcome"], l2[0]["outcome"]);
    for k in 0..3 {
        let a = l[0]["impact"]["ball_position"][k].as_f64().unwrap();
        let b = l2[0]["impact"]["ball_position"][k].as_f64().unwrap();
        assert!((a - b).abs() < 1e-9, "{a} {b}");
    }
}

#[test]
fn usage_errors() {
    let f = temp_file("batch-usage", "json", BALLS);
    assert_fails(&batting(&["batch", &f], None), 2, &["--impact-plane"]);
    assert_fails(
        &batting(
            &[
                "batch",
                &f,
                "--impact-plane",
                "-0.2",
                "--workspace=0,0,0,1,1,1",
            ],
            None,
        ),
        2,
        &["cannot be used"],
    );
    assert_fails(
        &batting(&["batch", &f, "--workspace=0,0,0,1,1"], None),
        2,
        &["--workspace", "6"],
    );
    assert_fails(
        &batting(&["batch", &f, "--workspace=0,0,0,1,-1,1"], None),
        2,
        &["--workspace", "min[1]"],
    );
    assert_fails(
        &batting(
            &["batch", &f, "--workspace=0,0,0,1,1,1", "--z-min", "0.1"],
            None,
        ),
        2,
        &["--z-min"],
    );
    assert_fails(
        &batting(
            &["batch", &f, "--impact-plane", "-0.2", "--frame", "deepmind"],
            None,
        ),
        2,
        &["record 0", "pos_x"],
    );
    assert_fails(
        &batting(&["batch", "/nonexistent.json", "--impact-plane", "0"], None),
        2,
        &["cannot open"],
    );
}

/// The batch settings are checked by the planner's request constructor, as a scenario's
/// are: a flight time beyond the 3 s return horizon, a non-finite spin or a target 1 km
/// away are bad input (exit status 2) naming the option, before any ball is planned.
#[test]
fn settings_are_checked_as_a_scenarios_are() {
    let f = temp_file("batch-settings", "json", BALLS);
    let plane = ["batch", f.as_str(), "--impact-plane", "-0.2"];
    let with = |extra: &[&str]| {
        let mut args = plane.to_vec();
        args.extend_from_slice(extra);
        batting(&args, None)
    };
    assert_fails(
        &with(&["--flight-time", "10"]),
        2,
        &["--flight-time", "10 s must lie in (0, 3] s"],
    );
    assert_fails(
        &with(&["--flight-time", "0"]),
        2,
        &["--flight-time", "(0, 3]"],
    );
    assert_fails(
        &with(&["--flight-time", "nan"]),
        2,
        &["--flight-time", "NaN"],
    );
    assert_fails(
        &with(&["--spin-y", "inf"]),
        2,
        &["--spin-y", "not a finite number"],
    );
    assert_fails(
        &with(&["--target=1000,0,0"]),
        2,
        &["--target", "exceeds the accepted 100 m"],
    );
    // The same flight time in a scenario file: the same check, the scenario's field name.
    let mut v = common::reference_json("paper-6-1.json");
    v["target"]["flight_time"] = serde_json::json!(10.0);
    let s = temp_file("batch-settings-scenario", "json", &v.to_string());
    assert_fails(
        &batting(&["plan", &s], None),
        2,
        &["target.flight_time", "10 s must lie in (0, 3] s"],
    );
}

#[test]
fn plot_draws_the_struck_and_landed_balls() {
    let f = temp_file("batch-plot-balls", "json", BALLS);
    let svg = std::env::temp_dir().join(format!("batting-batch-plot-{}.svg", std::process::id()));
    let svg_s = svg.to_str().unwrap();
    let run = batting(
        &["batch", &f, "--impact-plane", "-0.2", "--plot", svg_s],
        None,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.trim_start().starts_with("<svg") || text.contains("<svg"),
        "not an SVG"
    );
    assert!(text.trim_end().ends_with("</svg>"));
    // One ball returned: its outcome is in the legend with one impact and one landing.
    assert!(
        text.contains("returned: 1 stroke"),
        "legend missing the returned ball"
    );
    assert!(text.contains("1 impacts, 1 landings") || text.contains("1 impact, 1 landing"));
    let _ = std::fs::remove_file(&svg);
}
