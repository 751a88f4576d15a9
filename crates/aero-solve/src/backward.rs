//! The aerodynamic backward solution, eq. (8): the post-impact velocity that lands the ball
//! on the target after the wanted flight time, with the spin that velocity produces.

use ball_dynamics::liu::LiuModel;
use ball_dynamics::{BallState, FlightOptions, Parameters};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::storage::Owned;
use nalgebra::{Matrix3, U3, Vector3};

use crate::Error;
use crate::error::{check_finite, check_finite_scalar};
use crate::variational::VelocitySensitivity;

/// What the planner asks of the return flight. World frame, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardRequest {
    /// Impact point `p_B^i` (the ball centre at the impact), m.
    pub impact_position: Vector3<f64>,
    /// Ball velocity just before the impact, `v⁻`, m/s.
    pub velocity_before: Vector3<f64>,
    /// Ball spin just before the impact, `ω⁻`, rad/s.
    pub spin_before: Vector3<f64>,
    /// Wanted post-impact spin, y component `ω_y⁺`, rad/s.
    pub spin_after_y: f64,
    /// Wanted post-impact spin, z component `ω_z⁺`, rad/s. (The x component follows from
    /// `ṽᵀ ω̃ = 0` and so depends on the post-impact velocity.)
    pub spin_after_z: f64,
    /// Target `p_B^d`: where the ball centre must be at the end of the flight, m.
    pub target: Vector3<f64>,
    /// Flight time from the impact to the target, `t_d` of the paper (a duration, not an
    /// absolute time; parameters.md), s, > 0.
    pub flight_time: f64,
}

impl BackwardRequest {
    /// Checks that every field is finite and the flight time positive.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite("impact_position", &self.impact_position)?;
        check_finite("velocity_before", &self.velocity_before)?;
        check_finite("spin_before", &self.spin_before)?;
        check_finite_scalar("spin_after_y", self.spin_after_y)?;
        check_finite_scalar("spin_after_z", self.spin_after_z)?;
        check_finite("target", &self.target)?;
        check_finite_scalar("flight_time", self.flight_time)?;
        if self.flight_time <= 0.0 {
            return Err(Error::InvalidInput {
                name: "flight_time",
                value: self.flight_time,
                reason: "must be > 0 s",
            });
        }
        Ok(())
    }
}

/// Settings of [`backward`]. [`Default`] gives the values documented on each field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardOptions {
    /// Stop as soon as the landing error `|p(T) − p_B^d|`, measured by a flight with
    /// `flight`, is at most this, m. Default 1e-9 m; at least [`MIN_LANDING_TOLERANCE`]:
    /// the iteration can drive the *computed* miss to 1e-16 m, but the flight itself is
    /// only good to ≈ 1e-11 m at [`FlightOptions::planning`], so a smaller tolerance would
    /// claim more than is known.
    pub landing_tolerance: f64,
    /// Iteration cap (Jacobian evaluations), ≥ 1. Default 30. Reaching it gives
    /// [`Error::NotConverged`] with the best landing error. At most `4 ×` this many
    /// residual flights are flown (rejected trial steps included).
    pub max_iterations: usize,
    /// Largest acceptable post-impact speed `|v⁺|`, m/s (> 0). Trial velocities above it
    /// are rejected, and an iteration that cannot land without exceeding it ends in
    /// [`Error::TooFast`]. Default `f64::INFINITY` (disabled): what a stroke can reach is
    /// the planner's business.
    pub max_speed: f64,
    /// Integration of the residual flights, which decide convergence: the landing error is
    /// that of [`crate::flight::propagate`] (the full model split at the kinks of `f`)
    /// with these options. Default [`FlightOptions::planning`]. (When `landing_tolerance`
    /// ≤ 1e-6 m, a trial point after a miss so large that neither it nor the point after
    /// it can land — above 5.6 cm for 1e-9 m — is flown at 30 times these tolerances; such
    /// a flight never decides convergence.)
    pub flight: FlightOptions,
    /// Integration of the flights with variational equations, which give the Jacobian (and
    /// the residual of the initial guess, whose miss is centimetres). Default rtol = 1e-6,
    /// atol = 1e-8: the state is then good to ≈ 1e-8 m and the Jacobian to ≈ 1e-8 s,
    /// which changes a Newton step by a relative 1e-8, so the iteration still converges
    /// quadratically, at a quarter of the steps of the planning tolerance. The first flight
    /// of a cold start (at Liu's guess, centimetres off) uses at least rtol 1e-4 and
    /// atol 1e-6.
    pub jacobian_integrator: rk45::Options,
    /// A warm start: the post-impact velocity `v⁺` (m/s) to start from instead of Liu's
    /// closed form, e.g. the previous solution when replanning with a refined impact
    /// state. Default `None` (Liu's guess, as the paper does). The guess is first flown
    /// alone: if it already lands within `landing_tolerance` it is the answer (no
    /// iteration); otherwise the iteration starts from it, and if that fails for any
    /// reason the solve falls back to the cold start from Liu's guess (so at most twice
    /// the work of a cold solve is done). [`BackwardSolution::warm_start`] says which.
    pub initial_guess: Option<Vector3<f64>>,
    /// With `initial_guess`: a Jacobian `∂p(T)/∂v⁺` (s) near it, e.g. the previous
    /// solution's [`BackwardSolution::jacobian`]. The warm start then first takes chord
    /// steps `v⁺ ← v⁺ − J⁻¹ (p(T) − p_B^d)` with it — residual flights only, no
    /// variational flight — as long as each cuts the miss at least tenfold (at most
    /// [`MAX_CHORD_STEPS`]); then the iteration goes on from the best point as without it.
    /// A neighbouring solution's Jacobian differs by a relative ≈ |Δv⁺|/|v⁺|, so from a
    /// guess micrometres off one chord step lands. Default `None`.
    pub initial_jacobian: Option<Matrix3<f64>>,
    /// Crossings to report along the answer's flight ([`BackwardSolution::crossings`]),
    /// e.g. a net plane and the landing height, so that a caller need not fly the answer
    /// again to check them. Watched on every residual flight (a comparison per step; the
    /// crossings are located only where they happen). Default: none.
    pub watch: crate::flight::Watch,
}

