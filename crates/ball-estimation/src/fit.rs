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
//! The first bounce is located in the data ([`detect_bounce`]: the first sample where the
//! vertical motion turns from falling to rising at ≥ 0.5 m/s, by robust slopes over 25 ms
//! on both sides), and a polynomial with the
//! known gravity is fitted through the samples before it; the iteration starts from its
//! value and slope at `t_0`, so that the flight meets the table at about the observed
//! instant. The spin is started twice where a bounce is seen in the spin's fit (the lower
//! objective wins): from the prior's mean, and from the spin that makes the bounce's
//! observed change of horizontal velocity on the rolling branch of the table model
//! (`rolling_spin_start`). One start is not enough: on the sliding branch the bounce's
//! velocity change does not depend on the size of the contact point's slip, so the cost
//! is flat along it and a fit started on the wrong side of the sliding/rolling switch
//! stays there with millimetres of misfit after the bounce (seen on synthetic tracks made
//! with the true parameters: 5 of 24 fits from the prior's mean at 1-5 mm RMS on exact
//! data, all 24 at ≤ 7e-6 m from the better of the two starts).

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

/// Window on each side of a candidate bounce sample for [`detect_bounce`]'s slopes, s.
pub const BOUNCE_WINDOW: f64 = 0.025;
/// Most samples on each side that [`detect_bounce`]'s slopes take (the nearest ones).
const BOUNCE_WINDOW_SAMPLES: usize = 8;

/// The sample at the first table bounce seen in the data, if any (module docs): the first
/// sample `k` lower than its neighbours whose vertical motion falls at more than 0.5 m/s
/// before it and rises at more than 0.5 m/s after it, each slope the Theil–Sen median of
/// the pairwise slopes of the samples within [`BOUNCE_WINDOW`] on that side (at most 8,
/// the nearest; at least 2 whatever the rate), `k` itself left out. Why these choices: slopes over a fixed
/// time rather than a fixed number of frames keep the test's noise independent of the
/// camera rate (over 25 ms at 2 mm the median slope's error is ≈ 0.1-0.3 m/s from 100 Hz
/// to 1 kHz, the bounce reverses ≈ 2 m/s, the apex's gravity gives ≤ 0.25 m/s), and the
/// median of pairwise slopes ignores an outlier among the samples (a displaced sample
/// looks like a bounce to neighbour comparisons but leaves the motion on both sides as
/// it is). The sample may lie on either side of the touchdown.
pub fn detect_bounce(track: &[Observation]) -> Option<usize> {
    let n = track.len();
    if n < 5 {
        return None;
    }
    // Theil–Sen slope of z over the samples `idx` (allocation-free, at most 28 pairs).
    let slope = |lo: usize, hi: usize| -> Option<f64> {
        let m = hi - lo;
        if m < 2 {
            return None;
        }
        let mut s = [0.0f64; BOUNCE_WINDOW_SAMPLES * (BOUNCE_WINDOW_SAMPLES - 1) / 2];
        let mut c = 0;
        for i in lo..hi {
            for j in i + 1..hi {
                let dt = track[j].t - track[i].t;
                s[c] = (track[j].position.z - track[i].position.z) / dt;
                c += 1;
            }
        }
        let s = &mut s[..c];
        s.sort_unstable_by(f64::total_cmp);
        Some(if c % 2 == 1 {
            s[c / 2]
        } else {
            0.5 * (s[c / 2 - 1] + s[c / 2])
        })
    };
    for k in 1..n - 1 {
        let (zk, zl, zr) = (
            track[k].position.z,
            track[k - 1].position.z,
            track[k + 1].position.z,
        );
        if !(zk <= zl && zk < zr) {
            continue;
        }
        let tk = track[k].t;
        let mut lo = k;
        while lo > 0
            && k - lo < BOUNCE_WINDOW_SAMPLES
            && (k - lo < 2 || tk - track[lo - 1].t <= BOUNCE_WINDOW)
        {
            lo -= 1;
        }
        let mut hi = k + 1;
        while hi < n
            && hi - k <= BOUNCE_WINDOW_SAMPLES
            && (hi - k <= 2 || track[hi].t - tk <= BOUNCE_WINDOW)
        {
            hi += 1;
        }
        if let (Some(before), Some(after)) = (slope(lo, k), slope(k + 1, hi))
            && before < -0.5
            && after > 0.5
        {
            return Some(k);
        }
    }
    None
}

