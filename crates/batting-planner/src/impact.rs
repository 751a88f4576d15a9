//! Impact selection: when, on the incoming ball's predicted path, the paddle strikes it.
//!
//! The seed paper fixes the impact time `t_i` (Sec. 6.1). A rally ball bounces on our half
//! first, so the time is better chosen on its path: the hybrid prediction of `ball-dynamics`
//! ([`HybridPath`]: free flight under eqs. (1a)-(3) between table bounces, ended by the net)
//! decides whether the ball can be struck at all and where. Three selections
//! ([`ImpactSelection`]):
//!
//! - **time** — the paper's: strike at the given `t_i`;
//! - **plane** — strike at the first crossing of the plane `x = x_p` towards us
//!   ([`select_plane`]), if the ball is *returnable* there: before the crossing it has
//!   bounced exactly once on our half (`x < 1.37`), in the order its flight gives (bounces
//!   on the opponent's half before that one are allowed: a serve's first bounce), and its
//!   centre is at `z ≥ z_min` at the crossing;
//! - **workspace** — among the times at which the ball's centre is inside a box after its
//!   one bounce on our half (and before its next bounce), the one that minimises an
//!   objective of the stroke ([`select_in_workspace`]): a grid scan of at most
//!   [`GRID_STEP`] then golden-section refinement to [`REFINE_TOLERANCE`], as in Serra et
//!   al. (2018), "Time-optimal paths for a robotic batting task" (the admissible set can be
//!   disjoint and the objective need not be unimodal, so a local search alone would not do).
//!
//! A ball that cannot be struck under these rules is *unreturnable*, with a typed
//! [`UnreturnableReason`]: the first thing, in time order, that goes wrong — it hits the
//! net; it comes down to table height off the table before bouncing on our half ("missed
//! the table"); it bounces a second time on our half (or on the opponent's half after ours);
//! it reaches the plane without a bounce on our half, or below `z_min`; it stops bouncing
//! (rolls); it does not reach the plane within [`HORIZON`](crate::limits::HORIZON). After its bounce on
//! our half a ball may drop below table height off the table and still be struck.
//!
//! Paddle limits ([`PaddleLimits`]) are checked on the chosen plan's commanded motion
//! ([`motion_peaks`]); a plan that exceeds one is [`Error::Infeasible`].

use std::convert::Infallible;

use ball_dynamics::BallState;
use ball_dynamics::hybrid::{Bounce, Half, HybridPath, PathEnd};
use nalgebra::Vector3;
use rk45::Direction;

use crate::Error;
use crate::golden;
pub use crate::outcome::{LimitedQuantity, UnreturnableReason};
use crate::stroke::PaddleMotion;

/// Default lowest centre height at the plane, m (the table top's plane, z = 0).
pub const DEFAULT_Z_MIN: f64 = 0.0;

/// Largest spacing of the workspace scan's grid, s ("a grid of ≤ 5 ms").
pub const GRID_STEP: f64 = 5e-3;

/// The golden-section refinement of the workspace scan stops when its bracket is at most
/// this wide, s ("refine by golden section to 1 ms").
pub const REFINE_TOLERANCE: f64 = 1e-3;

/// The box's boundary crossings between grid points are located by bisection to this, s
/// (far below the refinement's 1 ms, so the admissible set's ends are exact at that scale).
const BOUNDARY_TOLERANCE: f64 = 1e-7;

/// What the workspace selection minimises over the admissible impact times.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub enum Objective {
    /// The paddle trajectory's cost J, eq. (12).
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "cost"))]
    Cost,
    /// The paddle's peak speed over its motion to the impact, m/s.
    #[cfg_attr(feature = "serde", serde(rename = "peak_speed"))]
    PeakSpeed,
}

