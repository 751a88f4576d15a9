//! Data preparation: the scenario planned and simulated, and the samples each panel draws
//! (the ball's and the paddle's paths, the paddle's speeds and the cost gap), computed apart
//! from the drawing so that they can be checked.

use ball_dynamics::FlightOptions;
use nalgebra::Vector3;

use batting_format::Scenario;
use batting_format::output::COMMAND_TAIL;
use batting_planner::contact::BallPath;
use batting_planner::{Error, Plan, PlanRequest, plan};
use batting_sim::simulate::{SimulationReport, simulate};

use crate::error::FigureError;

/// Sample spacing of every plotted time series, s. The paddle's fastest feature, the
/// exp(−μ t) decay with μ = 50 1/s (Sec. 6.3), has a 20 ms time constant: 2 ms draws it
/// smoothly, and a 1.1 s stroke stays a few hundred points per curve.
pub const SAMPLE_STEP: f64 = 2e-3;

/// How long the ball is drawn after the planned impact when the paddle misses it, s.
pub const MISS_TAIL: f64 = 0.2;

/// Fewest samples of one time series (the step shrinks below [`SAMPLE_STEP`] to get them).
pub const MIN_SAMPLES: usize = 400;

/// Most samples of one time series: bounds the work for a stroke of many seconds.
pub const MAX_SAMPLES: usize = 20_000;

/// The ball's centre over time, as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct BallTrace {
    /// (time s, centre m), time increasing.
    pub samples: Vec<(f64, Vector3<f64>)>,
    /// The index of the contact sample (where the returned flight starts), if the paddle
    /// hit the ball.
    pub contact: Option<usize>,
}

/// One planned stroke and its closed-loop simulation.
#[derive(Debug, Clone)]
pub struct StrokeRun {
    /// The validated request.
    pub request: PlanRequest,
    /// The plan.
    pub plan: Plan,
    /// The simulation of the plan against the request's ball.
    pub report: SimulationReport,
}

impl StrokeRun {
    /// Plans and simulates `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Self, FigureError> {
        let request = scenario.to_request()?;
        let plan = plan(&request)?;
        let report = simulate(&request, &plan)?;
        Ok(Self {
            request,
            plan,
            report,
        })
    }

    /// The ball's centre in the closed-loop simulation, every [`SAMPLE_STEP`] from the
    /// start of its known flight, the contact and the landing included exactly: the incoming
    /// flight to the contact, then the returned flight to the landing (on a miss, the
    /// incoming flight until [`MISS_TAIL`] after the planned impact).
    pub fn ball_samples(&self) -> Result<BallTrace, FigureError> {
        let p = &self.request.params().ball;
        let opts = FlightOptions::planning();
        let (t0, s0) = (self.plan.ball_start.time, self.plan.ball_start.state);
        let mut out = Vec::new();
        match (self.report.contact, self.report.landing) {
            (Some(c), Some(landing)) => {
                let t_land = landing.time;
                let incoming = BallPath::new(p, t0, &s0, c.time, &opts)?;
                for t in times(t0, c.time, &[])? {
                    out.push((t, incoming.eval(t).position));
                }
                let k = out.len() - 1;
                // The returned flight starts from the simulated rebound, exactly.
                out[k].1 = c.ball_position;
                let returned = BallPath::new(p, c.time, &c.after, t_land, &opts)?;
                for t in times(c.time, t_land, &[])?.into_iter().skip(1) {
                    out.push((t, returned.eval(t).position));
                }
                Ok(BallTrace {
                    samples: out,
                    contact: Some(k),
                })
            }
            _ => {
                let t1 = self.plan.impact.time + MISS_TAIL;
                let incoming = BallPath::new(p, t0, &s0, t1, &opts)?;
                for t in times(t0, t1, &[self.plan.impact.time])? {
                    out.push((t, incoming.eval(t).position));
                }
                Ok(BallTrace {
                    samples: out,
                    contact: None,
                })
            }
        }
    }

    /// The commanded paddle centre over the whole command, from t = 0 to
    /// t_i + δ + [`COMMAND_TAIL`], with the arc's end and the
    /// impact included exactly.
    pub fn paddle_samples(&self) -> Result<Vec<(f64, Vector3<f64>)>, FigureError> {
        let m = &self.plan.motion;
        let t1 = m.impact_time + m.delta + COMMAND_TAIL;
        times(m.trajectory.t_a(), t1, &[m.arc_end(), m.impact_time])?
            .into_iter()
            .map(|t| Ok((t, m.eval(t)?.position)))
            .collect()
    }
}

