//! Replanning benchmarks on the seed paper's Sec. 6.1 stroke: a replan from
//! the commanded state along the first plan, with a refined ball estimate handed over by
//! the estimator at the replan time, warm-started (the previous `v⁺` corrected by the
//! previous landing sensitivity, and the previous BVP unknowns) and cold; the warm start
//! without the sensitivity (what a fresh `Replanner` does); the same with an unchanged
//! estimate; the warm replan 2 ms after a previous replan (`replan_warm_steady`: the 500 Hz
//! loop's steady state, where the previous plan is that recent); and the whole first plan
//! for scale. The refinement is what consecutive
//! estimates of the closed loop differ by (500 Hz camera, σ = 2 mm, 100 ms window: median
//! 1.1 mm in the impact point, 4 mm/s in its velocity): 0.5 mm and 4 mm/s at t_now, which
//! moves the impact point by 1.6 mm. The allocation profiler shows that none of them
//! touches the heap. Before the benchmarks, the median stage times of 2000 warm replans
//! (from the first plan) at each `t_now` are printed.
//!
//! `cargo bench -p batting-planner --bench replan`

use std::hint::black_box;

use ball_dynamics::{BallState, FlightOptions};
use batting_format::Scenario;
use batting_planner::plan::TimedBallState;
use batting_planner::replan::{ReplanOptions, Replanned, Replanner, WarmGuess};
use batting_planner::request::{BallSource, PaddleStart};
use batting_planner::{Plan, PlanRequest, plan};
use divan::Bencher;
use nalgebra::Vector3;

#[global_allocator]
static ALLOC: divan::AllocProfiler = divan::AllocProfiler::system();

fn request() -> PlanRequest {
    test_support::reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap()
}

/// A replan at `t_now` from the first plan: everything `Replanner::replan` computes before
/// the composition, so that each iteration plans from the same previous plan and warm start.
struct Case {
    req: PlanRequest,
    replanner: Box<Replanner>,
    first: Plan,
    t_now: f64,
    /// The commanded state at `t_now` along the first plan.
    paddle: PaddleStart,
    /// The warm start `replan` builds from the first plan and its landing sensitivity.
    warm: WarmGuess,
    truth: (f64, BallState),
    refined: (f64, BallState),
}

impl Case {
    fn new(t_now: f64) -> Self {
        let req = request();
        let mut replanner = Box::new(Replanner::new());
        let first = replanner
            .plan_from(0.0, &req.paddle(), &req, None, &WarmGuess::default())
            .unwrap()
            .plan;
        let landing = replanner.landing_sensitivity().unwrap().sensitivity;
        let pose = first.motion.eval(t_now).unwrap();
        let paddle = PaddleStart {
            position: pose.position,
            orientation: pose.orientation,
            velocity: pose.velocity,
            angular_velocity: pose.angular_velocity,
        };
        let warm = WarmGuess {
            velocity_after: Some(first.impact.ball_velocity_after),
            shooting: first.motion.trajectory.shooting_guess_at(t_now).ok(),
            landing: Some(landing),
        };
        let BallSource::State(s0) = &req.ball() else {
            unreachable!()
        };
        let truth =
            ball_dynamics::propagate(&req.params().ball, s0, t_now, &FlightOptions::planning())
                .unwrap()
                .0;
        let mut refined = truth;
        refined.position += Vector3::new(4e-4, -3e-4, 2e-4);
        refined.velocity += Vector3::new(3e-3, -2e-3, 2e-3);
        Self {
            req,
            replanner,
            first,
            t_now,
            paddle,
            warm,
            truth: (t_now, truth),
            refined: (t_now, refined),
        }
    }

    /// A replan at `t_now` from a replan `gap` s earlier (itself warm-started from the
    /// first plan, with the exact ball): the closed loop's steady state, where the previous
    /// plan is a few milliseconds old (500 Hz camera: 2 ms).
    fn steady(t_now: f64, gap: f64) -> Self {
        let mut case = Self::new(t_now - gap);
        let (truth, warm) = (case.truth, case.warm);
        let previous = case.warm(&truth, &warm).plan;
        let landing = case.replanner.landing_sensitivity().unwrap().sensitivity;
        let pose = previous.motion.eval(t_now).unwrap();
        case.paddle = PaddleStart {
            position: pose.position,
            orientation: pose.orientation,
            velocity: pose.velocity,
            angular_velocity: pose.angular_velocity,
        };
        case.warm = WarmGuess {
            velocity_after: Some(previous.impact.ball_velocity_after),
            shooting: previous.motion.trajectory.shooting_guess_at(t_now).ok(),
            landing: Some(landing),
        };
        let BallSource::State(s0) = &case.req.ball() else {
            unreachable!()
        };
        let truth = ball_dynamics::propagate(
            &case.req.params().ball,
            s0,
            t_now,
            &FlightOptions::planning(),
        )
        .unwrap()
        .0;
        let mut refined = truth;
        refined.position += Vector3::new(4e-4, -3e-4, 2e-4);
        refined.velocity += Vector3::new(3e-3, -2e-3, 2e-3);
        case.t_now = t_now;
        case.first = previous;
        case.truth = (t_now, truth);
        case.refined = (t_now, refined);
        case
    }

    fn warm(&mut self, estimate: &(f64, BallState), warm: &WarmGuess) -> Replanned {
        self.replanner
            .plan_from(
                self.t_now,
                &self.paddle,
                &self.req,
                Some(&timed(estimate)),
                warm,
            )
            .unwrap()
    }
}

