//! Every numeric field of the scenario, set to arbitrary finite and non-finite values,
//! through validation, the planner, the plan's output and the closed-loop simulator
//!: each input gives `Ok` or a typed error with a one-line message, never a
//! panic, and no `Ok` holds a NaN or an infinity anywhere (the `Plan` itself, its commanded
//! motion sampled over its whole span, the stored trajectory, `PlanOutput`,
//! `SimulationReport` and `SimulationOutput`, each checked float by float; JSON would hide
//! a NaN as `null`).
//!
//! Unlike `robustness.rs`, which edits the reference JSON (where NaN and ±∞ cannot be
//! written, so they stop at the parser), the values here are put into the `Scenario` struct
//! directly, so non-finite numbers reach validation; and the base scenarios carry every
//! optional field (parameters, paddle start, paddle limits, the plane and workspace
//! selections, a track with its noise levels), so that every field is drawn.

use std::collections::BTreeMap;
use std::sync::Mutex;

use batting_format::Scenario;
use batting_format::output::{OutputOptions, PlanOutput};
use batting_format::overrides::ParameterOverrides;
use batting_format::scenario::{ImpactSpec, PaddleLimitsSpec, TrackPoint, WorkspaceSpec};
use batting_planner::request::{BackwardMethod, ContactModel, Objective};
use batting_planner::{PlannerParameters, plan};
use batting_sim::output::SimulationOutput;
use batting_sim::simulate;
use e2e_tests::floats::{non_finite_floats, plan_non_finite, report_non_finite};
use e2e_tests::reference_scenario;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

const CASES: u32 = 256;

/// The serra2016 values as explicit overrides, so that each parameter is a field to draw.
fn all_parameters() -> ParameterOverrides {
    let p = PlannerParameters::serra2016();
    ParameterOverrides {
        rho: Some(p.ball.rho),
        r: Some(p.ball.r),
        m: Some(p.ball.m),
        g: Some(p.ball.g),
        a_d: Some(p.ball.a_d),
        b_d: Some(p.ball.b_d),
        a_l: Some(p.ball.a_l),
        b_l: Some(p.ball.b_l),
        e_v: Some(p.paddle.e_v),
        e_r: Some(p.paddle.e_r),
        e_w: Some(p.paddle.e_w),
        table_restitution: Some(p.ball.table_restitution),
        table_friction: Some(p.ball.table_friction),
        paddle_radius: Some(p.paddle_radius),
        epsilon: Some(p.epsilon),
        delta: Some(p.delta),
        paddle_decay_rate: Some(p.paddle_decay_rate),
    }
}

/// Limits far above what the base plans need, so that they pass until a draw changes them.
fn loose_limits() -> PaddleLimitsSpec {
    PaddleLimitsSpec {
        max_speed: Some(50.0),
        max_acceleration: Some(1e4),
        max_angular_speed: Some(1e3),
    }
}

/// A serve-like ball (it bounces on the opponent's half, then on ours; `batting-planner`'s
/// impact-selection tests) for the plane and workspace selections.
fn serve(impact: ImpactSpec) -> Scenario {
    let mut s = reference_scenario("paper-6-1.json");
    s.ball.position = Some([2.5, 0.7, 0.3]);
    s.ball.velocity = Some([-5.0, 0.2, -1.0]);
    s.ball.spin = [0.0, -30.0, 10.0].into();
    s.impact = impact;
    s.target.spin.y = 0.0;
    s
}

