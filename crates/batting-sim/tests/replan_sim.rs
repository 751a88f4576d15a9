//! The closed loop with replanning: with exact measurements replanning
//! reproduces the first plan's impact and landing; the composed motion is continuous at
//! every switch; with noise, replanning lands closer than the single plan; the summary row.

use batting_format::Scenario;
use batting_planner::replan::CONTINUITY_TOLERANCE;
use batting_planner::{Error, PlanRequest, plan};
use batting_sim::replan_sim::{
    ReplanConfig, TrialResult, aggregate, run_row, run_trial, run_trial_with_motion,
};
use batting_sim::simulate;
use batting_sim::simulate::Outcome;
use nalgebra::UnitQuaternion;
use test_support::reference_parsed;

fn sec_6_1() -> PlanRequest {
    reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap()
}

fn exact(rate: Option<f64>) -> ReplanConfig {
    ReplanConfig {
        position_sigma: 0.0,
        replan_rate_hz: rate,
        ..ReplanConfig::default()
    }
}

/// With exact measurements the fit over any window is the true state (to the fit's
/// tolerances: its flights at rtol 1e-10 and MINPACK's 1e-10 relative stopping, ≈ 1e-10 m
/// and 1e-10 m/s), so every replan's impact is the first plan's and the composed motion is
/// the first plan's own (the rest of an Euler–Lagrange solution solves the replan).
#[test]
fn exact_measurements_reproduce_the_first_plan_and_its_landing() {
    let req = sec_6_1();
    let single = run_trial(&req, &exact(None), 1).unwrap();
    let (looped, motion) = run_trial_with_motion(&req, &exact(Some(100.0)), 1).unwrap();
    assert_eq!(single.plans, 1);
    assert!(looped.plans > 40, "{} plans", looped.plans);
    assert_eq!(looped.failed_replans, 0);
    let (a, b) = (&looped.first_impact, &looped.final_impact);
    assert_eq!(a.time, b.time);
    let d = (a.ball_position - b.ball_position)
        .amax()
        .max((a.ball_velocity_before - b.ball_velocity_before).amax())
        .max((a.ball_velocity_after - b.ball_velocity_after).amax());
    eprintln!("first vs last plan's impact: {d:.2e}");
    assert!(d <= 1e-9, "{d:e}");
    for p in motion.plans() {
        let e = (p.impact.ball_position - a.ball_position).amax();
        assert!(e <= 1e-9, "replan at {}: {e:e}", p.motion.trajectory.t_a());
    }
    // The first plan itself (planned at t = 50 ms, the paddle at rest until then) strikes
    // as `plan` does from t = 0: the same impact and paddle at the impact.
    let whole = plan(&req).unwrap();
    let e = (whole.impact.ball_position - a.ball_position)
        .amax()
        .max((whole.impact.ball_velocity_after - a.ball_velocity_after).amax());
    assert!(e <= 1e-9, "against plan: {e:e}");
    // The landings: the replanned loop's motion is the single plan's to the stored paths'
    // 1e-8 (tests/replan.rs), which moves the contact by ≈ 1e-8 m and the return's
    // velocity by ≈ 1e-8 m/s, i.e. the landing by ≈ 1e-8 m over the 0.6 s flight: 1e-7 m.
    // And with the radius-aware contact each loop closes exactly (tests/paper_6_1.rs: only
    // the event location and the integrations separate plan and simulation; 1e-6 m there).
    let (ls, ll) = (
        single.report.landing.unwrap().position,
        looped.report.landing.unwrap().position,
    );
    eprintln!(
        "landing error single {:.3e} m, replanned {:.3e} m, apart {:.2e} m",
        single.landing_error.unwrap(),
        looped.landing_error.unwrap(),
        (ls - ll).norm()
    );
    assert!((ls - ll).norm() <= 1e-7);
    assert!(single.landing_error.unwrap() < 1e-6 && looped.landing_error.unwrap() < 1e-6);
    assert!(looped.cleared_net && looped.on_opponent_court);
    // `simulate` of `plan` (whose motion starts at 0 rather than 50 ms) lands there too.
    let sim = simulate(&req, &whole).unwrap();
    assert_eq!(sim.outcome, Outcome::Returned);
    assert!(sim.landing_position_error.unwrap() < 1e-6);
}

fn angle(a: &nalgebra::Rotation3<f64>, b: &nalgebra::Rotation3<f64>) -> f64 {
    let d =
        UnitQuaternion::from_rotation_matrix(a).inverse() * UnitQuaternion::from_rotation_matrix(b);
    2.0 * d.imag().norm().atan2(d.w.abs())
}

#[test]
fn the_composed_motion_is_continuous_at_every_replan() {
    let req = sec_6_1();
    let (r, motion) = run_trial_with_motion(&req, &ReplanConfig::replanning_at(500.0), 7).unwrap();
    let plans = motion.plans();
    assert_eq!(plans.len(), r.plans);
    assert!(plans.len() > 200, "{} plans", plans.len());
    let mut worst: f64 = 0.0;
    for w in plans.windows(2) {
        let t = w[1].motion.trajectory.t_a();
        let (a, b) = (w[0].motion.eval(t).unwrap(), w[1].motion.eval(t).unwrap());
        let j = (a.position - b.position)
            .amax()
            .max((a.velocity - b.velocity).amax())
            .max(angle(&a.orientation, &b.orientation))
            .max((a.angular_velocity - b.angular_velocity).amax());
        worst = worst.max(j);
        // The composition switches there.
        let c = motion.eval(t).unwrap();
        assert_eq!(c.position, b.position);
    }
    eprintln!("{} switches, largest jump {worst:e}", plans.len() - 1);
    assert!(worst <= CONTINUITY_TOLERANCE);
}

