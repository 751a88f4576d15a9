//! The replanning study: landing-error distributions of the closed loop with a
//! simulated camera (σ = 2 mm) on the seed paper's Sec. 6.1 stroke, for the single plan from
//! the first estimate and for replanning at 100 Hz, 500 Hz and 1 kHz (camera at 500 Hz; the
//! last row also with the camera at 1 kHz).
//!
//! `cargo run --release -p batting-planner --example replan_study -- [TRIALS] [SEED]`
//! (default 200 trials, seed 1); prints one JSON row per configuration.

use batting_format::Scenario;
use batting_sim::replan_sim::{ReplanConfig, run_row};

fn main() {
    let mut args = std::env::args().skip(1);
    let trials: usize = args.next().map_or(200, |a| a.parse().expect("TRIALS"));
    let seed: u64 = args.next().map_or(1, |a| a.parse().expect("SEED"));
    let req = test_support::reference_parsed("paper-6-1.json", Scenario::from_json)
        .to_request()
        .expect("the Sec. 6.1 scenario");
    let configs = [
        ReplanConfig::default(),
        ReplanConfig::replanning_at(100.0),
        ReplanConfig::replanning_at(500.0),
        ReplanConfig::replanning_at(1000.0),
        ReplanConfig {
            camera_rate_hz: 1000.0,
            ..ReplanConfig::replanning_at(1000.0)
        },
    ];
    for cfg in &configs {
        let row = run_row(&req, cfg, trials, seed);
        println!("{}", serde_json::to_string(&row).expect("a row serialises"));
    }
}