/// How the impact is chosen (validated; built from a scenario by `batting_format::Scenario::to_request`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ImpactSelection {
    /// At the fixed time [`crate::PlanRequest::impact_time`] (the paper's).
    #[default]
    Time,
    /// At the first crossing of the plane `x = x` (m) towards us, if the ball is returnable
    /// there with its centre at `z ≥ z_min` (m).
    Plane {
        /// The plane's x, m.
        x: f64,
        /// Lowest accepted centre height at the crossing, m.
        z_min: f64,
    },
    /// At the time in the box, after the bounce on our half, that minimises the objective.
    Workspace(Workspace),
}

/// An axis-aligned box of admissible impact positions of the ball's centre, and what to
/// minimise over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Lower corner, m (each component below `max`'s).
    pub min: Vector3<f64>,
    /// Upper corner, m.
    pub max: Vector3<f64>,
    /// The objective.
    pub objective: Objective,
}

impl Workspace {
    /// Whether the point `p` (m) lies in the closed box.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| self.min[k] <= p[k] && p[k] <= self.max[k])
    }
}

/// The time-ordered walk over a path's bounces and off-table touchdowns before `until` (s):
/// the ball's one bounce on our half, if any, or the first event that makes it unreturnable
/// (an off-table touchdown before our bounce, a second bounce on our half, a bounce on the
/// opponent's half after ours).
fn our_bounce_before(path: &HybridPath, until: f64) -> Result<Option<Bounce>, UnreturnableReason> {
    let bounces = path.bounces();
    let off = path.off_table_touchdowns();
    let (mut i, mut j) = (0, 0);
    let mut ours: Option<Bounce> = None;
    loop {
        let tb = bounces.get(i).map(|b| b.t).filter(|&t| t < until);
        let to = off.get(j).map(|o| o.t).filter(|&t| t < until);
        let bounce_next = match (tb, to) {
            (None, None) => return Ok(ours),
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (Some(a), Some(b)) => a <= b,
        };
        if bounce_next {
            let b = bounces[i];
            i += 1;
            match (b.half, ours) {
                (Half::Ours, None) => ours = Some(b),
                (Half::Ours, Some(_)) => {
                    return Err(UnreturnableReason::SecondBounceOnOurHalf {
                        time: b.t,
                        position: b.before.position,
                    });
                }
                (Half::Opponent, Some(_)) => {
                    return Err(UnreturnableReason::BouncedBackOverTheNet { time: b.t });
                }
                (Half::Opponent, None) => {}
            }
        } else {
            let o = off[j];
            j += 1;
            if ours.is_none() {
                return Err(UnreturnableReason::MissedTable {
                    time: o.t,
                    position: o.state.position,
                });
            }
        }
    }
}

/// Why a path that offers no impact ended: at the net, rolling, or at the horizon.
fn path_end_reason(path: &HybridPath) -> UnreturnableReason {
    match path.end() {
        PathEnd::NetHit { t, state } => UnreturnableReason::NetHit {
            time: t,
            position: state.position,
        },
        PathEnd::TooManyBounces { t } => UnreturnableReason::Rolling { time: t },
        PathEnd::Horizon => UnreturnableReason::NotReached {
            horizon: path.t_end() - path.t0(),
        },
    }
}

/// Whether the fixed-time impact at `t_i` (s) can be flown to on `path` (built to `t_i`):
/// the path must reach it (not end at the net or rolling before it).
pub fn check_time(path: &HybridPath, t_i: f64) -> Result<(), UnreturnableReason> {
    if path.t_end() < t_i {
        return Err(path_end_reason(path));
    }
    Ok(())
}

