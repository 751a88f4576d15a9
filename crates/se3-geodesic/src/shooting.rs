//! Shooting for the rotational boundary value problem (14a)-(15).
//!
//! Time is normalised, `τ = (t − t_a)/T` with `T = t_b − t_a`, and so are the rates:
//! `Ω = T ω`, `W = T² ω̇`, `C = T³ c`. Equation (14a), `ω⃛ + ω × ω̈ = 0`, is the derivative
//! of `ω̈ + ω × ω̇ = c`, so with the constant `C` as an unknown the system is of second order
//! in `Ω`:
//!
//! ```text
//!     Ṙ = R S(Ω)          (1d)
//!     Ω̇ = W
//!     Ẇ = C − Ω × W       (first integral of (14a))
//! ```
//!
//! The unknowns are `x = (W(0), C)`; the residual is `(Log(R_bᵀ R(1)), Ω(1) − Ω_b)`,
//! driven to zero by Levenberg–Marquardt (MINPACK, crate `levenberg-marquardt`) with the
//! Jacobian from the variational equations: with the right perturbation `R Exp(η)`,
//!
//! ```text
//!     η̇ = δΩ − Ω × η,   δΩ̇ = δW,   δẆ = δC − δΩ × W − Ω × δW,
//! ```
//!
//! and `∂ Log(R_bᵀ R Exp(η)) / ∂η = J_r⁻¹(Log(R_bᵀ R))`.
//!
//! The state is 14 numbers: a quaternion `q` (4), the chart coordinates `θ` (3), `Ω` (3),
//! `W` (3) and the running cost `E = ∫₀^τ |W|²` (1), with `R = R(q) Exp(θ)`. The Lie-group
//! integrator (Runge–Kutta–Munthe-Kaas with the Dormand–Prince tableau; Iserles et al.,
//! Acta Numerica 9 (2000), Sec. 5) integrates `θ̇ = J_r(θ)⁻¹ Ω` in the chart centred at
//! `R(q)` and lets the projection hook fold `θ` into `q` (re-centre the chart) whenever
//! `|θ|` leaves the range of the series for `J_r⁻¹`. The quaternion integrator keeps
//! `θ = 0` and integrates `q̇ = ½ q ⊗ (0, Ω)`, renormalising `q` in the hook. Both are
//! heap-free.
//!
//! The converged solution's dense output (the `DOPRI5` continuous extension, step by step)
//! is resampled at Chebyshev–Lobatto nodes, with the degree raised until the interpolant
//! matches the dense output at every midpoint between nodes: a compact, smooth stored path
//! of at most [`MAX_NODES`](crate::MAX_NODES) nodes instead of one record per step.

use core::cell::Cell;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{Matrix6, SVector, U6, UnitQuaternion, Vector3, Vector6};
use rk45::{DenseSegment, OdeSystem, Stepper};

use crate::boundary::{Problem, initial_guess};
use crate::error::Error;
use crate::options::{Options, ShootingIntegrator};
use crate::path::{ChebyshevPath, RESAMPLE_DEGREES, STORED, chebyshev_tau};
use crate::so3::{
    SERIES_ANGLE, exp_q, log_q, quat_from_coords, quat_mul_pure, right_jacobian_inv,
    right_jacobian_inv_mul,
};

/// Components of the state: `q` (4), `θ` (3), `Ω` (3), `W` (3), `E` (1).
const STATE: usize = 14;
/// State plus the 9×6 sensitivity matrix `∂(η, δΩ, δW)/∂(W(0), C)`, column by column.
const VAR: usize = STATE + 54;
/// Capacity of the step buffer of the final integration (on the stack: 256 × 576 bytes).
/// The default tolerances take 20-110 steps on the paper's cases and the reference
/// example; beyond this [`Error::CapacityExceeded`] (and, under `Solver::Auto`, the
/// collocation fallback).
pub(crate) const MAX_STEPS: usize = 256;

/// Work counters of a shooting solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct ShootingStats {
    pub residual_evaluations: usize,
    pub jacobian_evaluations: usize,
    pub steps: rk45::Stats,
    pub final_steps: usize,
    pub nodes: usize,
}

#[derive(Clone, Copy)]
struct System {
    kind: ShootingIntegrator,
    c: Vector3<f64>,
}

