//! The track fit: state and spin at the first measurement, through table bounces, with a
//! Gaussian spin prior, a Huber loss and k·σ gating.
//!
//! # The problem
//!
//! ```text
//! min over x = (p, v, ω)(t_0) of  Σ_i ρ(‖p̃(t_i; x) − p_i‖ / σ_p)  +  ‖(ω − ω̄) / σ_ω‖²
//! ```
//!
//! with `p̃` the hybrid flight (free flight, table bounces located where the flight meets
//! the table), `ρ` Huber's loss on the whitened 3-vector's norm (`ρ(u) = u²` for
//! `u ≤ k_H`, `2 k_H u − k_H²` beyond; `k_H` = 3, so that a clean track, whose norms
//! are χ₃-distributed with 95 % below 2.8, is fitted by plain least squares), and the
//! spin prior `N(ω̄, σ_ω² I)`. Measurements whose whitened norm exceeds the gate
//! (`k_G` = 5: χ²₃ > 25, probability 1.5e-5 for a clean one) at the converged point are
//! rejected and the fit is repeated without them (at most [`MAX_GATE_ROUNDS`] times).
//!
//! Levenberg–Marquardt (our own 9-dimensional loop rather than MINPACK's: the Huber
//! weights change with the point and the spin can be fixed by masking its columns) with
//! the variational Jacobian of the hybrid flight. The covariance is the inverse of the
//! (weighted) Gauss–Newton matrix at the optimum, prior included: where the data cannot
//! fix a spin direction (the component along the velocity, whose lift `ω × v` vanishes)
//! the posterior σ stays at the prior's, and [`Fit::weak_spin_axes`] names it.
//!
//! # Starting point
//!
//! The first bounce is located in the data (the first sample where the vertical motion
//! turns from falling to rising at ≥ 0.5 m/s on both sides), and a polynomial with the
//! known gravity is fitted through the samples before it; the iteration starts from its
//! value and slope at `t_0` and the prior's mean spin, so that the flight meets the
//! table at about the observed instant and no restart across the bounce model's
//! sliding/rolling switch is needed.

use nalgebra::{SMatrix, SVector, Vector3};
use rk45::Options;

use crate::error::Error;
use crate::flight::{Bounces, End, fly, identity_start};
use crate::model::{DIM_X, Model, NX};
use crate::track::{IndexSet, MAX_TRACK_LEN, Observation, validate_track};

/// Default σ of the spin prior, rad/s: 150 rad/s (24 rev/s) covers the launcher and
/// rally spins the planner is asked about (its own limit is 1000 rad/s); a smaller
/// prior, where the spin is known to be small, is the caller's to give.
pub const DEFAULT_SPIN_SIGMA: f64 = 150.0;
/// Fewest measurements for a spin estimate.
pub const MIN_SPIN_POINTS: usize = 8;
/// Shortest span for a spin estimate, s.
pub const MIN_SPIN_SPAN: f64 = 0.05;
/// Huber threshold on the whitened residual norm.
pub const HUBER_K: f64 = 3.0;
/// Gate on the whitened residual norm.
pub const GATE_K: f64 = 5.0;
/// Gating rounds at most.
pub const MAX_GATE_ROUNDS: usize = 8;

/// A Gaussian prior on the spin, `N(mean, sigma² I)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinPrior {
    /// Mean, rad/s.
    pub mean: Vector3<f64>,
    /// Standard deviation per component, rad/s (> 0).
    pub sigma: f64,
}

impl Default for SpinPrior {
    /// Mean 0, σ [`DEFAULT_SPIN_SIGMA`].
    fn default() -> Self {
        Self {
            mean: Vector3::zeros(),
            sigma: DEFAULT_SPIN_SIGMA,
        }
    }
}

/// Whether the spin is estimated or known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spin {
    /// Estimated with the state, under a prior.
    Estimate(SpinPrior),
    /// Known (rad/s; its covariance is zero).
    Known(Vector3<f64>),
}

