//! The stroke on a robot arm (`arm-kinematics`): the paddle's impact state from the
//! reset-map inverse is solved for the arm's joints (paddle centre, face normal and
//! contact-point velocity: the reset map takes nothing else), and the arm reaches it by the
//! joint-space minimum-acceleration stroke — a cubic per joint from the start state at t = 0
//! to the impact state at t_i (the paper's minimum-acceleration path on the joint torus with
//! its flat metric), then a cubic follow-through to rest — with every joint position,
//! velocity and acceleration limit checked in closed form, and the paddle centre kept above
//! the table top wherever it is over the table (sampled every [`TABLE_CHECK_STEP`]).
//! Collisions between links, and of links with the table, are not modelled.
//!
//! The free parameters of the impact configuration (the roll about the paddle normal, the
//! null space of q and q̇ on a redundant arm) are chosen by the IK's multi-start search and
//! descent to minimise the stroke's Σ w_j ∫q̈_j² ([`arm_kinematics::solve_impact`]); the
//! prismatic joints' weight is 1/ℓ² with ℓ = [`LENGTH_SCALE`], so that a metre of travel
//! weighs as a radian.

use std::sync::Arc;

pub use arm_kinematics::{ArmError, ImpactSolution, JointState, JointStroke, JointVec, Robot};
use arm_kinematics::{IkOptions, ImpactTarget, JacobianPoint, Pose};
use ball_dynamics::table;
use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::Error;
use crate::stroke::PaddlePose;

/// The length ℓ (m) that makes a prismatic joint's metres comparable with a revolute
/// joint's radians in the stroke cost (weight 1/ℓ²): 1 m, so a metre of gantry travel costs
/// as much as a radian of a revolute joint (both scales are a table-tennis stroke's own: a
/// gantry moves the base by tenths of a metre, the wrist turns by tenths of a radian).
pub const LENGTH_SCALE: f64 = 1.0;

/// The sampling step of the table check along the joint motion, s. Forward kinematics has
/// no closed-form extremum; at paddle speeds ≤ 10 m/s over a path of curvature radius
/// r ≥ 0.1 m the sampled lowest height is at most v² h² / (8 r) ≈ 1.3e-4 m above the true one.
pub const TABLE_CHECK_STEP: f64 = 1e-3;

pub use crate::outcome::arm_failure_code as failure_code;

/// The arm the paddle is mounted on: a validated [`Robot`] (its chain from a URDF, the
/// acceleration limits, the rest posture and the start state), shared without copying.
///
/// Two `Arm`s are equal when they hold the same loaded robot (the same `Arc`).
#[derive(Debug, Clone)]
pub struct Arm {
    robot: Arc<Robot>,
}

impl PartialEq for Arm {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.robot, &other.robot)
    }
}

impl Arm {
    /// Wraps a validated robot.
    pub fn new(robot: Robot) -> Self {
        Self {
            robot: Arc::new(robot),
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The paddle's state at t = 0: forward kinematics of the start state (the request's
    /// `paddle` is its position, orientation, velocity and body angular velocity).
    pub fn paddle_start(&self) -> Result<PaddlePose, Error> {
        let s = self.robot.start();
        paddle_pose(&self.robot, &s.q, &s.qd, &JointVec::zeros(s.q.len()), 0.0)
    }
}

/// The joint-space plan of a stroke on an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPlan {
    /// The arm (shared with the request).
    pub arm: Arm,
    /// The chosen impact configuration: the state at t_i, the IK residuals (position m,
    /// normal angle rad, velocity m/s), the manipulability and the stroke cost.
    pub solution: ImpactSolution,
    /// The checked stroke: cubics to the impact, follow-through to rest, margins.
    pub stroke: JointStroke,
    /// The paddle's angular velocity at the impact, body frame, rad/s (the joint
    /// solution's: it moves the contact point's velocity when contact is off-centre).
    pub paddle_angular_velocity: Vector3<f64>,
    /// The lowest paddle-centre height over the table along the motion and when (`None` if
    /// the paddle is never over the table).
    pub table_clearance: Option<TableClearance>,
}

/// The paddle centre's lowest height above the table top while over the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableClearance {
    /// Height above the table top, m.
    pub height: f64,
    /// When, s.
    pub time: f64,
}

impl JointPlan {
    /// The commanded paddle at `t` (≥ 0): forward kinematics of the joint plan.
    pub fn paddle_at(&self, t: f64) -> Result<PaddlePose, Error> {
        let (q, qd, qdd) = self.stroke.sample(t);
        paddle_pose(self.arm.robot(), &q, &qd, &qdd, t)
    }

