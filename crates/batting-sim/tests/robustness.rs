//! The robustness study: its generator against published outputs and the normal
//! distribution's moments, the truth simulator against an independent flight of the true
//! ball and rebound under the true parameters, the summary statistics on hand-computed
//! cases, and the study's determinism under any evaluation order.

use ball_dynamics::{BallState, FlightOptions};
use batting_format::Scenario;
use batting_planner::request::{BackwardMethod, ContactModel};
use batting_planner::{Error, PlanRequest, plan};
use batting_sim::robustness;
use batting_sim::robustness::{
    Belief, DEFAULT_SIGMA_SPIN_RELATIVE, Sigmas, SplitMix64, Stage, StudyConfig, TrialFailure,
    TrialOutcome, VARIANTS,
};
use batting_sim::simulate;
use batting_sim::simulate::Outcome;
use nalgebra::Vector3;

fn sec61() -> PlanRequest {
    test_support::reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap()
}

fn exact(ball: BallState) -> Belief {
    Belief {
        ball,
        drag_factor: 1.0,
        lift_factor: 1.0,
        paddle_restitution_factor: 1.0,
        table_restitution_factor: 1.0,
    }
}

fn state(req: &PlanRequest) -> BallState {
    robustness::truth_state(req).unwrap()
}

#[test]
fn splitmix64_reproduces_the_published_outputs_of_seed_0() {
    // Vigna's splitmix64.c seeded with 0 (the values xoshiro's seeding publishes).
    let mut g = SplitMix64::new(0);
    let got: Vec<u64> = (0..4).map(|_| g.next_u64()).collect();
    assert_eq!(
        got,
        [
            0xE220_A839_7B1D_CDAF,
            0x6E78_9E6A_A1B9_65F4,
            0x06C4_5D18_8009_454F,
            0xF88B_B8A8_724C_81EC
        ]
    );
}

/// Sample moments of n standard normals: the mean has standard error 1/√n, the variance
/// √(2/n), the product of two independent ones (mean 0, variance 1) 1/√n. Bounds of 5
/// standard errors fail by chance with probability below 1e-6 each (and the draws are
/// fixed by the seed, so a pass is reproducible).
fn assert_standard_normal(z: &[f64], what: &str) {
    let n = z.len() as f64;
    let mean = z.iter().sum::<f64>() / n;
    let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    assert!(mean.abs() <= 5.0 / n.sqrt(), "{what}: mean {mean}");
    assert!(
        (var - 1.0).abs() <= 5.0 * (2.0 / n).sqrt(),
        "{what}: variance {var}"
    );
    // The fraction beyond ±1.96 is 5 % for a normal; binomial standard error √(0.05·0.95/n).
    let tail = z.iter().filter(|x| x.abs() > 1.959_964).count() as f64 / n;
    assert!(
        (tail - 0.05).abs() <= 5.0 * (0.05f64 * 0.95 / n).sqrt(),
        "{what}: two-sided 5 % tail holds {tail}"
    );
}

#[test]
fn box_muller_draws_are_standard_normal_and_uncorrelated() {
    let mut g = SplitMix64::new(2016);
    let pairs: Vec<(f64, f64)> = (0..20_000).map(|_| g.normal_pair()).collect();
    let all: Vec<f64> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
    assert_eq!(all.len(), 40_000);
    assert_standard_normal(&all, "Box-Muller");
    let n = pairs.len() as f64;
    let within = pairs.iter().map(|(a, b)| a * b).sum::<f64>() / n;
    assert!(within.abs() <= 5.0 / n.sqrt(), "pair correlation {within}");
}

#[test]
fn per_trial_streams_are_standard_normal_and_unrelated() {
    // The first draw of each of 20,000 consecutive trials: normal, and neighbouring trials
    // uncorrelated (their generators' states are hashes of the trial index).
    let first: Vec<f64> = (0..20_000u64)
        .map(|k| SplitMix64::for_trial(7, k).normal_pair().0)
        .collect();
    assert_standard_normal(&first, "first draw per trial");
    let n = (first.len() - 1) as f64;
    let lag1 = first.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / n;
    assert!(lag1.abs() <= 5.0 / n.sqrt(), "lag-1 correlation {lag1}");
    // Different seeds give different streams for the same trial.
    assert_ne!(
        SplitMix64::for_trial(7, 3).next_u64(),
        SplitMix64::for_trial(8, 3).next_u64()
    );
}