/// Most chord steps of a warm start with [`BackwardOptions::initial_jacobian`].
pub const MAX_CHORD_STEPS: usize = 3;

impl Default for BackwardOptions {
    fn default() -> Self {
        Self {
            landing_tolerance: 1e-9,
            max_iterations: 30,
            max_speed: f64::INFINITY,
            flight: FlightOptions::planning(),
            jacobian_integrator: rk45::Options {
                rtol: 1e-6,
                atol: 1e-8,
                max_steps: 20_000,
                ..rk45::Options::default()
            },
            initial_guess: None,
            initial_jacobian: None,
            watch: crate::flight::Watch::default(),
        }
    }
}

/// Smallest accepted `BackwardOptions::landing_tolerance`, m: a tenth of the planning
/// flights' ≈ 1e-11 m accuracy.
pub const MIN_LANDING_TOLERANCE: f64 = 1e-12;

impl BackwardOptions {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.landing_tolerance.is_finite() && self.landing_tolerance >= MIN_LANDING_TOLERANCE)
        {
            return Err(Error::InvalidInput {
                name: "landing_tolerance",
                value: self.landing_tolerance,
                reason: "must be finite and >= MIN_LANDING_TOLERANCE = 1e-12 m",
            });
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidInput {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if self.max_speed.is_nan() || self.max_speed <= 0.0 {
            return Err(Error::InvalidInput {
                name: "max_speed",
                value: self.max_speed,
                reason: "must be > 0 m/s (infinity disables it)",
            });
        }
        if let Some(v) = &self.initial_guess {
            check_finite("initial_guess", v)?;
        }
        if let Some(j) = &self.initial_jacobian
            && let Some(&value) = j.iter().find(|v| !v.is_finite())
        {
            return Err(Error::NonFiniteInput {
                quantity: "initial_jacobian",
                value,
            });
        }
        for (quantity, level) in [
            ("watch.plane_x", self.watch.plane_x),
            ("watch.descent_z", self.watch.descent_z),
        ] {
            if let Some(value) = level.filter(|v| !v.is_finite()) {
                return Err(Error::NonFiniteInput { quantity, value });
            }
        }
        self.flight.integrator.validate()?;
        self.jacobian_integrator.validate()?;
        Ok(())
    }
}

/// What became of [`BackwardOptions::initial_guess`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum WarmStart {
    /// No initial guess was given: the solve started from Liu's closed form.
    #[default]
    NotGiven,
    /// The solve started from the initial guess and converged from it.
    Converged,
    /// The iteration from the initial guess failed; the answer is the cold solve's from
    /// Liu's guess (the work counters include both attempts).
    FellBack,
}

/// Work counters of a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BackwardStats {
    /// Residual flights (the full model alone, at `BackwardOptions::flight`).
    pub residual_flights: usize,
    /// Flights with the variational equations (at `BackwardOptions::jacobian_integrator`),
    /// the initial guess's included.
    pub jacobian_flights: usize,
    /// Integrator work summed over all flights.
    pub integrator: rk45::Stats,
    /// Chord steps taken in place of a variational flight (a residual flight with the last
    /// Jacobian, where it was predicted to land), and how many of them landed.
    pub chord_steps: ChordSteps,
}

/// The chord steps of one backward solve ([`BackwardStats::chord_steps`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChordSteps {
    /// Chord steps taken.
    pub taken: usize,
    /// Of those, how many landed within the tolerance.
    pub landed: usize,
}

