//! The JSON outputs (a public interface: fields are only ever added, never renamed).
//! Times are on the scenario's clock (t = 0 at the ball state, or the track's clock);
//! matrices are arrays of rows; units SI.

use nalgebra::{Rotation3, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use batting_planner::Error;
use batting_planner::plan::Plan;

/// The version of every output format.
pub const FORMAT_VERSION: u32 = 1;

/// Number of samples of the optimal arc in `trajectory.samples` (both ends included).
pub const TRAJECTORY_SAMPLES: usize = 101;
/// Default rate of `command.samples`, Hz.
pub const DEFAULT_COMMAND_RATE_HZ: f64 = 1000.0;
/// The most command samples a plan output holds (a 1 kHz command over 200 s).
pub const MAX_COMMAND_SAMPLES: usize = 200_000;
/// The commanded motion runs until this long after t_i + δ, s.
pub const COMMAND_TAIL: f64 = 0.1;

/// A vector as the JSON array `[x, y, z]`.
pub fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(r: &Rotation3<f64>) -> [[f64; 3]; 3] {
    let m = r.matrix();
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// `plan --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanOutput {
    /// Output format version (1).
    pub format_version: u32,
    /// Which clock the times are on: `"scenario"` (t = 0 at the scenario's ball state).
    pub clock: String,
    /// The ball at the impact.
    pub impact: ImpactOut,
    /// The paddle at the impact.
    pub paddle: PaddleOut,
    /// The optimal arc.
    pub trajectory: TrajectoryOut,
    /// The whole commanded motion.
    pub command: CommandOut,
    /// The plan's predictions of itself.
    pub checks: ChecksOut,
    /// Wall-clock time of each stage, µs (absent with `--no-timing`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing_us: Option<TimingOut>,
    /// With a robot: the joint-space plan the arm executes (absent without one). `paddle`
    /// and `command` are then its forward kinematics; `trajectory` is the SE(3) paddle
    /// plan it replaces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joints: Option<JointsOut>,
    /// With a robot: the SE(3) paddle plan (`trajectory`) tracked by differential IK from
    /// the arm's start to the impact at the command rate — the alternative to `joints`,
    /// reported for comparison (its limit margins say whether the arm could execute it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_tracking: Option<JointTrackingOut>,
    /// The incoming ball's estimate from its track, for a scenario whose spin is
    /// `"estimate"` (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ball_estimate: Option<BallEstimateOut>,
}

/// The joint-space plan: a cubic per joint from the start state at t = 0 to the impact
/// state at t_i, then a cubic follow-through to rest. Vectors are in chain order (`names`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct JointsOut {
    /// The URDF names of the moving joints from `base_link` to `tip_link`, in chain order
    /// (the order of `acceleration_limits`, `rest` and `start`).
    pub names: Vec<String>,
    /// The joint state at t_i.
    pub impact: JointStateOut,
    /// Sample times at the command rate, from 0 to the first sample at rest, s.
    pub t: Vec<f64>,
    /// Positions at `t`, rad or m (one row per sample).
    pub q: Vec<Vec<f64>>,
    /// Velocities at `t`, rad/s or m/s.
    pub qd: Vec<Vec<f64>>,
    /// Accelerations at `t`, rad/s² or m/s².
    pub qdd: Vec<Vec<f64>>,
    /// The cubics' coefficients.
    pub cubics: CubicsOut,
    /// The impact IK's residuals.
    pub ik_residuals: IkResidualsOut,
    /// The paddle's angular velocity at t_i, body frame, rad/s (the arm's; it moves the
    /// contact point's velocity when contact is off-centre).
    pub paddle_angular_velocity: [f64; 3],
    /// √det(J_v J_vᵀ) of the paddle centre's linear Jacobian at the impact.
    pub manipulability: f64,
    /// Σ w_j ∫q̈_j² over [0, t_i] (w = 1 for revolute joints, 1/ℓ² with ℓ = 1 m for
    /// prismatic ones).
    pub stroke_cost: f64,
    /// The same over the follow-through.
    pub follow_cost: f64,
    /// The smallest distance to each kind of joint limit over the whole motion.
    pub margins: MarginsOut,
    /// The lowest paddle-centre height above the table top while over the table, m, and
    /// when, s (null: never over the table); sampled every 1 ms.
    pub table_clearance: Option<[f64; 2]>,
}

