//! The closed loop with replanning: a simulated vision system measures the
//! incoming ball, an estimator refits its state over a sliding window, the planner replans
//! at a fixed rate, the paddle follows the newest plan, and the true ball meets the paddle.
//!
//! One trial ([`run_trial`]):
//!
//! 1. **Truth.** The ball of the request (its state at t = 0; for a track, the fitted state,
//!    as [`crate::simulate()`] takes it) flies under the full model through its table
//!    bounces ([`HybridPath`]).
//! 2. **Vision.** From t = 0 at `camera_rate_hz` the ball's centre is measured with
//!    independent Gaussian noise of σ = `position_sigma` per component (a seeded
//!    [`crate::robustness::SplitMix64`] stream with Box–Muller normals, so a trial depends
//!    only on its seed).
//! 3. **Estimation.** At each planning instant the state is refitted by
//!    [`aero_solve::fit_track`] (eq. 7 generalised; the spin is known) over the
//!    measurements of the last `window` seconds (at most [`aero_solve::MAX_TRACK_LEN`]),
//!    on the absolute clock: the estimate is the state at the newest measurement. Each fit
//!    starts from the previous one flown to the newest measurement
//!    (`TrackOptions::initial_guess`; 3 flights instead of 4-6 from the polynomial guess).
//! 4. **Planning.** The first plan at t = `startup` from the paddle's start state
//!    ([`Replanner::plan_from`]; the paddle waits there until then), then — with
//!    `replan_rate_hz` — a replan at every tick of that clock while `t < t_i − ε`
//!    ([`Replanner::replan`], warm-started), skipped when no new measurement arrived
//!    since the last one (it would reproduce the plan). Planning is instantaneous on the
//!    simulated clock (its wall time is measured, not simulated). A replan that fails (the
//!    fit, or the plan's checks) leaves the previous plan in command and is counted.
//! 5. **Execution.** The commanded motion is the piecewise composition
//!    ([`ComposedMotion`]): the start state until the first plan, then each plan's motion
//!    from its own start time on. It is continuous in position, velocity, orientation and
//!    angular velocity at every switch (the replan's contract, `replan::CONTINUITY_TOLERANCE`).
//! 6. **Contact.** The true ball is flown against the composed paddle with the contact
//!    event of [`crate::simulate()`] (the same logic, here for a composed motion): the
//!    rebound happens where they actually meet, by the reset map with the velocity of the
//!    paddle's material point, and the return is flown to the target's height.
//!
//! [`run_row`] runs many trials of one configuration and [`aggregate`] summarises them in
//! a [`ReplanRow`] (JSON field names as the robustness study's rows, plus the planning
//! time per stroke).

use std::time::Instant;

use aero_solve::Measurement;
use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::{BallState, FlightOptions};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use batting_format::scenario::{DEFAULT_POSITION_SIGMA, DEFAULT_VELOCITY_SIGMA};
use batting_planner::limits::HORIZON;
use batting_planner::plan::{ImpactPlan, Plan, TimedBallState};
use batting_planner::replan::{ReplanOptions, Replanner, WarmGuess};
use batting_planner::request::TrackSigmas;
use batting_planner::request::{BallSource, PaddleStart, PlanRequest};
use batting_planner::stroke::PaddlePose;
use batting_planner::{Error, layers};

use crate::robustness::SplitMix64;
use crate::simulate::{CONTACT_HORIZON, SimulationReport};
use crate::stats::nearest_rank;

/// The fastest camera the replanning study simulates, Hz: ten times the ≈ 1 kHz of the
/// fastest vision systems of table-tennis robots, and a cap on the measurements a trial
/// simulates and keeps (at most 3 s × 10 kHz = 30,000).
pub const MAX_CAMERA_RATE_HZ: f64 = 10_000.0;

