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
//! The impact is chosen by [`impact`]: at the paper's fixed t_i, at the first
//! crossing of a plane x = const, or inside a workspace box where an objective of the stroke
//! is least — on the incoming ball's hybrid path through its table bounces
//! (`ball-dynamics`), with a typed reason when the ball cannot be returned (net, missed
//! table, two bounces on our half, ...) and optional paddle limits.
//!
//! The plan checks itself (its predicted return in the full model, and no early contact of
//! the paddle with the incoming ball). [`Replanner`](replan::Replanner) replans the stroke from
//! the commanded paddle state as new measurements arrive.
//!
//! This crate is the pipeline only: no file format, no plotting, no study. The scenario file
//! and the JSON outputs are `batting-format`; the closed-loop simulator and the studies are
//! `batting-sim`; the figures are `batting-figures`. With the optional `serde` feature the
//! request's value enums derive `Serialize`/`Deserialize` (and, with `schemars`, `JsonSchema`).
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod arm;
pub mod contact;
mod error;
pub mod estimate;
mod golden;
pub mod impact;
pub mod layers;
pub mod limits;
mod outcome;
pub mod params;
pub mod plan;
pub mod planner;
pub mod replan;
pub mod request;
pub mod stages;
pub mod stroke;
mod timed;

pub use error::Error;
pub use params::PlannerParameters;
pub use plan::Plan;
pub use planner::plan;
pub use request::PlanRequest;
