//! The crate's one error type.

/// Why no post-impact state (forward map) or no paddle (inverse) is returned.
///
/// Every variant names the quantity that is out of range and carries the values needed to
/// say by how much.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A paddle parameter is outside its physical range.
    #[error("invalid paddle parameter {name} = {value}: must be {range}")]
    InvalidParameter {
        /// The parameter's field name in [`PaddleParameters`](crate::PaddleParameters).
        name: &'static str,
        /// The value given.
        value: f64,
        /// The admissible range, in words.
        range: &'static str,
    },

    /// An input is NaN or infinite.
    #[error("non-finite input: {quantity}[{component}] = {value}")]
    NonFiniteInput {
        /// Which input (the field name).
        quantity: &'static str,
        /// Which component (0 for scalars).
        component: usize,
        /// The offending value.
        value: f64,
    },

    /// The paddle orientation handed to the forward map is not a proper rotation.
    #[error(
        "paddle orientation is not a rotation: max |R^T R - I| = {orthonormality_error:e} \
         (tolerance {tolerance:e}), det R = {determinant}"
    )]
    InvalidOrientation {
        /// Largest entry of `|RᵀR − I|` (dimensionless).
        orthonormality_error: f64,
        /// The tolerance it exceeds, [`ORTHONORMALITY_TOLERANCE`](crate::ORTHONORMALITY_TOLERANCE).
        tolerance: f64,
        /// `det R` (must be positive: a reflection is no orientation).
        determinant: f64,
    },

    /// The forward map was asked for an impact in which the ball does not move into the
    /// paddle: the relative normal velocity `n·(v⁻ − v_P)` must be negative.
    #[error(
        "ball is not approaching the paddle: n.(v- - v_P) = {normal_velocity} m/s, must be < 0"
    )]
    BallNotApproaching {
        /// `n·(v⁻ − v_P)` (m/s); an impact needs it negative.
        normal_velocity: f64,
    },

    /// The wanted ball velocity change `Δv = v⁺ − v⁻` is zero. An impact always changes the
    /// ball's normal velocity by `(1 + e_r)` times its approach speed, so no paddle gives it.
    #[error("velocity change dv = v+ - v- is zero: no impact leaves the ball velocity unchanged")]
    ZeroVelocityChange,

    /// `Δv_x = v⁺_x − v⁻_x` is zero, so the rule `Δvᵀ Δω = 0` (Sec. 6.1) does not fix the
    /// post-impact spin's x component.
    #[error(
        "dv_x = v+_x - v-_x = 0 (dv = {velocity_change:?} m/s): the post-impact spin x \
         component is undefined by dv.dw = 0"
    )]
    ZeroVelocityChangeX {
        /// `Δv` (m/s).
        velocity_change: [f64; 3],
    },

    /// The wanted spin change cannot be produced by any paddle: the model gives
    /// `|Δω| = e_c |Δv| sin∠(n, Δv)`, so `|Δω| < e_c |Δv|` is needed (equality would be a
    /// grazing contact, with no normal impulse). This is the existence condition of
    /// Liu et al. (2012), Proposition 1, cited in the seed paper, Sec. 4.2.
    #[error(
        "wanted spin change |dw| = {spin_change} rad/s is not reachable: it must be below \
         e_c |dv| = {limit} rad/s and exceeds it by {excess} rad/s (Liu et al. 2012, Prop. 1)"
    )]
    SpinNotReachable {
        /// `|Δω|` (rad/s), with `Δω_x` from `Δvᵀ Δω = 0`.
        spin_change: f64,
        /// `e_c |Δv|` (rad/s).
        limit: f64,
        /// `|Δω| − e_c |Δv|` (rad/s), ≥ 0.
        excess: f64,
    },

    /// Finite inputs whose result overflows `f64` (magnitudes far beyond any physical ball).
    #[error("result not finite: {quantity} overflowed (inputs too large in magnitude)")]
    NonFiniteResult {
        /// Which intermediate or output quantity.
        quantity: &'static str,
    },
}

/// Returns [`Error::NonFiniteInput`] for the first non-finite component of `v`.
pub(crate) fn check_finite_vector(
    quantity: &'static str,
    v: &nalgebra::Vector3<f64>,
) -> Result<(), Error> {
    for (component, &value) in v.iter().enumerate() {
        if !value.is_finite() {
            return Err(Error::NonFiniteInput {
                quantity,
                component,
                value,
            });
        }
    }
    Ok(())
}

/// Returns [`Error::NonFiniteInput`] if the scalar `value` is not finite.
pub(crate) fn check_finite_scalar(quantity: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(Error::NonFiniteInput {
            quantity,
            component: 0,
            value,
        })
    }
}
