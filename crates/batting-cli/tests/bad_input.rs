//! Bad input through the command line: every case exits non-zero, prints nothing on stdout
//! and one stderr line naming the field or the physical reason.

mod common;

use common::{assert_fails, batting, reference, temp_file};

/// The Sec. 6.1 scenario with `edit` applied to its JSON.
fn edited(tag: &str, edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v = common::reference_json("paper-6-1.json");
    edit(&mut v);
    temp_file(tag, "json", &v.to_string())
}

fn plan(path: &str) -> common::Run {
    batting(&["plan", path, "--json"], None)
}

#[test]
fn malformed_json() {
    let f = temp_file("malformed", "json", "{\"ball\": {\"position\": [1, 2, 3],");
    assert_fails(&plan(&f), 2, &["line 1"]);
}

#[test]
fn empty_file() {
    let f = temp_file("empty", "json", "");
    assert_fails(&plan(&f), 2, &["scenario"]);
}

#[test]
fn not_utf8() {
    let dir = std::env::temp_dir().join(format!("batting-cli-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("binary.json");
    std::fs::write(&path, [0xff, 0xfe, 0x00, 0x7b]).unwrap();
    assert_fails(&plan(path.to_str().unwrap()), 2, &["UTF-8"]);
}

#[test]
fn missing_file_and_directory() {
    assert_fails(
        &plan("/nonexistent/scenario.json"),
        2,
        &["cannot open", "/nonexistent/scenario.json"],
    );
    let dir = std::env::temp_dir();
    assert_fails(&plan(dir.to_str().unwrap()), 2, &["cannot"]);
}

#[test]
fn nan_in_toml() {
    let toml = "[ball]\nposition = [1.2, 0.7, nan]\nvelocity = [-3.0, 0.2, 1.5]\nspin = [0.0, 150.0, 0.0]\n\
                [impact]\ntime = 0.5\n[target]\nposition = [1.9, 0.8, 0.02]\nflight_time = 0.6\n\
                spin = { y = -100.0, z = 0.0 }\n";
    let f = temp_file("nan", "toml", toml);
    assert_fails(&plan(&f), 2, &["ball.position", "NaN"]);
}

#[test]
fn infinity_in_toml() {
    let toml = "[ball]\nposition = [1.2, 0.7, 0.9]\nvelocity = [-3.0, 0.2, 1.5]\nspin = [0.0, 150.0, 0.0]\n\
                [impact]\ntime = inf\n[target]\nposition = [1.9, 0.8, 0.02]\nflight_time = 0.6\n\
                spin = { y = -100.0, z = 0.0 }\n";
    let f = temp_file("inf", "toml", toml);
    assert_fails(&plan(&f), 2, &["impact.time"]);
}

#[test]
fn missing_field() {
    let f = edited("missing", |v| {
        v["target"].as_object_mut().unwrap().remove("flight_time");
    });
    assert_fails(&plan(&f), 2, &["flight_time"]);
}

#[test]
fn unknown_field() {
    let f = edited("unknown", |v| v["target"]["flighttime"] = 0.6.into());
    assert_fails(&plan(&f), 2, &["unknown field", "flighttime"]);
    let f = edited("unknown-top", |v| v["contakt"] = "paper".into());
    assert_fails(&plan(&f), 2, &["contakt"]);
}

#[test]
fn wrong_enum_value() {
    let f = edited("enum", |v| v["method"] = "liu2012".into());
    assert_fails(&plan(&f), 2, &["liu2012"]);
}

#[test]
fn negative_or_zero_times() {
    let f = edited("neg-flight", |v| v["target"]["flight_time"] = (-0.6).into());
    assert_fails(&plan(&f), 2, &["target.flight_time", "-0.6"]);
    let f = edited("zero-flight", |v| v["target"]["flight_time"] = 0.0.into());
    assert_fails(&plan(&f), 2, &["target.flight_time"]);
    let f = edited("neg-impact", |v| v["impact"]["time"] = (-0.5).into());
    assert_fails(&plan(&f), 2, &["impact.time"]);
    let f = edited("zero-impact", |v| v["impact"]["time"] = 0.0.into());
    assert_fails(&plan(&f), 2, &["impact.time"]);
}

#[test]
fn impact_time_not_beyond_epsilon() {
    // epsilon = 0.02 s: the trajectory would end before it starts.
    for (tag, t) in [("ti-eps", 0.02), ("ti-below-eps", 0.015)] {
        let f = edited(tag, |v| v["impact"]["time"] = t.into());
        assert_fails(&plan(&f), 2, &["impact.time", "epsilon"]);
    }
}

/// A valid scenario whose ball has fallen below the floor by the impact time is a physical
/// outcome, not bad input: exit status 1, naming the field that leads there.
#[test]
fn a_ball_below_the_floor_at_the_impact_is_no_plan_not_bad_input() {
    // The ball runs off the end of the table and falls to z ≈ −1.96 m by t_i = 0.599 s.
    let f = temp_file(
        "below-floor",
        "json",
        r#"{"ball":{"position":[1.2,0.2,0.6276779086676312],
            "velocity":[-7.030813116393966,-1.7952613288860966,-2.6487916470099067],
            "spin":[0.0,0.0,0.0]},
          "impact":{"time":0.5993102175315995},
          "target":{"position":[1.6,0.1,0.02],"flight_time":0.4,"spin":{"y":-100.0,"z":-100.0}}}"#,
    );
    assert_fails(&plan(&f), 1, &["impact.time", "below the floor"]);
}