impl BackwardStats {
    fn add(&mut self, s: &rk45::Stats) {
        self.integrator.accepted_steps += s.accepted_steps;
        self.integrator.rejected_steps += s.rejected_steps;
        self.integrator.function_evaluations += s.function_evaluations;
    }
}

/// The answer of [`backward`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardSolution {
    /// Post-impact velocity `v⁺`, m/s.
    pub velocity_after: Vector3<f64>,
    /// Full post-impact spin `ω⁺`, rad/s: the wanted y and z components and the x
    /// component from `ṽᵀ ω̃ = 0`.
    pub spin_after: Vector3<f64>,
    /// The ball state at the end of the flight (after `flight_time`), from the residual
    /// flight.
    pub landing: BallState,
    /// `|p(T) − p_B^d|`, m (≤ `BackwardOptions::landing_tolerance`).
    pub landing_error: f64,
    /// `∂p(T)/∂v⁺`, s, at the last iterate that needed one (one Newton step from the
    /// answer, a relative difference of ≈ 1e-5 or less; when a warm start needed none,
    /// `BackwardOptions::initial_jacobian` if given, else zero): the total derivative of the
    /// landing point with respect to the post-impact velocity, the spin rule included. Its
    /// inverse maps a landing tolerance to a velocity tolerance.
    pub jacobian: Matrix3<f64>,
    /// Iterations (Jacobian evaluations) used: 0 when an initial guess already landed
    /// within the tolerance. After a fall-back, those of the cold solve.
    pub iterations: usize,
    /// Work counters (after a fall-back, of both attempts).
    pub stats: BackwardStats,
    /// Whether an initial guess was given and what became of it.
    pub warm_start: WarmStart,
    /// The crossings of [`BackwardOptions::watch`] along the answer's (residual) flight,
    /// times since the impact.
    pub crossings: crate::flight::Crossings,
}

/// The post-impact state of Liu's planner (the seed paper's "A"): closed form only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiuSolution {
    /// Post-impact velocity `v⁺` from the closed-form inverse of model (6), m/s.
    pub velocity_after: Vector3<f64>,
    /// Full post-impact spin `ω⁺`, rad/s (x component from `ṽᵀ ω̃ = 0`).
    pub spin_after: Vector3<f64>,
}

/// The full-model flight of one candidate `v⁺`: see [`landing`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    /// Full post-impact spin `ω⁺` the candidate produces, rad/s.
    pub spin_after: Vector3<f64>,
    /// The ball state after `flight_time`.
    pub state: BallState,
    /// `p(T) − p_B^d`, m.
    pub miss: Vector3<f64>,
    /// `∂p(T)/∂v⁺`, s (through the spin rule included).
    pub jacobian: Matrix3<f64>,
}

/// The post-impact spin `ω⁺` for a candidate `v⁺` and its derivative `∂ω⁺/∂v⁺` (rad/m; only
/// the first row is non-zero).
fn spin_after(
    req: &BackwardRequest,
    v_plus: &Vector3<f64>,
) -> Result<(Vector3<f64>, Matrix3<f64>), Error> {
    let g = reset_map::post_impact_spin_x_gradient(
        &req.velocity_before,
        &req.spin_before,
        v_plus,
        req.spin_after_y,
        req.spin_after_z,
    )?;
    let spin = Vector3::new(g.value, req.spin_after_y, req.spin_after_z);
    let mut d = Matrix3::zeros();
    d.set_row(0, &g.d_velocity_after.transpose());
    Ok((spin, d))
}

/// The residual flight: the full model from `(p_B^i, v⁺, ω⁺(v⁺))` for `flight_time`, and
/// the crossings of `watch` along it.
fn residual_flight(
    params: &Parameters,
    req: &BackwardRequest,
    v_plus: &Vector3<f64>,
    flight: &FlightOptions,
    watch: &crate::flight::Watch,
) -> Result<(BallState, rk45::Stats, crate::flight::Crossings), Error> {
    let (spin, _) = spin_after(req, v_plus)?;
    let start = BallState::new(req.impact_position, *v_plus, spin);
    crate::flight::propagate_watched(params, &start, req.flight_time, flight, watch)
}

/// The flight with the variational equations: the end state and `∂p(T)/∂v⁺`.
fn jacobian_flight(
    params: &Parameters,
    req: &BackwardRequest,
    v_plus: &Vector3<f64>,
    integrator: &rk45::Options,
) -> Result<(BallState, Matrix3<f64>, rk45::Stats), Error> {
    let (spin, spin_gradient) = spin_after(req, v_plus)?;
    let sys = VelocitySensitivity {
        params: *params,
        spin,
        spin_gradient,
    };
    let y0 = VelocitySensitivity::initial_state(&req.impact_position, v_plus);
    let (y, stats) =
        crate::flight::integrate_split(&sys, params, &spin, 0.0, y0, req.flight_time, integrator)?;
    let y = &y;
    let state = BallState::new(
        Vector3::new(y[0], y[1], y[2]),
        Vector3::new(y[3], y[4], y[5]),
        spin,
    );
    Ok((state, VelocitySensitivity::position_sensitivity(y), stats))
}

