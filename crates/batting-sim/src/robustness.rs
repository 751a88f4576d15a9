//! Robustness of a plan to what the planner is told: a Monte Carlo study over
//! perturbed beliefs.
//!
//! The planner plans from what it believes: the incoming ball's state and the model's
//! parameters. Here the belief of trial k is the truth perturbed by independent Gaussian
//! noise,
//!
//! - ball position p̂ = p + σ_p z_p, velocity v̂ = v + σ_v z_v, spin ω̂ = ω + σ_ω z_ω (each
//!   z a standard normal 3-vector; the defaults are 2 mm, 0.05 m/s and
//!   0.1 ‖ω‖ per component);
//! - optionally the drag coefficient C_D = a_d + b_d f (eq. 2a: both parts scaled by
//!   1 + σ_drag z), the lift coefficient C_L = a_l + b_l f (eq. 2b: 1 + σ_lift z), and the
//!   restitutions: the paddle's normal e_r (eq. 5) and the table's e_t, each by its own
//!   1 + σ_rest z;
//!
//! the stroke is planned from the belief ([`batting_planner::plan()`]), and the truth is simulated: the
//! TRUE ball under the TRUE parameters meets the paddle motion planned from the belief
//! ([`simulate_truth`]). Each trial ends returned (with its landing point), missed (the
//! ball never meets the paddle's face), or failed (the plan, or the simulation, errored;
//! kept with its reason).
//!
//! The study runs the four planner variants side by side — methods `full` (eq. 8) and
//! `liu` (Liu et al. 2012), each with contact models `radius-aware` and `paper` — on the
//! same draws (common random numbers: trial k's perturbation depends only on the seed and
//! k), so the rows differ only by the planner. The per-trial generator is a SplitMix64
//! stream keyed by (seed, k) with Box–Muller normals, so a trial's outcome does not depend
//! on which thread ran it or in which order: [`study`] takes the trial runner as a
//! parameter (serial here; the CLI runs it on rayon) and the report is the same for any.
//!
//! Heap use: a trial clones the request and the plan (fixed-size data for a ball state);
//! the study collects one outcome per trial and variant.

use ball_dynamics::BallState;
use nalgebra::Vector3;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use batting_planner::plan::TimedBallState;
use batting_planner::request::{BackwardMethod, BallSource, ContactModel, PlanRequest};
use batting_planner::{Error, Plan, plan};

use crate::simulate::{Landing, Outcome, SimulationReport, simulate};

/// The default σ of the ball position, per component, m (2 mm: a stereo
/// high-speed camera; also the track noise default, [`batting_format::scenario::DEFAULT_POSITION_SIGMA`]).
pub const DEFAULT_SIGMA_POSITION: f64 = 0.002;
/// The default σ of the ball velocity, per component, m/s.
pub const DEFAULT_SIGMA_VELOCITY: f64 = 0.05;
/// The default σ of each spin component, relative to the spin's magnitude ‖ω‖.
pub const DEFAULT_SIGMA_SPIN_RELATIVE: f64 = 0.1;
/// The default number of trials.
pub const DEFAULT_TRIALS: usize = 1000;
/// The most trials a study accepts: bounds its work and memory (each trial of each of the
/// four variants keeps one [`TrialOutcome`]).
pub const MAX_TRIALS: usize = 1_000_000;
/// The landing-error thresholds the report counts, m (5 cm and 10 cm).
pub const THRESHOLDS: [f64; 2] = [0.05, 0.10];

/// The planner variants of the study's rows, in order: (method, contact).
pub const VARIANTS: [(BackwardMethod, ContactModel); 4] = [
    (BackwardMethod::Full, ContactModel::RadiusAware),
    (BackwardMethod::Full, ContactModel::Paper),
    (BackwardMethod::Liu, ContactModel::RadiusAware),
    (BackwardMethod::Liu, ContactModel::Paper),
];

/// Standard deviations of the belief's perturbation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Sigmas {
    /// Ball position, per component, m.
    #[serde(rename = "position_m")]
    pub position: f64,
    /// Ball velocity, per component, m/s.
    #[serde(rename = "velocity_m_s")]
    pub velocity: f64,
    /// Ball spin, per component, rad/s.
    #[serde(rename = "spin_rad_s")]
    pub spin: f64,
    /// Drag coefficient (a_d and b_d together), relative (dimensionless). 0 disables.
    #[serde(rename = "drag_relative")]
    pub drag: f64,
    /// Lift coefficient (a_l and b_l together), relative. 0 disables.
    #[serde(rename = "lift_relative")]
    pub lift: f64,
    /// Paddle normal restitution e_r and table restitution e_t (independent draws),
    /// relative. 0 disables.
    #[serde(rename = "restitution_relative")]
    pub restitution: f64,
}

