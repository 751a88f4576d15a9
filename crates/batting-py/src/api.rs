//! Every item of the workspace's crates that the package uses, and nothing else: the rest
//! of this crate speaks only to this module. Re-pointing the package to other crate
//! boundaries (or renamed types) changes this file alone.
//!
//! What is here: re-exports of the library's types and functions, thin wrappers over
//! them, and plain-data views (`PlanSummary`, `Pose`, `TrialRecord`, `PlanState`) that
//! copy out of the library's structures what the Python classes show, so that no other
//! module reads a library struct's fields.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

pub use ball_dynamics::BallState;
pub use batting_format::Scenario;
pub use batting_planner::{Error, Plan, PlanRequest};
pub use batting_sim::batch::{BallResult, BatchConfig, Frame};
pub use batting_sim::robustness::{Sigmas, StudyReport, TrialOutcome};

use batting_format::output::{OutputOptions, PlanOutput};
use batting_format::overrides::ParameterOverrides;
use batting_planner::plan::TimedBallState;
use batting_planner::request::{BackwardMethod as Method, ContactModel};
use batting_sim::output::SimulationOutput;
use batting_sim::robustness::{self, StudyConfig};

// The arm's kinematic chain (`batting.Robot`) and the scenario's robot object.
pub use arm_kinematics::{
    ArmError, Chain, ChainSpec, Frame as ArmFrame, JacobianPoint, Joint, JointKind, LoadError,
    MAX_JOINTS, MAX_URDF_BYTES,
};
pub use batting_format::robot::{BasePose, JointStart, PaddleMount, RobotSpec};

/// Default rate of the commanded samples, Hz (the CLI's `--rate` default).
pub const DEFAULT_COMMAND_RATE_HZ: f64 = batting_format::output::DEFAULT_COMMAND_RATE_HZ;
/// The commanded motion runs until this long after t_i + δ, s.
pub const COMMAND_TAIL: f64 = batting_format::output::COMMAND_TAIL;
/// The most samples one output holds.
pub const MAX_COMMAND_SAMPLES: usize = batting_format::output::MAX_COMMAND_SAMPLES;
/// Default flight time of a batch, s.
pub const DEFAULT_FLIGHT_TIME: f64 = batting_sim::batch::DEFAULT_FLIGHT_TIME;
/// The most ball records of a batch.
pub const MAX_RECORDS: usize = batting_sim::batch::MAX_RECORDS;
/// The most trials of a robustness study.
pub const MAX_TRIALS: usize = robustness::MAX_TRIALS;
/// The most measurements of a track.
pub const MAX_TRACK_LEN: usize = batting_planner::request::MAX_TRACK_LEN;
/// Default σ of the robustness study's position, velocity and relative spin draws.
pub const DEFAULT_SIGMAS: (f64, f64, f64) = (
    robustness::DEFAULT_SIGMA_POSITION,
    robustness::DEFAULT_SIGMA_VELOCITY,
    robustness::DEFAULT_SIGMA_SPIN_RELATIVE,
);
/// Default track noise (position m, velocity m/s).
pub const DEFAULT_TRACK_SIGMAS: (f64, f64) = (
    batting_format::scenario::DEFAULT_POSITION_SIGMA,
    batting_format::scenario::DEFAULT_VELOCITY_SIGMA,
);

// ---------------------------------------------------------------- scenario and request

/// A scenario from a JSON value (the scenario's serde schema; unknown fields rejected),
/// with the path of the field where it failed.
pub fn scenario_from_value(v: serde_json::Value) -> Result<Scenario, (String, String)> {
    serde_path_to_error::deserialize::<_, Scenario>(v)
        .map_err(|e| (e.path().to_string(), e.inner().to_string()))
}

/// A scenario from JSON text, with the failing field's path (the CLI's rule).
pub fn scenario_from_json(text: &str) -> Result<Scenario, (String, String)> {
    match Scenario::from_json(text) {
        Ok(s) => Ok(s),
        Err(e) => {
            let mut de = serde_json::Deserializer::from_str(text);
            let path = serde_path_to_error::deserialize::<_, Scenario>(&mut de)
                .err()
                .map(|p| p.path().to_string())
                .unwrap_or_default();
            Err((path, e.to_string()))
        }
    }
}

/// A scenario from TOML text, with the failing field's path.
pub fn scenario_from_toml(text: &str) -> Result<Scenario, (String, String)> {
    match Scenario::from_toml(text) {
        Ok(s) => Ok(s),
        Err(e) => {
            let path = toml::Deserializer::parse(text)
                .ok()
                .and_then(|de| serde_path_to_error::deserialize::<_, Scenario>(de).err())
                .map(|p| p.path().to_string())
                .unwrap_or_default();
            Err((path, e.to_string()))
        }
    }
}