/// The full-model flight of a candidate post-impact velocity `v_plus` (m/s): the spin it
/// produces (x component from `ṽᵀ ω̃ = 0`), where the ball is after `flight_time`
/// ([`crate::flight::propagate`] with `flight`), the miss `p(T) − p_B^d`, and `∂p(T)/∂v⁺`
/// from the variational equations integrated with the same options. The residual and
/// Jacobian of eq. (8) at `v_plus`; also the way to score Liu's planner in the full model.
pub fn landing(
    params: &Parameters,
    req: &BackwardRequest,
    v_plus: &Vector3<f64>,
    flight: &FlightOptions,
) -> Result<Landing, Error> {
    params.validate()?;
    req.validate()?;
    check_finite("v_plus", v_plus)?;
    let (state, _, _) = residual_flight(params, req, v_plus, flight, &Default::default())?;
    let (_, jacobian, _) = jacobian_flight(params, req, v_plus, &flight.integrator)?;
    Ok(Landing {
        spin_after: state.spin,
        miss: state.position - req.target,
        state,
        jacobian,
    })
}

/// Liu et al. (2012)'s planner, the seed paper's baseline "A": `v⁺` from the closed-form
/// inverse of the simplified model (6) from the impact point to the target in
/// `flight_time`, and the spin it produces. No flight is integrated.
///
/// # Errors
/// Invalid input; [`Error::SpinRule`] if `v⁺_x = v⁻_x`.
pub fn liu_backward(params: &Parameters, req: &BackwardRequest) -> Result<LiuSolution, Error> {
    req.validate()?;
    let liu = LiuModel::from_parameters(params)?;
    let velocity_after = liu.inverse(&req.impact_position, &req.target, req.flight_time)?;
    let (spin_after, _) = spin_after(req, &velocity_after)?;
    Ok(LiuSolution {
        velocity_after,
        spin_after,
    })
}

/// Residuals of a rejected trial point (a failed flight, or over the speed limit): large
/// enough that MINPACK's trust-region ratio is negative (it then shrinks the region and
/// retries), finite so that no NaN enters the iteration.
const PENALTY: f64 = 1e30;

/// A residual evaluation: the landing state, or `None` if the flight was not flown or
/// failed (the reason is kept in the tracker).
type Eval = Option<BallState>;

/// The state of the iteration: the flights, the best landing, the counters.
struct Tracker<'a> {
    params: &'a Parameters,
    req: &'a BackwardRequest,
    opts: &'a BackwardOptions,
    stats: BackwardStats,
    /// The best residual-flight landing: `(v⁺, end state, miss norm)`, and its flight's
    /// watched crossings.
    best: Option<(Vector3<f64>, BallState, f64)>,
    best_crossings: crate::flight::Crossings,
    /// The Jacobian of the last Jacobian flight.
    jacobian: Matrix3<f64>,
    /// Speed of the fastest trial point rejected for `max_speed`, m/s.
    too_fast: Option<f64>,
    /// The last flight failure, reported if nothing better happens.
    failure: Option<Error>,
    /// The miss (m) of the last flight of either kind, which decides whether the next
    /// residual flight may be coarse (`coarse_after`); 0 before the first (a first
    /// residual flight, of a warm start's guess, is never coarse).
    last_miss: f64,
    /// Whether the next Jacobian flight is the first of a cold start (`FIRST_JACOBIAN_TOL`).
    cold_first: bool,
    /// Where the last Jacobian flight was flown (`v⁺`), and the relative accuracy of its
    /// Jacobian (the flight's rtol): what [`Tracker::chord_lands`] needs.
    jacobian_at: Option<(Vector3<f64>, f64)>,
    /// Whether the last residual flight was coarse (its miss good to `COARSE_ACCURACY`).
    last_coarse: bool,
}