/// Settings of [`fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// σ of each position component's measurement noise, m (> 0).
    pub position_sigma: f64,
    /// The spin.
    pub spin: Spin,
    /// Huber threshold (e.g. [`HUBER_K`]); default `f64::INFINITY`, plain least squares
    /// with gating: on the recorded flights Huber's reweighting took 3-10 times the
    /// iterations for the same rejections.
    pub huber_k: f64,
    /// Gate ([`GATE_K`]); `f64::INFINITY` disables gating.
    pub gate_k: f64,
    /// Iteration cap per gating round (flights with sensitivities). Default 100.
    pub max_iterations: usize,
    /// The flights' integrator: rtol 1e-8, atol 1e-10 (positions good to ≈ 1e-8 m over a
    /// second, five orders below a camera's noise).
    pub integrator: Options,
    /// A start `(p, v, ω)` at the first measurement's time instead of the polynomial one
    /// (a previous fit's; tried first, the polynomial start if it fails).
    pub initial_guess: Option<SVector<f64, 9>>,
}

impl FitOptions {
    /// Options with a position noise σ (m) and the spin mode; the rest as documented.
    pub fn new(position_sigma: f64, spin: Spin) -> Self {
        Self {
            position_sigma,
            spin,
            huber_k: f64::INFINITY,
            gate_k: GATE_K,
            max_iterations: 100,
            integrator: Options {
                rtol: 1e-8,
                atol: 1e-10,
                max_steps: 20_000,
                ..Options::default()
            },
            initial_guess: None,
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidInput {
                    name,
                    value,
                    reason: "must be finite and > 0",
                })
            }
        };
        pos("position_sigma", self.position_sigma)?;
        match self.spin {
            Spin::Estimate(p) => {
                pos("spin_prior.sigma", p.sigma)?;
                check3("spin_prior.mean", &p.mean)?;
            }
            Spin::Known(w) => check3("spin", &w)?,
        }
        for (name, v) in [("huber_k", self.huber_k), ("gate_k", self.gate_k)] {
            if v.is_nan() || v <= 0.0 {
                return Err(Error::InvalidInput {
                    name,
                    value: v,
                    reason: "must be > 0 (infinity disables it)",
                });
            }
        }
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return Err(Error::InvalidInput {
                name: "max_iterations",
                value: self.max_iterations as f64,
                reason: "must be in 1..=1000",
            });
        }
        if let Some(x) = &self.initial_guess
            && let Some(&value) = x.iter().find(|c| !c.is_finite())
        {
            return Err(Error::NonFinite {
                quantity: "initial_guess",
                index: 0,
                value,
            });
        }
        self.integrator.validate()?;
        Ok(())
    }
}

pub(crate) fn check3(quantity: &'static str, v: &Vector3<f64>) -> Result<(), Error> {
    match v.iter().find(|c| !c.is_finite()) {
        Some(&value) => Err(Error::NonFinite {
            quantity,
            index: 0,
            value,
        }),
        None => Ok(()),
    }
}

/// A spin direction the data leave to the prior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeakAxis {
    /// Unit vector (world/track frame).
    pub axis: Vector3<f64>,
    /// Posterior σ along it, rad/s (≥ half the prior's).
    pub sigma: f64,
}

/// The result of [`fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The epoch: the first measurement's time, s.
    pub t0: f64,
    /// The last measurement's time, s.
    pub t_last: f64,
    /// The state `(p, v, ω)` at `t0` (m, m/s, rad/s).
    pub x: SVector<f64, 9>,
    /// Its covariance (9×9; zero in the spin rows and columns for a known spin).
    pub covariance: SMatrix<f64, 9, 9>,
    /// Spin directions whose posterior σ is at least half the prior's (at most 3; `len`
    /// entries valid): the component of ω along the flight is the usual one.
    pub weak_spin_axes: [Option<WeakAxis>; 3],
    /// Measurements rejected by the gate.
    pub rejected: IndexSet,
    /// The fitted flight's table bounces within the track.
    pub bounces: Bounces,
    /// RMS of the accepted measurements' position residuals, m.
    pub position_rms: f64,
    /// Σ of the accepted whitened squared residuals (no prior).
    pub chi_squared: f64,
    /// Accepted measurements.
    pub used: usize,
    /// Flights with sensitivities made.
    pub iterations: usize,
    /// Whether the spin was estimated.
    pub spin_estimated: bool,
}

