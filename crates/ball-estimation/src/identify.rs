//! Identification of the flight and bounce parameters from recorded tracks.
//!
//! Unknowns: the model quantities of [`PARAMETER_NAMES`] that are set free (by default
//! `a_d`, `a_l`, `e_t`, `μ` and the table's height; `b_d`, `b_l` on request, where the
//! spins vary), and per track its state and spin at its first measurement (nuisance,
//! under the spin prior). The cost is the sum of the tracks' robust costs
//! ([`crate::fit()`]); it is minimised by variable projection: at each outer step every
//! track is fitted at the current parameters (warm-started), the parameters' Gauss–Newton
//! matrix is reduced by the Schur complement over each track's 9 unknowns
//!
//! ```text
//! H̃ = Σ_i (H_θθ − H_θx H_xx⁻¹ H_xθ)_i,   g̃ = Σ_i (g_θ − H_θx H_xx⁻¹ g_x)_i
//! ```
//!
//! (from one flight per track with the 16-column sensitivity), and a damped step
//! `−(H̃ + λ diag H̃)⁻¹ g̃` is taken if it lowers the cost. The parameters' covariance is
//! `H̃⁻¹ s²` with `s² = χ² / (3 n − 9 m − k)` (n measurements, m tracks, k free
//! parameters): the camera's noise is estimated from the residuals, not assumed.
//!
//! # The intervals
//!
//! That covariance assumes what the noise estimate does: independent residuals of one
//! variance, and a model that flies every track exactly. Recorded flights break both —
//! a track's residuals are correlated along it (the model's misfit is smooth in time),
//! and each ball and launch departs from the model in its own way — so the data hold
//! fewer independent pieces of information than their 3 n numbers, and that covariance
//! is too narrow (on the MPI flights the two cross-validation halves' a_l differed by
//! ≈ 9 of its σ). So a second covariance treats each track as one independent unit: the
//! cluster-robust (sandwich) estimate over tracks,
//!
//! ```text
//! C_rob = m / (m − k) · H̃⁻¹ (Σ_i g̃_i g̃_iᵀ) H̃⁻¹,   g̃_i = g_θ,i − H_θx,i H_xx,i⁻¹ g_x,i
//! ```
//!
//! (each track's score for the parameters with its own unknowns eliminated, at the
//! optimum; `m / (m − k)` the usual small-sample factor), which is right whatever the
//! correlation within a track and whatever the tracks' own departures, as long as the
//! tracks are independent and there are many more of them than free parameters. The
//! reported [`Identification::sigma`] is the larger of the two per parameter
//! ([`INTERVALS`]); both are kept ([`Identification::sigma_model`],
//! [`Identification::sigma_robust`]).
//! [`cross_validate`] identifies on the even- and on the odd-numbered tracks apart, so
//! that each track can be predicted with parameters it did not inform.

use nalgebra::{SMatrix, SVector};

use crate::error::Error;
use crate::fit::{Fit, FitOptions, Spin, fit_impl, objective};
use crate::model::{DIM_K, Model, NK, NP, NX, PARAMETER_NAMES};
use crate::track::{MAX_TRACK_LEN, Observation};

/// What [`Identification::sigma`] is (the CLI's output says it in these words).
pub const INTERVALS: &str = "the larger of the model-based sigma (residual noise scale) and the cluster-robust (sandwich over tracks) sigma, per parameter";

/// Restarts of the outer iteration at most (see [`identify`]'s body).
const MAX_RESTARTS: usize = 5;

/// Most tracks one identification takes.
pub const MAX_TRACKS: usize = 10_000;

/// Settings of [`identify`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Each track's fit (noise σ, spin prior, loss, gate, integrator).
    pub fit: FitOptions,
    /// Which of [`PARAMETER_NAMES`] are estimated (the others keep the model's values).
    pub free: [bool; NP],
    /// Outer iterations at most (default 20).
    pub max_iterations: usize,
}

impl IdentifyOptions {
    /// `a_d`, `a_l`, `e_t`, `μ` and the table height free; `b_d`, `b_l` fixed.
    pub fn new(fit: FitOptions) -> Self {
        Self {
            fit,
            free: [true, false, true, false, true, true, true],
            max_iterations: 20,
        }
    }
}