/// The plane selection: the first crossing of `x = x_plane` (m) towards us on `path`, its
/// time (s) and the ball's state there, if the ball is returnable there (module docs);
/// otherwise the first reason, in time order, why not.
pub fn select_plane(
    path: &HybridPath,
    x_plane: f64,
    z_min: f64,
) -> Result<(f64, BallState), UnreturnableReason> {
    let crossing = path.first_plane_crossing(x_plane, Direction::Falling);
    let until = crossing.map_or(f64::INFINITY, |(t, _)| t);
    let ours = our_bounce_before(path, until)?;
    let Some((t, state)) = crossing else {
        return Err(path_end_reason(path));
    };
    if ours.is_none() {
        return Err(UnreturnableReason::NoBounceOnOurHalf { time: t });
    }
    if state.position.z < z_min {
        return Err(UnreturnableReason::BelowMinimumHeight {
            time: t,
            z: state.position.z,
            z_min,
        });
    }
    Ok((t, state))
}

/// An open interval of time, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeWindow {
    /// Its start, s.
    pub start: f64,
    /// Its end, s.
    pub end: f64,
}

/// The open interval of a path between the ball's bounce on our half and its next bounce (or
/// the end of the path), s, in which the workspace selection looks; or why there is none.
pub fn strike_window(path: &HybridPath) -> Result<TimeWindow, UnreturnableReason> {
    // Events after our bounce do not disqualify the ball here: they end the window.
    let first_ours = path.bounces().iter().find(|b| b.half == Half::Ours);
    let until = first_ours.map_or(f64::INFINITY, |b| b.t);
    let before = our_bounce_before(path, until)?;
    debug_assert!(before.is_none());
    let Some(b) = first_ours else {
        return Err(match path.end() {
            PathEnd::Horizon => UnreturnableReason::NoBounceOnOurHalf { time: path.t_end() },
            _ => path_end_reason(path),
        });
    };
    if let PathEnd::TooManyBounces { t } = path.end()
        && t == b.t
    {
        // The bounce on our half is the one it rolls from.
        return Err(UnreturnableReason::Rolling { time: t });
    }
    let next = path
        .bounces()
        .iter()
        .find(|n| n.t > b.t)
        .map_or(path.t_end(), |n| n.t);
    Ok(TimeWindow {
        start: b.t,
        end: next,
    })
}

/// The workspace selection's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceChoice {
    /// The chosen impact time, s.
    pub time: f64,
    /// The objective there.
    pub value: f64,
    /// Objective evaluations made (grid, box ends and refinement).
    pub evaluations: usize,
}

