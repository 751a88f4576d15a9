//! The arm-aware workspace selection on real serves (`../shared/data/deepmind/serves.json`)
//! with the 2-axis gantry + spherical wrist of `examples/arm-gantry-robot.json`:
//! the continuation search ([`ArmSearch::Continuation`], the default) against the full
//! multi-start search at every candidate the warm start misses, and the reason given for a
//! ball the arm cannot strike against an independent scan of fixed-time plans.

use batting_planner::arm::{ArmError, ArmSearch, miss_rank};
use batting_planner::impact::{ImpactSelection, UnreturnableReason, Workspace, strike_window};
use batting_planner::planner::plan_with_arm_search;
use batting_planner::request::Objective;
use batting_planner::{Error, plan};
use batting_sim::batch::{self, BatchConfig, Frame};
use nalgebra::Vector3;

fn serves() -> Vec<batch::BallRecord> {
    let path = format!(
        "{}/../../../shared/data/deepmind/serves.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    batch::parse_balls(&text, Frame::DeepMind).unwrap()
}

fn workspace() -> Workspace {
    Workspace {
        min: Vector3::new(-0.4, -0.2, 0.1),
        max: Vector3::new(0.4, 1.725, 0.8),
        objective: Objective::Cost,
    }
}

fn gantry_config() -> BatchConfig {
    let dir = format!("{}/../../examples", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(format!("{dir}/arm-gantry-robot.json")).unwrap();
    let spec: batting_format::robot::RobotSpec = serde_json::from_str(&text).unwrap();
    let arm = spec.load(std::path::Path::new(&dir)).unwrap();
    let mut cfg = BatchConfig::new(ImpactSelection::Workspace(workspace()));
    // The paddle starts where the arm's start state puts it (`paddle: None`).
    cfg.paddle = None;
    cfg.robot = Some(arm);
    cfg
}

/// How many serves the comparisons run (each plan scans ≈ 60 candidate times with IK).
const SERVES: usize = 40;

/// The outcome's class: the chosen time and joint cost, or the error's code.
fn outcome(r: &Result<batting_planner::Plan, Error>) -> Result<(f64, f64), String> {
    match r {
        Ok(p) => Ok((p.impact.time, p.joints.as_ref().unwrap().solution.cost)),
        Err(Error::Unreturnable { reason }) => Err(reason.code().to_string()),
        Err(e) => Err(format!("{e}")),
    }
}

#[test]
fn the_continuation_search_chooses_as_the_full_search_does() {
    let cfg = gantry_config();
    let (mut returned, mut same_time) = (0, 0);
    for r in serves().iter().take(SERVES) {
        let req = cfg.request(&r.state).unwrap();
        let a = outcome(&plan_with_arm_search(&req, ArmSearch::Continuation));
        let b = outcome(&plan_with_arm_search(
            &req,
            ArmSearch::MultiStartOnEveryMiss,
        ));
        eprintln!("serve {:?}: continuation {a:?}, full {b:?}", r.id);
        match (&a, &b) {
            (Ok((ta, ca)), Ok((tb, cb))) => {
                returned += 1;
                same_time += usize::from((ta - tb).abs() < 1e-9);
                // Both scan the same candidate times; the continuation skips only
                // candidates proved out of reach, so the chosen cost can differ only where
                // the two searches land on different IK branches at a candidate.
                assert!(ca <= &(cb * 1.01), "continuation cost {ca} against {cb}");
            }
            (Err(ea), Err(eb)) => assert_eq!(ea, eb),
            _ => panic!("serve {:?}: continuation {a:?}, full search {b:?}", r.id),
        }
    }
    eprintln!("{returned} returned by both, {same_time} at the same time");
    assert!(returned > 0);
}

/// The fixed-time reasons on a 5 ms grid over the times the ball is in the box after its
/// bounce on our half: the arm's failures there, independently of the selection's search.
fn fixed_time_misses(cfg: &BatchConfig, r: &batch::BallRecord) -> Vec<(f64, ArmError)> {
    let req = cfg.request(&r.state).unwrap();
    let path = ball_dynamics::hybrid::HybridPath::new(
        &req.params().ball,
        0.0,
        &r.state,
        batting_planner::limits::HORIZON,
        &ball_dynamics::FlightOptions::planning(),
    )
    .unwrap();
    let w = strike_window(&path).unwrap();
    let (t0, t1) = (w.start, w.end);
    let ws = workspace();
    let mut out = Vec::new();
    let mut t = t0 + 1e-6;
    while t < t1 {
        if ws.contains(&path.eval(t).unwrap().position) {
            let mut fixed = cfg.clone();
            fixed.impact = ImpactSelection::Time;
            fixed.impact_time = t;
            if let Err(Error::ArmInfeasible(e)) = plan(&fixed.request(&r.state).unwrap()) {
                out.push((t, e));
            }
        }
        t += 5e-3;
    }
    out
}

#[test]
fn a_ball_the_arm_cannot_strike_gets_the_reason_of_its_closest_miss() {
    let cfg = gantry_config();
    let recs = serves();
    let (rec, time, reason) = recs
        .iter()
        .take(SERVES)
        .find_map(|r| match plan(&cfg.request(&r.state).unwrap()) {
            Err(Error::Unreturnable {
                reason: UnreturnableReason::ArmCannotStrike { time, reason },
            }) => Some((r, time, reason)),
            _ => None,
        })
        .expect("a serve the gantry cannot strike among the first serves");
    let robot = cfg.robot.as_ref().unwrap().robot();
    let scan = fixed_time_misses(&cfg, rec);
    assert!(!scan.is_empty());
    let speed = 0.0; // the rank of a singular miss is not compared here
    let best = scan
        .iter()
        .map(|(t, e)| (miss_rank(robot, e, speed), *t, *e))
        .min_by(|a, b| a.0.partial_cmp(&b.0).unwrap())
        .unwrap();
    let first = scan[0];
    let got = miss_rank(robot, &reason, speed);
    eprintln!(
        "selection: t = {time:.4} {reason}; scan's closest: t = {:.4} {}; scan's first: t = {:.4} {}",
        best.1, best.2, first.0, first.1
    );
    // The same kind of miss as the scan's closest.
    assert_eq!(got.0, best.0.0, "{reason} against the scan's {}", best.2);
    // Near the scan's closest time: the two grids are offset by less than one 5 ms step,
    // and the selection's time is one of its candidates.
    assert!(
        (time - best.1).abs() <= 5e-3 + 1e-6,
        "t = {time} against {}",
        best.1
    );
    if let ArmError::Unreachable { distance, .. } = reason {
        // Between the grids the target moves by at most |v_paddle| × 5 ms; the distance
        // is 1-Lipschitz in the target. 10 m/s bounds the paddle speed of these serves.
        let ArmError::Unreachable { distance: d, .. } = best.2 else {
            unreachable!()
        };
        assert!(
            distance <= d + 10.0 * 5e-3,
            "{distance} against the scan's {d}"
        );
    }
}