    /// The URDF names of the moving joints, in chain order.
    pub fn joint_names(&self) -> impl Iterator<Item = arm_kinematics::Name> + '_ {
        self.arm.robot().chain().joints().iter().map(|j| j.name())
    }
}

/// The paddle's orientation on the arm: the tip frame turned by the shortest rotation that
/// takes its z axis to the paddle mount's normal (the paddle frame's z is its face normal;
/// the roll about it does not enter the rebound).
fn paddle_orientation(robot: &Robot, pose: &Pose) -> Rotation3<f64> {
    let (_, n) = robot.chain().paddle_mount();
    let n = n.normalize();
    let mount = Rotation3::rotation_between(&Vector3::z(), &n).unwrap_or_else(|| {
        // n = −z: a half turn about x.
        Rotation3::from_axis_angle(&Vector3::x_axis(), core::f64::consts::PI)
    });
    let r: Matrix3<f64> = pose.tip.r * mount.matrix();
    Rotation3::from_matrix_unchecked(r)
}

/// The paddle's state at joint state `(q, q̇, q̈)` by forward kinematics and the Jacobian at
/// the paddle centre. The acceleration J q̈ + J̇ q̇ takes J̇ q̇ by a central difference of
/// J(q ± h q̇) q̇ with h = 1e-6 s (error O(h²) relative); the angular acceleration likewise.
fn paddle_pose(
    robot: &Robot,
    q: &JointVec,
    qd: &JointVec,
    qdd: &JointVec,
    t: f64,
) -> Result<PaddlePose, Error> {
    let chain = robot.chain();
    let pose = chain.fk(q.as_slice())?;
    let orientation = paddle_orientation(robot, &pose);
    let twist = |q: &JointVec, v: &JointVec| chain.paddle_twist(q.as_slice(), v.as_slice());
    let (v, w) = twist(q, qd)?;
    let (a_qdd, al_qdd) = twist(q, qdd)?;
    let h = 1e-6;
    let (mut qp, mut qm) = (*q, *q);
    for i in 0..q.len() {
        qp[i] += h * qd[i];
        qm[i] -= h * qd[i];
    }
    let (vp, wp) = twist(&qp, qd)?;
    let (vm, wm) = twist(&qm, qd)?;
    let acc = a_qdd + (vp - vm) / (2.0 * h);
    let alpha_world = al_qdd + (wp - wm) / (2.0 * h);
    let rt = orientation.inverse();
    // Body frame: ω_b = Rᵀ ω; d/dt(Rᵀ ω) = Rᵀ ω̇ (the ω × ω term vanishes).
    Ok(PaddlePose {
        t,
        position: pose.paddle_position,
        velocity: v,
        acceleration: acc,
        orientation,
        angular_velocity: rt * w,
        angular_acceleration: rt * alpha_world,
    })
}

/// IK at the impact for the paddle state `(position, orientation's normal, velocity)` at
/// `t_i`: from `guess` alone when given (a neighbouring candidate's solution), falling back
/// to the multi-start search (previous solution, rest posture, 32 seeded starts) when that
/// fails; the checked joint stroke comes with it.
pub fn solve(
    arm: &Arm,
    position: &Vector3<f64>,
    orientation: &Rotation3<f64>,
    velocity: &Vector3<f64>,
    t_i: f64,
    guess: Option<&JointVec>,
) -> Result<ImpactSolution, ArmError> {
    let target = ImpactTarget {
        position: *position,
        normal: orientation * Vector3::z(),
        velocity: *velocity,
    };
    let opts = IkOptions::default();
    let robot = arm.robot();
    if let Some(g) = guess
        && let Ok(s) = robot.impact_near(&target, t_i, g, &opts)
        && s.stroke.is_some()
    {
        return Ok(s);
    }
    robot.impact(&target, t_i, guess, &opts)
}

