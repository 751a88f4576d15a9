//! The closed-loop simulator: the ball flies under the full model, the paddle follows the
//! plan's commanded motion, and the rebound happens where they actually meet. It measures
//! what the seed paper's Sec. 6.1 and Tables 3-5 measure.

use ball_dynamics::hybrid::{Bounce, HybridPath, MAX_BOUNCES};
use ball_dynamics::{BallState, FlightOptions, FullModel, table};
use nalgebra::{SVector, Vector3};
use rk45::{Control, Direction, Events, Options};

use batting_planner::plan::{ImpactPlan, Plan, TimedBallState};
use batting_planner::request::PlanRequest;
use batting_planner::stages::predict_return;
use batting_planner::stroke::PaddlePose;
use batting_planner::{Error, contact};

/// How the simulated stroke ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The paddle hit the ball and the ball came down to the target's height.
    Returned,
    /// The ball never met the paddle's front face within its disc.
    Miss,
}

/// The actual contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Time of contact, s.
    pub time: f64,
    /// Ball centre at contact, m.
    pub ball_position: Vector3<f64>,
    /// Ball state just after the rebound.
    pub after: BallState,
}

/// Where and when a ball lands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// Landing time (scenario clock), s.
    pub time: f64,
    /// Landing point (the ball's centre), m.
    pub position: Vector3<f64>,
}

/// The simulated stroke, with the paper's measures and signs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationReport {
    /// Returned or missed.
    pub outcome: Outcome,
    /// The contact, if any.
    pub contact: Option<Contact>,
    /// Where and when the returned ball landed, if the ball was hit.
    pub landing: Option<Landing>,
    /// Δt_i = planned − actual impact time, s.
    pub impact_time_error: Option<f64>,
    /// Δp_i = |planned − actual impact position of the ball centre|, m.
    pub impact_position_error: Option<f64>,
    /// Δt_d = wanted (t_i + T) − actual landing time, s.
    pub landing_time_error: Option<f64>,
    /// Δp_d = |actual − wanted landing point|, m.
    pub landing_position_error: Option<f64>,
    /// Whether the returned ball cleared the net.
    pub cleared_net: bool,
    /// Whether it landed on the opponent's court.
    pub landed_on_opponent_court: bool,
}

/// How long after the planned impact the simulator keeps looking for a contact, s.
pub(crate) const CONTACT_HORIZON: f64 = 0.3;
/// Largest integration step of the simulated approach, s: the paddle sweeps through the
/// ball's path, and the contact event is detected by a sign change over each step.
const SIM_MAX_STEP: f64 = 2e-3;

/// The most flight arcs the simulated approach flies: the first, and one after each table
/// bounce the ball's hybrid path holds.
const MAX_SIM_ARCS: usize = MAX_BOUNCES + 1;

/// Simulates the stroke of `plan` against the ball of `req` (for a track, the fitted state
/// at its last measurement is taken as the truth). On an arm ([`Plan::joints`]) the paddle
/// follows the joint plan through forward kinematics.
///
/// The incoming ball flies through its table bounces: its hybrid path (`ball-dynamics`)
/// gives the bounces before the contact horizon, and each flight arc between them (from the
/// state leaving a bounce) is integrated with the paddle-contact event, until the paddle
/// meets the ball. A ball that does not bounce is one arc, as before.
pub fn simulate(req: &PlanRequest, plan: &Plan) -> Result<SimulationReport, Error> {
    let TimedBallState {
        time: t0,
        state: s0,
    } = plan.ball_start;
    let t_end = plan.impact.time + req.params().delta + CONTACT_HORIZON;
    let path = if t_end > t0 {
        Some(HybridPath::new(
            &req.params().ball,
            t0,
            &s0,
            t_end,
            &FlightOptions::planning(),
        )?)
    } else {
        None
    };
    let bounces = path.as_ref().map_or(&[][..], |p| p.bounces());
    // On an arm, the paddle is where the joint plan puts it (forward kinematics): what is
    // simulated is what the arm does.
    simulate_motion(
        req,
        plan.ball_start,
        bounces,
        &plan.impact,
        |t| match &plan.joints {
            Some(j) => j.paddle_at(t),
            None => plan.motion.eval(t),
        },
    )
}

