//! Minimum-acceleration trajectories on SE(3) between two boundary states (Serra et al.
//! 2016, Sec. 5, after Žefran, Kumar & Croke 1998).
//!
//! The paddle moves over `[t_a, t_b]` from a start state to an end state (position `p`,
//! world-frame velocity `ṗ`, orientation `R`, body-frame angular velocity `ω` with
//! `Ṙ = R S(ω)`, eq. (1d)), minimising the acceleration functional (12),
//!
//! ```text
//!     J = ∫ ⟨∇_V V, ∇_V V⟩ dt = α ∫ |ω̇|² dt + β ∫ |p̈|² dt,     W = diag(αI, βI).
//! ```
//!
//! With this metric the Euler–Lagrange equations (13) split into
//!
//! ```text
//!     ω⃛ + ω × ω̈ = 0          (14a)        p⁽⁴⁾ = 0          (14b)
//! ```
//!
//! with `R, ω` given at both ends (15) and `p, ṗ` given at both ends (16). The translation is
//! the cubic Hermite polynomial in closed form. The rotation is a nonlinear two-point
//! boundary value problem on SO(3), solved here in time normalised to `τ ∈ [0, 1]`:
//!
//! - **closed form** ([`SolverUsed::ClosedForm`]): when both boundary rates are zero (the
//!   paper's case) — or, more generally, along the axis `u` of `ξ = Log(R_aᵀ R_b)` — the
//!   geodesic `R(t) = R_a Exp(s(t) u)` with the cubic timing `s` meeting the boundary
//!   values solves (14a) exactly (`ω ∥ ω̈`, `s⁽⁴⁾ = 0`);
//! - **shooting** ([`SolverUsed::Shooting`], module `shooting`): (14a) integrated once,
//!   `ω̈ + ω × ω̇ = c`, unknowns `(ω̇(t_a), c)`, integrated by `rk45` on SO(3) with a
//!   Runge–Kutta–Munthe-Kaas (Lie-group) step or a renormalised quaternion; terminal
//!   residual `(Log(R_bᵀ R(t_b)), ω(t_b) − ω_b)`. Initial guess: the closed form (a cubic
//!   in exponential coordinates when the rates are not zero), near which the problem is
//!   close to linear: Newton steps with the Jacobian from the variational equations (the
//!   first integrated coarsely, at 1e-4, the next at 1e-6) reach the polishing in one or
//!   two steps, where chord-Newton steps with that Jacobian on integrations at the
//!   requested `rtol` meet `boundary_tol`. Should Newton fail, Levenberg–Marquardt
//!   (MINPACK, crate `levenberg-marquardt`) from the same guess on coarse (1e-6)
//!   integrations, then the same polishing. No heap allocation;
//! - **collocation** ([`SolverUsed::Collocation`], module `collocation`): an independent
//!   spectral collocation of (14a) itself on Chebyshev nodes, Newton's method with `faer`
//!   LU; the fallback when shooting fails, and its cross-check in the tests.
//!
//! **Warm start** (replanning mid-stroke): [`Options::warm_start`] takes the unknowns in
//! physical units, `ω̇(t_a)` and the constant `c` of the first integral
//! `ω̈ + ω × ω̇ = c` ([`ShootingGuess`]), which [`Trajectory::shooting_guess_at`] reads
//! from a solved trajectory at any of its times (the restriction of a solution of (14a)
//! to `[t, t_b]` solves the problem from its own state at `t`; `c` is constant along it).
//! Shooting then skips Levenberg–Marquardt: Newton steps on the variational integrations
//! while the residual is large, then the chord polishing; if that fails it falls back to
//! the cold start (and, under [`Solver::Auto`], to collocation), and
//! [`Stats::warm_start`] says which ([`WarmStart`]). A replan of the benches' moving case
//! from its own state at 0.03 s takes 1 variational and 2 final integrations
//! (tests/warm_start.rs, bench `shooting_replan`; the times are in the repository's
//! `docs/PERFORMANCE.md`).
//!
//! Both numerical solutions are stored the same way: values of the orientation (unit
//! quaternion), `ω`, `ω̇` and the running cost at at most [`MAX_NODES`] Chebyshev–Lobatto
//! nodes, evaluated anywhere by barycentric interpolation (the shooting's dense output is
//! resampled, the degree raised until the interpolant matches it to `10 rtol` between
//! nodes). A [`Trajectory`] is therefore a fixed-size value (about 6 KB), `Clone` by copy.
//!
//! The paper's baseline (Sec. 6.3), cubic YX Euler angles meeting the same boundary
//! conditions, is [`euler_baseline`]; the cost difference `J_Euler − J_optimal` is what
//! its Figures 3-6 (c) plot.
//!
//! **Integrator choice (measured; test `step_counts` in `tests/cross_check.rs`, and the
//! benches).** Steps of the final integration at the default `rtol = 1e-10` (at 1e-12 in
//! brackets), Lie group vs quaternion: on a geodesic (zero rates forced through shooting,
//! `R_Y(π/2) → R_Y(1) R_X(0.1)` in 0.08 s) 4 vs 27 (5 vs 63) — in exponential coordinates
//! a geodesic's orientation is as smooth as its timing law, while the quaternion carries
//! the trigonometry of `Exp`; off the geodesic (the benches' non-zero rates: 38 vs 37
//! (91 vs 90); the SciPy reference example: 41 vs 41 (98 vs 97)) both are limited by the
//! rate dynamics and the quaternion's cheaper step is ~10% faster. Rates near the geodesic
//! are what replanning mid-stroke produces, so [`ShootingIntegrator::LieGroup`] is the
//! default.
//!
//! This crate knows nothing of balls: it takes boundary states and a time interval.
//!
//! ```
//! use nalgebra::{Rotation3, Vector3};
//! use se3_geodesic::{plan, BoundaryState, Options, SolverUsed};
//!
//! let start = BoundaryState::at_rest(
//!     Vector3::zeros(),
//!     Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
//! );
//! let end = BoundaryState {
//!     position: Vector3::new(-0.15, 0.7, 0.25),
//!     velocity: Vector3::new(1.4, 0.0, -0.1),
//!     orientation: Rotation3::from_axis_angle(&Vector3::y_axis(), 0.5),
//!     angular_velocity: Vector3::new(0.0, 0.0, 2.0),
//! };
//! let traj = plan(&start, &end, 0.0, 0.08, &Options::default()).unwrap();
//! assert_eq!(traj.solver(), SolverUsed::Shooting);
//! let s = traj.eval(0.08).unwrap();
//! assert!((s.angular_velocity - end.angular_velocity).norm() < 1e-10);
//! assert!(traj.cost().rotational > 0.0);
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod boundary;
mod collocation;
mod error;
mod euler;
mod hermite;
mod options;
mod path;
mod quadrature;
mod shooting;
mod so3;
mod state;
mod storage;
mod trajectory;