#[test]
fn the_belief_is_the_truth_plus_sigma_times_fixed_draws() {
    let req = sec61();
    let truth = state(&req);
    assert_eq!(
        robustness::draw_belief(&truth, &Sigmas::zero(), 5, 9),
        exact(truth)
    );
    let s1 = Sigmas {
        position: 0.002,
        velocity: 0.05,
        spin: 15.0,
        drag: 0.1,
        lift: 0.2,
        restitution: 0.05,
    };
    let s2 = Sigmas {
        position: 0.004,
        velocity: 0.10,
        spin: 30.0,
        drag: 0.2,
        lift: 0.4,
        restitution: 0.10,
    };
    let b1 = robustness::draw_belief(&truth, &s1, 5, 9);
    let b2 = robustness::draw_belief(&truth, &s2, 5, 9);
    // The same draws: doubling σ doubles every offset (to rounding).
    let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() <= 1e-12 * (1.0 + b.norm());
    assert!(close(
        b2.ball.position - truth.position,
        2.0 * (b1.ball.position - truth.position)
    ));
    assert!(close(
        b2.ball.velocity - truth.velocity,
        2.0 * (b1.ball.velocity - truth.velocity)
    ));
    assert!(close(
        b2.ball.spin - truth.spin,
        2.0 * (b1.ball.spin - truth.spin)
    ));
    for (f1, f2) in [
        (b1.drag_factor, b2.drag_factor),
        (b1.lift_factor, b2.lift_factor),
        (b1.paddle_restitution_factor, b2.paddle_restitution_factor),
        (b1.table_restitution_factor, b2.table_restitution_factor),
    ] {
        assert!(((f2 - 1.0) - 2.0 * (f1 - 1.0)).abs() <= 1e-12);
    }
    // Parameter noise does not change the ball's draws (every trial draws all normals).
    let ball_only = Sigmas {
        drag: 0.0,
        lift: 0.0,
        restitution: 0.0,
        ..s1
    };
    assert_eq!(
        robustness::draw_belief(&truth, &ball_only, 5, 9).ball,
        b1.ball
    );
    // Another trial, another draw.
    assert_ne!(robustness::draw_belief(&truth, &s1, 5, 10).ball, b1.ball);
}

#[test]
fn defaults_scale_the_spin_sigma_with_the_spin() {
    let s = Sigmas::defaults(&Vector3::new(0.0, 150.0, 0.0));
    assert_eq!(
        (s.position, s.velocity, s.spin),
        (0.002, 0.05, DEFAULT_SIGMA_SPIN_RELATIVE * 150.0)
    );
    assert_eq!((s.drag, s.lift, s.restitution), (0.0, 0.0, 0.0));
}

#[test]
fn the_belief_request_scales_the_coefficients_and_clamps_restitutions() {
    let truth = sec61();
    let b = Belief {
        ball: state(&truth),
        drag_factor: 1.2,
        lift_factor: 0.5,
        paddle_restitution_factor: 1.1,
        table_restitution_factor: 1.5, // 0.93 × 1.5 > 1: clamped
    };
    let r = b.request(&truth).unwrap();
    let (t, p) = (&truth.params(), &r.params());
    assert_eq!(p.ball.a_d, t.ball.a_d * 1.2);
    assert_eq!(p.ball.b_d, t.ball.b_d * 1.2);
    assert_eq!(p.ball.a_l, t.ball.a_l * 0.5);
    assert_eq!(p.ball.b_l, t.ball.b_l * 0.5);
    assert_eq!(p.paddle.e_r, t.paddle.e_r * 1.1);
    assert_eq!(p.ball.table_restitution, 1.0);
    p.validate().unwrap();
    // Everything else is the truth's.
    assert_eq!(p.ball.rho, t.ball.rho);
    assert_eq!(p.paddle.e_v, t.paddle.e_v);
    assert_eq!(r.target(), truth.target());
    assert_eq!(r.impact_time(), truth.impact_time());
}

#[test]
fn an_exact_belief_reproduces_the_plain_simulation() {
    for (m, c) in VARIANTS {
        let req = robustness::variant_request(&sec61(), m, c);
        let report = simulate(&req, &plan(&req).unwrap()).unwrap();
        let landing = report.landing.unwrap().position;
        match robustness::run_trial(&req, &exact(state(&req))) {
            TrialOutcome::Returned {
                landing: l,
                landing_error,
                ..
            } => {
                assert_eq!(l, landing, "{m:?} {c:?}");
                assert_eq!(Some(landing_error), report.landing_position_error);
            }
            other => panic!("{m:?} {c:?}: {other:?}"),
        }
    }
}

