//! Helpers shared by the integration tests.
#![allow(dead_code)]

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use se3_geodesic::{BoundaryState, Sample};

/// `shared/reference/NAME` as JSON, and a JSON 3-vector (the workspace's test helpers).
#[allow(unused_imports)] // Each test binary uses a different subset.
pub use test_support::{reference_json as reference, vec3};

pub fn mat3(v: &serde_json::Value) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[i][j].as_f64().unwrap())
}

/// `R_Y(θ) R_X(φ)`.
pub fn yx(theta: f64, phi: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), theta)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), phi)
}

/// Angle of `R1ᵀ R2` (rad), accurate near zero.
pub fn angle_between(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let qa = UnitQuaternion::from_rotation_matrix(a);
    let qb = UnitQuaternion::from_rotation_matrix(b);
    let d = qa.inverse() * qb;
    2.0 * d.imag().norm().atan2(d.w.abs())
}

pub fn at_rest(r: Rotation3<f64>) -> BoundaryState {
    BoundaryState::at_rest(Vector3::zeros(), r)
}

/// Largest orientation and rate differences over `n + 1` equispaced samples.
pub fn max_difference(
    a: impl Fn(f64) -> Sample,
    b: impl Fn(f64) -> Sample,
    t_a: f64,
    t_b: f64,
    n: usize,
) -> (f64, f64, f64) {
    let (mut dr, mut dw, mut dwd) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..=n {
        let t = t_a + (t_b - t_a) * i as f64 / n as f64;
        let (sa, sb) = (a(t), b(t));
        dr = dr.max(angle_between(&sa.orientation, &sb.orientation));
        dw = dw.max((sa.angular_velocity - sb.angular_velocity).amax());
        dwd = dwd.max((sa.angular_acceleration - sb.angular_acceleration).amax());
    }
    (dr, dw, dwd)
}
