//! A ball's state with the time at which it holds: the one shape in which the planner's
//! stages hand a ball on (the fitted start of a track, the plan's `ball_start`, the
//! replanner's estimates). A leaf module so that every stage can name it.

use ball_dynamics::BallState;

/// A ball's state and the time at which it holds (on the request's clock).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedBallState {
    /// The time, s.
    pub time: f64,
    /// The ball's state then.
    pub state: BallState,
}