/// One track's result at the identified parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackResult {
    /// Its fit.
    pub fit: Fit,
    /// RMS position residual of its accepted measurements, m.
    pub rms: f64,
}

/// The identified parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The model with the identified values.
    pub model: Model,
    /// 1σ of each of [`PARAMETER_NAMES`] (0 where fixed): the larger of
    /// [`Self::sigma_model`] and [`Self::sigma_robust`] (module docs, "The intervals").
    pub sigma: SVector<f64, NP>,
    /// The model-based 1σ, `√(H̃⁻¹ s²)` (independent residuals of one variance).
    pub sigma_model: SVector<f64, NP>,
    /// The cluster-robust 1σ over tracks (0 where fixed; equal to the model's with fewer
    /// tracks than free parameters + 1, where it is not defined).
    pub sigma_robust: SVector<f64, NP>,
    /// Which were free.
    pub free: [bool; NP],
    /// The camera noise σ estimated from the residuals, m.
    pub noise_sigma: f64,
    /// Per track, in the input order.
    pub tracks: Vec<TrackResult>,
    /// Outer iterations made.
    pub iterations: usize,
    /// The final total robust cost.
    pub cost: f64,
}

impl Identification {
    /// `(name, value, sigma)` of every free parameter.
    pub fn free_parameters(&self) -> impl Iterator<Item = (&'static str, f64, f64)> + '_ {
        let theta = self.model.parameter_vector();
        (0..NP)
            .filter(|&k| self.free[k])
            .map(move |k| (PARAMETER_NAMES[k], theta[k], self.sigma[k]))
    }
}

struct Outer {
    fits: Vec<Fit>,
    cost: f64,
    chi2: f64,
    used: usize,
    h: SMatrix<f64, NP, NP>,
    g: SVector<f64, NP>,
    /// Each track's reduced score `g̃_i` (module docs).
    scores: Vec<SVector<f64, NP>>,
}

fn evaluate(
    model: &Model,
    tracks: &[&[Observation]],
    opts: &IdentifyOptions,
    previous: Option<&[Fit]>,
    cold_too: bool,
) -> Result<Outer, Error> {
    let spin_free = matches!(opts.fit.spin, Spin::Estimate(_));
    let mut out = Outer {
        fits: Vec::with_capacity(tracks.len()),
        cost: 0.0,
        chi2: 0.0,
        used: 0,
        h: SMatrix::zeros(),
        g: SVector::zeros(),
        scores: Vec::with_capacity(tracks.len()),
    };
    let mut norms = [0.0; MAX_TRACK_LEN];
    let mut times = [0.0; MAX_TRACK_LEN];
    for (i, track) in tracks.iter().enumerate() {
        let mut fo = opts.fit;
        fo.initial_guess = previous.map(|p| p[i].x);
        let in_track = |e| Error::InTrack {
            index: i,
            error: Box::new(e),
        };
        let mut f = fit_impl(model, track, &fo, true).map_err(in_track)?;
        if cold_too && fo.initial_guess.is_some() {
            // The warm fit may sit on the far side of a bounce's sliding/rolling switch
            // that an earlier parameter set put it on; the fit from the data's own starts
            // (crate::fit, "Starting point") is the other candidate, the lower wins.
            fo.initial_guess = None;
            if let Ok(c) = fit_impl(model, track, &fo, true)
                && objective(&c, &opts.fit) < objective(&f, &opts.fit)
            {
                f = c;
            }
        }
        for (t, o) in times.iter_mut().zip(track.iter()) {
            *t = o.t;
        }
        let n = crate::fit::normal_equations::<NK, DIM_K>(
            model,
            track,
            &times[..track.len()],
            &f.x,
            &opts.fit,
            &f.rejected,
            &mut norms,
        )
        .map_err(|e| Error::InTrack {
            index: i,
            error: Box::new(e),
        })?;
        let mut hxx: SMatrix<f64, NX, NX> = n.h.fixed_view::<NX, NX>(0, 0).into_owned();
        let mut hxt: SMatrix<f64, NX, NP> = n.h.fixed_view::<NX, NP>(0, NX).into_owned();
        let mut gx: SVector<f64, NX> = n.g.fixed_rows::<NX>(0).into_owned();
        if !spin_free {
            for r in 6..9 {
                for c in 0..NX {
                    hxx[(r, c)] = 0.0;
                    hxx[(c, r)] = 0.0;
                }
                hxx[(r, r)] = 1.0;
                for c in 0..NP {
                    hxt[(r, c)] = 0.0;
                }
                gx[r] = 0.0;
            }
        }
        let Some(chol) = hxx.cholesky() else {
            return Err(Error::InTrack {
                index: i,
                error: Box::new(Error::Underdetermined {
                    reason: "the track does not fix its state",
                }),
            });
        };
        let a = chol.solve(&hxt); // H_xx⁻¹ H_xθ
        let b = chol.solve(&gx);
        out.h += n.h.fixed_view::<NP, NP>(NX, NX) - hxt.transpose() * a;
        let score = n.g.fixed_rows::<NP>(NX) - hxt.transpose() * b;
        out.g += score;
        out.scores.push(score);
        // A rejected measurement costs the gate's square: the outer cost is a truncated
        // quadratic, so that a step cannot lower it merely by rejecting more.
        out.cost += n.cost + f.rejected.len() as f64 * opts.fit.gate_k.min(1e3).powi(2);
        out.chi2 += n.chi2;
        out.used += f.used;
        out.fits.push(f);
    }
    Ok(out)
}

/// Identifies the free parameters of `model` from `tracks` (module docs).
///
/// # Errors
/// No tracks or more than [`MAX_TRACKS`] ([`Error::InvalidInput`]); a track's bad input
/// or failed fit ([`Error::InTrack`], naming the track); too few measurements for the
/// unknowns ([`Error::Underdetermined`]); [`Error::NotConverged`].
pub fn identify(
    model: &Model,
    tracks: &[&[Observation]],
    opts: &IdentifyOptions,
) -> Result<Identification, Error> {
    model.validate()?;
    opts.fit.validate()?;
    if tracks.is_empty() || tracks.len() > MAX_TRACKS {
        return Err(Error::InvalidInput {
            name: "number of tracks",
            value: tracks.len() as f64,
            reason: "must be in 1..=10000",
        });
    }
    if opts.max_iterations == 0 || opts.max_iterations > 200 {
        return Err(Error::InvalidInput {
            name: "max_iterations",
            value: opts.max_iterations as f64,
            reason: "must be in 1..=200",
        });
    }
    let k = opts.free.iter().filter(|&&f| f).count();
    let mut current = *model;
    if opts.free[6]
        && let Some(h) = table_height_from_data(tracks, model.params.r)
    {
        // Started from the data: a table height centimetres off puts every bounce in the
        // wrong place, where the outer iteration stalls in a local minimum.
        current.table.height = h;
    }
    let mut theta = current.parameter_vector();
    let mut cur = evaluate(&current, tracks, opts, None, false)?;
    let mut lambda: f64;
    let mut iterations = 0;
    let mask = |h: &SMatrix<f64, NP, NP>, g: &SVector<f64, NP>| {
        let (mut h, mut g) = (*h, *g);
        for i in 0..NP {
            if !opts.free[i] {
                for j in 0..NP {
                    h[(i, j)] = 0.0;
                    h[(j, i)] = 0.0;
                }
                h[(i, i)] = 1.0;
                g[i] = 0.0;
            }
        }
        (h, g)
    };
    // Each track's fit is warm-started from its previous one; a track can then stay in
    // the local minimum it found at the first, poor parameters. So, at convergence, every
    // track is fitted again from its own starts as well (the lower of the two fits kept
    // per track), and the iteration goes on, its damping reset, if that lowered the cost
    // (at most MAX_RESTARTS times).
    let mut attempts = 0;
    for _restart in 0..MAX_RESTARTS {
        lambda = 1e-3;
        while iterations < opts.max_iterations && attempts < 4 * opts.max_iterations {
            attempts += 1;
            let (h, g) = mask(&cur.h, &cur.g);
            let mut hd = h;
            for i in 0..NP {
                hd[(i, i)] += lambda * h[(i, i)].max(1e-12);
            }
            let Some(chol) = hd.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = -chol.solve(&g);
            let mut trial = theta + step;
            trial[0] = trial[0].max(0.0);
            trial[1] = trial[1].max(0.0);
            trial[4] = trial[4].clamp(0.0, 1.0);
            trial[5] = trial[5].max(0.0);
            let tm = current.with_parameter_vector(&trial);
            let res = evaluate(&tm, tracks, opts, Some(&cur.fits), false);
            let next = match res {
                Ok(n) if n.cost <= cur.cost => n,
                _ => {
                    lambda *= 4.0;
                    if lambda > 1e8 {
                        break;
                    }
                    continue;
                }
            };
            iterations += 1;
            let gain = cur.cost - next.cost;
            theta = trial;
            current = tm;
            cur = next;
            lambda = (lambda / 4.0).max(1e-9);
            if gain <= 1e-9 * cur.cost || step.dot(&(h * step)) < 1e-9 {
                break;
            }
        }

        match evaluate(&current, tracks, opts, Some(&cur.fits), true) {
            Ok(cold) if cold.cost < cur.cost - 1e-6 * cur.cost.abs() => cur = cold,
            _ => break,
        }
    }
    let dof = 3 * cur.used as isize - 9 * tracks.len() as isize - k as isize;
    if dof <= 0 {
        return Err(Error::Underdetermined {
            reason: "fewer measurements than unknowns (3 per measurement; 9 per track and the free parameters)",
        });
    }
    let s2 = cur.chi2 / dof as f64;
    let (h, _) = mask(&cur.h, &cur.g);
    let Some(cov) = h.cholesky().map(|c| c.inverse()) else {
        return Err(Error::Underdetermined {
            reason: "the tracks do not fix the free parameters",
        });
    };
    let mut sigma_model = SVector::<f64, NP>::zeros();
    for i in 0..NP {
        if opts.free[i] {
            sigma_model[i] = (cov[(i, i)] * s2).max(0.0).sqrt();
        }
    }
    let m = tracks.len();
    let mut sigma_robust = sigma_model;
    if m > k {
        let mut meat = SMatrix::<f64, NP, NP>::zeros();
        for g in &cur.scores {
            let (_, g) = mask(&SMatrix::zeros(), g);
            meat += g * g.transpose();
        }
        let c = cov * meat * cov * (m as f64 / (m - k) as f64);
        for i in 0..NP {
            if opts.free[i] {
                sigma_robust[i] = c[(i, i)].max(0.0).sqrt();
            }
        }
    }
    let sigma = sigma_model.sup(&sigma_robust);
    let tracks_out = cur
        .fits
        .iter()
        .map(|f| TrackResult {
            fit: *f,
            rms: f.position_rms,
        })
        .collect();
    Ok(Identification {
        model: current,
        sigma,
        sigma_model,
        sigma_robust,
        free: opts.free,
        noise_sigma: opts.fit.position_sigma * s2.sqrt(),
        tracks: tracks_out,
        iterations,
        cost: cur.cost,
    })
}

/// A first table height from the data: the median over the tracks of the lowest sample at
/// the first detected bounce ([`crate::detect_bounce`]), less the ball's radius (biased
/// up by at most half a frame's fall, millimetres at camera rates).
pub fn table_height_from_data(tracks: &[&[Observation]], r: f64) -> Option<f64> {
    let mut lows: Vec<f64> = tracks
        .iter()
        .filter_map(|t| crate::fit::detect_bounce(t).map(|k| t[k].position.z))
        .collect();
    if lows.is_empty() {
        return None;
    }
    lows.sort_by(f64::total_cmp);
    Some(lows[(lows.len() - 1) / 2] - r)
}

/// Two identifications: on the even-numbered tracks (`[0]`) and on the odd-numbered ones
/// (`[1]`); predict track `i` with `[1 - i % 2]`.
pub fn cross_validate(
    model: &Model,
    tracks: &[&[Observation]],
    opts: &IdentifyOptions,
) -> Result<[Identification; 2], Error> {
    if tracks.len() < 2 {
        return Err(Error::InvalidInput {
            name: "number of tracks",
            value: tracks.len() as f64,
            reason: "cross-validation needs at least 2",
        });
    }
    let even: Vec<&[Observation]> = tracks.iter().step_by(2).copied().collect();
    let odd: Vec<&[Observation]> = tracks.iter().skip(1).step_by(2).copied().collect();
    Ok([identify(model, &even, opts)?, identify(model, &odd, opts)?])
}
