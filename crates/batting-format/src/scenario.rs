//! The scenario file: what the planner is asked (a public interface: fields are only ever
//! added, never renamed).
//!
//! SI units, the paper's world frame (table top z = 0, x along the table from our end, net at
//! x = 1.37 m), times on the scenario's clock (t = 0 is the time of the ball state, or the
//! clock of the track's timestamps). Unknown fields are rejected, so a typo never falls back
//! silently to a default.

use std::path::Path;

use nalgebra::Vector3;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use batting_planner::Error;
use batting_planner::estimate::{MIN_SPIN_POINTS, MIN_SPIN_SPAN, SpinPrior};
use batting_planner::impact::{DEFAULT_Z_MIN, ImpactSelection, PaddleLimits, Workspace};
use batting_planner::limits::{HORIZON, MAX_DISTANCE, MAX_SPEED, MAX_SPIN};
use batting_planner::params::PlannerParameters;
pub use batting_planner::request::{BackwardMethod, ContactModel, Objective};
use batting_planner::request::{
    BallSource, MAX_TRACK_LEN, PaddleStart, PlanRequest, orientation_from_rows,
};

use crate::overrides::ParameterOverrides;
use crate::robot::RobotSpec;

/// A planning scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The incoming ball: its state at t = 0, or a track of timestamped measurements.
    pub ball: BallInput,
    /// When to strike.
    pub impact: ImpactSpec,
    /// Where, when and with what spin the ball should arrive.
    pub target: TargetSpec,
    /// The paddle's state at t = 0. Default: the paper's (Sec. 6.3), at the origin, with
    /// orientation R_Y(π/2) R_X(0), at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paddle: Option<PaddleInput>,
    /// Where the paddle is put at the impact. Default `"radius-aware"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactModel>,
    /// How the post-impact velocity is found. Default `"full"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<BackwardMethod>,
    /// Overrides of the model parameters, keys of `parameters.md`; the rest keep the
    /// values of the `serra2016` preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameters: Option<ParameterOverrides>,
    /// Limits of the paddle's motion up to t_i + delta; a plan that exceeds one fails as
    /// infeasible. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paddle_limits: Option<PaddleLimitsSpec>,
    /// The arm the paddle is mounted on (a URDF and its placement, limits and start
    /// state): the stroke is then planned in joint space. Not allowed with `paddle` (the
    /// paddle starts where the arm's start state puts it). Default: none, a free paddle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotSpec>,
}

/// The incoming ball: either `position`, `velocity` and `spin` (its state at t = 0), or
/// `track` and `spin` (timestamped measurements; the state is fitted, eq. (7)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BallInput {
    /// Centre position at t = 0, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 3]>,
    /// Velocity at t = 0, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
    /// Spin, rad/s (constant in flight; known, not fitted), or `"estimate"` for a track:
    /// the spin estimated with the state from the track's positions, through its table
    /// bounces, under `spin_prior`.
    pub spin: BallSpin,
    /// The Gaussian prior of an estimated spin (only with `"spin": "estimate"`; default
    /// mean 0, σ 150 rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spin_prior: Option<SpinPriorSpec>,
    /// Timestamped measurements of the ball before the impact (instead of position and
    /// velocity), oldest first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<Vec<TrackPoint>>,
    /// Standard deviation of the track's position noise per component, m (default 0.002).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_sigma: Option<f64>,
    /// Standard deviation of the track's velocity noise per component, m/s (default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_sigma: Option<f64>,
}

/// A ball's spin: known, or estimated from its track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum BallSpin {
    /// Known, rad/s.
    Known([f64; 3]),
    /// `"estimate"`.
    Estimate(EstimateWord),
}

/// The word `"estimate"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum EstimateWord {
    /// Estimate the spin from the track.
    Estimate,
}

impl From<[f64; 3]> for BallSpin {
    fn from(v: [f64; 3]) -> Self {
        Self::Known(v)
    }
}

impl BallSpin {
    /// The known spin, rad/s (`None` for `"estimate"`).
    pub fn known(&self) -> Option<[f64; 3]> {
        match self {
            Self::Known(v) => Some(*v),
            Self::Estimate(_) => None,
        }
    }
}

/// The prior of an estimated spin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpinPriorSpec {
    /// Mean, rad/s (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<[f64; 3]>,
    /// Standard deviation per component, rad/s (> 0; default 150).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
}