/// A start `(p, v)` at `track[0].t`: least squares of `p(τ) = c₀ + c₁ τ (+ c₂ τ²)` per
/// horizontal axis and `c₀ + c₁ τ − g τ²/2` vertically through `track[..end]`.
/// Also returns whether [`trim_outliers`] left no sample out.
fn polynomial_start(track: &[Observation], g: f64) -> Result<(SVector<f64, 6>, bool), Error> {
    let t0 = track[0].t;
    let span = track[track.len() - 1].t - t0;
    let quad = track.len() >= 6 && span >= 0.1;
    let mut x = SVector::<f64, 6>::zeros();
    if track.len() == 1 {
        x.fixed_rows_mut::<3>(0).copy_from(&track[0].position);
        return Ok((x, true));
    }
    let mut buf = [Observation::new(0.0, Vector3::zeros()); MAX_TRACK_LEN];
    let trimmed = trim_outliers(track, g, t0, quad, &mut buf);
    let used = match trimmed {
        Some(m) => &buf[..m],
        None => track,
    };
    let Some(c) = poly_coeffs(used, g, t0, quad) else {
        return Err(Error::Underdetermined {
            reason: "measurement times too close to start a fit",
        });
    };
    x.fixed_rows_mut::<3>(0).copy_from(&c[0]);
    x.fixed_rows_mut::<3>(3).copy_from(&c[1]);
    Ok((x, trimmed.is_none()))
}

/// Least squares of `p(τ) = c₀ + c₁ τ (+ c₂ τ² if `quad`)` per horizontal axis and
/// `c₀ + c₁ τ − g τ²/2` vertically through `track`, τ from `t_ref`: `[c₀, c₁, c₂]`
/// (`c₂.z = 0`; `None` where a system is singular).
fn poly_coeffs(track: &[Observation], g: f64, t_ref: f64, quad: bool) -> Option<[Vector3<f64>; 3]> {
    let mut out = [Vector3::zeros(); 3];
    for axis in 0..3 {
        let use_quad = quad && axis < 2;
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut b = Vector3::<f64>::zeros();
        for o in track {
            let tau = o.t - t_ref;
            let basis = Vector3::new(1.0, tau, if use_quad { tau * tau } else { 0.0 });
            let y = o.position[axis] + if axis == 2 { 0.5 * g * tau * tau } else { 0.0 };
            a += basis * basis.transpose();
            b += basis * y;
        }
        if !use_quad {
            a[(2, 2)] = 1.0;
        }
        let c = a.cholesky().map(|ch| ch.solve(&b))?;
        for (o, ci) in out.iter_mut().zip(c.iter()) {
            o[axis] = *ci;
        }
    }
    Some(out)
}