/// The replanner's form of an estimate `(t, state)`.
fn timed(&(time, state): &(f64, BallState)) -> TimedBallState {
    TimedBallState { time, state }
}

fn main() {
    let mut case = Case::new(0.25);
    // The bench's shortcut is `replan` itself: the same plan as a replanner whose last
    // solution is the first plan's.
    let (refined, warm) = (case.refined, case.warm);
    let via_plan_from = case.warm(&refined, &warm);
    let mut own = Box::new(Replanner::new());
    let first = own
        .plan_from(
            0.0,
            &case.req.paddle(),
            &case.req,
            None,
            &WarmGuess::default(),
        )
        .unwrap()
        .plan;
    let via_replan = own
        .replan(
            &first,
            0.25,
            &case.req,
            Some(&timed(&refined)),
            &ReplanOptions::default(),
        )
        .unwrap();
    assert_eq!(via_plan_from.plan.impact, via_replan.plan.impact);
    println!("warm replan (refined estimate): {:?}", via_replan.stats);
    println!(
        "  its shooting: {:?}",
        via_replan.plan.motion.trajectory.stats()
    );
    let truth = case.truth;
    println!(
        "warm replan (unchanged estimate): {:?}",
        case.warm(&truth, &warm).stats
    );
    let no_sensitivity = WarmGuess {
        landing: None,
        ..warm
    };
    println!(
        "warm replan without the sensitivity: {:?}",
        case.warm(&refined, &no_sensitivity).stats
    );
    drop(case);
    for t_now in [0.05, 0.25, 0.45] {
        let mut case = Case::new(t_now);
        let (refined, warm) = (case.refined, case.warm);
        let st = case.warm(&refined, &warm).plan.motion.trajectory.stats();
        println!(
            "warm replan at t_now = {t_now} s: shooting {} residual + {} variational \
             integrations, {} steps ({} in the final one), {} nodes",
            st.residual_evaluations,
            st.jacobian_evaluations,
            st.integration_steps,
            st.final_steps,
            st.nodes
        );
        let mut rows: Vec<[f64; 6]> = (0..2000)
            .map(|_| {
                let t = case.warm(&refined, &warm).plan.timing;
                let stages = t.forward + t.backward + t.reset_inverse + t.trajectory;
                [
                    t.forward,
                    t.backward,
                    t.reset_inverse,
                    t.trajectory,
                    t.total - stages,
                    t.total,
                ]
            })
            .collect();
        let mut median = |k: usize| {
            rows.sort_by(|a, b| a[k].total_cmp(&b[k]));
            rows[rows.len() / 2][k]
        };
        let m: Vec<f64> = (0..6).map(&mut median).collect();
        println!(
            "warm replan at t_now = {t_now} s, median stage times (µs): forward {:.1}, backward \
             {:.1}, reset inverse {:.2}, trajectory {:.1}, checks {:.1}, total {:.1}",
            m[0], m[1], m[2], m[3], m[4], m[5]
        );
    }
    divan::main();
}

/// A warm replan at `t_now` (s) with a refined estimate.
#[divan::bench(args = [0.05, 0.25, 0.45])]
fn replan_warm(bencher: Bencher, t_now: f64) {
    let mut case = Case::new(t_now);
    let (refined, warm) = (case.refined, case.warm);
    bencher.bench_local(|| case.warm(black_box(&refined), &warm));
}

/// The warm replan at `t_now` (s) 2 ms after the previous replan (the 500 Hz loop's steady
/// state), with the same refinement of the estimate.
#[divan::bench(args = [0.05, 0.25, 0.45])]
fn replan_warm_steady(bencher: Bencher, t_now: f64) {
    let mut case = Case::steady(t_now, 0.002);
    let (refined, warm) = (case.refined, case.warm);
    bencher.bench_local(|| case.warm(black_box(&refined), &warm));
}

/// The warm replan without the landing sensitivity (the previous `v⁺` as it is).
#[divan::bench]
fn replan_warm_without_sensitivity(bencher: Bencher) {
    let mut case = Case::new(0.25);
    let refined = case.refined;
    let warm = WarmGuess {
        landing: None,
        ..case.warm
    };
    bencher.bench_local(|| case.warm(black_box(&refined), &warm));
}

/// The same replan, cold (Liu's guess, the closed-form BVP guess).
#[divan::bench(args = [0.05, 0.25, 0.45])]
fn replan_cold(bencher: Bencher, t_now: f64) {
    let mut case = Case::new(t_now);
    let refined = timed(&case.refined);
    let cold = ReplanOptions { warm_start: false };
    bencher.bench_local(|| {
        case.replanner
            .replan(
                &case.first,
                t_now,
                &case.req,
                Some(black_box(&refined)),
                &cold,
            )
            .unwrap()
    });
}

/// A warm replan whose estimate has not changed (the exact ball).
#[divan::bench]
fn replan_warm_unchanged(bencher: Bencher) {
    let mut case = Case::new(0.25);
    let (truth, warm) = (case.truth, case.warm);
    bencher.bench_local(|| case.warm(black_box(&truth), &warm));
}

/// The first plan, for scale (`plan`).
#[divan::bench]
fn first_plan(bencher: Bencher) {
    let req = request();
    bencher.bench(|| plan(black_box(&req)).unwrap());
}

/// Profiler control: one allocation.
#[divan::bench]
fn control_one_allocation() -> Box<u64> {
    Box::new(black_box(1))
}
