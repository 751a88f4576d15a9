//! Replanning: an unchanged estimate reproduces the plan; the commanded motion is
//! continuous through every replan; warm and cold replans agree; bad calls are typed errors.

use std::cell::Cell;

use ball_dynamics::{BallState, FlightOptions};
use batting_format::Scenario;
use batting_planner::plan::TimedBallState;
use batting_planner::replan::{
    CONTINUITY_TOLERANCE, ReplanOptions, Replanner, WarmGuess, plan_from, replan, replan_with,
};
use batting_planner::request::{BallSource, PaddleStart};
use batting_planner::stroke::PaddlePose;
use batting_planner::{Error, Plan, PlanRequest, plan};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use test_support::reference_parsed;

fn sec_6_1() -> PlanRequest {
    reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap()
}

fn angle(a: &PaddlePose, b: &PaddlePose) -> f64 {
    let qa = UnitQuaternion::from_rotation_matrix(&a.orientation);
    let qb = UnitQuaternion::from_rotation_matrix(&b.orientation);
    let d = qa.inverse() * qb;
    2.0 * d.imag().norm().atan2(d.w.abs())
}

/// The jump of the commanded state at `t`: position (m), velocity (m/s), orientation
/// (rad), angular velocity (rad/s), largest of the four.
fn jump(before: &Plan, after: &Plan, t: f64) -> f64 {
    let a = before.motion.eval(t).unwrap();
    let b = after.motion.eval(t).unwrap();
    (a.position - b.position)
        .amax()
        .max((a.velocity - b.velocity).amax())
        .max(angle(&a, &b))
        .max((a.angular_velocity - b.angular_velocity).amax())
}

/// The largest difference of two motions over `[t0, t1]` (orientation rad, rate rad/s,
/// position m), sampled.
fn motion_difference(a: &Plan, b: &Plan, t0: f64, t1: f64) -> f64 {
    (0..=40)
        .map(|i| {
            let t = t0 + (t1 - t0) * i as f64 / 40.0;
            let (pa, pb) = (a.motion.eval(t).unwrap(), b.motion.eval(t).unwrap());
            (pa.position - pb.position)
                .amax()
                .max(angle(&pa, &pb))
                .max((pa.angular_velocity - pb.angular_velocity).amax() * (t1 - t0))
        })
        .fold(0.0, f64::max)
}

fn with_state(req: &PlanRequest, dp: Vector3<f64>, dv: Vector3<f64>) -> PlanRequest {
    let BallSource::State(s) = req.ball() else {
        unreachable!()
    };
    let mut s = *s;
    s.position += dp;
    s.velocity += dv;
    req.with_ball(BallSource::State(s)).unwrap()
}

#[test]
fn an_unchanged_estimate_reproduces_the_plan() {
    let req = sec_6_1();
    let first = plan(&req).unwrap();
    for t_now in [0.0, 0.05, 0.2, 0.4, 0.47] {
        let r = replan_with(&first, t_now, &req, &ReplanOptions::default()).unwrap();
        eprintln!("t_now = {t_now}: {:?}, {:?}", r.stats, r.plan.timing);
        let new = &r.plan;
        // The same forward solution and the previous v⁺, which lands at once.
        assert_eq!(new.impact, first.impact);
        assert_eq!(r.stats.backward, aero_solve::WarmStart::Converged);
        assert_eq!(r.stats.backward_iterations, 0);
        assert_eq!(new.paddle, first.paddle);
        assert_eq!(new.motion.trajectory.t_a(), t_now);
        assert!(jump(&first, new, t_now) <= CONTINUITY_TOLERANCE);
        // The rest of the first trajectory solves the replan (the Euler–Lagrange equations
        // are local in time): the two agree to the stored paths' accuracy (1e-9 of each
        // component in normalised time, twice, with margin).
        let d = motion_difference(&first, new, t_now, first.motion.arc_end());
        assert!(d <= 1e-8, "t_now = {t_now}: motions differ by {d:e}");
        assert_eq!(new.checks.landing_position, first.checks.landing_position);
    }
}

#[test]
fn the_public_wrapper_is_replan_with_default_options() {
    let req = sec_6_1();
    let first = plan(&req).unwrap();
    let a = replan(&first, 0.3, &req).unwrap();
    let b = replan_with(&first, 0.3, &req, &ReplanOptions::default())
        .unwrap()
        .plan;
    assert_eq!(a.impact, b.impact);
    assert_eq!(a.motion.trajectory.t_a(), b.motion.trajectory.t_a());
}

/// The true ball at `t` (s).
fn truth_at(req: &PlanRequest, t: f64) -> BallState {
    let BallSource::State(s0) = req.ball() else {
        unreachable!()
    };
    ball_dynamics::propagate(&req.params().ball, s0, t, &FlightOptions::planning())
        .unwrap()
        .0
}