/// The scenario as a JSON value (its serde form).
pub fn scenario_to_value(s: &Scenario) -> Result<serde_json::Value, Error> {
    serde_json::to_value(s).map_err(|e| Error::Parse(e.to_string()))
}

/// Validates every field and builds the planner's request (the one validation of the CLI).
pub fn to_request(s: &Scenario) -> Result<PlanRequest, Error> {
    s.to_request()
}

/// A one-line summary of a scenario for `repr`.
pub fn scenario_summary(s: &Scenario) -> String {
    let ball = if s.ball.track.is_some() {
        format!(
            "track of {} points",
            s.ball.track.as_ref().map_or(0, Vec::len)
        )
    } else {
        "state at t = 0".to_owned()
    };
    let impact = match (&s.impact.time, &s.impact.plane_x, &s.impact.workspace) {
        (Some(t), _, _) => format!("at t = {t} s"),
        (_, Some(x), _) => format!("at plane x = {x} m"),
        (_, _, Some(_)) => "in a workspace".to_owned(),
        _ => "unset".to_owned(),
    };
    let p = s.target.position;
    format!(
        "ball {ball}, impact {impact}, target ({}, {}, {}) m after {} s",
        p[0], p[1], p[2], s.target.flight_time
    )
}

// ---------------------------------------------------------------- plan and simulate

/// Plans a validated request.
pub fn plan(req: &PlanRequest) -> Result<Plan, Error> {
    batting_planner::plan(req)
}

/// Simulates `plan` against the ball of `req`; the report in the CLI's `simulate --json`
/// form.
pub fn simulate(req: &PlanRequest, plan: &Plan) -> Result<serde_json::Value, Error> {
    let r = batting_sim::simulate(req, plan)?;
    serde_json::to_value(SimulationOutput::new(&r)).map_err(|e| Error::Parse(e.to_string()))
}

/// Checks that a value is the CLI's `simulate --json` object (for unpickling).
pub fn simulation_from_value(v: serde_json::Value) -> Result<serde_json::Value, String> {
    let out: SimulationOutput = serde_json::from_value(v).map_err(|e| e.to_string())?;
    serde_json::to_value(out).map_err(|e| e.to_string())
}

/// The CLI's `plan --json` object of a plan (`timing`: with `timing_us`).
pub fn plan_output(plan: &Plan, rate_hz: f64, timing: bool) -> Result<serde_json::Value, Error> {
    let out = PlanOutput::new(
        plan,
        &OutputOptions {
            command_rate_hz: rate_hz,
            timing,
        },
    )?;
    serde_json::to_value(out).map_err(|e| Error::Parse(e.to_string()))
}

/// What the `Plan` class shows, copied out of a plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSummary {
    /// t_i, s.
    pub impact_time: f64,
    /// p_B^i, v⁻, ω⁻, v⁺, ω⁺ (m, m/s, rad/s).
    pub ball: [[f64; 3]; 5],
    /// p_P^i, m.
    pub paddle_position: [f64; 3],
    /// R_P^i, rows.
    pub paddle_orientation: [[f64; 3]; 3],
    /// v_P^i, m/s.
    pub paddle_velocity: [f64; 3],
    /// ω_P at t_i, body frame, rad/s (the commanded motion's).
    pub paddle_angular_velocity: [f64; 3],
    /// ∫|ω̇|², ∫|p̈|² over the arc.
    pub cost: (f64, f64),
    /// Solver of the rotational BVP.
    pub solver: &'static str,
    /// The arc's interval [t_a, t_i − ε], s.
    pub arc: (f64, f64),
    /// The end of the command, t_i + δ + tail, s.
    pub command_end: f64,
    /// Stage times forward, backward, reset inverse, trajectory, total, µs.
    pub timing_us: [f64; 5],
}

fn v3(v: &Vector3<f64>) -> [f64; 3] {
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

fn vec3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn rot(m: &[[f64; 3]; 3]) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_fn(|i, j| m[i][j]))
}

