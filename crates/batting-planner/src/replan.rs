//! Replanning mid-stroke: a new plan from the paddle's commanded state at the
//! current time along the previous plan, to the impact a new ball estimate implies.
//!
//! At `t_now < t_i − ε` the vision system has a better estimate of the ball. The new plan
//! runs the same composition as [`crate::plan()`] (the seed paper's Figure 2: forward
//! solution (7), backward solution (8), reset-map inverse (9)-(10), the SE(3) trajectory
//! (12)-(16)), except that
//!
//! - the trajectory starts at `t_now` (on the first plan's absolute clock, not reset to 0)
//!   from the state the previous plan commands there: position `p(t_now)`, velocity
//!   `ṗ(t_now)`, orientation `R(t_now)` and body angular velocity `ω(t_now)`, all in
//!   general non-zero. The commanded motion is therefore continuous through a replan in
//!   exactly those four (to [`CONTINUITY_TOLERANCE`]); the accelerations `p̈`, `ω̇` jump,
//!   as the boundary conditions (15)-(16) of eq. (12) allow;
//! - it runs over `[t_now, t_i − ε]`, then the stroke of Sec. 6.3 as before;
//! - the iterative layers are warm-started from the previous solution: the backward solve
//!   from the previous `v⁺` (`aero_solve::BackwardOptions::initial_guess`) — corrected to
//!   first order for the moved impact point and target when the [`Replanner`] holds the
//!   previous solution's landing sensitivity ([`LandingSensitivity`]), and then iterated by
//!   chord steps with that Jacobian (`initial_jacobian`); the shooting of the rotational
//!   BVP from the previous trajectory's unknowns at `t_now`, `ω̇(t_now)` and the first
//!   integral `c` of (14a) (`se3_geodesic::Trajectory::shooting_guess_at`). The restriction
//!   of the previous trajectory to `[t_now, t_i − ε]` solves the new problem when the end
//!   state has not changed (the Euler–Lagrange equations are local in time), so with an
//!   unchanged estimate the warm start is the answer up to the stored path's 1e-9
//!   accuracy. Each layer falls back to its cold start if its warm start fails
//!   ([`ReplanStats`] says what happened);
//! - the early-contact check covers `[t_now, t_i − ε]` (what is already flown is history),
//!   on the ball's hybrid path, stepping by the gap over a relative-speed bound far from
//!   the paddle and as the planner's check (1 ms, refined minima) within 2 cm of it.
//!
//! The impact: for the fixed-time selection (the paper's) the request's `t_i`; for the plane
//! selection, the crossing re-selected on the new estimate's path; for the workspace
//! selection the previous plan's impact time (re-running the search at every replan would
//! cost a search per frame and move the impact with the measurement noise). The ball: the
//! request's (a state at t = 0, or a track), or an estimate `(t, state)` from the caller's
//! estimator.
//!
//! [`Replanner`] keeps the scratch storage (the ball's 132 kB hybrid path, refilled in
//! place) and the last landing sensitivity across replans; [`replan`] and [`replan_with`]
//! are one-off forms. Measured on the Sec. 6.1 stroke (`benches/replan.rs`): a warm replan
//! with the closed loop's typical refinement takes 2 backward flights and 1 variational +
//! 2 final BVP integrations, against 4 flights and 3 + 6 integrations cold.
//!
//! The stages after the impact (backward solution, reset inverse, trajectory) are the
//! planner's own (`planner::stroke_from`, which [`crate::plan()`] runs from the request's
//! paddle at t = 0, cold); a replan runs them from the commanded state with the warm
//! starts and the continuity check.

use std::time::Instant;

use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::{BallState, FlightOptions};
use nalgebra::Vector3;
use se3_geodesic::{BoundaryState, SolverUsed};