use nalgebra::{UnitQuaternion, Vector3, Vector6};

pub use error::Error;
pub use euler::{EulerBaseline, euler_baseline};
pub use options::{Options, ShootingGuess, ShootingIntegrator, Solver};
pub use path::MAX_NODES;
pub use state::BoundaryState;

pub use trajectory::{Cost, Sample, SolverUsed, Stats, Trajectory, WarmStart};

use boundary::Problem;
use path::{GeodesicPath, RotationPath};
use state::{translation, validate_interval, validate_state};

/// The closed form, if the normalised boundary rates lie along the geodesic's axis to within
/// `tol` (rad/s, after dividing by `T`); else the off-axis part (rad/s).
fn closed_form(p: &Problem, d: f64, tol: f64) -> Result<GeodesicPath, f64> {
    let xi = so3::log_q(&(p.q_a.inverse() * p.q_b));
    let phi = xi.norm();
    let axis = if phi > 0.0 {
        xi / phi
    } else if p.om_a.norm() > 0.0 {
        p.om_a.normalize()
    } else if p.om_b.norm() > 0.0 {
        p.om_b.normalize()
    } else {
        Vector3::x()
    };
    let (sa, sb) = (p.om_a.dot(&axis), p.om_b.dot(&axis));
    let off = (p.om_a - axis * sa).amax().max((p.om_b - axis * sb).amax()) / d;
    if off <= tol {
        Ok(GeodesicPath::new(p.q_a, axis, phi, sa, sb))
    } else {
        Err(off)
    }
}

/// A solved rotational part: the path, its diagnostics and its first integral `C`.
struct Rotational {
    path: RotationPath,
    stats: Stats,
    /// `C = T³ c` (rad).
    first_integral: Vector3<f64>,
}