/// Default track position noise, m (a stereo high-speed camera; σ = 2 mm).
pub const DEFAULT_POSITION_SIGMA: f64 = 0.002;
/// Default track velocity noise, m/s.
pub const DEFAULT_VELOCITY_SIGMA: f64 = 0.05;

/// One measurement of the incoming ball.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackPoint {
    /// Time of the measurement on the scenario's clock, s.
    pub t: f64,
    /// Measured centre position, m.
    pub position: [f64; 3],
    /// Measured velocity, m/s (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 3]>,
}

/// When to strike: exactly one of `time`, `plane_x` or `workspace`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImpactSpec {
    /// The impact time t_i on the scenario's clock, s (> epsilon): the paper's selection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Strike at the first crossing of the plane x = plane_x (m) towards us, if the ball has
    /// bounced exactly once on our half before it (bounces on the opponent's half before
    /// that one allowed) and its centre is at z >= z_min there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane_x: Option<f64>,
    /// With `plane_x`: the lowest accepted centre height at the crossing, m (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_min: Option<f64>,
    /// Strike inside a box, after the ball's bounce on our half, at the time that minimises
    /// the objective.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceSpec>,
}

impl ImpactSpec {
    /// The paper's selection: strike at `t` (s).
    pub fn at_time(t: f64) -> Self {
        Self {
            time: Some(t),
            ..Self::default()
        }
    }

    /// Strike at the first crossing of the plane `x` (m) towards us, centre at `z ≥ z_min`
    /// (m; `None`: 0).
    pub fn at_plane(x: f64, z_min: Option<f64>) -> Self {
        Self {
            plane_x: Some(x),
            z_min,
            ..Self::default()
        }
    }

    /// Strike inside a box.
    pub fn in_workspace(workspace: WorkspaceSpec) -> Self {
        Self {
            workspace: Some(workspace),
            ..Self::default()
        }
    }
}

/// The workspace selection of the impact: a box for the ball's centre and what to minimise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// Lower corner of the box, m (each component below `max`'s).
    pub min: [f64; 3],
    /// Upper corner of the box, m.
    pub max: [f64; 3],
    /// What to minimise. Default `"cost"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<Objective>,
}

/// Limits of the paddle's motion; a plan that exceeds one is an infeasible-plan error. Each
/// is optional (absent: unlimited) and, if given, finite and > 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PaddleLimitsSpec {
    /// Largest paddle speed, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Largest paddle acceleration, m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration: Option<f64>,
    /// Largest paddle angular speed, rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angular_speed: Option<f64>,
}

/// The wanted return.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// The ball-centre position wanted at t_i + flight_time, m (for a landing on the table
    /// its z is the ball radius).
    pub position: [f64; 3],
    /// The flight time T after the impact, s (> 0).
    pub flight_time: f64,
    /// The wanted post-impact spin components, rad/s (the x component follows from
    /// ṽᵀω̃ = 0, Sec. 6.1).
    pub spin: SpinYz,
}

/// The y and z components of a spin, rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpinYz {
    /// ω_y, rad/s.
    pub y: f64,
    /// ω_z, rad/s.
    pub z: f64,
}

/// The paddle's state at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PaddleInput {
    /// Paddle centre, m.
    pub position: [f64; 3],
    /// Orientation R_P (rows; its third column is the paddle's normal). Within 1e-3 of a
    /// rotation (Frobenius norm of RᵀR − I, det > 0) it is re-orthonormalised to the nearest
    /// rotation; beyond that it is rejected.
    pub orientation: [[f64; 3]; 3],
    /// Linear velocity, world frame, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, body frame (eq. 1d), rad/s.
    pub angular_velocity: [f64; 3],
}

impl Scenario {
    /// Parses a JSON scenario.
    pub fn from_json(text: &str) -> Result<Self, Error> {
        serde_json::from_str(text).map_err(|e| Error::Parse(e.to_string()))
    }

    /// Parses a TOML scenario (the same fields).
    pub fn from_toml(text: &str) -> Result<Self, Error> {
        toml::from_str(text).map_err(|e| Error::Parse(e.to_string().trim().replace('\n', " ")))
    }