/// A joint state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct JointStateOut {
    /// Positions, rad or m.
    pub q: Vec<f64>,
    /// Velocities, rad/s or m/s.
    pub qd: Vec<f64>,
}

/// The cubics q_j(τ) = c0 + c1 τ + c2 τ² + c3 τ³ per joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CubicsOut {
    /// The strokes on [0, t_i], τ = t.
    pub stroke: Vec<[f64; 4]>,
    /// The follow-throughs on [0, follow_duration], τ = t − t_i.
    pub follow: Vec<[f64; 4]>,
    /// Follow-through duration, s (the shortest within the acceleration limits).
    pub follow_duration: f64,
}

/// The impact IK's residuals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct IkResidualsOut {
    /// |p(q) − p*|, m.
    pub position: f64,
    /// Angle between the paddle normal and the planned one, rad.
    pub normal_angle: f64,
    /// |J_v q̇ − v*|, m/s.
    pub velocity: f64,
}

/// The margins to the joint limits over the whole motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct MarginsOut {
    /// To the position limits (rad or m).
    pub position: MarginOut,
    /// To the velocity limits.
    pub velocity: MarginOut,
    /// To the acceleration limits.
    pub acceleration: MarginOut,
}

/// The smallest margin to one kind of limit, and where.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct MarginOut {
    /// The margin (unit of the joint; null if unbounded, e.g. a continuous joint).
    pub margin: Option<f64>,
    /// The joint where it is smallest.
    pub joint: String,
}

impl JointsOut {
    /// The joint plan sampled at `rate_hz` from 0 to the first sample at rest.
    pub fn new(j: &batting_planner::arm::JointPlan, rate_hz: f64) -> Self {
        let names: Vec<String> = j.joint_names().map(|n| n.as_str().to_string()).collect();
        let st = &j.stroke;
        let n = st.dof();
        let end = st.end_time();
        let dt = 1.0 / rate_hz;
        let count = (end / dt).ceil() as usize;
        let (mut t, mut q, mut qd, mut qdd) = (
            Vec::with_capacity(count + 1),
            Vec::with_capacity(count + 1),
            Vec::with_capacity(count + 1),
            Vec::with_capacity(count + 1),
        );
        for k in 0..=count {
            let tk = k as f64 * dt;
            let (a, b, c) = st.sample(tk);
            t.push(tk);
            q.push(a.as_slice().to_vec());
            qd.push(b.as_slice().to_vec());
            qdd.push(c.as_slice().to_vec());
        }
        let margin = |m: &arm_kinematics::Margin| MarginOut {
            margin: m.margin.is_finite().then_some(m.margin),
            joint: names.get(m.joint).cloned().unwrap_or_default(),
        };
        let s = &j.solution;
        Self {
            impact: JointStateOut {
                q: s.state.q.as_slice().to_vec(),
                qd: s.state.qd.as_slice().to_vec(),
            },
            t,
            q,
            qd,
            qdd,
            cubics: CubicsOut {
                stroke: st.stroke[..n].iter().map(|c| c.c).collect(),
                follow: st.follow[..n].iter().map(|c| c.c).collect(),
                follow_duration: st.follow_duration,
            },
            ik_residuals: IkResidualsOut {
                position: s.position_residual,
                normal_angle: s.normal_residual,
                velocity: s.velocity_residual,
            },
            paddle_angular_velocity: v3(&j.paddle_angular_velocity),
            manipulability: s.manipulability,
            stroke_cost: st.stroke_cost,
            follow_cost: st.follow_cost,
            margins: MarginsOut {
                position: margin(&st.margins.position),
                velocity: margin(&st.margins.velocity),
                acceleration: margin(&st.margins.acceleration),
            },
            table_clearance: j.table_clearance.map(|c| [c.height, c.time]),
            names,
        }
    }
}