/// Settings of a closed-loop trial. [`Default`] gives the study's values, documented on
/// each field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReplanConfig {
    /// Standard deviation of each measured position component, m (≥ 0; 0: exact
    /// measurements). Default 0.002 (σ = 2 mm).
    pub position_sigma: f64,
    /// Measurement rate from t = 0, Hz (> 0). Default 500.
    pub camera_rate_hz: f64,
    /// The estimator's sliding window: the fit uses the measurements of the last this many
    /// seconds (> 0; at most [`aero_solve::MAX_TRACK_LEN`] of them). Default 0.1.
    pub window: f64,
    /// The first plan is made at this time, from the measurements so far, s (> 0).
    /// Default 0.05.
    pub startup: f64,
    /// Replanning rate, Hz (> 0), or `None`: the single plan from the first estimate.
    /// Default `None`.
    pub replan_rate_hz: Option<f64>,
    /// Warm-start the replans. Default `true`.
    pub warm_start: bool,
    /// Estimate the spin with the state from each window (`ball_estimation`'s fit through
    /// bounces, prior 0 ± 150 rad/s; the window needs 8 points over 0.05 s) instead of
    /// knowing it. Default `false`.
    #[serde(default)]
    pub estimate_spin: bool,
}

impl Default for ReplanConfig {
    fn default() -> Self {
        Self {
            position_sigma: DEFAULT_POSITION_SIGMA,
            camera_rate_hz: 500.0,
            window: 0.1,
            startup: 0.05,
            replan_rate_hz: None,
            warm_start: true,
            estimate_spin: false,
        }
    }
}