impl Sigmas {
    /// The defaults for a ball of spin `spin` (rad/s): 2 mm, 0.05 m/s,
    /// 0.1 ‖ω‖ rad/s, and exact model parameters.
    pub fn defaults(spin: &Vector3<f64>) -> Self {
        Self {
            position: DEFAULT_SIGMA_POSITION,
            velocity: DEFAULT_SIGMA_VELOCITY,
            spin: DEFAULT_SIGMA_SPIN_RELATIVE * spin.norm(),
            drag: 0.0,
            lift: 0.0,
            restitution: 0.0,
        }
    }

    /// No perturbation at all (the belief is the truth).
    pub fn zero() -> Self {
        Self {
            position: 0.0,
            velocity: 0.0,
            spin: 0.0,
            drag: 0.0,
            lift: 0.0,
            restitution: 0.0,
        }
    }

    /// Checks that every σ is finite and ≥ 0.
    pub fn validate(&self) -> Result<(), Error> {
        for (field, x) in [
            ("sigmas.position_m", self.position),
            ("sigmas.velocity_m_s", self.velocity),
            ("sigmas.spin_rad_s", self.spin),
            ("sigmas.drag_relative", self.drag),
            ("sigmas.lift_relative", self.lift),
            ("sigmas.restitution_relative", self.restitution),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(Error::InvalidField {
                    field,
                    reason: format!("{x} must be finite and >= 0"),
                });
            }
        }
        Ok(())
    }
}

/// The per-trial generator: SplitMix64 with Box–Muller normals (the workspace's one seeded
/// stream, kept at this path).
pub use seeded_rng::SplitMix64;

/// What the planner believes in one trial: the ball's state and the factors on the model's
/// parameters (1: the truth's value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Belief {
    /// The ball state at t = 0 the planner is told.
    pub ball: BallState,
    /// Factor on a_d and b_d (≥ 0).
    pub drag_factor: f64,
    /// Factor on a_l and b_l.
    pub lift_factor: f64,
    /// Factor on the paddle's normal restitution e_r (the product is clamped to [0, 1]).
    pub paddle_restitution_factor: f64,
    /// Factor on the table's restitution e_t (the product is clamped to [0, 1]).
    pub table_restitution_factor: f64,
}

/// Standard normals one trial draws: 9 for the ball state, 4 for the parameters, and one
/// spare to fill the last Box–Muller pair. Every trial draws all of them in this order,
/// whatever σ is zero, so a trial's ball perturbation is the same with or without
/// parameter noise.
const NORMALS_PER_TRIAL: usize = 14;

/// Draws trial `trial`'s belief about `truth` (the ball state at t = 0) for a study seeded
/// `seed`. Deterministic: a function of (`truth`, `sigmas`, `seed`, `trial`) only.
pub fn draw_belief(truth: &BallState, sigmas: &Sigmas, seed: u64, trial: u64) -> Belief {
    let mut rng = SplitMix64::for_trial(seed, trial);
    let mut z = [0.0; NORMALS_PER_TRIAL];
    for pair in z.chunks_exact_mut(2) {
        (pair[0], pair[1]) = rng.normal_pair();
    }
    let v3 = |k: usize| Vector3::new(z[k], z[k + 1], z[k + 2]);
    Belief {
        ball: BallState::new(
            truth.position + sigmas.position * v3(0),
            truth.velocity + sigmas.velocity * v3(3),
            truth.spin + sigmas.spin * v3(6),
        ),
        // A negative drag coefficient is no belief anyone holds: the factor stops at 0.
        drag_factor: (1.0 + sigmas.drag * z[9]).max(0.0),
        lift_factor: 1.0 + sigmas.lift * z[10],
        paddle_restitution_factor: 1.0 + sigmas.restitution * z[11],
        table_restitution_factor: 1.0 + sigmas.restitution * z[12],
    }
}