impl System {
    /// Writes the derivative of the 13 base components.
    fn base_rhs<const M: usize>(&self, y: &SVector<f64, M>, dy: &mut SVector<f64, M>) {
        let om = y.fixed_rows::<3>(7).into_owned();
        let w = y.fixed_rows::<3>(10).into_owned();
        match self.kind {
            ShootingIntegrator::LieGroup => {
                let theta = y.fixed_rows::<3>(4).into_owned();
                dy.fixed_rows_mut::<3>(4)
                    .copy_from(&right_jacobian_inv_mul(&theta, &om));
            }
            ShootingIntegrator::Quaternion => {
                let q = quat_from_coords(y.fixed_rows::<4>(0).into_owned());
                dy.fixed_rows_mut::<4>(0)
                    .copy_from(&(quat_mul_pure(&q, &om).coords * 0.5));
            }
        }
        dy.fixed_rows_mut::<3>(7).copy_from(&w);
        dy.fixed_rows_mut::<3>(10)
            .copy_from(&(self.c - om.cross(&w)));
        dy[13] = w.norm_squared();
    }

    /// The projection hook. Lie group: folds `θ` into `q` once `|θ|` exceeds
    /// `SERIES_ANGLE` (so that every `J_r⁻¹(θ)` is evaluated by its cheap series, and the
    /// chart stays far from its singularity at `|θ| = 2π`). Quaternion: renormalises `q`
    /// once `| |q|² − 1 |` exceeds 1e-13 (the flow preserves `|q|`; only the integration
    /// error moves it). Returning `false` otherwise spares `rk45` the re-evaluation of the
    /// first stage.
    fn base_project<const M: usize>(&self, y: &mut SVector<f64, M>) -> bool {
        let q = quat_from_coords(y.fixed_rows::<4>(0).into_owned());
        let q = match self.kind {
            ShootingIntegrator::LieGroup => {
                let theta = y.fixed_rows::<3>(4).into_owned();
                if theta.norm_squared() <= SERIES_ANGLE * SERIES_ANGLE {
                    return false;
                }
                y.fixed_rows_mut::<3>(4).fill(0.0);
                q * exp_q(&theta).into_inner()
            }
            ShootingIntegrator::Quaternion => {
                if (q.norm_squared() - 1.0).abs() <= 1e-13 {
                    return false;
                }
                q
            }
        };
        y.fixed_rows_mut::<4>(0).copy_from(&(q.coords / q.norm()));
        true
    }
}

impl OdeSystem<STATE> for System {
    fn rhs(&self, _t: f64, y: &SVector<f64, STATE>) -> SVector<f64, STATE> {
        let mut dy = SVector::zeros();
        self.base_rhs(y, &mut dy);
        dy
    }

    fn project(&self, _t: f64, y: &mut SVector<f64, STATE>) -> bool {
        self.base_project(y)
    }
}

struct Variational(System);

impl OdeSystem<VAR> for Variational {
    fn rhs(&self, _t: f64, y: &SVector<f64, VAR>) -> SVector<f64, VAR> {
        let mut dy = SVector::zeros();
        self.0.base_rhs(y, &mut dy);
        let om = y.fixed_rows::<3>(7).into_owned();
        let w = y.fixed_rows::<3>(10).into_owned();
        for col in 0..6 {
            let b = STATE + 9 * col;
            let eta = y.fixed_rows::<3>(b).into_owned();
            let d_om = y.fixed_rows::<3>(b + 3).into_owned();
            let d_w = y.fixed_rows::<3>(b + 6).into_owned();
            dy.fixed_rows_mut::<3>(b)
                .copy_from(&(d_om - om.cross(&eta)));
            dy.fixed_rows_mut::<3>(b + 3).copy_from(&d_w);
            let mut d_ww = -d_om.cross(&w) - om.cross(&d_w);
            if col >= 3 {
                d_ww[col - 3] += 1.0;
            }
            dy.fixed_rows_mut::<3>(b + 6).copy_from(&d_ww);
        }
        dy
    }

    fn project(&self, _t: f64, y: &mut SVector<f64, VAR>) -> bool {
        self.0.base_project(y)
    }
}

fn initial_state<const M: usize>(p: &Problem, w0: &Vector3<f64>) -> SVector<f64, M> {
    let mut y = SVector::<f64, M>::zeros();
    y.fixed_rows_mut::<4>(0).copy_from(&p.q_a.coords);
    y.fixed_rows_mut::<3>(7).copy_from(&p.om_a);
    y.fixed_rows_mut::<3>(10).copy_from(w0);
    y
}

/// The orientation `R(q) Exp(θ)` of a state, as a unit quaternion.
pub(crate) fn state_orientation<const M: usize>(y: &SVector<f64, M>) -> UnitQuaternion<f64> {
    let q = UnitQuaternion::new_normalize(quat_from_coords(y.fixed_rows::<4>(0).into_owned()));
    q * exp_q(&y.fixed_rows::<3>(4).into_owned())
}