/// Whether the residual flight of the trial point after a miss `m` (m) may be coarse
/// (`COARSE_FACTOR` times the tolerances of `BackwardOptions::flight`) in a solve to
/// `tolerance` (m).
///
/// From a miss `m` a Newton step lands within `≈ C m²` (`NEWTON_CURVATURE`). A coarse
/// flight's miss is off by up to `COARSE_ACCURACY` (and more on long spinning flights:
/// 1.2e-9 m was seen), and the step computed from it carries that error into its own
/// landing one for one: so the flight at the trial point `x₁` may be coarse only if the
/// point after it, `x₂`, is not expected to land either — `C (C m²)² > 10 × tolerance`
/// (with 1e-9 m: `m` above 5.6 cm). (A coarse flight after any miss that only rules out
/// `x₁` landing — 3e-4 m — left the next step 1.2e-9 m off on a 0.98 s sidespin return
/// and cost a residual flight more than the fine one.) Such a flight never decides
/// convergence; if it lands within ten tolerances after all, the point is flown again at
/// the full tolerances.
fn coarse_after(m: f64, tolerance: f64) -> bool {
    let next = NEWTON_CURVATURE * m * m;
    tolerance <= COARSE_TOLERANCES_BELOW && NEWTON_CURVATURE * next * next > 10.0 * tolerance
}
/// Tolerance factor of the coarse residual flights: rtol 3e-9 for the planning 1e-10
/// (about half the steps, step ∝ tol^{1/5}), a state good to ≈ 3e-10 m.
const COARSE_FACTOR: f64 = 30.0;
/// Coarse flights are used only for solves to at most this landing tolerance (m): the
/// searches at 1e-3 m converge in one step and would gain nothing.
const COARSE_TOLERANCES_BELOW: f64 = 1e-6;
/// The first Jacobian flight of a cold start (at Liu's guess, centimetres off) uses at
/// least this rtol (and a hundredth of it as atol, as the default's 1e-6 and 1e-8): its Newton step needs the Jacobian and
/// the miss to about three digits (an error of 1e-4 of a 4 cm step is 4 µm, below the
/// ≈ 80 µm the quadratic term leaves), at about 60 % of the steps of 1e-6.
const FIRST_JACOBIAN_TOL: f64 = 1e-4;
/// `C` of the Newton remainder `≈ C |m|²` from a miss `m` (1/m): the Sec. 6.1 request's
/// 4.1 cm → 8.1e-5 m gives 0.048 /m; 0.1 /m, twice that, for the chord prediction
/// ([`Tracker::chord_lands`]), whose requests fly up to 1 s with more spin.
const NEWTON_CURVATURE: f64 = 0.1;
/// Most chord steps in place of one variational flight of a cold solve
/// ([`Tracker::chord_steps`]).
const MAX_COLD_CHORD_STEPS: usize = 2;
/// Accuracy of a coarse residual flight's landing point, m (`COARSE_FACTOR` docs).
const COARSE_ACCURACY: f64 = 3e-10;
/// Accuracy of a residual flight at `FlightOptions::planning`, m (`MIN_LANDING_TOLERANCE`
/// docs: ≈ 1e-11 m).
const FINE_ACCURACY: f64 = 1e-11;

impl<'a> Tracker<'a> {
    fn new(params: &'a Parameters, req: &'a BackwardRequest, opts: &'a BackwardOptions) -> Self {
        Self {
            params,
            req,
            opts,
            stats: BackwardStats::default(),
            best: None,
            best_crossings: crate::flight::Crossings::default(),
            jacobian: Matrix3::zeros(),
            too_fast: None,
            failure: None,
            last_miss: 0.0,
            cold_first: false,
            jacobian_at: None,
            last_coarse: false,
        }
    }

    fn speed_ok(&mut self, v: &Vector3<f64>) -> bool {
        let speed = v.norm();
        if speed > self.opts.max_speed {
            self.too_fast = Some(self.too_fast.map_or(speed, |s| s.max(speed)));
            false
        } else {
            true
        }
    }

    /// A residual flight at `v`: coarse after a large miss (`coarse_after`), else at
    /// `BackwardOptions::flight`.
    fn residual(&mut self, v: &Vector3<f64>) -> Eval {
        if !self.speed_ok(v) {
            return None;
        }
        if coarse_after(self.last_miss, self.opts.landing_tolerance) {
            let mut coarse = self.opts.flight;
            coarse.integrator.rtol *= COARSE_FACTOR;
            coarse.integrator.atol *= COARSE_FACTOR;
            self.stats.residual_flights += 1;
            match residual_flight(
                self.params,
                self.req,
                v,
                &coarse,
                &crate::flight::Watch::default(),
            ) {
                Ok((end, stats, _)) => {
                    self.stats.add(&stats);
                    let miss = (end.position - self.req.target).norm();
                    if miss > 10.0 * self.opts.landing_tolerance {
                        self.last_miss = miss;
                        self.last_coarse = true;
                        // The best miss so far, for the errors' reports: it cannot pass
                        // the landing test (above ten tolerances), so no answer comes from
                        // a coarse flight.
                        if self.best.as_ref().is_none_or(|b| miss < b.2) {
                            self.best = Some((*v, end, miss));
                            self.best_crossings = crate::flight::Crossings::default();
                        }
                        return Some(end);
                    }
                }
                Err(e) => {
                    self.failure = Some(e);
                    return None;
                }
            }
        }
        self.fine_residual(v)
    }