use crate::Error;
use crate::contact::{self, Clearance};
use crate::impact::{self, ImpactSelection};
use crate::limits::HORIZON;
use crate::params::PlannerParameters;
use crate::plan::{ImpactPlan, PaddleAtImpact, Plan, StageTimes, TimedBallState};
use crate::request::{PaddleStart, PlanRequest};
pub use crate::stages::{CONTINUITY_TOLERANCE, LandingSensitivity, WarmGuess};
use crate::stages::{
    Stroke, StrokeStart, check_above_floor, check_plan, known_ball, micros, stroke_from,
};
use crate::stroke::{PaddleMotion, PaddlePose};

/// Settings of a replan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplanOptions {
    /// Warm-start the backward solution and the shooting from the previous plan. Default
    /// `true`; `false` plans cold (the same answer to the solvers' tolerances, for
    /// comparison).
    pub warm_start: bool,
}

impl Default for ReplanOptions {
    fn default() -> Self {
        Self { warm_start: true }
    }
}

/// What the iterative layers of a (re)plan did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplanStats {
    /// What became of the backward solution's warm start (`NotGiven` for a cold solve or
    /// the `"liu"` method).
    pub backward: aero_solve::WarmStart,
    /// Iterations (Jacobian evaluations) of the backward solution (0 for `"liu"`, and for
    /// a warm start that landed by chord steps alone).
    pub backward_iterations: usize,
    /// Flights of the backward solution, residual and variational (0 for `"liu"`).
    pub backward_flights: usize,
    /// What became of the shooting's warm start.
    pub trajectory: se3_geodesic::WarmStart,
    /// The solver of the rotational BVP.
    pub solver: SolverUsed,
}

/// A new plan and the work behind it.
#[derive(Debug, Clone)]
pub struct Replanned {
    /// The plan: its motion starts at `t_now`.
    pub plan: Plan,
    /// What the iterative layers did.
    pub stats: ReplanStats,
}

/// The scratch storage of a replanning loop: the incoming ball's hybrid path (about
/// 132 kB), refilled in place at every replan ([`HybridPath::rebuild`]) instead of built
/// anew (which spends 12 of its 16 µs initialising the storage), and the shooting solver's
/// step buffer (150 kB, `se3_geodesic::Scratch`, ≈ 3.4 µs to initialise). Keep one per
/// control loop (boxed, or in a static), and call [`Replanner::replan`] at every new
/// estimate.
#[derive(Debug, Clone, Default)]
pub struct Replanner {
    path: Option<HybridPath>,
    scratch: Option<se3_geodesic::Scratch>,
    /// The last backward solution's sensitivity, with the `v⁺` it belongs to.
    landing: Option<SolvedLanding>,
}

/// A backward solution's landing sensitivity with the post-impact velocity it was solved at
/// ([`Replanner::landing_sensitivity`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolvedLanding {
    /// The solution's v⁺, m/s.
    pub velocity_after: Vector3<f64>,
    /// The landing's sensitivity to v⁺ there.
    pub sensitivity: LandingSensitivity,
}

impl Replanner {
    /// An empty replanner (the storage is created at the first plan).
    pub fn new() -> Self {
        Self::default()
    }

    /// The landing sensitivity of this replanner's last backward solution (method
    /// `"full"`), with the `v⁺` it belongs to: what [`Replanner::replan`] corrects the
    /// previous `v⁺` with when the previous plan is that solution's.
    pub fn landing_sensitivity(&self) -> Option<SolvedLanding> {
        self.landing
    }

