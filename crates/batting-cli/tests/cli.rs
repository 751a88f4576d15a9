//! The `batting` binary end to end on the reference scenarios: plan, simulate, bench,
//! schema, help, JSON and TOML input.

mod common;

use common::{batting, max_abs_diff, numbers, ok_json, reference, reference_json, temp_file};
use serde_json::Value;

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

fn plan_json(path: &str) -> Value {
    ok_json(&batting(&["plan", path, "--json", "--no-timing"], None))
}

#[test]
fn plan_moving_paddle_matches_reference() {
    let out = plan_json(&reference("moving-paddle-example.json"));
    let exp = reference_json("moving-paddle-example-expected.json");
    assert_eq!(out["format_version"], 1);
    let (i, e) = (&out["impact"], &exp["impact"]);
    for (k, tol) in [
        ("time", 1e-15),
        ("ball_position", REFERENCE_TOL),
        ("ball_velocity_before", REFERENCE_TOL),
        ("ball_spin_before", SPIN_TOL),
        ("ball_velocity_after", REFERENCE_TOL),
        ("ball_spin_after", SPIN_TOL),
    ] {
        let d = max_abs_diff(&numbers(&wrap(&i[k])), &numbers(&wrap(&e[k])));
        assert!(d <= tol, "impact.{k}: off by {d:e}");
    }
    for k in ["position", "orientation", "velocity"] {
        let d = max_abs_diff(&numbers(&out["paddle"][k]), &numbers(&exp["paddle"][k]));
        assert!(d <= REFERENCE_TOL, "paddle.{k}: off by {d:e}");
    }
    let t = &out["trajectory"];
    let et = &exp["trajectory"];
    for k in ["start_time", "end_time"] {
        let d = (t[k].as_f64().unwrap() - et[k].as_f64().unwrap()).abs();
        assert!(d <= 1e-12, "trajectory.{k}: off by {d:e}");
    }
    let cost = t["cost"]["rotational"].as_f64().unwrap();
    let cost_exp = et["cost_rotational"].as_f64().unwrap();
    let rel = (cost - cost_exp).abs() / cost_exp;
    assert!(
        rel <= REFERENCE_TOL,
        "rotational cost {cost} vs {cost_exp}: relative {rel:e}"
    );
    // The reference's times are t_b k / 4; the output's 101 samples are t_b k / 100.
    let samples = t["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 101);
    let mut checked = 0;
    for (key, r) in et["orientation_at"].as_object().unwrap() {
        let when: f64 = key.parse().unwrap();
        let s = samples
            .iter()
            .min_by(|a, b| {
                let da = (a["t"].as_f64().unwrap() - when).abs();
                let db = (b["t"].as_f64().unwrap() - when).abs();
                da.total_cmp(&db)
            })
            .unwrap();
        // The keys are rounded to 12 decimals; an angular speed of a few rad/s turns that
        // into ~1e-12 in the entries.
        assert!(
            (s["t"].as_f64().unwrap() - when).abs() <= 1e-12,
            "no sample at t = {key}"
        );
        let d = max_abs_diff(&numbers(&s["orientation"]), &numbers(r));
        assert!(d <= REFERENCE_TOL, "orientation at t = {key}: off by {d:e}");
        checked += 1;
    }
    assert_eq!(checked, 5);
    // The arc starts in the scenario's paddle state.
    let scenario = reference_json("moving-paddle-example.json");
    let s0 = &samples[0];
    for (k, tol) in [
        ("position", 1e-12),
        ("orientation", 1e-9),
        ("velocity", 1e-9),
        ("angular_velocity", 1e-6),
    ] {
        let d = max_abs_diff(&numbers(&s0[k]), &numbers(&scenario["paddle"][k]));
        assert!(d <= tol, "start {k}: off by {d:e}");
    }
    assert!(
        out.get("timing_us").is_none(),
        "--no-timing leaves timing_us out"
    );
}

/// A scalar as a one-element array, so that `numbers` takes both.
fn wrap(v: &Value) -> Value {
    if v.is_array() {
        v.clone()
    } else {
        Value::Array(vec![v.clone()])
    }
}

#[test]
fn plan_output_shape_and_command_rate() {
    let path = reference("paper-6-1.json");
    let out = ok_json(&batting(&["plan", &path, "--json", "--rate", "500"], None));
    for k in [
        "format_version",
        "clock",
        "impact",
        "paddle",
        "trajectory",
        "command",
        "checks",
        "timing_us",
    ] {
        assert!(out.get(k).is_some(), "missing {k}");
    }
    for k in [
        "forward",
        "backward",
        "reset_inverse",
        "trajectory",
        "total",
    ] {
        assert!(
            out["timing_us"][k].as_f64().unwrap() >= 0.0,
            "timing_us.{k}"
        );
    }
    let cmd = &out["command"];
    assert_eq!(cmd["rate_hz"], 500.0);
    let samples = cmd["samples"].as_array().unwrap();
    // From 0 to t_i + delta + 0.1 s = 0.62 s at 2 ms: 311 samples.
    assert_eq!(samples.len(), 311);
    let dt = samples[1]["t"].as_f64().unwrap() - samples[0]["t"].as_f64().unwrap();
    assert!((dt - 2e-3).abs() < 1e-12);
    assert!(out["checks"]["lands_on_opponent_court"].as_bool().unwrap());
}

#[test]
fn no_timing_output_is_reproducible_byte_for_byte() {
    let path = reference("moving-paddle-example.json");
    let a = batting(&["plan", &path, "--json", "--no-timing"], None);
    let b = batting(&["plan", &path, "--json", "--no-timing"], None);
    assert_eq!(a.code, 0);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn toml_and_stdin_give_the_same_plan() {
    let toml = "[ball]\nposition = [1.2, 0.7, 0.9]\nvelocity = [-3.0, 0.2, 1.5]\nspin = [0.0, 150.0, 0.0]\n\
                [impact]\ntime = 0.5\n[target]\nposition = [1.9, 0.8, 0.02]\nflight_time = 0.6\n\
                spin = { y = -100.0, z = 0.0 }\n";
    let json_path = reference("paper-6-1.json");
    let want = batting(&["plan", &json_path, "--json", "--no-timing"], None);
    assert_eq!(want.code, 0, "{}", want.stderr);
    // By extension, by content (no extension), and on standard input.
    let by_ext = temp_file("same-toml", "toml", toml);
    let sniffed = temp_file("same-sniffed", "txt", toml);
    for run in [
        batting(&["plan", &by_ext, "--json", "--no-timing"], None),
        batting(&["plan", &sniffed, "--json", "--no-timing"], None),
        batting(&["plan", "-", "--json", "--no-timing"], Some(toml)),
    ] {
        assert_eq!(run.code, 0, "{}", run.stderr);
        assert_eq!(run.stdout, want.stdout);
    }
}

#[test]
fn plan_sec_6_1_prints_the_papers_values() {
    // Sec. 6.1 prints p_B^i, v_B^-, v_B^+, R_P^i, v_P^i to 4 decimals; the contact model
    // does not change them. The bound is 5e-4: the paper's MATLAB ode45 at its
    // default tolerance moves the velocities by up to 2.7e-4 (ball-dynamics' Sec. 6.1 test).
    let out = plan_json(&reference("paper-6-1.json"));
    let exp = reference_json("paper-6-1-expected.json");
    for (ours, theirs) in [
        (
            &out["impact"]["ball_position"],
            &exp["impact_ball_position"],
        ),
        (
            &out["impact"]["ball_velocity_before"],
            &exp["impact_ball_velocity_before"],
        ),
        (
            &out["impact"]["ball_velocity_after"],
            &exp["impact_ball_velocity_after"],
        ),
        (&out["paddle"]["orientation"], &exp["paddle_orientation"]),
        (&out["paddle"]["velocity"], &exp["paddle_velocity"]),
    ] {
        let d = max_abs_diff(&numbers(ours), &numbers(theirs));
        assert!(d <= 5e-4, "{ours} vs printed {theirs}: off by {d:e}");
    }
}

#[test]
fn simulate_radius_aware_meets_the_ball_as_planned() {
    let out = ok_json(&batting(
        &["simulate", &reference("paper-6-1.json"), "--json"],
        None,
    ));
    assert_eq!(out["outcome"], "returned");
    for k in [
        "impact_time_error",
        "impact_position_error",
        "landing_time_error",
        "landing_position_error",
        "contact_time",
        "landing_time",
        "landing_position",
        "cleared_net",
        "landed_on_opponent_court",
    ] {
        assert!(out.get(k).is_some_and(|v| !v.is_null()), "missing {k}");
    }
    // The radius-aware contact puts the paddle where the ball's surface is at t_i.
    assert!(out["impact_time_error"].as_f64().unwrap().abs() <= 1e-6);
    assert!(out["landing_position_error"].as_f64().unwrap() <= 1e-6);
    assert_eq!(out["cleared_net"], true);
    assert_eq!(out["landed_on_opponent_court"], true);
}

#[test]
fn simulate_paper_protocol_reproduces_sec_6_1_errors() {
    // Sec. 6.1 prints dt_i = 4.5e-3 s and dp_i = 1.73e-2 m under its contact
    // (p_P^i = p_B^i): the ball meets the paddle plane about r / |v_n| early.
    let mut v = reference_json("paper-6-1.json");
    v["contact"] = "paper".into();
    let f = temp_file("paper-contact", "json", &v.to_string());
    let out = ok_json(&batting(&["simulate", &f, "--json"], None));
    let exp = &reference_json("paper-6-1-expected.json")["closed_loop_errors_paper_protocol"];
    for (ours, theirs) in [
        ("impact_time_error", "dt_i"),
        ("impact_position_error", "dp_i"),
    ] {
        let (o, p) = (out[ours].as_f64().unwrap(), exp[theirs].as_f64().unwrap());
        assert!(
            (o - p).abs() <= 0.1 * p,
            "{ours} = {o:e}, the paper's {p:e}"
        );
    }
}

#[test]
fn bench_reports_stages_and_zero_allocations() {
    let out = ok_json(&batting(
        &[
            "bench",
            &reference("moving-paddle-example.json"),
            "--json",
            "--iterations",
            "5",
        ],
        None,
    ));
    assert_eq!(out["iterations"], 5);
    for stat in ["median_us", "p99_us"] {
        for k in [
            "forward",
            "backward",
            "reset_inverse",
            "trajectory",
            "total",
        ] {
            assert!(out[stat][k].as_f64().unwrap() > 0.0, "{stat}.{k}");
        }
    }
    // Allocation counts do not depend on timing: the planner allocates nothing.
    assert_eq!(out["allocations_per_plan"], 0.0);
    assert_eq!(out["allocations_max"], 0);
}

#[test]
fn schema_describes_every_document() {
    let out = ok_json(&batting(&["schema", "--json"], None));
    for k in [
        "scenario",
        "plan_output",
        "simulation_output",
        "bench_output",
    ] {
        assert!(
            out[k]["properties"].is_object(),
            "{k} schema has properties"
        );
    }
    let props = out["scenario"]["properties"].as_object().unwrap();
    for k in [
        "ball",
        "impact",
        "target",
        "paddle",
        "contact",
        "method",
        "parameters",
    ] {
        assert!(props.contains_key(k), "scenario.{k}");
    }
    let one = ok_json(&batting(&["schema", "scenario", "--json"], None));
    assert_eq!(one, out["scenario"]);
}

#[test]
fn plan_help_documents_every_scenario_field() {
    let help = batting(&["plan", "--help"], None);
    assert_eq!(help.code, 0);
    for field in [
        "ball.position",
        "ball.velocity",
        "ball.spin",
        "ball.track[].t",
        "ball.track[].position",
        "impact.time",
        "target.position",
        "target.flight_time",
        "target.spin.y",
        "target.spin.z",
        "paddle.orientation",
        "paddle.angular_velocity",
        "contact",
        "\"radius-aware\"",
        "method",
        "\"liu\"",
        "parameters.e_w",
        "parameters.paddle_radius",
        "--no-timing",
        "--rate",
    ] {
        assert!(help.stdout.contains(field), "plan --help lacks {field}");
    }
    let top = batting(&["--help"], None);
    assert!(top.stdout.contains("EXIT STATUS"));
    for sub in ["simulate", "bench", "schema"] {
        let h = batting(&[sub, "--help"], None);
        assert_eq!(h.code, 0);
        assert!(h.stdout.contains("--json"), "{sub} --help");
    }
}

#[test]
fn readable_summaries_carry_units() {
    let path = reference("paper-6-1.json");
    let plan = batting(&["plan", &path], None);
    assert_eq!(plan.code, 0, "{}", plan.stderr);
    for w in ["t_i = 0.500000 s", "m/s", "rad/s", "rad²/s³", "µs"] {
        assert!(
            plan.stdout.contains(w),
            "plan summary lacks {w:?}:\n{}",
            plan.stdout
        );
    }
    let sim = batting(&["simulate", &path], None);
    assert_eq!(sim.code, 0, "{}", sim.stderr);
    assert!(sim.stdout.contains("returned") && sim.stdout.contains("dt_i"));
    let bench = batting(&["bench", &path, "--iterations", "2"], None);
    assert_eq!(bench.code, 0, "{}", bench.stderr);
    assert!(bench.stdout.contains("median") && bench.stdout.contains("allocations"));
    let schema = batting(&["schema"], None);
    assert!(schema.stdout.contains("ball.position"));
}