impl Fit {
    /// The spin's 1σ per component, rad/s.
    pub fn spin_sigma(&self) -> Vector3<f64> {
        Vector3::new(
            self.covariance[(6, 6)].sqrt(),
            self.covariance[(7, 7)].sqrt(),
            self.covariance[(8, 8)].sqrt(),
        )
    }
}

/// The first post-bounce sample in the data, if any (module docs).
pub fn detect_bounce(track: &[Observation]) -> Option<usize> {
    let n = track.len();
    if n < 3 {
        return None;
    }
    let slope = |a: usize, b: usize| {
        (track[b].position.z - track[a].position.z) / (track[b].t - track[a].t)
    };
    for k in 1..n - 1 {
        let (a, b) = (k.saturating_sub(2), (k + 2).min(n - 1));
        let (zk, zl, zr) = (
            track[k].position.z,
            track[k - 1].position.z,
            track[k + 1].position.z,
        );
        if zk <= zl && zk < zr && slope(a, k) < -0.5 && slope(k, b) > 0.5 {
            // The sample at the minimum may lie on either side of the touchdown.
            return Some(k);
        }
    }
    None
}

/// A start `(p, v)` at `track[0].t`: least squares of `p(τ) = c₀ + c₁ τ (+ c₂ τ²)` per
/// horizontal axis and `c₀ + c₁ τ − g τ²/2` vertically through `track[..end]`.
fn polynomial_start(track: &[Observation], g: f64) -> Result<SVector<f64, 6>, Error> {
    let t0 = track[0].t;
    let span = track[track.len() - 1].t - t0;
    let quad = track.len() >= 6 && span >= 0.1;
    let mut x = SVector::<f64, 6>::zeros();
    if track.len() == 1 {
        x.fixed_rows_mut::<3>(0).copy_from(&track[0].position);
        return Ok(x);
    }
    for axis in 0..3 {
        let use_quad = quad && axis < 2;
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut b = Vector3::<f64>::zeros();
        for o in track {
            let tau = o.t - t0;
            let basis = Vector3::new(1.0, tau, if use_quad { tau * tau } else { 0.0 });
            let y = o.position[axis] + if axis == 2 { 0.5 * g * tau * tau } else { 0.0 };
            a += basis * basis.transpose();
            b += basis * y;
        }
        if !use_quad {
            a[(2, 2)] = 1.0;
        }
        let Some(c) = a.cholesky().map(|ch| ch.solve(&b)) else {
            return Err(Error::Underdetermined {
                reason: "measurement times too close to start a fit",
            });
        };
        x[axis] = c[0];
        x[3 + axis] = c[1];
    }
    Ok(x)
}

/// The fit's normal equations at one point.
pub(crate) struct Normal<const K: usize> {
    pub(crate) cost: f64,
    pub(crate) chi2: f64,
    pub(crate) ss: f64,
    pub(crate) h: SMatrix<f64, K, K>,
    pub(crate) g: SVector<f64, K>,
    pub(crate) bounces: Bounces,
}

