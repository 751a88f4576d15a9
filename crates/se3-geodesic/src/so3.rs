//! SO(3) helpers: the hat map, the exponential and logarithm through unit quaternions, and
//! the right Jacobian of the exponential and its inverse.
//!
//! Conventions: a rotation `R` maps body to world coordinates; a right perturbation is
//! `R Exp(η)` with `η` in the body frame; `Exp(θ + δ) ≈ Exp(θ) Exp(J_r(θ) δ)`, so a curve
//! `R(t) = R₀ Exp(θ(t))` has body angular velocity `ω = J_r(θ) θ̇` (the paper's eq. (1d),
//! `Ṙ = R S(ω)`). Formulas: Chirikjian, *Stochastic Models, Information Theory, and Lie
//! Groups*, vol. 2, Sec. 10.2; Solà, Deray & Atchuthan, "A micro Lie theory for state
//! estimation in robotics" (2018), eqs. (143)-(146).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};

/// The skew-symmetric matrix `S(v)` with `S(v) w = v × w` (the paper's `S(·)`).
pub(crate) fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Below this angle (rad) the Jacobian coefficients are evaluated by their Taylor series:
/// at 0.25 rad the first omitted term is below 2e-16 relative, while the closed forms
/// lose about two digits to cancellation there (θ − sin θ ≈ θ³/6).
pub(crate) const SERIES_ANGLE: f64 = 0.25;

/// `Exp(θ)` as a unit quaternion (exact for every angle; no small-angle branch needed
/// because `sin(φ/2)/φ` is evaluated without cancellation).
pub(crate) fn exp_q(theta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let phi = theta.norm();
    let half = 0.5 * phi;
    // sin(φ/2)/φ, with its series below 1e-4 rad (next term φ⁴/3840 < 3e-20).
    let s = if phi < 1e-4 {
        0.5 - phi * phi / 48.0
    } else {
        half.sin() / phi
    };
    UnitQuaternion::new_unchecked(Quaternion::new(
        half.cos(),
        s * theta.x,
        s * theta.y,
        s * theta.z,
    ))
}

/// `Log(q)` in `[0, π]·axis` (the shorter of `±q`), accurate to a few ulp for small angles
/// (through `atan2`, not `acos` of the trace).
pub(crate) fn log_q(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (mut w, mut v) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let n = v.norm();
    // 2 atan2(n, w) / n; below 1e-8 its series 2/w (1 - n²/(3w²)) is exact to rounding.
    let f = if n < 1e-8 {
        2.0 / w * (1.0 - n * n / (3.0 * w * w))
    } else {
        2.0 * n.atan2(w) / n
    };
    v * f
}

/// The right Jacobian `J_r(θ) = I − a S(θ) + b S(θ)²`, `a = (1 − cos φ)/φ²`,
/// `b = (φ − sin φ)/φ³`.
pub(crate) fn right_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let p2 = theta.norm_squared();
    let phi = p2.sqrt();
    // a = ½ (sin(φ/2)/(φ/2))², free of cancellation.
    let a = if phi < 1e-4 {
        0.5 - p2 / 24.0
    } else {
        let x = (0.5 * phi).sin() / (0.5 * phi);
        0.5 * x * x
    };
    let b = if phi < SERIES_ANGLE {
        // Σ (−1)^k φ^{2k}/(2k+3)!
        1.0 / 6.0 - p2 / 120.0 + p2 * p2 / 5040.0 - p2 * p2 * p2 / 362_880.0
            + p2 * p2 * p2 * p2 / 39_916_800.0
    } else {
        (phi - phi.sin()) / (p2 * phi)
    };
    let s = hat(theta);
    Matrix3::identity() - s * a + s * s * b
}

