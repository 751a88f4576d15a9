//! The composition of the seed paper's Figure 2: forward solution → backward solution →
//! reset-map inverse → paddle trajectory, and the plan's own checks.

use std::time::Instant;

use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::{BallState, FlightOptions, StopReason, Stops, table};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rk45::Direction;
use se3_geodesic::SolverUsed;

use crate::impact::{ImpactSelection, UnreturnableReason};
use crate::params::PlannerParameters;
use crate::replan::{CONTINUITY_TOLERANCE, WarmGuess, start_mismatch};
use crate::scenario::{BallSource, ContactModel, Method, Objective, PlanRequest};
use crate::stroke::PaddleMotion;
use crate::{Error, impact, layers};

/// The ball at the impact, before and after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactPlan {
    /// Planned impact time t_i, s.
    pub time: f64,
    /// Ball centre at t_i, p_B^i, m.
    pub ball_position: Vector3<f64>,
    /// Ball velocity just before, v⁻, m/s.
    pub ball_velocity_before: Vector3<f64>,
    /// Ball spin before, ω⁻, rad/s.
    pub ball_spin_before: Vector3<f64>,
    /// Ball velocity just after, v⁺, m/s.
    pub ball_velocity_after: Vector3<f64>,
    /// Ball spin after, ω⁺, rad/s.
    pub ball_spin_after: Vector3<f64>,
}

/// The paddle at the impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleAtImpact {
    /// Paddle centre p_P^i, m.
    pub position: Vector3<f64>,
    /// Orientation R_P^i = R_Y(θ) R_X(φ).
    pub orientation: Rotation3<f64>,
    /// Velocity v_P^i, m/s.
    pub velocity: Vector3<f64>,
}

/// What the plan predicts of its own return, in the full model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanChecks {
    /// Where the ball centre comes down to the target's height, m.
    pub landing_position: Vector3<f64>,
    /// When, on the scenario's clock, s.
    pub landing_time: f64,
    /// Height of the ball's bottom over the net top as it crosses x = 1.37 m, m (negative:
    /// it hits the net); `None` if it never crosses the net plane.
    pub net_clearance: Option<f64>,
    /// Whether the landing point lies on the opponent's half of the table.
    pub lands_on_opponent_court: bool,
    /// Smallest distance between the incoming ball's surface and the paddle disc over the
    /// optimal arc [0, t_i − ε], m (positive: no early contact).
    pub early_contact_clearance: f64,
}

/// Wall-clock time of each stage, µs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Forward solution (impact-state prediction).
    pub forward: f64,
    /// Backward solution (post-impact velocity).
    pub backward: f64,
    /// Reset-map inverse.
    pub reset_inverse: f64,
    /// Paddle trajectory (BVP).
    pub trajectory: f64,
    /// The whole plan, checks included.
    pub total: f64,
}

/// A plan: the impact, the paddle's state there, and its commanded motion.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The ball at the impact.
    pub impact: ImpactPlan,
    /// The paddle at the impact.
    pub paddle: PaddleAtImpact,
    /// The whole commanded paddle motion.
    pub motion: PaddleMotion,
    /// The plan's predictions of itself.
    pub checks: PlanChecks,
    /// Stage times, µs.
    pub timing: StageTimes,
    /// The incoming ball's state at the start of its known flight (t = 0 for a state,
    /// the last measurement's time for a track).
    pub ball_start: (f64, BallState),
}

fn micros(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e6
}

/// The stages after the forward solution, at one impact time and ball state: the
/// post-impact velocity, the paddle at the impact and its commanded motion.
pub(crate) struct Stroke {
    /// v⁺, m/s.
    pub(crate) v_after: Vector3<f64>,
    /// The reset-map inverse's paddle.
    pub(crate) paddle: reset_map::PaddleSolution,
    /// The commanded motion.
    pub(crate) motion: PaddleMotion,
    /// Stage times (backward, reset inverse, trajectory), µs.
    pub(crate) times: [f64; 3],
    /// The return as the full backward solution flew it (`None` for Liu's closed form).
    pub(crate) flown: Option<layers::FlownReturn>,
    /// What the backward solution did (`None` for Liu's closed form).
    pub(crate) backward: Option<BackwardWork>,
}

