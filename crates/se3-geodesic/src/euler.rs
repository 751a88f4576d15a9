//! The paper's baseline (Sec. 6.3): cubic polynomials of the YX Euler angles,
//! `R = R_Y(θ) R_X(φ)`, meeting the same orientation and angular-velocity boundary
//! conditions, and their acceleration cost.
//!
//! With `R = R_Y(θ) R_X(φ)`, eq. (1d) gives the body rates
//! `ω = (φ̇, θ̇ cos φ, −θ̇ sin φ)`, so a boundary rate is representable only when
//! `ω_y sin φ + ω_z cos φ = 0`, and then `θ̇ = ω_y cos φ − ω_z sin φ`, `φ̇ = ω_x`. Its
//! derivative has `|ω̇|² = φ̈² + θ̈² + θ̇² φ̇²`, a polynomial of degree 8 in time for cubic
//! angles, integrated exactly by 5-point Gauss–Legendre.

use core::f64::consts::PI;

use nalgebra::{Rotation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::hermite::Hermite;
use crate::options::Options;
use crate::quadrature::gauss_legendre_5;
use crate::state::{BoundaryState, translation, validate_interval, validate_state};
use crate::trajectory::{Cost, Sample, normalise};

/// Accepted `|R[1][0]|` for the YX form, and the relative tolerance on the unreachable rate
/// component: the same 1e-9 as `Options::orthonormality_tol` (drift of ~10⁶ compositions).
const FORM_TOL: f64 = 1e-9;

/// The Euler-angle plan: `θ(t)`, `φ(t)` cubic, translation the same cubic as the optimal
/// plan (eq. (14b) is already optimal).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EulerBaseline {
    t_a: f64,
    t_b: f64,
    /// `(θ, φ)` in normalised time (slopes in rad per unit τ).
    angles: Hermite<2>,
    translation: Hermite<3>,
    cost: Cost,
}

/// `(θ, φ)` of `R = R_Y(θ) R_X(φ)`.
fn yx_angles(r: &Rotation3<f64>, which: &'static str) -> Result<(f64, f64), Error> {
    let m = r.matrix();
    // Entries are finite (validated), so the plain comparison is exact.
    if m[(1, 0)].abs() > FORM_TOL {
        return Err(Error::NotEulerYx {
            which,
            r10: m[(1, 0)],
            tolerance: FORM_TOL,
        });
    }
    // R = [[cθ, sθ sφ, sθ cφ], [0, cφ, −sφ], [−sθ, cθ sφ, cθ cφ]].
    Ok(((-m[(2, 0)]).atan2(m[(0, 0)]), (-m[(1, 2)]).atan2(m[(1, 1)])))
}

/// `(θ̇, φ̇)` realising body rate `w` at roll `phi`.
fn yx_rates(w: &Vector3<f64>, phi: f64, which: &'static str) -> Result<(f64, f64), Error> {
    let (s, c) = phi.sin_cos();
    let off = w.y * s + w.z * c;
    let tol = FORM_TOL * w.norm();
    if off.abs() > tol {
        return Err(Error::RatesNotRepresentable {
            which,
            off,
            tolerance: tol,
        });
    }
    Ok((w.y * c - w.z * s, w.x))
}

/// Wraps an angle difference into `(−π, π]`.
fn wrap(d: f64) -> f64 {
    let r = d - 2.0 * PI * (d / (2.0 * PI)).round();
    if r <= -PI { r + 2.0 * PI } else { r }
}

/// The Euler-angle baseline between the same boundary states as [`plan`](crate::plan).
/// Each angle moves by the shorter way (its change wrapped into `(−π, π]`).
pub fn euler_baseline(
    start: &BoundaryState,
    end: &BoundaryState,
    t_a: f64,
    t_b: f64,
) -> Result<EulerBaseline, Error> {
    validate_interval(t_a, t_b)?;
    let tol = Options::default().orthonormality_tol;
    let a = validate_state(start, true, tol)?;
    let b = validate_state(end, false, tol)?;
    let d = t_b - t_a;
    let (th_a, ph_a) = yx_angles(&a.rotation, "start")?;
    let (th_b, ph_b) = yx_angles(&b.rotation, "end")?;
    let (dth_a, dph_a) = yx_rates(&start.angular_velocity, ph_a, "start")?;
    let (dth_b, dph_b) = yx_rates(&end.angular_velocity, ph_b, "end")?;
    let th_b = th_a + wrap(th_b - th_a);
    let ph_b = ph_a + wrap(ph_b - ph_a);
    let angles = Hermite::new(
        Vector2::new(th_a, ph_a),
        Vector2::new(dth_a, dph_a) * d,
        Vector2::new(th_b, ph_b),
        Vector2::new(dth_b, dph_b) * d,
    );
    let translation = translation(start, end, d);
    let mut e = EulerBaseline {
        t_a,
        t_b,
        angles,
        translation,
        cost: Cost::default(),
    };
    e.cost = e.cost_until(t_b)?;
    if !(e.cost.rotational.is_finite() && e.cost.translational.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "Euler baseline cost",
        });
    }
    Ok(e)
}

impl EulerBaseline {
    /// Start time (s).
    pub fn t_a(&self) -> f64 {
        self.t_a
    }

    /// End time (s).
    pub fn t_b(&self) -> f64 {
        self.t_b
    }

    /// `(θ, φ)` at `t` (rad).
    pub fn angles(&self, t: f64) -> Result<(f64, f64), Error> {
        let a = self.angles.value(normalise(t, self.t_a, self.t_b)?);
        Ok((a.x, a.y))
    }

    /// The state at `t ∈ [t_a, t_b]`.
    pub fn eval(&self, t: f64) -> Result<Sample, Error> {
        let tau = normalise(t, self.t_a, self.t_b)?;
        let d = self.t_b - self.t_a;
        let a = self.angles.value(tau);
        let a1 = self.angles.d1(tau) / d;
        let a2 = self.angles.d2(tau) / (d * d);
        let (th, ph) = (a.x, a.y);
        let (dth, dph) = (a1.x, a1.y);
        let (ddth, ddph) = (a2.x, a2.y);
        let (s, c) = ph.sin_cos();
        Ok(Sample {
            t,
            position: self.translation.value(tau),
            velocity: self.translation.d1(tau) / d,
            acceleration: self.translation.d2(tau) / (d * d),
            orientation: Rotation3::from_axis_angle(&Vector3::y_axis(), th)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), ph),
            angular_velocity: Vector3::new(dph, dth * c, -dth * s),
            angular_acceleration: Vector3::new(
                ddph,
                ddth * c - dth * dph * s,
                -ddth * s - dth * dph * c,
            ),
        })
    }

    /// The cost over the whole interval (the translational part equals the optimal plan's).
    pub fn cost(&self) -> Cost {
        self.cost
    }

    /// The cumulative cost `∫_{t_a}^{t}` for `t ∈ [t_a, t_b]`.
    pub fn cost_until(&self, t: f64) -> Result<Cost, Error> {
        let tau = normalise(t, self.t_a, self.t_b)?;
        let d3 = (self.t_b - self.t_a).powi(3);
        // Normalised: |W|² = φ''² + θ''² + θ'² φ'² (degree 8: the rule is exact).
        let rot = gauss_legendre_5(0.0, tau, |s| {
            let a1 = self.angles.d1(s);
            let a2 = self.angles.d2(s);
            a2.norm_squared() + a1.x * a1.x * a1.y * a1.y
        });
        Ok(Cost {
            rotational: rot / d3,
            translational: self.translation.d2_energy_until(tau) / d3,
        })
    }
}
