//! The ball as a camera sees it: the state and spin of a table-tennis ball estimated from
//! a track of timestamped positions — through table bounces, with a spin prior, a robust
//! loss and gating — predicted forward with its covariance, updated at camera rate by an
//! extended Kalman filter, and the flight and bounce parameters identified from a set of
//! recorded flights.
//!
//! A layer above `ball-dynamics` (the model, eqs. (1a)-(3) and the table bounce of
//! parameters.md), beside `aero-solve`: that crate's track fit flies free flight only, with
//! the spin given; this layer flies the hybrid flight (free flight and bounces) with the
//! sensitivities of the state *and spin* at the track's first measurement (and, for
//! identification, of the model's parameters), [`fit()`]. Its acceleration Jacobians are
//! `aero-solve`'s `variational` ones with a smoothed spin-axis factor
//! ([`model::spin_factor_gradient`]; a test checks them against `aero-solve`'s).
//!
//! # Measured (tests/estimation.rs, benches/estimation.rs, the MPI report example)
//!
//! Spin error within its covariance (mean χ² of 200 tracks in [2.31, 3.69] with
//! `b_d = 0`; with parameters.md's `b_d` the median, the mean being pulled to 6 by a tail
//! from the spin-axis factor's drag switch); the weak spin axis along the flight named;
//! bounce instants within a frame at 200 Hz; 100 points with spin in about the time of
//! today's 31-point fit without spin.
//!
//! - [`fit()`]: state and spin (or a known spin) at the first measurement, the bounces
//!   located where the fitted flight meets the table, the rejected measurements, the
//!   covariance, and the spin directions left to the prior ([`Fit::weak_spin_axes`]).
//! - [`predict()`]: the fit flown to a time or a plane, with `P(t) = S P Sᵀ`.
//! - [`Incremental`]: the EKF (one measurement at a time).
//! - [`identify()`] and [`cross_validate`]: `a_d`, `a_l` (and `b_d`, `b_l`), `e_t`, `μ` and
//!   the table's height from many tracks, each track's state and spin nuisance unknowns.
//!
//! Frames: the track's own, with z up; the table top is the plane `z = h`
//! ([`Table`]), the whole plane unless a footprint is given. Units SI.
//!
//! Fixed-size types throughout; [`fit()`], [`predict()`] and [`Incremental::update`]
//! allocate nothing; every loop is bounded; every input is validated into a typed
//! [`Error`].
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod error;
pub mod fit;
pub mod flight;
pub mod identify;
pub mod incremental;
pub mod model;
pub mod predict;
pub mod track;

pub use error::Error;
pub use fit::{DEFAULT_SPIN_SIGMA, Fit, FitOptions, Spin, SpinPrior, WeakAxis, detect_bounce, fit};
pub use flight::{Bounce, Bounces, MAX_BOUNCES};
pub use identify::{Identification, IdentifyOptions, cross_validate, identify};
pub use incremental::{Incremental, Update};
pub use model::{Dynamics, Model, NP, PARAMETER_NAMES, Table};
pub use predict::{MAX_HORIZON, Prediction, Until, estimate_at, predict, predict_state};
pub use track::{IndexSet, MAX_TRACK_LEN, Observation, validate_track};
