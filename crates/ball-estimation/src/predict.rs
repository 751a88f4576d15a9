//! Prediction: a fitted state flown forward through bounces, with its covariance carried
//! by the variational equations (`P(t) = S P Sᵀ`, S the hybrid flight's 9×9
//! sensitivity, saltation at each bounce).

use nalgebra::{SMatrix, SVector, Vector3};
use rk45::Options;

use crate::error::Error;
use crate::fit::Fit;
use crate::flight::{Bounces, End, fly, identity_start};
use crate::model::{DIM_X, Model, NX};

/// Longest prediction after the track's last measurement, s (the planner's horizon).
pub const MAX_HORIZON: f64 = 3.0;

/// Where a prediction ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Until {
    /// An absolute time on the track's clock, s (not before the fit's epoch).
    Time(f64),
    /// The first crossing of the plane `x = X` (m), within [`MAX_HORIZON`] of the track.
    Plane(f64),
}

/// A predicted state with its uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Time, s.
    pub t: f64,
    /// `(p, v, ω)` (m, m/s, rad/s).
    pub x: SVector<f64, 9>,
    /// Covariance of `x`.
    pub covariance: SMatrix<f64, 9, 9>,
    /// Bounces between the fit's epoch and `t`.
    pub bounces: Bounces,
}

impl Prediction {
    /// Position, m.
    pub fn position(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(0).into_owned()
    }
    /// Velocity, m/s.
    pub fn velocity(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(3).into_owned()
    }
    /// Spin, rad/s.
    pub fn spin(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(6).into_owned()
    }
    /// 1σ of each position component, m.
    pub fn position_sigma(&self) -> Vector3<f64> {
        Vector3::new(
            self.covariance[(0, 0)].max(0.0).sqrt(),
            self.covariance[(1, 1)].max(0.0).sqrt(),
            self.covariance[(2, 2)].max(0.0).sqrt(),
        )
    }
}

/// Flies the state `x` (covariance `p`) at `t0` to `until`.
pub fn predict_state(
    model: &Model,
    t0: f64,
    x: &SVector<f64, 9>,
    p: &SMatrix<f64, 9, 9>,
    until: Until,
    integrator: &Options,
) -> Result<Prediction, Error> {
    model.validate()?;
    crate::fit::check3("state position", &x.fixed_rows::<3>(0).into_owned())?;
    crate::fit::check3("state velocity", &x.fixed_rows::<3>(3).into_owned())?;
    crate::fit::check3("state spin", &x.fixed_rows::<3>(6).into_owned())?;
    let end = match until {
        Until::Time(t) => {
            if !t.is_finite() || t < t0 || t > t0 + 10.0 * MAX_HORIZON {
                return Err(Error::InvalidInput {
                    name: "until",
                    value: t,
                    reason: "must be finite, not before the fit's epoch and within 30 s of it",
                });
            }
            End {
                t_end: t,
                plane_x: None,
            }
        }
        Until::Plane(c) => {
            if !c.is_finite() {
                return Err(Error::InvalidInput {
                    name: "plane",
                    value: c,
                    reason: "must be finite",
                });
            }
            End {
                t_end: t0 + MAX_HORIZON,
                plane_x: Some(c),
            }
        }
    };
    let flown = fly::<NX, DIM_X>(
        model,
        t0,
        identity_start::<NX>(x),
        &[],
        end,
        integrator,
        |_, _| {},
    )?;
    if let Until::Plane(c) = until
        && !flown.crossed
    {
        return Err(Error::NoCrossing {
            x: c,
            horizon: MAX_HORIZON,
        });
    }
    let s = flown.end.s;
    Ok(Prediction {
        t: flown.t,
        x: flown.end.z,
        covariance: s * p * s.transpose(),
        bounces: flown.bounces,
    })
}

/// The fit flown to `until` (a time not before the fit's epoch, or a plane within
/// [`MAX_HORIZON`] of the last measurement), with its covariance.
pub fn predict(
    model: &Model,
    fit: &Fit,
    until: Until,
    integrator: &Options,
) -> Result<Prediction, Error> {
    predict_state(model, fit.t0, &fit.x, &fit.covariance, until, integrator)
}

/// What the planner asks of a track: the state, spin and covariance at `t` (s, on the
/// track's clock, not before its first measurement; usually the last measurement's time
/// or the planning time), from a track in the planner's frame (table top `z = 0`, the
/// table's footprint as given) under `spin` (a prior to estimate it, or a known spin):
/// [`crate::fit()`] then [`predict()`]. No heap allocation.
///
/// # Errors
/// Those of [`crate::fit()`] and [`predict()`].
pub fn estimate_at(
    model: &Model,
    track: &[crate::track::Observation],
    spin: crate::fit::Spin,
    position_sigma: f64,
    t: f64,
) -> Result<(Prediction, Fit), Error> {
    let opts = crate::fit::FitOptions::new(position_sigma, spin);
    let f = crate::fit::fit(model, track, &opts)?;
    let p = predict(model, &f, Until::Time(t), &opts.integrator)?;
    Ok((p, f))
}