/// The SE(3) paddle plan tracked on the arm by differential IK (damped least squares on the
/// paddle centre and normal, λ = 1e-3; feedback gains 50/s; null-space motion towards the
/// rest posture and away from the limits), from t = 0 to the last tick at or before t_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct JointTrackingOut {
    /// The tracker's rate (the command rate), Hz.
    pub rate_hz: f64,
    /// Tick times, s.
    pub t: Vec<f64>,
    /// Joint positions reached at `t` (chain order, as `joints.names`), rad or m.
    pub q: Vec<Vec<f64>>,
    /// Joint velocities commanded at `t`, rad/s or m/s.
    pub qd: Vec<Vec<f64>>,
    /// |p(q) − p_plan| of the paddle centre at `t`, m.
    pub position_error: Vec<f64>,
    /// Angle between the arm's paddle normal and the plan's at `t`, rad.
    pub orientation_error: Vec<f64>,
    /// |J_v q̇ − ṗ_plan| of the paddle centre at `t`, m/s.
    pub velocity_error: Vec<f64>,
    /// The largest of each error over the ticks.
    pub max_error: TrackingErrorOut,
    /// The errors at the last tick (at the impact, to within one tick).
    pub impact_error: TrackingErrorOut,
    /// The smallest distance to each kind of joint limit over the ticks (negative: the
    /// tracked motion exceeds that limit; acceleration from successive commanded
    /// velocities).
    pub limit_margins: MarginsOut,
}

/// Tracking errors of the paddle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TrackingErrorOut {
    /// Centre position, m.
    pub position: f64,
    /// Normal angle, rad.
    pub orientation: f64,
    /// Centre velocity, m/s.
    pub velocity: f64,
}

impl JointTrackingOut {
    /// Tracks `motion` (the plan's SE(3) trajectory) on the joint plan's arm at `rate_hz`
    /// (1 Hz to 100 kHz, the tracker's range).
    pub fn new(
        j: &batting_planner::arm::JointPlan,
        motion: &batting_planner::stroke::PaddleMotion,
        rate_hz: f64,
    ) -> Result<Self, Error> {
        let opts = arm_kinematics::TrackOptions {
            rate: rate_hz,
            ..Default::default()
        };
        let mut out = Self {
            rate_hz,
            t: Vec::new(),
            q: Vec::new(),
            qd: Vec::new(),
            position_error: Vec::new(),
            orientation_error: Vec::new(),
            velocity_error: Vec::new(),
            max_error: TrackingErrorOut {
                position: 0.0,
                orientation: 0.0,
                velocity: 0.0,
            },
            impact_error: TrackingErrorOut {
                position: 0.0,
                orientation: 0.0,
                velocity: 0.0,
            },
            limit_margins: MarginsOut {
                position: MarginOut {
                    margin: None,
                    joint: String::new(),
                },
                velocity: MarginOut {
                    margin: None,
                    joint: String::new(),
                },
                acceleration: MarginOut {
                    margin: None,
                    joint: String::new(),
                },
            },
        };
        let rep = batting_planner::arm::track_plan(&j.arm, motion, &opts, |s| {
            out.t.push(s.t);
            out.q.push(s.q.as_slice().to_vec());
            out.qd.push(s.qd.as_slice().to_vec());
            out.position_error.push(s.position_error);
            out.orientation_error.push(s.normal_error);
            out.velocity_error.push(s.velocity_error);
            let m = &mut out.max_error;
            m.position = m.position.max(s.position_error);
            m.orientation = m.orientation.max(s.normal_error);
            m.velocity = m.velocity.max(s.velocity_error);
            out.impact_error = TrackingErrorOut {
                position: s.position_error,
                orientation: s.normal_error,
                velocity: s.velocity_error,
            };
        })?;
        let names: Vec<String> = j.joint_names().map(|n| n.as_str().to_string()).collect();
        let margin = |m: &arm_kinematics::Margin| MarginOut {
            margin: m.margin.is_finite().then_some(m.margin),
            joint: names.get(m.joint).cloned().unwrap_or_default(),
        };
        out.limit_margins = MarginsOut {
            position: margin(&rep.margins.position),
            velocity: margin(&rep.margins.velocity),
            acceleration: margin(&rep.margins.acceleration),
        };
        Ok(out)
    }
}

