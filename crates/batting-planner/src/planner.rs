//! [`plan`]: a stroke from a request, at the impact its selection chooses: the stages of
//! [`crate::stages`] composed as the seed paper's Figure 2 (forward solution → backward
//! solution → reset-map inverse → paddle trajectory), then the plan's own checks.

use std::time::Instant;

use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::{FlightOptions, StopReason, Stops, table};
use rk45::Direction;

use crate::impact::{ImpactSelection, UnreturnableReason};
use crate::limits::HORIZON;
use crate::plan::{ImpactPlan, PaddleAtImpact, Plan, StageTimes, TimedBallState};
use crate::request::PlanRequest;
use crate::stages::{
    SEARCH_LANDING_TOLERANCE, Stroke, check_above_floor, check_plan, full_landing_tolerance,
    known_ball_estimated, micros, objective_value, stroke,
};
use crate::{Error, arm, impact};

/// Plans a stroke. Allocates nothing on the heap.
///
/// The forward solution (7) flies the ball through its table bounces when it has any
/// before the impact ([`HybridPath`]; a ball that does not bounce is flown directly, as in
/// the paper); the impact is chosen as [`PlanRequest::impact`] says ([`crate::impact`]).
/// The stage time `forward` includes the prediction and the impact selection (for the
/// workspace selection, its whole search, whose backward solutions and trajectories are not
/// counted again in the other stages).
pub fn plan(req: &PlanRequest) -> Result<Plan, Error> {
    plan_with_arm_search(req, arm::ArmSearch::default())
}

/// [`plan`] with the arm-aware workspace selection's IK search along the candidate times
/// chosen ([`arm::ArmSearch`]; [`plan`] takes the default, continuation). Without an arm,
/// or outside the workspace selection, the same as [`plan`].
pub fn plan_with_arm_search(req: &PlanRequest, search: arm::ArmSearch) -> Result<Plan, Error> {
    HYBRID_PATH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut slot) => plan_in(req, search, &mut slot),
        // Only a re-entrant call could find it in use.
        Err(_) => plan_in(req, search, &mut None),
    })
}

std::thread_local! {
    /// The storage of the incoming ball's hybrid path of [`plan`]: one per thread, made when
    /// the thread first needs one and rebuilt in place after ([`HybridPath::rebuild`], the
    /// same path bit for bit). A path made per plan initialised and moved its 128 kB of
    /// segments, about 12 µs of a plan whose ball bounces before the impact (the
    /// `hybrid_path_serve_1_5_s` rows of docs/PERFORMANCE.md). A path holds nothing between
    /// plans, so sharing one changes no result; its parts are `Copy` (no destructor), so its
    /// use allocates nothing.
    static HYBRID_PATH: core::cell::RefCell<Option<HybridPath>> =
        const { core::cell::RefCell::new(None) };
}

