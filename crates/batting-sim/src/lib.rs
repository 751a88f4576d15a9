//! The closed loop and the studies built on the batting planner:
//!
//! - [`simulate()`]: flies the ball (through its table bounces) against the commanded paddle
//!   motion of a plan, to measure what the seed paper's tables measure; [`output`] is its JSON
//!   form (`batting simulate --json`);
//! - [`batch`]: plans and simulates many balls (the library side of `batting batch`);
//! - [`robustness`]: the Monte Carlo study of a plan under measurement and model noise;
//! - [`replan_sim`]: the replanning study, with a camera model feeding the
//!   [`Replanner`](batting_planner::replan::Replanner) as measurements arrive.
//!
//! The planner itself (`batting-planner`) knows none of these; the scenario file and the
//! plan's output are `batting-format`.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod batch;
pub mod output;
pub mod replan_sim;
pub mod robustness;
pub mod simulate;
pub mod stats;

pub use simulate::{SimulationReport, simulate};
