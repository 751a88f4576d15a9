//! The inverse reset map (the planner's step): the paddle that turns a given pre-impact
//! ball state into a wanted post-impact one, eqs. (9)-(10), solved coordinate-free.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::spin_rule::spin_change;
use crate::{Error, PaddleParameters};

/// What the planner asks of the impact: the ball state before it and the wanted state
/// after it (the spin's x component follows from `Δvᵀ Δω = 0`). World frame Σ_W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseRequest {
    /// Ball velocity just before the impact, `v⁻` (m/s).
    pub velocity_before: Vector3<f64>,
    /// Ball spin just before the impact, `ω⁻` (rad/s).
    pub spin_before: Vector3<f64>,
    /// Wanted ball velocity just after the impact, `v⁺` (m/s).
    pub velocity_after: Vector3<f64>,
    /// Wanted post-impact spin, y component `ω_y⁺` (rad/s).
    pub spin_after_y: f64,
    /// Wanted post-impact spin, z component `ω_z⁺` (rad/s).
    pub spin_after_z: f64,
}

/// The paddle state at the impact that realises an [`InverseRequest`], with diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleSolution {
    /// Paddle outward normal `n = R_P e3` (unit, dimensionless), with `n·Δv > 0`.
    pub normal: Unit<Vector3<f64>>,
    /// Euler angle `θ` about Y (rad), in `(−π, π]`: `R_P = R_Y(θ) R_X(φ)`, eq. (9b).
    pub theta: f64,
    /// Euler angle `φ` about X (rad), in `[−π/2, π/2]`. At `φ = ±π/2` (`n = ∓e2`) `θ` is
    /// arbitrary and set to 0.
    pub phi: f64,
    /// Paddle orientation `R_P = R_Y(θ) R_X(φ)` (eq. 9b); its third column is `normal`.
    pub orientation: Rotation3<f64>,
    /// Paddle linear velocity `v_P` at the impact (m/s), eq. (9a).
    pub velocity: Vector3<f64>,
    /// Full post-impact ball spin `ω⁺` (rad/s): the requested y, z components and the x
    /// component from `Δvᵀ Δω = 0`.
    pub spin_after: Vector3<f64>,
    /// Speed at which the ball moves into the paddle, `−n·(v⁻ − v_P) = n·Δv / (1 + e_r)`
    /// (m/s), > 0. Small values mean a near-grazing hit.
    pub approach_speed: f64,
    /// `|Δω| / (e_c |Δv|)` (dimensionless) in `[0, 1)`: how much of the reachable spin
    /// change is used; it equals `sin∠(n, Δv)`. Values near 1 are near the existence
    /// boundary of Liu et al. (2012), Prop. 1.
    pub reach_ratio: f64,
}

/// The YX Euler angles of eq. (9b) and the rotation `R_Y(θ) R_X(φ)` whose third column is
/// the unit vector `n`.
///
/// `R_Y(θ) R_X(φ) e3 = (sin θ cos φ, −sin φ, cos θ cos φ)`, so `cos φ = hypot(n_x, n_z)`,
/// `sin φ = −n_y`, `(sin θ, cos θ) = (n_x, n_z) / cos φ`. The matrix is assembled from these
/// sines and cosines directly (no trigonometric round trip), the angles by `atan2`.
pub(crate) fn yx_orientation(n: &Vector3<f64>) -> (f64, f64, Rotation3<f64>) {
    let c_phi = n.x.hypot(n.z);
    let s_phi = -n.y;
    // At c_phi = 0 the normal is ±e2 and θ does not affect R_P e3 (gimbal lock): take θ = 0.
    let (s_theta, c_theta) = if c_phi > 0.0 {
        (n.x / c_phi, n.z / c_phi)
    } else {
        (0.0, 1.0)
    };
    let mut theta = s_theta.atan2(c_theta);
    // atan2 returns -π for (-0, -1); the documented range is (−π, π].
    if theta == -std::f64::consts::PI {
        theta = std::f64::consts::PI;
    }
    let phi = s_phi.atan2(c_phi);
    #[rustfmt::skip]
    let m = Matrix3::new(
        c_theta, s_theta * s_phi, s_theta * c_phi,
        0.0,     c_phi,           -s_phi,
        -s_theta, c_theta * s_phi, c_theta * c_phi,
    );
    (theta, phi, Rotation3::from_matrix_unchecked(m))
}