/// Terminal residual `(Log(R_bᵀ R(1)), Ω(1) − Ω_b)` of an end state.
fn residual<const M: usize>(p: &Problem, y: &SVector<f64, M>) -> Vector6<f64> {
    let r_rot = log_q(&(p.q_b.inverse() * state_orientation(y)));
    let r_om = y.fixed_rows::<3>(7) - p.om_b;
    Vector6::new(r_rot.x, r_rot.y, r_rot.z, r_om.x, r_om.y, r_om.z)
}

fn integrate<S: OdeSystem<M>, const M: usize>(
    sys: &S,
    y0: SVector<f64, M>,
    opts: &rk45::Options,
    mut on_segment: impl FnMut(&DenseSegment<M>) -> Result<(), Error>,
) -> Result<(SVector<f64, M>, rk45::Stats), Error> {
    let mut st = Stepper::new(sys, 0.0, y0, 1.0, opts)?;
    while !st.is_done() {
        let seg = st.step()?;
        on_segment(seg)?;
    }
    Ok((*st.y(), st.stats()))
}

fn add_stats(a: &mut rk45::Stats, b: rk45::Stats) {
    a.accepted_steps += b.accepted_steps;
    a.rejected_steps += b.rejected_steps;
    a.function_evaluations += b.function_evaluations;
}

/// The least-squares problem handed to Levenberg–Marquardt.
struct Lm<'a> {
    p: &'a Problem,
    kind: ShootingIntegrator,
    /// Tolerances of the residual integrations.
    rk: rk45::Options,
    /// Tolerances of the variational (Jacobian) integrations.
    rk_jac: rk45::Options,
    x: Vector6<f64>,
    r: Option<Vector6<f64>>,
    /// Best residual seen (max norm), with its parameters (LM may end on a rejected trial).
    best: Option<(f64, Vector6<f64>)>,
    /// The last Jacobian computed, reused by the polishing iterations.
    jac: Cell<Option<Matrix6<f64>>>,
    /// The last integration failure, reported if no residual could be computed at all.
    failure: Option<rk45::Error>,
    nfev: usize,
    njev: Cell<usize>,
    steps: Cell<rk45::Stats>,
}

impl<'a> Lm<'a> {
    fn new(
        p: &'a Problem,
        kind: ShootingIntegrator,
        rk: rk45::Options,
        rk_jac: rk45::Options,
    ) -> Self {
        Self {
            p,
            kind,
            rk,
            rk_jac,
            x: Vector6::zeros(),
            r: None,
            best: None,
            jac: Cell::new(None),
            failure: None,
            nfev: 0,
            njev: Cell::new(0),
            steps: Cell::new(rk45::Stats::default()),
        }
    }

    fn count(&self, s: rk45::Stats) {
        let mut t = self.steps.get();
        add_stats(&mut t, s);
        self.steps.set(t);
    }

    /// The variational integration at `x`: the Jacobian of the residual.
    fn jacobian_at(&self, x: &Vector6<f64>) -> Option<Matrix6<f64>> {
        self.jacobian_and_residual_at(x).map(|(j, _)| j)
    }

    /// The variational integration at `x`: the Jacobian and the residual it integrates
    /// alongside (at the Jacobian's tolerance).
    fn jacobian_and_residual_at(&self, x: &Vector6<f64>) -> Option<(Matrix6<f64>, Vector6<f64>)> {
        self.njev.set(self.njev.get() + 1);
        let sys = Variational(system(self.kind, x));
        let mut y0 = initial_state::<VAR>(self.p, &x.fixed_rows::<3>(0).into_owned());
        for col in 0..3 {
            y0[STATE + 9 * col + 6 + col] = 1.0;
        }
        let (y, s) = integrate(&sys, y0, &self.rk_jac, |_| Ok(())).ok()?;
        self.count(s);
        let r = residual(self.p, &y);
        let r_rot = r.fixed_rows::<3>(0).into_owned();
        let jinv = right_jacobian_inv(&r_rot);
        let mut jac = Matrix6::zeros();
        for col in 0..6 {
            let b = STATE + 9 * col;
            let eta = y.fixed_rows::<3>(b).into_owned();
            jac.fixed_view_mut::<3, 1>(0, col).copy_from(&(jinv * eta));
            jac.fixed_view_mut::<3, 1>(3, col)
                .copy_from(&y.fixed_rows::<3>(b + 3));
        }
        let ok = jac.iter().chain(r.iter()).all(|v| v.is_finite());
        if ok {
            self.jac.set(Some(jac));
        }
        ok.then_some((jac, r))
    }
}

