//! Impact selection: each unreturnable reason on a constructed ball, the plane
//! selection against the hybrid path's own crossing and an independent flight, the fixed
//! time through a bounce, the workspace search against a dense scan, and paddle limits
//! against a dense sampling of the commanded motion.

use ball_dynamics::hybrid::{Half, HybridPath};
use ball_dynamics::{BallState, FlightOptions, StopReason, Stops};
use batting_format::scenario::Scenario;
use batting_planner::impact::{
    ImpactSelection, LimitedQuantity, PaddleLimits, UnreturnableReason, Workspace,
};
use batting_planner::request::{Objective, PlanRequest};
use batting_planner::{Error, plan};
use batting_sim::batch::BatchConfig;
use batting_sim::simulate;
use nalgebra::Vector3;
use rk45::Direction;

fn ball(p: [f64; 3], v: [f64; 3], w: [f64; 3]) -> BallState {
    BallState::new(
        Vector3::new(p[0], p[1], p[2]),
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(w[0], w[1], w[2]),
    )
}

fn plane(x: f64, z_min: f64) -> ImpactSelection {
    ImpactSelection::Plane { x, z_min }
}

fn request(sel: ImpactSelection, b: &BallState) -> PlanRequest {
    BatchConfig::new(sel).request(b).unwrap()
}

/// The request to strike `b` at `t_i` (s).
fn request_at(b: &BallState, t_i: f64) -> PlanRequest {
    let mut c = BatchConfig::new(ImpactSelection::Time);
    c.impact_time = t_i;
    c.request(b).unwrap()
}

/// A serve-like ball over the opponent's half: it bounces there, then once on ours, and
/// crosses x = −0.2 above the table (checked in `a_serve_bounces_opponent_then_ours`).
fn serve() -> BallState {
    ball([2.5, 0.7, 0.3], [-5.0, 0.2, -1.0], [0.0, -30.0, 10.0])
}

fn path_of(b: &BallState) -> HybridPath {
    let params = ball_dynamics::Parameters::serra2016();
    HybridPath::new(&params, 0.0, b, 3.0, &FlightOptions::planning()).unwrap()
}

fn reason(sel: ImpactSelection, b: &BallState) -> UnreturnableReason {
    match plan(&request(sel, b)) {
        Err(Error::Unreturnable { reason }) => reason,
        other => panic!("expected an unreturnable ball, got {other:?}"),
    }
}

#[test]
fn a_serve_bounces_opponent_then_ours() {
    let p = path_of(&serve());
    let halves: Vec<Half> = p.bounces().iter().map(|b| b.half).collect();
    assert_eq!(halves[..2], [Half::Opponent, Half::Ours]);
}

#[test]
fn net() {
    // Low and fast from the opponent's side: the centre crosses x = 1.37 below the net top.
    let b = ball([1.8, 0.76, 0.12], [-6.0, 0.0, 0.0], [0.0; 3]);
    let r = reason(plane(-0.2, 0.0), &b);
    let UnreturnableReason::NetHit { time, position } = r else {
        panic!("{r:?}")
    };
    assert!((position.x - 1.37).abs() < 1e-9, "{position}");
    assert!(time > 0.0 && time < 0.1, "{time}");
    // The same in the workspace mode.
    let ws = ImpactSelection::Workspace(box_over_our_end(Objective::Cost));
    assert_eq!(reason(ws, &b).code(), "net");
}

#[test]
fn missed_the_table() {
    // On our half, flying out over the side before it comes down.
    let b = ball([1.0, 0.76, 0.3], [-1.0, 5.0, 0.0], [0.0; 3]);
    let r = reason(plane(-0.2, 0.0), &b);
    let UnreturnableReason::MissedTable { position, .. } = r else {
        panic!("{r:?}")
    };
    assert!(position.y > ball_dynamics::table::WIDTH, "{position}");
    assert!((position.z - 0.02).abs() < 1e-9);
}

#[test]
fn no_bounce_on_our_half() {
    // Fast and high: at x = -0.2 it is still in the air.
    let b = ball([1.0, 0.76, 0.5], [-6.0, 0.0, 1.0], [0.0; 3]);
    let r = reason(plane(-0.2, 0.0), &b);
    assert_eq!(r.code(), "no_bounce_on_our_half", "{r}");
}