/// The inverse of the reset map (4)-(5): the paddle normal, orientation (eq. 9b) and
/// velocity (eq. 9a) that send the ball from `(v⁻, ω⁻)` to `(v⁺, ω⁺)`, with `ω_x⁺` from
/// `Δvᵀ Δω = 0`. Closed form, no iteration; see the crate docs for the derivation:
///
/// ```text
/// Δv = v⁺ − v⁻,  Δω = ω⁺ − ω⁻,  ρ = |Δω| / (e_c |Δv|) < 1,
/// n  = √(1 − ρ²) Δv/|Δv| + Δω × Δv / (e_c |Δv|²),
/// v_P = v⁻ + (Δv − (n·Δv) n) / e_v + r n × ω⁻ + (n·Δv) n / (1 + e_r).
/// ```
///
/// It is the exact inverse of [`forward`](crate::forward): `forward` of the returned paddle
/// reproduces `v⁺` and `ω⁺` (to rounding), and the solution is unique up to the rotation
/// about the normal, which the YX parametrisation fixes.
///
/// # Errors
/// [`Error::InvalidParameter`], [`Error::NonFiniteInput`], [`Error::ZeroVelocityChange`],
/// [`Error::ZeroVelocityChangeX`], [`Error::SpinNotReachable`] (`|Δω| ≥ e_c |Δv|`),
/// [`Error::NonFiniteResult`] on overflow.
pub fn inverse(
    params: &PaddleParameters,
    request: &InverseRequest,
) -> Result<PaddleSolution, Error> {
    params.validate()?;
    let v_minus = request.velocity_before;
    let omega_minus = request.spin_before;
    let (dv, dw) = spin_change(
        &v_minus,
        &omega_minus,
        &request.velocity_after,
        request.spin_after_y,
        request.spin_after_z,
    )?;
    let PaddleParameters { e_v, e_r, r, .. } = *params;

    let dv_norm = dv.norm();
    let dw_norm = dw.norm();
    if !(dv_norm.is_finite() && dw_norm.is_finite()) {
        return Err(Error::NonFiniteResult {
            quantity: "|dv| or |dw|",
        });
    }
    if dv_norm == 0.0 {
        // Δv ≠ 0 but |Δv|² underflowed: no direction can be formed.
        return Err(Error::ZeroVelocityChange);
    }
    // |Δω| = e_c |Δv| sin∠(n, Δv) (crate docs): reachable iff |Δω| < e_c |Δv|.
    let limit = params.e_c() * dv_norm;
    let reach_ratio = dw_norm / limit;
    if reach_ratio >= 1.0 || reach_ratio.is_nan() {
        return Err(Error::SpinNotReachable {
            spin_change: dw_norm,
            limit,
            excess: dw_norm - limit,
        });
    }

    // n ⊥ Δω, n·Δv̂ = cos∠ = √(1 − ρ²) > 0, and the part of n ⊥ Δv solves
    // n × Δv = −Δω / e_c. (1 − ρ)(1 + ρ) keeps 1 − ρ² accurate near ρ = 1.
    let dv_hat = dv / dv_norm;
    let cos_angle = ((1.0 - reach_ratio) * (1.0 + reach_ratio)).sqrt();
    let n = dv_hat * cos_angle + dw.cross(&dv_hat) / limit;
    // |n| = 1 up to rounding (the two parts are orthogonal, of lengths cos and sin).
    let n = Unit::new_normalize(n);

    // Normal and tangential rows of eq. (4a), solved for v_P: eq. (9a) as corrected in
    // parameters.md, v_P = v⁻ + R_P (I − A_vv)⁻¹ (R_Pᵀ Δv − A_vω R_Pᵀ ω⁻).
    let n_dv = n.dot(&dv);
    let approach_speed = n_dv / (1.0 + e_r);
    let velocity = v_minus
        + (dv - n.into_inner() * n_dv) / e_v
        + n.cross(&omega_minus) * r
        + n.into_inner() * approach_speed;

    let (theta, phi, orientation) = yx_orientation(&n);
    // The requested components are returned as given, not as ω⁻ + (ω⁺ − ω⁻).
    let spin_after = Vector3::new(
        omega_minus.x + dw.x,
        request.spin_after_y,
        request.spin_after_z,
    );
    if !(velocity.iter().all(|x| x.is_finite()) && spin_after.iter().all(|x| x.is_finite())) {
        return Err(Error::NonFiniteResult {
            quantity: "paddle velocity or spin after",
        });
    }
    Ok(PaddleSolution {
        normal: n,
        theta,
        phi,
        orientation,
        velocity,
        spin_after,
        approach_speed,
        reach_ratio,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sec_6_1() -> InverseRequest {
        InverseRequest {
            velocity_before: Vector3::new(-2.4156, 0.1570, -2.9788),
            spin_before: Vector3::new(0.0, 150.0, 0.0),
            velocity_after: Vector3::new(4.0516, 0.0214, 2.0984),
            spin_after_y: -100.0,
            spin_after_z: 0.0,
        }
    }

    fn yx(theta: f64, phi: f64) -> Matrix3<f64> {
        (Rotation3::from_axis_angle(&Vector3::y_axis(), theta)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), phi))
        .into_inner()
    }

    #[test]
    fn yx_orientation_covers_every_normal() {
        // Normals with n_x < 0 (θ < 0, outside the paper's [0, π]), the poles ±e2 (gimbal
        // lock, θ = 0), and the θ = π branch cut taken on the (−π, π] side.
        let normals = [
            Vector3::new(-0.6, 0.0, 0.8),
            Vector3::new(-0.48, 0.6, -0.64),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(-0.0, 0.0, -1.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 0.0),
        ];
        for n in normals {
            let (theta, phi, r) = yx_orientation(&n);
            assert!(theta > -PI && theta <= PI, "{n}: theta {theta}");
            assert!((-PI / 2.0..=PI / 2.0).contains(&phi), "{n}: phi {phi}");
            // Each matrix entry is one product of values within an ulp: 4 ε.
            assert!(
                (r.matrix().column(2) - n).amax() <= 4.0 * f64::EPSILON,
                "{n}"
            );
            assert!(
                (yx(theta, phi) - r.matrix()).amax() <= 4.0 * f64::EPSILON,
                "{n}"
            );
            let ortho = (r.matrix().transpose() * r.matrix() - Matrix3::identity()).amax();
            assert!(ortho <= 4.0 * f64::EPSILON, "{n}");
        }
        assert!(yx_orientation(&Vector3::new(-0.6, 0.0, 0.8)).0 < 0.0);
        assert_eq!(yx_orientation(&Vector3::new(-0.0, 0.0, -1.0)).0, PI);
        assert_eq!(yx_orientation(&Vector3::new(0.0, 1.0, 0.0)).0, 0.0);
    }

    #[test]
    fn zero_velocity_change_is_an_error() {
        let p = PaddleParameters::serra2016();
        let mut req = sec_6_1();
        req.velocity_after = req.velocity_before;
        assert_eq!(inverse(&p, &req), Err(Error::ZeroVelocityChange));
        // |Δv|² underflows: no direction.
        req.velocity_after = req.velocity_before;
        req.velocity_before = Vector3::new(0.0, 0.0, 0.0);
        req.velocity_after = Vector3::new(1e-170, 1e-170, 0.0);
        assert_eq!(inverse(&p, &req), Err(Error::ZeroVelocityChange));
    }

    #[test]
    fn zero_dv_x_is_an_error() {
        let p = PaddleParameters::serra2016();
        let mut req = sec_6_1();
        req.velocity_after.x = req.velocity_before.x;
        match inverse(&p, &req) {
            Err(Error::ZeroVelocityChangeX { velocity_change }) => {
                assert_eq!(velocity_change[0], 0.0)
            }
            other => panic!("expected ZeroVelocityChangeX, got {other:?}"),
        }
    }

    #[test]
    fn existence_boundary_of_liu_et_al() {
        // Scale the Sec. 6.1 spin change to just inside and just outside |Δω| = e_c |Δv|.
        let p = PaddleParameters::serra2016();
        let req = sec_6_1();
        let sol = inverse(&p, &req).unwrap();
        let rho = sol.reach_ratio;
        assert!(rho > 0.0 && rho < 1.0);
        for (k, reachable) in [(0.999_999 / rho, true), (1.000_001 / rho, false)] {
            let mut r = req;
            r.spin_after_y = req.spin_before.y + k * (req.spin_after_y - req.spin_before.y);
            r.spin_after_z = req.spin_before.z + k * (req.spin_after_z - req.spin_before.z);
            match inverse(&p, &r) {
                Ok(s) => {
                    assert!(reachable, "k = {k}: got a paddle beyond the limit");
                    assert!(s.approach_speed > 0.0);
                }
                Err(Error::SpinNotReachable {
                    spin_change,
                    limit,
                    excess,
                }) => {
                    assert!(!reachable, "k = {k}: reachable request rejected");
                    assert!(excess > 0.0 && (spin_change - limit - excess).abs() < 1e-9);
                }
                Err(e) => panic!("unexpected {e}"),
            }
        }
        // A pure velocity change (Δω = 0) hits with the normal along Δv.
        let mut r = req;
        r.spin_after_y = req.spin_before.y;
        r.spin_after_z = req.spin_before.z;
        let s = inverse(&p, &r).unwrap();
        let dv = r.velocity_after - r.velocity_before;
        assert_eq!(s.reach_ratio, 0.0);
        assert!((s.normal.into_inner() - dv.normalize()).amax() <= 4.0 * f64::EPSILON);
    }

    #[test]
    fn bad_inputs_are_errors_never_nan() {
        let p = PaddleParameters::serra2016();
        let mut req = sec_6_1();
        req.spin_before.z = f64::NAN;
        assert!(matches!(
            inverse(&p, &req),
            Err(Error::NonFiniteInput {
                quantity: "spin_before",
                component: 2,
                ..
            })
        ));
        let mut bad_p = p;
        bad_p.e_v = -1.0;
        assert!(matches!(
            inverse(&bad_p, &sec_6_1()),
            Err(Error::InvalidParameter { name: "e_v", .. })
        ));
        // Finite but enormous: overflow is reported, not returned.
        let mut req = sec_6_1();
        req.velocity_before = Vector3::new(-1e200, 0.0, 0.0);
        req.velocity_after = Vector3::new(1e200, 1e200, 0.0);
        let r = inverse(&p, &req);
        assert!(matches!(r, Err(Error::NonFiniteResult { .. })), "{r:?}");
        // Huge but representable: either an error or a finite paddle.
        req.velocity_before = Vector3::new(-1e150, 0.0, 0.0);
        req.velocity_after = Vector3::new(1e150, 1e149, 0.0);
        if let Ok(s) = inverse(&p, &req) {
            assert!(
                s.velocity
                    .iter()
                    .chain(s.spin_after.iter())
                    .all(|x| x.is_finite())
            );
            assert!(s.theta.is_finite() && s.phi.is_finite());
        }
    }
}