fn system(kind: ShootingIntegrator, x: &Vector6<f64>) -> System {
    System {
        kind,
        c: x.fixed_rows::<3>(3).into_owned(),
    }
}

impl LeastSquaresProblem<f64, U6, U6> for Lm<'_> {
    type ResidualStorage = Owned<f64, U6>;
    type JacobianStorage = Owned<f64, U6, U6>;
    type ParameterStorage = Owned<f64, U6>;

    fn set_params(&mut self, x: &Vector6<f64>) {
        self.x = *x;
        self.nfev += 1;
        let sys = system(self.kind, x);
        let y0 = initial_state::<STATE>(self.p, &x.fixed_rows::<3>(0).into_owned());
        self.r = match integrate(&sys, y0, &self.rk, |_| Ok(())) {
            Ok((y, s)) => {
                self.count(s);
                let r = residual(self.p, &y);
                let n = r.amax();
                if n.is_finite() && self.best.is_none_or(|(b, _)| n < b) {
                    self.best = Some((n, *x));
                }
                Some(r)
            }
            Err(e) => {
                if let Error::Integration(e) = e {
                    self.failure = Some(e);
                }
                None
            }
        };
    }

    fn params(&self) -> Vector6<f64> {
        self.x
    }

    fn residuals(&self) -> Option<Vector6<f64>> {
        self.r
    }

    fn jacobian(&self) -> Option<Matrix6<f64>> {
        self.jacobian_at(&self.x)
    }
}

/// Result of a converged shooting solve.
pub(crate) struct Solved {
    pub path: ChebyshevPath,
    /// The converged `C = T³ c` (rad): the constant of the first integral
    /// `ω̈ + ω × ω̇ = c`, in normalised time.
    pub first_integral: Vector3<f64>,
    pub stats: ShootingStats,
}

/// The dense output of one final integration, step by step: [`MAX_STEPS`] segments
/// (150 kB). Initialising it costs ≈ 3.4 µs (a 150 kB write), which a caller who keeps
/// one across plans ([`crate::Scratch`]) pays once.
#[derive(Clone)]
pub(crate) struct Steps {
    segs: [Option<DenseSegment<STATE>>; MAX_STEPS],
    len: usize,
}

impl Steps {
    pub(crate) const fn new() -> Self {
        Self {
            segs: [None; MAX_STEPS],
            len: 0,
        }
    }

    fn push(&mut self, s: &DenseSegment<STATE>) -> Result<(), Error> {
        if self.len == MAX_STEPS {
            return Err(Error::CapacityExceeded {
                what: "shooting integration steps",
                capacity: MAX_STEPS,
            });
        }
        self.segs[self.len] = Some(*s);
        self.len += 1;
        Ok(())
    }

    fn eval(&self, tau: f64) -> SVector<f64, STATE> {
        let segs = &self.segs[..self.len];
        let i = segs.partition_point(|s| s.is_some_and(|s| s.t0 <= tau));
        match segs[i.saturating_sub(1).min(self.len - 1)] {
            Some(s) if tau >= s.t1() => s.y1(),
            Some(s) => s.eval(tau),
            None => SVector::zeros(),
        }
    }
}

/// `[τ, q, Ω, W, E]` of a state.
fn node(tau: f64, y: &SVector<f64, STATE>) -> [f64; STORED] {
    let q = state_orientation(y);
    let mut v = [0.0; STORED];
    v[0] = tau;
    v[1..5].copy_from_slice(q.coords.as_slice());
    v[5..11].copy_from_slice(&y.as_slice()[7..13]);
    v[11] = y[13];
    v
}

/// Resamples the dense output at Chebyshev nodes, raising the degree until the interpolant
/// agrees with the dense output to `tol` (relative to each component's largest node value,
/// at least 1) at every midpoint between consecutive nodes.
fn resample(
    steps: &Steps,
    tol: f64,
    max_nodes: usize,
    path: &mut ChebyshevPath,
) -> Result<(), Error> {
    for &n in RESAMPLE_DEGREES.iter().filter(|&&d| d < max_nodes) {
        path.clear();
        let mut scale = [1.0f64; STORED];
        for j in 0..=n {
            let tau = chebyshev_tau(n, j);
            let v = node(tau, &steps.eval(tau));
            for k in 1..STORED {
                scale[k] = scale[k].max(v[k].abs());
            }
            path.push(v)?;
        }
        let ok = (0..n).all(|j| {
            let tau = 0.5 * (path.node(j)[0] + path.node(j + 1)[0]);
            let exact = node(tau, &steps.eval(tau));
            let interp = path.interpolate(tau);
            (1..STORED).all(|k| (exact[k] - interp[k]).abs() <= tol * scale[k])
        });
        if ok {
            return Ok(());
        }
    }
    Err(Error::CapacityExceeded {
        what: "Chebyshev nodes for the shooting solution (not resolved to 10·rtol)",
        capacity: max_nodes,
    })
}