/// The numbers the `Plan` class shows.
pub fn summary(p: &Plan) -> PlanSummary {
    let i = &p.impact;
    let traj = &p.motion.trajectory;
    let cost = traj.cost();
    let w = p
        .motion
        .eval(i.time)
        .map(|s| v3(&s.angular_velocity))
        .unwrap_or([f64::NAN; 3]);
    PlanSummary {
        impact_time: i.time,
        ball: [
            v3(&i.ball_position),
            v3(&i.ball_velocity_before),
            v3(&i.ball_spin_before),
            v3(&i.ball_velocity_after),
            v3(&i.ball_spin_after),
        ],
        paddle_position: v3(&p.paddle.position),
        paddle_orientation: rows(&p.paddle.orientation),
        paddle_velocity: v3(&p.paddle.velocity),
        paddle_angular_velocity: w,
        cost: (cost.rotational, cost.translational),
        solver: match traj.solver() {
            se3_geodesic::SolverUsed::ClosedForm => "closed-form",
            se3_geodesic::SolverUsed::Shooting => "shooting",
            se3_geodesic::SolverUsed::Collocation => "collocation",
        },
        arc: (traj.t_a(), traj.t_b()),
        command_end: i.time + p.motion.delta + COMMAND_TAIL,
        timing_us: [
            p.timing.forward,
            p.timing.backward,
            p.timing.reset_inverse,
            p.timing.trajectory,
            p.timing.total,
        ],
    }
}

/// The plan's own checks: landing point (m), landing time (s), net clearance (m), lands on
/// the opponent's court, early-contact clearance (m; `None`: not computed).
pub fn checks(p: &Plan) -> ([f64; 3], f64, Option<f64>, bool, Option<f64>) {
    let c = &p.checks;
    (
        v3(&c.landing_position),
        c.landing_time,
        c.net_clearance,
        c.lands_on_opponent_court,
        c.early_contact_clearance
            .is_finite()
            .then_some(c.early_contact_clearance),
    )
}

/// The commanded paddle state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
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
    /// Unit quaternion (w, x, y, z) of the orientation, w ≥ 0.
    pub quaternion: [f64; 4],
    /// Body frame, rad/s.
    pub angular_velocity: [f64; 3],
    /// Body frame, rad/s².
    pub angular_acceleration: [f64; 3],
}

/// The commanded state of `p` at `t` (s): arc, constant velocity through the impact, decay.
pub fn eval(p: &Plan, t: f64) -> Result<Pose, Error> {
    let s = p.motion.eval(t)?;
    let q = UnitQuaternion::from_rotation_matrix(&s.orientation);
    let q = if q.w < 0.0 {
        -q.into_inner()
    } else {
        q.into_inner()
    };
    Ok(Pose {
        t,
        position: v3(&s.position),
        velocity: v3(&s.velocity),
        acceleration: v3(&s.acceleration),
        orientation: rows(&s.orientation),
        quaternion: [q.w, q.i, q.j, q.k],
        angular_velocity: v3(&s.angular_velocity),
        angular_acceleration: v3(&s.angular_acceleration),
    })
}

/// A plan's every field, in plain serde form: what a pickled plan carries, so that the
/// unpickled plan is the same plan bit for bit (the arc in `se3_geodesic`'s own serde form).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanState {
    impact_time: f64,
    ball: [[f64; 3]; 5],
    paddle_position: [f64; 3],
    paddle_orientation: [[f64; 3]; 3],
    paddle_velocity: [f64; 3],
    trajectory: se3_geodesic::Trajectory,
    motion_impact_time: f64,
    motion_impact_position: [f64; 3],
    motion_impact_velocity: [f64; 3],
    motion_impact_orientation: [[f64; 3]; 3],
    delta: f64,
    decay_rate: f64,
    landing_position: [f64; 3],
    landing_time: f64,
    net_clearance: Option<f64>,
    lands_on_opponent_court: bool,
    /// `None`: infinite (not computed).
    early_contact_clearance: Option<f64>,
    timing_us: [f64; 5],
    ball_start_time: f64,
    ball_start: [[f64; 3]; 3],
}

/// The state of a plan (for pickling); a plan on a robot arm has none.
pub fn plan_state(p: &Plan) -> Result<PlanState, String> {
    if p.joints.is_some() {
        return Err("a plan on a robot arm cannot be pickled: its joint plan refers to the loaded robot (plan it again from the scenario instead)".into());
    }
    if p.ball_estimate.is_some() {
        return Err("a plan from an estimated spin cannot be pickled yet: its estimate is not kept (plan it again from the scenario instead)".into());
    }
    Ok(plan_state_free(p))
}

/// [`plan_state`] of a plan without a joint plan.
fn plan_state_free(p: &Plan) -> PlanState {
    let s = summary(p);
    let m = &p.motion;
    let c = &p.checks;
    let (t0, b) = (&p.ball_start.time, &p.ball_start.state);
    PlanState {
        impact_time: s.impact_time,
        ball: s.ball,
        paddle_position: s.paddle_position,
        paddle_orientation: s.paddle_orientation,
        paddle_velocity: s.paddle_velocity,
        trajectory: m.trajectory.clone(),
        motion_impact_time: m.impact_time,
        motion_impact_position: v3(&m.impact_position),
        motion_impact_velocity: v3(&m.impact_velocity),
        motion_impact_orientation: rows(&m.impact_orientation),
        delta: m.delta,
        decay_rate: m.decay_rate,
        landing_position: v3(&c.landing_position),
        landing_time: c.landing_time,
        net_clearance: c.net_clearance,
        lands_on_opponent_court: c.lands_on_opponent_court,
        early_contact_clearance: c
            .early_contact_clearance
            .is_finite()
            .then_some(c.early_contact_clearance),
        timing_us: s.timing_us,
        ball_start_time: *t0,
        ball_start: [v3(&b.position), v3(&b.velocity), v3(&b.spin)],
    }
}

