//! Liu et al. (2012)'s simplified flight model, eq. (6) of the seed paper, in closed form.
//!
//! ```text
//! v̇_x = −c_d |v_x| v_x,   v̇_y = −c_d |v_y| v_y,   v̇_z = −g          (6a)-(6c)
//! ```
//!
//! Each horizontal component separates: with `s = sign(v₀)`,
//! `v(t) = v₀ / (1 + c_d |v₀| t)` and `x(t) = x₀ + s ln(1 + c_d |v₀| t) / c_d`, valid while
//! `1 + c_d |v₀| t > 0` (always forward in time); the vertical one is a parabola. The inverse
//! (the velocity that carries the ball from `p` to `q` in time `T > 0`) follows by solving
//! each component for `v₀`: `|v₀| = (exp(c_d |Δx|) − 1) / (c_d T)` with the sign of `Δx`,
//! and `v_z = (Δz + g T² / 2) / T`. This is the seed paper's initial guess and its baseline
//! "A" (Liu's planner).

use nalgebra::{SVector, Vector3};

use crate::error::{Error, check_finite};

/// The constants of model (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiuModel {
    /// Drag parameter c_d, 1/m (≥ 0). [`crate::Parameters::liu_c_d`] gives the paper's.
    pub c_d: f64,
    /// Gravity g, m/s² (along −z).
    pub g: f64,
}

impl LiuModel {
    /// The model for a parameter set: `c_d` from [`crate::Parameters::liu_c_d`].
    pub fn from_parameters(p: &crate::Parameters) -> Result<Self, Error> {
        p.validate()?;
        Ok(Self {
            c_d: p.liu_c_d(),
            g: p.g,
        })
    }

    fn validate(&self) -> Result<(), Error> {
        if !(self.c_d.is_finite() && self.c_d >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "c_d",
                value: self.c_d,
                reason: "must be finite and >= 0",
            });
        }
        if !(self.g.is_finite() && self.g >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "g",
                value: self.g,
                reason: "must be finite and >= 0",
            });
        }
        Ok(())
    }

    /// Position (m) and velocity (m/s) after time `t` (s, either sign) from `(p, v)`.
    pub fn flight(
        &self,
        p: &Vector3<f64>,
        v: &Vector3<f64>,
        t: f64,
    ) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
        self.validate()?;
        check_finite(p, "position")?;
        check_finite(v, "velocity")?;
        if !t.is_finite() {
            return Err(Error::NonFinite { what: "time" });
        }
        let mut pos = *p;
        let mut vel = *v;
        for i in 0..2 {
            let (x, u) = self.horizontal(p[i], v[i], t)?;
            pos[i] = x;
            vel[i] = u;
        }
        // eq. (6c): free fall.
        pos.z = p.z + v.z * t - 0.5 * self.g * t * t;
        vel.z = v.z - self.g * t;
        check_finite(&pos, "Liu flight position (overflow)")?;
        check_finite(&vel, "Liu flight velocity (overflow)")?;
        Ok((pos, vel))
    }

    // eqs. (6a)-(6b): one horizontal component.
    fn horizontal(&self, x0: f64, v0: f64, t: f64) -> Result<(f64, f64), Error> {
        let c = self.c_d;
        if c == 0.0 || v0 == 0.0 {
            return Ok((x0 + v0 * t, v0));
        }
        // q = 1 + a; ln(q) is taken as ln_1p(a), exact to an ulp also for short flights and
        // slow components, where 1 + a would round a away.
        let a = c * v0.abs() * t;
        if a.is_nan() || a <= -1.0 {
            return Err(Error::LiuSingular {
                reason: "backward in time, the quadratic drag's speed diverges before t",
            });
        }
        Ok((x0 + v0.signum() * a.ln_1p() / c, v0 / (1.0 + a)))
    }

    /// The velocity (m/s) that carries the ball from `p` to `q` in time `t` > 0 (s) under
    /// model (6).
    pub fn inverse(
        &self,
        p: &Vector3<f64>,
        q: &Vector3<f64>,
        t: f64,
    ) -> Result<Vector3<f64>, Error> {
        self.validate()?;
        check_finite(p, "start position")?;
        check_finite(q, "end position")?;
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::InvalidTime {
                name: "flight time",
                value: t,
                reason: "must be finite and > 0",
            });
        }
        let d = q - p;
        let mut v = Vector3::zeros();
        for i in 0..2 {
            v[i] = if self.c_d == 0.0 {
                d[i] / t
            } else {
                // Inverts x(T) = x0 + s ln(1 + c |v0| T) / c.
                d[i].signum() * (self.c_d * d[i].abs()).exp_m1() / (self.c_d * t)
            };
        }
        v.z = (d.z + 0.5 * self.g * t * t) / t;
        check_finite(&v, "Liu inverse velocity (overflow)")?;
        Ok(v)
    }
}

impl rk45::OdeSystem<6> for LiuModel {
    fn rhs(&self, _t: f64, y: &SVector<f64, 6>) -> SVector<f64, 6> {
        let c = self.c_d;
        SVector::<f64, 6>::from([
            y[3],
            y[4],
            y[5],
            -c * y[3].abs() * y[3], // (6a)
            -c * y[4].abs() * y[4], // (6b)
            -self.g,                // (6c)
        ])
    }
}