/// Residual integrations inside Levenberg–Marquardt use at least this relative (and
/// absolute) tolerance: the iterates only need to approach the solution to about the
/// integration error, which the polishing iterations then remove at the requested
/// tolerance. 1e-8 needs about a third of the steps of 1e-12 (step ∝ tol^{1/5}).
const COARSE_TOL: f64 = 1e-6;
/// The variational integrations use at least this tolerance: a Jacobian accurate to 1e-6
/// makes each polishing (chord) iteration contract the error by about 1e-6 · cond(J).
const JACOBIAN_TOL: f64 = 1e-6;
/// Cap on the polishing iterations; each must at least halve the residual.
const MAX_POLISH: usize = 6;
/// The warm start takes Newton steps on the variational integrations while their residual
/// (rad, normalised time) is above this: ten times their 1e-6 tolerance, where the coarse
/// residual still says which way to go. Below it the chord iterations at the final
/// tolerance converge in one or two steps (their contraction is ≈ the Jacobian's relative
/// error, `JACOBIAN_TOL` · cond).
const WARM_NEWTON_ABOVE: f64 = 1e-5;
/// Cap on those Newton steps (quadratic convergence from a neighbouring solution takes
/// one to three).
const MAX_WARM_NEWTON: usize = 4;
/// Below this residual (rad, normalised time) the warm start's last Newton step is taken
/// without integrating the Jacobian at its end: the polishing reuses the one it has. A
/// replan's refined impact moves the end orientation by ≈ 1e-3 rad; one step then leaves
/// ≈ 1e-6, which the chord iterations remove in two or three final integrations (one
/// variational integration fewer).
const WARM_REFRESH_ABOVE: f64 = 1e-2;
/// In the warm start's polishing, a final-tolerance residual above this (rad, normalised
/// time) gets a Jacobian integrated where it is (once): the one from the warm start's
/// first point contracts by ≈ the distance travelled, which from here would take more
/// than two further chord iterations to reach the 1e-11 tolerance.
const WARM_CHORD_BELOW: f64 = 1e-7;

/// The `rk45` options of the three kinds of integration: final (requested tolerances),
/// coarse (LM's residuals) and variational (Jacobians).
fn tolerances(opts: &Options) -> (rk45::Options, rk45::Options, rk45::Options) {
    let rk = opts.rk45();
    let coarse = rk45::Options {
        rtol: rk.rtol.max(COARSE_TOL),
        atol: rk.atol.max(COARSE_TOL),
        ..rk
    };
    let rk_jac = rk45::Options {
        rtol: rk.rtol.max(JACOBIAN_TOL),
        atol: rk.atol.max(JACOBIAN_TOL),
        ..rk
    };
    (rk, coarse, rk_jac)
}

fn not_converged(opts: &Options, stats: &ShootingStats, residual: f64) -> Error {
    Error::NotConverged {
        solver: "shooting",
        iterations: stats.residual_evaluations,
        residual,
        tolerance: opts.boundary_tol,
    }
}

/// The cold start's first variational integration (at the closed-form guess) uses at
/// least this tolerance: the guess misses by ≈ 1e-3–1e-1 rad (normalised), so its Newton
/// step needs the residual and the Jacobian only to a few digits; 1e-4 takes about half
/// the steps of `JACOBIAN_TOL` (step ∝ tol^{1/5}).
const COLD_FIRST_TOL: f64 = 1e-4;

