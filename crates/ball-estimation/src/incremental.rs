//! The estimator at camera rate: an extended Kalman filter on the full hybrid model.
//!
//! State `(p, v, ω)` (9), measurement the position. Between measurements the state is
//! flown with its 9×9 sensitivity `S` (through bounces, with saltation) and
//! `P ← S P Sᵀ + Q`; the update is the Kalman gain with `H = [I₃ 0 0]`, the covariance
//! in Joseph form. An innovation whose Mahalanobis norm exceeds the gate is rejected (the
//! state is still flown to its time). With `Q = 0` and the filter started from a batch
//! fit of the first measurements, the filter is the recursive form of the batch
//! least-squares problem: it equals [`crate::fit()`] over all measurements up to the
//! linearisation error (tests/estimation.rs, `incremental_equals_batch`, checks that it
//! vanishes with the noise as one).
//!
//! A sliding window refitted at each measurement, warm-started from the previous fit
//! flown on, was measured beside it (benches/estimation.rs, docs/PERFORMANCE.md): one
//! refit is a full [`crate::fit()`], many times the filter's update; the filter is kept.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use rk45::Options;

use crate::error::Error;
use crate::fit::{FitOptions, GATE_K};
use crate::flight::{End, fly, identity_start};
use crate::model::{DIM_X, Model, NX};
use crate::track::Observation;

/// What an update did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Update {
    /// The measurement was used.
    Accepted,
    /// The gate rejected it (the state was flown to its time).
    Rejected,
}

/// The incremental estimator (no heap allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incremental {
    model: Model,
    sigma: f64,
    gate: f64,
    /// Process noise spectral density on the velocity, m²/s³ (0: the batch model).
    q: f64,
    integrator: Options,
    t: f64,
    x: SVector<f64, 9>,
    p: SMatrix<f64, 9, 9>,
    updates: usize,
    rejected: usize,
}

impl Incremental {
    /// A filter starting from `(t, x, P)`, with the fit options' noise, gate and
    /// integrator, and no process noise.
    pub fn new(
        model: &Model,
        t: f64,
        x: SVector<f64, 9>,
        p: SMatrix<f64, 9, 9>,
        opts: &FitOptions,
    ) -> Result<Self, Error> {
        model.validate()?;
        opts.validate()?;
        if !t.is_finite() || x.iter().chain(p.iter()).any(|c| !c.is_finite()) {
            return Err(Error::NonFinite {
                quantity: "filter start",
                index: 0,
                value: f64::NAN,
            });
        }
        Ok(Self {
            model: *model,
            sigma: opts.position_sigma,
            gate: if opts.gate_k.is_finite() {
                opts.gate_k
            } else {
                GATE_K * 1e6
            },
            q: 0.0,
            integrator: opts.integrator,
            t,
            x,
            p,
            updates: 0,
            rejected: 0,
        })
    }

    /// Sets the process noise density on the velocity (m²/s³, ≥ 0).
    pub fn with_process_noise(mut self, q: f64) -> Result<Self, Error> {
        if !(q.is_finite() && q >= 0.0) {
            return Err(Error::InvalidInput {
                name: "process_noise",
                value: q,
                reason: "must be finite and >= 0",
            });
        }
        self.q = q;
        Ok(self)
    }

    /// Adds one measurement (time after the filter's).
    pub fn update(&mut self, obs: &Observation) -> Result<Update, Error> {
        if !obs.t.is_finite() || obs.position.iter().any(|c| !c.is_finite()) {
            return Err(Error::NonFinite {
                quantity: "measurement",
                index: self.updates,
                value: f64::NAN,
            });
        }
        if obs.t <= self.t {
            return Err(Error::Unsorted {
                index: self.updates + 1,
                time: obs.t,
                previous: self.t,
            });
        }
        let flown = fly::<NX, DIM_X>(
            &self.model,
            self.t,
            identity_start::<NX>(&self.x),
            &[],
            End {
                t_end: obs.t,
                plane_x: None,
            },
            &self.integrator,
            |_, _| {},
        )?;
        let s = flown.end.s;
        let mut p = s * self.p * s.transpose();
        if self.q > 0.0 {
            // White acceleration noise: Q_vv = q dt, Q_pv = q dt²/2, Q_pp = q dt³/3.
            let dt = obs.t - self.t;
            for i in 0..3 {
                p[(i, i)] += self.q * dt.powi(3) / 3.0;
                p[(i, 3 + i)] += self.q * dt * dt / 2.0;
                p[(3 + i, i)] += self.q * dt * dt / 2.0;
                p[(3 + i, 3 + i)] += self.q * dt;
            }
        }
        let mut x = flown.end.z;
        self.t = obs.t;
        let nu: Vector3<f64> = obs.position - x.fixed_rows::<3>(0);
        let sm = p.fixed_view::<3, 3>(0, 0).into_owned()
            + Matrix3::identity() * (self.sigma * self.sigma);
        let Some(chol) = sm.cholesky() else {
            return Err(Error::Underdetermined {
                reason: "singular innovation covariance",
            });
        };
        let d2 = nu.dot(&chol.solve(&nu));
        if d2 > self.gate * self.gate {
            self.x = x;
            self.p = p;
            self.rejected += 1;
            return Ok(Update::Rejected);
        }
        let pht: SMatrix<f64, 9, 3> = p.fixed_columns::<3>(0).into_owned();
        let k = pht * chol.inverse();
        x += k * nu;
        let mut ikh = SMatrix::<f64, 9, 9>::identity();
        ikh.fixed_columns_mut::<3>(0).sub_assign(&k);
        let p = ikh * p * ikh.transpose() + k * k.transpose() * (self.sigma * self.sigma);
        self.x = x;
        self.p = (p + p.transpose()) * 0.5;
        self.updates += 1;
        Ok(Update::Accepted)
    }

    /// Time of the estimate, s.
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The estimate `(p, v, ω)`.
    pub fn state(&self) -> SVector<f64, 9> {
        self.x
    }
    /// Its covariance.
    pub fn covariance(&self) -> SMatrix<f64, 9, 9> {
        self.p
    }
    /// Measurements used and rejected so far.
    pub fn counts(&self) -> (usize, usize) {
        (self.updates, self.rejected)
    }
}

use core::ops::SubAssign;
