//! Helpers of the workspace's end-to-end tests (`tests/tests/*.rs`): where the reference
//! files are, and reading them. The tests exercise `batting-planner`'s public API and the
//! table reproduction of `xtask` on the seed paper's scenarios and on the independent
//! moving-paddle reference; the command line is tested end to end in
//! `crates/batting-cli/tests/`. [`floats`] finds non-finite numbers in any output, and
//! [`physical`] builds the random physical scenarios of the robustness tests.
#![forbid(unsafe_code)]

pub mod floats;
pub mod physical;

use batting_format::Scenario;

/// The reference files and comparisons of every crate's tests.
pub use test_support::{max_abs_diff, numbers, reference_json, reference_text, shared_dir};

/// A reference scenario (JSON or TOML).
pub fn reference_scenario(name: &str) -> Scenario {
    test_support::reference_parsed(name, Scenario::parse)
}