/// Times from `t0` to `t1` every [`SAMPLE_STEP`] (or closer, for [`MIN_SAMPLES`]), both ends and the `extra` times inside
/// included, sorted.
fn times(t0: f64, t1: f64, extra: &[f64]) -> Result<Vec<f64>, FigureError> {
    if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
        return Err(FigureError::Invalid {
            what: "time span",
            reason: format!("[{t0}, {t1}] s is not a finite, ordered interval"),
        });
    }
    // At least MIN_SAMPLES per curve, so that a short arc (the 0.08 s of the comparative
    // cases) is drawn smoothly too.
    let step = SAMPLE_STEP.min((t1 - t0) / MIN_SAMPLES as f64);
    let n = if step > 0.0 {
        ((t1 - t0) / step).ceil() as usize
    } else {
        0
    };
    if n > MAX_SAMPLES {
        return Err(FigureError::Invalid {
            what: "time span",
            reason: format!(
                "[{t0}, {t1}] s needs {n} samples at {SAMPLE_STEP} s; at most {MAX_SAMPLES} are drawn"
            ),
        });
    }
    let mut ts: Vec<f64> = (0..n).map(|k| t0 + step * k as f64).collect();
    ts.push(t1);
    ts.extend(extra.iter().copied().filter(|t| *t > t0 && *t < t1));
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    Ok(ts)
}

/// The commanded paddle's speeds and the acceleration functional's gap over time.
#[derive(Debug, Clone, PartialEq)]
pub struct PaddleHistory {
    /// Sample times, s (from 0 to t_i + δ + 0.1 s).
    pub time: Vec<f64>,
    /// |v_P|, m/s.
    pub speed: Vec<f64>,
    /// |ω_P|, rad/s.
    pub angular_speed: Vec<f64>,
    /// J_Euler(t) − J_opt(t) at each sample, with J = α ∫|ω̇|² + β ∫|p̈|² (eq. (12), the
    /// weights α = β = 1 of `se3_geodesic::Options::default()`, which the planner uses),
    /// rad²/s³. Both plans hold still in rotation after t_i − ε and share the translation,
    /// so the gap stays at its value at t_i − ε. `Err` with the reason when the Euler
    /// baseline cannot represent the boundary conditions (it needs R = R_Y(θ) R_X(φ)).
    pub cost_gap: Result<Vec<f64>, String>,
}

/// The paddle's speeds over the whole command and the gap J_Euler(t) − J_opt(t) (the
/// paper's Figures 3(b)-6(c)).
pub fn paddle_history(plan: &Plan) -> Result<PaddleHistory, FigureError> {
    let m = &plan.motion;
    let traj = &m.trajectory;
    let (ta, tb) = (traj.t_a(), traj.t_b());
    let t1 = m.impact_time + m.delta + COMMAND_TAIL;
    let time = times(ta, t1, &[tb, m.impact_time])?;
    let mut speed = Vec::with_capacity(time.len());
    let mut angular_speed = Vec::with_capacity(time.len());
    for &t in &time {
        let pose = m.eval(t)?;
        speed.push(pose.velocity.norm());
        angular_speed.push(pose.angular_velocity.norm());
    }
    let boundary = |s: se3_geodesic::Sample| se3_geodesic::BoundaryState {
        position: s.position,
        velocity: s.velocity,
        orientation: s.orientation,
        angular_velocity: s.angular_velocity,
    };
    let start = boundary(traj.eval(ta).map_err(Error::from)?);
    let end = boundary(traj.eval(tb).map_err(Error::from)?);
    let w = se3_geodesic::Options::default();
    let cost_gap = match se3_geodesic::euler_baseline(&start, &end, ta, tb) {
        Err(e) => Err(e.to_string()),
        Ok(euler) => {
            let mut gap = Vec::with_capacity(time.len());
            for &t in &time {
                let tc = t.min(tb);
                let je = euler.cost_until(tc).map_err(Error::from)?;
                let jo = traj.cost_until(tc).map_err(Error::from)?;
                gap.push(je.weighted(w.alpha, w.beta) - jo.weighted(w.alpha, w.beta));
            }
            Ok(gap)
        }
    };
    Ok(PaddleHistory {
        time,
        speed,
        angular_speed,
        cost_gap,
    })
}

/// One stroke of a batch, for [`batch_landing_plot`](crate::batch_landing_plot).
#[derive(Debug, Clone, PartialEq)]
pub struct BatchPoint {
    /// Where the ball was struck (its centre at the contact), m; `None` if it was not.
    pub impact: Option<Vector3<f64>>,
    /// Where the returned ball landed, m; `None` if it did not.
    pub landing: Option<Vector3<f64>>,
    /// The outcome's name (e.g. `"returned"`, `"miss"`, `"net"`); one colour each.
    pub outcome: String,
}
