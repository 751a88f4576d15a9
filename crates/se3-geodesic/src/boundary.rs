//! The normalised rotational boundary value problem (14a)-(15) that both numerical solvers
//! solve, and the starting point both take from the cubic Hermite curve in exponential
//! coordinates.

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::hermite::Hermite;
use crate::so3::{log_q, right_jacobian_inv_mul};

/// The normalised rotational problem.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Problem {
    /// Start orientation.
    pub q_a: UnitQuaternion<f64>,
    /// End orientation.
    pub q_b: UnitQuaternion<f64>,
    /// `T ω_a` (rad).
    pub om_a: Vector3<f64>,
    /// `T ω_b` (rad).
    pub om_b: Vector3<f64>,
}

/// The initial guess `x = (W(0), C)` from the cubic Hermite curve in exponential
/// coordinates about `R_a`: `R(τ) = R_a Exp(θ(τ))`, `θ(0) = 0`, `θ(1) = ξ = Log(R_aᵀ R_b)`,
/// `θ'(0) = Ω_a`, `θ'(1) = J_r(ξ)⁻¹ Ω_b`. From `Ω = J_r(θ) θ'` at `θ = 0`:
/// `W(0) = θ''(0)`, `Ω''(0) = θ'''(0) − ½ θ'(0) × θ''(0)`, and `C = Ω'' + Ω × W`.
/// With zero boundary rates this is the closed-form geodesic, `x = (6ξ, −12ξ)`.
pub(crate) fn initial_guess(p: &Problem) -> Vector6<f64> {
    let xi = log_q(&(p.q_a.inverse() * p.q_b));
    let m0 = p.om_a;
    let m1 = right_jacobian_inv_mul(&xi, &p.om_b);
    let d2 = xi * 6.0 - m0 * 4.0 - m1 * 2.0;
    let d3 = xi * -12.0 + m0 * 6.0 + m1 * 6.0;
    let c = d3 + m0.cross(&d2) * 0.5;
    Vector6::new(d2.x, d2.y, d2.z, c.x, c.y, c.z)
}

/// The chart guess curve itself (used by the collocation's starting iterate):
/// `θ(τ)` and `θ'(τ)`.
pub(crate) fn guess_curve(p: &Problem) -> Hermite<3> {
    let xi = log_q(&(p.q_a.inverse() * p.q_b));
    Hermite::new(
        Vector3::zeros(),
        p.om_a,
        xi,
        right_jacobian_inv_mul(&xi, &p.om_b),
    )
}
