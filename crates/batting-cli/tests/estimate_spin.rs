//! `"spin": "estimate"` through the command line: a track plans and reports its estimate;
//! the bad forms exit 2 naming the field and what is missing.

mod common;

use common::{assert_fails, batting, ok_json, temp_file};
use serde_json::{Value, json};

/// Sec. 6.1's scenario with its ball replaced by a noise-free track of `n` positions at
/// 200 Hz of a drag-free parabola from its state (the estimator fits it with the full model:
/// residuals of a few mm, enough to plan).
fn with_track(tag: &str, n: usize, extra: impl FnOnce(&mut Value)) -> String {
    let mut v = common::reference_json("paper-6-1.json");
    let (p, u) = ([1.2, 0.7, 0.9], [-3.0, 0.2, 1.5]);
    let track: Vec<Value> = (0..n)
        .map(|k| {
            let t = k as f64 / 200.0;
            json!({"t": t, "position": [p[0] + u[0] * t, p[1] + u[1] * t,
                                         p[2] + u[2] * t - 0.5 * 9.81 * t * t]})
        })
        .collect();
    v["ball"] = json!({"track": track, "spin": "estimate"});
    extra(&mut v);
    temp_file(tag, "json", &v.to_string())
}

fn plan(path: &str) -> common::Run {
    batting(&["plan", path, "--json"], None)
}

#[test]
fn a_track_with_estimated_spin_plans_and_reports_the_estimate() {
    let f = with_track("estimate-ok", 40, |v| {
        v["ball"]["spin_prior"] = json!({"mean": [0.0, 0.0, 0.0], "sigma": 100.0});
    });
    let out = ok_json(&plan(&f));
    let e = &out["ball_estimate"];
    assert_eq!(e["spin"].as_array().unwrap().len(), 3, "{e}");
    let sigma: Vec<f64> = e["spin_sigma"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    // Every σ is finite, positive and at most the prior's.
    assert!(
        sigma.iter().all(|s| *s > 0.0 && *s <= 100.0 + 1e-9),
        "{sigma:?}"
    );
    assert!(e["weak_spin_axes"].is_array());
    assert!((e["time"].as_f64().unwrap() - 0.195).abs() < 1e-12);
    // The existing fields are unchanged in form.
    assert!(out["impact"]["time"].is_number());
    // A known spin prints no estimate.
    let known = ok_json(&plan(&common::reference("paper-6-1.json")));
    assert!(known.get("ball_estimate").is_none());
}

#[test]
fn estimate_with_a_state_is_bad_input() {
    let mut v = common::reference_json("paper-6-1.json");
    v["ball"]["spin"] = json!("estimate");
    let f = temp_file("estimate-state", "json", &v.to_string());
    assert_fails(&plan(&f), 2, &["ball.spin", "track"]);
}

#[test]
fn estimate_needs_eight_points_over_50_ms() {
    let f = with_track("estimate-short", 7, |_| {});
    assert_fails(
        &plan(&f),
        2,
        &["ball.track", "7 points", "at least 8 points"],
    );
    // 10 points at 200 Hz span 0.045 s.
    let f = with_track("estimate-brief", 10, |_| {});
    assert_fails(&plan(&f), 2, &["ball.track", "0.0450 s", "0.05 s"]);
}

#[test]
fn a_prior_without_estimate_or_with_a_bad_sigma_is_bad_input() {
    let mut v = common::reference_json("paper-6-1.json");
    v["ball"]["spin_prior"] = json!({"sigma": 10.0});
    let f = temp_file("prior-known", "json", &v.to_string());
    assert_fails(&plan(&f), 2, &["ball.spin_prior", "estimate"]);
    let f = with_track("prior-sigma", 40, |v| {
        v["ball"]["spin_prior"] = json!({"sigma": -1.0});
    });
    assert_fails(&plan(&f), 2, &["ball.spin_prior.sigma", "-1"]);
}