/// Flies `x` over the track and accumulates the robust normal equations; the whitened
/// residual norms go to `norms`. Measurements in `rejected` are left out.
#[allow(clippy::too_many_arguments)]
pub(crate) fn normal_equations<const K: usize, const N: usize>(
    model: &Model,
    track: &[Observation],
    times: &[f64],
    x: &SVector<f64, 9>,
    opts: &FitOptions,
    rejected: &IndexSet,
    norms: &mut [f64; MAX_TRACK_LEN],
) -> Result<Normal<K>, Error>
where
    crate::model::Sensitivity<K>: rk45::OdeSystem<N>,
{
    let sigma = opts.position_sigma;
    let mut n = Normal::<K> {
        cost: 0.0,
        chi2: 0.0,
        ss: 0.0,
        h: SMatrix::zeros(),
        g: SVector::zeros(),
        bounces: Bounces::default(),
    };
    let t_end = times[times.len() - 1];
    let flown = fly::<K, N>(
        model,
        times[0],
        identity_start::<K>(x),
        times,
        End {
            t_end,
            plane_x: None,
        },
        &opts.integrator,
        |i, pt| {
            let d = pt.z.fixed_rows::<3>(0) - track[i].position;
            let r = d / sigma;
            let u = r.norm();
            norms[i] = u;
            if rejected.contains(i) {
                return;
            }
            let k = opts.huber_k;
            let (rho, w) = if u <= k {
                (u * u, 1.0)
            } else {
                (2.0 * k * u - k * k, k / u)
            };
            let j = pt.s.fixed_rows::<3>(0) / sigma;
            n.cost += rho;
            n.chi2 += u * u;
            n.ss += d.norm_squared();
            n.h += j.transpose() * j * w;
            n.g += j.transpose() * r * w;
        },
    )?;
    n.bounces = flown.bounces;
    if let Spin::Estimate(prior) = opts.spin {
        let dw = (x.fixed_rows::<3>(6) - prior.mean) / prior.sigma;
        n.cost += dw.norm_squared();
        for i in 0..3 {
            n.h[(6 + i, 6 + i)] += 1.0 / (prior.sigma * prior.sigma);
            n.g[6 + i] += dw[i] / prior.sigma;
        }
    }
    if !n.cost.is_finite() {
        return Err(Error::NonFinite {
            quantity: "fit residual",
            index: 0,
            value: n.cost,
        });
    }
    Ok(n)
}

/// The 9×9 state block with the fixed spin masked (identity rows and columns).
fn masked(
    h: &SMatrix<f64, 9, 9>,
    g: &SVector<f64, 9>,
    spin_free: bool,
) -> (SMatrix<f64, 9, 9>, SVector<f64, 9>) {
    let (mut h, mut g) = (*h, *g);
    if !spin_free {
        for i in 6..9 {
            for j in 0..9 {
                h[(i, j)] = 0.0;
                h[(j, i)] = 0.0;
            }
            h[(i, i)] = 1.0;
            g[i] = 0.0;
        }
    }
    (h, g)
}

/// Checks the track against what is asked.
pub(crate) fn check_length(
    track: &[Observation],
    spin_free: bool,
    used: usize,
) -> Result<(), Error> {
    let span = track[track.len() - 1].t - track[0].t;
    let (what, min_points, min_span) = if spin_free {
        ("the spin (with the state)", MIN_SPIN_POINTS, MIN_SPIN_SPAN)
    } else {
        ("the state (position and velocity)", 2, 0.0)
    };
    if used < min_points || span < min_span || (span <= 0.0 && min_points > 1) {
        return Err(Error::TooShort {
            what,
            points: used,
            span,
            min_points,
            min_span,
        });
    }
    Ok(())
}

/// Fits the state and (if asked) the spin at the first measurement to a track through
/// its table bounces (module docs). No heap allocation.
///
/// # Errors
/// Bad input ([`Error::EmptyTrack`], [`Error::TooLong`], [`Error::Unsorted`],
/// [`Error::Duplicate`], [`Error::NonFinite`], [`Error::TooShort`] — at least
/// [`MIN_SPIN_POINTS`] measurements over [`MIN_SPIN_SPAN`] for the spin, 2 for the state —,
/// [`Error::InvalidInput`], [`Error::Ball`]); [`Error::NotConverged`]; a flight's failure.
pub fn fit(model: &Model, track: &[Observation], opts: &FitOptions) -> Result<Fit, Error> {
    fit_impl(model, track, opts, false)
}

