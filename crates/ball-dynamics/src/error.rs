//! The errors of this crate, and the finiteness check its modules share.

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
    /// A hybrid path was started with the ball's centre below the contact height `z = r` over
    /// the table footprint: the ball would be inside the table top.
    #[error(
        "ball centre at z = {z} m is below the contact height r = {r} m over the table footprint (inside the table top by {} m)",
        r - z
    )]
    BallInsideTable {
        /// The centre's height, m.
        z: f64,
        /// The contact height (the ball radius above the table top), m.
        r: f64,
    },
    /// The table bounce was given a ball moving away from the table.
    #[error("table bounce needs a ball moving into the table (v_z <= 0), got v_z = {v_z} m/s")]
    NotApproachingTable {
        /// The ball's vertical velocity, m/s.
        v_z: f64,
    },
    /// A hybrid path's fixed-capacity storage is full.
    #[error("hybrid path holds at most {capacity} {what}; full at t = {t} s")]
    PathCapacity {
        /// What ran out (dense segments, off-table touchdowns).
        what: &'static str,
        /// The capacity.
        capacity: usize,
        /// Where the path stood, s.
        t: f64,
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
