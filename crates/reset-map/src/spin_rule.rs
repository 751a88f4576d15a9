//! The post-impact spin's x component from `Δvᵀ Δω = 0` (seed paper, Sec. 6.1).

use nalgebra::Vector3;

use crate::Error;
use crate::error::{check_finite_scalar, check_finite_vector};

/// The post-impact spin's x component and its gradient with respect to `v⁺`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinXGradient {
    /// `ω_x⁺` (rad/s).
    pub value: f64,
    /// `∂ω_x⁺/∂v⁺` (rad/s per m/s = 1/m), equal to `−Δω / Δv_x`.
    pub d_velocity_after: Vector3<f64>,
}

/// `ω_x⁺` from the rule `ṽᵀ ω̃ = 0` of Sec. 6.1, with `ṽ = v⁺ − v⁻`, `ω̃ = ω⁺ − ω⁻`:
///
/// ```text
/// ω_x⁺ = ω_x⁻ − (ṽ_y ω̃_y + ṽ_z ω̃_z) / ṽ_x
/// ```
///
/// The rule is a consequence of the reset map (4)-(5), which gives `ω̃ = −e_c n × ṽ`
/// (see the crate docs), so it needs no paddle parameters. Units: velocities m/s, spins
/// rad/s.
///
/// # Errors
/// [`Error::NonFiniteInput`]; [`Error::ZeroVelocityChangeX`] if `ṽ_x = 0` exactly (the
/// rule then does not fix `ω_x⁺`); [`Error::NonFiniteResult`] on overflow. The subtraction
/// `v⁺_x − v⁻_x` is exact whenever the two are within a factor two (Sterbenz), so a small
/// `ṽ_x` is not rounding noise of this function; the sensitivity to it is
/// [`post_impact_spin_x_gradient`].
pub fn post_impact_spin_x(
    v_minus: &Vector3<f64>,
    omega_minus: &Vector3<f64>,
    v_plus: &Vector3<f64>,
    omega_y_plus: f64,
    omega_z_plus: f64,
) -> Result<f64, Error> {
    spin_change(v_minus, omega_minus, v_plus, omega_y_plus, omega_z_plus)
        .map(|(_, dw)| omega_minus.x + dw.x)
}

/// [`post_impact_spin_x`] and its partial derivatives with respect to `v⁺`, for analytic
/// Jacobians. With `N = ṽ_y ω̃_y + ṽ_z ω̃_z` and `ω̃_x = −N / ṽ_x` (`ω̃_y`, `ω̃_z` do
/// not depend on `v⁺`):
///
/// ```text
/// ∂ω_x⁺/∂v⁺_x = N / ṽ_x² = −ω̃_x / ṽ_x,   ∂ω_x⁺/∂v⁺_y = −ω̃_y / ṽ_x,   ∂ω_x⁺/∂v⁺_z = −ω̃_z / ṽ_x,
/// ```
///
/// i.e. `∂ω_x⁺/∂v⁺ = −ω̃ / ṽ_x`.
///
/// # Errors
/// As [`post_impact_spin_x`].
pub fn post_impact_spin_x_gradient(
    v_minus: &Vector3<f64>,
    omega_minus: &Vector3<f64>,
    v_plus: &Vector3<f64>,
    omega_y_plus: f64,
    omega_z_plus: f64,
) -> Result<SpinXGradient, Error> {
    let (dv, dw) = spin_change(v_minus, omega_minus, v_plus, omega_y_plus, omega_z_plus)?;
    let d_velocity_after = -dw / dv.x;
    if !d_velocity_after.iter().all(|x| x.is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "d omega_x+ / d v+",
        });
    }
    Ok(SpinXGradient {
        value: omega_minus.x + dw.x,
        d_velocity_after,
    })
}