impl Rotational {
    fn closed_form(g: GeodesicPath) -> Self {
        let path = RotationPath::Geodesic(g);
        Self {
            first_integral: path.first_integral(),
            path,
            stats: Stats::new(SolverUsed::ClosedForm),
        }
    }
}

/// Shooting: from `opts.warm_start` if given (falling back to the cold start if that
/// fails), else cold; with what became of the warm start.
fn shoot(
    p: &Problem,
    d: f64,
    opts: &Options,
    scratch: &mut Scratch,
) -> (Result<Rotational, Error>, WarmStart) {
    let steps = &mut scratch.steps;
    let mut spent = shooting::ShootingStats::default();
    let mut warm = WarmStart::NotUsed;
    if let Some(g) = &opts.warm_start {
        // The physical unknowns in normalised time: W(0) = T² ω̇(t_a), C = T³ c.
        let (w0, c) = (
            g.angular_acceleration * (d * d),
            g.first_integral * (d * d * d),
        );
        let x0 = Vector6::new(w0.x, w0.y, w0.z, c.x, c.y, c.z);
        match shooting::solve_warm(p, d, opts, &x0, steps) {
            Ok(s) => return (Ok(from_shooting(s, &spent)), WarmStart::Converged),
            Err((_, st)) => {
                spent = st;
                warm = WarmStart::FellBack;
            }
        }
    }
    (
        shooting::solve(p, d, opts, steps).map(|s| from_shooting(s, &spent)),
        warm,
    )
}

std::thread_local! {
    /// The scratch of [`plan`] (which has none from its caller): one per thread, made when
    /// the thread first shoots. Making a [`Scratch`] per solve writes its 150 kB, ≈ 3 µs and
    /// about a tenth of a cold plan's instructions; a scratch holds nothing between solves,
    /// so sharing one changes no result. Const-initialised and without a destructor, so
    /// its use allocates nothing.
    static SCRATCH: core::cell::RefCell<Scratch> = const { core::cell::RefCell::new(Scratch::new()) };
}

/// [`shoot`] in the caller's scratch, or in this thread's (only when shooting is needed;
/// in a fresh one should that be in use, which only a re-entrant call could cause).
fn shoot_in(
    p: &Problem,
    d: f64,
    opts: &Options,
    scratch: Option<&mut Scratch>,
) -> (Result<Rotational, Error>, WarmStart) {
    match scratch {
        Some(s) => shoot(p, d, opts, s),
        None => SCRATCH.with(|cell| match cell.try_borrow_mut() {
            Ok(mut s) => shoot(p, d, opts, &mut s),
            Err(_) => shoot(p, d, opts, &mut Scratch::new()),
        }),
    }
}

/// The diagnostics of a shooting solve, with the work of a failed warm start added.
fn from_shooting(s: shooting::Solved, spent: &shooting::ShootingStats) -> Rotational {
    let mut st = Stats::new(SolverUsed::Shooting);
    st.residual_evaluations = s.stats.residual_evaluations + spent.residual_evaluations;
    st.jacobian_evaluations = s.stats.jacobian_evaluations + spent.jacobian_evaluations;
    st.integration_steps = s.stats.steps.accepted_steps + spent.steps.accepted_steps;
    st.rejected_steps = s.stats.steps.rejected_steps + spent.steps.rejected_steps;
    st.rhs_evaluations = s.stats.steps.function_evaluations + spent.steps.function_evaluations;
    st.final_steps = s.stats.final_steps;
    st.nodes = s.path.len();
    Rotational {
        path: RotationPath::Chebyshev(s.path),
        stats: st,
        first_integral: s.first_integral,
    }
}

fn collocate(p: &Problem, opts: &Options) -> Result<Rotational, Error> {
    let s = collocation::solve(p, opts)?;
    let mut st = Stats::new(SolverUsed::Collocation);
    st.newton_iterations = s.newton_iterations;
    st.nodes = s.path.len();
    let path = RotationPath::Chebyshev(s.path);
    Ok(Rotational {
        first_integral: path.first_integral(),
        path,
        stats: st,
    })
}

/// Scratch storage of the shooting solver: the dense output of its final integrations
/// (150 kB, `Box` it). [`plan`] uses one per thread; [`plan_in`] the caller's (a
/// replanner keeps its own). It holds nothing between calls: any scratch gives the same
/// trajectory.
#[derive(Clone)]
pub struct Scratch {
    steps: shooting::Steps,
}