    /// Replans at `t_now` (s, on the first plan's clock) from `previous`: the trajectory
    /// starts from the state `previous` commands at `t_now`, the impact is the one the
    /// ball `estimate` implies — the ball's state at a time (s), as a control
    /// loop's estimator hands it over — or, if `None`, `req.ball` (a state at t = 0, or a
    /// track on the same clock). The rest of `req` as for the previous plan (the target
    /// may change). Warm-started unless `opts` says otherwise. See the module docs.
    /// Nothing is allocated on the heap.
    ///
    /// # Errors
    /// [`Error::InvalidField`] (`t_now`) unless `previous`'s arc start ≤ `t_now` < its arc
    /// end and `t_now` < the new `t_i − ε`; any error of [`crate::plan()`]'s stages or
    /// checks (the early-contact check from `t_now`); a non-finite estimate is a
    /// ball-flight error.
    pub fn replan(
        &mut self,
        previous: &Plan,
        t_now: f64,
        req: &PlanRequest,
        estimate: Option<&TimedBallState>,
        opts: &ReplanOptions,
    ) -> Result<Replanned, Error> {
        let motion = &previous.motion;
        let (a, b) = (motion.trajectory.t_a(), motion.arc_end());
        if !(t_now.is_finite() && t_now >= a && t_now < b) {
            return Err(Error::InvalidField {
                field: "t_now",
                reason: format!(
                    "{t_now} s must lie in the previous plan's optimal arc [{a}, {b}) s \
                     (a replan starts from the commanded state before t_i − ε)"
                ),
            });
        }
        let pose = motion.eval(t_now)?;
        let warm = if opts.warm_start {
            let v = previous.impact.ball_velocity_after;
            WarmGuess {
                velocity_after: Some(v),
                shooting: motion.trajectory.shooting_guess_at(t_now).ok(),
                // Only this replanner's own last solution, if it is the previous plan's.
                landing: self.landing.and_then(|memo| {
                    let l = memo.sensitivity;
                    (memo.velocity_after == v && l.impact_position == previous.impact.ball_position)
                        .then_some(l)
                }),
            }
        } else {
            WarmGuess::default()
        };
        self.compose(
            t_now,
            &start_of(&pose),
            req,
            estimate,
            &warm,
            Some(previous.impact.time),
        )
    }

    /// A plan whose trajectory starts at `t_now` (s) from the commanded paddle state
    /// `paddle` — the first plan of a closed loop that starts planning after a start-up
    /// window, the paddle waiting at its start state until then — with the warm starts
    /// `warm` (default: cold). The ball as for [`Replanner::replan`]; the impact too,
    /// except that the workspace selection needs a previous plan.
    pub fn plan_from(
        &mut self,
        t_now: f64,
        paddle: &PaddleStart,
        req: &PlanRequest,
        estimate: Option<&TimedBallState>,
        warm: &WarmGuess,
    ) -> Result<Replanned, Error> {
        if !t_now.is_finite() {
            return Err(Error::InvalidField {
                field: "t_now",
                reason: format!("{t_now} is not a finite time"),
            });
        }
        let start = BoundaryState {
            position: paddle.position,
            velocity: paddle.velocity,
            orientation: paddle.orientation,
            angular_velocity: paddle.angular_velocity,
        };
        self.compose(t_now, &start, req, estimate, warm, None)
    }
}

/// Replans at `t_now` (s) from `previous` with the ball of `req`, warm-started: the
/// one-off form of [`Replanner::replan`] (which see), with fresh scratch storage.
pub fn replan(previous: &Plan, t_now: f64, req: &PlanRequest) -> Result<Plan, Error> {
    Ok(replan_with(previous, t_now, req, &ReplanOptions::default())?.plan)
}

/// [`replan`] with options, returning what the iterative layers did.
pub fn replan_with(
    previous: &Plan,
    t_now: f64,
    req: &PlanRequest,
    opts: &ReplanOptions,
) -> Result<Replanned, Error> {
    Replanner::new().replan(previous, t_now, req, None, opts)
}

/// A cold plan from the commanded paddle state `paddle` at `t_now` (s): the one-off form
/// of [`Replanner::plan_from`].
pub fn plan_from(t_now: f64, paddle: &PaddleStart, req: &PlanRequest) -> Result<Replanned, Error> {
    Replanner::new().plan_from(t_now, paddle, req, None, &WarmGuess::default())
}

fn start_of(pose: &PaddlePose) -> BoundaryState {
    BoundaryState {
        position: pose.position,
        velocity: pose.velocity,
        orientation: pose.orientation,
        angular_velocity: pose.angular_velocity,
    }
}