/// The work of a full backward solution, and what a replanner keeps of it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BackwardWork {
    /// What became of its warm start.
    pub(crate) warm_start: aero_solve::WarmStart,
    /// Its iterations (Jacobian evaluations).
    pub(crate) iterations: usize,
    /// Its flights, residual and variational.
    pub(crate) flights: usize,
    /// `∂p(T)/∂v⁺` near the answer: the solution's, or the warm start's when no variational
    /// flight replaced it (`None`: neither).
    pub(crate) jacobian: Option<Matrix3<f64>>,
}

/// Where a stroke's trajectory starts and what the iterative layers start from: the
/// request's paddle at t = 0 and cold starts for a plan ([`StrokeStart::cold`]); the
/// commanded state at `t_now` and the previous solution's warm starts for a replan.
pub(crate) struct StrokeStart<'a> {
    /// The trajectory's start time, s.
    pub(crate) t: f64,
    /// The paddle's state there.
    pub(crate) state: se3_geodesic::BoundaryState,
    /// Warm starts of the backward solution and the shooting.
    pub(crate) warm: &'a WarmGuess,
    /// Whether the motion must continue `state` to [`CONTINUITY_TOLERANCE`] (a replan): a
    /// closed-form trajectory that does not is planned again by shooting, and one that
    /// still does not is an error.
    pub(crate) continuous: bool,
    /// The shooting's step buffer, if the caller keeps one.
    pub(crate) scratch: Option<&'a mut se3_geodesic::Scratch>,
}

impl StrokeStart<'static> {
    /// The request's paddle at t = 0, cold.
    pub(crate) fn cold(req: &PlanRequest) -> Self {
        static COLD: WarmGuess = WarmGuess {
            velocity_after: None,
            shooting: None,
            landing: None,
        };
        Self {
            t: 0.0,
            state: se3_geodesic::BoundaryState {
                position: req.paddle.position,
                velocity: req.paddle.velocity,
                orientation: req.paddle.orientation,
                angular_velocity: req.paddle.angular_velocity,
            },
            warm: &COLD,
            continuous: false,
            scratch: None,
        }
    }
}

/// The landing tolerance of the backward solutions inside the workspace search, m.
///
/// The search compares strokes at different impact times, and its objective (J, or the
/// peak speed) depends on v⁺ smoothly: a landing error δp changes v⁺ by about δp / T and
/// the paddle's velocity by less (eq. 9a), so at 1e-3 m (T = 0.6 s, |v_P| ≈ 3 m/s) the
/// objective is off by a relative ≲ 1e-3 — and smoothly in t_i, since every candidate
/// takes the same Newton step from Liu's guess. From that guess (centimetres off) one step
/// lands within a millimetre (a real serve: 3.3e-4 m, then 7e-9 m; the Sec. 6.1 request:
/// 4.1 cm, 8.1e-5 m, 4.7e-10 m; `aero-solve` docs), so each candidate costs one residual
/// and one Jacobian flight instead of three of each (15 against 44 µs). The chosen stroke
/// is then solved again to the default 1e-9 m.
pub const SEARCH_LANDING_TOLERANCE: f64 = 1e-3;

/// Backward solution (8), reset-map inverse (9)-(10) and the paddle trajectory (12)-(16)
/// over [0, t_i − ε] for the ball in `impact_state` at `t_i`; the full backward solution
/// stops at the landing error `landing_tolerance` (m).
pub(crate) fn stroke(
    req: &PlanRequest,
    impact_state: &BallState,
    t_i: f64,
    landing_tolerance: f64,
) -> Result<Stroke, Error> {
    stroke_from(
        req,
        impact_state,
        t_i,
        landing_tolerance,
        StrokeStart::cold(req),
    )
}