/// The workspace selection on `path`: among the times in the strike window
/// ([`strike_window`]), not before `earliest` (s), at which the ball's centre lies in the
/// box, the one that minimises `objective` (module docs for the search).
///
/// The window is sampled on a grid of spacing at most [`GRID_STEP`]; where the ball enters
/// or leaves the box between two grid points the crossing is located by bisection (to
/// 1e-7 s) and is a candidate too. The best candidate's neighbours in the same admissible
/// interval bracket a golden-section search down to [`REFINE_TOLERANCE`]. An objective that
/// fails (or is not finite) at a time makes that time inadmissible; if it fails at every
/// candidate, its first error is returned. The scan stops early once the ball is below the
/// box's floor and falling.
pub fn select_in_workspace(
    path: &HybridPath,
    ws: &Workspace,
    earliest: f64,
    mut objective: impl FnMut(f64) -> Result<f64, Error>,
) -> Result<WorkspaceChoice, Error> {
    let TimeWindow {
        start: tw0,
        end: tw1,
    } = strike_window(path)?;
    let lo = tw0.max(earliest);
    // The window's far end is the next bounce (or the path's end): stay just before it, on
    // the arc that arrives there.
    let hi = tw1 - BOUNDARY_TOLERANCE;
    if lo >= hi {
        return Err(UnreturnableReason::NotInWorkspace.into());
    }
    let inside = |t: f64| -> Result<bool, Error> { Ok(ws.contains(&path.eval(t)?.position)) };
    // The box's boundary between a time inside (`t_in`) and one outside (`t_out`), by
    // bisection: the last time found inside.
    let boundary = |mut t_in: f64, mut t_out: f64| -> Result<f64, Error> {
        // Halving a 5 ms bracket to 1e-7 s takes 16 steps; 64 bound the loop regardless.
        for _ in 0..64 {
            if (t_out - t_in).abs() <= BOUNDARY_TOLERANCE {
                break;
            }
            let m = 0.5 * (t_in + t_out);
            if inside(m)? {
                t_in = m;
            } else {
                t_out = m;
            }
        }
        Ok(t_in)
    };

    let mut ev = Evaluator {
        objective: &mut objective,
        count: 0,
        first_error: None,
    };

    // The best candidate, with its neighbours in the same admissible interval (itself where
    // it has none on that side): the refinement's bracket.
    let (mut best_t, mut best_v) = (f64::NAN, f64::INFINITY);
    let (mut left, mut right) = (f64::NAN, f64::NAN);
    let mut best_needs_right = false;
    // The previous candidate in the current admissible interval.
    let mut prev: Option<f64> = None;
    let mut offer = |t: f64, new_interval: bool, ev: &mut Evaluator<'_>| {
        if new_interval {
            prev = None;
            best_needs_right = false;
        }
        if best_needs_right {
            right = t;
            best_needs_right = false;
        }
        let v = ev.eval(t);
        if v < best_v {
            (best_t, best_v) = (t, v);
            left = prev.unwrap_or(t);
            right = t;
            best_needs_right = true;
        }
        prev = Some(t);
    };

    let n = ((hi - lo) / GRID_STEP).ceil().max(1.0) as usize;
    let h = (hi - lo) / n as f64;
    let mut was_inside = false;
    let mut t_prev = lo;
    for k in 0..=n {
        let t = if k == n { hi } else { lo + h * k as f64 };
        let state = path.eval(t)?;
        let is_inside = ws.contains(&state.position);
        match (k > 0 && was_inside, is_inside) {
            (false, true) => {
                // Entering (or inside from the window's start): the first time inside.
                let tb = if k == 0 { t } else { boundary(t, t_prev)? };
                offer(tb, true, &mut ev);
                if tb < t {
                    offer(t, false, &mut ev);
                }
            }
            (true, true) => offer(t, false, &mut ev),
            (true, false) => {
                // Leaving: the last time inside ends the interval.
                let tb = boundary(t_prev, t)?;
                if tb > t_prev {
                    offer(tb, false, &mut ev);
                }
            }
            (false, false) => {}
        }
        was_inside = is_inside;
        t_prev = t;
        // Below the box's floor and falling: no bounce is left in the window, and no ball's
        // Magnus lift exceeds gravity (ball-dynamics, hybrid module docs), so it cannot
        // come back up into the box.
        if state.position.z < ws.min.z && state.velocity.z <= 0.0 {
            break;
        }
    }
    if !best_v.is_finite() {
        return Err(ev
            .first_error
            .unwrap_or(UnreturnableReason::NotInWorkspace.into()));
    }

    // Golden-section refinement over [left, right], keeping the best of every time it
    // evaluates. Each step shrinks the bracket by φ: a 10 ms bracket reaches 1 ms in 5; 40
    // bound the loop regardless. A tie keeps the left sub-bracket.
    if right - left > REFINE_TOLERANCE {
        let stop = golden::Stop {
            tolerance: REFINE_TOLERANCE,
            max_iterations: 40,
        };
        let refine = |t: f64| -> Result<f64, Infallible> {
            let v = ev.eval(t);
            if v < best_v {
                (best_t, best_v) = (t, v);
            }
            Ok(v)
        };
        let Ok(_) = golden::minimize(refine, left, right, stop, golden::Ties::Left);
    }
    Ok(WorkspaceChoice {
        time: best_t,
        value: best_v,
        evaluations: ev.count,
    })
}

/// Counts the objective's evaluations and keeps its first error; a failure or a non-finite
/// value is +∞ (inadmissible).
struct Evaluator<'a> {
    objective: &'a mut dyn FnMut(f64) -> Result<f64, Error>,
    count: usize,
    first_error: Option<Error>,
}