impl ReplanConfig {
    /// The default configuration replanning at `hz` (Hz).
    pub fn replanning_at(hz: f64) -> Self {
        Self {
            replan_rate_hz: Some(hz),
            ..Self::default()
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |field: &'static str, v: f64, what: &str| Error::InvalidField {
            field,
            reason: format!("{v} must be {what}"),
        };
        if !(self.position_sigma.is_finite() && self.position_sigma >= 0.0) {
            return Err(bad(
                "position_sigma",
                self.position_sigma,
                "finite and >= 0 m",
            ));
        }
        for (field, v) in [
            ("camera_rate_hz", self.camera_rate_hz),
            ("window", self.window),
            ("startup", self.startup),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v, "finite and > 0"));
            }
        }
        if self.camera_rate_hz > MAX_CAMERA_RATE_HZ {
            return Err(Error::InvalidField {
                field: "camera_rate_hz",
                reason: format!(
                    "{} Hz exceeds the accepted {MAX_CAMERA_RATE_HZ} Hz by {} Hz (every \
                     measurement of a trial is simulated and kept)",
                    self.camera_rate_hz,
                    self.camera_rate_hz - MAX_CAMERA_RATE_HZ
                ),
            });
        }
        for (field, v) in [("window", self.window), ("startup", self.startup)] {
            if v > HORIZON {
                return Err(Error::InvalidField {
                    field,
                    reason: format!(
                        "{v} s exceeds the prediction horizon of {HORIZON} s by {} s",
                        v - HORIZON
                    ),
                });
            }
        }
        if let Some(hz) = self.replan_rate_hz {
            if !(hz.is_finite() && hz > 0.0) {
                return Err(bad("replan_rate_hz", hz, "finite and > 0 Hz"));
            }
            if hz > self.camera_rate_hz {
                return Err(Error::InvalidField {
                    field: "replan_rate_hz",
                    reason: format!(
                        "{hz} Hz exceeds the camera rate {} Hz by {} Hz (a replan needs a new \
                         measurement)",
                        self.camera_rate_hz,
                        hz - self.camera_rate_hz
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The commanded motion of a closed loop: the paddle's start state until the first plan,
/// then each plan's motion from its own start time (its trajectory's `t_a`) on.
#[derive(Debug, Clone)]
pub struct ComposedMotion {
    start: PaddleStart,
    plans: Vec<Plan>,
}

impl ComposedMotion {
    /// A motion that holds `start` (its position and orientation; the velocities as given)
    /// until the first plan.
    pub fn new(start: PaddleStart) -> Self {
        Self {
            start,
            plans: Vec::new(),
        }
    }

    /// Hands the command to `plan` from its start time on; it must start after the
    /// current plan's start.
    pub fn push(&mut self, plan: Plan) -> Result<(), Error> {
        let t = plan.motion.trajectory.t_a();
        if let Some(last) = self.plans.last()
            && t <= last.motion.trajectory.t_a()
        {
            return Err(Error::InvalidField {
                field: "plan",
                reason: format!(
                    "starts at {t} s, not after the current plan's start {} s",
                    last.motion.trajectory.t_a()
                ),
            });
        }
        self.plans.push(plan);
        Ok(())
    }

    /// The plans in command order.
    pub fn plans(&self) -> &[Plan] {
        &self.plans
    }

    /// The plan in command at `t` (the newest that started at or before `t`).
    pub fn plan_at(&self, t: f64) -> Option<&Plan> {
        let i = self
            .plans
            .partition_point(|p| p.motion.trajectory.t_a() <= t);
        i.checked_sub(1).map(|i| &self.plans[i])
    }

    /// The commanded state at `t`.
    pub fn eval(&self, t: f64) -> Result<PaddlePose, Error> {
        match self.plan_at(t) {
            Some(p) => p.motion.eval(t),
            None => Ok(PaddlePose {
                t,
                position: self.start.position,
                velocity: self.start.velocity,
                acceleration: Vector3::zeros(),
                orientation: self.start.orientation,
                angular_velocity: self.start.angular_velocity,
                angular_acceleration: Vector3::zeros(),
            }),
        }
    }
}

/// What one closed-loop trial measured.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    /// The true ball against the composed paddle motion, with the paper's measures (the
    /// planned impact is the last plan's).
    pub report: SimulationReport,
    /// |landing − target|, m, if the ball was returned.
    pub landing_error: Option<f64>,
    /// Whether the return cleared the net.
    pub cleared_net: bool,
    /// Whether it landed on the opponent's court.
    pub on_opponent_court: bool,
    /// Plans in command over the stroke: the first and every successful replan.
    pub plans: usize,
    /// Replans that failed (the previous plan stayed in command).
    pub failed_replans: usize,
    /// Replan ticks skipped because no measurement arrived since the last plan.
    pub skipped_replans: usize,
    /// Wall time spent planning (the first plan and all replans, their checks included),
    /// µs.
    pub planning_us: f64,
    /// Wall time spent fitting the estimates, µs.
    pub estimation_us: f64,
    /// Backward-solution iterations summed over the successful replans.
    pub replan_backward_iterations: usize,
    /// Successful replans whose shooting converged from the warm start (the others used
    /// the closed form, or fell back to the cold path).
    pub replan_shooting_warm: usize,
    /// Successful replans in which a warm start failed and its layer fell back to the
    /// cold path.
    pub replan_fallbacks: usize,
    /// The last plan's impact.
    pub final_impact: ImpactPlan,
    /// The first plan's impact.
    pub first_impact: ImpactPlan,
}

/// The truth of a request: its state at t = 0, or a track's fit (at its last measurement).
fn truth_of(req: &PlanRequest) -> Result<(f64, BallState), Error> {
    match &req.ball() {
        BallSource::State(s) => Ok((0.0, *s)),
        BallSource::Track {
            points,
            spin,
            sigmas,
            ..
        } => layers::fit_track(&req.params().ball, points, *spin, *sigmas)
            .map(|fit| (fit.time, fit.state)),
    }
}

/// Frames and planning ticks are multiples of their periods on the same clock; a frame
/// this close after a tick (s) counts as arrived (the rounding of `k / rate`).
const CLOCK_SLACK: f64 = 1e-9;

/// One closed-loop trial of `req` (fixed-time impact selection; its ball is the truth) with
/// the settings `cfg`, the measurement noise drawn from `seed`. See the module docs. The
/// result depends only on `(req, cfg, seed)`, except for the measured wall times.
///
/// # Errors
/// Invalid settings or request (another impact selection than the fixed time); the first
/// fit or the first plan failing (there is nothing to command then); a failure of the
/// truth's flight or the contact simulation.
pub fn run_trial(req: &PlanRequest, cfg: &ReplanConfig, seed: u64) -> Result<TrialResult, Error> {
    run_trial_with_motion(req, cfg, seed).map(|(r, _)| r)
}

/// [`run_trial`], also returning the composed paddle motion (every plan in command).
pub fn run_trial_with_motion(
    req: &PlanRequest,
    cfg: &ReplanConfig,
    seed: u64,
) -> Result<(TrialResult, ComposedMotion), Error> {
    cfg.validate()?;
    if req.impact() != batting_planner::impact::ImpactSelection::Time {
        return Err(Error::InvalidField {
            field: "impact",
            reason: "the closed-loop trial strikes at a fixed impact time (impact.time)".into(),
        });
    }
    let p = &req.params();
    let opts = FlightOptions::planning();
    let (t_truth, truth) = truth_of(req)?;
    let spin = truth.spin;
    let t_i = req.impact_time();
    let t_end = t_i + p.delta + CONTACT_HORIZON;
    let truth_path = Box::new(HybridPath::new(&p.ball, t_truth, &truth, t_end, &opts)?);

    // The vision system: every frame up to t_i − ε (none is used after).
    let dt_cam = 1.0 / cfg.camera_rate_hz;
    let t_last = t_i - p.epsilon;
    // The robustness study's generator, seeded with `seed` itself; one normal per pair.
    let mut noise = SplitMix64::new(seed);
    let mut normal = move || noise.normal_pair().0;
    let mut track: Vec<Measurement> = Vec::new();
    let mut k = 0u64;
    loop {
        let t = t_truth + k as f64 * dt_cam;
        if t > t_last {
            break;
        }
        let c = truth_path.eval(t)?.position;
        let e = Vector3::new(normal(), normal(), normal()) * cfg.position_sigma;
        track.push(Measurement::position(t, c + e));
        k += 1;
    }

    // The estimator: the fit over the sliding window ending at the newest measurement at or
    // before t. The noise level only weights the residuals (all alike here), so exact
    // measurements are fitted with the default weights.
    let fit_sigmas = TrackSigmas {
        position: if cfg.position_sigma > 0.0 {
            cfg.position_sigma
        } else {
            DEFAULT_POSITION_SIGMA
        },
        velocity: DEFAULT_VELOCITY_SIGMA,
    };
    let mut estimation_us = 0.0;
    // Each fit starts from the previous one flown to the newest measurement (a warm start:
    // one measurement more, one older dropped, moves the optimum by a fraction of σ).
    let mut previous: Option<(f64, BallState)> = None;
    let mut estimate = |t: f64| -> Result<(usize, TimedBallState), Error> {
        let hi = track.partition_point(|m| m.time <= t + CLOCK_SLACK);
        let lo = track[..hi]
            .partition_point(|m| m.time < t - cfg.window)
            .max(hi.saturating_sub(aero_solve::MAX_TRACK_LEN));
        let t0 = Instant::now();
        let window = &track[lo..hi];
        let guess = match (previous, window.last()) {
            (Some((tp, sp)), Some(last)) => {
                ball_dynamics::propagate(&p.ball, &sp, last.time - tp, &FlightOptions::planning())
                    .ok()
                    .map(|(s, _)| s)
            }
            _ => None,
        };
        let fit = if cfg.estimate_spin {
            batting_planner::estimate::estimate_start(
                &p.ball,
                window,
                batting_planner::estimate::SpinPrior::default(),
                fit_sigmas.position,
            )
            .map(|est| est.fit)
        } else {
            layers::fit_track_from(&p.ball, window, spin, fit_sigmas, guess.as_ref())
        };
        estimation_us += t0.elapsed().as_secs_f64() * 1e6;
        let fit = fit?;
        previous = Some((fit.time, fit.state));
        Ok((hi, fit))
    };

    // The first plan, from the paddle's start state at t = startup.
    let mut replanner = Box::new(Replanner::new());
    let t_start = t_truth + cfg.startup;
    let (mut used, first_estimate) = estimate(t_start)?;
    let first = replanner.plan_from(
        t_start,
        &req.paddle(),
        req,
        Some(&first_estimate),
        &WarmGuess::default(),
    )?;
    let mut planning_us = first.plan.timing.total;
    let first_impact = first.plan.impact;
    let mut motion = ComposedMotion::new(req.paddle());
    motion.push(first.plan)?;

    // The replans.
    let (mut failed_replans, mut skipped_replans) = (0usize, 0usize);
    let (mut backward_iterations, mut shooting_warm, mut fallbacks) = (0usize, 0usize, 0usize);
    if let Some(hz) = cfg.replan_rate_hz {
        let replan_opts = ReplanOptions {
            warm_start: cfg.warm_start,
        };
        for j in 1u64.. {
            let t_now = t_start + j as f64 / hz;
            let Some(current) = motion.plans().last() else {
                break;
            };
            if t_now >= current.motion.arc_end() || t_now >= t_last {
                break;
            }
            let hi = track.partition_point(|m| m.time <= t_now + CLOCK_SLACK);
            if hi == used {
                skipped_replans += 1;
                continue;
            }
            let result = estimate(t_now).and_then(|(hi, est)| {
                used = hi;
                replanner.replan(current, t_now, req, Some(&est), &replan_opts)
            });
            match result {
                Ok(r) => {
                    planning_us += r.plan.timing.total;
                    backward_iterations += r.stats.backward_iterations;
                    shooting_warm +=
                        usize::from(r.stats.trajectory == se3_geodesic::WarmStart::Converged);
                    fallbacks += usize::from(
                        r.stats.trajectory == se3_geodesic::WarmStart::FellBack
                            || r.stats.backward == aero_solve::WarmStart::FellBack,
                    );
                    motion.push(r.plan)?;
                }
                Err(_) => failed_replans += 1,
            }
        }
    }

    let final_impact = motion.plans().last().map_or(first_impact, |p| p.impact);
    let truth = TimedBallState {
        time: t_truth,
        state: truth,
    };
    let report = simulate_composed(req, truth, &truth_path, &motion, &final_impact)?;
    let result = TrialResult {
        landing_error: report.landing_position_error,
        cleared_net: report.cleared_net,
        on_opponent_court: report.landed_on_opponent_court,
        report,
        plans: motion.plans().len(),
        failed_replans,
        skipped_replans,
        planning_us,
        estimation_us,
        replan_backward_iterations: backward_iterations,
        replan_shooting_warm: shooting_warm,
        replan_fallbacks: fallbacks,
        final_impact,
        first_impact,
    };
    Ok((result, motion))
}

/// The true ball `truth` (state at its time; `path` its hybrid path to beyond the contact
/// horizon) against the composed paddle `motion`, by [`crate::simulate::simulate_motion`]
/// (the measures against the planned impact `planned`).
pub fn simulate_composed(
    req: &PlanRequest,
    truth: TimedBallState,
    path: &HybridPath,
    motion: &ComposedMotion,
    planned: &ImpactPlan,
) -> Result<SimulationReport, Error> {
    crate::simulate::simulate_motion(req, truth, path.bounces(), planned, |t| motion.eval(t))
}

/// Nearest-rank percentiles of the landing error over the returned balls, m (`null` when
/// none returned; the robustness study's convention: the ⌈q n⌉-th smallest).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    /// Median, m.
    pub median: Option<f64>,
    /// 90th percentile, m.
    pub p90: Option<f64>,
    /// 99th percentile, m.
    pub p99: Option<f64>,
}

/// One configuration's trials, summarised (field names as the robustness study's rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplanRow {
    /// Replanning rate, Hz; `null`: the single plan from the first estimate.
    pub replan_rate_hz: Option<f64>,
    /// Whether the estimator estimated the spin (absent: it knew it).
    #[serde(default, skip_serializing_if = "core::ops::Not::not")]
    pub spin_estimated: bool,
    /// Camera rate, Hz.
    pub camera_rate_hz: f64,
    /// Measurement noise per position component, m.
    pub position_sigma_m: f64,
    /// Trials run.
    pub trials: usize,
    /// Landing error over the returned balls, m.
    pub landing_error_m: Percentiles,
    /// Fraction of all trials returned with landing error ≤ 5 cm.
    pub within_5cm: f64,
    /// Fraction of all trials returned with landing error ≤ 10 cm.
    pub within_10cm: f64,
    /// Fraction of all trials whose return cleared the net and landed on the opponent's
    /// court.
    pub cleared_net_and_on_court: f64,
    /// Trials returned.
    pub returned: usize,
    /// Trials where the true ball missed the paddle.
    pub missed: usize,
    /// Trials that errored (the first plan, or the simulation), not counted as landings.
    pub failed: usize,
    /// Mean wall time spent planning per stroke (first plan and replans), µs.
    pub planning_us_per_stroke: f64,
    /// Mean wall time of one plan or replan, µs.
    pub planning_us_per_plan: f64,
    /// Mean wall time spent fitting estimates per stroke, µs.
    pub estimation_us_per_stroke: f64,
    /// Mean number of plans in command per stroke.
    pub plans_per_stroke: f64,
    /// Mean number of failed replans per stroke.
    pub failed_replans_per_stroke: f64,
}

/// Summarises the trials of one configuration.
pub fn aggregate(cfg: &ReplanConfig, results: &[Result<TrialResult, Error>]) -> ReplanRow {
    let n = results.len();
    let ok: Vec<&TrialResult> = results.iter().filter_map(|r| r.as_ref().ok()).collect();
    let mut errors: Vec<f64> = ok.iter().filter_map(|r| r.landing_error).collect();
    errors.sort_by(f64::total_cmp);
    let frac = |count: usize| if n == 0 { 0.0 } else { count as f64 / n as f64 };
    let mean = |f: &dyn Fn(&TrialResult) -> f64| {
        if ok.is_empty() {
            0.0
        } else {
            ok.iter().map(|r| f(r)).sum::<f64>() / ok.len() as f64
        }
    };
    let plans: f64 = ok.iter().map(|r| r.plans as f64).sum();
    let planning: f64 = ok.iter().map(|r| r.planning_us).sum();
    ReplanRow {
        replan_rate_hz: cfg.replan_rate_hz,
        spin_estimated: cfg.estimate_spin,
        camera_rate_hz: cfg.camera_rate_hz,
        position_sigma_m: cfg.position_sigma,
        trials: n,
        landing_error_m: Percentiles {
            median: nearest_rank(&errors, 0.5),
            p90: nearest_rank(&errors, 0.9),
            p99: nearest_rank(&errors, 0.99),
        },
        within_5cm: frac(errors.iter().filter(|&&e| e <= 0.05).count()),
        within_10cm: frac(errors.iter().filter(|&&e| e <= 0.10).count()),
        cleared_net_and_on_court: frac(
            ok.iter()
                .filter(|r| r.landing_error.is_some() && r.cleared_net && r.on_opponent_court)
                .count(),
        ),
        returned: errors.len(),
        missed: ok.len() - errors.len(),
        failed: n - ok.len(),
        planning_us_per_stroke: mean(&|r| r.planning_us),
        planning_us_per_plan: if plans > 0.0 { planning / plans } else { 0.0 },
        estimation_us_per_stroke: mean(&|r| r.estimation_us),
        plans_per_stroke: mean(&|r| r.plans as f64),
        failed_replans_per_stroke: mean(&|r| r.failed_replans as f64),
    }
}

/// Runs `trials` trials of `cfg` (trial k seeded `seed + k`) and summarises them.
pub fn run_row(req: &PlanRequest, cfg: &ReplanConfig, trials: usize, seed: u64) -> ReplanRow {
    let results: Vec<Result<TrialResult, Error>> = (0..trials as u64)
        .map(|k| run_trial(req, cfg, seed.wrapping_add(k)))
        .collect();
    aggregate(cfg, &results)
}
