//! The forward reset map: the ball's state just after the impact, eqs. (4)-(5).

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::error::check_finite_vector;
use crate::{Error, PaddleParameters};

/// Largest entry of `|RᵀR − I|` accepted for a paddle orientation.
///
/// A rotation matrix assembled in `f64` is orthonormal to a few ulps (~1e-16) per
/// composition; 1e-9 admits a million compositions without renormalising and still rejects
/// anything that is not a rotation. The forward map's result is then exact to the same
/// relative order.
pub const ORTHONORMALITY_TOLERANCE: f64 = 1e-9;

/// The ball's twist: its velocity and spin at one instant (just before or just after the
/// impact), in the world frame Σ_W (the ball's position plays no part in the reset map).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallTwist {
    /// Ball velocity `v_B` (m/s).
    pub velocity: Vector3<f64>,
    /// Ball spin (angular velocity) `ω_B` (rad/s).
    pub spin: Vector3<f64>,
}

/// Pose and velocity of the paddle at the impact, in the world frame Σ_W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleState {
    /// Orientation `R_P` of the paddle frame Σ_P in Σ_W; its z axis `R_P e3` is the
    /// paddle's outward normal `n` (Sec. 3). Only `n` affects the ball.
    pub orientation: Rotation3<f64>,
    /// Paddle linear velocity `v_P` (m/s).
    pub velocity: Vector3<f64>,
}

/// Skew-symmetric matrix of `e3`, `S(e3)` with `S(a) b = a × b` (Sec. 3).
fn skew_e3() -> Matrix3<f64> {
    Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
}

/// Checks that `r` is a proper rotation to [`ORTHONORMALITY_TOLERANCE`].
pub(crate) fn check_orientation(r: &Matrix3<f64>) -> Result<(), Error> {
    for (component, &value) in r.iter().enumerate() {
        if !value.is_finite() {
            return Err(Error::NonFiniteInput {
                quantity: "paddle.orientation",
                component,
                value,
            });
        }
    }
    let err = (r.transpose() * r - Matrix3::identity()).amax();
    let det = r.determinant();
    if !(err <= ORTHONORMALITY_TOLERANCE && det > 0.0) {
        return Err(Error::InvalidOrientation {
            orthonormality_error: err,
            tolerance: ORTHONORMALITY_TOLERANCE,
            determinant: det,
        });
    }
    Ok(())
}

