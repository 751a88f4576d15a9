//! The planner's request: what [`crate::plan()`] is asked, in the planner's own types (SI
//! units, the paper's world frame, times on the request's clock).
//!
//! The file formats that produce a request (the scenario file) live above the planner; this
//! module holds the values and their one check: [`PlanRequest::new`], the only way to a
//! [`PlanRequest`], whose fields are private.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::Error;
use crate::arm::Arm;
use crate::estimate::{MIN_SPIN_POINTS, MIN_SPIN_SPAN};
pub use crate::impact::Objective;
use crate::impact::{ImpactSelection, PaddleLimits};
use crate::limits::{HORIZON, MAX_DISTANCE, MAX_SPEED, MAX_SPIN};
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

/// The measurement noise of a track: the σ of its positions and of its velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSigmas {
    /// Position σ, m.
    pub position: f64,
    /// Velocity σ, m/s.
    pub velocity: f64,
}

/// The wanted post-impact spin's y and z components (world frame), rad/s; its x component
/// follows from the rebound (eq. (9b)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpinAfter {
    /// ω_y, rad/s.
    pub y: f64,
    /// ω_z, rad/s.
    pub z: f64,
}

/// The incoming ball (checked by [`PlanRequest::new`] and [`PlanRequest::with_ball`]).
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
        /// Measurement noise.
        sigmas: TrackSigmas,
    },
}

/// The paddle's state (checked by [`PlanRequest::new`] and [`PlanRequest::with_paddle`]).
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

/// The parts of a [`PlanRequest`], unchecked: what [`PlanRequest::new`] is given.
///
/// Every error of the check names the field by its path in the scenario file (e.g.
/// `target.flight_time`), since the scenario is this structure written as text.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequestParts {
    /// The incoming ball.
    pub ball: BallSource,
    /// How the impact is chosen: at `impact_time` ([`ImpactSelection::Time`], the paper's),
    /// or on the ball's predicted path.
    pub impact: ImpactSelection,
    /// Impact time t_i, s (with [`ImpactSelection::Time`]; unused, 0, with the others: the
    /// plan's `impact.time` is the chosen time).
    pub impact_time: f64,
    /// Target ball-centre position, m.
    pub target: Vector3<f64>,
    /// Flight time after the impact, s, in (0, [`crate::limits::HORIZON`]].
    pub flight_time: f64,
    /// Wanted post-impact spin (y, z), rad/s.
    pub spin_after: SpinAfter,
    /// The paddle at t = 0; `None`: the paper's start ([`PaddleStart::paper`]), or with a
    /// robot the forward kinematics of its start state (a paddle given with a robot is an
    /// error).
    pub paddle: Option<PaddleStart>,
    /// Contact model.
    pub contact: ContactModel,
    /// Backward method.
    pub method: BackwardMethod,
    /// Parameters.
    pub params: PlannerParameters,
    /// Limits of the paddle's motion.
    pub limits: PaddleLimits,
    /// The arm the paddle is mounted on (`None`: a free-flying paddle).
    pub robot: Option<Arm>,
}

impl PlanRequestParts {
    /// The defaults around `ball` and an impact selection: the target `target` after
    /// `flight_time`, wanted spin (0, 0), the paper's paddle start, radius-aware contact,
    /// the full backward method, the `serra2016` parameters, no paddle limits, no robot.
    pub fn new(
        ball: BallSource,
        impact: ImpactSelection,
        impact_time: f64,
        target: Vector3<f64>,
        flight_time: f64,
    ) -> Self {
        Self {
            ball,
            impact,
            impact_time,
            target,
            flight_time,
            spin_after: SpinAfter::default(),
            paddle: None,
            contact: ContactModel::default(),
            method: BackwardMethod::default(),
            params: PlannerParameters::serra2016(),
            limits: PaddleLimits::unlimited(),
            robot: None,
        }
    }
}

/// A checked request: everything the planner needs, every value finite and within its
/// bound. Built only by [`PlanRequest::new`] (and changed only by the checked `with_*`
/// methods), so the planner's stages trust its values.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    pub(crate) ball: BallSource,
    pub(crate) impact_time: f64,
    pub(crate) target: Vector3<f64>,
    pub(crate) flight_time: f64,
    pub(crate) spin_after: SpinAfter,
    pub(crate) paddle: PaddleStart,
    pub(crate) contact: ContactModel,
    pub(crate) method: BackwardMethod,
    pub(crate) params: PlannerParameters,
    pub(crate) impact: ImpactSelection,
    pub(crate) limits: PaddleLimits,
    pub(crate) robot: Option<Arm>,
}

fn invalid(field: &'static str, reason: String) -> Error {
    Error::InvalidField { field, reason }
}