pub(crate) fn fit_impl(
    model: &Model,
    track: &[Observation],
    opts: &FitOptions,
    accept_unconverged: bool,
) -> Result<Fit, Error> {
    model.validate()?;
    opts.validate()?;
    validate_track(track)?;
    let spin_free = matches!(opts.spin, Spin::Estimate(_));
    check_length(track, spin_free, track.len())?;
    let mut times = [0.0; MAX_TRACK_LEN];
    for (t, o) in times.iter_mut().zip(track) {
        *t = o.t;
    }
    let times = &times[..track.len()];
    let start = |x6: SVector<f64, 6>| {
        let mut x = SVector::<f64, 9>::zeros();
        x.fixed_rows_mut::<6>(0).copy_from(&x6);
        let w = match opts.spin {
            Spin::Estimate(p) => p.mean,
            Spin::Known(w) => w,
        };
        x.fixed_rows_mut::<3>(6).copy_from(&w);
        x
    };
    if let Some(mut x0) = opts.initial_guess {
        if let Spin::Known(w) = opts.spin {
            x0.fixed_rows_mut::<3>(6).copy_from(&w);
        }
        if let Ok(f) = fit_from_inner(model, track, times, opts, x0, accept_unconverged) {
            return Ok(f);
        }
    }
    let pre = detect_bounce(track).unwrap_or(track.len());
    let x6 = if pre >= 2 {
        polynomial_start(&track[..pre], model.params.g)?
    } else {
        polynomial_start(track, model.params.g)?
    };
    fit_from_inner(model, track, times, opts, start(x6), accept_unconverged)
}

/// The iteration from `x0`; with `accept_unconverged`, the best point at the iteration cap is
/// returned (identification's inner fits, which the outer iteration refines again).
pub(crate) fn fit_from_inner(
    model: &Model,
    track: &[Observation],
    times: &[f64],
    opts: &FitOptions,
    x0: SVector<f64, 9>,
    accept_unconverged: bool,
) -> Result<Fit, Error> {
    let spin_free = matches!(opts.spin, Spin::Estimate(_));
    let mut norms = [0.0; MAX_TRACK_LEN];
    let mut rejected = IndexSet::new();
    let mut x = x0;
    let mut iterations = 0;
    for round in 0..=MAX_GATE_ROUNDS {
        // The first round with Huber's loss (at most HUBER_K) whatever the options, so that
        // gross outliers do not drag the fit to where the gate cannot see them; the later
        // rounds, with the outliers gated, with the options' loss.
        let mut round_opts = *opts;
        if round == 0 {
            round_opts.huber_k = opts.huber_k.min(HUBER_K);
        }
        let opts = &round_opts;
        let mut n =
            normal_equations::<NX, DIM_X>(model, track, times, &x, opts, &rejected, &mut norms)?;
        let mut round_iterations = 1;
        let mut lambda = 1e-3;
        let mut converged = false;
        while round_iterations < opts.max_iterations {
            let (h, g) = masked(&n.h, &n.g, spin_free);
            let mut hd = h;
            for i in 0..9 {
                hd[(i, i)] += lambda * h[(i, i)].max(1e-12);
            }
            let Some(chol) = hd.cholesky() else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break;
                }
                continue;
            };
            let step = -chol.solve(&g);
            let trial = x + step;
            round_iterations += 1;
            match normal_equations::<NX, DIM_X>(
                model, track, times, &trial, opts, &rejected, &mut norms,
            ) {
                Ok(nt) if nt.cost <= n.cost => {
                    let gain = n.cost - nt.cost;
                    x = trial;
                    n = nt;
                    lambda = (lambda / 5.0).max(1e-9);
                    // Converged when the step is a thousandth of a standard deviation
                    // (δᵀHδ < 1e-6) or the cost falls by less than 1e-4 (in χ² units:
                    // far below any statistical meaning, above the flights' noise).
                    let small_step = step.dot(&(h * step)) < 1e-6;
                    if gain <= 1e-4 || small_step {
                        converged = true;
                        break;
                    }
                }
                _ => {
                    lambda *= 5.0;
                    if lambda > 1e10 {
                        // No descent left at the flights' accuracy: a minimum.
                        converged = true;
                        break;
                    }
                }
            }
        }
        iterations += round_iterations;
        if !converged && !accept_unconverged {
            let used = track.len() - rejected.len();
            return Err(Error::NotConverged {
                iterations,
                rms: (n.chi2 / (3 * used.max(1)) as f64).sqrt(),
            });
        }
        // Gate at the converged point; refit if it rejected something new. The norms
        // hold the last evaluated point's; re-evaluate at x to have them at the optimum.
        let n =
            normal_equations::<NX, DIM_X>(model, track, times, &x, opts, &rejected, &mut norms)?;
        let gate = opts.gate_k * robust_scale(&norms[..track.len()], &rejected);
        let mut changed = false;
        for i in 0..track.len() {
            if !rejected.contains(i) && norms[i] > gate {
                rejected.insert(i);
                changed = true;
            }
        }
        let used = track.len() - rejected.len();
        if !changed || round == MAX_GATE_ROUNDS {
            check_length(track, spin_free, used)?;
            return finish(track, opts, x, &n, rejected, iterations, spin_free);
        }
        check_length(track, spin_free, used)?;
    }
    unreachable!("the gating loop returns in its last round")
}