#[test]
fn warm_and_cold_replans_agree_and_the_warm_one_iterates_less() {
    let req = sec_6_1();
    let first = plan(&req).unwrap();
    let t_now = 0.25;
    // The estimator's refined estimate at t_now, by what consecutive estimates differ late
    // in the approach: tens of micrometres, tenths of a millimetre per second (the
    // backward solution's warm start then lands in one Newton step; `aero-solve`'s
    // warm-start tests).
    let mut est = truth_at(&req, t_now);
    est.position += Vector3::new(3e-5, -2e-5, 1e-5);
    est.velocity += Vector3::new(3e-4, 2e-4, -3e-4);
    let est = TimedBallState {
        time: t_now,
        state: est,
    };
    let mut replanner = Replanner::new();
    let hot = replanner
        .replan(
            &first,
            t_now,
            &req,
            Some(&est),
            &ReplanOptions { warm_start: true },
        )
        .unwrap();
    let cold = replanner
        .replan(
            &first,
            t_now,
            &req,
            Some(&est),
            &ReplanOptions { warm_start: false },
        )
        .unwrap();
    eprintln!("warm {:?}\ncold {:?}", hot.stats, cold.stats);
    assert_eq!(hot.stats.backward, aero_solve::WarmStart::Converged);
    assert_eq!(hot.stats.trajectory, se3_geodesic::WarmStart::Converged);
    assert_eq!(cold.stats.backward, aero_solve::WarmStart::NotGiven);
    assert!(hot.stats.backward_iterations < cold.stats.backward_iterations);
    // Both land within 1e-9 m: v⁺ agrees to ‖J⁻¹‖ · 2e-9 ≈ 1e-8 m/s.
    let dv = (hot.plan.impact.ball_velocity_after - cold.plan.impact.ball_velocity_after).amax();
    assert!(dv <= 1e-8, "{dv:e}");
    assert_eq!(
        hot.plan.impact.ball_position,
        cold.plan.impact.ball_position
    );
    let d = motion_difference(&hot.plan, &cold.plan, t_now, hot.plan.motion.arc_end());
    assert!(d <= 1e-7, "{d:e}");
    for p in [&hot.plan, &cold.plan] {
        assert!(jump(&first, p, t_now) <= CONTINUITY_TOLERANCE);
        assert_eq!(p.ball_start, est);
    }
}

/// A replanner's own chain: its last backward solution's landing sensitivity corrects the
/// previous v⁺ for the moved impact (landing(p + Δp, v⁺) = landing(p, v⁺) + Δp exactly:
/// no force depends on position), so a replan with the closed loop's typical refinement
/// (median 1.1 mm, 4 mm/s between consecutive estimates) lands by one chord step — two
/// residual flights, no variational one — where the previous v⁺ alone needs two Newton
/// iterations.
#[test]
fn the_landing_sensitivity_saves_the_backward_iterations() {
    let req = sec_6_1();
    let mut replanner = Replanner::new();
    let first = replanner
        .plan_from(0.0, &req.paddle(), &req, None, &WarmGuess::default())
        .unwrap()
        .plan;
    let solved = replanner.landing_sensitivity().unwrap();
    let (v, sensitivity) = (solved.velocity_after, solved.sensitivity);
    assert_eq!(v, first.impact.ball_velocity_after);
    assert_eq!(sensitivity.impact_position, first.impact.ball_position);
    let t_now = 0.25;
    let mut est = truth_at(&req, t_now);
    est.position += Vector3::new(4e-4, -3e-4, 2e-4);
    est.velocity += Vector3::new(3e-3, -2e-3, 2e-3);
    let est = TimedBallState {
        time: t_now,
        state: est,
    };
    let opts = ReplanOptions::default();
    let hot = replanner
        .replan(&first, t_now, &req, Some(&est), &opts)
        .unwrap();
    // A fresh replanner has no sensitivity: the previous v⁺ as it is.
    let plain = Replanner::new()
        .replan(&first, t_now, &req, Some(&est), &opts)
        .unwrap();
    let cold = Replanner::new()
        .replan(
            &first,
            t_now,
            &req,
            Some(&est),
            &ReplanOptions { warm_start: false },
        )
        .unwrap();
    eprintln!(
        "with sensitivity {:?}\nwithout {:?}\ncold {:?}",
        hot.stats, plain.stats, cold.stats
    );
    assert_eq!(hot.stats.backward, aero_solve::WarmStart::Converged);
    assert_eq!(hot.stats.backward_iterations, 0);
    assert!(hot.stats.backward_flights <= 3);
    assert!(plain.stats.backward_iterations > 0);
    assert!(hot.stats.backward_flights < plain.stats.backward_flights);
    for other in [&plain, &cold] {
        let dv =
            (hot.plan.impact.ball_velocity_after - other.plan.impact.ball_velocity_after).amax();
        assert!(dv <= 1e-8, "{dv:e}");
    }
    // The chain goes on: the next replan uses this one's sensitivity.
    let next = replanner
        .replan(&hot.plan, 0.3, &req, Some(&est), &opts)
        .unwrap();
    assert_eq!(next.stats.backward_iterations, 0);
    assert!(jump(&hot.plan, &next.plan, 0.3) <= CONTINUITY_TOLERANCE);
}

