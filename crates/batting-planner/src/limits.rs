//! The physical limits of the planner, each written once, with its reason.

/// The prediction horizon, s: the incoming ball is predicted this far past its known start
/// (the impact selections look for the impact within it), the return is flown this far past
/// the impact, and so the flight time of a request may not exceed it. A serve crosses the
/// table in under a second and a return takes well under one; 3 s leaves room for a lob.
pub const HORIZON: f64 = 3.0;

/// The largest ball speed accepted, m/s: well above the fastest recorded smashes (about
/// 30 m/s), and far inside what the integrators handle.
pub const MAX_SPEED: f64 = 50.0;

/// The largest ball spin accepted, rad/s: the fastest measured topspin of professional
/// players is about 150 rev/s ≈ 940 rad/s. Beyond this the flight's step-size control would
/// run into its step limit instead of refusing the input.
pub const MAX_SPIN: f64 = 1000.0;

/// The largest distance of a position from the world origin accepted, m (the table is
/// 2.74 m long; a ball or paddle 100 m away is a unit error).
pub const MAX_DISTANCE: f64 = 100.0;
