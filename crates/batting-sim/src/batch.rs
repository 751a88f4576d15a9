//! Batch planning: many incoming balls, one impact selection and target, a plan and a
//! closed-loop simulation for each, and a summary — the library side of `batting batch`.
//!
//! Each ball is an incoming ball at t = 0 ([`BallRecord`]), read from a JSON array in our
//! frame or in the frame of the DeepMind serves data set ([`Frame`], [`parse_balls`]). For
//! each, [`run_ball`] plans the stroke ([`batting_planner::plan()`] with the batch's [`BatchConfig`]),
//! simulates it ([`crate::simulate()`]) and reports the outcome ([`BallResult`]);
//! [`summarize`] counts the outcomes and the plan times. Nothing here runs in parallel or
//! draws progress: the caller maps [`run_ball`] over the records however it likes (the
//! results depend on nothing but the record and the configuration, so they are the same
//! in any order or thread count; only `plan_us` is a measurement).

use std::collections::BTreeMap;
use std::time::Instant;

use ball_dynamics::BallState;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use batting_format::output::ImpactOut;
use batting_planner::impact::{ImpactSelection, PaddleLimits};
use batting_planner::params::PlannerParameters;
use batting_planner::request::{
    BackwardMethod, BallSource, ContactModel, PaddleStart, PlanRequest, PlanRequestParts, SpinAfter,
};
use batting_planner::{Error, plan};

use crate::simulate::{Outcome, simulate};

/// The frame of the input records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frame {
    /// The paper's world frame: objects `{"id" (optional), "position", "velocity",
    /// "spin"}` (m, m/s, rad/s).
    #[default]
    Ours,
    /// The DeepMind serves data set's own records (`id, pos_x, pos_y, pos_z, vel_x, vel_y,
    /// vel_z, w_vel_x, w_vel_y, w_vel_z`; origin at the table top's centre, x across, y
    /// along the table), mapped by [`deepmind_to_ours`].
    DeepMind,
}

/// A ball's identifier: the record's `id` (a number or a string), or its index in the input.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BallId {
    /// A numeric id.
    Number(i64),
    /// A textual id.
    Text(String),
}

impl core::fmt::Display for BallId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Number(n) => write!(f, "{n}"),
            Self::Text(s) => f.write_str(s),
        }
    }
}

