//! The physical limits of the planner, each written once, with its reason.

/// The prediction horizon, s: the incoming ball is predicted this far past its known start
/// (the impact selections look for the impact within it), the return is flown this far past
/// the impact, and so the flight time of a request may not exceed it. A serve crosses the
/// table in under a second and a return takes well under one; 3 s leaves room for a lob.
pub const HORIZON: f64 = 3.0;