impl Belief {
    /// The request the planner is given: `truth` with this ball and these parameters. The
    /// restitutions are clamped to their physical range [0, 1] (parameters.md; a belief
    /// beyond it is not a belief the planner can hold: `validate` would reject it).
    pub fn request(&self, truth: &PlanRequest) -> Result<PlanRequest, Error> {
        let mut params = *truth.params();
        let b = &mut params.ball;
        b.a_d *= self.drag_factor;
        b.b_d *= self.drag_factor;
        b.a_l *= self.lift_factor;
        b.b_l *= self.lift_factor;
        b.table_restitution = (b.table_restitution * self.table_restitution_factor).clamp(0.0, 1.0);
        let e_r = &mut params.paddle.e_r;
        *e_r = (*e_r * self.paddle_restitution_factor).clamp(0.0, 1.0);
        truth
            .with_ball(BallSource::State(self.ball))?
            .with_params(params)
    }
}

/// The truth's ball state at t = 0; errors for a track (the study perturbs a state).
pub fn truth_state(truth: &PlanRequest) -> Result<BallState, Error> {
    match &truth.ball() {
        BallSource::State(s) => Ok(*s),
        BallSource::Track { .. } => Err(Error::InvalidField {
            field: "ball",
            reason: "the robustness study perturbs the ball's state at t = 0: give position \
                     and velocity, not a track"
                .into(),
        }),
    }
}

/// Simulates `plan` (made from any belief) against the truth: the TRUE ball of `truth`
/// (its state at t = 0) under the TRUE parameters `truth.params` meets the paddle motion
/// of `plan`.
///
/// This is [`simulate()`] with the plan's `ball_start` replaced by the truth's: `simulate`
/// flies the ball from `plan.ball_start` under `req.params`, and reads of the plan only its
/// commanded motion and its planned impact (time and ball position, for the contact horizon
/// and the errors Δt_i, Δp_i, Δt_d, which are therefore planned-from-belief minus truth).
pub fn simulate_truth(truth: &PlanRequest, plan: &Plan) -> Result<SimulationReport, Error> {
    let s = truth_state(truth)?;
    let mut p = plan.clone();
    p.ball_start = TimedBallState {
        time: 0.0,
        state: s,
    };
    simulate(truth, &p)
}

/// Which step of a trial failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Planning from the belief.
    Plan,
    /// Simulating the truth against the plan.
    Simulate,
}

/// A trial that errored.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialFailure {
    /// Where.
    pub stage: Stage,
    /// The error.
    pub error: Error,
}

/// How one trial ended.
#[derive(Debug, Clone, PartialEq)]
pub enum TrialOutcome {
    /// The paddle hit the true ball and it came down to the target's height.
    Returned {
        /// Ball centre at the contact, m.
        contact: Vector3<f64>,
        /// Landing point (ball centre at the target's height), m.
        landing: Vector3<f64>,
        /// |landing − target|, m.
        landing_error: f64,
        /// Whether it cleared the net.
        cleared_net: bool,
        /// Whether it landed on the opponent's court.
        on_opponent_court: bool,
    },
    /// The true ball never met the paddle's face.
    Missed,
    /// Planning or simulating errored.
    Failed(TrialFailure),
}

impl TrialOutcome {
    fn from_report(req: &PlanRequest, r: &SimulationReport) -> Self {
        match (r.outcome, r.contact, r.landing) {
            (
                Outcome::Returned,
                Some(c),
                Some(Landing {
                    position: landing, ..
                }),
            ) => Self::Returned {
                contact: c.ball_position,
                landing,
                landing_error: (landing - req.target()).norm(),
                cleared_net: r.cleared_net,
                on_opponent_court: r.landed_on_opponent_court,
            },
            _ => Self::Missed,
        }
    }

    /// Whether the ball cleared the net and landed on the opponent's court.
    pub fn cleared_net_and_on_court(&self) -> bool {
        matches!(
            self,
            Self::Returned {
                cleared_net: true,
                on_opponent_court: true,
                ..
            }
        )
    }
}

/// Plans from `belief` and simulates the truth (`truth`, whose method and contact model are
/// the planner's choices and are taken for the belief too).
pub fn run_trial(truth: &PlanRequest, belief: &Belief) -> TrialOutcome {
    let p = match belief.request(truth).and_then(|req| plan(&req)) {
        Ok(p) => p,
        Err(error) => {
            return TrialOutcome::Failed(TrialFailure {
                stage: Stage::Plan,
                error,
            });
        }
    };
    match simulate_truth(truth, &p) {
        Ok(r) => TrialOutcome::from_report(truth, &r),
        Err(error) => TrialOutcome::Failed(TrialFailure {
            stage: Stage::Simulate,
            error,
        }),
    }
}

