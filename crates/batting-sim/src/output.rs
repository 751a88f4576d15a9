//! The simulation's JSON output (`batting simulate --json`), a public interface like the
//! plan's (`batting_format::output`): fields are only ever added.

use batting_format::output::{FORMAT_VERSION, v3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::simulate::{Outcome, SimulationReport};

/// `simulate --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SimulationOutput {
    /// Output format version (1).
    pub format_version: u32,
    /// `"returned"` or `"miss"`.
    pub outcome: String,
    /// Δt_i = planned − actual impact time, s (null on a miss).
    pub impact_time_error: Option<f64>,
    /// Δp_i, m.
    pub impact_position_error: Option<f64>,
    /// Δt_d = wanted − actual landing time, s.
    pub landing_time_error: Option<f64>,
    /// Δp_d, m.
    pub landing_position_error: Option<f64>,
    /// Whether the ball cleared the net.
    pub cleared_net: bool,
    /// Whether it landed on the opponent's court.
    pub landed_on_opponent_court: bool,
    /// Actual contact time, s (scenario clock).
    pub contact_time: Option<f64>,
    /// Actual landing time, s, and point, m.
    pub landing_time: Option<f64>,
    /// Actual landing point, m.
    pub landing_position: Option<[f64; 3]>,
}

impl SimulationOutput {
    /// Renders a report.
    pub fn new(r: &SimulationReport) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            outcome: match r.outcome {
                Outcome::Returned => "returned".into(),
                Outcome::Miss => "miss".into(),
            },
            impact_time_error: r.impact_time_error,
            impact_position_error: r.impact_position_error,
            landing_time_error: r.landing_time_error,
            landing_position_error: r.landing_position_error,
            cleared_net: r.cleared_net,
            landed_on_opponent_court: r.landed_on_opponent_court,
            contact_time: r.contact.map(|c| c.time),
            landing_time: r.landing.map(|l| l.time),
            landing_position: r.landing.map(|l| v3(&l.position)),
        }
    }
}