#[test]
fn unreachable_spin() {
    // |dw| must stay below e_c |dv| (about 83.6 1/m times a few m/s): 5000 rad/s is far out.
    let f = edited("spin", |v| {
        v["method"] = "liu".into();
        v["target"]["spin"]["y"] = (-5000.0).into();
    });
    assert_fails(&plan(&f), 1, &["not reachable"]);
}

#[test]
fn non_orthonormal_orientation() {
    let f = edited("orientation", |v| {
        v["paddle"] = serde_json::json!({
            "position": [0.0, 0.0, 0.0],
            "orientation": [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            "velocity": [0.0, 0.0, 0.0],
            "angular_velocity": [0.0, 0.0, 0.0]
        });
    });
    assert_fails(&plan(&f), 2, &["paddle.orientation", "not a rotation"]);
    // A reflection is orthonormal but no rotation.
    let f = edited("reflection", |v| {
        v["paddle"] = serde_json::json!({
            "position": [0.0, 0.0, 0.0],
            "orientation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
            "velocity": [0.0, 0.0, 0.0],
            "angular_velocity": [0.0, 0.0, 0.0]
        });
    });
    assert_fails(&plan(&f), 2, &["paddle.orientation", "det"]);
}

#[test]
fn wrong_array_length() {
    let f = edited("len", |v| {
        v["ball"]["velocity"] = serde_json::json!([-3.0, 0.2])
    });
    assert_fails(&plan(&f), 2, &["velocity"]);
}

#[test]
fn early_contact_is_refused() {
    // The paddle starts where the ball is at t = 0, facing it: they touch at once.
    let f = edited("early", |v| {
        v["paddle"] = serde_json::json!({
            "position": [1.2, 0.7, 0.9],
            "orientation": [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]],
            "velocity": [0.0, 0.0, 0.0],
            "angular_velocity": [0.0, 0.0, 0.0]
        });
    });
    assert_fails(&plan(&f), 1, &["early contact"]);
    assert_fails(&batting(&["simulate", &f], None), 1, &["early contact"]);
}

#[test]
fn bad_options() {
    let f = reference("paper-6-1.json");
    assert_fails(&batting(&["plan", &f, "--rate", "0"], None), 2, &["rate"]);
    assert_fails(&batting(&["plan", &f, "--rate", "-5"], None), 2, &["rate"]);
    assert_fails(
        &batting(&["plan", &f, "--rate", "fast"], None),
        2,
        &["--rate"],
    );
    assert_fails(
        &batting(&["bench", &f, "--iterations", "0"], None),
        2,
        &["--iterations"],
    );
    assert_fails(&batting(&["plan", &f, "--bogus"], None), 2, &["--bogus"]);
    assert_fails(&batting(&["plan"], None), 2, &["FILE"]);
    assert_fails(&batting(&[], None), 2, &["subcommand"]);
    assert_fails(&batting(&["fly"], None), 2, &["fly"]);
}

#[test]
fn bad_input_on_every_subcommand() {
    let f = temp_file("malformed-all", "json", "{ not json");
    for sub in ["plan", "simulate", "bench"] {
        assert_fails(&batting(&[sub, &f], None), 2, &["scenario"]);
        assert_fails(&batting(&[sub, &f, "--json"], None), 2, &["scenario"]);
    }
}

#[test]
fn oversized_input_is_refused() {
    let big = " ".repeat((1 << 20) + 10);
    assert_fails(&batting(&["plan", "-"], Some(&big)), 2, &["larger than"]);
}

#[test]
fn a_negative_ball_mass_is_bad_input() {
    let f = edited("negative-mass", |v| {
        v["parameters"] = serde_json::json!({"m": -0.001});
    });
    assert_fails(&plan(&f), 2, &["parameters.m", "-0.001", "> 0"]);
}

#[test]
fn a_spin_beyond_the_physical_bound_is_refused() {
    let f = edited("huge-spin", |v| {
        v["ball"]["spin"] = serde_json::json!([0.0, 1e12, 0.0]);
    });
    assert_fails(
        &plan(&f),
        2,
        &["ball.spin", "exceeds the accepted 1000 rad/s by"],
    );
}