#[test]
fn wild_warm_starts_fall_back_to_the_cold_plan() {
    let req = sec_6_1();
    let paddle = PaddleStart::paper();
    let cold = plan_from(0.1, &paddle, &req).unwrap();
    // A moving start, so that the trajectory needs shooting.
    let moving = PaddleStart {
        angular_velocity: Vector3::new(1.0, -2.0, 0.5),
        velocity: Vector3::new(0.2, 0.1, 0.0),
        ..paddle
    };
    let cold_moving = plan_from(0.1, &moving, &req).unwrap();
    // v⁺_x = v⁻_x: the spin rule has no answer there, so no flight of the guess exists.
    let v_minus = cold.plan.impact.ball_velocity_before;
    let wild = WarmGuess {
        velocity_after: Some(Vector3::new(v_minus.x, 1.0, 1.0)),
        shooting: Some(se3_geodesic::ShootingGuess {
            angular_acceleration: Vector3::new(1e5, -1e5, 1e5),
            first_integral: Vector3::new(1e8, 1e8, -1e8),
        }),
        landing: None,
    };
    let r = Replanner::new()
        .plan_from(0.1, &moving, &req, None, &wild)
        .unwrap();
    eprintln!("{:?}", r.stats);
    assert_eq!(r.stats.backward, aero_solve::WarmStart::FellBack);
    assert_eq!(r.stats.trajectory, se3_geodesic::WarmStart::FellBack);
    assert_eq!(r.plan.impact, cold_moving.plan.impact);
    let d = motion_difference(&r.plan, &cold_moving.plan, 0.1, r.plan.motion.arc_end());
    assert!(d <= 1e-8, "{d:e}");
    // The cold plan from the paper's start at rest matches `plan`'s impact and paddle.
    let whole = plan(&req).unwrap();
    assert_eq!(cold.plan.impact, whole.impact);
    assert_eq!(cold.plan.paddle, whole.paddle);
}

#[test]
fn replans_outside_the_arc_are_typed_errors() {
    let req = sec_6_1();
    let first = plan(&req).unwrap();
    let end = first.motion.arc_end();
    for t in [f64::NAN, -0.01, end, end + 0.01, f64::INFINITY] {
        match replan(&first, t, &req) {
            Err(Error::InvalidField { field, reason }) => {
                assert_eq!(field, "t_now", "{t}: {reason}")
            }
            other => panic!("{t}: {other:?}"),
        }
    }
    // A new impact time at or before t_now + ε.
    let late = req
        .with_impact(batting_planner::impact::ImpactSelection::Time, 0.3)
        .unwrap();
    match replan(&first, 0.29, &late) {
        Err(Error::InvalidField { field, reason }) => {
            assert_eq!(field, "t_now");
            assert!(reason.contains("t_i − ε"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

/// Chains of replans with random refinements of the ball estimate at random increasing
/// times, from the paper's start at rest and from the moving-paddle example: the commanded
/// state is continuous at every replan instant to `CONTINUITY_TOLERANCE`.
#[test]
fn the_commanded_motion_is_continuous_through_random_replans() {
    const CASES: u32 = 32;
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[10; 32]),
    );
    let bases = [
        sec_6_1(),
        reference_parsed("moving-paddle-example.json", Scenario::from_json)
            .to_request()
            .unwrap(),
    ];
    let firsts: Vec<Plan> = bases.iter().map(|r| plan(r).unwrap()).collect();
    let (ran, replans, worst) = (Cell::new(0u32), Cell::new(0u32), Cell::new(0.0f64));
    let step = (
        0.05..0.3f64,
        proptest::array::uniform3(-3e-3..3e-3f64),
        proptest::array::uniform3(-0.03..0.03f64),
    );
    runner
        .run(
            &(0..2usize, proptest::collection::vec(step, 3)),
            |(which, steps)| {
                let base = &bases[which];
                let mut current = firsts[which].clone();
                for (frac, dp, dv) in steps {
                    // t_now a fraction of the way from the current start to t_i − ε.
                    let (a, b) = (current.motion.trajectory.t_a(), current.motion.arc_end());
                    let t_now = a + frac * (b - a);
                    let next = with_state(base, Vector3::from(dp), Vector3::from(dv));
                    let new = replan(&current, t_now, &next)
                        .map_err(|e| TestCaseError::fail(format!("replan at {t_now}: {e}")))?;
                    let j = jump(&current, &new, t_now);
                    worst.set(worst.get().max(j));
                    prop_assert!(j <= CONTINUITY_TOLERANCE, "jump {:e} at {}", j, t_now);
                    prop_assert_eq!(new.motion.trajectory.t_a(), t_now);
                    replans.set(replans.get() + 1);
                    current = new;
                }
                ran.set(ran.get() + 1);
                Ok(())
            },
        )
        .unwrap();
    eprintln!(
        "{} chains, {} replans, largest jump {:e}",
        ran.get(),
        replans.get(),
        worst.get()
    );
    assert_eq!(ran.get(), CASES);
    assert_eq!(replans.get(), 3 * CASES);
}
