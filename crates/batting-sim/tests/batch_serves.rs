//! The batch over real incoming balls: every 10th record of
//! `../shared/data/deepmind/serves.json` (D'Ambrosio et al., ICRA 2025, CC-BY 4.0), in
//! the plane mode (x = −0.2 m) and in a workspace box over our end of the table. Every
//! returnable ball must get a plan whose closed-loop simulation lands within 1 mm of the
//! target; the results must not depend on the order the balls are run in; the
//! record parsing and the frame mapping are checked against the data set's README.

use batting_planner::impact::{ImpactSelection, Workspace};
use batting_planner::request::Objective;
use batting_sim::batch;
use batting_sim::batch::{BallId, BallOutcome, BallRecord, BallResult, BatchConfig, Frame};
use nalgebra::Vector3;

const RECORDS: usize = 2704;

fn serves_text() -> String {
    let path = format!(
        "{}/../../../shared/data/deepmind/serves.json",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Every 10th record: 271 balls.
fn subset() -> Vec<BallRecord> {
    let all = batch::parse_balls(&serves_text(), Frame::DeepMind).unwrap();
    assert_eq!(all.len(), RECORDS);
    all.into_iter().step_by(10).collect()
}

fn plane() -> BatchConfig {
    BatchConfig::new(ImpactSelection::Plane {
        x: -0.2,
        z_min: 0.0,
    })
}

fn workspace() -> BatchConfig {
    BatchConfig::new(ImpactSelection::Workspace(Workspace {
        min: Vector3::new(-0.4, -0.2, 0.1),
        max: Vector3::new(0.4, 1.725, 0.8),
        objective: Objective::Cost,
    }))
}

/// The claim on one batch: no ball fails or is infeasible (there are no limits),
/// so every ball is either unreturnable, with a reason, or returned within 1 mm.
fn check_claim(results: &[BallResult], what: &str) {
    let s = batch::summarize(results);
    eprintln!("{what}: {s:?}");
    for ((o, code), n) in batch::reason_counts(results) {
        eprintln!("  {n:5}  {o:?} {code}");
    }
    assert_eq!(s.balls, results.len());
    assert_eq!(
        s.returned + s.unreturnable + s.infeasible + s.failed,
        s.balls
    );
    assert_eq!(s.failed, 0, "{what}: failures");
    assert_eq!(s.infeasible, 0);
    assert!(
        s.returned > s.balls / 5,
        "{what}: only {} returned",
        s.returned
    );
    for r in results {
        match r.outcome {
            BallOutcome::Returned => {
                let e = r.landing_error_m.unwrap();
                assert!(e <= 1e-3, "{what}: ball {} lands {e} m off", r.id);
                assert!(r.reason.is_none() && r.impact.is_some());
            }
            _ => assert!(r.reason.is_some() && r.reason_code.is_some() && r.impact.is_none()),
        }
    }
}

#[test]
fn plane_and_workspace_modes_return_every_returnable_ball_within_a_millimetre() {
    let balls = subset();
    let by_plane: Vec<BallResult> = balls.iter().map(|b| batch::run_ball(&plane(), b)).collect();
    check_claim(&by_plane, "plane x = -0.2");
    for r in by_plane
        .iter()
        .filter(|r| r.outcome == BallOutcome::Returned)
    {
        let i = r.impact.as_ref().unwrap();
        assert!((i.ball_position[0] + 0.2).abs() < 1e-9);
        assert!(i.ball_position[2] >= 0.0);
    }
    let by_box: Vec<BallResult> = balls
        .iter()
        .map(|b| batch::run_ball(&workspace(), b))
        .collect();
    check_claim(&by_box, "workspace");
    // Short serves (a second bounce on our half before the plane) become returnable.
    let short_now_returned = by_plane
        .iter()
        .zip(&by_box)
        .filter(|(p, w)| {
            p.reason_code == Some("second_bounce_on_our_half") && w.outcome == BallOutcome::Returned
        })
        .count();
    eprintln!("short serves returned in the workspace: {short_now_returned}");
    assert!(short_now_returned > 10, "{short_now_returned}");
    let ws = match workspace().impact {
        ImpactSelection::Workspace(w) => w,
        _ => unreachable!(),
    };
    for r in by_box.iter().filter(|r| r.outcome == BallOutcome::Returned) {
        let p = r.impact.as_ref().unwrap().ball_position;
        assert!(ws.contains(&Vector3::new(p[0], p[1], p[2])));
    }
}

#[test]
fn results_do_not_depend_on_the_order_of_the_balls() {
    let balls: Vec<BallRecord> = subset().into_iter().step_by(3).collect();
    let forward: Vec<BallResult> = balls.iter().map(|b| batch::run_ball(&plane(), b)).collect();
    let mut backward: Vec<BallResult> = balls
        .iter()
        .rev()
        .map(|b| batch::run_ball(&plane(), b))
        .collect();
    backward.reverse();
    for (a, b) in forward.iter().zip(&backward) {
        let strip = |r: &BallResult| BallResult {
            plan_us: 0.0,
            ..r.clone()
        };
        assert_eq!(strip(a), strip(b));
    }
}

#[test]
fn deepmind_records_map_as_the_readme_says() {
    let text = r#"[{"id": 7, "pos_x": 0.1, "pos_y": 1.2, "pos_z": 0.3, "vel_x": 0.4,
        "vel_y": -5.0, "vel_z": -1.0, "w_vel_x": 10.0, "w_vel_y": 20.0, "w_vel_z": 30.0}]"#;
    let r = &batch::parse_balls(text, Frame::DeepMind).unwrap()[0];
    assert_eq!(r.id, BallId::Number(7));
    // README: x = 1.37 + y', y = 0.7625 − x', z = z'; v = (v_y', −v_x', v_z'); ω alike.
    assert_eq!(
        r.state.position,
        Vector3::new(1.37 + 1.2, 0.7625 - 0.1, 0.3)
    );
    assert_eq!(r.state.velocity, Vector3::new(-5.0, -0.4, -1.0));
    assert_eq!(r.state.spin, Vector3::new(20.0, -10.0, 30.0));
    // The mapping is a proper rotation plus a shift: it keeps lengths and handedness
    // (v × ω maps to R(v × ω)).
    let (v, w) = (
        Vector3::new(0.4, -5.0, -1.0),
        Vector3::new(10.0, 20.0, 30.0),
    );
    let c = v.cross(&w);
    assert!((r.state.velocity.cross(&r.state.spin) - Vector3::new(c.y, -c.x, c.z)).norm() < 1e-12);
}