/// One incoming ball: its id and its state at t = 0 in our frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BallRecord {
    /// The id.
    pub id: BallId,
    /// Position (m), velocity (m/s), spin (rad/s) at t = 0, paper's frame.
    pub state: BallState,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OursRecord {
    #[serde(default)]
    id: Option<BallId>,
    position: [f64; 3],
    velocity: [f64; 3],
    spin: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DeepMindRecord {
    #[serde(default)]
    id: Option<BallId>,
    pos_x: f64,
    pos_y: f64,
    pos_z: f64,
    vel_x: f64,
    vel_y: f64,
    vel_z: f64,
    w_vel_x: f64,
    w_vel_y: f64,
    w_vel_z: f64,
}

/// Half the table's length and width, m: the DeepMind frame's origin (the table top's
/// centre) in ours (`../shared/data/deepmind/README.md`).
const DEEPMIND_ORIGIN: [f64; 2] = [1.37, 0.7625];

/// A DeepMind record's state in our frame, by the proper rotation of
/// `../shared/data/deepmind/README.md`:
///
/// ```text
/// x = 1.37 + y',  y = 0.7625 − x',  z = z';   v = (v_y', −v_x', v_z');   ω = (ω_y', −ω_x', ω_z')
/// ```
///
/// (spin is a pseudovector; under a proper rotation it transforms like velocity).
pub fn deepmind_to_ours(position: [f64; 3], velocity: [f64; 3], spin: [f64; 3]) -> BallState {
    let rot = |v: [f64; 3]| Vector3::new(v[1], -v[0], v[2]);
    let p = rot(position) + Vector3::new(DEEPMIND_ORIGIN[0], DEEPMIND_ORIGIN[1], 0.0);
    BallState::new(p, rot(velocity), rot(spin))
}

/// The largest number of records [`parse_balls`] accepts (bounds the work of a batch).
pub const MAX_RECORDS: usize = 1_000_000;

/// Parses a JSON array of ball records in `frame`. A record without `id` gets its index.
/// Errors ([`Error::InvalidField`], field `ball records`) name the record's index and the
/// field.
pub fn parse_balls(text: &str, frame: Frame) -> Result<Vec<BallRecord>, Error> {
    let invalid = |reason: String| Error::InvalidField {
        field: "ball records",
        reason,
    };
    let values: Vec<serde_json::Value> = serde_json::from_str(text)
        .map_err(|e| invalid(format!("{e} (expected a JSON array of records)")))?;
    if values.len() > MAX_RECORDS {
        return Err(invalid(format!(
            "{} records; at most {MAX_RECORDS} are accepted",
            values.len()
        )));
    }
    let mut out = Vec::with_capacity(values.len());
    for (i, v) in values.into_iter().enumerate() {
        let bad = |e: serde_json::Error| invalid(format!("record {i}: {e}"));
        let (id, state) = match frame {
            Frame::Ours => {
                let r: OursRecord = serde_json::from_value(v).map_err(bad)?;
                let a = |x: [f64; 3]| Vector3::new(x[0], x[1], x[2]);
                (
                    r.id,
                    BallState::new(a(r.position), a(r.velocity), a(r.spin)),
                )
            }
            Frame::DeepMind => {
                let r: DeepMindRecord = serde_json::from_value(v).map_err(bad)?;
                (
                    r.id,
                    deepmind_to_ours(
                        [r.pos_x, r.pos_y, r.pos_z],
                        [r.vel_x, r.vel_y, r.vel_z],
                        [r.w_vel_x, r.w_vel_y, r.w_vel_z],
                    ),
                )
            }
        };
        state
            .validate()
            .map_err(|e| invalid(format!("record {i}: {e}")))?;
        out.push(BallRecord {
            id: id.unwrap_or(BallId::Number(i as i64)),
            state,
        });
    }
    Ok(out)
}

/// Default target flight time, s.
pub const DEFAULT_FLIGHT_TIME: f64 = 0.6;

/// The default target: the centre of the opponent's court, `(2.055, 0.7625)` m (x halfway
/// between the net at 1.37 and the end at 2.74), at the height of a ball resting on the
/// table (`z = r`, m).
pub fn default_target(r: f64) -> Vector3<f64> {
    Vector3::new(
        0.5 * (ball_dynamics::table::NET_X + ball_dynamics::table::LENGTH),
        0.5 * ball_dynamics::table::WIDTH,
        r,
    )
}

/// What every ball of a batch is planned with: the parts of a [`PlanRequest`] but the
/// ball, unchecked until [`BatchConfig::request`] (or [`BatchConfig::check`]) builds one
/// through the planner's one constructor ([`PlanRequest::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BatchConfig {
    /// The impact selection.
    pub impact: ImpactSelection,
    /// The impact time, s, for [`ImpactSelection::Time`] (unused otherwise).
    pub impact_time: f64,
    /// Target ball-centre position, m.
    pub target: Vector3<f64>,
    /// Flight time after the impact, s.
    pub flight_time: f64,
    /// Wanted post-impact spin (y, z), rad/s.
    pub spin_after: SpinAfter,
    /// The paddle at t = 0 (`None`: the paper's start, or the robot's start state's).
    pub paddle: Option<PaddleStart>,
    /// Contact model.
    pub contact: ContactModel,
    /// Backward method.
    pub method: BackwardMethod,
    /// Parameters.
    pub params: PlannerParameters,
    /// Paddle limits.
    pub limits: PaddleLimits,
    /// The arm, if the paddle is mounted on one.
    pub robot: Option<batting_planner::arm::Arm>,
}

impl BatchConfig {
    /// The defaults around `impact`: the target at the centre of the opponent's
    /// court ([`default_target`]) after [`DEFAULT_FLIGHT_TIME`] with wanted spin (0, 0), the
    /// paper's paddle start, radius-aware contact, the full backward method, the `serra2016`
    /// parameters and no paddle limits.
    pub fn new(impact: ImpactSelection) -> Self {
        let params = PlannerParameters::serra2016();
        Self {
            impact,
            impact_time: 0.0,
            target: default_target(params.ball.r),
            flight_time: DEFAULT_FLIGHT_TIME,
            spin_after: SpinAfter::default(),
            paddle: None,
            contact: ContactModel::RadiusAware,
            method: BackwardMethod::Full,
            params,
            limits: PaddleLimits::unlimited(),
            robot: None,
        }
    }

    /// Everything of `req` but its ball.
    pub fn from_request(req: &PlanRequest) -> Self {
        let parts = req.clone().into_parts();
        Self {
            impact: parts.impact,
            impact_time: parts.impact_time,
            target: parts.target,
            flight_time: parts.flight_time,
            spin_after: parts.spin_after,
            paddle: parts.paddle,
            contact: parts.contact,
            method: parts.method,
            params: parts.params,
            limits: parts.limits,
            robot: parts.robot,
        }
    }

    /// The same with the target ball-centre position `p` (m).
    pub fn with_target(mut self, p: [f64; 3]) -> Self {
        self.target = Vector3::new(p[0], p[1], p[2]);
        self
    }