/// The plan a [`PlanState`] describes (the inverse of [`plan_state`]).
pub fn plan_from_state(s: &PlanState) -> Plan {
    use batting_planner::plan::{ImpactPlan, PaddleAtImpact, PlanChecks, StageTimes};
    use batting_planner::stroke::PaddleMotion;
    Plan {
        impact: ImpactPlan {
            time: s.impact_time,
            ball_position: vec3(&s.ball[0]),
            ball_velocity_before: vec3(&s.ball[1]),
            ball_spin_before: vec3(&s.ball[2]),
            ball_velocity_after: vec3(&s.ball[3]),
            ball_spin_after: vec3(&s.ball[4]),
        },
        paddle: PaddleAtImpact {
            position: vec3(&s.paddle_position),
            orientation: rot(&s.paddle_orientation),
            velocity: vec3(&s.paddle_velocity),
        },
        motion: PaddleMotion {
            trajectory: s.trajectory.clone(),
            impact_time: s.motion_impact_time,
            impact_position: vec3(&s.motion_impact_position),
            impact_velocity: vec3(&s.motion_impact_velocity),
            impact_orientation: rot(&s.motion_impact_orientation),
            delta: s.delta,
            decay_rate: s.decay_rate,
        },
        checks: PlanChecks {
            landing_position: vec3(&s.landing_position),
            landing_time: s.landing_time,
            net_clearance: s.net_clearance,
            lands_on_opponent_court: s.lands_on_opponent_court,
            early_contact_clearance: s.early_contact_clearance.unwrap_or(f64::INFINITY),
        },
        timing: StageTimes {
            forward: s.timing_us[0],
            backward: s.timing_us[1],
            reset_inverse: s.timing_us[2],
            trajectory: s.timing_us[3],
            total: s.timing_us[4],
        },
        joints: None,
        ball_estimate: None,
        ball_start: TimedBallState {
            time: s.ball_start_time,
            state: BallState::new(
                vec3(&s.ball_start[0]),
                vec3(&s.ball_start[1]),
                vec3(&s.ball_start[2]),
            ),
        },
    }
}

// ---------------------------------------------------------------- replanning

/// A ball estimate: the time (s) and the position (m), velocity (m/s), spin (rad/s) then.
pub type Estimate = (f64, [f64; 3], [f64; 3], [f64; 3]);

/// The prediction at an impact time: time (s), state (p, v, ω), covariance of (p, v).
pub type Prediction = (f64, [[f64; 3]; 3], [[f64; 6]; 6]);

/// The replanner of the library: scratch storage for a control loop.
pub type Replanner = batting_planner::replan::Replanner;

/// Replans at `t_now` (s) from `previous`, with the ball estimate `(t, p, v, ω)` if given
/// (else the request's ball); warm-started.
pub fn replan(
    r: &mut Replanner,
    previous: &Plan,
    t_now: f64,
    req: &PlanRequest,
    estimate: Option<Estimate>,
) -> Result<Plan, Error> {
    let est = estimate.map(|(time, p, v, w)| TimedBallState {
        time,
        state: BallState::new(vec3(&p), vec3(&v), vec3(&w)),
    });
    Ok(r.replan(
        previous,
        t_now,
        req,
        est.as_ref(),
        &batting_planner::replan::ReplanOptions::default(),
    )?
    .plan)
}

/// The largest jump of position (m), velocity (m/s), orientation (rad) or angular velocity
/// (rad/s) between `previous`'s command at `t_now` and `next`'s start.
pub fn continuity_tolerance() -> f64 {
    batting_planner::replan::CONTINUITY_TOLERANCE
}

// ---------------------------------------------------------------- track fit

/// The track fit flown forward (eq. 7 over a track) as plain numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Epoch of the fitted state (the last measurement's time), s.
    pub time: f64,
    /// Fitted position (m), velocity (m/s), spin (rad/s) at `time`.
    pub state: [[f64; 3]; 3],
    /// Covariance of (p, v) at `time`, rows.
    pub covariance: [[f64; 6]; 6],
    /// RMS position residual per component, m.
    pub position_rms: f64,
    /// RMS velocity residual, m/s.
    pub velocity_rms: Option<f64>,
    /// χ² of the whitened residuals.
    pub chi_squared: f64,
    /// Iterations.
    pub iterations: usize,
    /// The prediction at the impact time, if asked: time, state, covariance.
    pub impact: Option<Prediction>,
}