/// A study's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyConfig {
    /// Number of trials N per variant (1 to [`MAX_TRIALS`]).
    pub trials: usize,
    /// Seed of the per-trial generators.
    pub seed: u64,
    /// The perturbation.
    pub sigmas: Sigmas,
}

/// Nearest-rank percentiles of the landing error over the returned balls, m; `null` when
/// none returned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LandingErrorPercentiles {
    /// Median (nearest rank: the ⌈n/2⌉-th smallest), m.
    pub median: Option<f64>,
    /// 90th percentile (the ⌈0.9 n⌉-th smallest), m.
    pub p90: Option<f64>,
    /// 99th percentile (the ⌈0.99 n⌉-th smallest), m.
    pub p99: Option<f64>,
}

/// One kind of failure and how often it occurred.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FailureReason {
    /// Which step failed.
    pub stage: Stage,
    /// The error's variant path, e.g. `EarlyContact` or `Aero::NotConverged`.
    pub kind: String,
    /// How many trials failed so.
    pub count: usize,
    /// The first such trial (0-based).
    pub first_trial: usize,
    /// That trial's error message.
    pub example: String,
}

/// The failed trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Failures {
    /// How many trials failed.
    pub count: usize,
    /// By reason, most frequent first (ties: earliest first trial first).
    pub reasons: Vec<FailureReason>,
}

/// One row of the report: a planner variant over all trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Row {
    /// Backward method.
    pub method: BackwardMethod,
    /// Contact model.
    pub contact: ContactModel,
    /// Replanning rate, Hz: `null`, the plan is made once from the belief at t = 0.
    pub replan_rate_hz: Option<f64>,
    /// The unperturbed stroke's landing error (belief = truth), m; `null` if it did not
    /// return the ball.
    pub nominal_landing_error_m: Option<f64>,
    /// Landing error over the returned balls, m.
    pub landing_error_m: LandingErrorPercentiles,
    /// Fraction of all trials returned with landing error ≤ 5 cm.
    pub within_5cm: f64,
    /// Fraction of all trials returned with landing error ≤ 10 cm.
    pub within_10cm: f64,
    /// Fraction of all trials whose return cleared the net and landed on the opponent's court.
    pub cleared_net_and_on_court: f64,
    /// Trials returned.
    pub returned: usize,
    /// Trials where the true ball missed the paddle.
    pub missed: usize,
    /// Trials whose plan (or simulation) errored, not counted as landings.
    pub failed: Failures,
}

/// The study's report (`format_version` 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StudyReport {
    /// 1.
    pub format_version: u32,
    /// Trials per row.
    pub trials: usize,
    /// The generators' seed.
    pub seed: u64,
    /// The perturbation.
    pub sigmas: Sigmas,
    /// The four variants, in the order of [`VARIANTS`].
    pub rows: Vec<Row>,
}

/// A finished study: its report and each variant's per-trial outcomes (in trial order).
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The summary.
    pub report: StudyReport,
    /// `outcomes[v][k]`: variant `VARIANTS[v]`, trial k.
    pub outcomes: Vec<Vec<TrialOutcome>>,
}

/// The nearest-rank `q`-quantile of ascending `sorted` (kept at this path; the one
/// implementation is [`crate::stats::nearest_rank`]).
pub use crate::stats::nearest_rank;

/// The variant path of an error from its `Debug` form: the leading identifiers of nested
/// tuple variants, joined by `::` (`Aero(NotConverged { .. })` → `Aero::NotConverged`).
pub fn error_kind(e: &Error) -> String {
    let dbg = format!("{e:?}");
    let mut parts: Vec<&str> = Vec::new();
    let mut rest = dbg.as_str();
    loop {
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if end == 0 {
            break;
        }
        parts.push(&rest[..end]);
        match rest[end..].strip_prefix('(') {
            Some(r) => rest = r,
            None => break,
        }
    }
    parts.join("::")
}