/// Solves the normalised problem by shooting. `T` (s) only scales the acceptance test of the
/// angular-velocity residual, which `boundary_tol` states in rad/s.
///
/// First Newton's method from the closed-form guess ([`initial_guess`]), as the warm start
/// does ([`solve_warm`]) but with the first variational integration at `COLD_FIRST_TOL`;
/// near the closed form the problem is close to linear, so one or two Newton steps reach the
/// polishing. If that fails (a guess outside Newton's basin), the globalised solve:
///
/// Stage 1: Levenberg–Marquardt (MINPACK) on residuals integrated to `COARSE_TOL`, with
/// variational Jacobians integrated to `JACOBIAN_TOL`. Stage 2: chord-Newton polishing
/// `x ← x − J⁻¹ r(x)` with residuals integrated to the requested `rtol`, `atol`, reusing
/// LM's last Jacobian, until the boundary tolerance is met; the last of these integrations
/// is the stored trajectory.
pub(crate) fn solve(
    p: &Problem,
    duration: f64,
    opts: &Options,
    steps: &mut Steps,
) -> Result<Solved, Error> {
    let x0 = initial_guess(p);
    let spent = match newton_from(p, duration, opts, &x0, true, steps) {
        Ok(s) => return Ok(s),
        Err((_, spent)) => spent,
    };
    let mut s = solve_lm(p, duration, opts, &x0, steps)?;
    s.stats.residual_evaluations += spent.residual_evaluations;
    s.stats.jacobian_evaluations += spent.jacobian_evaluations;
    add_stats(&mut s.stats.steps, spent.steps);
    Ok(s)
}

/// The globalised solve from `x0`: Levenberg–Marquardt, then the polishing ([`solve`]).
fn solve_lm(
    p: &Problem,
    duration: f64,
    opts: &Options,
    x0: &Vector6<f64>,
    steps: &mut Steps,
) -> Result<Solved, Error> {
    let (rk, coarse, rk_jac) = tolerances(opts);
    let kind = opts.integrator;
    let mut lm = Lm::new(p, kind, coarse, rk_jac);
    lm.set_params(x0);
    let patience = (opts.max_residual_evaluations / 7).max(1);
    let solver = LevenbergMarquardt::new()
        .with_ftol(1e-10)
        .with_xtol(1e-10)
        .with_gtol(0.0)
        .with_patience(patience);
    let (lm, _report) = solver.minimize(lm);
    let mut stats = ShootingStats {
        residual_evaluations: lm.nfev,
        jacobian_evaluations: lm.njev.get(),
        steps: lm.steps.get(),
        final_steps: 0,
        nodes: 0,
    };
    let Some((_, x)) = lm.best else {
        return Err(match lm.failure {
            Some(e) => Error::Integration(e),
            None => not_converged(opts, &stats, f64::INFINITY),
        });
    };
    let jac = match lm.jac.get() {
        Some(j) => j,
        None => lm
            .jacobian_at(&x)
            .ok_or(not_converged(opts, &stats, f64::INFINITY))?,
    };
    stats.jacobian_evaluations = lm.njev.get();
    stats.steps = lm.steps.get();
    polish(
        p,
        duration,
        opts,
        x,
        Some(jac),
        &rk,
        &mut stats,
        f64::INFINITY,
        steps,
    )
}

/// Shooting from a warm start `x0 = (W(0), C)` (normalised), without the
/// Levenberg–Marquardt stage: Newton steps on the variational integrations (at
/// `JACOBIAN_TOL`, which give the residual with the Jacobian) while the residual is above
/// `WARM_NEWTON_ABOVE`, each having to halve it, at most `MAX_WARM_NEWTON` — the last,
/// from below `WARM_REFRESH_ABOVE`, without integrating at its end; then stage 2, the
/// chord-Newton polishing at the final tolerances with the last Jacobian. From the
/// previous plan's unknowns at the replan time (a residual of ≈ 1e-9, the stored path's
/// accuracy) that is one variational and two final integrations. Anything out of reach
/// fails fast and the caller falls back to [`solve`]. On failure, the error with the work
/// done.
pub(crate) fn solve_warm(
    p: &Problem,
    duration: f64,
    opts: &Options,
    x0: &Vector6<f64>,
    steps: &mut Steps,
) -> Result<Solved, (Error, ShootingStats)> {
    newton_from(p, duration, opts, x0, false, steps)
}

/// The cold start's polishing gets a fresh Jacobian only where a chord step with the one it
/// has would not meet the boundary tolerance at once: a chord step from a residual `r`
/// leaves `≈ r (2 K ρ + JACOBIAN_TOL)`, with `ρ` the residual (normalised) where the
/// Jacobian was integrated and `K` the problem's quadratic coefficient (measured
/// `r₁ ≈ K r₀²`: 0.02 on the moving-paddle example, 2.4e-5 from 3.5e-2; 0.05 taken), so the
/// refresh is for `r > COLD_CHORD_TARGET / (0.1 ρ + JACOBIAN_TOL)`, with the target half
/// the default 1e-11 boundary tolerance. (The warm start keeps `WARM_CHORD_BELOW`: its
/// Jacobian is from where it started.)
const COLD_CHORD_TARGET: f64 = 5e-12;