/// The joint plan from an impact solution: the table check along the motion and the
/// paddle's body angular velocity at the impact.
pub fn joint_plan(arm: &Arm, solution: &ImpactSolution) -> Result<JointPlan, Error> {
    let robot = arm.robot();
    // `Robot::impact` always returns the checked stroke (its cost is the stroke's).
    let Some(stroke) = solution.stroke else {
        return Err(Error::Internal {
            what: "the arm's impact solution carries no joint stroke".into(),
        });
    };
    let end = stroke.end_time();
    let count = (end / TABLE_CHECK_STEP).ceil() as usize;
    let mut clearance: Option<(f64, f64)> = None;
    for k in 0..=count {
        let t = (k as f64 * TABLE_CHECK_STEP).min(end);
        let (q, _, _) = stroke.sample(t);
        let p = robot.chain().fk(q.as_slice())?.paddle_position;
        if table::over_table(&p) {
            let h = p.z - table::TOP_Z;
            if clearance.is_none_or(|(c, _)| h < c) {
                clearance = Some((h, t));
            }
        }
    }
    if let Some((h, t)) = clearance
        && h < 0.0
    {
        return Err(Error::PaddleBelowTable { time: t, depth: -h });
    }
    let pose = robot.chain().fk(solution.state.q.as_slice())?;
    let orientation = paddle_orientation(robot, &pose);
    let jac = robot
        .chain()
        .jacobian(solution.state.q.as_slice(), JacobianPoint::Paddle)?;
    let mut w = Vector3::zeros();
    for (i, qd) in solution.state.qd.as_slice().iter().enumerate() {
        w += Vector3::new(jac[(3, i)], jac[(4, i)], jac[(5, i)]) * *qd;
    }
    Ok(JointPlan {
        arm: arm.clone(),
        solution: *solution,
        stroke,
        paddle_angular_velocity: orientation.inverse() * w,
        table_clearance: clearance.map(|(height, time)| TableClearance { height, time }),
    })
}

/// How the arm-aware workspace selection solves the impact IK along its candidate times
/// (every candidate first tries the neighbouring solution: the feasible candidate nearest
/// in time, from the candidate before it or the best so far).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ArmSearch {
    /// Continuation (default): where the neighbour's warm start fails, the multi-start
    /// search runs unless an earlier multi-start proves the candidate out of reach. The
    /// distance from a target to the arm's reachable set is 1-Lipschitz in the target, so a
    /// target `p` at most half the last search's closest distance `d` from that search's
    /// target `p_m` is at least `d − |p − p_m| ≥ d / 2` out of reach and is not searched
    /// again. (The reachable set is that of the pose with the target normal; between
    /// neighbouring candidates the normal turns by hundredths of a radian, which the
    /// factor 1/2 covers.) Near the reachable set (`d` below twice the target's motion
    /// between candidates) every candidate is searched.
    #[default]
    Continuation,
    /// The full multi-start search at every candidate the warm start misses (the first
    /// implementation; kept to compare against).
    MultiStartOnEveryMiss,
}

/// How far a failed candidate is from being strikable, for ranking the misses: first the
/// kind — a limit exceeded (the pose and velocity are reached) before a singular velocity
/// before a pose out of reach —, then the size — a limit's excess relative to the limit
/// (the joint's range for a position, its limit for a velocity or an acceleration), the
/// velocity residual relative to the target speed, the distance in m.
pub fn miss_rank(robot: &Robot, error: &ArmError, speed: f64) -> (u8, f64) {
    let joint = |name: &arm_kinematics::Name| {
        robot
            .chain()
            .joints()
            .iter()
            .position(|j| j.name() == *name)
    };
    match error {
        ArmError::JointLimit { joint: n, excess } => {
            let scale = joint(n).map_or(1.0, |i| {
                let j = &robot.chain().joints()[i];
                j.upper() - j.lower()
            });
            (0, excess / scale)
        }
        ArmError::VelocityLimit { joint: n, excess } => {
            let scale = joint(n).map_or(1.0, |i| robot.chain().joints()[i].velocity_limit());
            (0, excess / scale)
        }
        ArmError::AccelerationLimit { joint: n, excess } => {
            let scale = joint(n).map_or(1.0, |i| robot.acceleration_limits()[i]);
            (0, excess / scale)
        }
        ArmError::Singular {
            velocity_residual, ..
        } => (1, velocity_residual / speed.max(1e-9)),
        ArmError::Unreachable { distance, .. } => (2, *distance),
        _ => (3, f64::INFINITY),
    }
}

/// The impact IK along the workspace selection's candidate times ([`ArmSearch`]): the
/// warm starts, the multi-start bound and the closest miss. Allocates nothing.
pub(crate) struct CandidateSearch<'a> {
    arm: &'a Arm,
    mode: ArmSearch,
    /// The last feasible candidate: time, configuration.
    last_ok: Option<(f64, JointVec)>,
    /// The feasible candidate of least cost: time, cost, configuration.
    best: Option<(f64, f64, JointVec)>,
    /// The last multi-start that found the target out of reach: its target and distance
    /// and normal angle.
    out_of_reach: Option<(Vector3<f64>, f64, f64)>,
    /// The closest miss among the searched candidates: rank, time, error.
    closest: Option<((u8, f64), f64, ArmError)>,
}

