//! The full aerodynamic model, eqs. (1a)-(3).

use nalgebra::{SVector, Vector3};

use crate::Parameters;
use crate::error::{Error, check_finite};

/// The ball's state: centre position (m), velocity (m/s) and spin (rad/s), world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallState {
    /// Centre position p_B, m.
    pub position: Vector3<f64>,
    /// Velocity v_B, m/s.
    pub velocity: Vector3<f64>,
    /// Spin ω_B, rad/s (constant in flight).
    pub spin: Vector3<f64>,
}

impl BallState {
    /// A state from its parts.
    pub fn new(position: Vector3<f64>, velocity: Vector3<f64>, spin: Vector3<f64>) -> Self {
        Self {
            position,
            velocity,
            spin,
        }
    }

    /// Checks that every component is finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite(&self.position, "ball position")?;
        check_finite(&self.velocity, "ball velocity")?;
        check_finite(&self.spin, "ball spin")
    }

    /// The integrator's state vector `[p; v]`.
    pub fn to_vector(&self) -> SVector<f64, 6> {
        let p = &self.position;
        let v = &self.velocity;
        SVector::<f64, 6>::from([p.x, p.y, p.z, v.x, v.y, v.z])
    }

    /// A state from the integrator's `[p; v]` and a spin.
    pub fn from_vector(y: &SVector<f64, 6>, spin: Vector3<f64>) -> Self {
        Self {
            position: Vector3::new(y[0], y[1], y[2]),
            velocity: Vector3::new(y[3], y[4], y[5]),
            spin,
        }
    }
}

/// The spin-axis factor f of eq. (3), in [0, 1] for every finite `v` and `w` (NaN if `v_x`,
/// `v_y` or a component of `w` is not finite; f does not depend on `v_z`).
///
/// Read as parameters.md says: the numerator is `(v_x² + v_y²) ω_z²`, and where the
/// denominator `(v_x ω_y − v_y ω_x)²` vanishes, `f = 1` if `ω_z = 0` and `f = 0` otherwise.
/// Written as `|d| / √(d² + n)` with `d = v_x ω_y − v_y ω_x`, `n = (v_x² + v_y²) ω_z²`,
/// which equals eq. (3) wherever it is defined and needs no division by `d`.
#[inline]
pub fn spin_factor(v: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    let d = v.x * w.y - v.y * w.x;
    if w.z == 0.0 && d.is_finite() {
        // No sidespin: n = 0, so f = |d| / |d| = 1, and the limit is 1 where d = 0 too
        // (what both paths below return, exactly). A finite d means that v_x, v_y, ω_x
        // and ω_y are finite (an infinite or NaN factor makes its product ±∞ or NaN).
        return 1.0;
    }
    // n as a sum of squares of products, so that no subnormal intermediate is scaled up.
    let (a, b) = (v.x * w.z, v.y * w.z);
    let n = a * a + b * b;
    let den = d * d + n;
    if den.is_normal() {
        // Nothing overflowed, and whatever underflowed is below an ulp of den.
        d.abs() / den.sqrt()
    } else {
        spin_factor_rescaled(v, w)
    }
}

/// The slow path of [`spin_factor`], for a denominator that is zero, subnormal, infinite or
/// NaN. f is homogeneous of degree 0 in `(v_x, v_y)` and in `ω` separately, so both are
/// scaled by powers of two (exactly: no mantissa changes) to a largest component near 1;
/// `hypot` then avoids under- and overflow. The result is the fast path's at a scale where
/// that one applies.
fn spin_factor_rescaled(v: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    // Checked first: f64::max ignores NaN, so the scales below would hide it.
    if !(v.x.is_finite() && v.y.is_finite() && w.iter().all(|c| c.is_finite())) {
        return f64::NAN;
    }
    // The limit of eq. (3) where both d and n vanish (parameters.md).
    let limit = if w.z == 0.0 { 1.0 } else { 0.0 };
    let sv = v.x.abs().max(v.y.abs());
    let sw = w.x.abs().max(w.y.abs()).max(w.z.abs());
    if sv == 0.0 || sw == 0.0 {
        return limit;
    }
    let [vx, vy] = scale_to_unit_exponent([v.x, v.y], sv);
    let [wx, wy, wz] = scale_to_unit_exponent([w.x, w.y, w.z], sw);
    let a = (vx * wy - vy * wx).abs();
    let b = vx.hypot(vy) * wz.abs();
    let h = a.hypot(b);
    if h == 0.0 { limit } else { (a / h).min(1.0) }
}