fn m6(m: &nalgebra::Matrix6<f64>) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m[(i, j)];
        }
    }
    out
}

fn state3(b: &BallState) -> [[f64; 3]; 3] {
    [v3(&b.position), v3(&b.velocity), v3(&b.spin)]
}

/// The model parameters of the planner's preset with `overrides` (a scenario's
/// `parameters` object; `None`: the preset), validated.
pub fn ball_parameters(
    overrides: Option<serde_json::Value>,
) -> Result<ball_dynamics::Parameters, Error> {
    let mut p = batting_planner::PlannerParameters::serra2016();
    if let Some(v) = overrides {
        let o: ParameterOverrides = serde_path_to_error::deserialize(v)
            .map_err(|e| Error::Parse(format!("at parameters.{}: {}", e.path(), e.inner())))?;
        p = o.apply(p)?;
    }
    p.validate()?;
    Ok(p.ball)
}

/// Fits the ball's state to a track (times s, positions m, velocities m/s if measured)
/// with known spin, and flies it to `impact_time` if given (`aero_solve::forward`).
pub fn fit_track(
    params: &ball_dynamics::Parameters,
    t: &[f64],
    positions: &[[f64; 3]],
    velocities: Option<&[[f64; 3]]>,
    spin: [f64; 3],
    sigmas: (f64, f64),
    impact_time: Option<f64>,
) -> Result<Fit, aero_solve::Error> {
    let track: Vec<aero_solve::Measurement> = t
        .iter()
        .enumerate()
        .map(|(k, &time)| aero_solve::Measurement {
            time,
            position: vec3(&positions[k]),
            velocity: velocities.map(|v| vec3(&v[k])),
        })
        .collect();
    let opts = aero_solve::TrackOptions::new(sigmas.0, sigmas.1);
    let spin = vec3(&spin);
    let (fit, impact) = match impact_time {
        None => (aero_solve::fit_track(params, &track, &spin, &opts)?, None),
        Some(ti) => {
            let pred = aero_solve::forward(params, &track, &spin, ti, &opts)?;
            (
                pred.fit,
                Some((pred.time, state3(&pred.state), m6(&pred.covariance))),
            )
        }
    };
    Ok(Fit {
        time: fit.time,
        state: state3(&fit.state),
        covariance: m6(&fit.covariance),
        position_rms: fit.position_rms,
        velocity_rms: fit.velocity_rms,
        chi_squared: fit.chi_squared,
        iterations: fit.iterations,
        impact,
    })
}

/// Whether a track-fit error is the caller's input (rather than a fit that failed).
pub fn aero_is_bad_input(e: &aero_solve::Error) -> bool {
    matches!(
        e,
        aero_solve::Error::NonFiniteInput { .. } | aero_solve::Error::InvalidInput { .. }
    )
}

// ---------------------------------------------------------------- batch

/// Parses ball records (a JSON array in `frame`'s format) with the CLI's parser.
pub fn parse_balls(text: &str, frame: Frame) -> Result<Vec<batting_sim::batch::BallRecord>, Error> {
    batting_sim::batch::parse_balls(text, frame)
}

/// The ball record type of a batch.
pub type BallRecord = batting_sim::batch::BallRecord;

/// The batch configuration of a checked request: everything of `req` but its ball (every
/// ball then gets `req`'s settings with its own state, as the CLI's `batch`).
pub fn batch_config(req: &PlanRequest) -> BatchConfig {
    BatchConfig::from_request(req)
}

/// The default batch target (the opponent's court centre at z = r) for ball radius `r`.
pub fn default_target(r: f64) -> [f64; 3] {
    v3(&batting_sim::batch::default_target(r))
}

/// The ball radius of the planner's preset, m.
pub fn ball_radius() -> f64 {
    batting_planner::PlannerParameters::serra2016().ball.r
}

/// Plans and simulates one ball (the CLI's per-ball work).
pub fn run_ball(c: &BatchConfig, r: &BallRecord) -> BallResult {
    batting_sim::batch::run_ball(c, r)
}

/// One ball's result as the CLI's JSON line (without `plan_us` if `timing` is false).
pub fn ball_result_value(r: &BallResult, timing: bool) -> Result<serde_json::Value, Error> {
    let mut v = serde_json::to_value(r).map_err(|e| Error::Parse(e.to_string()))?;
    if !timing && let Some(o) = v.as_object_mut() {
        o.remove("plan_us");
    }
    Ok(v)
}