/// Noisy measurements (σ = 2 mm, 500 Hz): on 8 seeded trials the replanned loop lands
/// closer than the single plan from the first 50 ms, on average and in the worst trial.
/// (The full distributions, 200 trials each, are the `replan_study` example's.)
#[test]
fn replanning_lands_closer_than_the_single_plan() {
    let req = sec_6_1();
    let (mut single, mut replanned) = (Vec::new(), Vec::new());
    for seed in 0..8 {
        let s = run_trial(&req, &ReplanConfig::default(), seed).unwrap();
        let r = run_trial(&req, &ReplanConfig::replanning_at(100.0), seed).unwrap();
        assert_eq!(r.failed_replans, 0);
        single.push(s.landing_error.unwrap());
        replanned.push(r.landing_error.unwrap());
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "single: mean {:.4} max {:.4} m; 100 Hz: mean {:.4} max {:.4} m",
        mean(&single),
        max(&single),
        mean(&replanned),
        max(&replanned)
    );
    assert!(mean(&replanned) < mean(&single));
    assert!(max(&replanned) < max(&single));
}

#[test]
fn the_row_summarises_the_trials() {
    let req = sec_6_1();
    let cfg = ReplanConfig::replanning_at(100.0);
    let results: Vec<Result<TrialResult, Error>> =
        (0..4).map(|k| run_trial(&req, &cfg, 10 + k)).collect();
    let row = aggregate(&cfg, &results);
    let mut errors: Vec<f64> = results
        .iter()
        .map(|r| r.as_ref().unwrap().landing_error.unwrap())
        .collect();
    errors.sort_by(f64::total_cmp);
    // Nearest rank: the ⌈q n⌉-th smallest of 4.
    assert_eq!(row.landing_error_m.median, Some(errors[1]));
    assert_eq!(row.landing_error_m.p90, Some(errors[3]));
    assert_eq!(row.returned, 4);
    assert_eq!(row.trials, 4);
    let per_stroke: f64 = results
        .iter()
        .map(|r| r.as_ref().unwrap().planning_us)
        .sum::<f64>()
        / 4.0;
    assert!((row.planning_us_per_stroke - per_stroke).abs() <= 1e-9 * per_stroke);
    let again = run_row(&req, &cfg, 4, 10);
    assert_eq!(row, row_without_times(&row, &again));
    let json = serde_json::to_value(&row).unwrap();
    assert_eq!(json["replan_rate_hz"], 100.0);
    assert!(json["planning_us_per_stroke"].as_f64().unwrap() > 0.0);
    let single = serde_json::to_value(aggregate(&ReplanConfig::default(), &results)).unwrap();
    assert!(single["replan_rate_hz"].is_null());
    // An errored trial counts as failed, not as a landing.
    let mut with_failure = results;
    with_failure.push(Err(Error::InvalidField {
        field: "x",
        reason: "y".into(),
    }));
    let row = aggregate(&cfg, &with_failure);
    assert_eq!((row.trials, row.returned, row.failed), (5, 4, 1));
    assert_eq!(row.within_5cm, 4.0 / 5.0);
}

/// Two runs of the same row agree except for the wall times.
fn row_without_times(
    a: &batting_sim::replan_sim::ReplanRow,
    b: &batting_sim::replan_sim::ReplanRow,
) -> batting_sim::replan_sim::ReplanRow {
    batting_sim::replan_sim::ReplanRow {
        planning_us_per_stroke: a.planning_us_per_stroke,
        planning_us_per_plan: a.planning_us_per_plan,
        estimation_us_per_stroke: a.estimation_us_per_stroke,
        ..b.clone()
    }
}

#[test]
fn bad_settings_are_typed_errors() {
    let req = sec_6_1();
    for (cfg, field) in [
        (
            ReplanConfig {
                position_sigma: -1.0,
                ..ReplanConfig::default()
            },
            "position_sigma",
        ),
        (
            ReplanConfig {
                camera_rate_hz: 0.0,
                ..ReplanConfig::default()
            },
            "camera_rate_hz",
        ),
        (
            ReplanConfig {
                window: f64::NAN,
                ..ReplanConfig::default()
            },
            "window",
        ),
        (ReplanConfig::replanning_at(-5.0), "replan_rate_hz"),
        // The caps: a camera beyond 10 kHz, a replan rate beyond the camera's, a startup
        // beyond the prediction horizon.
        (
            ReplanConfig {
                camera_rate_hz: 1e12,
                ..ReplanConfig::default()
            },
            "camera_rate_hz",
        ),
        (ReplanConfig::replanning_at(1e9), "replan_rate_hz"),
        (
            ReplanConfig {
                startup: 10.0,
                ..ReplanConfig::default()
            },
            "startup",
        ),
    ] {
        match run_trial(&req, &cfg, 0) {
            Err(Error::InvalidField { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    // The trial strikes at a fixed time.
    let plane = req
        .with_impact(
            batting_planner::impact::ImpactSelection::Plane {
                x: -0.2,
                z_min: 0.0,
            },
            0.0,
        )
        .unwrap();
    match run_trial(&plane, &ReplanConfig::default(), 0) {
        Err(Error::InvalidField { field, .. }) => assert_eq!(field, "impact"),
        other => panic!("{other:?}"),
    }
}
