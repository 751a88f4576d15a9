//! The ball's bounce on the table top: Coulomb friction with a sliding/rolling switch
//! (Nakashima et al. 2010 style), as fixed in `../shared/reference/parameters.md`
//! ("Table bounce"; the seed paper has no table bounce).
//!
//! # The map (parameters.md, "Table bounce")
//!
//! With `e_t` = [`Parameters::table_restitution`], `μ` = [`Parameters::table_friction`],
//! `r` the ball radius and the slip velocity of the contact point
//! `v_s = (v_x − r ω_y, v_y + r ω_x)` (the velocity of the ball's lowest point,
//! `v + ω × (−r e_z)`, in the table plane):
//!
//! ```text
//! α = min(2/5, μ (1 + e_t) |v_z| / |v_s|)        (α = 2/5 when v_s = 0)
//! v_x+ = v_x − α v_sx      v_y+ = v_y − α v_sy      v_z+ = −e_t v_z
//! ω_x+ = ω_x − (3α / (2r)) v_sy
//! ω_y+ = ω_y + (3α / (2r)) v_sx
//! ω_z+ = ω_z
//! ```
//!
//! # Why 3α/(2r): the thin-shell ball
//!
//! The friction impulse `J` acts at the contact point `−r e_z`, in the table plane. It
//! changes the velocity by `J / m` and the spin by `(−r e_z) × J / I`. The map's
//! `Δv = −α v_s` is `J = −m α v_s`, so `Δω = (m r α / I) e_z × v_s
//! = (m r α / I) (−v_sy, v_sx, 0)`; the map's `(3α / (2r)) (−v_sy, v_sx, 0)` is that exactly
//! when `I = (2/3) m r²`, the moment of inertia of a thin spherical shell, which a
//! table-tennis ball is (a solid sphere, `I = (2/5) m r²`, would give `5α/(2r)`).
//!
//! The slip after the bounce is then `v_s+ = (1 − 5α/2) v_s`: the rolling limit `α = 2/5`
//! leaves the contact point at rest (the ball rolls off the table), a smaller `α` (the
//! Coulomb bound `μ |J_n| / m = μ (1 + e_t) |v_z|` on the tangential impulse is active) lets it
//! keep sliding. The kinetic energy `½ m |v|² + ½ I |ω|²` changes by
//! `−½ m (1 − e_t²) v_z² − m α |v_s|² (1 − 5α/4) ≤ 0` (the friction impulse does work at the
//! mean of the contact point's velocities before and after): a bounce never adds energy.
//!
//! The map is forward only: a rolling bounce forgets the incoming slip, so it has no inverse.
//!
//! Frame and units: the paper's world frame (table top `z = 0`, `z` up), SI units.

use nalgebra::Vector2;

use crate::{BallState, Error, Parameters};

/// The rolling limit of the friction coefficient α of the bounce map (parameters.md): the
/// value at which the contact point stops slipping for a thin-shell ball
/// (`1 − 5α/2 = 0`).
pub const ROLLING_ALPHA: f64 = 2.0 / 5.0;

/// Which branch of `α = min(2/5, μ (1 + e_t) |v_z| / |v_s|)` a bounce took.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BounceRegime {
    /// `α < 2/5`: the Coulomb bound limits the friction impulse and the contact point still
    /// slips after the bounce.
    Sliding,
    /// `α = 2/5` (including `v_s = 0`): the contact point leaves the table without slip.
    Rolling,
}

/// The slip velocity `v_s = (v_x − r ω_y, v_y + r ω_x)` of the ball's contact point with the
/// table, m/s, for a radius `r` (m), velocity `v` (m/s) and spin `w` (rad/s) (parameters.md,
/// "Table bounce").
pub fn slip_velocity(
    r: f64,
    v: &nalgebra::Vector3<f64>,
    w: &nalgebra::Vector3<f64>,
) -> Vector2<f64> {
    Vector2::new(v.x - r * w.y, v.y + r * w.x)
}

/// The table bounce of parameters.md ("Table bounce"): the state just after the ball with
/// state `before` (moving down or level, `v_z ≤ 0`) touches the table top. The position is
/// carried over unchanged (the caller places the ball at contact, centre at `z = r`); only
/// the velocity and the spin change. See [`table_bounce_with_regime`] for the regime taken.
pub fn table_bounce(params: &Parameters, before: &BallState) -> Result<BallState, Error> {
    table_bounce_with_regime(params, before).map(|(after, _)| after)
}

/// [`table_bounce`], with the branch of the friction law it took.
///
/// Errors: invalid parameters, a non-finite state, or `v_z > 0` (the ball moves away from the
/// table: [`Error::NotApproachingTable`]).
pub fn table_bounce_with_regime(
    params: &Parameters,
    before: &BallState,
) -> Result<(BallState, BounceRegime), Error> {
    params.validate()?;
    before.validate()?;
    let (v, w, r) = (before.velocity, before.spin, params.r);
    if v.z > 0.0 {
        return Err(Error::NotApproachingTable { v_z: v.z });
    }
    let (e_t, mu) = (params.table_restitution, params.table_friction);
    let vs = slip_velocity(r, &v, &w);
    let slip = vs.x.hypot(vs.y);
    // parameters.md: α = min(2/5, μ (1 + e_t) |v_z| / |v_s|), and 2/5 when v_s = 0. The
    // quotient is finite or +∞ (|v_s| > 0, numerator finite), so `min` needs no NaN guard.
    let (alpha, regime) = if slip == 0.0 {
        (ROLLING_ALPHA, BounceRegime::Rolling)
    } else {
        let coulomb = mu * (1.0 + e_t) * v.z.abs() / slip;
        if coulomb < ROLLING_ALPHA {
            (coulomb, BounceRegime::Sliding)
        } else {
            (ROLLING_ALPHA, BounceRegime::Rolling)
        }
    };
    let k = 3.0 * alpha / (2.0 * r); // 3α/(2r), 1/m: the thin-shell spin change (module docs)
    let mut after = *before;
    after.velocity.x = v.x - alpha * vs.x; // parameters.md: v_x+ = v_x − α v_sx
    after.velocity.y = v.y - alpha * vs.y; // v_y+ = v_y − α v_sy
    after.velocity.z = -e_t * v.z; // v_z+ = −e_t v_z
    after.spin.x = w.x - k * vs.y; // ω_x+ = ω_x − (3α/(2r)) v_sy
    after.spin.y = w.y + k * vs.x; // ω_y+ = ω_y + (3α/(2r)) v_sx
    // ω_z+ = ω_z: the normal impulse passes through the centre.
    after.validate()?;
    Ok((after, regime))
}
