//! Thin adapters over the aerodynamic layer, so the composition in `planner` reads as the
//! paper's Figure 2.

use ball_dynamics::BallState;
use nalgebra::Vector3;

use crate::Error;
use crate::params::PlannerParameters;
use crate::request::{SpinAfter, TrackSigmas};
use crate::timed::TimedBallState;

/// [`forward_track`]'s result: the track's fitted state at its last measurement, and that
/// state flown to the impact time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPrediction {
    /// The fitted state at the last measurement, on the track's clock.
    pub fit: TimedBallState,
    /// The state at t_i.
    pub at_impact: BallState,
}

/// Eq. (7) on a track: the fitted state at the last measurement, and the state at t_i.
pub fn forward_track(
    params: &ball_dynamics::Parameters,
    points: &[aero_solve::Measurement],
    spin: Vector3<f64>,
    sigmas: TrackSigmas,
    t_i: f64,
) -> Result<TrackPrediction, Error> {
    let pred = aero_solve::forward(params, points, &spin, t_i, &track_options(sigmas))?;
    Ok(TrackPrediction {
        fit: TimedBallState {
            time: pred.fit.time,
            state: pred.fit.state,
        },
        at_impact: pred.state,
    })
}

/// The track fit alone: the fitted state at the last measurement, on the track's clock.
pub fn fit_track(
    params: &ball_dynamics::Parameters,
    points: &[aero_solve::Measurement],
    spin: Vector3<f64>,
    sigmas: TrackSigmas,
) -> Result<TimedBallState, Error> {
    fit_track_from(params, points, spin, sigmas, None)
}

/// [`fit_track`] warm-started from a guess of the state at the last measurement time
/// (`aero_solve::TrackOptions::initial_guess`).
pub fn fit_track_from(
    params: &ball_dynamics::Parameters,
    points: &[aero_solve::Measurement],
    spin: Vector3<f64>,
    sigmas: TrackSigmas,
    guess: Option<&BallState>,
) -> Result<TimedBallState, Error> {
    let opts = aero_solve::TrackOptions {
        initial_guess: guess.map(|g| (g.position, g.velocity)),
        ..track_options(sigmas)
    };
    let fit = aero_solve::fit_track(params, points, &spin, &opts)?;
    Ok(TimedBallState {
        time: fit.time,
        state: fit.state,
    })
}

/// The track fit's options for the measurement noise.
pub fn track_options(sigmas: TrackSigmas) -> aero_solve::TrackOptions {
    aero_solve::TrackOptions::new(sigmas.position, sigmas.velocity)
}

/// The backward solution's request (eq. 8) for the ball in `impact` and the wanted return.
pub fn request(
    impact: &BallState,
    target: &Vector3<f64>,
    flight_time: f64,
    spin_after: SpinAfter,
) -> aero_solve::BackwardRequest {
    aero_solve::BackwardRequest {
        impact_position: impact.position,
        velocity_before: impact.velocity,
        spin_before: impact.spin,
        target: *target,
        flight_time,
        spin_after_y: spin_after.y,
        spin_after_z: spin_after.z,
    }
}

/// The return as the backward solution's own (last residual) flight saw it: where the
/// ball is after the flight time, and the crossings of the net plane and of the target's
/// height along the way, so that the plan's return check need not fly it again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlownReturn {
    /// The flight time T, s.
    pub flight_time: f64,
    /// The ball after T.
    pub end: BallState,
    /// Its crossings (times since the impact) of `return_watch`.
    pub crossings: aero_solve::flight::Crossings,
}

/// What the return check needs from the backward solution's flight: the first rising
/// crossing of the net plane (watched only from our side, as `planner::predict_return`
/// does) and the first descent through the target's height.
pub fn return_watch(impact: &BallState, target: &Vector3<f64>) -> aero_solve::flight::Watch {
    aero_solve::flight::Watch {
        plane_x: (impact.position.x < ball_dynamics::table::NET_X)
            .then_some(ball_dynamics::table::NET_X),
        descent_z: Some(target.z),
    }
}

/// Liu et al. (2012): the ball's velocity and spin just after the impact, v⁺ and ω⁺, from the
/// closed form of model (6).
pub fn backward_liu(
    p: &PlannerParameters,
    impact: &BallState,
    target: &Vector3<f64>,
    flight_time: f64,
    spin_after: SpinAfter,
) -> Result<reset_map::BallTwist, Error> {
    let sol = aero_solve::liu_backward(&p.ball, &request(impact, target, flight_time, spin_after))?;
    Ok(reset_map::BallTwist {
        velocity: sol.velocity_after,
        spin: sol.spin_after,
    })
}
