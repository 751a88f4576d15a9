//! The planner's request: what [`crate::plan()`] is asked, in the planner's own types (SI
//! units, the paper's world frame, times on the request's clock).
//!
//! The file formats that produce a request (the scenario file) live above the planner; this
//! module holds only the validated values and their bounds.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::Error;
use crate::arm::Arm;
pub use crate::impact::Objective;
use crate::impact::{ImpactSelection, PaddleLimits};
use crate::params::PlannerParameters;

/// Where the paddle is put at the impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub enum ContactModel {
    /// The paddle plane touches the ball at t_i: p_P^i = p_B^i − r n.
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "radius-aware"))]
    RadiusAware,
    /// The paper's: p_P^i = p_B^i (the ball meets the paddle before its centre reaches the
    /// planned point, by about r over the approach speed).
    #[cfg_attr(feature = "serde", serde(rename = "paper"))]
    Paper,
}

/// How the post-impact velocity is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "schemars", schemars(rename = "Method"))]
pub enum BackwardMethod {
    /// The paper's: least squares over the full aerodynamic model, eq. (8).
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "full"))]
    Full,
    /// Liu et al. (2012): the closed form of the simplified model (6) (the tables' row A).
    #[cfg_attr(feature = "serde", serde(rename = "liu"))]
    Liu,
}

/// Tolerance on ‖RᵀR − I‖_F within which an orientation is re-orthonormalised.
pub const ORIENTATION_TOLERANCE: f64 = 1e-3;

/// The largest track the planner accepts (measurements). Bounds the track fit's work.
pub const MAX_TRACK_LEN: usize = aero_solve::MAX_TRACK_LEN;

/// Re-orthonormalises a near-rotation, or says how far it is from one.
pub fn orientation_from_rows(
    rows: &[[f64; 3]; 3],
    field: &'static str,
) -> Result<Rotation3<f64>, Error> {
    let mut m = Matrix3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            let x = rows[i][j];
            if !x.is_finite() {
                return Err(Error::InvalidField {
                    field,
                    reason: format!("entry ({i}, {j}) is {x}, not a finite number"),
                });
            }
            m[(i, j)] = x;
        }
    }
    let dev = (m.transpose() * m - Matrix3::identity()).norm();
    let det = m.determinant();
    if !(dev <= ORIENTATION_TOLERANCE && det > 0.0) {
        return Err(Error::InvalidField {
            field,
            reason: format!(
                "not a rotation: |RᵀR − I| = {dev:.3e} (tolerance {ORIENTATION_TOLERANCE:e}), det = {det:.6}"
            ),
        });
    }
    // The nearest rotation in the Frobenius norm is the orthogonal polar factor; a few
    // Newton iterations X <- (X + X^-T) / 2 converge quadratically from within 1e-3.
    let mut x = m;
    for _ in 0..8 {
        let Some(inv) = x.try_inverse() else { break };
        x = 0.5 * (x + inv.transpose());
    }
    Ok(Rotation3::from_matrix_unchecked(x))
}

/// The incoming ball, validated.
#[derive(Debug, Clone, PartialEq)]
pub enum BallSource {
    /// Its state at t = 0.
    State(ball_dynamics::BallState),
    /// A track (time-ordered, at most [`MAX_TRACK_LEN`] points) and the known spin, or a
    /// prior for the spin to be estimated from the track.
    Track {
        /// The measurements.
        points: Vec<aero_solve::Measurement>,
        /// Spin, rad/s (unused when `spin_prior` is given).
        spin: Vector3<f64>,
        /// `Some`: the spin is estimated with the state from the track's positions, through
        /// its table bounces, under this prior ([`crate::estimate`]); `None`: `spin` is known.
        spin_prior: Option<ball_estimation::SpinPrior>,
        /// Measurement noise (position m, velocity m/s).
        sigmas: (f64, f64),
    },
}

/// The paddle's state, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleStart {
    /// Centre, m.
    pub position: Vector3<f64>,
    /// Orientation.
    pub orientation: Rotation3<f64>,
    /// Linear velocity, world frame, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity, body frame, rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl From<crate::stroke::PaddlePose> for PaddleStart {
    fn from(p: crate::stroke::PaddlePose) -> Self {
        Self {
            position: p.position,
            orientation: p.orientation,
            velocity: p.velocity,
            angular_velocity: p.angular_velocity,
        }
    }
}

impl PaddleStart {
    /// The paper's start (Sec. 6.3): at the origin, R_Y(π/2) R_X(0), at rest.
    pub fn paper() -> Self {
        Self {
            position: Vector3::zeros(),
            orientation: Rotation3::from_axis_angle(
                &Vector3::y_axis(),
                core::f64::consts::FRAC_PI_2,
            ),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

/// A validated request: everything the planner needs, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// The incoming ball.
    pub ball: BallSource,
    /// Impact time t_i, s.
    pub impact_time: f64,
    /// Target ball-centre position, m.
    pub target: Vector3<f64>,
    /// Flight time after the impact, s.
    pub flight_time: f64,
    /// Wanted post-impact spin (y, z), rad/s.
    pub spin_after_yz: (f64, f64),
    /// The paddle at t = 0.
    pub paddle: PaddleStart,
    /// Contact model.
    pub contact: ContactModel,
    /// Backward method.
    pub method: BackwardMethod,
    /// Parameters.
    pub params: PlannerParameters,
    /// How the impact is chosen: at [`PlanRequest::impact_time`] ([`ImpactSelection::Time`],
    /// the paper's), or on the ball's predicted path. With the path selections
    /// `impact_time` is unused (0) and the plan's `impact.time` is the chosen time.
    pub impact: ImpactSelection,
    /// Limits of the paddle's motion (default: none).
    pub limits: PaddleLimits,
    /// The arm the paddle is mounted on (default: none, a free-flying paddle). With an arm
    /// the stroke is planned in joint space ([`crate::arm`]) and `paddle` must be the
    /// forward kinematics of the arm's start state ([`Arm::paddle_start`]).
    pub robot: Option<Arm>,
}
