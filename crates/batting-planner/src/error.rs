//! The planner's errors: its own, and each layer's lifted with `#[from]`.

use crate::outcome::{LimitedQuantity, UnreturnableReason};

/// Everything that can go wrong between a scenario and a plan or a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scenario text is not valid JSON/TOML of the scenario's shape (the message names
    /// the field, line and column).
    #[error("scenario: {0}")]
    Parse(String),
    /// Bad input: a field has a value out of range, or the request asks for what the
    /// planner does not do (the CLI's exit status 2).
    #[error("{field}: {reason}")]
    InvalidField {
        /// The field's path in the scenario, e.g. `impact.time`.
        field: &'static str,
        /// What is wrong and by how much.
        reason: String,
    },
    /// A physical outcome: the request is valid, but no plan achieves it (the return would
    /// pass the target's height rising, the returned ball never comes down within the
    /// horizon, the ball is below the floor at the impact). `field` is the request's field
    /// whose value leads there, by its scenario path (the CLI's exit status 1).
    #[error("{field}: {reason}")]
    NoPlan {
        /// The field's path in the scenario, e.g. `target.flight_time`.
        field: &'static str,
        /// What happens, with the times and distances.
        reason: String,
    },
    /// A replanned trajectory does not start at the commanded state (a solver failure: the
    /// trajectory's boundary conditions were not met to the tolerance).
    #[error(
        "replan continuity: the replanned trajectory starts {mismatch:.3e} away from the \
         commanded state (tolerance {tolerance:e})"
    )]
    Discontinuous {
        /// The distance of the trajectory's start from the commanded state (m, m/s and rad
        /// combined as `stages::start_mismatch` does).
        mismatch: f64,
        /// The tolerance, `stages::CONTINUITY_TOLERANCE`.
        tolerance: f64,
    },
    /// A broken invariant of the planner: a bug. Please report it with the request that
    /// produced it (the CLI's exit status 1).
    #[error("internal error: {what} (this is a bug, please report it)")]
    Internal {
        /// Which invariant broke.
        what: String,
    },
    /// The paddle, following the plan, would meet the incoming ball before the impact.
    #[error(
        "early contact: the paddle would meet the incoming ball at t = {time:.4} s, \
         {lead:.4} s before the planned impact (penetration {penetration:.2e} m)"
    )]
    EarlyContact {
        /// When the ball first touches the paddle disc, s.
        time: f64,
        /// How long before the planned impact, s.
        lead: f64,
        /// How deep the ball would overlap the disc at its worst sample, m.
        penetration: f64,
    },
    /// The incoming ball cannot be struck under the impact selection's rules: it
    /// hits the net, misses the table, bounces twice on our half, ...
    #[error("unreturnable ball: {reason}")]
    Unreturnable {
        /// Why, with the time and place.
        reason: UnreturnableReason,
    },
    /// The plan exceeds one of the scenario's `paddle_limits`.
    #[error(
        "infeasible plan: the paddle's peak {quantity} is {peak:.4} {} at t = {time:.4} s, \
         above paddle_limits.{} = {limit} {}",
        .quantity.unit(), .quantity.key(), .quantity.unit()
    )]
    Infeasible {
        /// Which quantity.
        quantity: LimitedQuantity,
        /// Its peak over the commanded motion up to t_i + δ (unit of the quantity).
        peak: f64,
        /// The limit (same unit).
        limit: f64,
        /// When the peak occurs, s.
        time: f64,
    },
    /// The arm cannot execute the plan: the impact is out of its reach, at a singular
    /// configuration, or its joint stroke exceeds a position, velocity or acceleration limit
    /// (the message names the joint and the excess).
    #[error("infeasible plan on the arm: {0}")]
    ArmInfeasible(#[from] arm_kinematics::ArmError),
    /// The arm's paddle centre goes below the table top while over the table.
    #[error(
        "infeasible plan on the arm: the paddle centre is {depth:.4} m below the table top at \
         t = {time:.4} s"
    )]
    PaddleBelowTable {
        /// When (the lowest sample), s.
        time: f64,
        /// How far below the table top, m.
        depth: f64,
    },
    /// A fixed-capacity buffer of the planner is too small for this request.
    #[error("capacity exceeded: {what} needs more than {capacity} entries")]
    Capacity {
        /// Which buffer.
        what: &'static str,
        /// Its capacity.
        capacity: usize,
    },
    /// The ball's flight model failed (invalid parameters or state, integration failure).
    #[error("ball flight: {0}")]
    Ball(#[from] ball_dynamics::Error),
    /// The forward or backward aerodynamic solution failed.
    #[error("aerodynamic solution: {0}")]
    Aero(#[from] aero_solve::Error),
    /// The estimate of the ball's state and spin from a track failed to converge (its
    /// bad-input errors become [`Error::InvalidField`] on `ball.track`).
    #[error("ball estimation: {0}")]
    Estimation(#[from] ball_estimation::Error),
    /// No paddle realises the wanted rebound.
    #[error("reset map: {0}")]
    Reset(#[from] reset_map::Error),
    /// The paddle trajectory could not be planned.
    #[error("paddle trajectory: {0}")]
    Trajectory(#[from] se3_geodesic::Error),
    /// The integrator failed.
    #[error("integration: {0}")]
    Integration(#[from] rk45::Error),
}

impl Error {
    /// Whether the error is bad input (parse errors, invalid fields: the CLI's exit status
    /// 2), rather than a physical outcome, a solver failure or a bug (exit status 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, Error::Parse(_) | Error::InvalidField { .. })
    }
}

impl From<UnreturnableReason> for Error {
    fn from(reason: UnreturnableReason) -> Self {
        Error::Unreturnable { reason }
    }
}