impl Evaluator<'_> {
    fn eval(&mut self, t: f64) -> f64 {
        self.count += 1;
        match (self.objective)(t) {
            Ok(v) if v.is_finite() => v,
            Ok(_) => f64::INFINITY,
            Err(e) => {
                self.first_error.get_or_insert(e);
                f64::INFINITY
            }
        }
    }
}

/// Limits of the paddle's motion (checked on the plan's commanded motion from t = 0 to
/// t_i + δ: the optimal arc and the constant-velocity hold through the impact; the decay
/// after it is the paper's placeholder for the robot's own stopping, Sec. 6.3, and is not
/// checked). `f64::INFINITY` disables one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleLimits {
    /// Largest paddle speed |ṗ|, m/s.
    pub max_speed: f64,
    /// Largest paddle acceleration |p̈|, m/s².
    pub max_acceleration: f64,
    /// Largest paddle angular speed |ω|, rad/s.
    pub max_angular_speed: f64,
}

impl PaddleLimits {
    /// No limits.
    pub fn unlimited() -> Self {
        Self {
            max_speed: f64::INFINITY,
            max_acceleration: f64::INFINITY,
            max_angular_speed: f64::INFINITY,
        }
    }

    /// Whether every limit is disabled.
    pub fn is_unlimited(&self) -> bool {
        self.max_speed == f64::INFINITY
            && self.max_acceleration == f64::INFINITY
            && self.max_angular_speed == f64::INFINITY
    }
}

impl Default for PaddleLimits {
    fn default() -> Self {
        Self::unlimited()
    }
}

/// A peak of a quantity over the motion: its value and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// The largest value (unit of the quantity).
    pub value: f64,
    /// When, s.
    pub time: f64,
}

/// The peaks of the paddle's commanded motion from the arc's start to t_i + δ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionPeaks {
    /// Peak speed |ṗ|, m/s.
    pub speed: Peak,
    /// Peak acceleration |p̈|, m/s².
    pub acceleration: Peak,
    /// Peak angular speed |ω|, rad/s.
    pub angular_speed: Peak,
}

/// Samples of the peak search over the optimal arc (both ends included, so the arc's end
/// state, which the hold keeps until t_i + δ, is always one).
const PEAK_SAMPLES: usize = 64;

/// The peak of `f` over [a, b]: the largest of `PEAK_SAMPLES + 1` evenly spaced samples, its
/// neighbourhood refined by golden-section search to 1e-9 of the interval.
fn peak_of(f: &impl Fn(f64) -> Result<f64, Error>, a: f64, b: f64) -> Result<Peak, Error> {
    let dt = (b - a) / PEAK_SAMPLES as f64;
    let at = |k: usize| {
        if k == PEAK_SAMPLES {
            b
        } else {
            a + dt * k as f64
        }
    };
    let mut best = Peak {
        value: f(a)?,
        time: a,
    };
    let mut k_best = 0;
    for k in 1..=PEAK_SAMPLES {
        let t = at(k);
        let v = f(t)?;
        if v > best.value {
            best = Peak { value: v, time: t };
            k_best = k;
        }
    }
    let (lo, hi) = (
        at(k_best.saturating_sub(1)),
        at((k_best + 1).min(PEAK_SAMPLES)),
    );
    // The peak is the minimum of −f (negation is exact, so a tie `f1 >= f2` keeps the left
    // sub-bracket as `−f1 <= −f2` does); 0.618^50 ≈ 3e-11: enough to bring a two-sample
    // bracket below the tolerance.
    let stop = golden::Stop {
        tolerance: 1e-9 * (b - a),
        max_iterations: 50,
    };
    let r = golden::minimize(|t| f(t).map(|v| -v), lo, hi, stop, golden::Ties::Left)?;
    let (x1, f1, x2, f2) = (r.x1, -r.f1, r.x2, -r.f2);
    for (t, v) in [(x1, f1), (x2, f2)] {
        if v > best.value {
            best = Peak { value: v, time: t };
        }
    }
    Ok(best)
}