/// [`stroke`] with its trajectory over `[from.t, t_i − ε]` from `from.state`, and the
/// iterative layers warm-started from `from.warm`: the backward solution from the previous
/// `v⁺` (first corrected, with the previous landing sensitivity, for the moved impact
/// point and target; then chord steps with its Jacobian), the shooting from the previous
/// unknowns. Each falls back to its cold start if its warm start fails.
pub(crate) fn stroke_from(
    req: &PlanRequest,
    impact_state: &BallState,
    t_i: f64,
    landing_tolerance: f64,
    from: StrokeStart<'_>,
) -> Result<Stroke, Error> {
    let p = &req.params;
    let warm = from.warm;
    // Backward solution, eq. (8): the post-impact velocity (and the spin it implies).
    let t0 = Instant::now();
    let (v_after, flown, backward) = match req.method {
        Method::Full => {
            let initial_guess = match (warm.velocity_after, warm.landing) {
                (Some(v), Some(l)) if l.flight_time == req.flight_time => {
                    // First order: the landing moves with the impact point one for one
                    // (no position-dependent force) and by J Δv⁺ (`LandingSensitivity`).
                    let shift =
                        (req.target - l.target) - (impact_state.position - l.impact_position);
                    Some(l.jacobian.lu().solve(&shift).map_or(v, |dv| v + dv))
                }
                (v, _) => v,
            };
            let sol = aero_solve::backward(
                &p.ball,
                &layers::request(
                    impact_state,
                    &req.target,
                    req.flight_time,
                    req.spin_after_yz,
                ),
                &aero_solve::BackwardOptions {
                    landing_tolerance,
                    initial_guess,
                    initial_jacobian: warm.landing.map(|l| l.jacobian),
                    watch: layers::return_watch(impact_state, &req.target),
                    ..aero_solve::BackwardOptions::default()
                },
            )?;
            // A warm solve that needed no Jacobian returns the given one, or zero.
            let jacobian = if sol.jacobian != Matrix3::zeros() {
                Some(sol.jacobian)
            } else {
                warm.landing.map(|l| l.jacobian)
            };
            let flown = layers::FlownReturn {
                flight_time: req.flight_time,
                end: sol.landing,
                crossings: sol.crossings,
            };
            let work = BackwardWork {
                warm_start: sol.warm_start,
                iterations: sol.iterations,
                flights: sol.stats.residual_flights + sol.stats.jacobian_flights,
                jacobian,
            };
            (sol.velocity_after, Some(flown), Some(work))
        }
        Method::Liu => {
            let (v, _) = layers::backward_liu(
                p,
                impact_state,
                &req.target,
                req.flight_time,
                req.spin_after_yz,
            )?;
            (v, None, None)
        }
    };
    let backward_us = micros(t0);

    // Reset-map inverse, eqs. (9)-(10).
    let t0 = Instant::now();
    let paddle = reset_map::inverse(
        &p.paddle,
        &reset_map::InverseRequest {
            velocity_before: impact_state.velocity,
            spin_before: impact_state.spin,
            velocity_after: v_after,
            spin_after_y: req.spin_after_yz.0,
            spin_after_z: req.spin_after_yz.1,
        },
    )?;
    let reset_us = micros(t0);
    let n = paddle.normal.into_inner();
    let impact_position = match req.contact {
        // The paddle plane touches the ball's surface at t_i.
        ContactModel::RadiusAware => impact_state.position - n * p.ball.r,
        ContactModel::Paper => impact_state.position,
    };

    // Trajectory, eqs. (12)-(16), over [from.t, t_i − ε] (Sec. 6.3).
    let t0 = Instant::now();
    let t_b = t_i - p.epsilon;
    let start = &from.state;
    let end = se3_geodesic::BoundaryState {
        position: impact_position - paddle.velocity * p.epsilon,
        velocity: paddle.velocity,
        orientation: paddle.orientation,
        angular_velocity: Vector3::zeros(),
    };
    let mut se3_opts = se3_geodesic::Options {
        warm_start: warm.shooting,
        ..se3_geodesic::Options::default()
    };
    let mut scratch = from.scratch;
    let mut solve = |opts: &se3_geodesic::Options| match scratch.as_deref_mut() {
        Some(s) => se3_geodesic::plan_in(start, &end, from.t, t_b, opts, s),
        None => se3_geodesic::plan(start, &end, from.t, t_b, opts),
    };
    let mut trajectory = solve(&se3_opts)?;
    if from.continuous {
        let mut mismatch = start_mismatch(&trajectory, start)?;
        if mismatch > CONTINUITY_TOLERANCE && trajectory.solver() == SolverUsed::ClosedForm {
            se3_opts.solver = se3_geodesic::Solver::Shooting;
            trajectory = solve(&se3_opts)?;
            mismatch = start_mismatch(&trajectory, start)?;
        }
        if mismatch > CONTINUITY_TOLERANCE {
            return Err(Error::InvalidField {
                field: "paddle",
                reason: format!(
                    "the replanned trajectory starts {mismatch:.3e} away from the commanded \
                     state (tolerance {CONTINUITY_TOLERANCE:e})"
                ),
            });
        }
    }
    let trajectory_us = micros(t0);

    Ok(Stroke {
        v_after,
        paddle,
        motion: PaddleMotion {
            trajectory,
            impact_time: t_i,
            impact_position,
            impact_velocity: paddle.velocity,
            impact_orientation: paddle.orientation,
            delta: p.delta,
            decay_rate: p.paddle_decay_rate,
        },
        times: [backward_us, reset_us, trajectory_us],
        flown,
        backward,
    })
}