    /// Parses JSON, or TOML when the text does not start like a JSON object.
    pub fn parse(text: &str) -> Result<Self, Error> {
        if text.trim_start().starts_with('{') {
            Self::from_json(text)
        } else {
            Self::from_toml(text)
        }
    }
}

/// A finite vector whose norm is at most `max` (unit `unit`): a physical input within its
/// documented bound ([`batting_planner::limits`]).
fn bounded3(
    v: &[f64; 3],
    field: &'static str,
    max: f64,
    unit: &str,
) -> Result<Vector3<f64>, Error> {
    let x = finite3(v, field)?;
    let norm = x.norm();
    if norm > max {
        return Err(Error::InvalidField {
            field,
            reason: format!(
                "its magnitude {norm:.6e} {unit} exceeds the accepted {max} {unit} by {:.6e} {unit}",
                norm - max
            ),
        });
    }
    Ok(x)
}

fn finite3(v: &[f64; 3], field: &'static str) -> Result<Vector3<f64>, Error> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::InvalidField {
                field,
                reason: format!("component {i} is {x}, not a finite number"),
            });
        }
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn finite(x: f64, field: &'static str) -> Result<f64, Error> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::InvalidField {
            field,
            reason: format!("{x} is not a finite number"),
        })
    }
}

/// A track from which the spin is to be estimated: at least `MIN_SPIN_POINTS` points over
/// at least `MIN_SPIN_SPAN` s.
fn check_estimable(points: &[aero_solve::Measurement]) -> Result<(), Error> {
    let span = points[points.len() - 1].time - points[0].time;
    if points.len() < MIN_SPIN_POINTS || span < MIN_SPIN_SPAN {
        return Err(Error::InvalidField {
            field: "ball.track",
            reason: format!(
                "has {} points over {span:.4} s; estimating the spin (\"spin\": \"estimate\") \
                 takes at least {MIN_SPIN_POINTS} points over at least {MIN_SPIN_SPAN} s",
                points.len()
            ),
        });
    }
    Ok(())
}

impl Scenario {
    /// The spin prior when the ball's spin is `"estimate"` (`None` for a known spin).
    fn spin_prior(&self) -> Result<Option<SpinPrior>, Error> {
        match (&self.ball.spin, &self.ball.spin_prior) {
            (BallSpin::Known(_), None) => Ok(None),
            (BallSpin::Known(_), Some(_)) => Err(Error::InvalidField {
                field: "ball.spin_prior",
                reason: "is only used with \"spin\": \"estimate\"".into(),
            }),
            (BallSpin::Estimate(_), prior) => {
                let mut out = SpinPrior::default();
                if let Some(p) = prior {
                    if let Some(m) = &p.mean {
                        out.mean = bounded3(m, "ball.spin_prior.mean", MAX_SPIN, "rad/s")?;
                    }
                    if let Some(s) = p.sigma {
                        if !(s.is_finite() && s > 0.0 && s <= MAX_SPIN) {
                            return Err(Error::InvalidField {
                                field: "ball.spin_prior.sigma",
                                reason: format!("{s} rad/s must be finite, > 0 and <= {MAX_SPIN}"),
                            });
                        }
                        out.sigma = s;
                    }
                }
                Ok(Some(out))
            }
        }
    }

    /// Validates every field and builds the planner's request; a relative `robot.urdf`
    /// path is relative to the current directory (see [`Scenario::to_request_in`]).
    pub fn to_request(&self) -> Result<PlanRequest, Error> {
        self.to_request_in(Path::new("."))
    }