impl<'a> CandidateSearch<'a> {
    pub(crate) fn new(arm: &'a Arm, mode: ArmSearch) -> Self {
        Self {
            arm,
            mode,
            last_ok: None,
            best: None,
            out_of_reach: None,
            closest: None,
        }
    }

    /// The configuration of the chosen candidate (the best), the final IK's warm start.
    pub(crate) fn best_configuration(&self) -> Option<JointVec> {
        self.best.map(|b| b.2)
    }

    /// The closest miss: its time and why (`None` if no candidate was searched).
    pub(crate) fn closest_miss(&self) -> Option<(f64, ArmError)> {
        self.closest.map(|c| (c.1, c.2))
    }

    /// The stroke cost of the impact at `t_i` with the paddle state `(position,
    /// orientation's normal, velocity)`, or why the arm cannot strike there.
    pub(crate) fn eval(
        &mut self,
        position: &Vector3<f64>,
        orientation: &Rotation3<f64>,
        velocity: &Vector3<f64>,
        t_i: f64,
    ) -> Result<f64, ArmError> {
        let target = ImpactTarget {
            position: *position,
            normal: orientation * Vector3::z(),
            velocity: *velocity,
        };
        let opts = IkOptions::default();
        let robot = self.arm.robot();
        // The neighbour: the feasible candidate nearest in time.
        let guess = match (self.last_ok, self.best) {
            (Some((tl, ql)), Some((tb, _, qb))) => Some(if (tl - t_i).abs() <= (tb - t_i).abs() {
                ql
            } else {
                qb
            }),
            (Some((_, q)), None) | (None, Some((_, _, q))) => Some(q),
            (None, None) => None,
        };
        let warm = guess.and_then(|g| {
            robot
                .impact_near(&target, t_i, &g, &opts)
                .ok()
                .filter(|s| s.stroke.is_some())
        });
        let result = match warm {
            Some(s) => Ok(s),
            None => {
                if self.mode == ArmSearch::Continuation
                    && let Some((p_m, d, angle)) = self.out_of_reach
                {
                    let moved = (position - p_m).norm();
                    if moved < 0.5 * d {
                        return Err(ArmError::Unreachable {
                            distance: d - moved,
                            normal_angle: angle,
                        });
                    }
                }
                let r = robot.impact(&target, t_i, guess.as_ref(), &opts);
                self.out_of_reach = match r {
                    Err(ArmError::Unreachable {
                        distance,
                        normal_angle,
                    }) => Some((*position, distance, normal_angle)),
                    _ => None,
                };
                r
            }
        };
        match result {
            Ok(s) => {
                self.out_of_reach = None;
                self.last_ok = Some((t_i, s.state.q));
                if self.best.is_none_or(|b| s.cost < b.1) {
                    self.best = Some((t_i, s.cost, s.state.q));
                }
                Ok(s.cost)
            }
            Err(e) => {
                let rank = miss_rank(robot, &e, velocity.norm());
                if self
                    .closest
                    .is_none_or(|c| rank.0 < c.0.0 || (rank.0 == c.0.0 && rank.1 < c.0.1))
                {
                    self.closest = Some((rank, t_i, e));
                }
                Err(e)
            }
        }
    }
}

/// One command tick of the SE(3) plan's tracking ([`track_plan`]): the joint state reached
/// and commanded, and the arm's paddle against the plan's there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSample {
    /// Time, s.
    pub t: f64,
    /// Joint positions reached (rad or m).
    pub q: JointVec,
    /// Joint velocities commanded (rad/s or m/s).
    pub qd: JointVec,
    /// |p(q) − p_plan(t)|, m.
    pub position_error: f64,
    /// Angle between the arm's paddle normal and the plan's, rad.
    pub normal_error: f64,
    /// |J_v(q) q̇ − ṗ_plan(t)| of the paddle centre, m/s.
    pub velocity_error: f64,
}