/// The backward solution's default landing tolerance, m (`aero-solve`: 1e-9).
fn full_landing_tolerance() -> f64 {
    aero_solve::BackwardOptions::default().landing_tolerance
}

/// The objective of the workspace selection for a stroke.
fn objective_value(objective: Objective, stroke: &Stroke) -> Result<f64, Error> {
    Ok(match objective {
        Objective::Cost => stroke.motion.trajectory.weighted_cost(),
        Objective::PeakSpeed => impact::peak_speed(&stroke.motion)?.value,
    })
}

/// The request's ball from where it is known: `(t, state)` (t = 0 for a state, the last
/// measurement's time for a track's fit, eq. 7) and, for a track with the fixed-time
/// selection, the fit flown directly to `t_i`.
pub(crate) fn known_ball(
    req: &PlanRequest,
) -> Result<((f64, BallState), Option<BallState>), Error> {
    let p = &req.params;
    Ok(match (&req.ball, req.impact) {
        (BallSource::State(s), _) => ((0.0, *s), None),
        (
            BallSource::Track {
                points,
                spin,
                sigmas,
            },
            ImpactSelection::Time,
        ) => {
            let (start, at) =
                layers::forward_track(&p.ball, points, *spin, *sigmas, req.impact_time)?;
            (start, Some(at))
        }
        (
            BallSource::Track {
                points,
                spin,
                sigmas,
            },
            _,
        ) => (layers::fit_track(&p.ball, points, *spin, *sigmas)?, None),
    })
}