/// `x`, if finite.
pub(crate) fn finite(x: f64, field: &'static str) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(field, format!("{x} is not a finite number")))
    }
}

fn finite3(v: &Vector3<f64>, field: &'static str) -> Result<(), Error> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(
                field,
                format!("component {i} is {x}, not a finite number"),
            ));
        }
    }
    Ok(())
}

/// A finite vector whose norm is at most `max` (unit `unit`): a physical input within its
/// documented bound ([`crate::limits`]).
fn bounded3(v: &Vector3<f64>, field: &'static str, max: f64, unit: &str) -> Result<(), Error> {
    finite3(v, field)?;
    let norm = v.norm();
    if norm > max {
        return Err(invalid(
            field,
            format!(
                "its magnitude {norm:.6e} {unit} exceeds the accepted {max} {unit} by {:.6e} {unit}",
                norm - max
            ),
        ));
    }
    Ok(())
}

/// The ball's own checks.
fn check_ball(ball: &BallSource) -> Result<(), Error> {
    match ball {
        BallSource::State(s) => {
            bounded3(&s.position, "ball.position", MAX_DISTANCE, "m")?;
            bounded3(&s.velocity, "ball.velocity", MAX_SPEED, "m/s")?;
            bounded3(&s.spin, "ball.spin", MAX_SPIN, "rad/s")?;
        }
        BallSource::Track {
            points,
            spin,
            spin_prior,
            sigmas,
        } => {
            if let Some(prior) = spin_prior {
                bounded3(&prior.mean, "ball.spin_prior.mean", MAX_SPIN, "rad/s")?;
                let s = prior.sigma;
                if !(s.is_finite() && s > 0.0 && s <= MAX_SPIN) {
                    return Err(invalid(
                        "ball.spin_prior.sigma",
                        format!("{s} rad/s must be finite, > 0 and <= {MAX_SPIN}"),
                    ));
                }
            }
            bounded3(spin, "ball.spin", MAX_SPIN, "rad/s")?;
            if points.is_empty() {
                return Err(invalid(
                    "ball.track",
                    "is empty; give at least one measurement".into(),
                ));
            }
            if points.len() > MAX_TRACK_LEN {
                return Err(invalid(
                    "ball.track",
                    format!(
                        "has {} points; at most {MAX_TRACK_LEN} are accepted",
                        points.len()
                    ),
                ));
            }
            let mut last_t = f64::NEG_INFINITY;
            for pt in points {
                let t = finite(pt.time, "ball.track[].t")?;
                if t <= last_t {
                    return Err(invalid(
                        "ball.track[].t",
                        format!("times must increase strictly; {t} follows {last_t}"),
                    ));
                }
                last_t = t;
                bounded3(&pt.position, "ball.track[].position", MAX_DISTANCE, "m")?;
                if let Some(v) = &pt.velocity {
                    bounded3(v, "ball.track[].velocity", MAX_SPEED, "m/s")?;
                }
            }
            for (s, field) in [
                (sigmas.position, "ball.position_sigma"),
                (sigmas.velocity, "ball.velocity_sigma"),
            ] {
                if !(s.is_finite() && s > 0.0) {
                    return Err(invalid(field, format!("{s} must be finite and > 0")));
                }
            }
            if spin_prior.is_some() {
                let span = points[points.len() - 1].time - points[0].time;
                if points.len() < MIN_SPIN_POINTS || span < MIN_SPIN_SPAN {
                    return Err(invalid(
                        "ball.track",
                        format!(
                            "has {} points over {span:.4} s; estimating the spin (\"spin\": \
                             \"estimate\") takes at least {MIN_SPIN_POINTS} points over at \
                             least {MIN_SPIN_SPAN} s",
                            points.len()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// A track's last measurement before t_i − ε when the impact is at a fixed time.
fn check_track_before_impact(
    ball: &BallSource,
    impact: ImpactSelection,
    impact_time: f64,
    epsilon: f64,
) -> Result<(), Error> {
    if let (BallSource::Track { points, .. }, ImpactSelection::Time) = (ball, impact)
        && let Some(last) = points.last().map(|m| m.time)
        && last > impact_time - epsilon
    {
        return Err(invalid(
            "ball.track",
            format!(
                "the last measurement (t = {last} s) must come before t_i - epsilon = {} s",
                impact_time - epsilon
            ),
        ));
    }
    Ok(())
}

/// The impact selection's checks, and the impact time's with [`ImpactSelection::Time`].
fn check_impact(impact: &ImpactSelection, impact_time: f64, epsilon: f64) -> Result<(), Error> {
    match impact {
        ImpactSelection::Time => {
            let t = finite(impact_time, "impact.time")?;
            if t <= epsilon {
                return Err(invalid(
                    "impact.time",
                    format!(
                        "t_i = {t} s must exceed epsilon = {epsilon} s (the trajectory ends epsilon before the impact)"
                    ),
                ));
            }
        }
        ImpactSelection::Plane { x, z_min } => {
            finite(*x, "impact.plane_x")?;
            finite(*z_min, "impact.z_min")?;
        }
        ImpactSelection::Workspace(w) => {
            finite3(&w.min, "impact.workspace.min")?;
            finite3(&w.max, "impact.workspace.max")?;
            for k in 0..3 {
                if w.min[k] >= w.max[k] {
                    return Err(invalid(
                        "impact.workspace",
                        format!(
                            "min[{k}] = {} m must be below max[{k}] = {} m",
                            w.min[k], w.max[k]
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

fn check_paddle(p: &PaddleStart) -> Result<(), Error> {
    bounded3(&p.position, "paddle.position", MAX_DISTANCE, "m")?;
    let m = p.orientation.matrix();
    for (k, x) in m.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(
                "paddle.orientation",
                format!("entry ({}, {}) is {x}, not a finite number", k % 3, k / 3),
            ));
        }
    }
    let dev = (m.transpose() * m - Matrix3::identity()).norm();
    let det = m.determinant();
    if !(dev <= ORIENTATION_TOLERANCE && det > 0.0) {
        return Err(invalid(
            "paddle.orientation",
            format!(
                "not a rotation: |RᵀR − I| = {dev:.3e} (tolerance {ORIENTATION_TOLERANCE:e}), det = {det:.6}"
            ),
        ));
    }
    finite3(&p.velocity, "paddle.velocity")?;
    finite3(&p.angular_velocity, "paddle.angular_velocity")?;
    Ok(())
}

fn check_limits(l: &PaddleLimits) -> Result<(), Error> {
    for (v, field) in [
        (l.max_speed, "paddle_limits.max_speed"),
        (l.max_acceleration, "paddle_limits.max_acceleration"),
        (l.max_angular_speed, "paddle_limits.max_angular_speed"),
    ] {
        // +∞ is "no limit"; NaN fails the comparison.
        if v.is_nan() || v <= 0.0 {
            return Err(invalid(field, format!("{v} must be finite and > 0")));
        }
    }
    Ok(())
}

impl PlanRequest {
    /// The one checked constructor: every value finite and within its bound
    /// ([`crate::limits`]: positions within [`MAX_DISTANCE`], speeds within [`MAX_SPEED`],
    /// spins within [`MAX_SPIN`], the flight time in (0, [`HORIZON`]]), the parameters in
    /// their ranges ([`PlannerParameters::validate`]), the track ordered and capped, the
    /// impact time after ε (and after the track), the paddle's orientation a rotation, the
    /// paddle limits > 0; with a robot, the paddle starts at the forward kinematics of the
    /// arm's start state. Errors name the field by its scenario path.
    pub fn new(parts: PlanRequestParts) -> Result<Self, Error> {
        let PlanRequestParts {
            ball,
            impact,
            impact_time,
            target,
            flight_time,
            spin_after,
            paddle,
            contact,
            method,
            params,
            limits,
            robot,
        } = parts;
        params.validate()?;
        check_ball(&ball)?;
        check_impact(&impact, impact_time, params.epsilon)?;
        check_track_before_impact(&ball, impact, impact_time, params.epsilon)?;
        let impact_time = if impact == ImpactSelection::Time {
            impact_time
        } else {
            0.0
        };
        bounded3(&target, "target.position", MAX_DISTANCE, "m")?;
        check_flight_time(flight_time)?;
        finite(spin_after.y, "target.spin.y")?;
        finite(spin_after.z, "target.spin.z")?;
        let paddle = match (paddle, &robot) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "paddle",
                    "is not allowed with robot: the paddle starts where the arm's start \
                     state puts it (robot.start)"
                        .into(),
                ));
            }
            (None, Some(arm)) => arm.paddle_start()?.into(),
            (None, None) => PaddleStart::paper(),
            (Some(p), None) => p,
        };
        check_paddle(&paddle)?;
        check_limits(&limits)?;
        Ok(Self {
            ball,
            impact_time,
            target,
            flight_time,
            spin_after,
            paddle,
            contact,
            method,
            params,
            impact,
            limits,
            robot,
        })
    }

    /// The parts, to change and check again with [`PlanRequest::new`] (the paddle is the
    /// request's, or `None` with a robot, whose start state places it).
    pub fn into_parts(self) -> PlanRequestParts {
        PlanRequestParts {
            paddle: if self.robot.is_some() {
                None
            } else {
                Some(self.paddle)
            },
            ball: self.ball,
            impact: self.impact,
            impact_time: self.impact_time,
            target: self.target,
            flight_time: self.flight_time,
            spin_after: self.spin_after,
            contact: self.contact,
            method: self.method,
            params: self.params,
            limits: self.limits,
            robot: self.robot,
        }
    }

    /// The same request with another incoming ball (checked as by [`PlanRequest::new`]).
    pub fn with_ball(&self, ball: BallSource) -> Result<Self, Error> {
        check_ball(&ball)?;
        check_track_before_impact(&ball, self.impact, self.impact_time, self.params.epsilon)?;
        Ok(Self {
            ball,
            ..self.clone()
        })
    }

    /// The same request with other parameters (checked as by [`PlanRequest::new`], the
    /// track against the new ε included).
    pub fn with_params(&self, params: PlannerParameters) -> Result<Self, Error> {
        params.validate()?;
        check_impact(&self.impact, self.impact_time, params.epsilon)?;
        check_track_before_impact(&self.ball, self.impact, self.impact_time, params.epsilon)?;
        Ok(Self {
            params,
            ..self.clone()
        })
    }

    /// The same request with the paddle starting at `paddle` (refused with a robot, whose
    /// start state places the paddle).
    pub fn with_paddle(&self, paddle: PaddleStart) -> Result<Self, Error> {
        if self.robot.is_some() {
            return Err(invalid(
                "paddle",
                "is not allowed with robot: the paddle starts where the arm's start state \
                 puts it (robot.start)"
                    .into(),
            ));
        }
        check_paddle(&paddle)?;
        Ok(Self {
            paddle,
            ..self.clone()
        })
    }

    /// The same request with another impact selection and impact time (checked as by
    /// [`PlanRequest::new`]).
    pub fn with_impact(&self, impact: ImpactSelection, impact_time: f64) -> Result<Self, Error> {
        let mut parts = self.clone().into_parts();
        parts.impact = impact;
        parts.impact_time = impact_time;
        Self::new(parts)
    }

    /// The same request with other paddle limits (checked as by [`PlanRequest::new`]).
    pub fn with_limits(&self, limits: PaddleLimits) -> Result<Self, Error> {
        check_limits(&limits)?;
        Ok(Self {
            limits,
            ..self.clone()
        })
    }

    /// The same request with another backward method (every method is valid).
    pub fn with_method(&self, method: BackwardMethod) -> Self {
        Self {
            method,
            ..self.clone()
        }
    }

    /// The same request with another contact model (every model is valid).
    pub fn with_contact(&self, contact: ContactModel) -> Self {
        Self {
            contact,
            ..self.clone()
        }
    }

    /// The incoming ball.
    pub fn ball(&self) -> &BallSource {
        &self.ball
    }
    /// Impact time t_i, s (0 with the path selections, which choose it while planning).
    pub fn impact_time(&self) -> f64 {
        self.impact_time
    }
    /// Target ball-centre position, m.
    pub fn target(&self) -> Vector3<f64> {
        self.target
    }
    /// Flight time after the impact, s.
    pub fn flight_time(&self) -> f64 {
        self.flight_time
    }
    /// Wanted post-impact spin (y, z), rad/s.
    pub fn spin_after(&self) -> SpinAfter {
        self.spin_after
    }
    /// The paddle at t = 0 (with a robot, the forward kinematics of its start state).
    pub fn paddle(&self) -> PaddleStart {
        self.paddle
    }
    /// Contact model.
    pub fn contact(&self) -> ContactModel {
        self.contact
    }
    /// Backward method.
    pub fn method(&self) -> BackwardMethod {
        self.method
    }
    /// Parameters.
    pub fn params(&self) -> &PlannerParameters {
        &self.params
    }
    /// How the impact is chosen.
    pub fn impact(&self) -> ImpactSelection {
        self.impact
    }
    /// Limits of the paddle's motion.
    pub fn limits(&self) -> PaddleLimits {
        self.limits
    }
    /// The arm the paddle is mounted on (`None`: a free-flying paddle).
    pub fn robot(&self) -> Option<&Arm> {
        self.robot.as_ref()
    }
}

/// The flight time's check: finite, in (0, [`HORIZON`]] (the return is predicted over at
/// most that long).
fn check_flight_time(flight_time: f64) -> Result<(), Error> {
    let t = finite(flight_time, "target.flight_time")?;
    if !(t > 0.0 && t <= HORIZON) {
        return Err(invalid(
            "target.flight_time",
            format!(
                "{t} s must lie in (0, {HORIZON}] s (the return is predicted over at most \
                 {HORIZON} s)"
            ),
        ));
    }
    Ok(())
}
