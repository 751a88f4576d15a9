//! The flight of a table-tennis ball: the full aerodynamic model of Serra et al. (2016),
//! Liu et al. (2012)'s simplified model in closed form, the table's geometry, flight
//! propagation with events on the [`rk45`] integrator, the table bounce, and the hybrid
//! forward prediction of an incoming ball through its bounces up to the horizon or the net.
//!
//! # The full model, eqs. (1a)-(3) of the seed paper
//!
//! ```text
//! ṗ = v                                                     (1a)
//! v̇ = −g e₃ − k_d ‖v‖ v + k_l ω × v                          (1b)   (S(ω) v = ω × v)
//! k_d = ρ π r² (a_d + b_d f) / (2 m)                         (2a)
//! k_l = ρ 4 π r³ (a_l + b_l f) / m                           (2b)
//! f   = 1 / √(1 + (v_x² + v_y²) ω_z² / (v_x ω_y − v_y ω_x)²)  (3)
//! ```
//!
//! with the spin ω constant in flight. Eq. (3) is read as `../shared/reference/parameters.md`
//! says: the print repeats `v_x` in the numerator, which is `(v_x² + v_y²) ω_z²`; where its
//! denominator vanishes, `f = 1` if `ω_z = 0` and `f = 0` otherwise (the limit).
//!
//! # Liu et al. (2012), eq. (6)
//!
//! Each horizontal component decays as `v̇ = −c_d |v| v`, the vertical one falls freely,
//! which integrates in closed form ([`liu`]).
//!
//! # Table bounce and the hybrid path
//!
//! Not in the seed paper; fixed by `../shared/reference/parameters.md` ("Table bounce").
//! With the contact point's slip `v_s = (v_x − r ω_y, v_y + r ω_x)`,
//! `α = min(2/5, μ (1 + e_t) |v_z| / |v_s|)` (2/5 when `v_s = 0`), the bounce is
//!
//! ```text
//! v_x+ = v_x − α v_sx    v_y+ = v_y − α v_sy    v_z+ = −e_t v_z
//! ω_x+ = ω_x − (3α/(2r)) v_sy    ω_y+ = ω_y + (3α/(2r)) v_sx    ω_z+ = ω_z
//! ```
//!
//! ([`bounce`]; 3α/(2r) is the thin-shell inertia (2/3) m r²). [`hybrid::HybridPath`]
//! flies the full model between touchdowns on `z = r`, bounces over the table footprint only
//! (off it the ball flies on below table height), and ends at the horizon, at the net (plane
//! `x = 1.37`) or after [`hybrid::MAX_BOUNCES`] bounces; forward only.
//!
//! # Frame and units
//!
//! SI units; the paper's world frame: table top `z = 0`, `x` along the table from our end
//! (`x = 0`) to the opponent's (`x = 2.74`), `y` across it (`0..1.525`), net at `x = 1.37`
//! ([`table`]). The ball state is its centre's position and velocity and its spin.
//!
//! This crate knows nothing of paddles or solvers.
//!
//! # Example: an incoming ball through its bounces
//!
//! ```
//! use ball_dynamics::hybrid::{Half, HybridPath, PathEnd};
//! use ball_dynamics::{BallState, FlightOptions, Parameters};
//! use nalgebra::Vector3;
//!
//! // Over the opponent's half, coming towards us with backspin and sidespin.
//! let ball = BallState::new(
//!     Vector3::new(2.5, 0.7, 0.3),     // m
//!     Vector3::new(-5.0, 0.2, -1.0),   // m/s
//!     Vector3::new(0.0, -30.0, 10.0),  // rad/s
//! );
//! let params = Parameters::serra2016();
//! let path = HybridPath::new(&params, 0.0, &ball, 1.5, &FlightOptions::planning())?;
//! let halves: Vec<Half> = path.bounces().iter().map(|b| b.half).collect();
//! assert_eq!(halves, [Half::Opponent, Half::Ours]);
//! assert_eq!(path.end(), PathEnd::Horizon);
//! // It then drops past our end, where there is no table.
//! assert_eq!(path.off_table_touchdowns().len(), 1);
//! // Where it crosses the plane x = -0.2 m (towards us), with the spin it has there.
//! let (t, at) = path.first_plane_crossing(-0.2, rk45::Direction::Falling).unwrap();
//! assert!(t > path.bounces()[1].t && at.spin == path.bounces()[1].after.spin);
//! # Ok::<(), ball_dynamics::Error>(())
//! ```
//!
//! # Example
//!
//! The seed paper's Sec. 6.1 incoming ball, flown to the impact time 0.5 s; the paper
//! prints p_B^i = (−0.1394, 0.7892, 0.4820) m and v_B^- = (−2.4156, 0.1570, −2.9788) m/s.
//!
//! ```
//! use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
//! use nalgebra::Vector3;
//!
//! let ball = BallState::new(
//!     Vector3::new(1.2, 0.7, 0.9),    // m
//!     Vector3::new(-3.0, 0.2, 1.5),   // m/s
//!     Vector3::new(0.0, 150.0, 0.0),  // rad/s
//! );
//! let params = Parameters::serra2016();
//! let (at_impact, stats) = propagate(&params, &ball, 0.5, &FlightOptions::planning())?;
//! let printed_p = Vector3::new(-0.1394, 0.7892, 0.4820);
//! let printed_v = Vector3::new(-2.4156, 0.1570, -2.9788);
//! // The position to the print's rounding; the velocity to 2.7e-4 (v_z), inside the
//! // issue's 5e-4 (tests/it/paper_6_1.rs says why).
//! assert!((at_impact.position - printed_p).amax() < 5e-5);
//! assert!((at_impact.velocity - printed_v).amax() < 5e-4);
//! assert!(stats.accepted_steps < 100);
//! # Ok::<(), ball_dynamics::Error>(())
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod bounce;
mod error;
pub mod flight;
pub mod hybrid;
pub mod liu;
pub mod model;
pub mod params;
pub mod table;

pub use error::Error;
pub use flight::{FlightEnd, FlightOptions, StopReason, Stops, fly, propagate};
pub use model::{BallState, FullModel, acceleration, spin_factor};
pub use params::Parameters;