/// The truth simulator flies the TRUE ball: planned from a belief 1 cm off in y, the
/// contact lies on the true ball's own flight (flown independently with
/// `ball_dynamics::propagate`), and the rebound uses the TRUE paddle parameters.
///
/// Tolerance: both flights use rtol 1e-10 (`FlightOptions::planning`, off by ~2e-11 m over
/// 1 s from DOP853 at 1e-14); the contact state is the simulator's dense output at the
/// event time, accurate to the same order. 1e-7 m (m/s) leaves a thousandfold margin and
/// is 1e5 below the 1 cm offset the test tells apart.
#[test]
fn the_truth_simulation_flies_the_true_ball_under_the_true_parameters() {
    let truth = sec61();
    let s = state(&truth);
    let mut b = exact(BallState::new(
        s.position + Vector3::new(0.0, 0.01, 0.0),
        s.velocity,
        s.spin,
    ));
    b.paddle_restitution_factor = 1.1;
    let belief = b.request(&truth).unwrap();
    let p = plan(&belief).unwrap();
    let r = robustness::simulate_truth(&truth, &p).unwrap();
    assert_eq!(r.outcome, Outcome::Returned);
    let c = r.contact.unwrap();
    let opts = FlightOptions::planning();
    let (true_at, _) = ball_dynamics::propagate(&truth.params().ball, &s, c.time, &opts).unwrap();
    let (believed_at, _) =
        ball_dynamics::propagate(&belief.params().ball, &b.ball, c.time, &opts).unwrap();
    let on_truth = (c.ball_position - true_at.position).norm();
    assert!(
        on_truth <= 1e-7,
        "contact off the true flight by {on_truth:e} m"
    );
    let off_belief = (c.ball_position - believed_at.position).norm();
    assert!(
        (off_belief - 0.01).abs() <= 1e-3,
        "contact {off_belief} m from the believed flight (1 cm expected)"
    );
    // The rebound at the contact, recomputed from the commanded pose with the true and
    // with the believed paddle coefficients.
    let pose = p.motion.eval(c.time).unwrap();
    let n = pose.normal();
    let rebound = |params: &reset_map::PaddleParameters| {
        reset_map::forward(
            params,
            &reset_map::BallTwist {
                velocity: true_at.velocity,
                spin: true_at.spin,
            },
            &reset_map::PaddleState {
                orientation: pose.orientation,
                velocity: pose.point_velocity(&(c.ball_position - n * truth.params().ball.r)),
            },
        )
        .unwrap()
    };
    let with_truth = rebound(&truth.params().reset_parameters());
    let with_belief = rebound(&belief.params().reset_parameters());
    let dv = (c.after.velocity - with_truth.velocity).norm();
    assert!(dv <= 1e-7, "rebound off the true paddle's by {dv:e} m/s");
    let gap = (with_truth.velocity - with_belief.velocity).norm();
    assert!(gap > 0.05, "e_r × 1.1 should change v⁺ visibly: {gap}");
    // And the planner, told the wrong ball, misses its target by more than the exact plan.
    let nominal = simulate(&truth, &plan(&truth).unwrap()).unwrap();
    assert!(r.landing_position_error.unwrap() > 10.0 * nominal.landing_position_error.unwrap());
}

fn returned(err: f64, net: bool, court: bool) -> TrialOutcome {
    TrialOutcome::Returned {
        contact: Vector3::zeros(),
        landing: Vector3::new(1.9, 0.8, 0.02),
        landing_error: err,
        cleared_net: net,
        on_opponent_court: court,
    }
}

fn failed(stage: Stage, error: Error) -> TrialOutcome {
    TrialOutcome::Failed(TrialFailure { stage, error })
}