#[test]
fn second_bounce_on_our_half() {
    // Slow on our half: bounces at least twice before x = -0.2.
    let b = ball([1.2, 0.76, 0.3], [-1.5, 0.0, 0.0], [0.0; 3]);
    let r = reason(plane(-0.2, 0.0), &b);
    let UnreturnableReason::SecondBounceOnOurHalf { time, .. } = r else {
        panic!("{r:?}")
    };
    let p = path_of(&b);
    let ours: Vec<f64> = p
        .bounces()
        .iter()
        .filter(|b| b.half == Half::Ours)
        .map(|b| b.t)
        .collect();
    assert!(ours.len() >= 2);
    assert_eq!(time, ours[1]);
}

#[test]
fn below_z_min() {
    let b = serve();
    let r = reason(plane(-0.2, 1.0), &b);
    let UnreturnableReason::BelowMinimumHeight { z, z_min, time } = r else {
        panic!("{r:?}")
    };
    assert_eq!(z_min, 1.0);
    let (t, at) = path_of(&b)
        .first_plane_crossing(-0.2, Direction::Falling)
        .unwrap();
    assert_eq!(time, t);
    assert_eq!(z, at.position.z);
}

#[test]
fn rolling() {
    // Resting on our half: it bounces at t0 with no hop, i.e. it rolls.
    let b = ball([0.5, 0.76, 0.02], [-0.1, 0.0, 0.0], [0.0; 3]);
    assert_eq!(reason(plane(-0.2, 0.0), &b).code(), "rolling");
}

#[test]
fn not_reached_within_the_horizon() {
    // Below the table's plane at our end, moving away from the plane x = -0.2.
    let b = ball([-0.1, 0.76, -0.5], [0.5, 0.0, 0.0], [0.0; 3]);
    let r = reason(plane(-0.2, 0.0), &b);
    assert_eq!(
        r,
        UnreturnableReason::NotReached {
            horizon: batting_planner::limits::HORIZON
        }
    );
}

#[test]
fn too_early() {
    // It bounces at our end right away and crosses x = -0.1 within epsilon = 0.02 s.
    let b = ball([0.01, 0.76, 0.021], [-10.0, 0.0, -1.0], [0.0; 3]);
    let r = reason(plane(-0.1, 0.0), &b);
    let UnreturnableReason::TooEarly { time, earliest } = r else {
        panic!("{r:?}")
    };
    assert!(time < earliest && earliest == 0.02, "{r}");
}

#[test]
fn not_in_the_workspace() {
    let ws = Workspace {
        min: Vector3::new(-0.4, 3.0, 0.1),
        max: Vector3::new(0.4, 4.0, 0.8),
        objective: Objective::Cost,
    };
    let r = reason(ImpactSelection::Workspace(ws), &serve());
    assert_eq!(r, UnreturnableReason::NotInWorkspace);
}

#[test]
fn plane_time_is_the_hybrid_paths_crossing_and_an_independent_flights() {
    let b = serve();
    let req = request(plane(-0.2, 0.0), &b);
    let p = plan(&req).unwrap();
    let path = path_of(&b);
    let (t, at) = path.first_plane_crossing(-0.2, Direction::Falling).unwrap();
    // The same path and locator: equal to rounding.
    assert!((p.impact.time - t).abs() < 1e-12);
    assert!((p.impact.ball_position - at.position).norm() < 1e-12);
    // The event is located to 1e-12 s; at |v_x| ≈ 4 m/s the centre is on the plane to
    // ~1e-11 m.
    assert!((p.impact.ball_position.x + 0.2).abs() < 1e-9);
    // An independent flight from the state leaving the bounce on our half (the plain
    // `fly` with a plane event, integrated afresh) crosses at the same time, to the
    // integration's accuracy (planning tolerances: ≈ 1e-10 m, so ≈ 1e-10 s at 4 m/s).
    let ours = path
        .bounces()
        .iter()
        .find(|b| b.half == Half::Ours)
        .unwrap();
    let stops = Stops {
        touchdown_z: None,
        plane_x: Some((-0.2, Direction::Falling)),
    };
    let params = ball_dynamics::Parameters::serra2016();
    let end = ball_dynamics::fly(
        &params,
        &ours.after,
        2.0,
        &stops,
        &FlightOptions::planning(),
    )
    .unwrap();
    assert_eq!(end.reason, StopReason::Plane);
    assert!(
        (ours.t + end.t - p.impact.time).abs() < 1e-8,
        "{}",
        ours.t + end.t - p.impact.time
    );
    assert!((end.state.position - p.impact.ball_position).norm() < 1e-8);
    // And the closed loop strikes it there and lands on the target.
    let sim = simulate(&req, &p).unwrap();
    assert!(sim.impact_time_error.unwrap().abs() < 1e-9);
    assert!(sim.landing_position_error.unwrap() < 1e-6);
}

