//! The closed loop whose estimator estimates the spin (`ReplanConfig::estimate_spin`)
//! instead of knowing it: the rows are marked, and the study runs on Sec. 6.1's ball.

use batting_format::Scenario;
use batting_sim::replan_sim::{ReplanConfig, run_row};
use test_support::reference_parsed;

#[test]
fn estimated_spin_rows_are_marked_and_land() {
    let req = reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap();
    // 0.1 s of frames before the first plan: the spin estimate needs 0.05 s at least.
    let known = ReplanConfig {
        startup: 0.1,
        replan_rate_hz: Some(50.0),
        ..ReplanConfig::default()
    };
    let est = ReplanConfig {
        estimate_spin: true,
        ..known
    };
    let rk = run_row(&req, &known, 8, 7);
    let re = run_row(&req, &est, 8, 7);
    eprintln!(
        "median landing error: known spin {:.1} mm, estimated {:.1} mm ({} / {} failed)",
        rk.landing_error_m.median.unwrap_or(f64::NAN) * 1e3,
        re.landing_error_m.median.unwrap_or(f64::NAN) * 1e3,
        rk.failed,
        re.failed
    );
    assert!(!rk.spin_estimated && re.spin_estimated);
    let v = serde_json::to_value(&re).unwrap();
    assert_eq!(v["spin_estimated"], serde_json::Value::Bool(true));
    assert!(
        serde_json::to_value(&rk)
            .unwrap()
            .get("spin_estimated")
            .is_none()
    );
    assert_eq!(re.failed, 0);
    assert_eq!(re.returned, 8);
    // The same seeds, a different estimator: the rows differ.
    assert_ne!(rk.landing_error_m.median, re.landing_error_m.median);
}
