//! Derivatives of the full model's acceleration, eqs. (1b)-(3), and the variational
//! equations that carry them along a flight.
//!
//! # The acceleration's Jacobians
//!
//! With `a(v, ω) = −g e₃ − k_d(f) ‖v‖ v + k_l(f) ω × v` (eq. 1b), `f = f(v, ω)` (eq. 3),
//! `k_d = K_d (a_d + b_d f)`, `k_l = K_l (a_l + b_l f)` (eqs. 2a-2b), `K_d = ρ π r² / (2 m)`,
//! `K_l = 4 ρ π r³ / m`, and `u = −K_d b_d ‖v‖ v + K_l b_l ω × v` (the acceleration's
//! derivative with respect to `f`):
//!
//! ```text
//! ∂a/∂v = −k_d (‖v‖ I + v vᵀ / ‖v‖) + k_l S(ω) + u (∂f/∂v)ᵀ
//! ∂a/∂ω = −k_l S(v)                            + u (∂f/∂ω)ᵀ
//! ```
//!
//! (`ω × v = S(ω) v = −S(v) ω`; the drag term is `O(‖v‖²)`, so its derivative at `v = 0`
//! is 0.) Eq. (3), as `parameters.md` reads it, is `f = |d| / √(d² + n)` with
//! `d = v_x ω_y − v_y ω_x` and `n = (v_x² + v_y²) ω_z²`, so where `d ≠ 0`
//!
//! ```text
//! ∂f/∂d = sign(d) n / (d² + n)^{3/2},   ∂f/∂n = −|d| / (2 (d² + n)^{3/2}),
//! ∂d/∂v = (ω_y, −ω_x, 0),   ∂d/∂ω = (−v_y, v_x, 0),
//! ∂n/∂v = 2 ω_z² (v_x, v_y, 0),   ∂n/∂ω = (0, 0, 2 (v_x² + v_y²) ω_z).
//! ```
//!
//! # The non-smooth points of f
//!
//! - `d = 0`, `n > 0` (the spin axis in the vertical plane through v, with a z part): `f`
//!   has a kink, `f ≈ |d| / √n`. [`spin_factor_gradient`] returns the mean of the two
//!   one-sided derivatives, which is 0 (the limit of central differences across the kink;
//!   the tests check this). A flight crosses such a point at isolated instants, where the
//!   right-hand side of the variational equations jumps; the integrator's error control
//!   steps through it.
//! - `d = 0`, `n = 0` (`ω_z = 0`, or a vertical velocity): `f` is set to its limit (1 if
//!   `ω_z = 0`, else 0) and is not continuous there; the gradient returned is 0. With
//!   `ω_z = 0` exactly — the seed paper's Sec. 6.1 case — `f ≡ 1` on the whole line, so
//!   0 is the exact derivative along every direction that keeps `ω_z = 0`.
//! - Where `n = 0` and `d ≠ 0` (`ω_z = 0`) the formulas above apply and give 0: f is
//!   smooth and flat there.
//!
//! # Variational equations
//!
//! For the flight `ṗ = v`, `v̇ = a(v, ω)` with `ω` constant in flight, the sensitivity
//! `Φ = ∂(p, v)(t) / ∂x₀` of the state to any initial quantity `x₀` obeys
//!
//! ```text
//! Φ̇_p = Φ_v,     Φ̇_v = (∂a/∂v) Φ_v + (∂a/∂ω) ∂ω/∂x₀.
//! ```
//!
//! [`VelocitySensitivity`] integrates it for `x₀ = v⁺` with the spin depending on `v⁺`
//! (the backward solution, eq. 8: `∂ω/∂v⁺ = e₁ (∂ω_x⁺/∂v⁺)ᵀ` from the reset map's spin
//! rule); [`StateSensitivity`] for `x₀ = (p, v)` at a fixed spin (the track fit, eq. 7).

use ball_dynamics::Parameters;
use nalgebra::{Matrix3, SVector, Vector3};

/// The acceleration of eq. (1b) and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelerationJacobian {
    /// The acceleration `a(v, ω)`, m/s² (equal to [`ball_dynamics::acceleration`]).
    pub acceleration: Vector3<f64>,
    /// `∂a/∂v`, 1/s.
    pub d_velocity: Matrix3<f64>,
    /// `∂a/∂ω`, m/s (m/s² per rad/s).
    pub d_spin: Matrix3<f64>,
}