/// The peaks of speed, acceleration and angular speed of `motion` from the optimal arc's
/// start to t_i + δ. The hold after the arc keeps the arc's end velocity, with zero
/// acceleration and angular velocity, so the arc's peaks are the motion's.
pub fn motion_peaks(motion: &PaddleMotion) -> Result<MotionPeaks, Error> {
    let traj = &motion.trajectory;
    let (a, b) = (traj.t_a(), traj.t_b());
    Ok(MotionPeaks {
        speed: peak_of(&|t| Ok(traj.eval(t)?.velocity.norm()), a, b)?,
        acceleration: peak_of(&|t| Ok(traj.eval(t)?.acceleration.norm()), a, b)?,
        angular_speed: peak_of(&|t| Ok(traj.eval(t)?.angular_velocity.norm()), a, b)?,
    })
}

/// The peak paddle speed of `motion` from the arc's start to t_i + δ (the `peak_speed`
/// objective), m/s.
///
/// The optimal arc's translation is the cubic Hermite polynomial (eq. 14b, p⁽⁴⁾ = 0;
/// `se3-geodesic`), so its velocity is quadratic in t: three samples give it exactly, a
/// fourth checks that (to 1e-9 of the speed; otherwise the arc is sampled as in
/// [`motion_peaks`]), and the peak search then runs on the polynomial (four trajectory
/// evaluations instead of about a hundred).
pub fn peak_speed(motion: &PaddleMotion) -> Result<Peak, Error> {
    let traj = &motion.trajectory;
    let (a, b) = (traj.t_a(), traj.t_b());
    let v_at = |t: f64| -> Result<Vector3<f64>, Error> { Ok(traj.eval(t)?.velocity) };
    let (v0, vm, v1) = (v_at(a)?, v_at(0.5 * (a + b))?, v_at(b)?);
    // v(s) = v0 + c1 s + c2 s² on s = (t − a) / (b − a) ∈ [0, 1], through s = 0, 1/2, 1.
    let c1 = 4.0 * vm - 3.0 * v0 - v1;
    let c2 = 2.0 * (v0 + v1) - 4.0 * vm;
    let poly = move |s: f64| v0 + c1 * s + c2 * (s * s);
    let scale = v0.norm().max(vm.norm()).max(v1.norm());
    let check = v_at(a + 0.25 * (b - a))? - poly(0.25);
    if check.norm() > 1e-9 * scale || !check.norm().is_finite() {
        return peak_of(&|t| Ok(v_at(t)?.norm()), a, b);
    }
    let peak = peak_of(&|s| Ok(poly(s).norm()), 0.0, 1.0)?;
    Ok(Peak {
        value: peak.value,
        time: a + peak.time * (b - a),
    })
}

/// Checks `motion` against `limits`: the first exceeded (speed, acceleration, angular speed
/// in that order) is [`Error::Infeasible`] with its peak, the limit and when.
pub fn check_limits(motion: &PaddleMotion, limits: &PaddleLimits) -> Result<(), Error> {
    if limits.is_unlimited() {
        return Ok(());
    }
    let peaks = motion_peaks(motion)?;
    for (quantity, peak, limit) in [
        (LimitedQuantity::Speed, peaks.speed, limits.max_speed),
        (
            LimitedQuantity::Acceleration,
            peaks.acceleration,
            limits.max_acceleration,
        ),
        (
            LimitedQuantity::AngularSpeed,
            peaks.angular_speed,
            limits.max_angular_speed,
        ),
    ] {
        if peak.value > limit {
            return Err(Error::Infeasible {
                quantity,
                peak: peak.value,
                limit,
                time: peak.time,
            });
        }
    }
    Ok(())
}