/// [`plan_with_arm_search`] with `slot` as the storage of the hybrid path (filled if empty).
fn plan_in(
    req: &PlanRequest,
    search: arm::ArmSearch,
    slot: &mut Option<HybridPath>,
) -> Result<Plan, Error> {
    let t_start = Instant::now();
    let p = &req.params;
    let opts = FlightOptions::planning();

    // Forward solution, eq. (7): the ball's known start, then its state at the impact.
    let t0 = Instant::now();
    let ((ball_start, direct_impact), ball_estimate) = known_ball_estimated(req)?;
    // The trajectory runs over [0, t_i − ε] and the ball is known from ball_start on.
    let earliest = ball_start.0.max(0.0) + p.epsilon;
    let horizon = match req.impact {
        ImpactSelection::Time => req.impact_time,
        _ => ball_start.0 + HORIZON,
    };
    // At a fixed impact time, a ball that neither comes down to table height nor crosses
    // the net plane before t_i flies freely (the paper's case): one flight with those two
    // stops decides it, and the hybrid path (bounces, net) is only built otherwise.
    let free_flight = match req.impact {
        ImpactSelection::Time if req.impact_time > ball_start.0 => {
            let stops = Stops {
                touchdown_z: Some(p.ball.r),
                plane_x: Some((table::NET_X, Direction::Either)),
            };
            let end = ball_dynamics::fly(
                &p.ball,
                &ball_start.1,
                req.impact_time - ball_start.0,
                &stops,
                &opts,
            )?;
            (end.reason == StopReason::TimeLimit).then(|| direct_impact.unwrap_or(end.state))
        }
        _ => None,
    };
    let path: Option<&HybridPath> = match free_flight {
        Some(_) => None,
        None => {
            if let Some(path) = slot.as_mut() {
                path.rebuild(&p.ball, ball_start.0, &ball_start.1, horizon, &opts)?;
            } else {
                *slot = Some(HybridPath::new(
                    &p.ball,
                    ball_start.0,
                    &ball_start.1,
                    horizon,
                    &opts,
                )?);
            }
            slot.as_ref()
        }
    };
    // The last impact configuration found (the workspace search's), the final IK's guess.
    let mut arm_guess: Option<arm::JointVec> = None;
    let (t_i, impact_state, on_path) = match (free_flight, &path, req.impact) {
        (Some(at), _, _) => (req.impact_time, at, false),
        (None, Some(path), ImpactSelection::Time) => {
            let t_i = req.impact_time;
            impact::check_time(path, t_i)?;
            if path.bounces().is_empty() {
                // No bounce before t_i: the direct flight, as in the paper.
                let at = match direct_impact {
                    Some(at) => at,
                    None => ball_dynamics::propagate(&p.ball, &ball_start.1, t_i, &opts)?.0,
                };
                (t_i, at, false)
            } else {
                (t_i, path.eval(t_i)?, true)
            }
        }
        (None, Some(path), ImpactSelection::Plane { x, z_min }) => {
            let (t, at) = impact::select_plane(path, x, z_min)?;
            if t <= earliest {
                return Err(UnreturnableReason::TooEarly { time: t, earliest }.into());
            }
            (t, at, true)
        }
        (None, Some(path), ImpactSelection::Workspace(ws)) => {
            // With an arm the objective is the joint-space stroke cost, and a time the arm
            // cannot strike at is inadmissible; the IK is warm-started along the candidates
            // (`arm::ArmSearch`). If the arm can strike at none, the reason is the closest
            // miss's (`arm::miss_rank`).
            let mut search = req
                .robot
                .as_ref()
                .map(|robot| arm::CandidateSearch::new(robot, search));
            let choice = impact::select_in_workspace(path, &ws, earliest, |t| {
                let at = path.eval(t)?;
                let st = stroke(req, &at, t, SEARCH_LANDING_TOLERANCE)?;
                let Some(search) = search.as_mut() else {
                    return objective_value(ws.objective, &st);
                };
                Ok(search.eval(
                    &st.motion.impact_position,
                    &st.paddle.orientation,
                    &st.paddle.velocity,
                    t,
                )?)
            });
            let closest = search.as_ref().and_then(|s| s.closest_miss());
            arm_guess = search.as_ref().and_then(|s| s.best_configuration());
            let choice = match (choice, closest) {
                (Err(Error::ArmInfeasible(_)), Some((time, reason))) => {
                    return Err(UnreturnableReason::ArmCannotStrike { time, reason }.into());
                }
                (choice, _) => choice?,
            };
            (choice.time, path.eval(choice.time)?, true)
        }
        // The hybrid path is built whenever free flight is not: this arm is never taken.
        (None, None, _) => {
            return Err(Error::Internal {
                what: "no prediction of the incoming ball was made".into(),
            });
        }
    };
    let forward_us = micros(t0);

    let st = stroke(req, &impact_state, t_i, full_landing_tolerance())?;
    let Stroke {
        v_after,
        paddle,
        motion,
        times: [backward_us, reset_us, trajectory_us],
        flown,
        backward: _,
    } = st;
    let impact_position = motion.impact_position;

    check_above_floor(p, &impact_state)?;

    // On an arm: the impact configuration, its joint stroke and checks; the plan's paddle
    // at the impact is the arm's (forward kinematics).
    let (joints, paddle_at_impact) = match &req.robot {
        None => (
            None,
            PaddleAtImpact {
                position: impact_position,
                orientation: paddle.orientation,
                velocity: paddle.velocity,
            },
        ),
        Some(robot) => {
            let sol = arm::solve(
                robot,
                &impact_position,
                &paddle.orientation,
                &paddle.velocity,
                t_i,
                arm_guess.as_ref(),
            )?;
            let jp = arm::joint_plan(robot, &sol)?;
            let at = jp.paddle_at(t_i)?;
            (
                Some(jp),
                PaddleAtImpact {
                    position: at.position,
                    orientation: at.orientation,
                    velocity: at.velocity,
                },
            )
        }
    };

    let impact = ImpactPlan {
        time: t_i,
        ball_position: impact_state.position,
        ball_velocity_before: impact_state.velocity,
        ball_spin_before: impact_state.spin,
        ball_velocity_after: v_after,
        ball_spin_after: paddle.spin_after,
    };

    // The plan checks itself: its predicted return, and no contact before the impact. A
    // hybrid path built for a ball that then did not bounce before t_i (one that crosses
    // the net plane, or comes down beside the table) is the ball's flight at the same
    // planning tolerances over the whole arc: the check reads it rather than flying the
    // ball again.
    let covers_arc = |path: &&HybridPath| on_path || path.t_end() >= motion.arc_end();
    let early_contact_clearance = if let Some(path) = path.filter(covers_arc) {
        crate::contact::early_contact_clearance_on_path(p, path, &motion)?
    } else {
        crate::contact::early_contact_clearance(p, &ball_start, &motion)?
    };
    let checks = check_plan(
        req,
        &impact,
        &motion,
        early_contact_clearance,
        flown.as_ref(),
    )?;
    // On an arm the paddle limits are checked on the arm's paddle (forward kinematics of
    // the joint plan) over the same span as the free paddle's: to t_i + δ.
    if let Some(jp) = &joints {
        arm::check_paddle_limits(jp, t_i + motion.delta, &req.limits)?;
    }
    let timing = StageTimes {
        forward: forward_us,
        backward: backward_us,
        reset_inverse: reset_us,
        trajectory: trajectory_us,
        total: micros(t_start),
    };
    Ok(Plan {
        impact,
        paddle: paddle_at_impact,
        motion,
        checks,
        timing,
        ball_start: TimedBallState {
            time: ball_start.0,
            state: ball_start.1,
        },
        joints,
        ball_estimate,
    })
}