/// [`solve_warm`]'s iteration; for a `cold` start (from the closed-form guess) with its
/// first variational integration at `COLD_FIRST_TOL` (at least; the later ones at
/// `JACOBIAN_TOL`) and the polishing's Jacobian refreshed by `COLD_CHORD_TARGET`.
fn newton_from(
    p: &Problem,
    duration: f64,
    opts: &Options,
    x0: &Vector6<f64>,
    cold: bool,
    steps: &mut Steps,
) -> Result<Solved, (Error, ShootingStats)> {
    let first_tol = if cold { COLD_FIRST_TOL } else { JACOBIAN_TOL };
    let (rk, _, rk_jac) = tolerances(opts);
    let rk_first = rk45::Options {
        rtol: rk.rtol.max(first_tol),
        atol: rk.atol.max(first_tol),
        ..rk
    };
    let mut stats = ShootingStats::default();
    let lm = Lm::new(p, opts.integrator, rk, rk_jac);
    let lm_first = Lm::new(p, opts.integrator, rk, rk_first);
    let work = |stats: &mut ShootingStats| {
        stats.jacobian_evaluations = lm.njev.get() + lm_first.njev.get();
        let mut s = lm.steps.get();
        add_stats(&mut s, lm_first.steps.get());
        stats.steps = s;
    };
    let fail = |stats: &mut ShootingStats, res: f64| {
        work(stats);
        (not_converged(opts, stats, res), *stats)
    };
    let mut x = *x0;
    let Some((mut jac, mut r)) = lm_first.jacobian_and_residual_at(&x) else {
        return Err(fail(&mut stats, f64::INFINITY));
    };
    let size = |r: &Vector6<f64>| r.fixed_rows::<3>(0).norm().max(r.fixed_rows::<3>(3).amax());
    let mut newton = 0;
    // The residual where the current Jacobian was integrated.
    let mut at_jacobian;
    loop {
        let now = size(&r);
        at_jacobian = now;
        if now <= WARM_NEWTON_ABOVE {
            break;
        }
        let Some(dx) = jac.lu().solve(&r) else {
            return Err(fail(&mut stats, now));
        };
        x -= dx;
        if now <= WARM_REFRESH_ABOVE {
            // One step from here leaves ≈ C·now² for the chord iterations, which contract
            // it by ≈ |Δx| per step: no new Jacobian is worth its integration.
            break;
        }
        if newton == MAX_WARM_NEWTON {
            return Err(fail(&mut stats, now));
        }
        newton += 1;
        match lm.jacobian_and_residual_at(&x) {
            Some((j, rn)) if size(&rn) <= 0.5 * now => (jac, r) = (j, rn),
            _ => return Err(fail(&mut stats, now)),
        }
    }
    work(&mut stats);
    let refresh_above = if cold {
        COLD_CHORD_TARGET / (0.1 * at_jacobian + JACOBIAN_TOL)
    } else {
        WARM_CHORD_BELOW
    };
    polish(
        p,
        duration,
        opts,
        x,
        Some(jac),
        &rk,
        &mut stats,
        refresh_above,
        steps,
    )
    .map_err(|e| (e, stats))
}

