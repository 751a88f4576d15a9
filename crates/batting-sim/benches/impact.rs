//! Plan-time benchmarks of the impact selections on a real serve of
//! `../shared/data/deepmind/serves.json`, with the paper's fixed-time Sec. 6.1 plan for
//! scale: the whole `plan` call (the prediction through bounces, the selection, the
//! backward solution, the reset-map inverse, the trajectory and the plan's checks). The
//! allocation profiler shows that none of them touches the heap.
//!
//! `cargo bench -p batting-planner --bench impact`

use std::hint::black_box;

use batting_format::Scenario;
use batting_planner::arm::ArmSearch;
use batting_planner::impact::{ImpactSelection, Workspace};
use batting_planner::plan;
use batting_planner::planner::plan_with_arm_search;
use batting_planner::request::{Objective, PlanRequest};
use batting_sim::batch;
use batting_sim::batch::{BallOutcome, BatchConfig, Frame};
use divan::Bencher;
use nalgebra::Vector3;

#[global_allocator]
static ALLOC: divan::AllocProfiler = divan::AllocProfiler::system();

fn plane() -> ImpactSelection {
    ImpactSelection::Plane {
        x: -0.2,
        z_min: 0.0,
    }
}

/// The box over our end of the table of the README's batch run.
fn workspace(objective: Objective) -> ImpactSelection {
    ImpactSelection::Workspace(Workspace {
        min: Vector3::new(-0.4, -0.2, 0.1),
        max: Vector3::new(0.4, 1.725, 0.8),
        objective,
    })
}

