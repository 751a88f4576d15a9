//! Helpers shared by the integration tests: the Sec. 6.1 state, and the a-priori bound on
//! the global error of an `rk45` flight from which the tests' tolerances are derived.
#![allow(dead_code)] // Each test binary uses a different subset.

use ball_dynamics::BallState;
use nalgebra::Vector3;
use rk45::{Options, Stats};

/// The seed paper's Sec. 6.1 incoming ball (`../shared/reference/paper-6-1.json`).
pub fn sec_6_1_state() -> BallState {
    BallState::new(
        Vector3::new(1.2, 0.7, 0.9),
        Vector3::new(-3.0, 0.2, 1.5),
        Vector3::new(0.0, 150.0, 0.0),
    )
}

/// The bound on one accepted step's local error, Euclidean norm over the 6 states.
///
/// `rk45` accepts a step when the RMS over the 6 components of `e_i / sc_i` is at most 1,
/// with `sc_i = atol + rtol max(|y_i|, |y_i_new|) <= atol + rtol y_max`; so
/// `‖e‖₂ <= √6 (atol + rtol y_max)`. `e` is the estimate (fifth- minus fourth-order
/// solution); the propagated fifth-order solution's own local error is asymptotically
/// smaller (O(h⁶) against O(h⁵)), so this bounds it too.
pub fn local_error_bound(opts: &Options, y_max: f64) -> f64 {
    6f64.sqrt() * (opts.atol + opts.rtol * y_max)
}

/// The a-priori bound on a solve's global error: every accepted step's local error bound,
/// carried to the end by the flow, which grows perturbations at most by `amplification`
/// (`exp(∫ μ dt)` with μ a bound on the logarithmic 2-norm of the right-hand side's
/// Jacobian along the path).
pub fn global_error_bound(stats: &Stats, opts: &Options, y_max: f64, amplification: f64) -> f64 {
    stats.accepted_steps as f64 * local_error_bound(opts, y_max) * amplification
}

/// The largest |component| of a `[p; v]` state.
pub fn max_abs(s: &BallState) -> f64 {
    s.position.amax().max(s.velocity.amax())
}
