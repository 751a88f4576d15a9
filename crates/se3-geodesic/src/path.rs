//! Stored rotational paths in normalised time `τ ∈ [0, 1]`, each evaluating the
//! orientation, `Ω = T ω`, `W = T² ω̇` and the normalised energy `∫₀^τ |W|² dτ'`
//! (the physical cost is that divided by `T³`).

use nalgebra::{Quaternion, UnitQuaternion, Vector1, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::hermite::Hermite;
use crate::so3::exp_q;
use crate::storage::FixedVec;

/// Largest number of Chebyshev nodes of a stored path (polynomial degree 64).
pub const MAX_NODES: usize = 65;

/// Smallest number of nodes accepted for `Options::max_nodes`.
pub(crate) const MIN_NODES: usize = 9;
/// Polynomial degrees tried, in order, by the collocation.
pub(crate) const DEGREES: [usize; 5] = [16, 24, 32, 48, 64];
/// Polynomial degrees tried, in order, by the resampling of the shooting solution: from 8,
/// since the resampling only evaluates the dense output (a degree that fails costs its
/// 2n + 1 evaluations, ≈ 2 µs at n = 8), and every later evaluation of the stored path
/// costs O(n). The Sec. 6.1 replans over 0.05-0.45 s (`benches/replan.rs` of the planner)
/// need 12 (from 0.05 s and 0.25 s) and 8 (from 0.45 s), where 16 was the first tried.
pub(crate) const RESAMPLE_DEGREES: [usize; 7] = [8, 12, 16, 24, 32, 48, 64];
/// Stored per node: `τ`, `q` (nalgebra order `i, j, k, w`), `Ω`, `W`, energy `∫₀^τ |W|²`.
pub(crate) const STORED: usize = 12;

/// `τ_j = (1 − cos(jπ/N))/2 = sin²(jπ/(2N))`, the Chebyshev–Lobatto points on `[0, 1]`
/// (the sine form is free of cancellation near `τ = 0`).
pub(crate) fn chebyshev_tau(n: usize, j: usize) -> f64 {
    if j == n {
        return 1.0;
    }
    let s = (j as f64 * core::f64::consts::PI / (2 * n) as f64).sin();
    s * s
}

/// A rotational path stored as its values at the `N + 1` Chebyshev–Lobatto nodes of
/// `[0, 1]`, evaluated anywhere by the barycentric formula (weights `(−1)^j`, halved at the
/// ends; Berrut & Trefethen, SIAM Review 46 (2004), eq. (5.3)). Both the collocation
/// solution and the resampled shooting solution are stored this way.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct ChebyshevPath {
    nodes: FixedVec<[f64; STORED], MAX_NODES>,
}

impl ChebyshevPath {
    pub(crate) fn new() -> Self {
        Self {
            nodes: FixedVec::new(),
        }
    }

    pub(crate) fn clear(&mut self) {
        self.nodes.clear();
    }

    pub(crate) fn push(&mut self, v: [f64; STORED]) -> Result<(), Error> {
        self.nodes.push(v).map_err(|()| Error::CapacityExceeded {
            what: "Chebyshev nodes",
            capacity: MAX_NODES,
        })
    }

    pub(crate) fn node(&self, j: usize) -> &[f64; STORED] {
        &self.nodes.as_slice()[j]
    }

    pub(crate) fn interpolate(&self, tau: f64) -> [f64; STORED] {
        let nodes = self.nodes.as_slice();
        let n = nodes.len() - 1;
        let mut num = [0.0; STORED];
        let mut den = 0.0;
        for (j, v) in nodes.iter().enumerate() {
            let d = tau - v[0];
            if d == 0.0 {
                return *v;
            }
            let mut w = if j % 2 == 0 { 1.0 } else { -1.0 };
            if j == 0 || j == n {
                w *= 0.5;
            }
            let w = w / d;
            den += w;
            for k in 1..STORED {
                num[k] += w * v[k];
            }
        }
        for x in num.iter_mut().skip(1) {
            *x /= den;
        }
        num[0] = tau;
        num
    }

    fn eval(&self, tau: f64) -> (UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>) {
        let v = self.interpolate(tau);
        let q = UnitQuaternion::new_normalize(Quaternion::new(v[4], v[1], v[2], v[3]));
        (
            q,
            Vector3::new(v[5], v[6], v[7]),
            Vector3::new(v[8], v[9], v[10]),
        )
    }

