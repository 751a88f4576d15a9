//! The forward stage's estimate of the ball's state *and spin* from a track (a scenario's
//! `"spin": "estimate"`): `ball_estimation::estimate_at` — the fit of the track's positions
//! as one hybrid flight through its table bounces, under a Gaussian spin prior, flown to
//! the last measurement — instead of `aero-solve`'s free-flight fit with the spin given.
//!
//! The track's velocities, if any, are not used (the estimator fits positions). The table
//! is our frame's: its top the plane z = 0 over its footprint (`ball_dynamics::table`).

use ball_dynamics::{BallState, table};
use ball_estimation::{MAX_TRACK_LEN as ESTIMATOR_MAX_TRACK_LEN, Model, Observation, Spin, Table};
use nalgebra::Vector3;

use crate::Error;
use crate::timed::TimedBallState;

/// [`estimate_start`]'s result: the fitted state at the track's last measurement and the
/// estimate behind it.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatedStart {
    /// The state (spin included) at the last measurement, on the track's clock.
    pub fit: TimedBallState,
    /// The spin's estimate, its σ, the weak axes and the fit's diagnostics.
    pub estimate: BallEstimate,
}

pub use ball_estimation::SpinPrior;
pub use ball_estimation::fit::WeakAxis;
pub use ball_estimation::fit::{DEFAULT_SPIN_SIGMA, MIN_SPIN_POINTS, MIN_SPIN_SPAN};

/// What the estimate says of the spin (it is not known: the plan reports it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallEstimate {
    /// When the estimate holds (the last measurement's time), s.
    pub time: f64,
    /// The estimated spin, rad/s.
    pub spin: Vector3<f64>,
    /// Its 1σ per component, rad/s.
    pub spin_sigma: Vector3<f64>,
    /// The covariance of `(p, v, ω)` at `time` (9×9; m, m/s, rad/s).
    pub covariance: nalgebra::SMatrix<f64, 9, 9>,
    /// Spin directions the track leaves to the prior (unit vector, posterior σ in rad/s);
    /// `None` entries unused. The component along the flight is the usual one.
    pub weak_spin_axes: [Option<WeakAxis>; 3],
    /// Measurements the fit rejected as outliers.
    pub rejected: usize,
    /// Table bounces the fitted flight makes within the track.
    pub bounces: usize,
    /// RMS of the accepted measurements' position residuals, m.
    pub position_rms: f64,
}

/// The estimator's model in our frame: `params`, the table top z = 0 over its footprint.
pub fn model(params: &ball_dynamics::Parameters) -> Model {
    Model {
        table: Table {
            height: table::TOP_Z,
            footprint: Some([0.0, -table::WIDTH / 2.0, table::LENGTH, table::WIDTH / 2.0]),
        },
        ..Model::new(*params, table::TOP_Z)
    }
}

/// The ball's state at the track's last measurement, `(t, state)` with the estimated spin,
/// and what the estimate says of it. No heap allocation.
///
/// # Errors
/// A track the estimator cannot use (too short for the spin, unsorted, ...) as
/// [`Error::InvalidField`] on `ball.track`; a fit that fails otherwise as
/// [`Error::Estimation`].
pub fn estimate_start(
    params: &ball_dynamics::Parameters,
    points: &[aero_solve::Measurement],
    prior: SpinPrior,
    position_sigma: f64,
) -> Result<EstimatedStart, Error> {
    if points.is_empty() || points.len() > ESTIMATOR_MAX_TRACK_LEN {
        return Err(Error::InvalidField {
            field: "ball.track",
            reason: format!(
                "has {} points; the spin estimate takes 1 to {ESTIMATOR_MAX_TRACK_LEN}",
                points.len()
            ),
        });
    }
    let mut obs = [Observation::new(0.0, Vector3::zeros()); ESTIMATOR_MAX_TRACK_LEN];
    for (o, m) in obs.iter_mut().zip(points) {
        *o = Observation::new(m.time, m.position);
    }
    let track = &obs[..points.len()];
    let t_last = points[points.len() - 1].time;
    let lift = |e: ball_estimation::Error| {
        if e.is_bad_input() {
            Error::InvalidField {
                field: "ball.track",
                reason: e.to_string(),
            }
        } else {
            Error::Estimation(e)
        }
    };
    let (pred, fit) = ball_estimation::estimate_at(
        &model(params),
        track,
        Spin::Estimate(prior),
        position_sigma,
        t_last,
    )
    .map_err(lift)?;
    let state = BallState::new(pred.position(), pred.velocity(), pred.spin());
    let c = &pred.covariance;
    let weak = fit.weak_spin_axes;
    let estimate = BallEstimate {
        time: pred.t,
        spin: pred.spin(),
        spin_sigma: fit_sigma(c, 6),
        covariance: *c,
        weak_spin_axes: weak,
        rejected: fit.rejected.len(),
        bounces: fit.bounces.len(),
        position_rms: fit.position_rms,
    };
    Ok(EstimatedStart {
        fit: TimedBallState {
            time: pred.t,
            state,
        },
        estimate,
    })
}

/// The 1σ of the three components from `k` of a covariance.
fn fit_sigma(c: &nalgebra::SMatrix<f64, 9, 9>, k: usize) -> Vector3<f64> {
    Vector3::new(
        c[(k, k)].sqrt(),
        c[(k + 1, k + 1)].sqrt(),
        c[(k + 2, k + 2)].sqrt(),
    )
}