/// The state and spin estimated from a track, at its last measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BallEstimateOut {
    /// When the estimate holds (the last measurement), s.
    pub time: f64,
    /// The estimated spin, rad/s (the ball's spin the plan uses).
    pub spin: [f64; 3],
    /// Its 1σ per component, rad/s.
    pub spin_sigma: [f64; 3],
    /// Spin directions the track leaves to the prior (their σ is at least half the
    /// prior's): the component along the flight is the usual one.
    pub weak_spin_axes: Vec<WeakAxisOut>,
    /// The position's 1σ per component at `time`, m.
    pub position_sigma: [f64; 3],
    /// Measurements rejected as outliers.
    pub rejected: usize,
    /// Table bounces of the fitted flight within the track.
    pub bounces: usize,
    /// RMS of the accepted position residuals, m.
    pub position_rms: f64,
}

/// A spin direction the data does not determine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct WeakAxisOut {
    /// Unit vector.
    pub axis: [f64; 3],
    /// Posterior σ along it, rad/s.
    pub sigma: f64,
}

/// The ball at the impact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ImpactOut {
    /// t_i, s.
    pub time: f64,
    /// p_B^i, m.
    pub ball_position: [f64; 3],
    /// v⁻, m/s.
    pub ball_velocity_before: [f64; 3],
    /// ω⁻, rad/s.
    pub ball_spin_before: [f64; 3],
    /// v⁺, m/s.
    pub ball_velocity_after: [f64; 3],
    /// ω⁺, rad/s.
    pub ball_spin_after: [f64; 3],
}

impl ImpactOut {
    /// The impact of a plan.
    pub fn from_plan(plan: &Plan) -> Self {
        let i = &plan.impact;
        Self {
            time: i.time,
            ball_position: v3(&i.ball_position),
            ball_velocity_before: v3(&i.ball_velocity_before),
            ball_spin_before: v3(&i.ball_spin_before),
            ball_velocity_after: v3(&i.ball_velocity_after),
            ball_spin_after: v3(&i.ball_spin_after),
        }
    }
}

/// The paddle at t_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PaddleOut {
    /// p_P^i, m.
    pub position: [f64; 3],
    /// R_P^i, rows.
    pub orientation: [[f64; 3]; 3],
    /// v_P^i, m/s.
    pub velocity: [f64; 3],
}

/// The optimal arc over [start_time, end_time] = [0, t_i − ε].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TrajectoryOut {
    /// s.
    pub start_time: f64,
    /// s.
    pub end_time: f64,
    /// Which BVP solver produced it: `"closed-form"`, `"shooting"` or `"collocation"`.
    pub solver: String,
    /// Unweighted cost parts.
    pub cost: CostOut,
    /// The Euler-angle baseline's cost (Sec. 6.3), where its boundary conditions are
    /// representable; else null.
    pub euler_baseline_cost: Option<RotationalCostOut>,
    /// Evenly spaced samples, both ends included.
    pub samples: Vec<TrajectorySample>,
}

/// Cost parts of J, eq. (12).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CostOut {
    /// ∫|ω̇|² dt, rad²/s³.
    pub rotational: f64,
    /// ∫|p̈|² dt, m²/s³.
    pub translational: f64,
}

/// A rotational cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RotationalCostOut {
    /// ∫|ω̇|² dt, rad²/s³.
    pub rotational: f64,
}

/// One sample of the arc.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TrajectorySample {
    /// s.
    pub t: f64,
    /// m.
    pub position: [f64; 3],
    /// Rows.
    pub orientation: [[f64; 3]; 3],
    /// World-frame ṗ, m/s.
    pub velocity: [f64; 3],
    /// Body-frame ω (eq. 1d), rad/s.
    pub angular_velocity: [f64; 3],
}