/// The spin-axis factor `f` of eq. (3) and its gradients `(f, ∂f/∂v, ∂f/∂ω)`, in
/// (dimensionless, s/m, s/rad). `f` equals [`ball_dynamics::spin_factor`]; at the
/// non-smooth points of `f` the gradient is the one the module docs state (0).
pub fn spin_factor_gradient(
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (f64, Vector3<f64>, Vector3<f64>) {
    // The same expression as ball_dynamics::spin_factor, so that f is identical.
    if w.z == 0.0 {
        // n = 0: f = |d| / |d| = 1, or the limit 1 where d = 0; flat in every direction
        // (∂f/∂ω_z = 0 at ω_z = 0, module docs).
        return (1.0, Vector3::zeros(), Vector3::zeros());
    }
    let d = v.x * w.y - v.y * w.x;
    let h2 = v.x * v.x + v.y * v.y;
    let n = h2 * w.z * w.z;
    let den = d * d + n;
    if den == 0.0 {
        // The limit of eq. (3) (parameters.md); not continuous here, gradient 0.
        let f = if w.z == 0.0 { 1.0 } else { 0.0 };
        return (f, Vector3::zeros(), Vector3::zeros());
    }
    let s = den.sqrt();
    let f = d.abs() / s;
    if d == 0.0 {
        // Kink of |d|: the mean of the one-sided derivatives is 0 (module docs).
        return (f, Vector3::zeros(), Vector3::zeros());
    }
    let den32 = den * s;
    let f_d = d.signum() * n / den32;
    let f_n = -0.5 * d.abs() / den32;
    let wz2 = w.z * w.z;
    let df_dv = Vector3::new(
        f_d * w.y + f_n * 2.0 * v.x * wz2,
        -f_d * w.x + f_n * 2.0 * v.y * wz2,
        0.0,
    );
    let df_dw = Vector3::new(-f_d * v.y, f_d * v.x, f_n * 2.0 * h2 * w.z);
    (f, df_dv, df_dw)
}

/// `S(a)`, the skew-symmetric matrix with `S(a) b = a × b`.
fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The acceleration of eq. (1b) and its Jacobians with respect to the velocity and the
/// spin (module docs). `params` is assumed valid (callers validate once per solve).
pub fn acceleration_jacobian(
    params: &Parameters,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> AccelerationJacobian {
    let (f, df_dv, df_dw) = spin_factor_gradient(v, w);
    let k_d = params.k_d(f); // eq. (2a)
    let k_l = params.k_l(f); // eq. (2b)
    let speed = v.norm();
    let w_cross_v = w.cross(v);
    // The same expression as ball_dynamics::acceleration, eq. (1b).
    let acceleration = Vector3::new(0.0, 0.0, -params.g) - v * (k_d * speed) + w_cross_v * k_l;

    // dk_d/df and dk_l/df from eqs. (2a)-(2b).
    let pi = core::f64::consts::PI;
    let dkd_df = params.rho * pi * params.r * params.r * params.b_d / (2.0 * params.m);
    let dkl_df = params.rho * 4.0 * pi * params.r.powi(3) * params.b_l / params.m;
    let u = -v * (dkd_df * speed) + w_cross_v * dkl_df;

    let mut d_velocity = skew(w) * k_l + u * df_dv.transpose();
    if speed > 0.0 {
        d_velocity -= (Matrix3::identity() * speed + v * v.transpose() / speed) * k_d;
    }
    let d_spin = -skew(v) * k_l + u * df_dw.transpose();
    AccelerationJacobian {
        acceleration,
        d_velocity,
        d_spin,
    }
}

/// Number of state components of [`VelocitySensitivity`]: `p`, `v`, `∂p/∂v⁺`, `∂v/∂v⁺`.
pub const VELOCITY_SENSITIVITY_DIM: usize = 24;

/// The flight `(p, v)` together with its total sensitivity to the initial velocity `v⁺`,
/// when the spin itself depends on `v⁺` through `∂ω/∂v⁺` (module docs).
///
/// State layout (24 components): `p` (m), `v` (m/s), then `∂p/∂v⁺` (s) and `∂v/∂v⁺`
/// (dimensionless), each a 3×3 matrix stored column by column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocitySensitivity {
    /// Model parameters (assumed valid).
    pub params: Parameters,
    /// The spin during the flight, rad/s.
    pub spin: Vector3<f64>,
    /// `∂ω/∂v⁺`, rad/m (rad/s per m/s). Zero for a spin that does not depend on `v⁺`.
    pub spin_gradient: Matrix3<f64>,
}

impl VelocitySensitivity {
    /// The initial state: position `p` (m), velocity `v` (m/s), `∂p/∂v⁺ = 0`, `∂v/∂v⁺ = I`.
    pub fn initial_state(p: &Vector3<f64>, v: &Vector3<f64>) -> SVector<f64, 24> {
        let mut y = SVector::<f64, 24>::zeros();
        y.fixed_rows_mut::<3>(0).copy_from(p);
        y.fixed_rows_mut::<3>(3).copy_from(v);
        for j in 0..3 {
            y[15 + 3 * j + j] = 1.0;
        }
        y
    }

    /// `∂p/∂v⁺` (s) from a state vector.
    pub fn position_sensitivity(y: &SVector<f64, 24>) -> Matrix3<f64> {
        Matrix3::from_column_slice(&y.as_slice()[6..15])
    }

    /// `∂v/∂v⁺` (dimensionless) from a state vector.
    pub fn velocity_sensitivity(y: &SVector<f64, 24>) -> Matrix3<f64> {
        Matrix3::from_column_slice(&y.as_slice()[15..24])
    }
}

impl rk45::OdeSystem<24> for VelocitySensitivity {
    fn rhs(&self, _t: f64, y: &SVector<f64, 24>) -> SVector<f64, 24> {
        // Φ̇_v = ∂a/∂v Φ_v + ∂a/∂ω ∂ω/∂v⁺ (module docs), column by column without forming
        // the Jacobians: for a column s of Φ_v and m of ∂ω/∂v⁺,
        // ∂a/∂v s + ∂a/∂ω m = −k_d (‖v‖ s + v (v·s)/‖v‖) + k_l (ω × s − v × m)
        //                     + u (∂f/∂v·s + ∂f/∂ω·m).
        let params = &self.params;
        let v = Vector3::new(y[3], y[4], y[5]);
        let w = &self.spin;
        let (f, df_dv, df_dw) = spin_factor_gradient(&v, w);
        let k_d = params.k_d(f); // eq. (2a)
        let k_l = params.k_l(f); // eq. (2b)
        let speed = v.norm();
        let w_cross_v = w.cross(&v);
        // The same expression as ball_dynamics::acceleration, eq. (1b).
        let a = Vector3::new(0.0, 0.0, -params.g) - v * (k_d * speed) + w_cross_v * k_l;
        let pi = core::f64::consts::PI;
        let dkd_df = params.rho * pi * params.r * params.r * params.b_d / (2.0 * params.m);
        let dkl_df = params.rho * 4.0 * pi * params.r.powi(3) * params.b_l / params.m;
        let u = -v * (dkd_df * speed) + w_cross_v * dkl_df;
        let inv_speed = if speed > 0.0 { 1.0 / speed } else { 0.0 };

        let mut dy = SVector::<f64, 24>::zeros();
        dy.fixed_rows_mut::<3>(0).copy_from(&v); // eq. (1a)
        dy.fixed_rows_mut::<3>(3).copy_from(&a); // eq. (1b)
        dy.as_mut_slice()[6..15].copy_from_slice(&y.as_slice()[15..24]); // Φ̇_p = Φ_v
        for j in 0..3 {
            let c = 15 + 3 * j;
            let s = Vector3::new(y[c], y[c + 1], y[c + 2]);
            let m = self.spin_gradient.column(j).into_owned();
            let drag = (s * speed + v * (v.dot(&s) * inv_speed)) * k_d;
            let lift = (w.cross(&s) - v.cross(&m)) * k_l;
            let out = lift - drag + u * (df_dv.dot(&s) + df_dw.dot(&m));
            dy[c] = out.x;
            dy[c + 1] = out.y;
            dy[c + 2] = out.z;
        }
        dy
    }
}

/// Number of state components of [`StateSensitivity`]: `p`, `v` and the 6×6 transition
/// matrix.
pub const STATE_SENSITIVITY_DIM: usize = 42;

/// The flight `(p, v)` at a fixed spin together with its state-transition matrix
/// `Φ(t) = ∂(p, v)(t) / ∂(p, v)(t₀)`.
///
/// State layout (42 components): `p` (m), `v` (m/s), then `Φ` (6×6, column by column; its
/// blocks are dimensionless, s or 1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSensitivity {
    /// Model parameters (assumed valid).
    pub params: Parameters,
    /// The spin during the flight, rad/s.
    pub spin: Vector3<f64>,
}

