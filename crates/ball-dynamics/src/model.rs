//! The full aerodynamic model, eqs. (1a)-(3).

use nalgebra::{SVector, Vector3};

use crate::{Error, Parameters, check_finite};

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

/// The spin-axis factor f of eq. (3), in [0, 1].
///
/// Read as parameters.md says: the numerator is `(v_x² + v_y²) ω_z²`, and where the
/// denominator `(v_x ω_y − v_y ω_x)²` vanishes, `f = 1` if `ω_z = 0` and `f = 0` otherwise.
/// Written as `|d| / √(d² + n)` with `d = v_x ω_y − v_y ω_x`, `n = (v_x² + v_y²) ω_z²`,
/// which equals eq. (3) wherever it is defined and needs no division by `d`.
pub fn spin_factor(v: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    let d = v.x * w.y - v.y * w.x;
    let n = (v.x * v.x + v.y * v.y) * w.z * w.z;
    let den = d * d + n;
    if den == 0.0 {
        // Both d and n vanish: the limit of eq. (3) (parameters.md).
        if w.z == 0.0 { 1.0 } else { 0.0 }
    } else {
        d.abs() / den.sqrt()
    }
}

/// The ball's acceleration of eq. (1b), m/s²: `−g e₃ − k_d ‖v‖ v + k_l ω × v`.
pub fn acceleration(params: &Parameters, v: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    let f = spin_factor(v, w);
    let k_d = params.k_d(f); // eq. (2a)
    let k_l = params.k_l(f); // eq. (2b)
    Vector3::new(0.0, 0.0, -params.g) - v * (k_d * v.norm()) + w.cross(v) * k_l
}

/// The full model (1a)-(1b) as an [`rk45::OdeSystem`] on `[p; v]`, for a fixed spin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FullModel {
    /// Model parameters.
    pub params: Parameters,
    /// The ball's spin, rad/s (constant in flight).
    pub spin: Vector3<f64>,
}

impl rk45::OdeSystem<6> for FullModel {
    fn rhs(&self, _t: f64, y: &SVector<f64, 6>) -> SVector<f64, 6> {
        let v = Vector3::new(y[3], y[4], y[5]);
        let a = acceleration(&self.params, &v, &self.spin);
        SVector::<f64, 6>::from([v.x, v.y, v.z, a.x, a.y, a.z]) // eqs. (1a)-(1b)
    }
}