    fn energy_until(&self, tau: f64) -> f64 {
        self.interpolate(tau)[11]
    }

    pub(crate) fn len(&self) -> usize {
        self.nodes.len()
    }

    /// `C = W'(0) + Ω(0) × W(0)`, the first integral of (14a) in normalised time, from the
    /// interpolant's derivative at the first node: `p'(τ₀) = Σ_{j≠0} (w_j / w₀)
    /// (f_j − f₀) / (τ₀ − τ_j)` (the barycentric differentiation matrix; Berrut &
    /// Trefethen, SIAM Review 46 (2004), eq. (9.4)).
    fn first_integral(&self) -> Vector3<f64> {
        let nodes = self.nodes.as_slice();
        let n = nodes.len() - 1;
        let f0 = &nodes[0];
        let mut dw = Vector3::zeros();
        for (j, v) in nodes.iter().enumerate().skip(1) {
            // w_j / w_0 with w_0 = 1/2 and w_j = (−1)^j (halved at j = n).
            let mut ratio = if j % 2 == 0 { 2.0 } else { -2.0 };
            if j == n {
                ratio *= 0.5;
            }
            let scale = ratio / (f0[0] - v[0]);
            for k in 0..3 {
                dw[k] += scale * (v[8 + k] - f0[8 + k]);
            }
        }
        let om = Vector3::new(f0[5], f0[6], f0[7]);
        let w = Vector3::new(f0[8], f0[9], f0[10]);
        dw + om.cross(&w)
    }
}

/// The closed form: `R(τ) = R_a Exp(s(τ) u)` with `s` the cubic meeting
/// `s(0) = 0, s(1) = φ, s'(0) = σ_a, s'(1) = σ_b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct GeodesicPath {
    pub q_a: UnitQuaternion<f64>,
    /// Unit axis (body frame of `R_a`).
    pub axis: Vector3<f64>,
    pub timing: Hermite<1>,
}

impl GeodesicPath {
    pub(crate) fn new(
        q_a: UnitQuaternion<f64>,
        axis: Vector3<f64>,
        angle: f64,
        sigma_a: f64,
        sigma_b: f64,
    ) -> Self {
        Self {
            q_a,
            axis,
            timing: Hermite::new(
                Vector1::new(0.0),
                Vector1::new(sigma_a),
                Vector1::new(angle),
                Vector1::new(sigma_b),
            ),
        }
    }

    fn eval(&self, tau: f64) -> (UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>) {
        let s = self.timing.value(tau).x;
        (
            self.q_a * exp_q(&(self.axis * s)),
            self.axis * self.timing.d1(tau).x,
            self.axis * self.timing.d2(tau).x,
        )
    }
}

/// One of the three representations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[allow(
    clippy::large_enum_variant,
    reason = "fixed-capacity storage without heap allocation is the point"
)]
pub(crate) enum RotationPath {
    Geodesic(GeodesicPath),
    Chebyshev(ChebyshevPath),
}

impl RotationPath {
    /// Orientation, `Ω`, `W` at `τ ∈ [0, 1]`.
    pub(crate) fn eval(&self, tau: f64) -> (UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>) {
        match self {
            Self::Geodesic(g) => g.eval(tau),
            Self::Chebyshev(c) => c.eval(tau),
        }
    }

    /// `C = T³ c`, the constant of the first integral `Ω'' + Ω × Ω' = C` of (14a): on the
    /// geodesic `s‴ u` (the timing is cubic, `Ω ∥ Ω'`); on a Chebyshev path from the
    /// interpolant's derivative at `τ = 0`.
    pub(crate) fn first_integral(&self) -> Vector3<f64> {
        match self {
            Self::Geodesic(g) => g.axis * g.timing.d3().x,
            Self::Chebyshev(c) => c.first_integral(),
        }
    }

    /// `∫₀^τ |W|² dτ'`.
    pub(crate) fn energy_until(&self, tau: f64) -> f64 {
        match self {
            Self::Geodesic(g) => g.timing.d2_energy_until(tau),
            Self::Chebyshev(c) => c.energy_until(tau),
        }
    }
}