/// The reset map, eqs. (4)-(5): the ball's velocity and spin just after an impact with the
/// paddle in state `paddle`, given those just before (`before`).
///
/// ```text
/// v⁺ = v_P + R_P A_vv R_Pᵀ (v⁻ − v_P) + R_P A_vω R_Pᵀ ω⁻          (4a)
/// ω⁺ =       R_P A_ωv R_Pᵀ (v⁻ − v_P) + R_P A_ωω R_Pᵀ ω⁻          (4b)
/// A_vv = diag(1 − e_v, 1 − e_v, −e_r),   A_vω = −e_v r S(e3),      (5)
/// A_ωv = e_w r S(e3),                    A_ωω = diag(1 − e_w r², 1 − e_w r², 1)
/// ```
///
/// with the normal entry of `A_vv` equal to `−e_r` (parameters.md: the relative velocity
/// reverses along the normal; the paper prints it without the sign).
///
/// # Errors
/// [`Error::InvalidParameter`], [`Error::NonFiniteInput`], [`Error::InvalidOrientation`]
/// (not a rotation to [`ORTHONORMALITY_TOLERANCE`]), [`Error::BallNotApproaching`] (the
/// ball does not move into the paddle, `n·(v⁻ − v_P) ≥ 0`: there is no impact), and
/// [`Error::NonFiniteResult`] on overflow.
pub fn forward(
    params: &PaddleParameters,
    before: &BallTwist,
    paddle: &PaddleState,
) -> Result<BallTwist, Error> {
    params.validate()?;
    check_finite_vector("before.velocity", &before.velocity)?;
    check_finite_vector("before.spin", &before.spin)?;
    check_finite_vector("paddle.velocity", &paddle.velocity)?;
    let r_p = paddle.orientation.matrix();
    check_orientation(r_p)?;

    let PaddleParameters { e_v, e_r, e_w, r } = *params;
    // eq. (5), with the normal entry of A_vv equal to -e_r (parameters.md).
    let a_vv = Matrix3::from_diagonal(&Vector3::new(1.0 - e_v, 1.0 - e_v, -e_r));
    let a_vw = skew_e3() * (-e_v * r);
    let a_wv = skew_e3() * (e_w * r);
    let a_ww = Matrix3::from_diagonal(&Vector3::new(1.0 - e_w * r * r, 1.0 - e_w * r * r, 1.0));

    let relative = before.velocity - paddle.velocity;
    if !relative.iter().all(|x| x.is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "v- - v_P",
        });
    }
    // Relative velocity and spin in the paddle frame Σ_P.
    let rel_p = r_p.tr_mul(&relative);
    let spin_p = r_p.tr_mul(&before.spin);
    // rel_p.z = n·(v⁻ − v_P) with n = R_P e3.
    if rel_p.z >= 0.0 {
        return Err(Error::BallNotApproaching {
            normal_velocity: rel_p.z,
        });
    }

    let velocity = paddle.velocity + r_p * (a_vv * rel_p + a_vw * spin_p); // eq. (4a)
    let spin = r_p * (a_wv * rel_p + a_ww * spin_p); // eq. (4b)
    if !velocity.iter().all(|x| x.is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "velocity after",
        });
    }
    if !spin.iter().all(|x| x.is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "spin after",
        });
    }
    Ok(BallTwist { velocity, spin })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball() -> BallTwist {
        BallTwist {
            velocity: Vector3::new(-3.0, 0.2, -2.0),
            spin: Vector3::new(10.0, 150.0, -20.0),
        }
    }

    fn paddle() -> PaddleState {
        PaddleState {
            orientation: Rotation3::from_axis_angle(&Vector3::y_axis(), 0.5),
            velocity: Vector3::new(1.0, 0.0, 0.0),
        }
    }

    #[test]
    fn head_on_hit_without_spin_by_hand() {
        // Normal e3, ball falling straight down at 2 m/s on a paddle at rest, no spin:
        // v⁺ = (0, 0, e_r · 2), ω⁺ = 0.
        let p = PaddleParameters::serra2016();
        let after = forward(
            &p,
            &BallTwist {
                velocity: Vector3::new(0.0, 0.0, -2.0),
                spin: Vector3::zeros(),
            },
            &PaddleState {
                orientation: Rotation3::identity(),
                velocity: Vector3::zeros(),
            },
        )
        .unwrap();
        assert_eq!(after.velocity, Vector3::new(0.0, 0.0, 2.0 * 0.73));
        assert_eq!(after.spin, Vector3::zeros());
    }

    #[test]
    fn tangential_slip_and_spin_by_hand() {
        // Normal e3, paddle at rest, v⁻ = (1, 0, −2), ω⁻ = (0, 10, 3):
        // v⁺ = ((1 − e_v)·1 − e_v r (−10), 0, 2 e_r)   [A_vω ω = −e_v r (−ω_y, ω_x, 0)]
        // ω⁺ = e_w r (0, 1, 0) + ((1 − e_w r²)·0, (1 − e_w r²)·10, 3).
        let p = PaddleParameters::serra2016();
        let (e_v, e_r, e_w, r) = (p.e_v, p.e_r, p.e_w, p.r);
        let after = forward(
            &p,
            &BallTwist {
                velocity: Vector3::new(1.0, 0.0, -2.0),
                spin: Vector3::new(0.0, 10.0, 3.0),
            },
            &PaddleState {
                orientation: Rotation3::identity(),
                velocity: Vector3::zeros(),
            },
        )
        .unwrap();
        let v = Vector3::new((1.0 - e_v) + e_v * r * 10.0, 0.0, 2.0 * e_r);
        let w = Vector3::new(0.0, e_w * r + (1.0 - e_w * r * r) * 10.0, 3.0);
        assert!((after.velocity - v).amax() <= 4.0 * f64::EPSILON);
        assert!((after.spin - w).amax() <= 64.0 * f64::EPSILON);
    }

    #[test]
    fn invalid_orientations_are_rejected() {
        let p = PaddleParameters::serra2016();
        let reflection =
            Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)));
        let sheared = Rotation3::from_matrix_unchecked(Matrix3::new(
            1.0, 1e-6, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
        ));
        for orientation in [reflection, sheared] {
            let r = forward(
                &p,
                &ball(),
                &PaddleState {
                    orientation,
                    ..paddle()
                },
            );
            assert!(matches!(r, Err(Error::InvalidOrientation { .. })), "{r:?}");
        }
        let mut m = Matrix3::identity();
        m[(1, 2)] = f64::NAN;
        let r = forward(
            &p,
            &ball(),
            &PaddleState {
                orientation: Rotation3::from_matrix_unchecked(m),
                ..paddle()
            },
        );
        assert!(matches!(
            r,
            Err(Error::NonFiniteInput {
                quantity: "paddle.orientation",
                ..
            })
        ));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = PaddleParameters::serra2016();
        let mut b = ball();
        b.spin.x = f64::INFINITY;
        assert!(matches!(
            forward(&p, &b, &paddle()),
            Err(Error::NonFiniteInput {
                quantity: "before.spin",
                component: 0,
                ..
            })
        ));
        let mut q = p;
        q.e_r = 2.0;
        assert!(matches!(
            forward(&q, &ball(), &paddle()),
            Err(Error::InvalidParameter { name: "e_r", .. })
        ));
        // Grazing (n·(v⁻ − v_P) = 0) is no impact.
        let grazing = BallTwist {
            velocity: Vector3::new(1.0, 2.0, 0.0),
            spin: Vector3::zeros(),
        };
        let flat = PaddleState {
            orientation: Rotation3::identity(),
            velocity: Vector3::zeros(),
        };
        assert_eq!(
            forward(&p, &grazing, &flat),
            Err(Error::BallNotApproaching {
                normal_velocity: 0.0
            })
        );
        let mut huge = ball();
        huge.velocity = Vector3::new(-1.7e308, 0.0, -1.7e308);
        let fast = PaddleState {
            velocity: Vector3::new(1.7e308, 0.0, 0.0),
            ..paddle()
        };
        assert!(matches!(
            forward(&p, &huge, &fast),
            Err(Error::NonFiniteResult { .. })
        ));
    }
}