/// The batch summary line's object (`{"balls", "returned", ...}`).
pub fn batch_summary(results: &[BallResult]) -> Result<serde_json::Value, Error> {
    serde_json::to_value(batting_sim::batch::summarize(results))
        .map_err(|e| Error::Parse(e.to_string()))
}

// ---------------------------------------------------------------- robustness

/// The perturbation of the CLI's `robustness` options: σ position (m), velocity (m/s),
/// spin (rad/s, or relative to |ω| if `spin` is `None`), and the relative model σs (each
/// defaulting to `model`, then 0); validated.
pub fn sigmas(
    req: &PlanRequest,
    position: f64,
    velocity: f64,
    spin_relative: f64,
    spin: Option<f64>,
    model: Option<f64>,
    drag: Option<f64>,
    lift: Option<f64>,
    restitution: Option<f64>,
) -> Result<Sigmas, Error> {
    let truth = robustness::truth_state(req)?;
    if !(spin_relative.is_finite() && spin_relative >= 0.0) {
        return Err(Error::InvalidField {
            field: "sigma_spin_relative",
            reason: format!("{spin_relative} must be finite and >= 0"),
        });
    }
    let m = |x: Option<f64>| x.or(model).unwrap_or(0.0);
    let s = Sigmas {
        position,
        velocity,
        spin: spin.unwrap_or(spin_relative * truth.spin.norm()),
        drag: m(drag),
        lift: m(lift),
        restitution: m(restitution),
    };
    s.validate()?;
    Ok(s)
}

/// Runs the whole study with `runner` (which must return the jobs' outcomes in order).
pub fn study<R>(
    req: &PlanRequest,
    trials: usize,
    seed: u64,
    s: Sigmas,
    runner: R,
) -> Result<StudyReport, Error>
where
    R: FnOnce(usize, &(dyn Fn(usize) -> TrialOutcome + Sync)) -> Vec<TrialOutcome>,
{
    Ok(robustness::study(
        req,
        &StudyConfig {
            trials,
            seed,
            sigmas: s,
        },
        runner,
    )?
    .report)
}

/// The number of planner variants of a study (methods × contact models).
pub const VARIANT_COUNT: usize = robustness::VARIANTS.len();

/// The variants' (method, contact) names, in the study's order.
pub fn variant_names() -> [(&'static str, &'static str); VARIANT_COUNT] {
    robustness::VARIANTS.map(|(m, c)| {
        (
            match m {
                Method::Full => "full",
                Method::Liu => "liu",
            },
            match c {
                ContactModel::RadiusAware => "radius-aware",
                ContactModel::Paper => "paper",
            },
        )
    })
}

/// One trial of one variant, as plain data: what crosses a process boundary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Index into the variants.
    pub variant: usize,
    /// Trial index (the seed of its draws with the study's seed).
    pub trial: usize,
    /// `"returned"`, `"missed"` or `"failed"`.
    pub outcome: String,
    /// Ball centre at the contact, m (returned).
    pub contact: Option<[f64; 3]>,
    /// Landing point, m (returned).
    pub landing: Option<[f64; 3]>,
    /// |landing − target|, m (returned).
    pub landing_error: Option<f64>,
    /// Cleared the net (returned).
    pub cleared_net: bool,
    /// Landed on the opponent's court (returned).
    pub on_opponent_court: bool,
    /// `"plan"` or `"simulate"` (failed).
    pub stage: Option<String>,
    /// The error's variant path (failed).
    pub kind: Option<String>,
    /// The error's message (failed).
    pub message: Option<String>,
}

/// Trials `start..stop` of every variant (each trial's draws keyed by `seed` and its index
/// only, so any split gives the same trials).
pub fn trials(
    req: &PlanRequest,
    seed: u64,
    s: &Sigmas,
    start: usize,
    stop: usize,
    runner: impl FnOnce(usize, &(dyn Fn(usize) -> TrialRecord + Sync)) -> Vec<TrialRecord>,
) -> Result<Vec<TrialRecord>, Error> {
    let state = robustness::truth_state(req)?;
    s.validate()?;
    let requests: Vec<PlanRequest> = robustness::VARIANTS
        .iter()
        .map(|&(m, c)| robustness::variant_request(req, m, c))
        .collect();
    let n = stop - start;
    let job = |j: usize| {
        let (v, k) = (j / n, start + j % n);
        let belief = robustness::draw_belief(&state, s, seed, k as u64);
        record(v, k, &robustness::run_trial(&requests[v], &belief))
    };
    Ok(runner(VARIANT_COUNT * n, &job))
}