    /// A residual flight at `v` at `BackwardOptions::flight`.
    fn fine_residual(&mut self, v: &Vector3<f64>) -> Eval {
        self.stats.residual_flights += 1;
        match residual_flight(
            self.params,
            self.req,
            v,
            &self.opts.flight,
            &self.opts.watch,
        ) {
            Ok((end, stats, crossings)) => {
                self.stats.add(&stats);
                let miss = (end.position - self.req.target).norm();
                self.last_miss = miss;
                self.last_coarse = false;
                if self.best.as_ref().is_none_or(|b| miss < b.2) {
                    self.best = Some((*v, end, miss));
                    self.best_crossings = crossings;
                }
                Some(end)
            }
            Err(e) => {
                self.failure = Some(e);
                None
            }
        }
    }

    /// A Jacobian flight at `v`: the miss it sees (m) and `∂p(T)/∂v⁺`.
    fn jacobian(&mut self, v: &Vector3<f64>) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        if !self.speed_ok(v) {
            return None;
        }
        self.stats.jacobian_flights += 1;
        let mut integrator = self.opts.jacobian_integrator;
        if core::mem::take(&mut self.cold_first) {
            integrator.rtol = integrator.rtol.max(FIRST_JACOBIAN_TOL);
            integrator.atol = integrator.atol.max(FIRST_JACOBIAN_TOL / 100.0);
        }
        match jacobian_flight(self.params, self.req, v, &integrator) {
            Ok((end, jac, stats)) => {
                self.stats.add(&stats);
                self.jacobian = jac;
                self.jacobian_at = Some((*v, integrator.rtol));
                let miss = end.position - self.req.target;
                self.last_miss = miss.norm();
                Some((miss, jac))
            }
            Err(e) => {
                self.failure = Some(e);
                None
            }
        }
    }

    /// How many chord steps from `x` (miss `miss`, measured by the last residual flight)
    /// with the last Jacobian are predicted to land within half the landing tolerance (1
    /// or at most [`MAX_COLD_CHORD_STEPS`]; `None`: more): those steps' residual flights
    /// then replace the variational flight at `x` and the residual flight after it (a
    /// variational flight integrates 24 components, after a pre-pass of the 6 to find the
    /// kinks; on the benchmark's sidespin returns two chord flights cost fewer instructions
    /// than one variational and one residual flight: docs/PERFORMANCE.md).
    ///
    /// The prediction: a Newton step from a miss `m` leaves `≈ C |m|²` (`NEWTON_CURVATURE`);
    /// a Jacobian from `x_J` differs from the one at `x` by a relative `r ≈ 2 C |J (x − x_J)|`
    /// (the same second derivative), plus its own integration error (its flight's rtol);
    /// so a chord step leaves `≈ r |m| + C |m|²`; and the miss itself is known only to the
    /// accuracy of its flight (`COARSE_ACCURACY` for a coarse one, else `FINE_ACCURACY`),
    /// an error the step carries into its landing one for one. A second step is counted on
    /// only if the first is predicted to cut the miss at least tenfold.
    fn chord_steps(&self, x: &Vector3<f64>, miss: &Vector3<f64>) -> Option<usize> {
        let (x_j, rtol) = self.jacobian_at?;
        if self.opts.landing_tolerance > COARSE_TOLERANCES_BELOW || *x == x_j {
            return None;
        }
        let relative = 2.0 * NEWTON_CURVATURE * (self.jacobian * (x - x_j)).norm() + rtol;
        let step = |m: f64, measured: f64| relative * m + NEWTON_CURVATURE * m * m + measured;
        let m = miss.norm();
        let measured = if self.last_coarse {
            COARSE_ACCURACY
        } else {
            FINE_ACCURACY
        };
        let goal = 0.5 * self.opts.landing_tolerance;
        let first = step(m, measured);
        if first <= goal {
            Some(1)
        } else if first <= 0.1 * m && step(first, FINE_ACCURACY) <= goal {
            Some(MAX_COLD_CHORD_STEPS)
        } else {
            None
        }
    }

    fn converged(&self) -> bool {
        self.best
            .as_ref()
            .is_some_and(|b| b.2 <= self.opts.landing_tolerance)
    }

    /// The answer, or the error with the work done.
    fn finish(
        self,
        iterations: usize,
        capped: bool,
    ) -> Result<BackwardSolution, (Error, BackwardStats)> {
        let stats = self.stats;
        self.finish_inner(iterations, capped)
            .map_err(|e| (e, stats))
    }

    fn finish_inner(self, iterations: usize, capped: bool) -> Result<BackwardSolution, Error> {
        let tolerance = self.opts.landing_tolerance;
        match self.best {
            Some((v, end, miss)) if miss <= tolerance => Ok(BackwardSolution {
                velocity_after: v,
                spin_after: end.spin,
                landing: end,
                landing_error: miss,
                jacobian: self.jacobian,
                iterations,
                stats: self.stats,
                warm_start: WarmStart::NotGiven,
                crossings: self.best_crossings,
            }),
            best => {
                let residual = best.map_or(f64::INFINITY, |b| b.2);
                if capped {
                    Err(Error::NotConverged {
                        iterations,
                        evaluations: self.stats.residual_flights + self.stats.jacobian_flights,
                        residual,
                        tolerance,
                    })
                } else if let Some(speed) = self.too_fast {
                    Err(Error::TooFast {
                        speed,
                        limit: self.opts.max_speed,
                    })
                } else if let (None, Some(e)) = (best, self.failure) {
                    Err(e)
                } else {
                    Err(Error::Unreachable {
                        residual,
                        tolerance,
                        iterations,
                    })
                }
            }
        }
    }
}