impl StateSensitivity {
    /// The initial state: `x = (p, v)` and `Φ = I`.
    pub fn initial_state(x: &SVector<f64, 6>) -> SVector<f64, 42> {
        let mut y = SVector::<f64, 42>::zeros();
        y.fixed_rows_mut::<6>(0).copy_from(x);
        for j in 0..6 {
            y[6 + 6 * j + j] = 1.0;
        }
        y
    }

    /// The transition matrix `Φ` from a state vector.
    pub fn transition(y: &SVector<f64, 42>) -> nalgebra::Matrix6<f64> {
        nalgebra::Matrix6::from_column_slice(&y.as_slice()[6..42])
    }
}

impl rk45::OdeSystem<42> for StateSensitivity {
    fn rhs(&self, _t: f64, y: &SVector<f64, 42>) -> SVector<f64, 42> {
        let v = Vector3::new(y[3], y[4], y[5]);
        let jac = acceleration_jacobian(&self.params, &v, &self.spin);
        let mut dy = SVector::<f64, 42>::zeros();
        dy.fixed_rows_mut::<3>(0).copy_from(&v); // eq. (1a)
        dy.fixed_rows_mut::<3>(3).copy_from(&jac.acceleration); // eq. (1b)
        for j in 0..6 {
            let c = 6 + 6 * j;
            let phi_v = Vector3::new(y[c + 3], y[c + 4], y[c + 5]);
            let dphi_v = jac.d_velocity * phi_v;
            // Φ̇_p = Φ_v, Φ̇_v = ∂a/∂v Φ_v (the acceleration does not depend on p).
            dy[c] = phi_v.x;
            dy[c + 1] = phi_v.y;
            dy[c + 2] = phi_v.z;
            dy[c + 3] = dphi_v.x;
            dy[c + 4] = dphi_v.y;
            dy[c + 5] = dphi_v.z;
        }
        dy
    }
}
