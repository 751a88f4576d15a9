//! `batting robustness` end to end: the JSON report's shape, its independence of the
//! thread count, the table, the landing scatter, and the failure contract.

mod common;

use common::{assert_fails, batting, ok_json, reference, temp_file};
use serde_json::Value;

fn run_with_threads(threads: &str, args: &[&str]) -> common::Run {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_batting"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("the batting binary runs");
    common::Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).unwrap(),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

#[test]
fn the_json_report_is_identical_for_one_and_two_threads() {
    let file = reference("paper-6-1.json");
    let args = [
        "robustness",
        &file,
        "--trials",
        "40",
        "--seed",
        "9",
        "--sigma-model",
        "0.05",
        "--json",
        "--no-timing",
    ];
    let one = run_with_threads("1", &args);
    let two = run_with_threads("2", &args);
    let v = ok_json(&one);
    ok_json(&two);
    assert_eq!(one.stdout, two.stdout, "output depends on the thread count");
    assert_eq!(v["format_version"], 1);
    assert_eq!(v["trials"], 40);
    assert_eq!(v["seed"], 9);
    assert!(v.get("timing").is_none());
    let s = &v["sigmas"];
    assert_eq!(s["position_m"], 0.002);
    assert_eq!(s["velocity_m_s"], 0.05);
    // 0.1 |ω| with ω = (0, 150, 0) rad/s.
    assert!((s["spin_rad_s"].as_f64().unwrap() - 15.0).abs() <= 1e-12);
    assert_eq!(s["drag_relative"], 0.05);
    let rows = v["rows"].as_array().unwrap();
    let variants: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| {
            (
                r["method"].as_str().unwrap(),
                r["contact"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        variants,
        [
            ("full", "radius-aware"),
            ("full", "paper"),
            ("liu", "radius-aware"),
            ("liu", "paper")
        ]
    );
    for r in rows {
        assert!(r["replan_rate_hz"].is_null());
        let n = r["returned"].as_u64().unwrap()
            + r["missed"].as_u64().unwrap()
            + r["failed"]["count"].as_u64().unwrap();
        assert_eq!(n, 40, "{r}");
        let e = &r["landing_error_m"];
        let (med, p90, p99) = (
            e["median"].as_f64().unwrap(),
            e["p90"].as_f64().unwrap(),
            e["p99"].as_f64().unwrap(),
        );
        assert!(0.0 <= med && med <= p90 && p90 <= p99, "{e}");
        let (w5, w10) = (
            r["within_5cm"].as_f64().unwrap(),
            r["within_10cm"].as_f64().unwrap(),
        );
        assert!(0.0 <= w5 && w5 <= w10 && w10 <= 1.0, "{r}");
        let c = r["cleared_net_and_on_court"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&c));
    }
}

#[test]
fn the_table_names_every_variant_and_the_plot_is_an_svg() {
    let dir = std::env::temp_dir().join(format!("batting-robustness-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("scatter.svg");
    let file = reference("paper-6-1.json");
    let run = batting(
        &[
            "robustness",
            &file,
            "--trials",
            "8",
            "--plot",
            svg.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
    for w in [
        "paper-6-1.json",
        "8 trials",
        "full",
        "liu",
        "radius-aware",
        "paper",
        "median",
        "p99",
        "timing:",
    ] {
        assert!(run.stdout.contains(w), "table lacks {w:?}:\n{}", run.stdout);
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    assert!(text.contains("full, radius-aware") && text.contains("liu, paper"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_timing_is_reported_unless_asked_not_to() {
    let file = reference("paper-6-1.json");
    let v: Value = ok_json(&batting(
        &[
            "robustness",
            &file,
            "--trials",
            "2",
            "--threads",
            "1",
            "--json",
        ],
        None,
    ));
    let t = &v["timing"];
    assert_eq!(t["threads"], 1);
    assert!(t["wall_s"].as_f64().unwrap() > 0.0);
    assert!(t["per_trial_ms"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_requests_fail_with_one_line() {
    let file = reference("paper-6-1.json");
    assert_fails(
        &batting(&["robustness", &file, "--sigma-position", "-0.1"], None),
        2,
        &["sigmas.position_m", "-0.1"],
    );
    assert_fails(
        &batting(&["robustness", &file, "--trials", "0"], None),
        2,
        &["--trials"],
    );
    // Capped rates, refused before any trial runs (they once filled memory or looped).
    assert_fails(
        &batting(
            &[
                "robustness",
                &file,
                "--replan-rate",
                "100",
                "--camera-rate",
                "1e12",
            ],
            None,
        ),
        2,
        &["--camera-rate", "10000 Hz"],
    );
    assert_fails(
        &batting(&["robustness", &file, "--replan-rate", "1e9"], None),
        2,
        &["--replan-rate", "camera rate 500 Hz"],
    );
    let track = temp_file(
        "robustness-track",
        "json",
        r#"{"ball": {"spin": [0, 150, 0], "track": [{"t": 0, "position": [1.2, 0.7, 0.9]},
            {"t": 0.02, "position": [1.14, 0.704, 0.928]}]},
            "impact": {"time": 0.5},
            "target": {"position": [1.9, 0.8, 0.02], "flight_time": 0.6, "spin": {"y": -100, "z": 0}}}"#,
    );
    assert_fails(
        &batting(&["robustness", &track, "--trials", "2"], None),
        2,
        &["ball", "track"],
    );
}

#[test]
fn replanning_rows_join_the_study_and_beat_the_single_plan() {
    // With a 2 mm camera, replanning at 100 Hz must land closer than the single
    // plan from the first 50 ms of measurements (the single plan's estimate is from 25
    // frames; by t_i − ε the replans have seen ~10x more). Few trials keep the test fast.
    let file = reference("paper-6-1.json");
    let args = [
        "robustness",
        &file,
        "--trials",
        "12",
        "--replan-rate",
        "100",
        "--json",
        "--no-timing",
    ];
    let one = run_with_threads("1", &args);
    let two = run_with_threads("2", &args);
    assert_eq!(
        one.stdout, two.stdout,
        "replanning rows depend on the thread count"
    );
    let v = ok_json(&one);
    let rows = v["rows"].as_array().unwrap();
    // Four study variants, then the single plan and the 100 Hz replanning.
    assert_eq!(rows.len(), 6, "{v}");
    let single = &rows[4];
    let replan = &rows[5];
    assert!(single["replan_rate_hz"].is_null());
    assert_eq!(replan["replan_rate_hz"].as_f64(), Some(100.0));
    assert_eq!(replan["experiment"], "camera-replanning");
    // Timing fields are left out with --no-timing, present without it.
    assert!(replan.get("planning_us_per_stroke").is_none());
    let med = |r: &Value| r["landing_error_m"]["median"].as_f64().unwrap();
    assert!(
        med(replan) < med(single),
        "{} vs {}",
        med(replan),
        med(single)
    );
    assert_eq!(replan["failed"].as_u64(), Some(0));
    let timed = ok_json(&batting(
        &[
            "robustness",
            &file,
            "--trials",
            "2",
            "--replan-rate",
            "100",
            "--json",
        ],
        None,
    ));
    assert!(timed["rows"][5]["planning_us_per_stroke"].as_f64().unwrap() > 0.0);
}