#[test]
fn our_frame_records_default_the_id_to_the_index_and_errors_name_the_record() {
    let text = r#"[{"position": [2.5, 0.7, 0.3], "velocity": [-5, 0.2, -1], "spin": [0, -30, 10]},
        {"id": "b", "position": [2.5, 0.7, 0.3], "velocity": [-5, 0.2, -1], "spin": [0, 0, 0]}]"#;
    let r = batch::parse_balls(text, Frame::Ours).unwrap();
    assert_eq!(r[0].id, BallId::Number(0));
    assert_eq!(r[1].id, BallId::Text("b".into()));
    let bad = r#"[{"position": [2.5, 0.7, 0.3], "velocity": [-5, 0.2, -1], "spin": [0, 0, 0]},
        {"position": [2.5, 0.7], "velocity": [-5, 0.2, -1], "spin": [0, 0, 0]}]"#;
    let e = batch::parse_balls(bad, Frame::Ours)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ball records: record 1"), "{e}");
    let e = batch::parse_balls(r#"[{"pos_x": 1}]"#, Frame::DeepMind)
        .unwrap_err()
        .to_string();
    assert!(e.contains("record 0") && e.contains("pos_y"), "{e}");
    let e = batch::parse_balls("{}", Frame::Ours)
        .unwrap_err()
        .to_string();
    assert!(e.contains("array"), "{e}");
}

#[test]
fn json_lines_are_one_object_per_ball_then_the_summary() {
    let balls: Vec<BallRecord> = subset().into_iter().take(5).collect();
    let results: Vec<BallResult> = balls.iter().map(|b| batch::run_ball(&plane(), b)).collect();
    let summary = batch::summarize(&results);
    let text = batch::json_lines(&results, &summary, true).unwrap();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 6);
    for ((l, r), raw) in lines.iter().zip(&results).zip(text.lines()) {
        let keys = [
            "id",
            "outcome",
            "reason",
            "impact",
            "landing_error_m",
            "plan_us",
        ];
        assert_eq!(l.as_object().unwrap().len(), keys.len());
        // In the order of the text.
        let at: Vec<usize> = keys
            .iter()
            .map(|k| raw.find(&format!("\"{k}\":")).unwrap())
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{raw}");
        assert_eq!(l["id"], serde_json::to_value(&r.id).unwrap());
        let returned = l["outcome"] == "returned";
        assert_eq!(l["reason"].is_null(), returned);
        assert_eq!(l["impact"].is_object(), returned);
    }
    let s = &lines[5]["summary"];
    for k in ["balls", "returned", "unreturnable", "infeasible", "failed"] {
        assert!(s[k].is_u64(), "{k}");
    }
    assert_eq!(s["balls"], 5);
    for k in ["p50", "p99", "max"] {
        assert!(s["plan_us"][k].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn percentiles_are_nearest_rank() {
    let r = |us: f64| BallResult {
        id: BallId::Number(0),
        outcome: BallOutcome::Failed,
        reason: Some("x".into()),
        impact: None,
        landing_error_m: None,
        plan_us: us,
        landing_position: None,
        reason_code: Some("x"),
    };
    let results: Vec<BallResult> = (1..=200).rev().map(|k| r(k as f64)).collect();
    let s = batch::summarize(&results);
    // Nearest rank: ⌈0.5·200⌉ = 100th, ⌈0.99·200⌉ = 198th smallest.
    assert_eq!(
        (s.plan_us.p50, s.plan_us.p99, s.plan_us.max),
        (100.0, 198.0, 200.0)
    );
    assert_eq!(batch::summarize(&[]).plan_us.p50, 0.0);
}