    /// The plan request for one ball, checked by [`PlanRequest::new`].
    pub fn request(&self, ball: &BallState) -> Result<PlanRequest, Error> {
        PlanRequest::new(PlanRequestParts {
            ball: BallSource::State(*ball),
            impact: self.impact,
            impact_time: self.impact_time,
            target: self.target,
            flight_time: self.flight_time,
            spin_after: self.spin_after,
            paddle: self.paddle,
            contact: self.contact,
            method: self.method,
            params: self.params,
            limits: self.limits,
            robot: self.robot.clone(),
        })
    }

    /// Checks the settings before any ball is planned: [`BatchConfig::request`] for a ball
    /// at rest at the origin, which is within every bound, so an error names a setting
    /// (each record's ball is checked when it is planned).
    pub fn check(&self) -> Result<(), Error> {
        let at_rest = BallState::new(Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        self.request(&at_rest).map(|_| ())
    }
}

/// What became of one ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BallOutcome {
    /// A plan exists and its simulated stroke returned the ball.
    Returned,
    /// The ball cannot be struck under the impact selection's rules ([`Error::Unreturnable`]).
    Unreturnable,
    /// The plan exceeds a paddle limit ([`Error::Infeasible`]), or the arm cannot execute
    /// it ([`Error::ArmInfeasible`], [`Error::PaddleBelowTable`]).
    Infeasible,
    /// Anything else: a layer failed (e.g. unreachable spin, early contact), or the
    /// simulated stroke missed or failed.
    Failed,
}

/// One ball's line of the batch output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BallResult {
    /// The ball's id.
    pub id: BallId,
    /// What became of it.
    pub outcome: BallOutcome,
    /// Why it was not returned (for an unreturnable ball the reason, otherwise the error's
    /// message); null when returned.
    pub reason: Option<String>,
    /// The plan's impact (its `time` is the chosen impact time); null without a plan.
    pub impact: Option<ImpactOut>,
    /// Distance between the simulated landing point and the target, m; null without one.
    pub landing_error_m: Option<f64>,
    /// Wall-clock time of the plan call (prediction through bounces, impact selection and
    /// all stages), µs, whatever its outcome.
    pub plan_us: f64,
    /// Where the simulated return landed, m (not in the JSON lines; for `--plot`).
    #[serde(skip)]
    pub landing_position: Option<[f64; 3]>,
    /// A stable code of the reason, for counting (not in the JSON): an
    /// [`batting_planner::impact::UnreturnableReason::code`], a limit's key, or a failure's kind.
    #[serde(skip)]
    pub reason_code: Option<&'static str>,
}

/// A failure's kind, for counting.
fn failure_code(e: &Error) -> &'static str {
    match e {
        Error::EarlyContact { .. } => "early_contact",
        Error::Aero(_) => "backward_solution",
        Error::Reset(_) => "reset_map",
        Error::Trajectory(_) => "trajectory",
        Error::Ball(_) => "ball_flight",
        Error::Integration(_) => "integration",
        Error::InvalidField { .. } | Error::Parse(_) => "invalid_input",
        _ => "other",
    }
}

/// Plans and simulates one ball.
pub fn run_ball(config: &BatchConfig, record: &BallRecord) -> BallResult {
    // A record's ball out of its bounds fails that ball alone, as bad input.
    let (planned, plan_us) = match config.request(&record.state) {
        Ok(req) => {
            let t0 = Instant::now();
            let planned = plan(&req).map(|p| (req, p));
            (planned, t0.elapsed().as_secs_f64() * 1e6)
        }
        Err(e) => (Err(e), 0.0),
    };
    let result =
        |outcome, reason: Option<String>, code, impact, landing: Option<(f64, [f64; 3])>| {
            BallResult {
                id: record.id.clone(),
                outcome,
                reason,
                impact,
                landing_error_m: landing.map(|l| l.0),
                plan_us,
                landing_position: landing.map(|l| l.1),
                reason_code: code,
            }
        };
    let (req, p) = match planned {
        Ok(rp) => rp,
        Err(e) => {
            let (outcome, code, why) = match &e {
                // The outcome already says "unreturnable": the reason alone.
                Error::Unreturnable { reason } => {
                    (BallOutcome::Unreturnable, reason.code(), reason.to_string())
                }
                Error::Infeasible { quantity, .. } => {
                    (BallOutcome::Infeasible, quantity.key(), e.to_string())
                }
                Error::ArmInfeasible(a) => (
                    BallOutcome::Infeasible,
                    batting_planner::arm::failure_code(a),
                    e.to_string(),
                ),
                Error::PaddleBelowTable { .. } => (
                    BallOutcome::Infeasible,
                    "arm_paddle_below_table",
                    e.to_string(),
                ),
                other => (BallOutcome::Failed, failure_code(other), e.to_string()),
            };
            return result(outcome, Some(why), Some(code), None, None);
        }
    };
    let impact = Some(ImpactOut::from_plan(&p));
    match simulate(&req, &p) {
        Ok(sim) if sim.outcome == Outcome::Returned => result(
            BallOutcome::Returned,
            None,
            None,
            impact,
            sim.landing_position_error.zip(
                sim.landing
                    .map(|l| [l.position.x, l.position.y, l.position.z]),
            ),
        ),
        Ok(_) => result(
            BallOutcome::Failed,
            Some("the simulated ball misses the paddle".into()),
            Some("simulated_miss"),
            impact,
            None,
        ),
        Err(e) => result(
            BallOutcome::Failed,
            Some(format!("simulation: {e}")),
            Some("simulation"),
            impact,
            None,
        ),
    }
}