/// The residuals' scale in units of σ: 1, or more where the model does not fit the data
/// to the stated noise (a recording whose flight departs from the model everywhere). The
/// median whitened norm of the accepted measurements over the median of the χ₃
/// distribution (1.538), never below 1; a gate at `k_G` times it rejects outliers
/// against the fit's own spread, not most of a track. Selection by counting in a fixed
/// histogram of 0.01-wide bins up to 100 (no sort, no allocation).
fn robust_scale(norms: &[f64], rejected: &IndexSet) -> f64 {
    const BINS: usize = 10_000;
    let mut counts = [0u16; 1 + BINS];
    let mut total = 0usize;
    for (i, &u) in norms.iter().enumerate() {
        if !rejected.contains(i) {
            let b = ((u / 0.01) as usize).min(BINS);
            counts[b] += 1;
            total += 1;
        }
    }
    let mut seen = 0usize;
    for (b, &c) in counts.iter().enumerate() {
        seen += c as usize;
        if 2 * seen >= total {
            let median = (b as f64 + 0.5) * 0.01;
            return (median / 1.538).max(1.0);
        }
    }
    1.0
}

fn finish(
    track: &[Observation],
    opts: &FitOptions,
    x: SVector<f64, 9>,
    n: &Normal<NX>,
    rejected: IndexSet,
    iterations: usize,
    spin_free: bool,
) -> Result<Fit, Error> {
    let (h, _) = masked(&n.h, &n.g, spin_free);
    let Some(mut cov) = h.cholesky().map(|c| c.inverse()) else {
        return Err(Error::Underdetermined {
            reason: "the measurements do not fix the state (Gauss-Newton matrix singular)",
        });
    };
    if !spin_free {
        for i in 6..9 {
            for j in 0..9 {
                cov[(i, j)] = 0.0;
                cov[(j, i)] = 0.0;
            }
        }
    }
    let mut weak = [None; 3];
    if let Spin::Estimate(prior) = opts.spin {
        let pw = cov.fixed_view::<3, 3>(6, 6).into_owned();
        let eig = nalgebra::SymmetricEigen::new(pw);
        let mut k = 0;
        for i in 0..3 {
            let s = eig.eigenvalues[i].max(0.0).sqrt();
            if s >= 0.5 * prior.sigma {
                weak[k] = Some(WeakAxis {
                    axis: eig.eigenvectors.column(i).into_owned(),
                    sigma: s,
                });
                k += 1;
            }
        }
    }
    let used = track.len() - rejected.len();
    Ok(Fit {
        t0: track[0].t,
        t_last: track[track.len() - 1].t,
        x,
        covariance: cov,
        weak_spin_axes: weak,
        rejected,
        bounces: n.bounces,
        position_rms: (n.ss / (3 * used) as f64).sqrt(),
        chi_squared: n.chi2,
        used,
        iterations,
        spin_estimated: spin_free,
    })
}