fn record(variant: usize, trial: usize, o: &TrialOutcome) -> TrialRecord {
    let mut r = TrialRecord {
        variant,
        trial,
        outcome: String::new(),
        contact: None,
        landing: None,
        landing_error: None,
        cleared_net: false,
        on_opponent_court: false,
        stage: None,
        kind: None,
        message: None,
    };
    match o {
        TrialOutcome::Returned {
            contact,
            landing,
            landing_error,
            cleared_net,
            on_opponent_court,
        } => {
            r.outcome = "returned".into();
            r.contact = Some(v3(contact));
            r.landing = Some(v3(landing));
            r.landing_error = Some(*landing_error);
            r.cleared_net = *cleared_net;
            r.on_opponent_court = *on_opponent_court;
        }
        TrialOutcome::Missed => r.outcome = "missed".into(),
        TrialOutcome::Failed(f) => {
            r.outcome = "failed".into();
            r.stage = Some(
                match f.stage {
                    robustness::Stage::Plan => "plan",
                    robustness::Stage::Simulate => "simulate",
                }
                .into(),
            );
            r.kind = Some(robustness::error_kind(&f.error));
            r.message = Some(f.error.to_string());
        }
    }
    r
}

/// The study's report from its trials' records (any order; every trial `0..trials` of
/// every variant exactly once): the same report as [`study`].
///
/// The library's `robustness::summarize` takes the trials' outcomes with their error
/// values, which do not cross a process boundary; this is its rule over the records
/// (nearest-rank percentiles of the returned balls' landing errors, the 5 and 10 cm
/// fractions, failures grouped by stage and kind, most frequent first, ties by the first
/// trial), checked against [`study`] by the package's tests.
pub fn report_from_records(
    req: &PlanRequest,
    trials: usize,
    seed: u64,
    s: Sigmas,
    records: &[TrialRecord],
) -> Result<StudyReport, Error> {
    use robustness::{FailureReason, Failures, LandingErrorPercentiles, Row, Stage};
    let state = robustness::truth_state(req)?;
    s.validate()?;
    if !(1..=MAX_TRIALS).contains(&trials) {
        return Err(Error::InvalidField {
            field: "trials",
            reason: format!("{trials} must lie in 1..={MAX_TRIALS}"),
        });
    }
    let mut by: Vec<Vec<Option<&TrialRecord>>> = vec![vec![None; trials]; VARIANT_COUNT];
    for r in records {
        let slot = by
            .get_mut(r.variant)
            .and_then(|v| v.get_mut(r.trial))
            .ok_or_else(|| Error::InvalidField {
                field: "records",
                reason: format!(
                    "variant {} trial {} lies outside {VARIANT_COUNT} variants x {trials} trials",
                    r.variant, r.trial
                ),
            })?;
        if slot.replace(r).is_some() {
            return Err(Error::InvalidField {
                field: "records",
                reason: format!("variant {} trial {} given twice", r.variant, r.trial),
            });
        }
    }
    let mut rows = Vec::with_capacity(VARIANT_COUNT);
    for (v, &(m, c)) in robustness::VARIANTS.iter().enumerate() {
        let mut errors = Vec::with_capacity(trials);
        let (mut within, mut cleared, mut missed) = ([0usize; 2], 0usize, 0usize);
        let mut reasons: Vec<FailureReason> = Vec::new();
        for (k, slot) in by[v].iter().enumerate() {
            let r = slot.ok_or_else(|| Error::InvalidField {
                field: "records",
                reason: format!("variant {v} trial {k} is missing"),
            })?;
            match r.outcome.as_str() {
                "returned" => {
                    let e = r.landing_error.unwrap_or(f64::NAN);
                    errors.push(e);
                    for (w, t) in within.iter_mut().zip(robustness::THRESHOLDS) {
                        *w += usize::from(e <= t);
                    }
                    cleared += usize::from(r.cleared_net && r.on_opponent_court);
                }
                "missed" => missed += 1,
                _ => {
                    let stage = if r.stage.as_deref() == Some("simulate") {
                        Stage::Simulate
                    } else {
                        Stage::Plan
                    };
                    let kind = r.kind.clone().unwrap_or_default();
                    match reasons
                        .iter_mut()
                        .find(|x| x.stage == stage && x.kind == kind)
                    {
                        Some(x) => x.count += 1,
                        None => reasons.push(FailureReason {
                            stage,
                            kind,
                            count: 1,
                            first_trial: k,
                            example: r.message.clone().unwrap_or_default(),
                        }),
                    }
                }
            }
        }
        errors.sort_by(f64::total_cmp);
        reasons.sort_by(|a, b| {
            b.count
                .cmp(&a.count)
                .then(a.first_trial.cmp(&b.first_trial))
        });
        let frac = |x: usize| x as f64 / trials as f64;
        let variant = robustness::variant_request(req, m, c);
        let exact = robustness::Belief {
            ball: state,
            drag_factor: 1.0,
            lift_factor: 1.0,
            paddle_restitution_factor: 1.0,
            table_restitution_factor: 1.0,
        };
        let nominal = match robustness::run_trial(&variant, &exact) {
            TrialOutcome::Returned { landing_error, .. } => Some(landing_error),
            _ => None,
        };
        rows.push(Row {
            method: m,
            contact: c,
            replan_rate_hz: None,
            nominal_landing_error_m: nominal,
            landing_error_m: LandingErrorPercentiles {
                median: robustness::nearest_rank(&errors, 0.5),
                p90: robustness::nearest_rank(&errors, 0.9),
                p99: robustness::nearest_rank(&errors, 0.99),
            },
            within_5cm: frac(within[0]),
            within_10cm: frac(within[1]),
            cleared_net_and_on_court: frac(cleared),
            returned: errors.len(),
            missed,
            failed: Failures {
                count: reasons.iter().map(|r| r.count).sum(),
                reasons,
            },
        });
    }
    Ok(StudyReport {
        format_version: 1,
        trials,
        seed,
        sigmas: s,
        rows,
    })
}

