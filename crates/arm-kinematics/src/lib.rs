//! Serial robot arms for a batting planner, from their URDF — the layer below the planner
//! that knows nothing of balls, the rebound's physics or the plan.
//!
//! - [`Chain::from_urdf`]: the moving joints (revolute, continuous, prismatic; fixed joints
//!   folded in) from a base link to a tip link, with URDF's origins (xyz, rpy), axes and
//!   position and velocity limits; the base pose in the world frame; the paddle mount
//!   (centre and face normal in the tip frame). At most [`MAX_JOINTS`] moving joints, in
//!   fixed storage: loading allocates, nothing after it does.
//! - [`Chain::fk`], [`Chain::jacobian`]: forward kinematics and the world-aligned geometric
//!   Jacobian (linear rows first).
//! - [`solve_impact`], [`solve_impact_near`]: IK at the impact — paddle centre (3), face
//!   normal (2) and contact-point velocity (3) — by damped least squares with joint limits,
//!   multi-start over the free roll and null space, chosen by an [`ImpactCost`] and refined
//!   by a few descent steps over the pose's solution set.
//! - [`JointStroke`]: cubic strokes per joint to the impact state and a follow-through to
//!   rest, with closed-form limit checks and ∫|q̈|².
//! - [`track`]: differential-IK tracking of a paddle trajectory at a command rate.
//! - [`Robot`]: a chain with acceleration limits, rest posture and start state, validated
//!   together.
//!
//! Units are SI (rad and m for joints). Collisions between links, and between the arm and
//! the table, are not modelled ([`JointStroke::min_paddle_height`] gives the lowest paddle
//! height for a caller's floor check).
//!
//! A planner holds a [`Robot`] (`Chain::from_urdf` + [`Robot::new`]) and, per plan, calls
//! [`Robot::impact`] with the paddle's impact target and time (the multi-start search; its
//! `stroke` is the checked [`JointStroke`]), or [`Robot::impact_near`] from the previous
//! candidate's `state.q` when scanning impact times; samples the stroke with
//! [`JointStroke::sample`] at its command rate from 0 to [`JointStroke::end_time`]; and, for
//! the task-space alternative, [`Robot::track`]s its SE(3) trajectory. A replan starts from
//! [`Robot::with_start`].
//!
//! ```
//! use arm_kinematics::{Chain, ChainSpec};
//! let urdf = r#"<robot name="one">
//!   <link name="base"/><link name="tip"/>
//!   <joint name="j1" type="revolute">
//!     <parent link="base"/><child link="tip"/>
//!     <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 0 1"/>
//!     <limit lower="-3" upper="3" velocity="2" effort="10"/>
//!   </joint>
//! </robot>"#;
//! let mut spec = ChainSpec::new("base", "tip");
//! spec.paddle_centre = nalgebra::Vector3::new(0.3, 0.0, 0.0);
//! let chain = Chain::from_urdf(urdf, &spec).unwrap();
//! let pose = chain.fk(&[std::f64::consts::FRAC_PI_2]).unwrap();
//! assert!((pose.paddle_position - nalgebra::Vector3::new(0.0, 0.3, 0.5)).norm() < 1e-15);
//! ```

mod chain;
mod error;
mod ik;
mod robot;
mod stroke;
mod track;
mod urdf;

pub use chain::{
    Chain, Frame, Jacobian, JacobianPoint, Joint, JointKind, JointState, JointVec, MAX_JOINTS, Pose,
};
pub use error::{ArmError, LoadError, MAX_NAME_LEN, Name};
pub use ik::{
    IkOptions, ImpactCost, ImpactSolution, ImpactTarget, MAX_ITERATIONS, MAX_STARTS,
    impact_residuals, solve_impact, solve_impact_near,
};
pub use robot::Robot;
pub use stroke::{
    Cubic, JointStroke, Margin, Margins, check_acceleration_limits, cost_weights, hermite_cost,
};
pub use track::{MAX_TICKS, PaddleReference, TrackOptions, TrackReport, track};
pub use urdf::{ChainSpec, MAX_URDF_BYTES, rpy_matrix};