/// The ball's known start and, for a track with the fixed-time selection, the fit flown to
/// t_i directly (as `planner::plan` does); an estimate, if given, instead.
fn forward(
    req: &PlanRequest,
    estimate: Option<&TimedBallState>,
) -> Result<((f64, BallState), Option<BallState>), Error> {
    match estimate {
        Some(e) => Ok(((e.time, e.state), None)),
        None => known_ball(req),
    }
}

impl Replanner {
    /// The composition from the commanded `start` at `t_now`.
    fn compose(
        &mut self,
        t_now: f64,
        start: &BoundaryState,
        req: &PlanRequest,
        estimate: Option<&TimedBallState>,
        warm: &WarmGuess,
        previous_impact_time: Option<f64>,
    ) -> Result<Replanned, Error> {
        if req.robot.is_some() {
            // Replanning on an arm (from the commanded joint state) is not built: refuse
            // rather than replan the free-flying paddle the arm does not execute.
            return Err(Error::InvalidField {
                field: "robot",
                reason: "replanning is not available on an arm (plan once from the start state)"
                    .into(),
            });
        }
        let t_start = Instant::now();
        let p = &req.params;
        let opts = FlightOptions::planning();

        // Forward solution, eq. (7), and the impact.
        let t0 = Instant::now();
        let (ball_start, direct_impact) = forward(req, estimate)?;
        let earliest = t_now + p.epsilon;
        let horizon = match (req.impact, previous_impact_time) {
            (ImpactSelection::Time, _) => req.impact_time,
            (ImpactSelection::Workspace(_), Some(t)) => t,
            _ => ball_start.0 + HORIZON,
        };
        if horizon <= earliest {
            return Err(too_late(t_now, horizon, p.epsilon));
        }
        let path: &HybridPath = match &mut self.path {
            Some(path) => {
                path.rebuild(&p.ball, ball_start.0, &ball_start.1, horizon, &opts)?;
                path
            }
            slot => slot.insert(HybridPath::new(
                &p.ball,
                ball_start.0,
                &ball_start.1,
                horizon,
                &opts,
            )?),
        };
        let (t_i, impact_state) = match (req.impact, previous_impact_time) {
            (ImpactSelection::Time, _) => {
                let t_i = req.impact_time;
                impact::check_time(path, t_i)?;
                // A track's direct flight to t_i when it does not bounce (as `plan` does);
                // else the path's own end at t_i — the same planning-tolerance flight as
                // `plan`'s direct one for a ball without bounces (they differ by the
                // integrators' ≈ 1e-11 m), without flying it twice.
                match direct_impact {
                    Some(at) if path.bounces().is_empty() => (t_i, at),
                    _ => (t_i, path.eval(t_i)?),
                }
            }
            (ImpactSelection::Plane { x, z_min }, _) => {
                let (t, at) = impact::select_plane(path, x, z_min)?;
                if t <= earliest {
                    return Err(too_late(t_now, t, p.epsilon));
                }
                (t, at)
            }
            (ImpactSelection::Workspace(_), Some(t)) => {
                impact::check_time(path, t)?;
                (t, path.eval(t)?)
            }
            (ImpactSelection::Workspace(_), None) => {
                return Err(Error::InvalidField {
                    field: "impact.workspace",
                    reason: "planning from a commanded state keeps a previous plan's impact \
                         time; plan the first stroke with `plan`"
                        .into(),
                });
            }
        };
        let forward_us = micros(t0);

        // Backward solution (8), reset-map inverse (9)-(10) and the trajectory (12)-(16)
        // over [t_now, t_i − ε], warm-started: the planner's own stroke, from `start`.
        let scratch = self.scratch.get_or_insert_with(se3_geodesic::Scratch::new);
        let st = stroke_from(
            req,
            &impact_state,
            t_i,
            aero_solve::BackwardOptions::default().landing_tolerance,
            StrokeStart {
                t: t_now,
                state: *start,
                warm,
                continuous: true,
                scratch: Some(scratch),
            },
        )?;
        check_above_floor(p, &impact_state)?;
        if let Some(work) = st.backward {
            self.landing = work.jacobian.map(|jacobian| SolvedLanding {
                velocity_after: st.v_after,
                sensitivity: LandingSensitivity {
                    jacobian,
                    impact_position: impact_state.position,
                    target: req.target,
                    flight_time: req.flight_time,
                },
            });
        }
        let Stroke {
            v_after,
            paddle,
            motion,
            times: [backward_us, reset_us, trajectory_us],
            flown,
            backward,
        } = st;
        let impact_position = motion.impact_position;

        // The plan's own checks, from t_now on.
        let impact = ImpactPlan {
            time: t_i,
            ball_position: impact_state.position,
            ball_velocity_before: impact_state.velocity,
            ball_spin_before: impact_state.spin,
            ball_velocity_after: v_after,
            ball_spin_after: paddle.spin_after,
        };
        let checks = check_plan(
            req,
            &impact,
            &motion,
            clearance_scan(p, path, &motion)?,
            flown.as_ref(),
        )?;

        let stats = ReplanStats {
            backward: backward.map_or(aero_solve::WarmStart::NotGiven, |w| w.warm_start),
            backward_iterations: backward.map_or(0, |w| w.iterations),
            backward_flights: backward.map_or(0, |w| w.flights),
            trajectory: motion.trajectory.stats().warm_start,
            solver: motion.trajectory.solver(),
        };
        let plan = Plan {
            impact,
            paddle: PaddleAtImpact {
                position: impact_position,
                orientation: paddle.orientation,
                velocity: paddle.velocity,
            },
            motion,
            checks,
            joints: None,
            timing: StageTimes {
                forward: forward_us,
                backward: backward_us,
                reset_inverse: reset_us,
                trajectory: trajectory_us,
                total: micros(t_start),
            },
            ball_start: TimedBallState {
                time: ball_start.0,
                state: ball_start.1,
            },
            // A replan reports no spin estimate (its ball is the caller's).
            ball_estimate: None,
        };
        Ok(Replanned { plan, stats })
    }
}

