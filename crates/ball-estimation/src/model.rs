//! The flight model with its sensitivities: the full model (1a)-(3) of `ball-dynamics`
//! (or Liu's simplified model (6), a baseline) with the variational equations carried for
//! the initial state `(p, v, ω)` and, for identification, the model's parameters; and the
//! table bounce of parameters.md with its analytic Jacobian.

use ball_dynamics::Parameters;
use ball_dynamics::bounce::{BounceRegime, ROLLING_ALPHA, slip_velocity};
use nalgebra::{SMatrix, SVector, Vector3};

use crate::error::Error;

/// Number of state unknowns: position, velocity, spin (m, m/s, rad/s).
pub const NX: usize = 9;
/// Number of identifiable model quantities, in this order: `a_d`, `b_d`, `a_l`, `b_l`,
/// `e_t` (table restitution), `μ` (table friction), the table top's height (m).
pub const NP: usize = 7;
/// Columns of the full sensitivity: [`NX`] + [`NP`].
pub const NK: usize = NX + NP;
/// The names of the [`NP`] model quantities (as parameters.md and a scenario's
/// `"parameters"` key them; the height is the track frame's, not a scenario key).
pub const PARAMETER_NAMES: [&str; NP] = [
    "a_d",
    "b_d",
    "a_l",
    "b_l",
    "table_restitution",
    "table_friction",
    "table_height",
];

/// The flight model of a track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dynamics {
    /// The full model (1a)-(3) with the parameters' `a_d`, `b_d`, `a_l`, `b_l`.
    Full,
    /// Liu et al. (2012)'s simplified model (6): `v̇_x = −c_d |v_x| v_x`,
    /// `v̇_y = −c_d |v_y| v_y`, `v̇_z = −g`, with `c_d` = [`Parameters::liu_c_d`]; no lift.
    Liu,
}

/// The table in the track's frame: the top is the plane `z = height`; the ball bounces
/// where its centre reaches `height + r` over the footprint (the whole plane if `None`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Height of the table top, m.
    pub height: f64,
    /// Footprint `[x0, y0, x1, y1]`, m (x0 < x1, y0 < y1), or the whole plane.
    pub footprint: Option<[f64; 4]>,
}

impl Table {
    /// The whole plane `z = height`.
    pub fn plane(height: f64) -> Self {
        Self {
            height,
            footprint: None,
        }
    }

    fn covers(&self, x: f64, y: f64) -> bool {
        match self.footprint {
            None => true,
            Some([x0, y0, x1, y1]) => (x0..=x1).contains(&x) && (y0..=y1).contains(&y),
        }
    }
}

/// Default [`Model::spin_floor`], rad/s.
pub const DEFAULT_SPIN_FLOOR: f64 = 5.0;

/// Everything that flies a track: the ball's parameters, the dynamics, the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Ball, air and table-bounce parameters (parameters.md keys).
    pub params: Parameters,
    /// The spin scale ω_ε (rad/s, ≥ 0) of the estimator's spin-axis factor
    /// `f_ε = √((d² + ε²) / (d² + n + ε²))`, `ε = ω_ε √(v_x² + v_y²)` (module docs);
    /// 0 is eq. (3) exactly. Default [`DEFAULT_SPIN_FLOOR`].
    pub spin_floor: f64,
    /// Full or Liu.
    pub dynamics: Dynamics,
    /// The table.
    pub table: Table,
}

impl Model {
    /// The full model with `params` over the whole plane `z = table_height`.
    pub fn new(params: Parameters, table_height: f64) -> Self {
        Self {
            params,
            spin_floor: DEFAULT_SPIN_FLOOR,
            dynamics: Dynamics::Full,
            table: Table::plane(table_height),
        }
    }