/// The commanded motion a robot controller would track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CommandOut {
    /// Hz.
    pub rate_hz: f64,
    /// From 0 to t_i + δ + 0.1 s (on an arm, to the end of the follow-through if later).
    pub samples: Vec<CommandSample>,
}

/// One commanded state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct CommandSample {
    /// s.
    pub t: f64,
    /// m.
    pub position: [f64; 3],
    /// World frame, m/s.
    pub velocity: [f64; 3],
    /// World frame, m/s².
    pub acceleration: [f64; 3],
    /// Rows.
    pub orientation: [[f64; 3]; 3],
    /// Body frame, rad/s.
    pub angular_velocity: [f64; 3],
    /// Body frame, rad/s².
    pub angular_acceleration: [f64; 3],
}

/// The plan's predictions of itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ChecksOut {
    /// Where the returned ball's centre comes down to the target height, m.
    pub landing_position: [f64; 3],
    /// When, s.
    pub landing_time: f64,
    /// Ball bottom over the net top at x = 1.37 m, m (null: never crosses).
    pub net_clearance: Option<f64>,
    /// Whether it lands on the opponent's half.
    pub lands_on_opponent_court: bool,
    /// Closest approach of the incoming ball's surface to the paddle disc over the arc, m
    /// (null when the ball's known flight starts after the arc ends).
    pub early_contact_clearance: Option<f64>,
}

/// Stage times, µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TimingOut {
    /// Forward solution.
    pub forward: f64,
    /// Backward solution.
    pub backward: f64,
    /// Reset-map inverse.
    pub reset_inverse: f64,
    /// Trajectory BVP.
    pub trajectory: f64,
    /// Whole plan.
    pub total: f64,
}

/// How to render a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputOptions {
    /// Command sample rate, Hz (> 0).
    pub command_rate_hz: f64,
    /// Whether to include `timing_us`.
    pub timing: bool,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            command_rate_hz: DEFAULT_COMMAND_RATE_HZ,
            timing: true,
        }
    }
}