#[test]
fn summaries_count_as_computed_by_hand() {
    // 100 returned balls with errors 1, 2, ..., 100 mm (shuffled), 3 misses, 5 failures.
    let mut o: Vec<TrialOutcome> = (1..=100)
        .map(|i| ((i * 37) % 100) + 1)
        .map(|mm| returned(mm as f64 / 1000.0, mm % 10 != 0, mm <= 95))
        .collect();
    o.extend([
        TrialOutcome::Missed,
        TrialOutcome::Missed,
        TrialOutcome::Missed,
    ]);
    let early = Error::EarlyContact {
        time: 0.4,
        lead: 0.1,
        penetration: 1e-3,
    };
    let cap = Error::Capacity {
        what: "x",
        capacity: 1,
    };
    o.insert(7, failed(Stage::Plan, cap.clone()));
    o.push(failed(Stage::Plan, early.clone()));
    o.push(failed(Stage::Plan, early.clone()));
    o.push(failed(Stage::Simulate, early.clone()));
    o.push(failed(Stage::Plan, early.clone()));
    assert_eq!(o.len(), 108);
    let row = robustness::summarize(BackwardMethod::Full, ContactModel::Paper, &o, Some(1e-4));
    let p = row.landing_error_m;
    // Nearest rank over the 100 returned: the 50th, 90th and 99th smallest.
    assert_eq!(
        (p.median, p.p90, p.p99),
        (Some(0.050), Some(0.090), Some(0.099))
    );
    assert_eq!((row.returned, row.missed, row.failed.count), (100, 3, 5));
    // Fractions are of all 108 trials: 50 within 5 cm, 100 within 10 cm; cleared and on
    // court: 1..=95 mm minus the 9 multiples of 10 up to 90.
    assert_eq!(row.within_5cm, 50.0 / 108.0);
    assert_eq!(row.within_10cm, 100.0 / 108.0);
    assert_eq!(row.cleared_net_and_on_court, 86.0 / 108.0);
    let r = &row.failed.reasons;
    assert_eq!(r.len(), 3);
    assert_eq!(
        (r[0].stage, r[0].kind.as_str(), r[0].count),
        (Stage::Plan, "EarlyContact", 3)
    );
    assert_eq!(r[0].example, early.to_string());
    // Ties in count: the earlier first trial first.
    assert_eq!(
        (r[1].kind.as_str(), r[1].count, r[1].first_trial),
        ("Capacity", 1, 7)
    );
    assert_eq!((r[2].stage, r[2].count), (Stage::Simulate, 1));
    assert_eq!(row.replan_rate_hz, None);
    assert_eq!(row.nominal_landing_error_m, Some(1e-4));

    let none = robustness::summarize(
        BackwardMethod::Liu,
        ContactModel::Paper,
        &[TrialOutcome::Missed],
        None,
    );
    assert_eq!(none.landing_error_m.median, None);
    assert_eq!(none.within_10cm, 0.0);
}

#[test]
fn nearest_rank_quantiles() {
    assert_eq!(robustness::nearest_rank(&[], 0.5), None);
    assert_eq!(robustness::nearest_rank(&[3.0], 0.99), Some(3.0));
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(robustness::nearest_rank(&v, 0.5), Some(2.0));
    assert_eq!(robustness::nearest_rank(&v, 0.51), Some(3.0));
    assert_eq!(robustness::nearest_rank(&v, 1.0), Some(4.0));
    assert_eq!(robustness::nearest_rank(&v, 0.0), None);
}

#[test]
fn error_kinds_follow_nested_variants() {
    let e = Error::from(reset_map::Error::InvalidParameter {
        name: "e_r",
        value: 2.0,
        range: "in [0, 1]",
    });
    assert_eq!(robustness::error_kind(&e), "Reset::InvalidParameter");
    assert_eq!(robustness::error_kind(&Error::Parse("x".into())), "Parse");
}

fn cfg(trials: usize, sigmas: Sigmas) -> StudyConfig {
    StudyConfig {
        trials,
        seed: 42,
        sigmas,
    }
}

