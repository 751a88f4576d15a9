//! The public file formats of the batting planner (SI units, the paper's world frame, the
//! paddle's angular velocity in its body frame; fields are only ever added, never renamed):
//!
//! - [`scenario`]: the scenario file (JSON or TOML) and [`Scenario::to_request`], the one
//!   validation from text into the planner's [`PlanRequest`](batting_planner::PlanRequest);
//! - [`overrides`]: the scenario's overrides of the model parameters;
//! - [`robot`]: the scenario's arm (a URDF, its base pose, the paddle mount, limits and
//!   joint states);
//! - [`output`]: the plan's JSON output (`batting plan --json`).
//!
//! The simulation's and the studies' outputs belong to `batting-sim`, which is built on
//! this crate.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod impact_state;
pub mod output;
pub mod overrides;
pub mod robot;
pub mod scenario;

pub use scenario::Scenario;