/// Summarises one variant's trials (in trial order) into its row.
pub fn summarize(
    method: BackwardMethod,
    contact: ContactModel,
    outcomes: &[TrialOutcome],
    nominal_landing_error_m: Option<f64>,
) -> Row {
    let n = outcomes.len();
    let mut errors: Vec<f64> = Vec::with_capacity(n);
    let (mut within, mut cleared, mut missed) = ([0usize; 2], 0usize, 0usize);
    let mut reasons: Vec<FailureReason> = Vec::new();
    for (k, o) in outcomes.iter().enumerate() {
        match o {
            TrialOutcome::Returned { landing_error, .. } => {
                errors.push(*landing_error);
                for (w, t) in within.iter_mut().zip(THRESHOLDS) {
                    *w += usize::from(*landing_error <= t);
                }
                cleared += usize::from(o.cleared_net_and_on_court());
            }
            TrialOutcome::Missed => missed += 1,
            TrialOutcome::Failed(f) => {
                let kind = error_kind(&f.error);
                match reasons
                    .iter_mut()
                    .find(|r| r.stage == f.stage && r.kind == kind)
                {
                    Some(r) => r.count += 1,
                    None => reasons.push(FailureReason {
                        stage: f.stage,
                        kind,
                        count: 1,
                        first_trial: k,
                        example: f.error.to_string(),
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
    let frac = |c: usize| if n == 0 { 0.0 } else { c as f64 / n as f64 };
    Row {
        method,
        contact,
        replan_rate_hz: None,
        nominal_landing_error_m,
        landing_error_m: LandingErrorPercentiles {
            median: nearest_rank(&errors, 0.5),
            p90: nearest_rank(&errors, 0.9),
            p99: nearest_rank(&errors, 0.99),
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
    }
}

/// The request of one variant: `truth` with the variant's method and contact model.
pub fn variant_request(
    truth: &PlanRequest,
    method: BackwardMethod,
    contact: ContactModel,
) -> PlanRequest {
    truth.with_method(method).with_contact(contact)
}

/// Runs the study: `cfg.trials` trials of each of the four [`VARIANTS`] on `truth` (a
/// request whose ball is a state; its method and contact model are replaced by each
/// variant's).
///
/// `runner(n, job)` must return `[job(0), job(1), …, job(n − 1)]` in that order, computed
/// any way it likes (serially, on a thread pool): the jobs are independent and
/// deterministic, so the report does not depend on how. Job j is trial j mod N of variant
/// ⌊j / N⌋ (the four variants' trials in one batch, for load balance).
/// [`serial_runner`] is the plain loop.
pub fn study<R>(truth: &PlanRequest, cfg: &StudyConfig, runner: R) -> Result<Study, Error>
where
    R: FnOnce(usize, &(dyn Fn(usize) -> TrialOutcome + Sync)) -> Vec<TrialOutcome>,
{
    let state = truth_state(truth)?;
    cfg.sigmas.validate()?;
    if !(1..=MAX_TRIALS).contains(&cfg.trials) {
        return Err(Error::InvalidField {
            field: "trials",
            reason: format!("{} must lie in 1..={MAX_TRIALS}", cfg.trials),
        });
    }
    let n = cfg.trials;
    let requests: Vec<PlanRequest> = VARIANTS
        .iter()
        .map(|&(m, c)| variant_request(truth, m, c))
        .collect();
    let job = |j: usize| {
        let (v, k) = (j / n, j % n);
        let belief = draw_belief(&state, &cfg.sigmas, cfg.seed, k as u64);
        run_trial(&requests[v], &belief)
    };
    let all = runner(VARIANTS.len() * n, &job);
    if all.len() != VARIANTS.len() * n {
        // The runner's contract is one outcome per job, in order (the CLI's and the
        // Python package's runners keep it): a mismatch is a bug, not bad input.
        return Err(Error::Internal {
            what: format!(
                "the robustness runner returned {} outcomes for {} jobs",
                all.len(),
                VARIANTS.len() * n
            ),
        });
    }
    let outcomes: Vec<Vec<TrialOutcome>> = all.chunks_exact(n).map(<[_]>::to_vec).collect();
    let rows = VARIANTS
        .iter()
        .zip(&requests)
        .zip(&outcomes)
        .map(|((&(m, c), req), o)| {
            let exact = Belief {
                ball: state,
                drag_factor: 1.0,
                lift_factor: 1.0,
                paddle_restitution_factor: 1.0,
                table_restitution_factor: 1.0,
            };
            let nominal = match run_trial(req, &exact) {
                TrialOutcome::Returned { landing_error, .. } => Some(landing_error),
                _ => None,
            };
            summarize(m, c, o, nominal)
        })
        .collect();
    Ok(Study {
        report: StudyReport {
            format_version: 1,
            trials: n,
            seed: cfg.seed,
            sigmas: cfg.sigmas,
            rows,
        },
        outcomes,
    })
}

/// The serial runner for [`study`]: `(0..n).map(job).collect()`.
pub fn serial_runner(n: usize, job: &(dyn Fn(usize) -> TrialOutcome + Sync)) -> Vec<TrialOutcome> {
    (0..n).map(job).collect()
}
