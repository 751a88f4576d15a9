//! What a plan is: the impact, the paddle there, its commanded motion, the plan's checks
//! of itself and the stage times. Made by [`crate::plan()`] and [`crate::replan`].

use nalgebra::{Rotation3, Vector3};

use crate::arm::JointPlan;
use crate::stroke::PaddleMotion;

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

pub use crate::timed::TimedBallState;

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
    pub ball_start: TimedBallState,
    /// With an arm ([`crate::PlanRequest::robot`]): the joint-space plan, which is what the
    /// arm executes; `paddle` is then its forward kinematics at the impact and `motion` the
    /// SE(3) paddle plan it replaces (kept for comparison and for the early-contact check).
    pub joints: Option<JointPlan>,
    /// For a track whose spin was estimated: the estimate (spin, its σ, the weak axes).
    pub ball_estimate: Option<crate::estimate::BallEstimate>,
}
