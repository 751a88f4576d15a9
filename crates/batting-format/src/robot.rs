//! The scenario's `"robot"`: the arm the paddle is mounted on (a public interface: these
//! names and forms are fixed; fields are only ever added).
//!
//! ```json
//! "robot": {
//!   "urdf": "gantry_wrist.urdf",
//!   "base_link": "frame", "tip_link": "flange",
//!   "base_pose": {"position": [-0.4, 0.0, 0.0], "orientation": [[1,0,0],[0,1,0],[0,0,1]]},
//!   "paddle_mount": {"position": [0.15, 0, 0], "normal": [0, 0, 1]},
//!   "acceleration_limits": [20, 20, 100, 100, 100],
//!   "rest": [0, 0.4, 0, 0, 0],
//!   "start": {"q": [0, 0.4, 0, 0, 0], "qd": [0, 0, 0, 0, 0]}
//! }
//! ```
//!
//! A relative `urdf` path is relative to the scenario file's directory (the current
//! directory for a scenario read from standard input or built in a program).

use std::path::Path;

use arm_kinematics::{ArmError, Chain, ChainSpec, LoadError, MAX_URDF_BYTES};
use batting_planner::Error;
use batting_planner::arm::{Arm, LENGTH_SCALE, Robot};
use nalgebra::{Matrix3, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The arm the paddle is mounted on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Path of the arm's URDF (relative to the scenario file's directory, or to the current
    /// directory for standard input; or absolute). Its revolute, continuous, prismatic and
    /// fixed joints, origins, axes and position and velocity limits are read.
    pub urdf: String,
    /// The URDF link the chain starts from (fixed in the world at `base_pose`).
    pub base_link: String,
    /// The URDF link that carries the paddle.
    pub tip_link: String,
    /// Where the base link stands in the world (table) frame. Default: at the origin, axes
    /// along the world's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_pose: Option<BasePose>,
    /// The paddle on the tip link. Default: centre at the tip link's origin, normal along
    /// its z axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paddle_mount: Option<PaddleMount>,
    /// Joint acceleration limits, rad/s² or m/s², one per moving joint from `base_link` to
    /// `tip_link` in chain order (URDF has none).
    pub acceleration_limits: Vec<f64>,
    /// The rest posture the follow-through does not need and the IK prefers, one per moving
    /// joint, within the position limits. Default: each joint's mid-range (0 for continuous
    /// joints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest: Option<Vec<f64>>,
    /// The arm's state at t = 0 (the paddle starts where it puts it). Default: at rest in
    /// the rest posture.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<JointStart>,
}

/// The base link's pose in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BasePose {
    /// Origin of the base link, m.
    pub position: [f64; 3],
    /// Its rotation (rows; its columns are the base link's axes in the world), within 1e-6
    /// of a rotation.
    pub orientation: [[f64; 3]; 3],
}

/// The paddle on the tip link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PaddleMount {
    /// The paddle centre in the tip link's frame, m.
    pub position: [f64; 3],
    /// The paddle's face normal in the tip link's frame (normalised; not zero).
    pub normal: [f64; 3],
}

/// A joint state: positions and velocities, one per moving joint in chain order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointStart {
    /// Positions, rad or m, within the position limits.
    pub q: Vec<f64>,
    /// Velocities, rad/s or m/s, within the velocity limits. Default: zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<Vec<f64>>,
}

fn bad(field: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidField {
        field,
        reason: reason.into(),
    }
}

fn vec3(v: &[f64; 3], field: &'static str) -> Result<Vector3<f64>, Error> {
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(bad(
            field,
            format!("component {i} is {x}, not a finite number"),
        ));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// An arm error on a vector of `field`, as bad input naming the field (and the joint).
fn arm_field(field: &'static str) -> impl Fn(ArmError) -> Error {
    move |e| match e {
        ArmError::BadInput { what, value, .. } => bad(field, format!("{what} (got {value})")),
        other => bad(field, other.to_string()),
    }
}

/// Which scenario field a URDF load error is about.
fn load_field(e: &LoadError) -> &'static str {
    match e {
        LoadError::NoSuchLink { .. } | LoadError::NotAChain { .. } => "robot.base_link",
        LoadError::BadSpec { field, .. } => match *field {
            "base_pose.orientation" => "robot.base_pose.orientation",
            "base_pose.position" => "robot.base_pose.position",
            "paddle_mount.position" => "robot.paddle_mount.position",
            _ => "robot.paddle_mount.normal",
        },
        _ => "robot.urdf",
    }
}

impl RobotSpec {
    /// Loads the URDF (a relative path from `dir`) and validates everything into the
    /// planner's [`Arm`]: the chain, the acceleration limits, the rest posture and the start
    /// state (lengths, finite, within the position and velocity limits).
    pub fn load(&self, dir: &Path) -> Result<Arm, Error> {
        let path = Path::new(&self.urdf);
        let path = if path.is_absolute() {
            path.to_path_buf()
        } else {
            dir.join(path)
        };
        let meta = std::fs::metadata(&path)
            .map_err(|e| bad("robot.urdf", format!("cannot read {}: {e}", path.display())))?;
        if meta.len() > MAX_URDF_BYTES as u64 {
            return Err(bad(
                "robot.urdf",
                format!(
                    "{} is {} bytes, more than the {MAX_URDF_BYTES}-byte cap",
                    path.display(),
                    meta.len()
                ),
            ));
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| bad("robot.urdf", format!("cannot read {}: {e}", path.display())))?;

        let mut spec = ChainSpec::new(&self.base_link, &self.tip_link);
        if let Some(b) = &self.base_pose {
            spec.base_position = vec3(&b.position, "robot.base_pose.position")?;
            let mut m = Matrix3::zeros();
            for (i, row) in b.orientation.iter().enumerate() {
                let r = vec3(row, "robot.base_pose.orientation")?;
                for j in 0..3 {
                    m[(i, j)] = r[j];
                }
            }
            spec.base_orientation = m;
        }
        if let Some(m) = &self.paddle_mount {
            spec.paddle_centre = vec3(&m.position, "robot.paddle_mount.position")?;
            spec.paddle_normal = vec3(&m.normal, "robot.paddle_mount.normal")?;
        }
        let chain = Chain::from_urdf(&text, &spec).map_err(|e| {
            bad(
                load_field(&e),
                format!("{} ({})", e, path.display()).replace('\n', " "),
            )
        })?;

        arm_kinematics::check_acceleration_limits(&chain, &self.acceleration_limits)
            .map_err(arm_field("robot.acceleration_limits"))?;
        let rest = match &self.rest {
            Some(r) => {
                chain.check_positions(r).map_err(arm_field("robot.rest"))?;
                r.clone()
            }
            None => chain.mid_range().as_slice().to_vec(),
        };
        let (q, qd) = match &self.start {
            None => (rest.clone(), vec![0.0; chain.dof()]),
            Some(s) => {
                chain
                    .check_positions(&s.q)
                    .map_err(arm_field("robot.start.q"))?;
                let qd = s.qd.clone().unwrap_or_else(|| vec![0.0; chain.dof()]);
                chain
                    .check_velocities(&qd)
                    .map_err(arm_field("robot.start.qd"))?;
                (s.q.clone(), qd)
            }
        };
        let robot = Robot::new(
            chain,
            &self.acceleration_limits,
            &rest,
            &q,
            &qd,
            LENGTH_SCALE,
        )
        .map_err(arm_field("robot"))?;
        Ok(Arm::new(robot))
    }
}