/// Plans a stroke. Allocates nothing on the heap.
///
/// The forward solution (7) flies the ball through its table bounces when it has any
/// before the impact ([`HybridPath`]; a ball that does not bounce is flown directly, as in
/// the paper); the impact is chosen as [`PlanRequest::impact`] says ([`crate::impact`]).
/// The stage time `forward` includes the prediction and the impact selection (for the
/// workspace selection, its whole search, whose backward solutions and trajectories are not
/// counted again in the other stages).
pub fn plan(req: &PlanRequest) -> Result<Plan, Error> {
    let t_start = Instant::now();
    let p = &req.params;
    let opts = FlightOptions::planning();

    // Forward solution, eq. (7): the ball's known start, then its state at the impact.
    let t0 = Instant::now();
    let (ball_start, direct_impact) = known_ball(req)?;
    // The trajectory runs over [0, t_i − ε] and the ball is known from ball_start on.
    let earliest = ball_start.0.max(0.0) + p.epsilon;
    let horizon = match req.impact {
        ImpactSelection::Time => req.impact_time,
        _ => ball_start.0 + impact::PREDICTION_HORIZON,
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
    let path = match free_flight {
        Some(_) => None,
        None => Some(HybridPath::new(
            &p.ball,
            ball_start.0,
            &ball_start.1,
            horizon,
            &opts,
        )?),
    };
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
            let choice = impact::select_in_workspace(path, &ws, earliest, |t| {
                let at = path.eval(t)?;
                let st = stroke(req, &at, t, SEARCH_LANDING_TOLERANCE)?;
                objective_value(ws.objective, &st)
            })?;
            (choice.time, path.eval(choice.time)?, true)
        }
        // The hybrid path is built whenever free flight is not: this arm is never taken.
        (None, None, _) => {
            return Err(Error::InvalidField {
                field: "impact",
                reason: "no prediction of the incoming ball was made".into(),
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

    let impact = ImpactPlan {
        time: t_i,
        ball_position: impact_state.position,
        ball_velocity_before: impact_state.velocity,
        ball_spin_before: impact_state.spin,
        ball_velocity_after: v_after,
        ball_spin_after: paddle.spin_after,
    };

    // The plan checks itself: its predicted return, and no contact before the impact.
    let early_contact_clearance = if let (true, Some(path)) = (on_path, &path) {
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
    let timing = StageTimes {
        forward: forward_us,
        backward: backward_us,
        reset_inverse: reset_us,
        trajectory: trajectory_us,
        total: micros(t_start),
    };
    Ok(Plan {
        impact,
        paddle: PaddleAtImpact {
            position: impact_position,
            orientation: paddle.orientation,
            velocity: paddle.velocity,
        },
        motion,
        checks,
        timing,
        ball_start,
    })
}

/// A ball below the floor cannot be struck (it left the table long ago and fell).
pub(crate) fn check_above_floor(
    p: &PlannerParameters,
    impact_state: &BallState,
) -> Result<(), Error> {
    if impact_state.position.z < table::FLOOR_Z + p.ball.r {
        return Err(Error::InvalidField {
            field: "impact.time",
            reason: format!(
                "the ball's centre is at z = {:.3} m at the impact, below the floor ({} m: the \
                 table top is 0.76 m high)",
                impact_state.position.z,
                table::FLOOR_Z
            ),
        });
    }
    Ok(())
}

/// The plan's own checks, shared by plans and replans: its predicted return (landing,
/// net clearance, court; the arrival must be the descent to the target), no early contact
/// (`early`, the incoming ball's closest approach over the arc), and the paddle limits.
///
/// `flown`: the return as the full backward solution's flight saw it, which gives the
/// predicted return without another flight where it settles it ([`return_from_flight`]).
pub(crate) fn check_plan(
    req: &PlanRequest,
    impact: &ImpactPlan,
    motion: &PaddleMotion,
    early: crate::contact::Clearance,
    flown: Option<&layers::FlownReturn>,
) -> Result<PlanChecks, Error> {
    let t_i = impact.time;
    let known = flown.and_then(|f| return_from_flight(&req.params.ball, f, t_i, req.target.z));
    let (landing_time, landing_position, net_clearance) = match known {
        Some(known) => known,
        None => predict_return(
            &req.params.ball,
            &BallState::new(
                impact.ball_position,
                impact.ball_velocity_after,
                impact.ball_spin_after,
            ),
            t_i,
            req.target.z,
            &FlightOptions::planning(),
        )?,
    };
    check_descending_arrival(
        req,
        &impact.ball_velocity_after,
        landing_time,
        &landing_position,
        t_i,
    )?;
    if early.clearance <= 0.0 {
        return Err(Error::EarlyContact {
            time: early.time,
            lead: t_i - early.time,
            penetration: -early.clearance,
        });
    }
    impact::check_limits(motion, &req.limits)?;
    Ok(PlanChecks {
        landing_position,
        landing_time,
        net_clearance,
        lands_on_opponent_court: table::over_opponent_court(&landing_position),
        early_contact_clearance: early.clearance,
    })
}

/// How far the predicted landing may lie from the target for a full-model plan, m: the
/// backward solution stops at 1e-9 m, and the landing is the crossing its own flight saw
/// (or, when flown again by [`predict_return`], without kink splitting, a few nanometres
/// off); a landing further off means the return reached the target's height rising and
/// came down elsewhere.
pub const RETURN_CHECK_TOLERANCE: f64 = 1e-6;

/// The wanted arrival must be the return's descent to the target's height, not a pass on
/// the way up (the backward solution (8) only matches the position at t_i + T).
fn check_descending_arrival(
    req: &PlanRequest,
    v_after: &Vector3<f64>,
    landing_time: f64,
    landing_position: &Vector3<f64>,
    t_i: f64,
) -> Result<(), Error> {
    let rising = match req.method {
        Method::Full => (landing_position - req.target).norm() > RETURN_CHECK_TOLERANCE,
        // Liu's model (6c) is free fall vertically: v_z(T) = v_z⁺ − g T.
        Method::Liu => v_after.z - req.params.ball.g * req.flight_time >= 0.0,
    };
    if rising {
        return Err(Error::InvalidField {
            field: "target.flight_time",
            reason: format!(
                "the return would pass the target's height rising at t_i + T = {:.3} s and come \
                 down {:.3} m from the target at t = {landing_time:.3} s: no descending arrival \
                 with this flight time",
                t_i + req.flight_time,
                (landing_position - req.target).norm()
            ),
        });
    }
    Ok(())
}

/// How far above the landing height the backward flight may end and still give the
/// landing by a first-order step, m: the backward solution ends within 1e-9 m of the
/// target, so its end is this close whenever it has not yet come down through it.
const LANDING_EXTRAPOLATION_HEIGHT: f64 = 1e-8;
/// The longest such step, s: the step's error is ≤ max‖a‖ δ² / 2 ≈ 3e-11 m for the
/// ball's ≤ 60 m/s² (gravity, drag and lift at ≤ 25 m/s) at δ = 1e-6 s.
const LANDING_EXTRAPOLATION_TIME: f64 = 1e-6;

/// [`predict_return`]'s answer from the backward solution's own flight (`flown`, which
/// left the impact at `t_i` and watched the net plane and the descent through `z_land`),
/// where that flight settles it: the ball came down through `z_land` during the flight
/// (the landing is that crossing, as `predict_return` finds it), or it ends descending
/// within [`LANDING_EXTRAPOLATION_HEIGHT`] above it (the landing is one first-order step
/// on). Otherwise (`None`: it ends rising, or higher) the return is flown by
/// `predict_return`. The net clearance is the net-plane crossing's, if it came before the
/// landing (a crossing within the extrapolation step is not seen: ≤ 25 µm of travel).
fn return_from_flight(
    params: &ball_dynamics::Parameters,
    flown: &layers::FlownReturn,
    t_i: f64,
    z_land: f64,
) -> Option<(f64, Vector3<f64>, Option<f64>)> {
    let (t, position) = match flown.crossings.descent {
        Some(c) => (c.t, c.state.position),
        None => {
            let (p, v) = (&flown.end.position, &flown.end.velocity);
            let height = p.z - z_land;
            if !(v.z < 0.0 && (0.0..=LANDING_EXTRAPOLATION_HEIGHT).contains(&height)) {
                return None;
            }
            let dt = height / -v.z;
            if dt > LANDING_EXTRAPOLATION_TIME {
                return None;
            }
            (flown.flight_time + dt, p + v * dt)
        }
    };
    let net = flown
        .crossings
        .plane
        .filter(|c| c.t <= t)
        .map(|c| c.state.position.z - params.r - table::NET_HEIGHT);
    Some((t_i + t, position, net))
}

/// Flies a returned ball from `(t, state)` until its centre comes down to `z_land`:
/// the landing time (scenario clock), the landing point, and the clearance over the net
/// top if it crosses the net plane first. Errors if it does not come down within 3 s.
pub fn predict_return(
    params: &ball_dynamics::Parameters,
    state: &BallState,
    t: f64,
    z_land: f64,
    opts: &FlightOptions,
) -> Result<(f64, Vector3<f64>, Option<f64>), Error> {
    const HORIZON: f64 = 3.0; // s; a return takes well under a second.
    let mut stops = Stops {
        touchdown_z: Some(z_land),
        plane_x: None,
    };
    let mut net = None;
    let mut s = *state;
    let mut elapsed = 0.0;
    if s.position.x < table::NET_X {
        stops.plane_x = Some((table::NET_X, Direction::Rising));
    }
    loop {
        let end = ball_dynamics::fly(params, &s, HORIZON - elapsed, &stops, opts)?;
        elapsed += end.t;
        s = end.state;
        match end.reason {
            StopReason::Plane => {
                net = Some(s.position.z - params.r - table::NET_HEIGHT);
                stops.plane_x = None;
                if HORIZON - elapsed <= 0.0 {
                    break;
                }
            }
            StopReason::Touchdown => return Ok((t + elapsed, s.position, net)),
            StopReason::TimeLimit => break,
        }
    }
    Err(Error::InvalidField {
        field: "target.position",
        reason: format!(
            "the returned ball does not come down to z = {z_land} m within {HORIZON} s"
        ),
    })
}