/// Tracks the plan's SE(3) paddle trajectory (`motion`: the optimal arc and the
/// constant-velocity hold) from t = 0 to the impact `motion.impact_time` by differential IK
/// on the arm ([`Robot::track`]: damped least squares on the centre and the normal,
/// null-space motion towards the rest posture and away from the limits) from the arm's
/// start posture, calling `on_sample` at every command tick (the last at or before t_i).
/// The report's margins say whether the tracked motion is within the joint limits (they
/// are not enforced). The alternative to the joint-space plan ([`JointPlan`]); allocates
/// nothing.
pub fn track_plan(
    arm: &Arm,
    motion: &crate::stroke::PaddleMotion,
    opts: &arm_kinematics::TrackOptions,
    mut on_sample: impl FnMut(&TrackSample),
) -> Result<arm_kinematics::TrackReport, Error> {
    let robot = arm.robot();
    let chain = robot.chain();
    // The plan's paddle frame: the arm's paddle frame is the tip frame turned onto the
    // mount's normal (`paddle_orientation`), whose z is the normal; the tracker steers the
    // normal and leaves the roll about it free, as the rebound does.
    let mut motion_error: Option<Error> = None;
    let nan = arm_kinematics::PaddleReference {
        position: Vector3::repeat(f64::NAN),
        velocity: Vector3::zeros(),
        orientation: Rotation3::identity(),
        angular_velocity: Vector3::zeros(),
    };
    let mut sample_error: Option<ArmError> = None;
    let report = robot.track(
        0.0,
        motion.impact_time,
        |t| match motion.eval(t) {
            Ok(p) => arm_kinematics::PaddleReference {
                position: p.position,
                velocity: p.velocity,
                orientation: p.orientation,
                angular_velocity: p.angular_velocity,
            },
            Err(e) => {
                motion_error.get_or_insert(e);
                nan
            }
        },
        opts,
        |t, q, qd| {
            let (Ok(reference), Ok(pose), Ok((v, _))) = (
                motion.eval(t),
                chain.fk(q.as_slice()),
                chain.paddle_twist(q.as_slice(), qd.as_slice()),
            ) else {
                sample_error.get_or_insert(ArmError::BadInput {
                    field: "tracking",
                    what: "forward kinematics failed at a tick",
                    value: t,
                });
                return;
            };
            on_sample(&TrackSample {
                t,
                q: *q,
                qd: *qd,
                position_error: (pose.paddle_position - reference.position).norm(),
                normal_error: pose.paddle_normal.angle(&reference.normal()),
                velocity_error: (v - reference.velocity).norm(),
            });
        },
    );
    if let Some(e) = motion_error {
        return Err(e);
    }
    if let Some(e) = sample_error {
        return Err(e.into());
    }
    Ok(report?)
}

/// The sampling step of the paddle-limit check along the joint plan, s: the arm's paddle
/// speed, acceleration and angular speed are functions of the joint cubics through forward
/// kinematics, with no closed-form extremum; a sampled maximum of a smooth f misses the true
/// one by at most |f''| h² / 8 (1.25e-7 |f''| at 1 ms).
pub const LIMIT_CHECK_STEP: f64 = 1e-3;

/// Checks the arm's paddle (forward kinematics of the joint plan, [`JointPlan::paddle_at`])
/// against `limits` from t = 0 to `t_end` (the impact plus the constant-velocity time δ, as
/// for the free paddle), sampled every [`LIMIT_CHECK_STEP`] (and at `t_end`): the first limit
/// exceeded (speed, acceleration, angular speed in that order) is [`Error::Infeasible`] with
/// its sampled peak and when.
pub fn check_paddle_limits(
    plan: &JointPlan,
    t_end: f64,
    limits: &crate::impact::PaddleLimits,
) -> Result<(), Error> {
    use crate::impact::LimitedQuantity;
    if limits.is_unlimited() {
        return Ok(());
    }
    let count = (t_end / LIMIT_CHECK_STEP).ceil().max(0.0) as usize;
    // (peak, time) of speed, acceleration, angular speed.
    let mut peaks = [(0.0_f64, 0.0_f64); 3];
    for k in 0..=count {
        let t = (k as f64 * LIMIT_CHECK_STEP).min(t_end);
        let p = plan.paddle_at(t)?;
        for (peak, v) in peaks.iter_mut().zip([
            p.velocity.norm(),
            p.acceleration.norm(),
            p.angular_velocity.norm(),
        ]) {
            if v > peak.0 {
                *peak = (v, t);
            }
        }
    }
    for ((quantity, limit), (peak, time)) in [
        (LimitedQuantity::Speed, limits.max_speed),
        (LimitedQuantity::Acceleration, limits.max_acceleration),
        (LimitedQuantity::AngularSpeed, limits.max_angular_speed),
    ]
    .into_iter()
    .zip(peaks)
    {
        if peak > limit {
            return Err(Error::Infeasible {
                quantity,
                peak,
                limit,
                time,
            });
        }
    }
    Ok(())
}
