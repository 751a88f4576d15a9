//! Cubic Hermite interpolation on the normalised interval `τ ∈ [0, 1]`: the solution of
//! `x⁽⁴⁾ = 0` with value and slope given at both ends (the paper's eq. (14b) with (16),
//! and the timing law of the closed-form geodesic and of the Euler baseline).

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// `x(τ) = h00 x0 + h10 m0 + h01 x1 + h11 m1` with the slopes `m` in units of `x` per unit
/// `τ`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Hermite<const D: usize> {
    x0: SVector<f64, D>,
    m0: SVector<f64, D>,
    x1: SVector<f64, D>,
    m1: SVector<f64, D>,
}

impl<const D: usize> Hermite<D> {
    pub(crate) fn new(
        x0: SVector<f64, D>,
        m0: SVector<f64, D>,
        x1: SVector<f64, D>,
        m1: SVector<f64, D>,
    ) -> Self {
        Self { x0, m0, x1, m1 }
    }

    pub(crate) fn value(&self, t: f64) -> SVector<f64, D> {
        let t2 = t * t;
        let t3 = t2 * t;
        self.x0 * (2.0 * t3 - 3.0 * t2 + 1.0)
            + self.m0 * (t3 - 2.0 * t2 + t)
            + self.x1 * (-2.0 * t3 + 3.0 * t2)
            + self.m1 * (t3 - t2)
    }

    pub(crate) fn d1(&self, t: f64) -> SVector<f64, D> {
        let t2 = t * t;
        self.x0 * (6.0 * t2 - 6.0 * t)
            + self.m0 * (3.0 * t2 - 4.0 * t + 1.0)
            + self.x1 * (-6.0 * t2 + 6.0 * t)
            + self.m1 * (3.0 * t2 - 2.0 * t)
    }

    /// The second derivative is affine: `A + B τ`; returns `(A, B)`.
    fn d2_coefficients(&self) -> (SVector<f64, D>, SVector<f64, D>) {
        let a = self.x0 * -6.0 + self.m0 * -4.0 + self.x1 * 6.0 + self.m1 * -2.0;
        let b = self.x0 * 12.0 + self.m0 * 6.0 + self.x1 * -12.0 + self.m1 * 6.0;
        (a, b)
    }

    pub(crate) fn d2(&self, t: f64) -> SVector<f64, D> {
        let (a, b) = self.d2_coefficients();
        a + b * t
    }

    pub(crate) fn d3(&self) -> SVector<f64, D> {
        self.d2_coefficients().1
    }

    /// `∫₀^τ |x''|² dτ'` in closed form: `|A|²τ + A·B τ² + |B|² τ³/3`.
    pub(crate) fn d2_energy_until(&self, t: f64) -> f64 {
        let (a, b) = self.d2_coefficients();
        a.norm_squared() * t + a.dot(&b) * t * t + b.norm_squared() * t * t * t / 3.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn boundary_values_derivatives_and_energy() {
        let h = Hermite::new(
            Vector2::new(1.0, -2.0),
            Vector2::new(0.5, 3.0),
            Vector2::new(-1.0, 4.0),
            Vector2::new(2.0, -1.0),
        );
        assert!((h.value(0.0) - Vector2::new(1.0, -2.0)).norm() < 1e-15);
        assert!((h.value(1.0) - Vector2::new(-1.0, 4.0)).norm() < 1e-14);
        assert!((h.d1(0.0) - Vector2::new(0.5, 3.0)).norm() < 1e-15);
        assert!((h.d1(1.0) - Vector2::new(2.0, -1.0)).norm() < 1e-14);
        // Derivatives against central differences (h = 1e-5: error ~h² x''' ≈ 1e-9).
        let (t, e) = (0.37, 1e-5);
        let fd1 = (h.value(t + e) - h.value(t - e)) / (2.0 * e);
        let fd2 = (h.d1(t + e) - h.d1(t - e)) / (2.0 * e);
        assert!((fd1 - h.d1(t)).norm() < 1e-8 && (fd2 - h.d2(t)).norm() < 1e-8);
        assert!(((h.d2(t + e) - h.d2(t - e)) / (2.0 * e) - h.d3()).norm() < 1e-8);
        // Energy against the 5-point Gauss-Legendre rule, exact for this quadratic.
        let q = crate::quadrature::gauss_legendre_5(0.0, t, |s| h.d2(s).norm_squared());
        assert!((q - h.d2_energy_until(t)).abs() < 1e-12 * q);
    }
}