    /// Checks the parameters and the table.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        if !(self.spin_floor.is_finite() && self.spin_floor >= 0.0) {
            return Err(Error::InvalidInput {
                name: "spin_floor",
                value: self.spin_floor,
                reason: "must be finite and >= 0",
            });
        }
        if !self.table.height.is_finite() {
            return Err(Error::InvalidInput {
                name: "table_height",
                value: self.table.height,
                reason: "must be finite",
            });
        }
        if let Some(f) = self.table.footprint {
            if let Some(&value) = f.iter().find(|c| !c.is_finite()) {
                return Err(Error::InvalidInput {
                    name: "table footprint",
                    value,
                    reason: "must be finite",
                });
            }
            if !(f[0] < f[2] && f[1] < f[3]) {
                return Err(Error::InvalidInput {
                    name: "table footprint x1 - x0 or y1 - y0",
                    value: (f[2] - f[0]).min(f[3] - f[1]),
                    reason: "must be > 0 (X0,Y0,X1,Y1 with X0 < X1, Y0 < Y1)",
                });
            }
        }
        Ok(())
    }

    /// Height of the ball's centre at contact, m.
    pub fn contact_height(&self) -> f64 {
        self.table.height + self.params.r
    }

    pub(crate) fn covers(&self, x: f64, y: f64) -> bool {
        self.table.covers(x, y)
    }

    /// The parameter vector in [`PARAMETER_NAMES`] order.
    pub fn parameter_vector(&self) -> SVector<f64, NP> {
        let p = &self.params;
        SVector::<f64, NP>::from([
            p.a_d,
            p.b_d,
            p.a_l,
            p.b_l,
            p.table_restitution,
            p.table_friction,
            self.table.height,
        ])
    }

    /// This model with the parameters of `theta` ([`PARAMETER_NAMES`] order).
    pub fn with_parameter_vector(&self, theta: &SVector<f64, NP>) -> Self {
        let mut m = *self;
        m.params.a_d = theta[0];
        m.params.b_d = theta[1];
        m.params.a_l = theta[2];
        m.params.b_l = theta[3];
        m.params.table_restitution = theta[4];
        m.params.table_friction = theta[5];
        m.table.height = theta[6];
        m
    }
}

/// The flight `(p, v)` with the sensitivities of `(p, v)` to `K` quantities (the first
/// [`NX`] the initial state, the next ones the model parameters), for a spin constant in
/// flight whose own sensitivity is `dspin`. State layout: `p`, `v`, then per column `j`
/// `(∂p/∂q_j, ∂v/∂q_j)` (`N = 6 + 6K`).
pub(crate) struct Sensitivity<const K: usize> {
    pub(crate) params: Parameters,
    pub(crate) spin_floor: f64,
    pub(crate) dynamics: Dynamics,
    pub(crate) spin: Vector3<f64>,
    pub(crate) dspin: SMatrix<f64, 3, K>,
}

impl<const K: usize> Sensitivity<K> {
    /// The acceleration and its Jacobians `∂a/∂v`, `∂a/∂ω`, and `∂a/∂θ` for the
    /// parameters `a_d, b_d, a_l, b_l` (columns 0..4; zero for the others).
    pub(crate) fn jacobians(
        &self,
        v: &Vector3<f64>,
    ) -> (
        Vector3<f64>,
        nalgebra::Matrix3<f64>,
        nalgebra::Matrix3<f64>,
        SMatrix<f64, 3, 4>,
    ) {
        let p = &self.params;
        match self.dynamics {
            Dynamics::Full => {
                let w = &self.spin;
                let (a, dv, dw, f) = acceleration_jacobian(p, self.spin_floor, v, w);
                let mut dth = SMatrix::<f64, 3, 4>::zeros();
                if K > NX {
                    let pi = core::f64::consts::PI;
                    let big_kd = p.rho * pi * p.r * p.r / (2.0 * p.m); // eq. (2a)
                    let big_kl = p.rho * 4.0 * pi * p.r.powi(3) / p.m; // eq. (2b)
                    let drag = -v * (big_kd * v.norm());
                    let lift = w.cross(v) * big_kl;
                    dth.set_column(0, &drag);
                    dth.set_column(1, &(drag * f));
                    dth.set_column(2, &lift);
                    dth.set_column(3, &(lift * f));
                }
                (a, dv, dw, dth)
            }
            Dynamics::Liu => {
                // eq. (6): v̇_x = −c_d |v_x| v_x, v̇_y = −c_d |v_y| v_y, v̇_z = −g.
                let c = p.liu_c_d();
                let a = Vector3::new(-c * v.x.abs() * v.x, -c * v.y.abs() * v.y, -p.g);
                let dv = nalgebra::Matrix3::from_diagonal(&Vector3::new(
                    -2.0 * c * v.x.abs(),
                    -2.0 * c * v.y.abs(),
                    0.0,
                ));
                (a, dv, nalgebra::Matrix3::zeros(), SMatrix::zeros())
            }
        }
    }
}