/// Eq. (8) as a `levenberg-marquardt` problem: parameters `v⁺`, residuals `p(T) − p_B^d`.
///
/// `set_params` flies the residual flight; `jacobian` (called by MINPACK only at accepted
/// points, first thing in each outer iteration) flies the variational one, or ends the
/// minimisation (`None`) when the accepted point already lands within the tolerance or the
/// iteration cap is reached. The initial point's residual comes from its Jacobian flight.
struct Problem<'a> {
    tracker: core::cell::RefCell<Tracker<'a>>,
    x: Vector3<f64>,
    /// The miss at `x`, or `None` for a rejected trial point.
    miss: Option<Vector3<f64>>,
    /// The Jacobian at `x` if already flown (the initial point).
    jacobian: Option<Matrix3<f64>>,
    iterations: core::cell::Cell<usize>,
    capped: core::cell::Cell<bool>,
    max_iterations: usize,
    /// `(iteration, best miss)` at the start of the current stall window.
    checkpoint: core::cell::Cell<(usize, f64)>,
}

/// Stall test of the LM iteration: if the best landing error has not halved within this
/// many iterations, the target is taken as unreachable ([`Error::Unreachable`]). From
/// Liu's guess a reachable target converges quadratically, in 2-4 iterations (the random
/// requests of the tests); LM creeping along with a shrunken trust region is what a
/// request without a nearby solution (e.g. one needing `ṽ_x → 0`) looks like.
const STALL_WINDOW: usize = 8;

impl LeastSquaresProblem<f64, U3, U3> for Problem<'_> {
    type ResidualStorage = Owned<f64, U3>;
    type JacobianStorage = Owned<f64, U3, U3>;
    type ParameterStorage = Owned<f64, U3>;

    fn set_params(&mut self, x: &Vector3<f64>) {
        self.x = *x;
        self.jacobian = None;
        let target = self.tracker.get_mut().req.target;
        self.miss = self
            .tracker
            .get_mut()
            .residual(x)
            .map(|e| e.position - target);
    }

    fn params(&self) -> Vector3<f64> {
        self.x
    }

    fn residuals(&self) -> Option<Vector3<f64>> {
        Some(self.miss.unwrap_or(Vector3::repeat(PENALTY)))
    }

    fn jacobian(&self) -> Option<Matrix3<f64>> {
        let mut tracker = self.tracker.borrow_mut();
        if tracker.converged() {
            return None;
        }
        if self.iterations.get() >= self.max_iterations {
            self.capped.set(true);
            return None;
        }
        let (since, reference) = self.checkpoint.get();
        let best = tracker.best.as_ref().map_or(f64::INFINITY, |b| b.2);
        if self.iterations.get() >= since + STALL_WINDOW {
            if best > 0.5 * reference {
                return None;
            }
            self.checkpoint.set((self.iterations.get(), best));
        }
        if self.jacobian.is_none()
            && let Some(miss) = self.miss
            && let Some(steps) = tracker.chord_steps(&self.x, &miss)
        {
            // Chord steps with the last Jacobian are predicted to land: their residual
            // flights instead of a variational flight at x (which is flown only if they
            // miss; the iteration then goes on from x).
            let lu = tracker.jacobian.lu();
            let (mut x, mut m) = (self.x, miss);
            for _ in 0..steps {
                let Some(dx) = lu.solve(&m) else { break };
                tracker.stats.chord_steps.taken += 1;
                x -= dx;
                let Some(end) = tracker.residual(&x) else {
                    break;
                };
                if tracker.converged() {
                    tracker.stats.chord_steps.landed += 1;
                    return None;
                }
                let next = end.position - tracker.req.target;
                if next.norm() > 0.1 * m.norm() {
                    break;
                }
                m = next;
            }
        }
        self.iterations.set(self.iterations.get() + 1);
        match self.jacobian {
            Some(j) => Some(j),
            None => tracker.jacobian(&self.x).map(|(_, j)| j),
        }
    }
}