fn serves() -> Vec<batch::BallRecord> {
    let path = format!(
        "{}/../../../shared/data/deepmind/serves.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    batch::parse_balls(&text, Frame::DeepMind).unwrap()
}

/// The first record of serves.json returned in both the plane and the workspace mode.
fn serve_index() -> usize {
    let recs = serves();
    let returned = |sel: ImpactSelection, r: &batch::BallRecord| {
        batch::run_ball(&BatchConfig::new(sel), r).outcome == BallOutcome::Returned
    };
    recs.iter()
        .position(|r| returned(plane(), r) && returned(workspace(Objective::Cost), r))
        .unwrap()
}

fn request(sel: ImpactSelection) -> PlanRequest {
    let recs = serves();
    BatchConfig::new(sel)
        .request(&recs[serve_index()].state)
        .unwrap()
}

/// A short serve: the first record rejected in the plane mode for a second bounce on our
/// half.
fn short_serve() -> PlanRequest {
    let cfg = BatchConfig::new(plane());
    let recs = serves();
    let r = recs
        .iter()
        .find(|r| batch::run_ball(&cfg, r).reason_code == Some("second_bounce_on_our_half"))
        .unwrap();
    cfg.request(&r.state).unwrap()
}

/// The 2-axis gantry with a spherical wrist of `examples/arm-gantry-robot.json` (its URDF is
/// `arm-kinematics`' test gantry).
fn gantry() -> batting_planner::arm::Arm {
    let dir = format!("{}/../../examples", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(format!("{dir}/arm-gantry-robot.json")).unwrap();
    let spec: batting_format::robot::RobotSpec = serde_json::from_str(&text).unwrap();
    spec.load(std::path::Path::new(&dir)).unwrap()
}

/// The workspace selection (cost) on the gantry.
fn arm_config() -> BatchConfig {
    let arm = gantry();
    let mut cfg = BatchConfig::new(workspace(Objective::Cost));
    // The paddle starts where the arm's start state puts it (`paddle: None`).
    cfg.paddle = None;
    cfg.robot = Some(arm);
    cfg
}

/// The first serve the gantry returns in the workspace mode, and the first it cannot strike
/// (`arm_*` reason), among the first 60 records.
fn arm_serves() -> (PlanRequest, PlanRequest) {
    let cfg = arm_config();
    let recs = serves();
    let mut returned = None;
    let mut refused = None;
    for r in recs.iter().take(60) {
        let res = batch::run_ball(&cfg, r);
        if res.outcome == BallOutcome::Returned && returned.is_none() {
            returned = Some(cfg.request(&r.state).unwrap());
        }
        if res.reason_code.is_some_and(|c| c.starts_with("arm_")) && refused.is_none() {
            refused = Some(cfg.request(&r.state).unwrap());
        }
    }
    (returned.unwrap(), refused.unwrap())
}

fn main() {
    let recs = serves();
    let i = serve_index();
    eprintln!("serve: record {i} ({:?}), id {}", recs[i].state, recs[i].id);
    for (name, sel) in [
        ("plane x = -0.2", plane()),
        ("workspace, cost", workspace(Objective::Cost)),
        ("workspace, peak speed", workspace(Objective::PeakSpeed)),
    ] {
        let p = plan(&request(sel)).unwrap();
        eprintln!(
            "{name}: t_i = {:.4} s at {:?}, stage times {:?}",
            p.impact.time, p.impact.ball_position, p.timing
        );
    }
    divan::main();
}

/// The seed paper's Sec. 6.1 scenario at its fixed t_i = 0.5 s (the hybrid check finds no
/// bounce, so the ball is flown directly as before the hybrid prediction).
#[divan::bench]
fn time_sec_6_1(b: Bencher) {
    let req = test_support::reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .unwrap();
    b.bench(|| plan(black_box(&req)).unwrap());
}

/// The real serve struck at the plane x = −0.2 m.
#[divan::bench]
fn plane_serve(b: Bencher) {
    let req = request(plane());
    b.bench(|| plan(black_box(&req)).unwrap());
}

/// The real serve in the workspace box, minimising the trajectory cost J.
#[divan::bench]
fn workspace_cost_serve(b: Bencher) {
    let req = request(workspace(Objective::Cost));
    b.bench(|| plan(black_box(&req)).unwrap());
}

/// The same, minimising the peak paddle speed.
#[divan::bench]
fn workspace_peak_speed_serve(b: Bencher) {
    let req = request(workspace(Objective::PeakSpeed));
    b.bench(|| plan(black_box(&req)).unwrap());
}

/// A serve in the workspace box on the 2-axis gantry + spherical wrist: the joint-space
/// stroke cost minimised over the times the arm can strike (impact IK at every candidate).
#[divan::bench]
fn workspace_arm_serve(b: Bencher) {
    let req = arm_serves().0;
    b.bench(|| plan(black_box(&req)).unwrap());
}

/// A serve the gantry cannot strike at any time in the box (the verdict with its reason).
#[divan::bench]
fn workspace_arm_unstrikable_serve(b: Bencher) {
    let req = arm_serves().1;
    b.bench(|| plan(black_box(&req)).unwrap_err());
}

/// `workspace_arm_serve` with the multi-start search at every candidate the warm start
/// misses (`ArmSearch::MultiStartOnEveryMiss`, the first implementation).
#[divan::bench]
fn workspace_arm_serve_multi_start_on_every_miss(b: Bencher) {
    let req = arm_serves().0;
    b.bench(|| plan_with_arm_search(black_box(&req), ArmSearch::MultiStartOnEveryMiss).unwrap());
}

/// `workspace_arm_unstrikable_serve` with `ArmSearch::MultiStartOnEveryMiss`.
#[divan::bench]
fn workspace_arm_unstrikable_serve_multi_start_on_every_miss(b: Bencher) {
    let req = arm_serves().1;
    b.bench(|| {
        plan_with_arm_search(black_box(&req), ArmSearch::MultiStartOnEveryMiss).unwrap_err()
    });
}

/// A short serve rejected in the plane mode (the prediction, then the selection's verdict).
#[divan::bench]
fn plane_unreturnable_short_serve(b: Bencher) {
    let req = short_serve();
    b.bench(|| plan(black_box(&req)).unwrap_err());
}

/// One heap allocation, to show that the profiler counts.
#[divan::bench]
fn control_one_allocation() -> Box<u64> {
    Box::new(black_box(1))
}