/// The base scenarios, each plannable as given, with every optional field they admit.
fn bases() -> Vec<Scenario> {
    let full = |mut s: Scenario| {
        s.parameters = Some(all_parameters());
        s.paddle_limits = Some(loose_limits());
        s
    };
    let moving = reference_scenario("moving-paddle-example.json");
    let mut paper = reference_scenario("paper-6-1.json");
    paper.paddle = moving.paddle.clone();
    let mut paper_liu = reference_scenario("paper-6-1.json");
    paper_liu.method = Some(BackwardMethod::Liu);
    paper_liu.contact = Some(ContactModel::Paper);
    // A track of the Sec. 6.1 ball: measurements every 20 ms over its first 0.1 s (the
    // positions of the full model's flight, velocities on every other one).
    let mut track = reference_scenario("paper-6-1.json");
    let b = ball_dynamics::BallState::new(
        track.ball.position.unwrap().into(),
        track.ball.velocity.unwrap().into(),
        track.ball.spin.known().unwrap().into(),
    );
    let params = ball_dynamics::Parameters::serra2016();
    let opts = ball_dynamics::FlightOptions::planning();
    track.ball.track = Some(
        (0..6)
            .map(|k| {
                let t = 0.02 * k as f64;
                let (s, _) = ball_dynamics::propagate(&params, &b, t, &opts).unwrap();
                TrackPoint {
                    t,
                    position: s.position.into(),
                    velocity: (k % 2 == 0).then(|| s.velocity.into()),
                }
            })
            .collect(),
    );
    track.ball.position = None;
    track.ball.velocity = None;
    track.ball.position_sigma = Some(0.002);
    track.ball.velocity_sigma = Some(0.05);
    let workspace = |objective| {
        ImpactSpec::in_workspace(WorkspaceSpec {
            min: [-0.4, -0.2, 0.1],
            max: [0.4, 1.725, 0.8],
            objective: Some(objective),
        })
    };
    vec![
        full(paper),
        full(paper_liu),
        full(moving),
        full(track),
        full(serve(ImpactSpec::at_plane(-0.2, Some(0.0)))),
        full(serve(workspace(Objective::Cost))),
        full(serve(workspace(Objective::PeakSpeed))),
    ]
}

/// Every number of a scenario, in a fixed order.
fn slots(s: &mut Scenario) -> Vec<&mut f64> {
    let mut v: Vec<&mut f64> = Vec::new();
    let b = &mut s.ball;
    v.extend(b.position.iter_mut().flatten());
    v.extend(b.velocity.iter_mut().flatten());
    if let batting_format::scenario::BallSpin::Known(w) = &mut b.spin {
        v.extend(w.iter_mut());
    }
    if let Some(prior) = &mut b.spin_prior {
        v.extend(prior.mean.iter_mut().flatten());
        v.extend(prior.sigma.iter_mut());
    }
    for p in b.track.iter_mut().flatten() {
        v.push(&mut p.t);
        v.extend(p.position.iter_mut());
        v.extend(p.velocity.iter_mut().flatten());
    }
    v.extend(b.position_sigma.iter_mut());
    v.extend(b.velocity_sigma.iter_mut());
    let i = &mut s.impact;
    v.extend(i.time.iter_mut());
    v.extend(i.plane_x.iter_mut());
    v.extend(i.z_min.iter_mut());
    if let Some(w) = &mut i.workspace {
        v.extend(w.min.iter_mut());
        v.extend(w.max.iter_mut());
    }
    let t = &mut s.target;
    v.extend(t.position.iter_mut());
    v.push(&mut t.flight_time);
    v.push(&mut t.spin.y);
    v.push(&mut t.spin.z);
    if let Some(p) = &mut s.paddle {
        v.extend(p.position.iter_mut());
        v.extend(p.orientation.iter_mut().flatten());
        v.extend(p.velocity.iter_mut());
        v.extend(p.angular_velocity.iter_mut());
    }
    if let Some(p) = &mut s.parameters {
        for x in [
            &mut p.rho,
            &mut p.r,
            &mut p.m,
            &mut p.g,
            &mut p.a_d,
            &mut p.b_d,
            &mut p.a_l,
            &mut p.b_l,
            &mut p.e_v,
            &mut p.e_r,
            &mut p.e_w,
            &mut p.table_restitution,
            &mut p.table_friction,
            &mut p.paddle_radius,
            &mut p.epsilon,
            &mut p.delta,
            &mut p.paddle_decay_rate,
        ] {
            v.extend(x.iter_mut());
        }
    }
    if let Some(l) = &mut s.paddle_limits {
        for x in [
            &mut l.max_speed,
            &mut l.max_acceleration,
            &mut l.max_angular_speed,
        ] {
            v.extend(x.iter_mut());
        }
    }
    v
}

/// What replaces a field: an absolute value, or one relative to the field's own.
#[derive(Debug, Clone, Copy)]
enum Draw {
    Set(f64),
    Scale(f64),
    Shift(f64),
}

fn draw() -> impl Strategy<Value = Draw> {
    prop_oneof![
        prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            Just(-0.0),
            Just(f64::MIN_POSITIVE),
            Just(5e-324),
            Just(-5e-324),
            Just(1e-300),
            Just(1e300),
            Just(-1e300),
            Just(f64::MAX),
            Just(f64::MIN),
            Just(1.0),
            Just(-1.0),
            -1e3f64..1e3,
            -3.0f64..3.0,
        ]
        .prop_map(Draw::Set),
        prop_oneof![
            Just(-1.0),
            Just(10.0),
            Just(1e6),
            Just(1e-6),
            0.5f64..1.5,
            0.99f64..1.01,
        ]
        .prop_map(Draw::Scale),
        prop_oneof![-0.1f64..0.1, -1e-9f64..1e-9].prop_map(Draw::Shift),
    ]
}

