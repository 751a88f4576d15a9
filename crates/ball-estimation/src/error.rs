//! Typed errors of the estimation layer.

/// What went wrong, with the quantity at fault and by how much.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The track has no measurement.
    #[error("the track is empty")]
    EmptyTrack,
    /// The track is longer than [`crate::MAX_TRACK_LEN`].
    #[error("the track has {len} measurements, more than the accepted {max} (by {})", len - max)]
    TooLong {
        /// Measurements given.
        len: usize,
        /// The cap.
        max: usize,
    },
    /// A time stamp is before the previous one.
    #[error("track times must increase: t[{index}] = {time} s is {} s before t[{}] = {previous} s", previous - time, index - 1)]
    Unsorted {
        /// Index of the offending measurement.
        index: usize,
        /// Its time, s.
        time: f64,
        /// The previous measurement's time, s.
        previous: f64,
    },
    /// Two measurements carry the same time stamp.
    #[error("duplicate time stamp: t[{index}] = t[{}] = {time} s", index - 1)]
    Duplicate {
        /// Index of the second measurement.
        index: usize,
        /// The repeated time, s.
        time: f64,
    },
    /// A NaN or infinite number in the input.
    #[error("non-finite {quantity} at measurement {index}: {value}")]
    NonFinite {
        /// Which quantity.
        quantity: &'static str,
        /// Index of the measurement (0 for a non-track input).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The track is too short for what is asked.
    #[error(
        "the track is too short to estimate {what}: {points} measurements over {span} s, needs at least {min_points} over at least {min_span} s"
    )]
    TooShort {
        /// What was asked (e.g. "the spin").
        what: &'static str,
        /// Measurements given (those not rejected).
        points: usize,
        /// Their time span, s.
        span: f64,
        /// Measurements needed.
        min_points: usize,
        /// Time span needed, s.
        min_span: f64,
    },
    /// An option or parameter out of range.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidInput {
        /// Its name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        reason: &'static str,
    },
    /// The iteration did not converge within its cap.
    #[error("the fit did not converge in {iterations} iterations (whitened RMS residual {rms})")]
    NotConverged {
        /// Iterations made.
        iterations: usize,
        /// Whitened RMS residual at the best point.
        rms: f64,
    },
    /// The data do not fix the unknowns.
    #[error("underdetermined: {reason}")]
    Underdetermined {
        /// Why.
        reason: &'static str,
    },
    /// A prediction asked for a plane the flight never reaches.
    #[error("the predicted flight does not reach the plane x = {x} m within {horizon} s")]
    NoCrossing {
        /// The plane, m.
        x: f64,
        /// The horizon searched, s.
        horizon: f64,
    },
    /// A track of a set failed.
    #[error("track {index}: {error}")]
    InTrack {
        /// Index of the track in the set.
        index: usize,
        /// What went wrong.
        error: Box<Error>,
    },
    /// The ball model rejected a state or parameter.
    #[error(transparent)]
    Ball(#[from] ball_dynamics::Error),
    /// The integrator failed.
    #[error("flight integration failed: {0}")]
    Integration(#[from] rk45::Error),
}

impl Error {
    /// Whether the input was at fault (a caller's exit status 2), rather than the data
    /// failing to give an answer (a solver's failure).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::EmptyTrack
            | Error::TooLong { .. }
            | Error::Unsorted { .. }
            | Error::Duplicate { .. }
            | Error::NonFinite { .. }
            | Error::TooShort { .. }
            | Error::InvalidInput { .. } => true,
            Error::InTrack { error, .. } => error.is_bad_input(),
            Error::Ball(e) => matches!(
                e,
                ball_dynamics::Error::InvalidParameter { .. }
                    | ball_dynamics::Error::NonFinite { .. }
            ),
            _ => false,
        }
    }
}