/// Multiplies `x` by the power of two that brings the binary exponent of `m` (its largest
/// |component|, finite and > 0) to about 0. The factor is applied in two halves, each
/// representable, so the products are exact unless a component falls below the normal
/// range, i.e. is under 2^-1021 times the largest (a spread far outside any ball state).
fn scale_to_unit_exponent<const K: usize>(x: [f64; K], m: f64) -> [f64; K] {
    // m in [2^-1074, 2^1024): e in [-1074, 1023], and both halves within 2^±537.
    let e = m.log2().floor() as i32;
    let (s1, s2) = (2f64.powi(-e / 2), 2f64.powi(-e - (-e / 2)));
    x.map(|c| c * s1 * s2)
}

/// The ball's acceleration of eq. (1b), m/s²: `−g e₃ − k_d ‖v‖ v + k_l ω × v`.
pub fn acceleration(params: &Parameters, v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let f = spin_factor(v, w);
    let k_d = params.k_d(f); // eq. (2a)
    let k_l = params.k_l(f); // eq. (2b)
    Vector3::new(0.0, 0.0, -params.g) - v * (k_d * v.norm()) + w.cross(v) * k_l
}

/// The full model (1a)-(1b) as an [`rk45::OdeSystem`] on `[p; v]`, for a fixed spin.
///
/// It keeps the drag and lift factors of eqs. (2a)-(2b) as `k = c₀ + c₁ f`, computed once
/// from the parameters (the same products, in another order: they agree with
/// [`Parameters::k_d`] and [`Parameters::k_l`] to a few ulp).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullModel {
    params: Parameters,
    spin: Vector3<f64>,
    /// `k_d(f) = kd[0] + kd[1] f`, 1/m (eq. 2a).
    kd: [f64; 2],
    /// `k_l(f) = kl[0] + kl[1] f`, dimensionless (eq. 2b).
    kl: [f64; 2],
}

impl FullModel {
    /// The model for `params` and the ball's (constant) spin, rad/s.
    pub fn new(params: &Parameters, spin: Vector3<f64>) -> Self {
        // eq. (2a): k_d = ρ π r² (a_d + b_d f) / (2 m); eq. (2b): k_l = 4 ρ π r³ (a_l + b_l f) / m.
        let big_kd = params.rho * core::f64::consts::PI * params.r * params.r / (2.0 * params.m);
        let big_kl = params.rho * 4.0 * core::f64::consts::PI * params.r.powi(3) / params.m;
        Self {
            params: *params,
            spin,
            kd: [big_kd * params.a_d, big_kd * params.b_d],
            kl: [big_kl * params.a_l, big_kl * params.b_l],
        }
    }

    /// The model parameters.
    pub fn params(&self) -> &Parameters {
        &self.params
    }

    /// The ball's spin, rad/s.
    pub fn spin(&self) -> Vector3<f64> {
        self.spin
    }

    /// The acceleration (1b), m/s², as [`acceleration`] computes it.
    #[inline]
    pub fn acceleration(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let w = &self.spin;
        let f = spin_factor(v, w); // eq. (3)
        let k_d = self.kd[0] + self.kd[1] * f; // eq. (2a)
        let k_l = self.kl[0] + self.kl[1] * f; // eq. (2b)
        Vector3::new(0.0, 0.0, -self.params.g) - v * (k_d * v.norm()) + w.cross(v) * k_l
    }
}

impl rk45::OdeSystem<6> for FullModel {
    #[inline]
    fn rhs(&self, _t: f64, y: &SVector<f64, 6>) -> SVector<f64, 6> {
        let v = Vector3::new(y[3], y[4], y[5]);
        let a = self.acceleration(&v);
        SVector::<f64, 6>::from([v.x, v.y, v.z, a.x, a.y, a.z]) // eqs. (1a)-(1b)
    }
}