/// Validated `(Δv, Δω)` with `Δω_x` from `Δvᵀ Δω = 0`.
pub(crate) fn spin_change(
    v_minus: &Vector3<f64>,
    omega_minus: &Vector3<f64>,
    v_plus: &Vector3<f64>,
    omega_y_plus: f64,
    omega_z_plus: f64,
) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
    check_finite_vector("velocity_before", v_minus)?;
    check_finite_vector("spin_before", omega_minus)?;
    check_finite_vector("velocity_after", v_plus)?;
    check_finite_scalar("spin_after_y", omega_y_plus)?;
    check_finite_scalar("spin_after_z", omega_z_plus)?;

    let dv = v_plus - v_minus;
    let dw_y = omega_y_plus - omega_minus.y;
    let dw_z = omega_z_plus - omega_minus.z;
    if !(dv.iter().all(|x| x.is_finite()) && dw_y.is_finite() && dw_z.is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "dv or dw",
        });
    }
    if dv == Vector3::zeros() {
        return Err(Error::ZeroVelocityChange);
    }
    if dv.x == 0.0 {
        return Err(Error::ZeroVelocityChangeX {
            velocity_change: dv.into(),
        });
    }
    // Sec. 6.1: dv^T dw = 0 solved for dw_x.
    let dw_x = -(dv.y * dw_y + dv.z * dw_z) / dv.x;
    if !(dw_x.is_finite() && (omega_minus.x + dw_x).is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "spin_after_x",
        });
    }
    Ok((dv, Vector3::new(dw_x, dw_y, dw_z)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    #[test]
    fn closed_form_by_hand() {
        // Δv = (2, 1, -1), Δω_y = -3, Δω_z = 4: Δω_x = -(1·(-3) + (-1)·4) / 2 = 3.5.
        let w = post_impact_spin_x(
            &v(1.0, 0.0, 0.0),
            &v(10.0, 5.0, 0.0),
            &v(3.0, 1.0, -1.0),
            2.0,
            4.0,
        )
        .unwrap();
        assert_eq!(w, 13.5);
        let g = post_impact_spin_x_gradient(
            &v(1.0, 0.0, 0.0),
            &v(10.0, 5.0, 0.0),
            &v(3.0, 1.0, -1.0),
            2.0,
            4.0,
        )
        .unwrap();
        assert_eq!(g.value, 13.5);
        // −Δω / Δv_x = −(3.5, −3, 4) / 2.
        assert_eq!(g.d_velocity_after, v(-1.75, 1.5, -2.0));
    }

    #[test]
    fn zero_dv_x_and_zero_dv_are_errors() {
        let vm = v(1.0, 2.0, 3.0);
        let w = v(0.0, 150.0, 0.0);
        assert_eq!(
            post_impact_spin_x(&vm, &w, &v(1.0, 5.0, 3.0), -100.0, 0.0),
            Err(Error::ZeroVelocityChangeX {
                velocity_change: [0.0, 3.0, 0.0]
            })
        );
        assert_eq!(
            post_impact_spin_x_gradient(&vm, &w, &vm, -100.0, 0.0),
            Err(Error::ZeroVelocityChange)
        );
    }

    #[test]
    fn non_finite_inputs_are_named() {
        let ok = v(1.0, 2.0, 3.0);
        let nan = v(1.0, f64::NAN, 3.0);
        let cases = [
            (
                post_impact_spin_x(&nan, &ok, &ok, 0.0, 0.0),
                "velocity_before",
                1,
            ),
            (
                post_impact_spin_x(&ok, &nan, &ok, 0.0, 0.0),
                "spin_before",
                1,
            ),
            (
                post_impact_spin_x(&ok, &ok, &nan, 0.0, 0.0),
                "velocity_after",
                1,
            ),
            (
                post_impact_spin_x(&ok, &ok, &ok, f64::INFINITY, 0.0),
                "spin_after_y",
                0,
            ),
            (
                post_impact_spin_x(&ok, &ok, &ok, 0.0, f64::NAN),
                "spin_after_z",
                0,
            ),
        ];
        for (result, quantity, component) in cases {
            match result {
                Err(Error::NonFiniteInput {
                    quantity: q,
                    component: c,
                    ..
                }) => {
                    assert_eq!((q, c), (quantity, component))
                }
                other => panic!("{quantity}: expected NonFiniteInput, got {other:?}"),
            }
        }
    }

    #[test]
    fn overflow_is_an_error_not_an_infinity() {
        let r = post_impact_spin_x(
            &v(0.0, 0.0, 0.0),
            &v(0.0, 0.0, 0.0),
            &v(1e-300, 1e300, 0.0),
            1e300,
            0.0,
        );
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        let r = post_impact_spin_x(
            &v(-1e308, 0.0, 0.0),
            &v(0.0, 0.0, 0.0),
            &v(1e308, 0.0, 0.0),
            0.0,
            0.0,
        );
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
    }
}
