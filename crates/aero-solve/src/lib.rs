//! The aerodynamic solutions of Serra et al. (2016), Sec. 4.1: the forward least squares
//! (7) that predicts the ball's impact state from what a vision system saw, the backward
//! least squares (8) that finds the post-impact velocity sending the ball to a target, and
//! the closed-form baseline of Liu et al. (2012) — all on the full aerodynamic model
//! (1)-(3) of `ball-dynamics`, flown by `rk45`.
//!
//! # Backward solution, eq. (8)
//!
//! ```text
//! min over v⁺ of ‖p̃(T; p_B^i, v⁺, ω⁺(v⁺)) − p_B^d‖²                            (8)
//! ω⁺(v⁺) = (ω_x⁺(v⁺), ω_y⁺, ω_z⁺),   ṽᵀ ω̃ = 0  ⇒  ω_x⁺ = ω_x⁻ − (ṽ_y ω̃_y + ṽ_z ω̃_z) / ṽ_x
//! ```
//!
//! with `ṽ = v⁺ − v⁻`, `ω̃ = ω⁺ − ω⁻` (Sec. 6.1; `reset_map::post_impact_spin_x`), `T` the
//! flight time after the impact (`t_d` of the paper, parameters.md) and `p̃(T; …)` the
//! full-model flight. The spin is not frozen: every candidate `v⁺` is flown with the spin
//! it would produce, and the Jacobian carries that coupling:
//!
//! ```text
//! dp̃(T)/dv⁺ = Φ_p(T),   Φ̇_p = Φ_v,   Φ̇_v = ∂a/∂v Φ_v + ∂a/∂ω e₁ (∂ω_x⁺/∂v⁺)ᵀ,
//! Φ_p(0) = 0,  Φ_v(0) = I,   ∂ω_x⁺/∂v⁺ = −ω̃ / ṽ_x
//! ```
//!
//! (the variational equations, [`variational`]; `∂a/∂v`, `∂a/∂ω` of eq. (1b) with
//! `k_d`, `k_l` depending on `f(v, ω)`, eq. (3), are derived there, with the kinks of `f`).
//! [`backward`] starts from Liu's closed-form inverse of model (6)
//! ([`liu_backward`], as the paper does) and iterates Levenberg–Marquardt until the landing
//! error is at most `landing_tolerance` (1e-9 m by default); the iteration cap returns
//! [`Error::NotConverged`] with the best residual, a stall [`Error::Unreachable`].
//!
//! ## Method
//!
//! - **Levenberg–Marquardt**: the `levenberg-marquardt` crate (a port of MINPACK's `lmder`,
//!   on nalgebra fixed sizes: no heap allocation) with its default scaling, step bound 100
//!   and tolerances 30 ε, which never stop this zero-residual problem before the landing
//!   test does; `patience = max_iterations`. The landing test is made at each accepted
//!   point, where MINPACK asks for the Jacobian: the problem then ends the minimisation.
//! - **Three kinds of flight.** The residual of a trial point that may be the answer is a
//!   plain full-model flight at [`ball_dynamics::FlightOptions::planning`] (rtol 1e-10) —
//!   the accuracy the landing test needs. A Newton step from a miss `m` leaves
//!   `≈ C m²` (`C` ≈ 0.05 /m measured; 0.1 /m assumed), and an error of the miss passes
//!   into the next step's landing one for one: so only after a miss so large that neither
//!   the next trial point nor the one after it can land (above 5.6 cm for 1e-9 m) is the
//!   next flight flown at 30 times the tolerances (rtol 3e-9, a state good to ≈ 3e-10 m,
//!   about half the steps); such a flight never decides convergence (one that lands within
//!   ten tolerances after all is flown again at the full ones). (After any miss above
//!   3e-4 m, as before, a 0.98 s sidespin return's coarse miss was 1.2e-9 m off and its
//!   step missed the tolerance.) The Jacobian comes from a separate flight of the 24-component
//!   variational system at rtol 1e-6 (state good to ≈ 1e-8 m, Jacobian to ≈ 1e-8 s), flown
//!   only at accepted points that have not landed yet; that flight's miss is also the
//!   residual of the initial guess — whose flight, centimetres off, is at rtol 1e-4 (its
//!   Newton step needs three digits). A Newton step with a Jacobian good to a relative 1e-8
//!   converges as fast as with the exact one.
//! - **Chord steps.** At an accepted point whose miss is small, one or two chord steps
//!   with the last Jacobian (residual flights only) are taken instead of a variational
//!   flight when they are predicted to land within half the tolerance: that Jacobian differs
//!   from the one at the point by a relative `≈ 2 C |J Δv⁺|`, so a chord step leaves
//!   `≈ 2 C |J Δv⁺| m + C m²` plus the miss's own flight error. If they do not land, the
//!   variational flight is flown after all and the iteration goes on from the point. On
//!   the random requests of the planner's worst-case benchmark that were looked at (six,
//!   sidespin up to 100 rad/s, flights up to 1 s) each solve flew one variational flight
//!   fewer (3 → 2), the Sec. 6.1 request none fewer (its second step lands).
//!   The Sec. 6.1 request takes 2 iterations: Liu's guess misses by 4.1 cm in the full
//!   model, then 8.1e-5 m, then 4.7e-10 m — 4 flights in all.
//! - **Kinks.** With sidespin the flights are integrated in pieces between the kinks of
//!   `f` ([`flight`]); without that, a flight across one is nanometres off and its landing
//!   point is not smooth in `v⁺` at the 1e-9 m level.
//! - **Gauss–Newton, measured and removed.** Undamped Newton steps with halving did the
//!   same flights as LM: on 3000 random requests (the test generator's ranges, sidespin
//!   included) the same iteration count on every request, and equal times (the
//!   measurements are in the repository's `docs/PERFORMANCE.md`). Near the solution
//!   MINPACK's LM takes the Gauss–Newton step (λ = 0 inside the trust region), so nothing
//!   was gained, and LM — the paper's method, whose trust region is the safer of the two
//!   far from the solution — is the only iteration. A stall (the best landing error not
//!   halved in 8 iterations) ends it with [`Error::Unreachable`].
//!
//! ## Warm start
//!
//! For replanning, [`BackwardOptions::initial_guess`] starts from a given `v⁺` (the
//! previous solution) instead of Liu's: its flight is flown first and, if it lands within
//! the tolerance, it is the answer; with [`BackwardOptions::initial_jacobian`] (the previous
//! solution's `jacobian`) chord steps with it come next, residual flights only; then the
//! iteration as above from the best point. If all that fails the solve falls back to the
//! cold start ([`BackwardSolution::warm_start`] says which, [`WarmStart`]). Measured
//! (tests/warm_start.rs): the answer as guess, 1 flight; a refinement of 50 µm, 1 iteration
//! against 2; 64 random refinements up to 3 mm and 5 cm/s, 128 iterations against 188;
//! a 1.6 mm move of the impact point with the guess corrected by the previous Jacobian
//! (the landing moves with the impact point exactly, no force depending on position), 2
//! residual flights and no variational one, against 2 + 2 cold.
//!
//! # Forward solution, eq. (7)
//!
//! ```text
//! min over (p_B^i, v_B^-) of ‖(p̃_B^0, ṽ_B^0)(p_B^i, v_B^-) − (p_B^0, v_B^0)‖²      (7)
//! ```
//!
//! — the impact state whose backward flight reproduces the measured initial state. With
//! one exact measurement the minimiser is the forward flight of that measurement. This crate
//! implements (7) generalised to a track of `N ≥ 1` timestamped positions (optionally with
//! velocities) with known spin, as a vision system delivers it: [`fit_track`] estimates the
//! state at the track's last measurement time `t_N`,
//!
//! ```text
//! min over x = (p, v)(t_N) of Σ_i ‖(p̃(t_i; x) − p_i)/σ_p‖² + ‖(ṽ(t_i; x) − v_i)/σ_v‖²
//! ```
//!
//! (LM over the 6 state components, Jacobian from the 6×6 state-transition matrix flown
//! alongside, started from a polynomial through the positions or from the caller's guess,
//! `TrackOptions::initial_guess`: a sliding window's previous fit flown on), and [`forward`]
//! flies that state forward to the impact time, with the fit's covariance. The epoch is the last measurement, not the impact, so nothing is ever flown
//! backward past the track: a table bounce in the rolling regime has no inverse. **For now
//! the track's flight, and the flight from it to the impact, are assumed free of table
//! bounces** (bounces are a later issue). The whitened residuals of all measurements are
//! reduced to 7 numbers with the same norm, gradient and Gauss–Newton matrix (see
//! `TrackProblem`), so the fit's memory is fixed; the track length is capped at
//! [`MAX_TRACK_LEN`] only to bound the work of a call. [`forward_from_state`] is the direct
//! integration for a known state.
//!
//! Accuracy (tests/track.rs): with one exact full-state measurement, [`forward`] agrees
//! with [`forward_from_state`] to 1e-9; from exact 31-point (or 2-point) position tracks
//! to 1e-9. From a noisy track — σ = 2 mm per component, 100 Hz for 0.3 s (31 positions),
//! the Sec. 6.1 ball, impact 0.2 s after the last sample — the impact state's error over
//! 200 seeded trials has RMS 1.2-1.4 mm per position component and 2.9-3.2 mm/s per
//! velocity component, within 10 % of the square roots of the covariance the fit reports
//! (`(JᵀJ)⁻¹` carried to the impact: 1.3 mm, 3.0-3.4 mm/s, the Cramér–Rao bound of the
//! least-squares fit), with mean χ² 87.7 for 87 degrees of freedom; the same with sidespin
//! across a kink of `f`.
//!
//! # Example
//!
//! ```
//! use aero_solve::{BackwardOptions, BackwardRequest, backward};
//! use ball_dynamics::Parameters;
//! use nalgebra::Vector3;
//!
//! // The seed paper's Sec. 6.1 return.
//! let req = BackwardRequest {
//!     impact_position: Vector3::new(-0.1394, 0.7892, 0.4820),
//!     velocity_before: Vector3::new(-2.4156, 0.1570, -2.9788),
//!     spin_before: Vector3::new(0.0, 150.0, 0.0),
//!     spin_after_y: -100.0,
//!     spin_after_z: 0.0,
//!     target: Vector3::new(1.9, 0.8, 0.02),
//!     flight_time: 0.6,
//! };
//! let sol = backward(&Parameters::serra2016(), &req, &BackwardOptions::default())?;
//! assert!((sol.velocity_after - Vector3::new(4.0516, 0.0214, 2.0984)).amax() < 5e-4);
//! assert!(sol.landing_error <= 1e-9);
//! # Ok::<(), aero_solve::Error>(())
//! ```
//!
//! Units SI, the paper's world frame (`ball-dynamics`). This crate knows nothing of paddles
//! (beyond the spin rule it borrows from `reset-map`), trajectories or the planner; it does
//! not check the table, the net or the robot's reach.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

mod backward;
mod error;
pub mod flight;
mod forward;
pub mod variational;

pub use backward::{
    BackwardOptions, BackwardRequest, BackwardSolution, BackwardStats, ChordSteps, Landing,
    LiuSolution, MAX_CHORD_STEPS, MIN_LANDING_TOLERANCE, WarmStart, backward, landing,
    liu_backward,
};
pub use error::Error;
pub use forward::{
    ImpactPrediction, MAX_TRACK_LEN, Measurement, TrackFit, TrackOptions, fit_track, forward,
    forward_from_state,
};