    /// Validates every field and builds the planner's request, reading a relative
    /// `robot.urdf` path from `dir` (the scenario file's directory).
    pub fn to_request_in(&self, dir: &Path) -> Result<PlanRequest, Error> {
        let mut params = PlannerParameters::serra2016();
        if let Some(o) = &self.parameters {
            params = o.apply(params)?;
        }
        params.validate()?;

        let spin_prior = self.spin_prior()?;
        let spin = match self.ball.spin {
            BallSpin::Known(v) => bounded3(&v, "ball.spin", MAX_SPIN, "rad/s")?,
            BallSpin::Estimate(_) => Vector3::zeros(),
        };
        let ball = match (&self.ball.position, &self.ball.velocity, &self.ball.track) {
            (Some(_), Some(_), None) if spin_prior.is_some() => {
                return Err(Error::InvalidField {
                    field: "ball.spin",
                    reason: "\"estimate\" needs a track (ball.track), not a state: a state's \
                             spin is given as [x, y, z] rad/s"
                        .into(),
                });
            }
            (Some(p), Some(v), None) => BallSource::State(ball_dynamics::BallState::new(
                bounded3(p, "ball.position", MAX_DISTANCE, "m")?,
                bounded3(v, "ball.velocity", MAX_SPEED, "m/s")?,
                spin,
            )),
            (None, None, Some(track)) => {
                if track.is_empty() {
                    return Err(Error::InvalidField {
                        field: "ball.track",
                        reason: "is empty; give at least one measurement".into(),
                    });
                }
                if track.len() > MAX_TRACK_LEN {
                    return Err(Error::InvalidField {
                        field: "ball.track",
                        reason: format!(
                            "has {} points; at most {MAX_TRACK_LEN} are accepted",
                            track.len()
                        ),
                    });
                }
                let mut points = Vec::with_capacity(track.len());
                let mut last_t = f64::NEG_INFINITY;
                for pt in track {
                    let t = finite(pt.t, "ball.track[].t")?;
                    if t <= last_t {
                        return Err(Error::InvalidField {
                            field: "ball.track[].t",
                            reason: format!("times must increase strictly; {t} follows {last_t}"),
                        });
                    }
                    last_t = t;
                    let position =
                        bounded3(&pt.position, "ball.track[].position", MAX_DISTANCE, "m")?;
                    let velocity = match &pt.velocity {
                        Some(v) => Some(bounded3(v, "ball.track[].velocity", MAX_SPEED, "m/s")?),
                        None => None,
                    };
                    points.push(aero_solve::Measurement {
                        time: t,
                        position,
                        velocity,
                    });
                }
                let sigma = |x: Option<f64>, d: f64, field| match x {
                    None => Ok(d),
                    Some(s) if s.is_finite() && s > 0.0 => Ok(s),
                    Some(s) => Err(Error::InvalidField {
                        field,
                        reason: format!("{s} must be finite and > 0"),
                    }),
                };
                let sigmas = (
                    sigma(
                        self.ball.position_sigma,
                        DEFAULT_POSITION_SIGMA,
                        "ball.position_sigma",
                    )?,
                    sigma(
                        self.ball.velocity_sigma,
                        DEFAULT_VELOCITY_SIGMA,
                        "ball.velocity_sigma",
                    )?,
                );
                if spin_prior.is_some() {
                    check_estimable(&points)?;
                }
                BallSource::Track {
                    points,
                    spin,
                    sigmas,
                    spin_prior,
                }
            }
            _ => {
                return Err(Error::InvalidField {
                    field: "ball",
                    reason: "give either position and velocity, or track (with spin in both cases)"
                        .into(),
                });
            }
        };

        let (impact, impact_time) = self.impact.selection()?;
        if impact == ImpactSelection::Time && impact_time <= params.epsilon {
            return Err(Error::InvalidField {
                field: "impact.time",
                reason: format!(
                    "t_i = {impact_time} s must exceed epsilon = {} s (the trajectory ends epsilon before the impact)",
                    params.epsilon
                ),
            });
        }
        if let (BallSource::Track { points, .. }, ImpactSelection::Time) = (&ball, impact) {
            let last = points[points.len() - 1].time;
            if last > impact_time - params.epsilon {
                return Err(Error::InvalidField {
                    field: "ball.track",
                    reason: format!(
                        "the last measurement (t = {last} s) must come before t_i - epsilon = {} s",
                        impact_time - params.epsilon
                    ),
                });
            }
        }
        let target = bounded3(&self.target.position, "target.position", MAX_DISTANCE, "m")?;
        let flight_time = finite(self.target.flight_time, "target.flight_time")?;
        if !(flight_time > 0.0 && flight_time <= HORIZON) {
            return Err(Error::InvalidField {
                field: "target.flight_time",
                reason: format!(
                    "{flight_time} s must lie in (0, {HORIZON}] s (the return is predicted \
                     over at most {HORIZON} s)"
                ),
            });
        }
        let sy = finite(self.target.spin.y, "target.spin.y")?;
        let sz = finite(self.target.spin.z, "target.spin.z")?;
        let robot = match &self.robot {
            None => None,
            Some(r) => Some(r.load(dir)?),
        };
        let paddle = match (&self.paddle, &robot) {
            (Some(_), Some(_)) => {
                return Err(Error::InvalidField {
                    field: "paddle",
                    reason: "is not allowed with robot: the paddle starts where the arm's \
                             start state puts it (robot.start)"
                        .into(),
                });
            }
            (None, Some(arm)) => arm.paddle_start()?.into(),
            (None, None) => PaddleStart::paper(),
            (Some(p), None) => PaddleStart {
                position: bounded3(&p.position, "paddle.position", MAX_DISTANCE, "m")?,
                orientation: orientation_from_rows(&p.orientation, "paddle.orientation")?,
                velocity: finite3(&p.velocity, "paddle.velocity")?,
                angular_velocity: finite3(&p.angular_velocity, "paddle.angular_velocity")?,
            },
        };
        Ok(PlanRequest {
            ball,
            impact_time,
            target,
            flight_time,
            spin_after_yz: (sy, sz),
            paddle,
            contact: self.contact.unwrap_or_default(),
            method: self.method.unwrap_or_default(),
            params,
            impact,
            limits: match &self.paddle_limits {
                None => PaddleLimits::unlimited(),
                Some(l) => l.limits()?,
            },
            robot,
        })
    }
}