/// Stage 2: chord-Newton iterations from `x` with the Jacobian `jac` (integrated at `x`
/// when it is needed and not given), residuals at the final tolerances `rk`, each
/// iteration halving the residual, at most `MAX_POLISH`; then the resampled path. The
/// integrations' dense output goes to `steps` (capped at its limit).
#[allow(clippy::too_many_arguments)]
fn polish(
    p: &Problem,
    duration: f64,
    opts: &Options,
    mut x: Vector6<f64>,
    jac: Option<Matrix6<f64>>,
    rk: &rk45::Options,
    stats: &mut ShootingStats,
    refresh_above: f64,
    steps: &mut Steps,
) -> Result<Solved, Error> {
    let kind = opts.integrator;
    let tol_rot = opts.boundary_tol;
    let tol_om = opts.boundary_tol * duration;
    let mut lu = jac.map(|j| j.lu());
    let mut prev = f64::INFINITY;
    let mut refreshed = false;
    for _ in 0..MAX_POLISH {
        steps.len = 0;
        let sys = system(kind, &x);
        let y0 = initial_state::<STATE>(p, &x.fixed_rows::<3>(0).into_owned());
        // Counted before the integration: one that fails (a wild warm start) is work too.
        stats.residual_evaluations += 1;
        let (y, s) = integrate(&sys, y0, rk, |seg| steps.push(seg))?;
        add_stats(&mut stats.steps, s);
        stats.final_steps = s.accepted_steps;
        let r = residual(p, &y);
        let res_rot = r.fixed_rows::<3>(0).norm();
        let res_om = r.fixed_rows::<3>(3).amax();
        if res_rot <= tol_rot && res_om <= tol_om {
            let mut path = ChebyshevPath::new();
            // The dense output is accurate to about rtol; resample to a decade above it.
            resample(steps, 10.0 * rk.rtol, opts.max_nodes, &mut path)?;
            stats.nodes = path.len();
            return Ok(Solved {
                path,
                first_integral: x.fixed_rows::<3>(3).into_owned(),
                stats: *stats,
            });
        }
        let now = res_rot.max(res_om / duration);
        if now.is_nan() || now > 0.5 * prev {
            return Err(not_converged(opts, stats, now));
        }
        prev = now;
        // The warm start's Jacobian is from where it started; far from the solution a fresh
        // one saves chord iterations (`WARM_CHORD_BELOW`), once.
        if now > refresh_above && !refreshed {
            refreshed = true;
            lu = None;
        }
        if lu.is_none() {
            let (_, _, rk_jac) = tolerances(opts);
            let lm = Lm::new(p, kind, *rk, rk_jac);
            let j = lm.jacobian_at(&x);
            stats.jacobian_evaluations += 1;
            add_stats(&mut stats.steps, lm.steps.get());
            lu = Some(j.ok_or(not_converged(opts, stats, now))?.lu());
        }
        let Some(dx) = lu.as_ref().and_then(|lu| lu.solve(&r)) else {
            return Err(not_converged(opts, stats, now));
        };
        x -= dx;
    }
    Err(not_converged(opts, stats, prev))
}

/// Relative error of the variational Jacobian against central differences of the residual
/// (both integrated to 1e-13), for the unit tests.
#[cfg(test)]
pub(crate) fn variational_fd_check(p: &Problem, kind: ShootingIntegrator) -> f64 {
    let rk = rk45::Options::with_tolerances(1e-13, 1e-13);
    let lm = Lm::new(p, kind, rk, rk);
    let x0 = initial_guess(p);
    let jac = lm.jacobian_at(&x0).unwrap();
    let res = |x: &Vector6<f64>| {
        let sys = system(kind, x);
        let y0 = initial_state::<STATE>(p, &x.fixed_rows::<3>(0).into_owned());
        residual(p, &integrate(&sys, y0, &rk, |_| Ok(())).unwrap().0)
    };
    let mut worst: f64 = 0.0;
    let h = 1e-5;
    for col in 0..6 {
        let mut e = Vector6::zeros();
        e[col] = h;
        let fd = (res(&(x0 + e)) - res(&(x0 - e))) / (2.0 * h);
        worst = worst.max((fd - jac.column(col)).amax() / jac.amax());
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem() -> Problem {
        Problem {
            q_a: UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0),
            q_b: UnitQuaternion::from_euler_angles(-0.5, 0.4, 2.0),
            om_a: Vector3::new(0.4, -0.9, 0.3),
            om_b: Vector3::new(-0.2, 0.5, 1.1),
        }
    }

    #[test]
    fn variational_jacobian_matches_central_differences() {
        // Central differences with h = 1e-5 on a residual integrated to 1e-13: truncation
        // ~h² |r'''| ≈ 1e-9, noise ~1e-13/h = 1e-8, relative to the largest entry.
        for kind in [ShootingIntegrator::LieGroup, ShootingIntegrator::Quaternion] {
            let worst = variational_fd_check(&problem(), kind);
            assert!(worst < 1e-7, "{kind:?}: relative Jacobian error {worst:e}");
        }
    }

    #[test]
    fn guess_is_the_geodesic_for_zero_rates() {
        let mut p = problem();
        p.om_a = Vector3::zeros();
        p.om_b = Vector3::zeros();
        let xi = log_q(&(p.q_a.inverse() * p.q_b));
        let x = initial_guess(&p);
        let expect = Vector6::new(
            6.0 * xi.x,
            6.0 * xi.y,
            6.0 * xi.z,
            -12.0 * xi.x,
            -12.0 * xi.y,
            -12.0 * xi.z,
        );
        assert!((x - expect).amax() < 1e-14);
    }
}