/// The estimator's spin-axis factor `f_ε = √((d² + ε²) / (d² + n + ε²))` and its
/// gradients `(f, ∂f/∂v, ∂f/∂ω)`, with eq. (3)'s `d = v_x ω_y − v_y ω_x`,
/// `n = (v_x² + v_y²) ω_z²` and `ε² = ω_ε² (v_x² + v_y²)`.
///
/// Why not eq. (3) itself: `f = |d| / √(d² + n)` depends on the spin's direction only, so
/// it is discontinuous at `ω = 0` (1 for topspin, 0 for sidespin, however small) and has
/// a kink at `d = 0`. A fit that estimates the spin then uses its direction as a drag
/// switch of `b_d / (a_d + b_d)` = 11 % (parameters.md) at no lift cost: on synthetic
/// tracks from the prior the iteration crawled along `d = 0` with `|ω| ≈ 3 rad/s` and
/// did not converge in 100 steps. `f_ε` equals `f` to `O(ω_ε² / ω_⊥²)` where the
/// topspin/backspin component `ω_⊥ = d / |v_h|` is ≫ ω_ε, is 1 (eq. 3's value at no
/// spin) at `ω = 0`, and is smooth. With `ω_ε` = 5 rad/s, pure sidespin of 100 rad/s
/// gets `f_ε = 0.05` instead of 0: 0.6 % of the drag with parameters.md's values.
pub fn spin_factor_gradient(
    floor: f64,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (f64, Vector3<f64>, Vector3<f64>) {
    let h2 = v.x * v.x + v.y * v.y;
    let d = v.x * w.y - v.y * w.x;
    let n = h2 * w.z * w.z;
    let e2 = floor * floor * h2;
    let a = d * d + e2;
    let b = a + n;
    if b.is_nan() || b <= 0.0 || n == 0.0 {
        // No sidespin or no horizontal speed: f = 1 on a neighbourhood's slice; ∂f/∂ω_z
        // = 0 at ω_z = 0 (n is quadratic in ω_z), ∂f/∂v = 0 (A = B).
        return (1.0, Vector3::zeros(), Vector3::zeros());
    }
    if a == 0.0 {
        // d = 0 with no floor: eq. (3)'s kink; the mean one-sided derivative, 0.
        return (0.0, Vector3::zeros(), Vector3::zeros());
    }
    let f = (a / b).sqrt();
    // ∂f = (A' B − A B') / (2 f B²), A' = 2 d d' + e2', B' = A' + n'.
    let dd_v = Vector3::new(w.y, -w.x, 0.0);
    let dd_w = Vector3::new(-v.y, v.x, 0.0);
    let de2_v = Vector3::new(v.x, v.y, 0.0) * (2.0 * floor * floor);
    let dn_v = Vector3::new(v.x, v.y, 0.0) * (2.0 * w.z * w.z);
    let dn_w = Vector3::new(0.0, 0.0, 2.0 * h2 * w.z);
    let da_v = dd_v * (2.0 * d) + de2_v;
    let da_w = dd_w * (2.0 * d);
    let c = 1.0 / (2.0 * f * b * b);
    let df_v = (da_v * b - (da_v + dn_v) * a) * c;
    let df_w = (da_w * b - (da_w + dn_w) * a) * c;
    (f, df_v, df_w)
}

fn skew(a: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The acceleration of eq. (1b) with [`spin_factor_gradient`]'s `f_ε`, and
/// `∂a/∂v = −k_d (‖v‖ I + v vᵀ/‖v‖) + k_l S(ω) + u ∂f/∂vᵀ`,
/// `∂a/∂ω = −k_l S(v) + u ∂f/∂ωᵀ`, `u = −K_d b_d ‖v‖ v + K_l b_l ω × v`
/// (as `aero_solve::variational` derives them for eq. (3)); also returns `f_ε`.
pub fn acceleration_jacobian(
    params: &Parameters,
    floor: f64,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (
    Vector3<f64>,
    nalgebra::Matrix3<f64>,
    nalgebra::Matrix3<f64>,
    f64,
) {
    let (f, df_v, df_w) = spin_factor_gradient(floor, v, w);
    let k_d = params.k_d(f); // eq. (2a)
    let k_l = params.k_l(f); // eq. (2b)
    let speed = v.norm();
    let wxv = w.cross(v);
    let a = Vector3::new(0.0, 0.0, -params.g) - v * (k_d * speed) + wxv * k_l; // eq. (1b)
    let pi = core::f64::consts::PI;
    let dkd_df = params.rho * pi * params.r * params.r * params.b_d / (2.0 * params.m);
    let dkl_df = params.rho * 4.0 * pi * params.r.powi(3) * params.b_l / params.m;
    let u = -v * (dkd_df * speed) + wxv * dkl_df;
    let mut dv = skew(w) * k_l + u * df_v.transpose();
    if speed > 0.0 {
        dv -= (nalgebra::Matrix3::identity() * speed + v * v.transpose() / speed) * k_d;
    }
    let dw = -skew(v) * k_l + u * df_w.transpose();
    (a, dv, dw, f)
}

macro_rules! impl_sensitivity {
    ($k:expr, $n:expr) => {
        impl rk45::OdeSystem<$n> for Sensitivity<$k> {
            fn rhs(&self, _t: f64, y: &SVector<f64, $n>) -> SVector<f64, $n> {
                let v = Vector3::new(y[3], y[4], y[5]);
                let (a, dv, dw, dth) = self.jacobians(&v);
                let mut dy = SVector::<f64, $n>::zeros();
                dy.fixed_rows_mut::<3>(0).copy_from(&v); // eq. (1a)
                dy.fixed_rows_mut::<3>(3).copy_from(&a); // eq. (1b)
                for j in 0..$k {
                    let c = 6 + 6 * j;
                    let sv = Vector3::new(y[c + 3], y[c + 4], y[c + 5]);
                    // Φ̇_p = Φ_v, Φ̇_v = ∂a/∂v Φ_v + ∂a/∂ω ∂ω/∂q + ∂a/∂q.
                    let mut out = dv * sv + dw * self.dspin.column(j);
                    if (NX..NX + 4).contains(&j) {
                        out += dth.column(j - NX);
                    }
                    dy[c] = sv.x;
                    dy[c + 1] = sv.y;
                    dy[c + 2] = sv.z;
                    dy[c + 3] = out.x;
                    dy[c + 4] = out.y;
                    dy[c + 5] = out.z;
                }
                dy
            }
        }
    };
}

/// Dimension of the fit's flight (state unknowns only).
pub(crate) const DIM_X: usize = 6 + 6 * NX;
/// Dimension of the identification's flight (state and parameters).
pub(crate) const DIM_K: usize = 6 + 6 * NK;
impl_sensitivity!(9, 60);
impl_sensitivity!(16, 102);

/// The table bounce of parameters.md (`ball_dynamics::bounce`) and its Jacobian: the
/// velocity and spin after it, the regime, and `∂(v⁺, ω⁺)/∂(v, ω, e_t, μ)` (6×8) on the
/// regime's branch (the map is continuous at the sliding/rolling switch; its derivative
/// jumps there, and the branch taken is the one-sided derivative).
///
/// With `v_s = (v_x − r ω_y, v_y + r ω_x)`, `s = |v_s|`, sliding
/// `α = μ (1 + e_t) |v_z| / s`: `∂α/∂v_s = −α v_s / s²`, `∂α/∂v_z = −μ (1 + e_t) / s`
/// (`v_z < 0`), `∂α/∂e_t = μ |v_z| / s`, `∂α/∂μ = (1 + e_t) |v_z| / s`; rolling `α = 2/5`.
pub(crate) fn bounce_jacobian(
    params: &Parameters,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, BounceRegime, SMatrix<f64, 6, 8>) {
    let r = params.r;
    let (e, mu) = (params.table_restitution, params.table_friction);
    let vs = slip_velocity(r, v, w);
    let s = vs.norm();
    // ∂v_s/∂q for q = (v_x, v_y, v_z, ω_x, ω_y, ω_z, e_t, μ).
    let mut dvs = SMatrix::<f64, 2, 8>::zeros();
    dvs[(0, 0)] = 1.0;
    dvs[(0, 4)] = -r;
    dvs[(1, 1)] = 1.0;
    dvs[(1, 3)] = r;
    let coulomb = if s > 0.0 {
        mu * (1.0 + e) * v.z.abs() / s
    } else {
        f64::INFINITY
    };
    let (alpha, regime, dalpha) = if coulomb < ROLLING_ALPHA {
        let mut da = -(vs.transpose() * dvs) * (coulomb / (s * s));
        da[2] += mu * (1.0 + e) * v.z.signum() / s; // ∂|v_z|/∂v_z = sign(v_z)
        da[6] += mu * v.z.abs() / s;
        da[7] += (1.0 + e) * v.z.abs() / s;
        (coulomb, BounceRegime::Sliding, da)
    } else {
        (
            ROLLING_ALPHA,
            BounceRegime::Rolling,
            SMatrix::<f64, 1, 8>::zeros(),
        )
    };
    let k = 3.0 * alpha / (2.0 * r);
    let v_after = Vector3::new(v.x - alpha * vs.x, v.y - alpha * vs.y, -e * v.z);
    let w_after = Vector3::new(w.x - k * vs.y, w.y + k * vs.x, w.z);
    let mut jac = SMatrix::<f64, 6, 8>::zeros();
    let unit = |i: usize| {
        let mut u = SMatrix::<f64, 1, 8>::zeros();
        u[i] = 1.0;
        u
    };
    let c = 3.0 / (2.0 * r);
    jac.set_row(0, &(unit(0) - dalpha * vs.x - dvs.row(0) * alpha));
    jac.set_row(1, &(unit(1) - dalpha * vs.y - dvs.row(1) * alpha));
    jac[(2, 2)] = -e;
    jac[(2, 6)] = -v.z;
    jac.set_row(3, &(unit(3) - (dalpha * vs.y + dvs.row(1) * alpha) * c));
    jac.set_row(4, &(unit(4) + (dalpha * vs.x + dvs.row(0) * alpha) * c));
    jac[(5, 5)] = 1.0;
    (v_after, w_after, regime, jac)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With no floor the Jacobians are `aero_solve::variational`'s for eq. (3) (away from
    /// its kink); with the floor, `f_ε`'s gradient matches central differences.
    #[test]
    fn jacobians_match_aero_solve_and_differences() {
        let p = Parameters::serra2016();
        let cases = [
            (Vector3::new(-5.0, 0.3, 1.0), Vector3::new(10.0, 60.0, 20.0)),
            (
                Vector3::new(4.0, -1.0, -2.0),
                Vector3::new(-30.0, -5.0, 80.0),
            ),
            (Vector3::new(3.0, 2.0, 0.5), Vector3::new(0.0, 40.0, 0.0)),
        ];
        for (v, w) in cases {
            let (a, dv, dw, _) = acceleration_jacobian(&p, 0.0, &v, &w);
            let r = aero_solve::variational::acceleration_jacobian(&p, &v, &w);
            assert!((a - r.acceleration).amax() < 1e-12);
            assert!((dv - r.d_velocity).amax() < 1e-10, "{dv} {}", r.d_velocity);
            assert!((dw - r.d_spin).amax() < 1e-10);
            let (_, gv, gw) = spin_factor_gradient(DEFAULT_SPIN_FLOOR, &v, &w);
            for k in 0..3 {
                let h = 1e-6;
                let mut e = Vector3::zeros();
                e[k] = h;
                let fv = (spin_factor_gradient(DEFAULT_SPIN_FLOOR, &(v + e), &w).0
                    - spin_factor_gradient(DEFAULT_SPIN_FLOOR, &(v - e), &w).0)
                    / (2.0 * h);
                let fw = (spin_factor_gradient(DEFAULT_SPIN_FLOOR, &v, &(w + e)).0
                    - spin_factor_gradient(DEFAULT_SPIN_FLOOR, &v, &(w - e)).0)
                    / (2.0 * h);
                assert!((fv - gv[k]).abs() < 1e-7 && (fw - gw[k]).abs() < 1e-7);
            }
        }
        // Continuous at ω = 0: f_ε → 1 from any direction.
        let v = Vector3::new(-5.0, 0.3, 1.0);
        for w in [Vector3::new(0.0, 0.0, 1e-6), Vector3::new(1e-6, 0.0, 0.0)] {
            assert!((spin_factor_gradient(DEFAULT_SPIN_FLOOR, &v, &w).0 - 1.0).abs() < 1e-12);
        }
    }
}