/// Outliers of the start's polynomial ([`poly_coeffs`]): the samples whose residual norm
/// exceeds 5 times the median norm (and 1 mm). A clean track's norms are ≈ χ₃-distributed
/// about the polynomial, 5 medians ≈ 7.7 σ, which no clean sample reaches; a sample
/// centimetres off (a mis-detection) would drag the start, and with it the branch of a
/// bounce the fit converges on, away. Writes the other samples to `buf` and returns their
/// number where some were left out (at least 3 kept), `None` otherwise (the track is used
/// as it is, bit for bit).
fn trim_outliers(
    track: &[Observation],
    g: f64,
    t_ref: f64,
    quad: bool,
    buf: &mut [Observation; MAX_TRACK_LEN],
) -> Option<usize> {
    let c = poly_coeffs(track, g, t_ref, quad)?;
    let mut norms = [0.0f64; MAX_TRACK_LEN];
    for (u, o) in norms.iter_mut().zip(track) {
        let tau = o.t - t_ref;
        let mut p = c[0] + c[1] * tau + c[2] * (tau * tau);
        p.z -= 0.5 * g * tau * tau;
        *u = (o.position - p).norm();
    }
    let n = track.len();
    let mut sorted = norms;
    let sorted = &mut sorted[..n];
    sorted.sort_unstable_by(f64::total_cmp);
    let gate = (5.0 * sorted[n / 2]).max(1e-3);
    let mut m = 0;
    for (o, &u) in track.iter().zip(&norms[..n]) {
        if u <= gate {
            buf[m] = *o;
            m += 1;
        }
    }
    (m < n && m >= 3).then_some(m)
}

/// [`poly_coeffs`] with the horizontal parabolas, outliers left out ([`trim_outliers`]);
/// `None` with fewer than 3 samples or a singular system. Returns `(c₀, c₁, c₂)` with
/// `c₂.z = −g/2`.
fn parabola(
    track: &[Observation],
    g: f64,
    t_ref: f64,
) -> Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
    if track.len() < 3 {
        return None;
    }
    let mut buf = [Observation::new(0.0, Vector3::zeros()); MAX_TRACK_LEN];
    let used = match trim_outliers(track, g, t_ref, true, &mut buf) {
        Some(m) => &buf[..m],
        None => track,
    };
    let [c0, c1, mut c2] = poly_coeffs(used, g, t_ref, true)?;
    c2.z = -0.5 * g;
    Some((c0, c1, c2))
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
        if let Ok(f) = fit_from_inner(model, track, times, opts, x0, true, accept_unconverged) {
            return Ok(f);
        }
    }
    let detected = detect_bounce(track);
    let pre = detected.unwrap_or(track.len());
    let (x6, clean) = if pre >= 2 {
        polynomial_start(&track[..pre], model.params.g)?
    } else {
        polynomial_start(track, model.params.g)?
    };
    // The Huber first round guards against gross outliers; where no bounce was seen and
    // the starting polynomial through the whole track found none (trim_outliers: nothing
    // beyond 5 median residuals), there is none to guard against, and the fit starts
    // with the options' loss (the gate still applies).
    let robust_first = !(clean && detected.is_none());
    let x0 = start(x6);
    // Through a bounce, the spin is started both from the bounce seen in the data and from
    // the prior's mean (module docs, "Starting point"); the lower objective wins.
    let rolling = match (opts.spin, detected) {
        (Spin::Estimate(prior), Some(k)) => rolling_spin_start(model, track, k, prior, &x0),
        _ => None,
    };
    let Some(x_rolling) = rolling else {
        return fit_from_inner(
            model,
            track,
            times,
            opts,
            x0,
            robust_first,
            accept_unconverged,
        );
    };
    let first = fit_from_inner(
        model,
        track,
        times,
        opts,
        x_rolling,
        true,
        accept_unconverged,
    );
    let second = fit_from_inner(model, track, times, opts, x0, true, accept_unconverged);
    match (first, second) {
        (Ok(a), Ok(b)) => Ok(if objective(&b, opts) < objective(&a, opts) {
            b
        } else {
            a
        }),
        (Ok(a), Err(_)) => Ok(a),
        (Err(_), b) => b,
    }
}

/// The fit's objective as [`fit`] minimises it at the end (least squares on the accepted
/// measurements, the spin prior), each rejected measurement counted at the gate's square
/// (so that rejecting more never makes a fit look better).
pub(crate) fn objective(f: &Fit, opts: &FitOptions) -> f64 {
    let prior = match opts.spin {
        Spin::Estimate(p) => ((f.x.fixed_rows::<3>(6) - p.mean) / p.sigma).norm_squared(),
        Spin::Known(_) => 0.0,
    };
    f.chi_squared + prior + f.rejected.len() as f64 * opts.gate_k.min(1e3).powi(2)
}