impl PlanOutput {
    /// Renders a plan (allocates: output formatting is outside the planning path).
    pub fn new(plan: &Plan, opts: &OutputOptions) -> Result<Self, Error> {
        if !(opts.command_rate_hz.is_finite()
            && opts.command_rate_hz > 0.0
            && opts.command_rate_hz <= 1e6)
        {
            return Err(Error::InvalidField {
                field: "rate",
                reason: format!("{} Hz must lie in (0, 1e6]", opts.command_rate_hz),
            });
        }
        let traj = &plan.motion.trajectory;
        let (ta, tb) = (traj.t_a(), traj.t_b());
        let mut samples = Vec::with_capacity(TRAJECTORY_SAMPLES);
        for k in 0..TRAJECTORY_SAMPLES {
            let t = if k + 1 == TRAJECTORY_SAMPLES {
                tb
            } else {
                ta + (tb - ta) * k as f64 / (TRAJECTORY_SAMPLES - 1) as f64
            };
            let s = traj.eval(t)?;
            samples.push(TrajectorySample {
                t,
                position: v3(&s.position),
                orientation: rows(&s.orientation),
                velocity: v3(&s.velocity),
                angular_velocity: v3(&s.angular_velocity),
            });
        }
        let mut t_end = plan.impact.time + plan.motion.delta + COMMAND_TAIL;
        if let Some(j) = &plan.joints {
            t_end = t_end.max(j.stroke.end_time());
        }
        let dt = 1.0 / opts.command_rate_hz;
        let n = (t_end / dt).floor();
        if !(n.is_finite() && n < MAX_COMMAND_SAMPLES as f64) {
            return Err(Error::InvalidField {
                field: "parameters.delta",
                reason: format!(
                    "the commanded motion to t_i + delta + {COMMAND_TAIL} s = {t_end:e} s at \
                     {} Hz needs {n:e} samples; at most {MAX_COMMAND_SAMPLES} are written",
                    opts.command_rate_hz
                ),
            });
        }
        let n = n as usize;
        let mut cmd = Vec::with_capacity(n + 2);
        for k in 0..=n {
            let t = k as f64 * dt;
            // On an arm the command is the forward kinematics of the joint plan.
            let s = match &plan.joints {
                Some(j) => j.paddle_at(t)?,
                None => plan.motion.eval(t)?,
            };
            cmd.push(CommandSample {
                t,
                position: v3(&s.position),
                velocity: v3(&s.velocity),
                acceleration: v3(&s.acceleration),
                orientation: rows(&s.orientation),
                angular_velocity: v3(&s.angular_velocity),
                angular_acceleration: v3(&s.angular_acceleration),
            });
        }
        let cost = traj.cost();
        let start = traj.eval(ta)?;
        let end = traj.eval(tb)?;
        let euler = se3_geodesic::euler_baseline(&boundary(&start), &boundary(&end), ta, tb)
            .ok()
            .map(|e| RotationalCostOut {
                rotational: e.cost().rotational,
            });
        let c = &plan.checks;
        let i = &plan.impact;
        let out = Self {
            format_version: FORMAT_VERSION,
            clock: "scenario".into(),
            impact: ImpactOut {
                time: i.time,
                ball_position: v3(&i.ball_position),
                ball_velocity_before: v3(&i.ball_velocity_before),
                ball_spin_before: v3(&i.ball_spin_before),
                ball_velocity_after: v3(&i.ball_velocity_after),
                ball_spin_after: v3(&i.ball_spin_after),
            },
            paddle: PaddleOut {
                position: v3(&plan.paddle.position),
                orientation: rows(&plan.paddle.orientation),
                velocity: v3(&plan.paddle.velocity),
            },
            trajectory: TrajectoryOut {
                start_time: ta,
                end_time: tb,
                solver: match traj.solver() {
                    se3_geodesic::SolverUsed::ClosedForm => "closed-form",
                    se3_geodesic::SolverUsed::Shooting => "shooting",
                    se3_geodesic::SolverUsed::Collocation => "collocation",
                }
                .into(),
                cost: CostOut {
                    rotational: cost.rotational,
                    translational: cost.translational,
                },
                euler_baseline_cost: euler,
                samples,
            },
            command: CommandOut {
                rate_hz: opts.command_rate_hz,
                samples: cmd,
            },
            checks: ChecksOut {
                landing_position: v3(&c.landing_position),
                landing_time: c.landing_time,
                net_clearance: c.net_clearance,
                lands_on_opponent_court: c.lands_on_opponent_court,
                early_contact_clearance: c
                    .early_contact_clearance
                    .is_finite()
                    .then_some(c.early_contact_clearance),
            },
            timing_us: opts.timing.then_some(TimingOut {
                forward: plan.timing.forward,
                backward: plan.timing.backward,
                reset_inverse: plan.timing.reset_inverse,
                trajectory: plan.timing.trajectory,
                total: plan.timing.total,
            }),
            joints: plan
                .joints
                .as_ref()
                .map(|j| JointsOut::new(j, opts.command_rate_hz)),
            joint_tracking: match &plan.joints {
                Some(j) => Some(JointTrackingOut::new(
                    j,
                    &plan.motion,
                    opts.command_rate_hz.min(1e5),
                )?),
                None => None,
            },
            ball_estimate: plan.ball_estimate.as_ref().map(|e| BallEstimateOut {
                time: e.time,
                spin: e.spin.into(),
                spin_sigma: e.spin_sigma.into(),
                weak_spin_axes: e
                    .weak_spin_axes
                    .iter()
                    .flatten()
                    .map(|a| WeakAxisOut {
                        axis: a.axis.into(),
                        sigma: a.sigma,
                    })
                    .collect(),
                position_sigma: [0, 1, 2].map(|k| e.covariance[(k, k)].sqrt()),
                rejected: e.rejected,
                bounces: e.bounces,
                position_rms: e.position_rms,
            }),
        };
        Ok(out)
    }
}

fn boundary(s: &se3_geodesic::Sample) -> se3_geodesic::BoundaryState {
    se3_geodesic::BoundaryState {
        position: s.position,
        velocity: s.velocity,
        orientation: s.orientation,
        angular_velocity: s.angular_velocity,
    }
}