#[test]
fn fixed_time_through_a_bounce_flies_the_bounce() {
    let b = serve();
    let path = path_of(&b);
    let ours = path
        .bounces()
        .iter()
        .find(|b| b.half == Half::Ours)
        .unwrap();
    let t_i = ours.t + 0.1;
    let req = request_at(&b, t_i);
    let p = plan(&req).unwrap();
    let at = path.eval(t_i).unwrap();
    // The path to t_i and the 3 s path share every step but the last: equal to the
    // integration's accuracy.
    assert!((p.impact.ball_position - at.position).norm() < 1e-9);
    assert!((p.impact.ball_velocity_before - at.velocity).norm() < 1e-9);
    assert_eq!(p.impact.ball_spin_before, ours.after.spin);
    // The direct flight would have gone through the table: far off.
    let (direct, _) = ball_dynamics::propagate(
        &ball_dynamics::Parameters::serra2016(),
        &b,
        t_i,
        &FlightOptions::planning(),
    )
    .unwrap();
    assert!((direct.position - at.position).norm() > 0.1);
    let sim = simulate(&req, &p).unwrap();
    assert!(sim.landing_position_error.unwrap() < 1e-6);
}

fn box_over_our_end(objective: Objective) -> Workspace {
    Workspace {
        min: Vector3::new(-0.4, -0.2, 0.1),
        max: Vector3::new(0.4, 1.725, 0.8),
        objective,
    }
}

/// The objective at a fixed impact time `t` (a time-mode plan; `None` where no plan exists).
fn objective_at(b: &BallState, t: f64, objective: Objective) -> Option<f64> {
    let req = request_at(b, t);
    let p = plan(&req).ok()?;
    Some(match objective {
        Objective::Cost => p.motion.trajectory.weighted_cost(),
        Objective::PeakSpeed => {
            batting_planner::impact::peak_speed(&p.motion)
                .unwrap()
                .value
        }
    })
}

/// The workspace choice against a dense 1 ms scan of time-mode plans over the admissible
/// set. Near a minimum J(t) ≈ J* + J'' (t − t*)² / 2, so a choice within the 1 ms
/// refinement of the minimiser is above the scan's best by at most J'' (1 ms)² / 2 (J''
/// from the scan's second differences), plus the effect of the search's own landing
/// tolerance (1e-3 m: a relative ≲ 1e-3 of the objective, `SEARCH_LANDING_TOLERANCE`).
fn check_workspace_choice(b: &BallState, objective: Objective) {
    let b = *b;
    let ws = box_over_our_end(objective);
    let p = plan(&request(ImpactSelection::Workspace(ws), &b)).unwrap();
    let t = p.impact.time;
    assert!(ws.contains(&p.impact.ball_position));
    let path = path_of(&b);
    let ours = path
        .bounces()
        .iter()
        .find(|b| b.half == Half::Ours)
        .unwrap();
    assert!(t > ours.t);
    let chosen = objective_at(&b, t, objective).unwrap();
    // The dense scan: every 1 ms from the bounce while the ball is in the box.
    let mut scan = Vec::new();
    let mut s = ours.t;
    while s < ours.t + 1.0 {
        if ws.contains(&path.eval(s).unwrap().position)
            && let Some(v) = objective_at(&b, s, objective)
        {
            scan.push((s, v));
        }
        s += 1e-3;
    }
    assert!(scan.len() > 50, "{}", scan.len());
    let (k, &(t_best, v_best)) = scan
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .unwrap();
    let curvature = if k > 0 && k + 1 < scan.len() {
        (scan[k - 1].1 - 2.0 * v_best + scan[k + 1].1) / 1e-6
    } else {
        // The minimum at an end of the admissible set: the slope there bounds the change.
        ((scan[1].1 - scan[0].1) / 1e-3).abs() * 2.0 / 1e-3
    };
    let tol = 0.5 * curvature.abs() * 1e-6 + 1e-3 * v_best.abs();
    eprintln!(
        "{objective:?}: chosen t = {t:.5} s, value {chosen:.6}; dense best t = {t_best:.5} s, \
         value {v_best:.6}; tolerance {tol:.2e}"
    );
    assert!(chosen <= v_best + tol, "{chosen} > {v_best} + {tol}");
}