/// Percentiles of the plan times, µs (nearest rank).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanTimes {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

/// The batch's counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Balls in the batch.
    pub balls: usize,
    /// Returned.
    pub returned: usize,
    /// Unreturnable.
    pub unreturnable: usize,
    /// Infeasible.
    pub infeasible: usize,
    /// Failed.
    pub failed: usize,
    /// Plan times over all balls, µs (0 for an empty batch).
    pub plan_us: PlanTimes,
}

/// The last line of `batting batch --json`: `{"summary": {...}}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SummaryLine {
    /// The summary.
    pub summary: Summary,
}

/// The nearest-rank percentile `q` (in (0, 1]) of sorted values (0 if empty).
fn nearest_rank(sorted: &[f64], q: f64) -> f64 {
    crate::stats::nearest_rank(sorted, q).unwrap_or(0.0)
}

/// Counts the outcomes and the plan-time percentiles.
pub fn summarize(results: &[BallResult]) -> Summary {
    let count = |o: BallOutcome| results.iter().filter(|r| r.outcome == o).count();
    let mut times: Vec<f64> = results.iter().map(|r| r.plan_us).collect();
    times.sort_by(f64::total_cmp);
    Summary {
        balls: results.len(),
        returned: count(BallOutcome::Returned),
        unreturnable: count(BallOutcome::Unreturnable),
        infeasible: count(BallOutcome::Infeasible),
        failed: count(BallOutcome::Failed),
        plan_us: PlanTimes {
            p50: nearest_rank(&times, 0.5),
            p99: nearest_rank(&times, 0.99),
            max: times.last().copied().unwrap_or(0.0),
        },
    }
}

/// How many balls of each outcome had each reason code (returned balls have none), in
/// (outcome, code) order.
pub fn reason_counts(results: &[BallResult]) -> BTreeMap<(BallOutcome, &'static str), usize> {
    let mut m = BTreeMap::new();
    for r in results {
        if let Some(code) = r.reason_code {
            *m.entry((r.outcome, code)).or_default() += 1;
        }
    }
    m
}

/// One ball's JSON line without its plan time (`batting batch --no-timing`): the fields of
/// [`BallResult`] in its order.
#[derive(Serialize)]
struct UntimedBall<'a> {
    id: &'a BallId,
    outcome: BallOutcome,
    reason: &'a Option<String>,
    impact: &'a Option<ImpactOut>,
    landing_error_m: Option<f64>,
}

/// The summary without the plan times: the fields of [`Summary`] in its order.
#[derive(Serialize)]
struct UntimedSummary {
    balls: usize,
    returned: usize,
    unreturnable: usize,
    infeasible: usize,
    failed: usize,
}

/// The last line without the plan times.
#[derive(Serialize)]
struct UntimedSummaryLine {
    summary: UntimedSummary,
}

/// The `--json` output: one line per ball in input order, then the summary line; with
/// `timing` false, without the plan times (`plan_us`), so that it is the same on every run.
pub fn json_lines(
    results: &[BallResult],
    summary: &Summary,
    timing: bool,
) -> Result<String, Error> {
    // The records are plain numbers and strings: a failure here is a broken invariant.
    let ser = |e: serde_json::Error| Error::Internal {
        what: format!("the batch output cannot be serialised: {e}"),
    };
    let mut out = String::new();
    for r in results {
        let line = if timing {
            serde_json::to_string(r)
        } else {
            serde_json::to_string(&UntimedBall {
                id: &r.id,
                outcome: r.outcome,
                reason: &r.reason,
                impact: &r.impact,
                landing_error_m: r.landing_error_m,
            })
        };
        out.push_str(&line.map_err(ser)?);
        out.push('\n');
    }
    let last = if timing {
        serde_json::to_string(&SummaryLine { summary: *summary })
    } else {
        let s = summary;
        serde_json::to_string(&UntimedSummaryLine {
            summary: UntimedSummary {
                balls: s.balls,
                returned: s.returned,
                unreturnable: s.unreturnable,
                infeasible: s.infeasible,
                failed: s.failed,
            },
        })
    };
    out.push_str(&last.map_err(ser)?);
    out.push('\n');
    Ok(out)
}
