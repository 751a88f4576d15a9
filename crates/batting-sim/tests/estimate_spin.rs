//! A plan whose spin is estimated from a noisy track (`"spin": "estimate"`), flown in the
//! closed loop against the true ball: its landing error is what the estimate's covariance
//! says it may be.
//!
//! The truth: Sec. 6.1's ball (ω = (0, 150, 0) rad/s). The track: 40 positions at 200 Hz
//! (0 to 0.195 s) with σ = 2 mm Gaussian noise (seeded). The bound: the plan's commanded
//! paddle motion is fixed; the returned ball's landing point `L` is a function of the
//! incoming ball's state at the last measurement, `x = (p, v, ω)`; its Jacobian `J` (central
//! differences of the closed loop) carries the estimate's covariance `P` to `Σ_L = J P Jᵀ`,
//! and the true landing minus the landing of the estimated ball must have a squared
//! Mahalanobis distance (x, y) below the χ²₂ 99.9% quantile, 13.82 (a seeded draw: it fails
//! one time in a thousand if the covariance is right, and often if it is too small).

use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::{BallState, FlightOptions};
use batting_format::Scenario;
use batting_format::scenario::{BallSpin, EstimateWord, TrackPoint};
use batting_planner::plan::TimedBallState;
use batting_planner::{PlanRequest, plan};
use batting_sim::robustness::SplitMix64;
use batting_sim::simulate::simulate_motion;
use nalgebra::{SMatrix, Vector2, Vector3};

fn sec61() -> Scenario {
    test_support::reference_parsed("paper-6-1.json", Scenario::from_json)
}

/// Sec. 6.1's true ball at t = 0.
fn truth(s: &Scenario) -> BallState {
    BallState::new(
        s.ball.position.unwrap().into(),
        s.ball.velocity.unwrap().into(),
        s.ball.spin.known().unwrap().into(),
    )
}

/// 40 noisy positions of the true flight at 200 Hz.
fn track(truth: &BallState, sigma: f64, seed: u64) -> Vec<TrackPoint> {
    let params = ball_dynamics::Parameters::serra2016();
    let opts = FlightOptions::planning();
    let mut rng = SplitMix64::new(seed);
    (0..40)
        .map(|k| {
            let t = k as f64 / 200.0;
            let p = if k == 0 {
                truth.position
            } else {
                ball_dynamics::propagate(&params, truth, t, &opts)
                    .unwrap()
                    .0
                    .position
            };
            let (a, b) = rng.normal_pair();
            let (c, _) = rng.normal_pair();
            TrackPoint {
                t,
                position: [p.x + sigma * a, p.y + sigma * b, p.z + sigma * c],
                velocity: None,
            }
        })
        .collect()
}

/// The closed-loop landing point (x, y) of `plan`'s motion against the ball `start`.
fn landing(
    req: &PlanRequest,
    plan: &batting_planner::Plan,
    start: (f64, BallState),
) -> Vector2<f64> {
    let t_end = plan.impact.time + req.params().delta + 0.3;
    let path = HybridPath::new(
        &req.params().ball,
        start.0,
        &start.1,
        t_end,
        &FlightOptions::planning(),
    )
    .unwrap();
    let start = TimedBallState {
        time: start.0,
        state: start.1,
    };
    let report = simulate_motion(req, start, path.bounces(), &plan.impact, |t| {
        plan.motion.eval(t)
    })
    .unwrap();
    let l = report.landing.expect("the returned ball lands").position;
    Vector2::new(l.x, l.y)
}

fn state_of(x: &SMatrix<f64, 9, 1>) -> BallState {
    BallState::new(
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
        Vector3::new(x[6], x[7], x[8]),
    )
}

#[test]
fn an_estimated_spin_lands_within_its_covariance() {
    let mut s = sec61();
    let true_ball = truth(&s);
    s.ball.track = Some(track(&true_ball, 0.002, 17));
    s.ball.position = None;
    s.ball.velocity = None;
    s.ball.spin = BallSpin::Estimate(EstimateWord::Estimate);
    s.ball.position_sigma = Some(0.002);
    let req = s.to_request().unwrap();
    let p = plan(&req).unwrap();
    let est = p.ball_estimate.expect("the plan reports its spin estimate");
    let (t1, x1) = (p.ball_start.time, p.ball_start.state);
    assert!((t1 - 0.195).abs() < 1e-12, "{t1}");
    // The estimate's spin is the planned ball's.
    assert_eq!(x1.spin, est.spin);
    // The spin is observable across the flight (the topspin's lift acts on a 0.2 s track):
    // the estimate is within 4σ of the truth in y.
    assert!(
        (est.spin.y - 150.0).abs() < 4.0 * est.spin_sigma.y,
        "ω_y = {} ± {}",
        est.spin.y,
        est.spin_sigma.y
    );

    // Closed loop against the true ball, and against the estimated one.
    let l_true = landing(&req, &p, (0.0, true_ball));
    let mut x = SMatrix::<f64, 9, 1>::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&x1.position);
    x.fixed_rows_mut::<3>(3).copy_from(&x1.velocity);
    x.fixed_rows_mut::<3>(6).copy_from(&x1.spin);
    let l_est = landing(&req, &p, (t1, state_of(&x)));
    // J by central differences (steps: 0.1 mm, 1 mm/s, 0.5 rad/s; the landing is smooth in
    // each over many times the step).
    let mut j = SMatrix::<f64, 2, 9>::zeros();
    for k in 0..9 {
        let h = [1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3, 0.5, 0.5, 0.5][k];
        let mut xp = x;
        xp[k] += h;
        let mut xm = x;
        xm[k] -= h;
        let d = (landing(&req, &p, (t1, state_of(&xp))) - landing(&req, &p, (t1, state_of(&xm))))
            / (2.0 * h);
        j.set_column(k, &d);
    }
    let sigma_l = j * est.covariance * j.transpose();
    let e = l_true - l_est;
    let m2 = (e.transpose() * sigma_l.try_inverse().unwrap() * e)[(0, 0)];
    let err = e.norm();
    eprintln!(
        "landing error {:.1} mm, σ_L = ({:.1}, {:.1}) mm, Mahalanobis² {m2:.2}; spin {:?} ± {:?}",
        err * 1e3,
        sigma_l[(0, 0)].sqrt() * 1e3,
        sigma_l[(1, 1)].sqrt() * 1e3,
        est.spin,
        est.spin_sigma
    );
    assert!(m2 < 13.82, "Mahalanobis² {m2} (error {err} m)");
    // And the estimate is worth having: the same track fitted with zero spin known lands
    // farther from its own prediction than the estimate's error.
    let mut s0 = s.clone();
    s0.ball.spin = [0.0, 0.0, 0.0].into();
    let req0 = s0.to_request().unwrap();
    let p0 = plan(&req0).unwrap();
    assert!(p0.ball_estimate.is_none());
    let e0 = (landing(&req0, &p0, (0.0, true_ball))
        - landing(&req0, &p0, (p0.ball_start.time, p0.ball_start.state)))
    .norm();
    eprintln!("zero-spin fit: landing error {:.1} mm", e0 * 1e3);
    assert!(err < e0, "estimated {err} m, zero spin {e0} m");
}
