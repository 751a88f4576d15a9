//! The crate's one error type.

/// Why a request was rejected or a solve failed. Every variant names the quantity at fault
/// and by how much.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The time interval is empty, reversed or not finite.
    #[error("time interval [{t_a}, {t_b}] s is empty or reversed (need finite t_a < t_b)")]
    EmptyInterval {
        /// Start time (s).
        t_a: f64,
        /// End time (s).
        t_b: f64,
    },
    /// An input quantity is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which quantity (e.g. `"start.angular_velocity"`).
        what: &'static str,
    },
    /// A boundary orientation is not a rotation matrix.
    #[error(
        "{which} orientation is not a rotation: max |RᵀR − I| = {deviation:e} (tolerance {tolerance:e}), det = {det}"
    )]
    NotOrthonormal {
        /// `"start"` or `"end"`.
        which: &'static str,
        /// Largest entry of `|RᵀR − I|`.
        deviation: f64,
        /// The accepted deviation (`Options::orthonormality_tol`).
        tolerance: f64,
        /// Determinant of the matrix (must be +1).
        det: f64,
    },
    /// An option is out of range.
    #[error("invalid option {name} = {value}: {reason}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The closed form was requested but the boundary rates are not zero or collinear
    /// with the rotation between the boundary orientations.
    #[error(
        "closed form requested but the boundary angular velocities are not along the geodesic axis (off-axis part {off_axis:e} rad/s)"
    )]
    ClosedFormNotApplicable {
        /// Largest off-axis component of the boundary angular velocities (rad/s).
        off_axis: f64,
    },
    /// A solver did not meet its tolerance within its iteration cap.
    #[error(
        "{solver} did not converge after {iterations} iterations: residual {residual:e} (tolerance {tolerance:e})"
    )]
    NotConverged {
        /// Which solver (`"shooting"`, `"collocation"`).
        solver: &'static str,
        /// Iterations (residual evaluations for shooting, Newton steps for collocation).
        iterations: usize,
        /// The best residual reached (rad and rad/s, or the collocation's scaled residual).
        residual: f64,
        /// The tolerance it had to meet.
        tolerance: f64,
    },
    /// The solution needs more storage than the fixed-capacity trajectory holds.
    #[error("{what} needs more than the capacity of {capacity}")]
    CapacityExceeded {
        /// What overflowed (`"shooting segments"`, `"collocation nodes"`).
        what: &'static str,
        /// The fixed capacity.
        capacity: usize,
    },
    /// A time outside the trajectory's interval was asked for.
    #[error("t = {t} s is outside the trajectory's interval [{t_a}, {t_b}] s")]
    OutOfInterval {
        /// The time asked for (s).
        t: f64,
        /// Start of the interval (s).
        t_a: f64,
        /// End of the interval (s).
        t_b: f64,
    },
    /// The Euler baseline needs `R = R_Y(θ) R_X(φ)`: entry (2,1) of `R` must vanish.
    #[error(
        "{which} orientation is not of the YX Euler form R_Y(θ)R_X(φ): R[1][0] = {r10:e} (tolerance {tolerance:e})"
    )]
    NotEulerYx {
        /// `"start"` or `"end"`.
        which: &'static str,
        /// The offending entry `R[1][0]`.
        r10: f64,
        /// The accepted magnitude.
        tolerance: f64,
    },
    /// The Euler baseline can only realise body rates `(φ̇, θ̇ cos φ, −θ̇ sin φ)`.
    #[error(
        "{which} angular velocity is not representable by YX Euler rates: component {off:e} rad/s about the unreachable axis (tolerance {tolerance:e})"
    )]
    RatesNotRepresentable {
        /// `"start"` or `"end"`.
        which: &'static str,
        /// `ω_y sin φ + ω_z cos φ` (rad/s), which must vanish.
        off: f64,
        /// The accepted magnitude (rad/s).
        tolerance: f64,
    },
    /// The integrator failed inside the shooting method.
    #[error("integration failed: {0}")]
    Integration(#[from] rk45::Error),
    /// The result would not be finite (e.g. an interval so short that the cost overflows).
    #[error("result is not finite: {what}")]
    NonFiniteResult {
        /// Which quantity.
        what: &'static str,
    },
}
