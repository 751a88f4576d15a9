//! The stages of the stroke (the seed paper's Figure 2), owned here and shared by a plan
//! ([`crate::plan()`]) and a replan ([`crate::replan::Replanner`]), neither of which reaches
//! into the other:
//!
//! - forward, eq. (7): the ball where it is known (`known_ball`);
//! - backward, eq. (8), or Liu et al. (2012)'s closed form: the post-impact velocity;
//! - reset-map inverse, eqs. (9)-(10): the paddle at the impact;
//! - trajectory, eqs. (12)-(16): the paddle's motion over `[t_0, t_i − ε]`, continuous with
//!   the commanded state for a replan ([`CONTINUITY_TOLERANCE`]);
//! - checks: the predicted return, no early contact, the paddle limits (`check_plan`).
//!
//! `stroke_from` runs backward → reset inverse → trajectory from a `StrokeStart` (cold
//! for a plan, warm for a replan, [`WarmGuess`]).

use std::time::Instant;

use ball_dynamics::{BallState, FlightOptions, StopReason, Stops, table};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rk45::Direction;
use se3_geodesic::{BoundaryState, ShootingGuess, SolverUsed};

use crate::Error;
use crate::contact::Clearance;
use crate::impact::{self, ImpactSelection};
use crate::layers;
use crate::limits::HORIZON;
use crate::params::PlannerParameters;
use crate::plan::{ImpactPlan, PlanChecks};
use crate::request::{BackwardMethod, BallSource, ContactModel, Objective, PlanRequest};
use crate::stroke::PaddleMotion;

/// Where a return comes down ([`predict_return`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReturnPrediction {
    /// When the ball's centre comes down to the landing height, s (the request's clock).
    pub landing_time: f64,
    /// Where, m.
    pub landing_position: Vector3<f64>,
    /// Height of the ball's bottom over the net top as it crosses the net plane, m
    /// (negative: it hits the net); `None` if it does not cross the net plane first.
    pub net_clearance: Option<f64>,
}

/// Microseconds since `since`.
pub(crate) fn micros(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e6
}

/// How closely a replan's commanded motion continues the previous one at `t_now`: the
/// position (m), velocity (m/s), orientation (rad) and body angular velocity (rad/s)
/// differ by at most this. The shooting and collocation paths store the start state
/// itself (their first node), the translation is the Hermite cubic through it, so only
/// rounding separates them (≈ 1e-15 at the paddle's scales); the closed form accepts
/// start rates up to `se3_geodesic::Options::boundary_tol` = 1e-11 rad/s off its axis,
/// so a closed-form replan that misses this is planned again by shooting.
pub const CONTINUITY_TOLERANCE: f64 = 1e-12;

/// Warm starts of the iterative layers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WarmGuess {
    /// The backward solution's initial `v⁺`, m/s (`None`: Liu's closed form).
    pub velocity_after: Option<Vector3<f64>>,
    /// The shooting's unknowns at the new start (`None`: the cold guess).
    pub shooting: Option<ShootingGuess>,
    /// The landing's sensitivity at `velocity_after`, to correct it for the new impact
    /// point and target before the backward solution starts (`None`: start from
    /// `velocity_after` itself).
    pub landing: Option<LandingSensitivity>,
}

/// The landing's sensitivity at a backward solution, for the first-order correction of
/// its `v⁺` to a moved impact point and target.
///
/// The flight (1)-(3) has no position-dependent force, so moving the impact point by `Δp`
/// moves the landing point by exactly `Δp` (for the same `v⁺`, `ω⁺`). To land on a target
/// moved by `Δd` from an impact point moved by `Δp`, `v⁺` must change by
/// `J⁻¹ (Δd − Δp)` to first order, `J = ∂p(T)/∂v⁺` (the spin rule included). With the
/// corrected guess the miss is second order in `Δv⁺`, plus the landing's change through
/// `ω_x⁺(v⁻)` when `v⁻` changes: one Newton step then lands where two were needed from the
/// previous `v⁺` (millimetre changes of the estimate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingSensitivity {
    /// `J = ∂p(T)/∂v⁺` at (one Newton step from) the solution, s.
    pub jacobian: Matrix3<f64>,
    /// The solution's impact point `p_B^i`, m.
    pub impact_position: Vector3<f64>,
    /// Its target, m.
    pub target: Vector3<f64>,
    /// Its flight time, s (the correction applies only to the same flight time).
    pub flight_time: f64,
}

