//! The boundary states of a trajectory, their validation, and the optimal translation
//! between them.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::hermite::Hermite;

/// The paddle's state at one end of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryState {
    /// Position `p` (m, world frame).
    pub position: Vector3<f64>,
    /// Linear velocity `ṗ` (m/s, world frame).
    pub velocity: Vector3<f64>,
    /// Orientation `R` (body to world); must be orthonormal to `Options::orthonormality_tol`.
    pub orientation: Rotation3<f64>,
    /// Angular velocity `ω` (rad/s, body frame: `Ṙ = R S(ω)`, eq. (1d)).
    pub angular_velocity: Vector3<f64>,
}

impl BoundaryState {
    /// A state at rest (zero linear and angular velocity).
    pub fn at_rest(position: Vector3<f64>, orientation: Rotation3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            orientation,
            angular_velocity: Vector3::zeros(),
        }
    }
}

pub(crate) struct Validated {
    pub rotation: Rotation3<f64>,
    pub quaternion: UnitQuaternion<f64>,
}

pub(crate) fn validate_interval(t_a: f64, t_b: f64) -> Result<(), Error> {
    if !(t_a.is_finite() && t_b.is_finite() && t_b > t_a) {
        return Err(Error::EmptyInterval { t_a, t_b });
    }
    Ok(())
}

pub(crate) fn validate_state(
    s: &BoundaryState,
    is_start: bool,
    tol: f64,
) -> Result<Validated, Error> {
    let names: [&'static str; 5] = if is_start {
        [
            "start",
            "start.position",
            "start.velocity",
            "start.orientation",
            "start.angular_velocity",
        ]
    } else {
        [
            "end",
            "end.position",
            "end.velocity",
            "end.orientation",
            "end.angular_velocity",
        ]
    };
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(s.position.as_slice()) {
        return Err(Error::NonFinite { what: names[1] });
    }
    if !finite(s.velocity.as_slice()) {
        return Err(Error::NonFinite { what: names[2] });
    }
    let m = s.orientation.matrix();
    if !finite(m.as_slice()) {
        return Err(Error::NonFinite { what: names[3] });
    }
    if !finite(s.angular_velocity.as_slice()) {
        return Err(Error::NonFinite { what: names[4] });
    }
    let deviation = (m.transpose() * m - nalgebra::Matrix3::identity()).amax();
    let det = m.determinant();
    if !(deviation <= tol && det > 0.0) {
        return Err(Error::NotOrthonormal {
            which: names[0],
            deviation,
            tolerance: tol,
            det,
        });
    }
    // The nearest unit quaternion; the matrix is re-derived from it so that both agree.
    let quaternion = UnitQuaternion::new_normalize(
        UnitQuaternion::from_rotation_matrix(&s.orientation).into_inner(),
    );
    Ok(Validated {
        rotation: quaternion.to_rotation_matrix(),
        quaternion,
    })
}

/// The optimal translation, eq. (14b) with (16): the cubic Hermite polynomial, in
/// normalised time.
pub(crate) fn translation(start: &BoundaryState, end: &BoundaryState, d: f64) -> Hermite<3> {
    Hermite::new(
        start.position,
        start.velocity * d,
        end.position,
        end.velocity * d,
    )
}