/// The closed loop for any commanded paddle motion (`motion(t)`, e.g. a plan's, or the
/// composition of replans): the true ball `truth` (its state at its time, and `bounces`, its
/// table bounces from its hybrid path) flies against the paddle; the measures are taken
/// against the planned impact `planned`.
pub fn simulate_motion(
    req: &PlanRequest,
    truth: TimedBallState,
    bounces: &[Bounce],
    planned: &ImpactPlan,
    motion: impl Fn(f64) -> Result<PaddlePose, Error>,
) -> Result<SimulationReport, Error> {
    let p = &req.params();
    let TimedBallState {
        time: t0,
        state: s0,
    } = truth;
    let r = p.ball.r;
    // The first failure to evaluate the paddle's motion, reported after the flight (the
    // event function cannot return it): a motion that cannot be evaluated is not a miss.
    let motion_error: core::cell::Cell<Option<Error>> = core::cell::Cell::new(None);
    let events = Events {
        g: |t: f64, y: &SVector<f64, 6>| {
            // Signed distance of the ball centre from the paddle's front face, minus r.
            match motion(t) {
                Ok(pose) => {
                    let c = Vector3::new(y[0], y[1], y[2]);
                    [pose.normal().dot(&(c - pose.position)) - r]
                }
                Err(e) => {
                    let first = motion_error.take().unwrap_or(e);
                    motion_error.set(Some(first));
                    [1.0]
                }
            }
        },
        direction: [Direction::Falling],
    };
    let opts = Options {
        h_max: SIM_MAX_STEP,
        ..FlightOptions::planning().integrator
    };
    let t_end = planned.time + p.delta + CONTACT_HORIZON;
    // The arcs: the start, then the state leaving each bounce before t_end.
    let mut arcs = [(t0, s0); MAX_SIM_ARCS];
    let mut n_arcs = 1;
    for b in bounces
        .iter()
        .filter(|b| b.t < t_end)
        .take(MAX_SIM_ARCS - 1)
    {
        arcs[n_arcs] = (b.t, b.after);
        n_arcs += 1;
    }
    let mut contact_pose = None;
    let mut stopped = None;
    let mut spin = s0.spin;
    for k in 0..n_arcs {
        let (ta, sa) = arcs[k];
        let tb = if k + 1 < n_arcs { arcs[k + 1].0 } else { t_end };
        if tb <= ta {
            continue;
        }
        let model = FullModel::new(&p.ball, sa.spin);
        let sol =
            rk45::integrate_with_events(&model, ta, sa.to_vector(), tb, &opts, &events, |hit| {
                let pose = match motion(hit.t) {
                    Ok(pose) => pose,
                    Err(e) => {
                        let first = motion_error.take().unwrap_or(e);
                        motion_error.set(Some(first));
                        return Control::Stop;
                    }
                };
                let c = Vector3::new(hit.y[0], hit.y[1], hit.y[2]);
                let d = contact::distance_to_disc(&pose, p.paddle_radius, &c).normal_offset;
                let n = pose.normal();
                let rho = ((c - pose.position) - n * d).norm();
                if rho <= p.paddle_radius {
                    contact_pose = Some(pose);
                    Control::Stop
                } else {
                    Control::Continue
                }
            })?;
        if let Some(e) = motion_error.take() {
            return Err(e);
        }
        if sol.stopped_by.is_some() {
            stopped = sol.stopped_by;
            spin = sa.spin;
            break;
        }
    }
    let (Some(hit), Some(pose)) = (stopped, contact_pose) else {
        return Ok(SimulationReport {
            outcome: Outcome::Miss,
            contact: None,
            landing: None,
            impact_time_error: None,
            impact_position_error: None,
            landing_time_error: None,
            landing_position_error: None,
            cleared_net: false,
            landed_on_opponent_court: false,
        });
    };
    let before = BallState::from_vector(&hit.y, spin);
    let n = pose.normal();
    // The reset map with the velocity of the paddle's material point at the contact.
    let contact_point = before.position - n * r;
    let after = reset_map::forward(
        &p.reset_parameters(),
        &reset_map::BallTwist {
            velocity: before.velocity,
            spin: before.spin,
        },
        &reset_map::PaddleState {
            orientation: pose.orientation,
            velocity: pose.point_velocity(&contact_point),
        },
    )?;
    let after = BallState::new(before.position, after.velocity, after.spin);
    let batting_planner::stages::ReturnPrediction {
        landing_time: t_land,
        landing_position: p_land,
        net_clearance: net,
    } = predict_return(
        &p.ball,
        &after,
        hit.t,
        req.target().z,
        &FlightOptions::planning(),
    )?;
    Ok(SimulationReport {
        outcome: Outcome::Returned,
        contact: Some(Contact {
            time: hit.t,
            ball_position: before.position,
            after,
        }),
        landing: Some(Landing {
            time: t_land,
            position: p_land,
        }),
        impact_time_error: Some(planned.time - hit.t),
        impact_position_error: Some((planned.ball_position - before.position).norm()),
        landing_time_error: Some(planned.time + req.flight_time() - t_land),
        landing_position_error: Some((p_land - req.target()).norm()),
        cleared_net: net.is_some_and(|c| c > 0.0),
        landed_on_opponent_court: table::over_opponent_court(&p_land),
    })
}