/// The coefficient `c(φ) = 1/φ² − (1 + cos φ)/(2 φ sin φ)` of `S(θ)²` in `J_r⁻¹`.
fn inv_jacobian_coefficient(p2: f64) -> f64 {
    if p2 < SERIES_ANGLE * SERIES_ANGLE {
        // From cot x = 1/x − x/3 − x³/45 − 2x⁵/945 − x⁷/4725 − 2x⁹/93555 at x = φ/2; in
        // Horner form with the reciprocals folded at compile time (no division).
        1.0 / 12.0
            + p2 * (1.0 / 720.0
                + p2 * (1.0 / 30_240.0 + p2 * (1.0 / 1_209_600.0 + p2 * (1.0 / 47_900_160.0))))
    } else {
        let phi = p2.sqrt();
        1.0 / p2 - (1.0 + phi.cos()) / (2.0 * phi * phi.sin())
    }
}

/// `J_r(θ)⁻¹ = I + ½ S(θ) + c(φ) S(θ)²` (valid for φ < 2π).
pub(crate) fn right_jacobian_inv(theta: &Vector3<f64>) -> Matrix3<f64> {
    let c = inv_jacobian_coefficient(theta.norm_squared());
    let s = hat(theta);
    Matrix3::identity() + s * 0.5 + s * s * c
}

/// `J_r(θ)⁻¹ v` without forming the matrix: `v + ½ θ×v + c θ×(θ×v)`.
pub(crate) fn right_jacobian_inv_mul(theta: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let c = inv_jacobian_coefficient(theta.norm_squared());
    let tv = theta.cross(v);
    v + tv * 0.5 + theta.cross(&tv) * c
}

/// The quaternion stored in a state vector (nalgebra's coordinate order `[i, j, k, w]`).
pub(crate) fn quat_from_coords(c: Vector4<f64>) -> Quaternion<f64> {
    Quaternion::from_vector(c)
}

/// `q ⊗ (0, v)`.
pub(crate) fn quat_mul_pure(q: &Quaternion<f64>, v: &Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::from_imag(*v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn vectors() -> impl Iterator<Item = Vector3<f64>> {
        let dirs = [
            Vector3::new(0.3, -0.7, 0.5),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-0.2, 0.1, 0.9),
        ];
        let mags = [
            0.0, 1e-12, 1e-7, 1e-4, 0.01, 0.2, 0.2499, 0.2501, 0.7, 1.5, 2.5, 3.1,
        ];
        dirs.into_iter()
            .flat_map(move |d| mags.into_iter().map(move |m| d.normalize() * m))
    }

    #[test]
    fn exp_log_round_trip_and_matches_nalgebra() {
        for v in vectors() {
            let q = exp_q(&v);
            assert!((q.norm() - 1.0).abs() < 4.0 * f64::EPSILON);
            let back = log_q(&q);
            // Log is Lipschitz-1 near these angles: a few ulp of the largest entry.
            assert!((back - v).norm() <= 8.0 * f64::EPSILON * v.norm().max(1.0));
            let r = Rotation3::new(v);
            let diff = (q.to_rotation_matrix().matrix() - r.matrix()).norm();
            assert!(diff < 1e-15, "{diff}");
        }
    }

    #[test]
    fn jacobians_are_inverse_and_match_finite_differences() {
        for v in vectors() {
            let j = right_jacobian(&v);
            let ji = right_jacobian_inv(&v);
            let err = (j * ji - Matrix3::identity()).norm();
            assert!(err < 1e-14, "|J Jinv - I| = {err} at {v:?}");
            let w = Vector3::new(0.4, 0.3, -0.8);
            assert!((ji * w - right_jacobian_inv_mul(&v, &w)).norm() < 1e-15);
            // Exp(v + h e_i) ≈ Exp(v) Exp(h J_r e_i): central differences, h = 1e-6,
            // truncation O(h²) ≈ 1e-12, rounding ε/h ≈ 2e-10.
            let h = 1e-6;
            for i in 0..3 {
                let mut e = Vector3::zeros();
                e[i] = h;
                let qp = exp_q(&(v + e));
                let qm = exp_q(&(v - e));
                let d = (log_q(&(exp_q(&v).inverse() * qp)) - log_q(&(exp_q(&v).inverse() * qm)))
                    / (2.0 * h);
                let col = j.column(i).into_owned();
                assert!(
                    (d - col).norm() < 1e-9,
                    "column {i} at {v:?}: {d:?} vs {col:?}"
                );
            }
        }
    }
}