/// A start through the first bounce seen in the data (`k`, [`detect_bounce`]): parabolas
/// through the samples before `k` and after it meet at the touchdown `τ_b` (their vertical
/// parts share `−g τ²/2`, so `τ_b` is the root of a linear equation); their velocities
/// there, `v⁻` and `v⁺`, give the bounce's horizontal change `Δv = v⁺ − v⁻`, which the
/// table model writes `Δv = −α v_s` (parameters.md, "Table bounce"). The start takes the
/// rolling value `α = 2/5` (the smallest slip `v_s` consistent with `Δv`: at the
/// sliding/rolling switch or inside the rolling branch) and the spin that makes that slip,
/// `ω_x = (v_sy − v⁻_y) / r`, `ω_y = (v⁻_x − v_sx) / r` (`v_s = (v_x − r ω_y, v_y + r ω_x)`),
/// `ω_z` the prior's. Why: on the sliding branch the bounce's `Δv` does not depend on the
/// slip's size, so a fit started from no spin on a track that rolled off the table sits on
/// a plateau of the cost with millimetres of misfit after the bounce (seen on synthetic
/// tracks: 1-5 mm RMS from the prior's start, 1e-6 m from this one). `None` where the data
/// do not show both sides (fewer than 3 samples on either) or the result is not finite;
/// the spin is kept within 3 prior σ of the prior's mean.
fn rolling_spin_start(
    model: &Model,
    track: &[Observation],
    k: usize,
    prior: SpinPrior,
    x0: &SVector<f64, 9>,
) -> Option<SVector<f64, 9>> {
    let g = model.params.g;
    let t_ref = track[0].t;
    let (a0, a1, a2) = parabola(&track[..k], g, t_ref)?;
    let (b0, b1, b2) = parabola(&track[k + 1..], g, t_ref)?;
    let denom = a1.z - b1.z;
    if denom.abs() < 1e-9 {
        return None;
    }
    let tau = (b0.z - a0.z) / denom;
    let v_before = a1 + a2 * (2.0 * tau);
    let v_after = b1 + b2 * (2.0 * tau);
    if !(v_before.z < 0.0 && v_after.z > 0.0) {
        return None;
    }
    let r = model.params.r;
    let vs = -(v_after - v_before).xy() / ball_dynamics::bounce::ROLLING_ALPHA;
    let mut w = Vector3::new(
        (vs.y - v_before.y) / r,
        (v_before.x - vs.x) / r,
        prior.mean.z,
    );
    let d = w - prior.mean;
    let cap = 3.0 * prior.sigma;
    if d.norm() > cap {
        w = prior.mean + d * (cap / d.norm());
    }
    if !w.iter().all(|c| c.is_finite()) {
        return None;
    }
    let mut x = *x0;
    x.fixed_rows_mut::<3>(6).copy_from(&w);
    Some(x)
}

/// The iteration from `x0`, its first round with Huber's loss if `robust_first`; with
/// `accept_unconverged`, the best point at the iteration cap is returned
/// (identification's inner fits, which the outer iteration refines again).
pub(crate) fn fit_from_inner(
    model: &Model,
    track: &[Observation],
    times: &[f64],
    opts: &FitOptions,
    x0: SVector<f64, 9>,
    robust_first: bool,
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
        if round == 0 && robust_first {
            round_opts.huber_k = opts.huber_k.min(HUBER_K);
        }
        // Whether this round minimises the options' own loss: only such a round may end
        // the fit (a track without outliers is otherwise left at its Huber estimate, which
        // down-weights the ≈ 3 % of clean measurements beyond HUBER_K: an M-estimate, not
        // the least squares the options ask for, its covariance not the one reported).
        let final_loss = round_opts.huber_k == opts.huber_k;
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
        if (!changed && final_loss) || round == MAX_GATE_ROUNDS {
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