fn apply(x: &mut f64, d: Draw) {
    *x = match d {
        Draw::Set(v) => v,
        Draw::Scale(k) => *x * k,
        Draw::Shift(h) => *x + h,
    };
}

/// The most command samples rendered (the CLI's own bound, `MAX_COMMAND_SAMPLES`).
const MAX_SAMPLES: f64 = 200_000.0;

#[test]
fn every_field_any_number_never_panics_and_ok_is_finite() {
    let bases = bases();
    // Every base plans, so a failure after a draw is the draw's.
    for (k, b) in bases.iter().enumerate() {
        let req = b.to_request().unwrap();
        plan(&req).unwrap_or_else(|e| panic!("base {k} does not plan: {e}"));
    }
    let n_slots: Vec<usize> = bases.iter().map(|b| slots(&mut b.clone()).len()).collect();
    let tally: Mutex<BTreeMap<&'static str, usize>> = Mutex::new(BTreeMap::new());
    let count = |k: &'static str| *tally.lock().unwrap().entry(k).or_default() += 1;
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(0xf1e1d5),
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        0..bases.len(),
        prop::collection::vec((any::<prop::sample::Index>(), draw()), 1..4),
        prop_oneof![Just(100.0), Just(1000.0), 1.0f64..2000.0],
    );
    runner
        .run(&strategy, |(b, picks, rate)| {
            let mut s = bases[b].clone();
            {
                let mut v = slots(&mut s);
                for (i, d) in &picks {
                    apply(v[i.index(n_slots[b])], *d);
                }
            }
            let req = match s.to_request() {
                Ok(r) => r,
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "message {m:?}");
                    count("invalid");
                    return Ok(());
                }
            };
            let p = match plan(&req) {
                Ok(p) => p,
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "message {m:?}");
                    count("no plan");
                    return Ok(());
                }
            };
            count("planned");
            let bad = plan_non_finite(&p, 100);
            prop_assert!(bad.is_empty(), "non-finite in an Ok plan: {bad:?} of {s:?}");
            let span = p.impact.time + p.motion.delta + 0.1;
            if span * rate <= MAX_SAMPLES {
                let opts = OutputOptions {
                    command_rate_hz: rate,
                    timing: true,
                };
                match PlanOutput::new(&p, &opts) {
                    Ok(out) => {
                        let bad = non_finite_floats(&out);
                        prop_assert!(bad.is_empty(), "non-finite output: {bad:?} of {s:?}");
                    }
                    Err(e) => prop_assert!(false, "output of an Ok plan failed: {e} ({s:?})"),
                }
            }
            match simulate(&req, &p) {
                Ok(r) => {
                    let bad = report_non_finite(&r);
                    prop_assert!(bad.is_empty(), "non-finite report: {bad:?} of {s:?}");
                    let bad = non_finite_floats(&SimulationOutput::new(&r));
                    prop_assert!(bad.is_empty(), "non-finite simulation: {bad:?} of {s:?}");
                }
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(!m.is_empty() && !m.contains('\n'), "message {m:?}");
                }
            }
            Ok(())
        })
        .unwrap();
    let tally = tally.into_inner().unwrap();
    eprintln!("field draws: {tally:?}");
    assert_eq!(tally.values().sum::<usize>(), CASES as usize);
    // The draws reach each stage: some are refused, some fail to plan, some plan.
    for k in ["invalid", "no plan", "planned"] {
        assert!(tally.get(k).copied().unwrap_or(0) > 0, "no draw ended {k}");
    }
}

/// Regression (found by this test with more cases): the track base with its first
/// measurement moved to t = −1e-6 s never returned from `plan`. The backward flight over
/// the track ended its last step an ulp past the first measurement's time, and the track
/// fit's measurement loop (`aero-solve`, `forward.rs`) waited for a step that would never
/// come; fixed there, with its own test (`aero-solve/tests/track_clock.rs`).
#[test]
fn a_track_starting_just_before_zero_plans() {
    let mut s = bases()[3].clone();
    for first in [-1e-6, -3.839662889362247e-10] {
        s.ball.track.as_mut().unwrap()[0].t = first;
        let p = plan(&s.to_request().unwrap()).unwrap();
        assert_eq!(p.ball_start.time, 0.1);
    }
}