fn solve_lm(
    mut tracker: Tracker<'_>,
    x0: Vector3<f64>,
    known_miss: Option<Vector3<f64>>,
) -> Result<BackwardSolution, (Error, BackwardStats)> {
    let Some((coarse_miss, jacobian)) = tracker.jacobian(&x0) else {
        return tracker.finish(0, false);
    };
    let miss = known_miss.unwrap_or(coarse_miss);
    let max_iterations = tracker.opts.max_iterations;
    let problem = Problem {
        tracker: core::cell::RefCell::new(tracker),
        x: x0,
        miss: Some(miss),
        jacobian: Some(jacobian),
        iterations: core::cell::Cell::new(0),
        capped: core::cell::Cell::new(false),
        max_iterations,
        checkpoint: core::cell::Cell::new((0, miss.norm())),
    };
    // MINPACK's defaults otherwise: its ftol/xtol/gtol of 30 ε never stop a zero-residual
    // problem before the landing test does, and patience × (n + 1) = 4 × max_iterations
    // bounds the residual flights.
    let lm = LevenbergMarquardt::new().with_patience(max_iterations);
    let (problem, report) = lm.minimize(problem);
    let capped = problem.capped.get() || report.termination == TerminationReason::LostPatience;
    let iterations = problem.iterations.get();
    problem.tracker.into_inner().finish(iterations, capped)
}

/// The aerodynamic backward solution, eq. (8) of the seed paper: the post-impact velocity
/// `v⁺` such that the ball, leaving `p_B^i` with `v⁺` and the spin `ω⁺(v⁺)` (wanted
/// `ω_y⁺`, `ω_z⁺`; `ω_x⁺` from `ṽᵀ ω̃ = 0`), is at the target after `flight_time` under the
/// full model (1)-(3).
///
/// Started from Liu's closed form ([`liu_backward`]), as the paper does, or from
/// `opts.initial_guess` (a warm start, falling back to Liu's guess if it fails); iterated with
/// Levenberg–Marquardt on the variational Jacobian until the
/// landing error of a [`crate::flight::propagate`] flight is at most
/// `opts.landing_tolerance`. Free flight only: the table, the net and bounces are the
/// caller's to check. Nothing is allocated.
///
/// # Errors
/// Invalid input ([`Error::Ball`], [`Error::NonFiniteInput`], [`Error::InvalidInput`]);
/// [`Error::SpinRule`] if an iterate has `ṽ_x = 0`; [`Error::NotConverged`] at the
/// iteration cap; [`Error::Unreachable`] if the iteration stalls above the tolerance;
/// [`Error::TooFast`] if it is pushed past `opts.max_speed`; a flight's own failure if no
/// flight succeeded.
pub fn backward(
    params: &Parameters,
    req: &BackwardRequest,
    opts: &BackwardOptions,
) -> Result<BackwardSolution, Error> {
    params.validate()?;
    req.validate()?;
    opts.validate()?;
    let mut spent = BackwardStats::default();
    if let Some(warm) = opts.initial_guess {
        let mut tracker = Tracker::new(params, req, opts);
        // The guess alone first: a replan whose impact state did not change lands at once.
        // Otherwise this flight's miss (not the coarse Jacobian flight's, ≈ 1e-8 m off)
        // starts the iteration: from a guess micrometres off, one Newton step then lands.
        let mut x = warm;
        let mut miss = tracker.residual(&warm).map(|end| end.position - req.target);
        if let (Some(j), Some(m0)) = (opts.initial_jacobian, miss) {
            // The returned Jacobian, unless a variational flight replaces it.
            tracker.jacobian = j;
            let lu = j.lu();
            let mut m = m0;
            for _ in 0..MAX_CHORD_STEPS {
                if tracker.converged() {
                    break;
                }
                let Some(dx) = lu.solve(&m) else { break };
                let trial = x - dx;
                match tracker
                    .residual(&trial)
                    .map(|end| end.position - req.target)
                {
                    Some(mn) if mn.norm() <= 0.1 * m.norm() => (x, m) = (trial, mn),
                    _ => break,
                }
            }
            miss = Some(m);
        }
        let result = if miss.is_some() && tracker.converged() {
            tracker.finish(0, false)
        } else {
            iterate(tracker, x, miss)
        };
        match result {
            Ok(mut sol) => {
                sol.warm_start = WarmStart::Converged;
                return Ok(sol);
            }
            Err((_, stats)) => spent = stats,
        }
    }
    let guess = liu_backward(params, req)?.velocity_after;
    let mut tracker = Tracker::new(params, req, opts);
    tracker.stats = spent;
    tracker.cold_first = true;
    let mut sol = iterate(tracker, guess, None).map_err(|(e, _)| e)?;
    if opts.initial_guess.is_some() {
        sol.warm_start = WarmStart::FellBack;
    }
    Ok(sol)
}

/// The Levenberg–Marquardt iteration from `x0` (with its miss, if a residual flight
/// already measured it); on failure, the error with the work done.
fn iterate(
    tracker: Tracker<'_>,
    x0: Vector3<f64>,
    known_miss: Option<Vector3<f64>>,
) -> Result<BackwardSolution, (Error, BackwardStats)> {
    solve_lm(tracker, x0, known_miss)
}