/// A study report as JSON (the CLI's `robustness --json --no-timing` object).
pub fn report_value(r: &StudyReport) -> Result<serde_json::Value, Error> {
    serde_json::to_value(r).map_err(|e| Error::Parse(e.to_string()))
}

// ---------------------------------------------------------------- errors

/// How an error is raised in Python.
#[derive(Debug, Clone, PartialEq)]
pub enum ErrorClass {
    /// Malformed input: the message names the field.
    BadInput,
    /// A valid request without a plan: the reason code and the quantities.
    NoPlan {
        /// `unreturnable`, `infeasible`, `no_descent` (a physical outcome: the return
        /// cannot arrive as asked, or the ball is below the floor), `spin_not_reachable`,
        /// `early_contact`, `not_converged`, `capacity` or `failed`.
        reason: &'static str,
        /// The error's variant path, e.g. `Aero::NotConverged`.
        kind: String,
        /// Named quantities (SI) of the failure.
        quantities: Vec<(&'static str, f64)>,
    },
    /// A broken invariant of the planner (a bug): `InternalError`.
    Internal,
}

/// The class of a planner error: the CLI's exit-status rule (parse and field errors are
/// bad input, a broken invariant is internal, everything else has no plan).
pub fn classify(e: &Error) -> ErrorClass {
    let kind = robustness::error_kind(e);
    let no_plan = |reason, quantities| ErrorClass::NoPlan {
        reason,
        kind: kind.clone(),
        quantities,
    };
    match e {
        e if e.is_bad_input() => ErrorClass::BadInput,
        Error::Internal { .. } => ErrorClass::Internal,
        Error::NoPlan { .. } => no_plan("no_descent", vec![]),
        Error::Discontinuous {
            mismatch,
            tolerance,
        } => no_plan(
            "not_converged",
            vec![("mismatch", *mismatch), ("tolerance", *tolerance)],
        ),
        Error::Unreturnable { .. } => no_plan("unreturnable", vec![]),
        Error::Infeasible {
            peak, limit, time, ..
        } => no_plan(
            "infeasible",
            vec![("peak", *peak), ("limit", *limit), ("time", *time)],
        ),
        Error::EarlyContact {
            time,
            lead,
            penetration,
        } => no_plan(
            "early_contact",
            vec![
                ("time", *time),
                ("lead", *lead),
                ("penetration", *penetration),
            ],
        ),
        Error::Reset(_) => no_plan("spin_not_reachable", vec![]),
        Error::Aero(aero_solve::Error::NotConverged {
            residual,
            tolerance,
            ..
        })
        | Error::Aero(aero_solve::Error::Unreachable {
            residual,
            tolerance,
            ..
        }) => no_plan(
            "not_converged",
            vec![("residual", *residual), ("tolerance", *tolerance)],
        ),
        Error::Aero(_) | Error::Trajectory(_) | Error::Integration(_) => {
            no_plan("not_converged", vec![])
        }
        Error::Capacity { capacity, .. } => {
            no_plan("capacity", vec![("capacity", *capacity as f64)])
        }
        _ => no_plan("failed", vec![]),
    }
}

/// Extra detail of an unreturnable ball or an infeasible plan: its stable code.
pub fn reason_code(e: &Error) -> Option<&'static str> {
    match e {
        Error::Unreturnable { reason } => Some(reason.code()),
        Error::Infeasible { quantity, .. } => Some(quantity.key()),
        _ => None,
    }
}