/// The largest difference between a trajectory's state at its start and `start`: position
/// (m), velocity (m/s), orientation angle (rad), angular velocity (rad/s).
pub fn start_mismatch(
    traj: &se3_geodesic::Trajectory,
    start: &BoundaryState,
) -> Result<f64, Error> {
    let s = traj.eval(traj.t_a())?;
    let qa = UnitQuaternion::from_rotation_matrix(&s.orientation);
    let qb = UnitQuaternion::from_rotation_matrix(&start.orientation);
    let d = qa.inverse() * qb;
    let angle = 2.0 * d.imag().norm().atan2(d.w.abs());
    Ok((s.position - start.position)
        .amax()
        .max((s.velocity - start.velocity).amax())
        .max(angle)
        .max((s.angular_velocity - start.angular_velocity).amax()))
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
        BackwardMethod::Full => {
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
                &layers::request(impact_state, &req.target, req.flight_time, req.spin_after),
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
        BackwardMethod::Liu => {
            let after = layers::backward_liu(
                p,
                impact_state,
                &req.target,
                req.flight_time,
                req.spin_after,
            )?;
            (after.velocity, None, None)
        }
    };
    let backward_us = micros(t0);

    // Reset-map inverse, eqs. (9)-(10).
    let t0 = Instant::now();
    let paddle = reset_map::inverse(
        &p.reset_parameters(),
        &reset_map::InverseRequest {
            velocity_before: impact_state.velocity,
            spin_before: impact_state.spin,
            velocity_after: v_after,
            spin_after_y: req.spin_after.y,
            spin_after_z: req.spin_after.z,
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
            return Err(Error::Discontinuous {
                mismatch,
                tolerance: CONTINUITY_TOLERANCE,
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
pub(crate) fn full_landing_tolerance() -> f64 {
    aero_solve::BackwardOptions::default().landing_tolerance
}

/// The objective of the workspace selection for a stroke.
pub(crate) fn objective_value(objective: Objective, stroke: &Stroke) -> Result<f64, Error> {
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
    Ok(known_ball_estimated(req)?.0)
}

/// The ball's known start, its direct flight to t_i (if made) and its spin estimate (if any).
pub(crate) type KnownBall = (
    ((f64, BallState), Option<BallState>),
    Option<crate::estimate::BallEstimate>,
);

/// [`known_ball`] with, for a track whose spin is estimated (a spin prior given), the
/// estimate ([`crate::estimate`]: state and spin at the last measurement, through the
/// track's bounces).
pub(crate) fn known_ball_estimated(req: &PlanRequest) -> Result<KnownBall, Error> {
    let p = &req.params;
    if let BallSource::Track {
        points,
        spin_prior: Some(prior),
        sigmas,
        ..
    } = &req.ball
    {
        let est = crate::estimate::estimate_start(&p.ball, points, *prior, sigmas.position)?;
        return Ok((((est.fit.time, est.fit.state), None), Some(est.estimate)));
    }
    Ok((known_ball_given(req)?, None))
}

fn known_ball_given(req: &PlanRequest) -> Result<((f64, BallState), Option<BallState>), Error> {
    let p = &req.params;
    Ok(match (&req.ball, req.impact) {
        (BallSource::State(s), _) => ((0.0, *s), None),
        (
            BallSource::Track {
                points,
                spin,
                sigmas,
                ..
            },
            ImpactSelection::Time,
        ) => {
            let pred = layers::forward_track(&p.ball, points, *spin, *sigmas, req.impact_time)?;
            ((pred.fit.time, pred.fit.state), Some(pred.at_impact))
        }
        (
            BallSource::Track {
                points,
                spin,
                sigmas,
                ..
            },
            _,
        ) => {
            let fit = layers::fit_track(&p.ball, points, *spin, *sigmas)?;
            ((fit.time, fit.state), None)
        }
    })
}

/// A ball below the floor cannot be struck (it left the table long ago and fell).
pub(crate) fn check_above_floor(
    p: &PlannerParameters,
    impact_state: &BallState,
) -> Result<(), Error> {
    if impact_state.position.z < table::FLOOR_Z + p.ball.r {
        return Err(Error::NoPlan {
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
    early: Clearance,
    flown: Option<&layers::FlownReturn>,
) -> Result<PlanChecks, Error> {
    let t_i = impact.time;
    let known = flown.and_then(|f| return_from_flight(&req.params.ball, f, t_i, req.target.z));
    let ReturnPrediction {
        landing_time,
        landing_position,
        net_clearance,
    } = match known {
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
    // On an arm the limits apply to the arm's paddle (`arm::check_paddle_limits`).
    if req.robot.is_none() {
        impact::check_limits(motion, &req.limits)?;
    }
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
        BackwardMethod::Full => (landing_position - req.target).norm() > RETURN_CHECK_TOLERANCE,
        // Liu's model (6c) is free fall vertically: v_z(T) = v_z⁺ − g T.
        BackwardMethod::Liu => v_after.z - req.params.ball.g * req.flight_time >= 0.0,
    };
    if rising {
        return Err(Error::NoPlan {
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
) -> Option<ReturnPrediction> {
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
    Some(ReturnPrediction {
        landing_time: t_i + t,
        landing_position: position,
        net_clearance: net,
    })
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
) -> Result<ReturnPrediction, Error> {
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
            StopReason::Touchdown => {
                return Ok(ReturnPrediction {
                    landing_time: t + elapsed,
                    landing_position: s.position,
                    net_clearance: net,
                });
            }
            StopReason::TimeLimit => break,
        }
    }
    Err(Error::NoPlan {
        field: "target.position",
        reason: format!(
            "the returned ball does not come down to z = {z_land} m within {HORIZON} s"
        ),
    })
}