impl ImpactSpec {
    /// The validated selection, and the impact time for [`ImpactSelection::Time`] (0 for
    /// the others, which choose it while planning).
    pub fn selection(&self) -> Result<(ImpactSelection, f64), Error> {
        if self.z_min.is_some() && self.plane_x.is_none() {
            return Err(Error::InvalidField {
                field: "impact.z_min",
                reason: "applies only with impact.plane_x".into(),
            });
        }
        match (self.time, self.plane_x, &self.workspace) {
            (Some(t), None, None) => Ok((ImpactSelection::Time, finite(t, "impact.time")?)),
            (None, Some(x), None) => {
                let x = finite(x, "impact.plane_x")?;
                let z_min = match self.z_min {
                    Some(z) => finite(z, "impact.z_min")?,
                    None => DEFAULT_Z_MIN,
                };
                Ok((ImpactSelection::Plane { x, z_min }, 0.0))
            }
            (None, None, Some(w)) => {
                let min = finite3(&w.min, "impact.workspace.min")?;
                let max = finite3(&w.max, "impact.workspace.max")?;
                for k in 0..3 {
                    if min[k] >= max[k] {
                        return Err(Error::InvalidField {
                            field: "impact.workspace",
                            reason: format!(
                                "min[{k}] = {} m must be below max[{k}] = {} m",
                                min[k], max[k]
                            ),
                        });
                    }
                }
                let objective = w.objective.unwrap_or_default();
                Ok((
                    ImpactSelection::Workspace(Workspace {
                        min,
                        max,
                        objective,
                    }),
                    0.0,
                ))
            }
            (time, plane_x, workspace) => {
                let given: Vec<&str> = [
                    time.map(|_| "time"),
                    plane_x.map(|_| "plane_x"),
                    workspace.as_ref().map(|_| "workspace"),
                ]
                .into_iter()
                .flatten()
                .collect();
                Err(Error::InvalidField {
                    field: "impact",
                    reason: if given.is_empty() {
                        "give exactly one of time, plane_x or workspace (none given)".into()
                    } else {
                        format!(
                            "give exactly one of time, plane_x or workspace ({} given)",
                            given.join(" and ")
                        )
                    },
                })
            }
        }
    }
}

impl PaddleLimitsSpec {
    /// The validated limits (absent: unlimited).
    pub fn limits(&self) -> Result<PaddleLimits, Error> {
        let check = |x: Option<f64>, field: &'static str| match x {
            None => Ok(f64::INFINITY),
            Some(v) if v.is_finite() && v > 0.0 => Ok(v),
            Some(v) => Err(Error::InvalidField {
                field,
                reason: format!("{v} must be finite and > 0"),
            }),
        };
        Ok(PaddleLimits {
            max_speed: check(self.max_speed, "paddle_limits.max_speed")?,
            max_acceleration: check(self.max_acceleration, "paddle_limits.max_acceleration")?,
            max_angular_speed: check(self.max_angular_speed, "paddle_limits.max_angular_speed")?,
        })
    }
}
