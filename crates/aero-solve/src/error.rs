//! The crate's one error type.

/// Why a forward or backward solution is not returned.
///
/// Failures of the layers below are lifted unchanged (`#[from]`); the solver's own say which
/// quantity is wrong and by how much.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A ball or air parameter, a ball state, or a flight time is invalid, or Liu's closed
    /// form failed (from `ball-dynamics`).
    #[error(transparent)]
    Ball(#[from] ball_dynamics::Error),

    /// The post-impact spin rule `ṽᵀ ω̃ = 0` failed (from `reset-map`), e.g. `ṽ_x = 0`.
    #[error(transparent)]
    SpinRule(#[from] reset_map::Error),

    /// A flight integration failed (from `rk45`).
    #[error(transparent)]
    Integration(#[from] rk45::Error),

    /// An input is NaN or infinite.
    #[error("non-finite input: {quantity} = {value}")]
    NonFiniteInput {
        /// Which input (the field name).
        quantity: &'static str,
        /// The first offending value.
        value: f64,
    },

    /// An option or request field is out of its range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidInput {
        /// The field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The admissible range, in words.
        reason: &'static str,
    },

    /// The iteration cap was reached before the stopping criterion: no answer is returned,
    /// only how far the best iterate got.
    #[error(
        "not converged after {iterations} iterations ({evaluations} flights): best residual \
         {residual:e} (tolerance {tolerance:e})"
    )]
    NotConverged {
        /// Iterations (Jacobian evaluations) done.
        iterations: usize,
        /// Flights (residual evaluations) done.
        evaluations: usize,
        /// The best residual reached: the landing error (m) for the backward solution; the
        /// RMS whitened residual (dimensionless) for the track fit.
        residual: f64,
        /// The tolerance: the landing tolerance (m) for the backward solution; MINPACK's
        /// relative `ftol`/`xtol` (dimensionless) for the track fit.
        tolerance: f64,
    },

    /// The backward problem has no solution the solver can reach: the least-squares
    /// iteration stalled (a stationary point of the landing error that is not a zero, or a
    /// trust region shrunk to nothing) with the landing error still above the tolerance.
    #[error(
        "target unreachable: the landing error stalled at {residual:e} m (tolerance \
         {tolerance:e} m) after {iterations} iterations"
    )]
    Unreachable {
        /// The smallest landing error found, m.
        residual: f64,
        /// The tolerance, m.
        tolerance: f64,
        /// Iterations done.
        iterations: usize,
    },

    /// The post-impact velocity needed exceeds `BackwardOptions::max_speed`.
    #[error(
        "target unreachable: it needs a post-impact speed of {speed} m/s, above the limit {limit} m/s"
    )]
    TooFast {
        /// The speed of the best iterate, m/s.
        speed: f64,
        /// The limit, m/s.
        limit: f64,
    },

    /// The track does not determine the state (too few independent measurements, or
    /// measurement times that do not separate position from velocity).
    #[error("track does not determine the ball state: {reason}")]
    Underdetermined {
        /// What is missing.
        reason: &'static str,
    },
}

/// Returns [`Error::NonFiniteInput`] for the first non-finite component of `v`.
pub(crate) fn check_finite(
    quantity: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<(), Error> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(Error::NonFiniteInput { quantity, value }),
        None => Ok(()),
    }
}

/// Returns [`Error::NonFiniteInput`] if `value` is not finite.
pub(crate) fn check_finite_scalar(quantity: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFiniteInput { quantity, value })
    }
}
