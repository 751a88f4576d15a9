//! The stroke planner of Serra et al. (2016), composed from its layers (the paper's
//! Figure 2):
//!
//! 1. forward solution, eq. (7): the incoming ball's state at the impact time t_i
//!    (`ball-dynamics`, or the track fit of `aero-solve`);
//! 2. backward solution, eq. (8): the post-impact velocity v⁺ that reaches the target after
//!    the flight time T, with the post-impact spin it implies (`aero-solve`), or Liu et al.
//!    (2012)'s closed form (the `"liu"` method);
//! 3. reset-map inverse, eqs. (9)-(10): the paddle's orientation and velocity at the impact
//!    (`reset-map`);
//! 4. the paddle's minimum-acceleration trajectory on SE(3), eqs. (12)-(16), over
//!    [0, t_i − ε], then the stroke timing of Sec. 6.3 (`se3-geodesic`, [`stroke`]).
//!
//! The impact is chosen by [`impact`] (issue 7): at the paper's fixed t_i, at the first
//! crossing of a plane x = const, or inside a workspace box where an objective of the stroke
//! is least — on the incoming ball's hybrid path through its table bounces
//! (`ball-dynamics`), with a typed reason when the ball cannot be returned (net, missed
//! table, two bounces on our half, ...) and optional paddle limits.
//!
//! The plan checks itself (its predicted return in the full model, and no early contact of
//! the paddle with the incoming ball), and [`simulate()`] flies the ball (through its bounces)
//! against the commanded paddle motion to measure what the paper's tables measure.
//! [`batch`] plans and simulates many balls (the library side of `batting batch`).
//!
//! Scenario and output types ([`scenario`], [`output`]) are a public interface: SI units,
//! the paper's world frame, the paddle's angular velocity in its body frame.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod batch;
pub mod contact;
mod error;
pub mod impact;
mod layers;
pub mod output;
pub mod params;
pub mod planner;
pub mod scenario;
pub mod simulate;
pub mod stroke;

pub use error::Error;
pub use params::PlannerParameters;
pub use planner::{Plan, plan};
pub use scenario::{PlanRequest, Scenario};
pub use simulate::{SimulationReport, simulate};
#[cfg(feature = "figures")]
pub mod figures;
pub mod replan;
pub mod replan_sim;
pub mod robustness;