/// Two threads taking the jobs alternately, each in reverse order: a different order and
/// parallelism than the serial loop.
fn two_threads(n: usize, job: &(dyn Fn(usize) -> TrialOutcome + Sync)) -> Vec<TrialOutcome> {
    let mut out: Vec<Option<TrialOutcome>> = vec![None; n];
    let halves: Vec<Vec<(usize, TrialOutcome)>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2)
            .map(|t| {
                s.spawn(move || {
                    (0..n)
                        .rev()
                        .filter(|j| j % 2 == t)
                        .map(|j| (j, job(j)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (j, o) in halves.into_iter().flatten() {
        out[j] = Some(o);
    }
    out.into_iter().map(Option::unwrap).collect()
}

#[test]
fn the_study_is_the_same_for_any_order_and_parallelism() {
    let truth = sec61();
    let sig = Sigmas {
        drag: 0.05,
        lift: 0.1,
        restitution: 0.02,
        ..Sigmas::defaults(&state(&truth).spin)
    };
    let serial = robustness::study(&truth, &cfg(10, sig), robustness::serial_runner).unwrap();
    let parallel = robustness::study(&truth, &cfg(10, sig), two_threads).unwrap();
    assert_eq!(serial, parallel);
    assert_eq!(
        serde_json::to_string(&serial.report).unwrap(),
        serde_json::to_string(&parallel.report).unwrap()
    );
    // A trial's outcome does not depend on how many trials the study runs.
    let shorter = robustness::study(&truth, &cfg(4, sig), robustness::serial_runner).unwrap();
    for v in 0..VARIANTS.len() {
        assert_eq!(shorter.outcomes[v][..], serial.outcomes[v][..4]);
    }
    let rows = &serial.report.rows;
    assert_eq!(rows.len(), 4);
    for (row, (m, c)) in rows.iter().zip(VARIANTS) {
        assert_eq!((row.method, row.contact), (m, c));
        assert_eq!(row.returned + row.missed + row.failed.count, 10);
        assert!(row.nominal_landing_error_m.is_some());
    }
    let json: serde_json::Value = serde_json::to_value(&serial.report).unwrap();
    assert_eq!(json["format_version"], 1);
    assert_eq!(json["rows"][0]["method"], "full");
    assert_eq!(json["rows"][1]["contact"], "paper");
    assert_eq!(json["rows"][2]["method"], "liu");
    assert!(json["rows"][0]["replan_rate_hz"].is_null());
    assert_eq!(json["sigmas"]["position_m"], 0.002);
}

#[test]
fn without_noise_every_trial_is_the_nominal_stroke() {
    let truth = sec61();
    let s = robustness::study(&truth, &cfg(3, Sigmas::zero()), robustness::serial_runner).unwrap();
    for (row, outcomes) in s.report.rows.iter().zip(&s.outcomes) {
        let nominal = row.nominal_landing_error_m.unwrap();
        for o in outcomes {
            match o {
                TrialOutcome::Returned { landing_error, .. } => {
                    assert_eq!(*landing_error, nominal);
                }
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(row.landing_error_m.median, Some(nominal));
        assert_eq!(row.landing_error_m.p99, Some(nominal));
    }
}

#[test]
fn the_study_rejects_what_it_cannot_run() {
    let truth = sec61();
    let bad =
        |c: StudyConfig| robustness::study(&truth, &c, robustness::serial_runner).unwrap_err();
    assert!(matches!(
        bad(cfg(0, Sigmas::zero())),
        Error::InvalidField {
            field: "trials",
            ..
        }
    ));
    let neg = Sigmas {
        velocity: -0.1,
        ..Sigmas::zero()
    };
    assert!(matches!(
        bad(cfg(2, neg)),
        Error::InvalidField {
            field: "sigmas.velocity_m_s",
            ..
        }
    ));
    let nan = Sigmas {
        drag: f64::NAN,
        ..Sigmas::zero()
    };
    assert!(matches!(bad(cfg(2, nan)), Error::InvalidField { .. }));
    // A runner that drops a job.
    let short = robustness::study(&truth, &cfg(2, Sigmas::zero()), |n, job| {
        (0..n - 1).map(job).collect()
    });
    // A broken runner contract is a bug (exit 1, "please report it"), not bad input.
    match short {
        Err(Error::Internal { what }) => assert!(what.contains("runner returned"), "{what}"),
        other => panic!("expected an internal error, got {other:?}"),
    }
    // A track: the study perturbs a state.
    let track = Scenario::from_json(
        r#"{"ball": {"spin": [0, 150, 0], "track": [{"t": 0, "position": [1.2, 0.7, 0.9]},
            {"t": 0.02, "position": [1.14, 0.704, 0.928]}]},
            "impact": {"time": 0.5},
            "target": {"position": [1.9, 0.8, 0.02], "flight_time": 0.6, "spin": {"y": -100, "z": 0}}}"#,
    )
    .unwrap()
    .to_request()
    .unwrap();
    assert!(matches!(
        robustness::study(&track, &cfg(2, Sigmas::zero()), robustness::serial_runner),
        Err(Error::InvalidField { field: "ball", .. })
    ));
}