fn too_late(t_now: f64, t_i: f64, epsilon: f64) -> Error {
    Error::InvalidField {
        field: "t_now",
        reason: format!(
            "{t_now} s is not before t_i − ε = {} s (t_i = {t_i} s, ε = {epsilon} s)",
            t_i - epsilon
        ),
    }
}

/// The early-contact check of a replan over `[max(t_ball, t_now), t_i − ε]`, on the ball's
/// hybrid path: the planner's own adaptive scan
/// ([`contact::early_contact_clearance_on_path`]).
fn clearance_scan(
    params: &PlannerParameters,
    path: &HybridPath,
    motion: &PaddleMotion,
) -> Result<Clearance, Error> {
    contact::early_contact_clearance_on_path(params, path, motion)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact;
    use nalgebra::Rotation3;

    /// The Sec. 6.1 ball (parameters.md) and its path to 0.5 s.
    fn ball_path(params: &PlannerParameters) -> HybridPath {
        let s0 = BallState::new(
            Vector3::new(1.2, 0.7, 0.9),
            Vector3::new(-3.0, 0.2, 1.5),
            Vector3::new(0.0, 150.0, 0.0),
        );
        HybridPath::new(&params.ball, 0.0, &s0, 0.5, &FlightOptions::planning()).unwrap()
    }

    /// A paddle moving at constant velocity `u` over [0.2, 0.48] whose centre is at the
    /// ball's centre plus `offset` at t = 0.3, its normal along `offset` (or x).
    fn motion_through(path: &HybridPath, offset: Vector3<f64>) -> PaddleMotion {
        let c = path.eval(0.3).unwrap().position + offset;
        let u = Vector3::new(0.5, 0.2, 0.1);
        let normal = if offset.norm() > 0.0 {
            offset.normalize()
        } else {
            Vector3::x()
        };
        let orientation = Rotation3::rotation_between(&Vector3::z(), &normal).unwrap();
        let state = |t: f64| BoundaryState {
            position: c + u * (t - 0.3),
            velocity: u,
            orientation,
            angular_velocity: Vector3::zeros(),
        };
        let trajectory = se3_geodesic::plan(
            &state(0.2),
            &state(0.48),
            0.2,
            0.48,
            &se3_geodesic::Options::default(),
        )
        .unwrap();
        PaddleMotion {
            trajectory,
            impact_time: 0.5,
            impact_position: c + u * 0.2,
            impact_velocity: u,
            impact_orientation: orientation,
            delta: 0.02,
            decay_rate: 50.0,
        }
    }

    #[test]
    fn the_scan_finds_the_contact_the_planners_check_finds() {
        let params = PlannerParameters::serra2016();
        let path = ball_path(&params);
        let m = motion_through(&path, Vector3::zeros());
        let scan = clearance_scan(&params, &path, &m).unwrap();
        let full = contact::fixed_step_clearance_on_path(&params, &path, &m).unwrap();
        eprintln!("contact: scan {scan:?}, planner's {full:?}");
        assert!(scan.clearance <= 0.0 && full.clearance <= 0.0);
        // Both sample every 1 ms below 2 cm and refine to 1e-7 s.
        assert!((scan.time - full.time).abs() <= contact::CONTACT_CHECK_STEP);
        assert!(scan.time < 0.3);
    }

    #[test]
    fn a_near_miss_is_refined_to_the_same_clearance() {
        let params = PlannerParameters::serra2016();
        let path = ball_path(&params);
        // At t = 0.3 the ball's centre passes r + 1 cm over the paddle's centre, moving
        // parallel to the disc and accelerating away from it (the normal is the part of
        // its acceleration across its relative velocity): the gap's minimum, 1 cm, is
        // there.
        let b = |t: f64| path.eval(t).unwrap();
        let accel = (b(0.301).velocity - b(0.299).velocity) / 0.002;
        let v_rel = (b(0.3).velocity - Vector3::new(0.5, 0.2, 0.1)).normalize();
        let n = (accel - v_rel * accel.dot(&v_rel)).normalize();
        let m = motion_through(&path, -n * (params.ball.r + 0.01));
        let scan = clearance_scan(&params, &path, &m).unwrap();
        let full = contact::fixed_step_clearance_on_path(&params, &path, &m).unwrap();
        eprintln!("near miss: scan {scan:?}, planner's {full:?}");
        assert!(scan.clearance > 0.0 && scan.clearance <= 0.01 + 1e-9);
        // Golden section to 1e-7 s at a relative speed of ≈ 5 m/s: 1e-6 m apart at most
        // (the gap is flat at the minimum, so in fact far less).
        assert!((scan.clearance - full.clearance).abs() <= 1e-6);
        assert!((scan.time - full.time).abs() <= 1e-3);
    }

    #[test]
    fn far_from_the_paddle_the_scan_samples_coarser() {
        let params = PlannerParameters::serra2016();
        let path = ball_path(&params);
        // Half a metre away all along: the scan steps 10 ms there (the planner's check
        // 1 ms), so its sampled minimum lies above the planner's by at most the gap's
        // curvature over 5 ms, ½ (v_rel² / d) (5 ms)² ≈ ½ (16 / 0.5) 2.5e-5 ≈ 4e-4 m.
        let m = motion_through(&path, Vector3::new(0.0, 0.5, 0.0));
        let scan = clearance_scan(&params, &path, &m).unwrap();
        let full = contact::fixed_step_clearance_on_path(&params, &path, &m).unwrap();
        eprintln!("far: scan {scan:?}, planner's {full:?}");
        assert!(scan.clearance > 0.1);
        assert!(scan.clearance >= full.clearance - 1e-12);
        assert!(scan.clearance - full.clearance <= 5e-3, "{scan:?} {full:?}");
    }
}