/// The constructed serve and real serves of serves.json (every 100th record that the
/// workspace selection returns, four of them).
fn workspace_balls() -> Vec<BallState> {
    let path = format!(
        "{}/../../../shared/data/deepmind/serves.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let recs = batting_sim::batch::parse_balls(&text, batting_sim::batch::Frame::DeepMind).unwrap();
    let sel = ImpactSelection::Workspace(box_over_our_end(Objective::Cost));
    let mut balls = vec![serve()];
    balls.extend(
        recs.iter()
            .step_by(100)
            .map(|r| r.state)
            .filter(|b| plan(&request(sel, b)).is_ok())
            .take(4),
    );
    assert_eq!(balls.len(), 5);
    balls
}

#[test]
fn workspace_cost_choice_is_the_dense_scans_minimum() {
    for b in workspace_balls() {
        check_workspace_choice(&b, Objective::Cost);
    }
}

#[test]
fn workspace_peak_speed_choice_is_the_dense_scans_minimum() {
    for b in workspace_balls() {
        check_workspace_choice(&b, Objective::PeakSpeed);
    }
}

/// Peaks of the plan's commanded motion over [0, t_i + δ] by dense sampling: 1e5 points on
/// the optimal arc [0, t_i − ε] (both ends included, where a linear acceleration peaks),
/// then the hold, sampled too. An independent check of `motion_peaks`' coarse sampling and
/// golden-section refinement: a smooth interior peak is missed by at most
/// |f''| Δt² / 8 (Δt ≈ 5e-6 s: ~1e-10 here), an end peak not at all.
fn dense_peaks(p: &batting_planner::Plan) -> [f64; 3] {
    let (ta, tb) = (p.motion.trajectory.t_a(), p.motion.arc_end());
    let t1 = p.impact.time + p.motion.delta;
    let n = 100_000;
    let mut m = [0.0f64; 3];
    let times = (0..=n)
        .map(|k| {
            if k == n {
                tb
            } else {
                ta + (tb - ta) * k as f64 / n as f64
            }
        })
        .chain((1..=100).map(|k| tb + (t1 - tb) * k as f64 / 100.0));
    for t in times {
        let s = p.motion.eval(t).unwrap();
        m[0] = m[0].max(s.velocity.norm());
        m[1] = m[1].max(s.acceleration.norm());
        m[2] = m[2].max(s.angular_velocity.norm());
    }
    m
}

#[test]
fn paddle_limits_make_an_infeasible_plan_with_the_numbers() {
    let b = serve();
    let req = request(plane(-0.2, 0.0), &b);
    let p = plan(&req).unwrap();
    let peaks = batting_planner::impact::motion_peaks(&p.motion).unwrap();
    let dense = dense_peaks(&p);
    // The dense samples can only be below the true peak (to rounding); the refined peak is
    // the true one to the golden search's 1e-9 of the interval.
    for (refined, sampled) in [
        (peaks.speed.value, dense[0]),
        (peaks.acceleration.value, dense[1]),
        (peaks.angular_speed.value, dense[2]),
    ] {
        assert!(refined >= sampled * (1.0 - 1e-12), "{refined} < {sampled}");
        assert!(refined <= sampled * (1.0 + 1e-6), "{refined} >> {sampled}");
    }
    // The objective's quadratic-velocity shortcut agrees with the sampled peak.
    let fast = batting_planner::impact::peak_speed(&p.motion).unwrap();
    assert!((fast.value - peaks.speed.value).abs() <= 1e-9 * peaks.speed.value);
    let limited = |l: PaddleLimits| plan(&req.with_limits(l).unwrap());
    // Just above every peak: feasible.
    let ok = PaddleLimits {
        max_speed: peaks.speed.value * 1.001,
        max_acceleration: peaks.acceleration.value * 1.001,
        max_angular_speed: peaks.angular_speed.value * 1.001,
    };
    assert!(limited(ok).is_ok());
    for (q, l) in [
        (
            LimitedQuantity::Speed,
            PaddleLimits {
                max_speed: peaks.speed.value * 0.999,
                ..ok
            },
        ),
        (
            LimitedQuantity::Acceleration,
            PaddleLimits {
                max_acceleration: peaks.acceleration.value * 0.999,
                ..ok
            },
        ),
        (
            LimitedQuantity::AngularSpeed,
            PaddleLimits {
                max_angular_speed: peaks.angular_speed.value * 0.999,
                ..ok
            },
        ),
    ] {
        let e = limited(l).unwrap_err();
        let Error::Infeasible {
            quantity,
            peak,
            limit,
            ..
        } = &e
        else {
            panic!("{e:?}")
        };
        assert_eq!(*quantity, q);
        assert!(peak > limit);
        let msg = e.to_string();
        assert!(
            msg.contains(q.key()) && msg.contains(&format!("{peak:.4}")),
            "{msg}"
        );
    }
}

#[test]
fn scenario_impact_needs_exactly_one_selection() {
    let base = r#"{"ball": {"position": [2.5, 0.7, 0.3], "velocity": [-5.0, 0.2, -1.0],
        "spin": [0.0, -30.0, 10.0]}, "impact": IMPACT,
        "target": {"position": [2.055, 0.7625, 0.02], "flight_time": 0.6,
        "spin": {"y": 0.0, "z": 0.0}}}"#;
    let parse = |impact: &str| Scenario::from_json(&base.replace("IMPACT", impact)).unwrap();
    for (impact, needle) in [
        ("{}", "none given"),
        (
            r#"{"time": 0.5, "plane_x": -0.2}"#,
            "time and plane_x given",
        ),
        (r#"{"z_min": 0.1, "time": 0.5}"#, "impact.z_min"),
        (
            r#"{"workspace": {"min": [0, 0, 0], "max": [1, 0, 1]}}"#,
            "min[1]",
        ),
    ] {
        let e = parse(impact).to_request().unwrap_err().to_string();
        assert!(e.contains(needle), "{impact}: {e}");
    }
    let r = parse(r#"{"plane_x": -0.2}"#).to_request().unwrap();
    assert_eq!(r.impact(), plane(-0.2, 0.0));
    let r = parse(r#"{"workspace": {"min": [-0.4, -0.2, 0.1], "max": [0.4, 1.725, 0.8], "objective": "peak_speed"}}"#)
        .to_request()
        .unwrap();
    assert_eq!(
        r.impact(),
        ImpactSelection::Workspace(box_over_our_end(Objective::PeakSpeed))
    );
    // `time` serialises as before the other selections existed.
    let s = parse(r#"{"time": 0.5}"#);
    let v: serde_json::Value = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(v["impact"], serde_json::json!({"time": 0.5}));
    // Paddle limits must be positive.
    let with_limits = base.replace("IMPACT", r#"{"plane_x": -0.2}"#).replace(
        r#""target""#,
        r#""paddle_limits": {"max_speed": -1.0}, "target""#,
    );
    let e = Scenario::from_json(&with_limits)
        .unwrap()
        .to_request()
        .unwrap_err()
        .to_string();
    assert!(e.contains("paddle_limits.max_speed"), "{e}");
}
