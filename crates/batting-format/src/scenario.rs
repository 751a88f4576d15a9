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
use batting_planner::estimate::SpinPrior;
use batting_planner::impact::{DEFAULT_Z_MIN, ImpactSelection, PaddleLimits, Workspace};
use batting_planner::params::PlannerParameters;
pub use batting_planner::request::{BackwardMethod, ContactModel, Objective};
use batting_planner::request::{
    BallSource, MAX_TRACK_LEN, PaddleStart, PlanRequest, PlanRequestParts, SpinAfter, TrackSigmas,
    orientation_from_rows,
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

fn vec3(v: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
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
                // The values are checked by the request's constructor.
                if let Some(p) = prior {
                    if let Some(m) = &p.mean {
                        out.mean = vec3(m);
                    }
                    if let Some(s) = p.sigma {
                        out.sigma = s;
                    }
                }
                Ok(Some(out))
            }
        }
    }

    /// Maps the scenario to the planner's request and checks it ([`PlanRequest::new`]);
    /// a relative `robot.urdf` path is relative to the current directory (see
    /// [`Scenario::to_request_in`]).
    pub fn to_request(&self) -> Result<PlanRequest, Error> {
        self.to_request_in(Path::new("."))
    }

    /// Maps the scenario to the planner's request, reading a relative `robot.urdf` path
    /// from `dir` (the scenario file's directory), and checks it with the planner's one
    /// constructor ([`PlanRequest::new`], whose errors name the scenario's fields). This
    /// maps text to values and checks the text's structure only (which fields go together).
    pub fn to_request_in(&self, dir: &Path) -> Result<PlanRequest, Error> {
        let mut params = PlannerParameters::serra2016();
        if let Some(o) = &self.parameters {
            params = o.apply(params)?;
        }
        let spin_prior = self.spin_prior()?;
        let spin = match self.ball.spin {
            BallSpin::Known(v) => vec3(&v),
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
            (Some(p), Some(v), None) => {
                BallSource::State(ball_dynamics::BallState::new(vec3(p), vec3(v), spin))
            }
            (None, None, Some(track)) => {
                // The constructor caps the length; do not copy an over-long track first.
                if track.len() > MAX_TRACK_LEN {
                    return Err(Error::InvalidField {
                        field: "ball.track",
                        reason: format!(
                            "has {} points; at most {MAX_TRACK_LEN} are accepted",
                            track.len()
                        ),
                    });
                }
                let points = track
                    .iter()
                    .map(|pt| aero_solve::Measurement {
                        time: pt.t,
                        position: vec3(&pt.position),
                        velocity: pt.velocity.as_ref().map(vec3),
                    })
                    .collect();
                BallSource::Track {
                    points,
                    spin,
                    sigmas: TrackSigmas {
                        position: self.ball.position_sigma.unwrap_or(DEFAULT_POSITION_SIGMA),
                        velocity: self.ball.velocity_sigma.unwrap_or(DEFAULT_VELOCITY_SIGMA),
                    },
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
        let robot = match &self.robot {
            None => None,
            Some(r) => Some(r.load(dir)?),
        };
        let paddle = match &self.paddle {
            None => None,
            Some(p) => Some(PaddleStart {
                position: vec3(&p.position),
                orientation: orientation_from_rows(&p.orientation, "paddle.orientation")?,
                velocity: vec3(&p.velocity),
                angular_velocity: vec3(&p.angular_velocity),
            }),
        };
        PlanRequest::new(PlanRequestParts {
            ball,
            impact,
            impact_time,
            target: vec3(&self.target.position),
            flight_time: self.target.flight_time,
            spin_after: SpinAfter {
                y: self.target.spin.y,
                z: self.target.spin.z,
            },
            paddle,
            contact: self.contact.unwrap_or_default(),
            method: self.method.unwrap_or_default(),
            params,
            limits: match &self.paddle_limits {
                None => PaddleLimits::unlimited(),
                Some(l) => l.limits()?,
            },
            robot,
        })
    }
}

impl ImpactSpec {
    /// The selection, and the impact time for [`ImpactSelection::Time`] (0 for the others,
    /// which choose it while planning). Checks which fields go together; their values are
    /// checked with the request's ([`PlanRequest::new`]).
    pub fn selection(&self) -> Result<(ImpactSelection, f64), Error> {
        if self.z_min.is_some() && self.plane_x.is_none() {
            return Err(Error::InvalidField {
                field: "impact.z_min",
                reason: "applies only with impact.plane_x".into(),
            });
        }
        match (self.time, self.plane_x, &self.workspace) {
            (Some(t), None, None) => Ok((ImpactSelection::Time, t)),
            (None, Some(x), None) => Ok((
                ImpactSelection::Plane {
                    x,
                    z_min: self.z_min.unwrap_or(DEFAULT_Z_MIN),
                },
                0.0,
            )),
            (None, None, Some(w)) => {
                let (min, max) = (vec3(&w.min), vec3(&w.max));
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
