//! The flight of a table-tennis ball: the full aerodynamic model of Serra et al. (2016),
//! Liu et al. (2012)'s simplified model in closed form, the table's geometry, and flight
//! propagation with events on the [`rk45`] integrator.
//!
//! # The full model, eqs. (1a)-(3) of the seed paper
//!
//! ```text
//! ṗ = v                                                     (1a)
//! v̇ = −g e₃ − k_d ‖v‖ v + k_l ω × v                          (1b)   (S(ω) v = ω × v)
//! k_d = ρ π r² (a_d + b_d f) / (2 m)                         (2a)
//! k_l = ρ 4 π r³ (a_l + b_l f) / m                           (2b)
//! f   = 1 / √(1 + (v_x² + v_y²) ω_z² / (v_x ω_y − v_y ω_x)²)  (3)
//! ```
//!
//! with the spin ω constant in flight. Eq. (3) is read as `../shared/reference/parameters.md`
//! says: the print repeats `v_x` in the numerator, which is `(v_x² + v_y²) ω_z²`; where its
//! denominator vanishes, `f = 1` if `ω_z = 0` and `f = 0` otherwise (the limit).
//!
//! # Liu et al. (2012), eq. (6)
//!
//! Each horizontal component decays as `v̇ = −c_d |v| v`, the vertical one falls freely,
//! which integrates in closed form ([`liu`]).
//!
//! # Frame and units
//!
//! SI units; the paper's world frame: table top `z = 0`, `x` along the table from our end
//! (`x = 0`) to the opponent's (`x = 2.74`), `y` across it (`0..1.525`), net at `x = 1.37`
//! ([`table`]). The ball state is its centre's position and velocity and its spin.
//!
//! This crate knows nothing of paddles or solvers.
//!
//! # Example
//!
//! The seed paper's Sec. 6.1 incoming ball, flown to the impact time 0.5 s; the paper
//! prints p_B^i = (−0.1394, 0.7892, 0.4820) m and v_B^- = (−2.4156, 0.1570, −2.9788) m/s.
//!
//! ```
//! use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
//! use nalgebra::Vector3;
//!
//! let ball = BallState::new(
//!     Vector3::new(1.2, 0.7, 0.9),    // m
//!     Vector3::new(-3.0, 0.2, 1.5),   // m/s
//!     Vector3::new(0.0, 150.0, 0.0),  // rad/s
//! );
//! let params = Parameters::serra2016();
//! let (at_impact, stats) = propagate(&params, &ball, 0.5, &FlightOptions::planning())?;
//! let printed_p = Vector3::new(-0.1394, 0.7892, 0.4820);
//! let printed_v = Vector3::new(-2.4156, 0.1570, -2.9788);
//! // The position to the print's rounding; the velocity to 2.7e-4 (v_z), inside the
//! // issue's 5e-4 (tests/paper_6_1.rs says why).
//! assert!((at_impact.position - printed_p).amax() < 5e-5);
//! assert!((at_impact.velocity - printed_v).amax() < 5e-4);
//! assert!(stats.accepted_steps < 100);
//! # Ok::<(), ball_dynamics::Error>(())
//! ```
#![deny(missing_docs)]

pub mod flight;
pub mod liu;
pub mod model;
pub mod params;
pub mod table;

pub use flight::{FlightEnd, FlightOptions, StopReason, Stops, fly, propagate};
pub use model::{BallState, FullModel, acceleration, spin_factor};
pub use params::Parameters;

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its physical range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's key (as in parameters.md).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range it must lie in.
        reason: &'static str,
    },
    /// An input is NaN or infinite.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// A flight time or interval is out of range.
    #[error("invalid time {name} = {value} s: {reason}")]
    InvalidTime {
        /// Which time.
        name: &'static str,
        /// The value given, in s.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Liu's closed form has no solution: the simplified drag stops the ball before the
    /// requested time (only possible backward in time, where speed grows without bound).
    #[error("Liu's model is singular: {reason}")]
    LiuSingular {
        /// What went out of range.
        reason: &'static str,
    },
    /// The integrator failed.
    #[error("flight integration failed: {0}")]
    Integration(#[from] rk45::Error),
}

/// Checks that every component of a vector is finite.
pub(crate) fn check_finite(v: &nalgebra::Vector3<f64>, what: &'static str) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite { what })
    }
}
