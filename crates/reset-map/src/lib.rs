//! The paddle–ball rebound (reset map) of Serra et al. (2016), eqs. (4)-(5), and its
//! closed-form inverse, eqs. (9)-(10): which paddle orientation and velocity send a ball
//! with a given velocity and spin to a wanted velocity and spin.
//!
//! - [`forward`]: `(v⁻, ω⁻)` and the paddle `(R_P, v_P)` ↦ `(v⁺, ω⁺)`, eqs. (4)-(5):
//!
//!   ```text
//!   v⁺ = v_P + R_P A_vv R_Pᵀ (v⁻ − v_P) + R_P A_vω R_Pᵀ ω⁻                     (4a)
//!   ω⁺ =       R_P A_ωv R_Pᵀ (v⁻ − v_P) + R_P A_ωω R_Pᵀ ω⁻                     (4b)
//!   A_vv = diag(1 − e_v, 1 − e_v, −e_r),  A_vω = −e_v r S(e3),
//!   A_ωv = e_w r S(e3),                   A_ωω = diag(1 − e_w r², 1 − e_w r², 1)  (5)
//!   ```
//!
//!   with the normal entry of `A_vv` equal to `−e_r` (the paper prints it without the
//!   sign; `../shared/reference/parameters.md` explains why the sign is needed).
//! - [`inverse`]: `(v⁻, ω⁻, v⁺, ω_y⁺, ω_z⁺)` ↦ the paddle normal `n`, the YX Euler angles
//!   `(θ, φ)` with `R_P = R_Y(θ) R_X(φ)` (eq. 9b), the paddle velocity `v_P` (eq. 9a) and
//!   the full spin `ω⁺`, whose x component follows from `Δvᵀ Δω = 0` (Sec. 6.1).
//! - [`post_impact_spin_x`], [`post_impact_spin_x_gradient`]: that x-component rule alone,
//!   and its gradient with respect to `v⁺`.
//!
//! Parameters are [`PaddleParameters`] (`e_v`, `e_r`, `e_w`, `r`), with the named preset
//! [`PaddleParameters::serra2016`]. Units are SI throughout; every vector is in the world
//! frame Σ_W. `n = R_P e3` is the paddle's outward normal. Nothing is allocated and nothing
//! iterates; every failure is a typed [`Error`].
//!
//! This crate knows nothing of ball flight, tables or solvers.
//!
//! ```
//! use nalgebra::{Rotation3, Vector3};
//! use reset_map::{forward, inverse, BallTwist, InverseRequest, PaddleParameters, PaddleState};
//!
//! let params = PaddleParameters::serra2016();
//! // Seed paper, Sec. 6.1.
//! let request = InverseRequest {
//!     velocity_before: Vector3::new(-2.4156, 0.1570, -2.9788),
//!     spin_before: Vector3::new(0.0, 150.0, 0.0),
//!     velocity_after: Vector3::new(4.0516, 0.0214, 2.0984),
//!     spin_after_y: -100.0,
//!     spin_after_z: 0.0,
//! };
//! let paddle = inverse(&params, &request)?;
//! assert!((paddle.velocity - Vector3::new(1.4388, 0.0220, -0.1131)).amax() < 5e-4);
//!
//! // The forward map of that paddle gives back the wanted velocity and spin.
//! let after = forward(
//!     &params,
//!     &BallTwist { velocity: request.velocity_before, spin: request.spin_before },
//!     &PaddleState { orientation: paddle.orientation, velocity: paddle.velocity },
//! )?;
//! assert!((after.velocity - request.velocity_after).amax() < 1e-12);
//! assert!((after.spin - paddle.spin_after).amax() < 1e-9);
//! # Ok::<(), reset_map::Error>(())
//! ```
//!
//! # Derivation of the inverse
//!
//! **The map depends on the normal only.** `R S(a) Rᵀ = S(R a)`, and `A_vv`, `A_ωω` are
//! diagonal with equal tangential entries. With `n = R_P e3` and the tangential projector
//! `P = I − n nᵀ`:
//!
//! ```text
//! R_P A_vv R_Pᵀ = (1 − e_v) P − e_r n nᵀ,      R_P A_vω R_Pᵀ = −e_v r S(n),
//! R_P A_ωω R_Pᵀ = (1 − e_w r²) P + n nᵀ,       R_P A_ωv R_Pᵀ =  e_w r S(n).
//! ```
//!
//! So the rotation about the normal does not affect the ball, and with the relative velocity
//! `w = v⁻ − v_P`, `Δv = v⁺ − v⁻`, `Δω = ω⁺ − ω⁻`, eq. (4) reads
//!
//! ```text
//! Δv = −e_v P w − (1 + e_r)(n·w) n − e_v r n × ω⁻                            (A)
//! Δω =  e_w r n × w − e_w r² P ω⁻                                            (B)
//! ```
//!
//! **The spin change is fixed by the velocity change — exactly.** Crossing (A) with `n` and
//! using `n × (n × a) = −P a`: `n × Δv = −e_v n × w + e_v r P ω⁻`. Multiplying by
//! `−e_c = −e_w r / e_v` gives (B) term by term, including the `(1 − e_w r²)` entries
//! acting on `ω⁻` and the `e_w r S(e3)` term acting on `v⁻ − v_P`:
//!
//! ```text
//! Δω = −e_c n × Δv,     e_c = e_w r / e_v                                     (C)
//! ```
//!
//! So (C) is not an approximation of (4)-(5) (e.g. one dropping the `(1 − e_w r²)` terms):
//! it holds identically. Consequences: the spin's normal component is unchanged (`n·Δω = 0`); the
//! Sec. 6.1 rule `Δvᵀ Δω = 0` holds for every impact; `|Δω| = e_c |Δv| sin∠(n, Δv)`. The
//! normal row of (A) is `n·Δv = −(1 + e_r) n·w`, positive exactly when the ball moves into
//! the paddle, so an impact needs `n·Δv > 0`.
//!
//! **The normal.** Given `Δv ≠ 0` and `Δω ⊥ Δv` (the x component from the rule), every
//! solution of (C) is `n = Δω × Δv / (e_c |Δv|²) + λ Δv` (check with
//! `(a × b) × b = b (a·b) − a |b|²`). The two parts are orthogonal, so `|n| = 1` gives
//! `λ² |Δv|² = 1 − ρ²` with `ρ = |Δω| / (e_c |Δv|)`, and `n·Δv = λ |Δv|² > 0` picks
//! `λ = √(1 − ρ²) / |Δv|`:
//!
//! ```text
//! n = √(1 − ρ²) Δv/|Δv| + Δω × Δv / (e_c |Δv|²),    ρ = sin∠(n, Δv) < 1.
//! ```
//!
//! A paddle exists iff `|Δω| < e_c |Δv|` (Liu et al. 2012, Prop. 1; `ρ = 1` would be a
//! grazing contact with `n·w = 0`, i.e. no impact), and then `n` is unique: it lies in the
//! plane ⊥ `Δω` spanned by `Δv` and `Δω × Δv`; (C) fixes its component along the unit
//! `Δω × Δv` direction to `+ρ`, and the impulse condition its component along `Δv̂` to
//! `+√(1 − ρ²)` (the other sign is the mirror solution with `n·Δv < 0`).
//!
//! **The paddle velocity.** The normal row of (A) gives `n·w = −n·Δv / (1 + e_r)`, its
//! tangential rows `P w = −(P Δv + e_v r n × ω⁻) / e_v`, so
//!
//! ```text
//! v_P = v⁻ − w = v⁻ + (Δv − (n·Δv) n) / e_v + r n × ω⁻ + (n·Δv) n / (1 + e_r).
//! ```
//!
//! This is eq. (9a) as corrected in parameters.md,
//! `v_P = v⁻ + R_P (I − A_vv)⁻¹ (R_Pᵀ Δv − A_vω R_Pᵀ ω⁻)`: `R_P (I − A_vv)⁻¹ R_Pᵀ =
//! P / e_v + n nᵀ / (1 + e_r)`, and `−(I − A_vv)⁻¹ A_vω = r S(e3)` because `S(e3)` maps into
//! the tangent plane, where `(I − A_vv)⁻¹` is `1/e_v`. (The print drops the `R_Pᵀ` before
//! `ω⁻`, which moves `v_P` by 1.7e-4 m/s, 1.5e-4 of it in x, in Sec. 6.1 and breaks the
//! inversion.)
//!
//! **The angles and eq. (10).** `R_Y(θ) R_X(φ) e3 = (sin θ cos φ, −sin φ, cos θ cos φ)`, so
//! `φ = atan2(−n_y, hypot(n_x, n_z)) ∈ [−π/2, π/2]` and `θ = atan2(n_x, n_z) ∈ (−π, π]`
//! (the paper's `θ ∈ [0, π]` covers only `n_x ≥ 0`). The y row of (C) in these angles is
//! eq. (10a) with the factor `e_c` on the left (parameters.md):
//! `e_c (Δv_z cos φ sin θ − Δv_x cos φ cos θ) = Δω_y`. The y component of the general
//! solution, squared, with `λ² |Δv|² = 1 − ρ²`, is eq. (10b),
//! `a sin²φ − 2 b sin φ + c = 0`, with `a = e_c² |Δv|²`, `b = e_c e2ᵀ S(Δv) Δω` as printed
//! and `c = Δω_x² + Δω_z² − e_c² Δv_y²` (the print's `c` is garbled; this form uses
//! `Δv ⊥ Δω`). Solving (10) needs a choice among two roots of (10b) and two `θ` of (10a),
//! checked against the other rows of (C) and `n·Δv > 0`; the coordinate-free form above
//! needs none and never divides by `cos φ`. The crate's tests solve (10) that way as an
//! independent check.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod error;
mod forward;
mod inverse;
mod parameters;
mod spin_rule;

pub use error::Error;
pub use forward::{BallTwist, ORTHONORMALITY_TOLERANCE, PaddleState, forward};
pub use inverse::{InverseRequest, PaddleSolution, inverse};
pub use parameters::PaddleParameters;
pub use spin_rule::{SpinXGradient, post_impact_spin_x, post_impact_spin_x_gradient};