impl Scratch {
    /// A scratch buffer.
    pub const fn new() -> Self {
        Self {
            steps: shooting::Steps::new(),
        }
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Self::new()
    }
}

impl core::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("Scratch")
    }
}

/// Plans the minimum-acceleration trajectory from `start` at `t_a` to `end` at `t_b` (s).
///
/// Errors: [`Error::EmptyInterval`], [`Error::NonFinite`], [`Error::NotOrthonormal`],
/// [`Error::InvalidOption`] for bad input; [`Error::NotConverged`],
/// [`Error::CapacityExceeded`], [`Error::Integration`] when the chosen solver (under
/// [`Solver::Auto`]: shooting and then collocation) fails; [`Error::NonFiniteResult`] when
/// the cost overflows (an interval too short for the requested motion).
pub fn plan(
    start: &BoundaryState,
    end: &BoundaryState,
    t_a: f64,
    t_b: f64,
    opts: &Options,
) -> Result<Trajectory, Error> {
    plan_with(start, end, t_a, t_b, opts, None)
}

/// [`plan`] with the caller's [`Scratch`] instead of this thread's.
///
/// # Errors
/// As [`plan`].
pub fn plan_in(
    start: &BoundaryState,
    end: &BoundaryState,
    t_a: f64,
    t_b: f64,
    opts: &Options,
    scratch: &mut Scratch,
) -> Result<Trajectory, Error> {
    plan_with(start, end, t_a, t_b, opts, Some(scratch))
}

fn plan_with(
    start: &BoundaryState,
    end: &BoundaryState,
    t_a: f64,
    t_b: f64,
    opts: &Options,
    scratch: Option<&mut Scratch>,
) -> Result<Trajectory, Error> {
    opts.validate()?;
    validate_interval(t_a, t_b)?;
    let a = validate_state(start, true, opts.orthonormality_tol)?;
    let b = validate_state(end, false, opts.orthonormality_tol)?;
    let d = t_b - t_a;
    let p = Problem {
        q_a: a.quaternion,
        q_b: b.quaternion,
        om_a: start.angular_velocity * d,
        om_b: end.angular_velocity * d,
    };
    let solved = match opts.solver {
        Solver::ClosedForm => match closed_form(&p, d, opts.boundary_tol) {
            Ok(g) => Rotational::closed_form(g),
            Err(off_axis) => return Err(Error::ClosedFormNotApplicable { off_axis }),
        },
        Solver::Shooting => {
            let (r, warm) = shoot_in(&p, d, opts, scratch);
            let mut r = r?;
            r.stats.warm_start = warm;
            r
        }
        Solver::Collocation => collocate(&p, opts)?,
        Solver::Auto => match closed_form(&p, d, opts.boundary_tol) {
            Ok(g) => Rotational::closed_form(g),
            Err(_) => {
                let (r, warm) = shoot_in(&p, d, opts, scratch);
                let mut r = match r {
                    Ok(r) => r,
                    Err(_) => {
                        let mut r = collocate(&p, opts)?;
                        r.stats.shooting_failed = true;
                        r
                    }
                };
                r.stats.warm_start = warm;
                r
            }
        },
    };
    let mut stats = solved.stats;
    let mut traj = Trajectory {
        t_a,
        t_b,
        translation: translation(start, end, d),
        rotation: solved.path,
        alpha: opts.alpha,
        beta: opts.beta,
        cost: Cost::default(),
        stats,
        first_integral: solved.first_integral,
    };
    traj.cost = traj.cost_until(t_b)?;
    if !(traj.cost.rotational.is_finite() && traj.cost.translational.is_finite()) {
        return Err(Error::NonFiniteResult { what: "cost" });
    }
    // Boundary residuals of the stored trajectory itself.
    let s_a = traj.eval(t_a)?;
    let s_b = traj.eval(t_b)?;
    let q_end = UnitQuaternion::from_rotation_matrix(&s_b.orientation);
    stats.orientation_residual = so3::log_q(&(b.quaternion.inverse() * q_end)).norm();
    stats.angular_velocity_residual = (s_a.angular_velocity - start.angular_velocity)
        .amax()
        .max((s_b.angular_velocity - end.angular_velocity).amax());
    if !(stats.orientation_residual.is_finite() && stats.angular_velocity_residual.is_finite()) {
        return Err(Error::NonFiniteResult {
            what: "boundary residual",
        });
    }
    traj.stats = stats;
    Ok(traj)
}
